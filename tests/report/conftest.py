"""Realistic RecordingResult objects for the report tests (no log reading, no model)."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ssmcheck.audit.result import CYCLE_COLUMNS, RecordingResult, UnverifiableInterval, ViolationInterval
from ssmcheck.config import parse_config
from ssmcheck.logs.types import FileInfo, RecordingInfo

SCRIPT = "<script>alert(1)</script>"
IMG = '"><img src=x onerror=alert(2)>'
HOSTILE_SEGMENT = f"panda_link3->{SCRIPT}"
HOSTILE_REGION = f"upper_arm{IMG}"
HOSTILE_REASON = f"stale joint state {SCRIPT}{IMG}"
HOSTILE_TOPIC = f"/human/points{SCRIPT}"
TS = 0.25
PFL = 0.32  # [m/s] C sqrt(m_R^-1) used to build the synthetic allowed speed


def make_config(tmp: Path, topic: str = "/human/points"):
    """A real CellConfig (built-in panda) written next to the logs."""
    data = {
        "robot": {
            "builtin": "panda",
            "base_frame": "panda_link0",
            "segments": [["panda_link2", "panda_link3"], ["panda_link3", "panda_link4"]],
        },
        "topics": {
            "joint_states": "/joint_states",
            "joint_command": "/joint_command",
            "human_cloud": topic,
            "scaling": "/safety/scaling",
        },
        "safety": {"stopping_time": TS, "d_min": 0.05, "force_scale": 1.0},
        "labels": {"0": "skull_forehead", "3": "upper_arm", "5": "strictest"},
        "body_regions": {"upper_arm": {"max_force": 140}},
    }
    return parse_config(data, tmp / "cell.toml")


def _intervals(df: pd.DataFrame, mask: np.ndarray, kind: str):
    out, idx = [], np.flatnonzero(mask)
    if not idx.size:
        return out
    splits = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    for run in splits:
        g = df.iloc[run]
        if kind == "violation":
            u = g["utilisation"].to_numpy(float)
            k = int(np.argmax(u))
            out.append(
                ViolationInterval(
                    float(g.t.iloc[0]),
                    float(g.t.iloc[-1]),
                    int(g.stamp_ns.iloc[0]),
                    int(g.stamp_ns.iloc[-1]),
                    len(g),
                    float(u[k]),
                    float(g.t.iloc[k]),
                    str(g.segment.iloc[k]),
                    str(g.body_region.iloc[k]),
                )
            )
        else:
            out.append(
                UnverifiableInterval(
                    float(g.t.iloc[0]),
                    float(g.t.iloc[-1]),
                    int(g.stamp_ns.iloc[0]),
                    int(g.stamp_ns.iloc[-1]),
                    len(g),
                    str(g.reason.iloc[0]),
                )
            )
    return out


def make_result(
    tmp: Path,
    name: str = "run.mcap",
    *,
    n: int = 300,
    violate=(),
    unverifiable=(),
    inf_at=None,
    hostile: bool = True,
    damage: bool = False,
    seed: int = 0,
    scaling: bool = True,
) -> RecordingResult:
    """A recording of `n` cycles at 30 Hz; `violate` / `unverifiable` are cycle index ranges."""
    rng = np.random.default_rng(seed)
    cycle = np.arange(n)
    t = cycle / 30.0
    stamp = 1_700_000_000_000_000_000 + (t * 1e9).astype(np.int64)
    d = 0.6 + 0.45 * np.sin(t * 0.9) + 0.02 * rng.standard_normal(n)
    d = np.clip(d, 0.03, None)
    allowed = d / TS + PFL
    util = np.clip(0.55 + 0.3 * np.sin(t * 1.7) + 0.05 * rng.standard_normal(n), 0.0, 0.99)
    viol = np.zeros(n, bool)
    for a, b in violate:
        viol[a:b] = True
    util[viol] = 1.05 + 0.2 * rng.random(int(viol.sum()))
    if inf_at is not None:
        util[inf_at] = np.inf
        viol[inf_at] = True
    unv = np.zeros(n, bool)
    for a, b in unverifiable:
        unv[a:b] = True
    v = np.where(np.isinf(util), 0.3, util * allowed)
    allowed_out = np.where(np.isinf(util), 0.0, allowed)
    u_ssm = v / (d / TS)
    u_pfl = v / (PFL * 1.6)
    status = np.where(unv, "unverifiable", np.where(viol, "violation", "ok"))
    n_points = rng.integers(200, 900, n)
    n_points[5:9] = 0  # no human (unless the cycle is made to violate)
    n_points[viol] = np.maximum(n_points[viol], 50)
    tool_d = np.clip(d + 0.1, 0.05, None)
    tool_v = 0.4 * np.sin(t * 2.3) + 0.05
    r = np.where((tool_v > 0) & (tool_d <= 0.4), tool_v / tool_d, np.nan)
    seg = np.where(
        cycle % 3 == 0, HOSTILE_SEGMENT if hostile else "panda_link3->panda_link4", "panda_link2->panda_link3"
    )
    region = np.where(cycle % 4 == 0, HOSTILE_REGION if hostile else "upper_arm", "skull_forehead")
    df = pd.DataFrame(
        {
            "log": name,
            "cycle": cycle,
            "t": t,
            "stamp_ns": stamp,
            "status": status,
            "delta": np.minimum(1, 1 / util),
            "utilisation": util,
            "margin": allowed_out - v,
            "min_distance": d,
            "segment": seg,
            "body_region": region,
            "delta_ssm": np.minimum(1, 1 / u_ssm),
            "delta_pfl": np.minimum(1, 1 / u_pfl),
            "utilisation_ssm": u_ssm,
            "utilisation_pfl": u_pfl,
            "utilisation_measured": util * 0.98,
            "delta_measured": np.minimum(1, 1 / (util * 0.98)),
            "delta_applied": np.where(scaling, np.clip(0.7 + 0.2 * np.sin(t), 0, 1), np.nan),
            "delta_nominal": np.where(scaling, np.clip(0.8 + 0.2 * np.sin(t), 0, 1.3), np.nan),
            "r": r,
            "tool_speed": tool_v,
            "tool_distance": tool_d,
            "n_points": n_points,
            "n_dropped": rng.integers(0, 3, n),
            "approach_speed": v,
            "allowed_speed": allowed_out,
            "binding_distance": d,
            "pfl_speed": np.maximum(allowed_out - d / 0.25, 0.0),
            # the budget terms of lucci2020 with its defaults (CONTRACT §4): d_eff = d, no S_h,
            # S_r = 0 (T_r = 0), S_s = v_r T_s, beams
            "d_eff": d,
            "S_h": np.zeros(n),
            "S_r": np.zeros(n),
            "S_s": v * 0.25,
            "radius": np.zeros(n),
            "v_pfl": np.maximum(allowed_out - d / 0.25, 0.0),
            "s_star": rng.random(n),
            "close_range": d < 0.05,
            "checked_velocity": "command",
            "reason": np.where(unv, HOSTILE_REASON if hostile else "stale joint state", None),
        }
    )
    no_human = df.n_points == 0
    for col in (
        "delta",
        "utilisation",
        "margin",
        "delta_ssm",
        "delta_pfl",
        "utilisation_ssm",
        "utilisation_pfl",
        "approach_speed",
        "allowed_speed",
        "s_star",
    ):
        df.loc[no_human & ~unv, col] = (
            1.0 if col.startswith("delta") else (0.0 if col.startswith("util") else np.nan)
        )
    check_cols = [
        c
        for c in df.columns
        if c
        not in (
            "log",
            "cycle",
            "t",
            "stamp_ns",
            "status",
            "reason",
            "n_points",
            "n_dropped",
            "checked_velocity",
            "segment",
            "body_region",
            "close_range",
        )
    ]
    df["close_range"] = df["close_range"].astype(object)
    df.loc[unv, "close_range"] = None
    df.loc[unv, check_cols] = np.nan
    df.loc[unv, ["segment", "body_region"]] = ""
    # one cycle per cloud here (the timeline columns of CONTRACT §5: every cycle a cloud's own)
    df["event"], df["cloud_stamp_ns"], df["cloud_age"] = "cloud", df["stamp_ns"], 0.0
    # the distance budget of lucci2020 at its defaults (CONTRACT §4): d_eff = d, no human motion
    df["d_eff"], df["radius"], df["S_h"], df["S_r"] = df["binding_distance"], 0.0, 0.0, 0.0
    df["S_s"] = df["approach_speed"] * 0.25
    df["v_pfl"] = df["pfl_speed"]
    df = df[list(CYCLE_COLUMNS)]
    files = [FileInfo(tmp / f"{name}", 123456, hashlib.sha256(name.encode()).hexdigest())]
    info = RecordingInfo(
        name=name,
        files=files,
        first_ns=int(stamp[0]) if n else None,
        last_ns=int(stamp[-1]) if n else None,
        velocity_source="command",
        has_measured_velocity=True,
        has_scaling=scaling,
        damage=[f"truncated after record 4711 {SCRIPT}"] if damage else [],
        notes=[f"topic {HOSTILE_TOPIC if hostile else '/x'}: 12 points dropped"],
    )
    cfg = make_config(tmp, HOSTILE_TOPIC if hostile else "/human/points")
    violations = _intervals(df, status == "violation", "violation")
    unverif = _intervals(df, status == "unverifiable", "unverifiable")
    counts_status = 2 if damage else 1 if violations else 3 if unverif else 0
    return RecordingResult(
        name=name,
        info=info,
        config=cfg,
        model_sha256=hashlib.sha256(b"panda").hexdigest(),
        model_summary={"name": "panda", "joints": 7, "segments": ["panda_link2->panda_link3"]},
        cycles=df,
        violations=violations,
        unverifiable=unverif,
        assumptions=["URDF inertia without armature: m_R^-1 overstated (permissive)"],
        exit_status=counts_status,
    )


@pytest.fixture
def result_factory(tmp_path):
    def factory(*args, **kw):
        return make_result(tmp_path, *args, **kw)

    return factory
