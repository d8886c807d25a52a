"""Per-cycle metrics recomputed from a recorded log (independent of the audit layer).

Used by ``ssmcheck compare`` (when the audit is not available) and by the simulator's
tests: the engine's utilisation of the commanded and measured velocities, and the paper's
productivity metric r (CONTRACT §4).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ..config import CellConfig
from ..criterion import HumanPoints, evaluate_cycle
from ..logs import open_recording

R_MAX_DISTANCE = 0.4  # [m] the paper's filter on d_tool


def tool_metric(
    tool_pos: np.ndarray, tool_jac: np.ndarray, qd: np.ndarray, points: np.ndarray
) -> tuple[float, float, float]:
    """(r [1/s], approach speed n . v_tool [m/s], d_tool [m]); r is nan where the paper's
    filter excludes the cycle (n . v_tool <= 0 or d_tool > 0.4 m or no points)."""
    if len(points) == 0:
        return np.nan, np.nan, np.nan
    diff = points - tool_pos
    d2 = np.einsum("ij,ij->i", diff, diff)
    k = int(np.argmin(d2))
    d = float(np.sqrt(d2[k]))
    if d <= 0:
        return np.nan, np.nan, d
    v = float((diff[k] / d) @ (tool_jac @ qd))
    r = v / d if (v > 0 and d <= R_MAX_DISTANCE) else np.nan
    return r, v, d


def cycle_metrics(paths: Sequence[str | Path], cfg: CellConfig, model, evaluate: bool = True) -> pd.DataFrame:
    """One row per cycle: t [s], status, utilisation (command and measured), delta,
    delta_ssm, delta_pfl, delta_applied, r [1/s], tool_speed [m/s], tool_distance [m], n_points.
    evaluate=False skips the engine (only r and the tool speed; status is then "unchecked")."""
    rec = open_recording([Path(p) for p in paths], cfg, model.joint_names, model.continuous, model.base_frame)
    C, mh = cfg.region_constants()
    ts, dmin = cfg.safety.stopping_time, cfg.safety.d_min
    rows, first = [], None
    for cyc in rec.cycles():
        first = cyc.stamp_ns if first is None else first
        row = {
            "t": (cyc.stamp_ns - first) * 1e-9,
            "stamp_ns": cyc.stamp_ns,
            "n_points": len(cyc.points),
            "delta_applied": cyc.delta_applied,
            "reason": cyc.reason,
            "event": cyc.event,
        }
        if cyc.reason is not None or cyc.q is None or cyc.qd_cmd is None:
            rows.append({**row, "status": "unverifiable"})
            continue
        pos, jac = model.tool(cyc.q)
        r, v, d = tool_metric(pos, jac, cyc.qd_cmd, cyc.points)
        row.update(r=r, tool_speed=v, tool_distance=d)
        if not evaluate:
            rows.append({**row, "status": "unchecked"})
            continue
        state = model.state(cyc.q)
        humans = HumanPoints(cyc.points, C[cyc.region], mh[cyc.region], cyc.region)
        ev = evaluate_cycle(state, cyc.qd_cmd, humans, ts, dmin)
        u = ev.utilisation
        if cyc.qd_meas is not None:
            um = evaluate_cycle(state, cyc.qd_meas, humans, ts, dmin).utilisation
            row["utilisation_measured"] = um
            u = max(u, um)
        rows.append(
            {
                **row,
                "status": "violation" if u > 1 + 1e-9 else "ok",
                "utilisation": ev.utilisation,
                "delta": ev.delta,
                "delta_ssm": ev.delta_ssm,
                "delta_pfl": ev.delta_pfl,
            }
        )
    return pd.DataFrame(rows)
