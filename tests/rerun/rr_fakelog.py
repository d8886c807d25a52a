"""Hand-built cycles, rows and results of a short log, for the Rerun writer tests.

The model is the real ssmcheck.robot.RobotModel of the built-in Panda (URDF through pinocchio).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ssmcheck.audit.result import CYCLE_COLUMNS, RecordingResult, UnverifiableInterval, ViolationInterval
from ssmcheck.criterion.types import RobotState
from ssmcheck.logs.types import Cycle, RecordingInfo

CELL = {
    "robot": {"builtin": "panda", "base_frame": "panda_link0"},
    "topics": {"joint_states": "/joint_states", "human_cloud": "/human/points"},
    "safety": {"stopping_time": 0.25},
    "labels": {"0": "upper_arm", "1": "hand", "2": "chest"},
}
T0 = 1_700_000_000_123_456_789  # [ns] first stamp
PERIOD = 100_000_000  # [ns] 10 Hz


@dataclass
class FakeLog:
    """Cycles, rows and states of a hand-built short log, plus the audit-like result."""

    cycles: list[Cycle]
    rows: list[dict[str, Any]]
    states: list[RobotState | None]
    result: RecordingResult

    @property
    def stamps(self) -> np.ndarray:
        return np.array([c.stamp_ns for c in self.cycles], dtype=np.int64)


def _intervals(rows: list[dict[str, Any]]) -> list[ViolationInterval]:
    out, run = [], []
    for r in rows + [{"status": "end"}]:
        if r["status"] == "violation":
            run.append(r)
            continue
        if run:
            peak = max(run, key=lambda x: x["utilisation"])
            out.append(
                ViolationInterval(
                    run[0]["t"],
                    run[-1]["t"],
                    run[0]["stamp_ns"],
                    run[-1]["stamp_ns"],
                    len(run),
                    peak["utilisation"],
                    peak["t"],
                    peak["segment"],
                    peak["body_region"],
                )
            )
            run = []
    return out


def make_log(
    model,
    cfg,
    n: int = 30,
    violating: tuple[range, ...] = (range(8, 11), range(20, 22)),
    n_points: int = 120,
    unverifiable: tuple[int, ...] = (),
    empty: tuple[int, ...] = (),
) -> FakeLog:
    """A short log: a moving Panda, a labelled human cloud per cycle, chosen violating cycles."""
    import pandas as pd

    rng = np.random.default_rng(7)
    names = cfg.region_names()
    labels = [names.index("upper_arm"), names.index("hand"), names.index("chest")]
    bad = {i for r in violating for i in r}
    cycles, rows, states = [], [], []
    for k in range(n):
        q = np.zeros(len(model.joint_names))
        q[:7] = [0.1 * np.sin(0.2 * k), -0.4, 0.0, -2.0, 0.0, 1.6, 0.8]
        stamp = T0 + k * PERIOD
        P = 0 if k in empty else n_points
        pts = rng.normal([0.55, 0.1, 0.6], 0.08, (P, 3))
        reg = np.array(labels, dtype=np.int64)[np.arange(P) % 3]
        unv = k in unverifiable
        cycles.append(
            Cycle(
                index=k,
                stamp_ns=stamp,
                q=None if unv else q,
                qd_cmd=np.zeros(len(q)),
                qd_meas=None,
                points=pts,
                region=reg,
                reason="stale robot state" if unv else None,
            )
        )
        state = None if unv else model.state(q)
        states.append(state)
        util = 1.3 + 0.01 * k if k in bad else 0.2 + 0.01 * k
        status = "unverifiable" if unv else ("violation" if k in bad else "ok")
        row = {c: None for c in CYCLE_COLUMNS}
        row.update(
            log="fake.mcap",
            cycle=k,
            t=(stamp - T0) * 1e-9,
            stamp_ns=stamp,
            status=status,
            utilisation=float("nan") if unv else util,
            delta=float("nan") if unv else min(1.0, 1 / util),
            delta_ssm=0.9,
            delta_pfl=0.8,
            margin=0.3 - util * 0.1,
            min_distance=0.4,
            segment=model.segment_labels[k % len(model.segment_labels)],
            body_region="hand",
            n_points=P,
            n_dropped=0,
        )
        if state is not None and P:
            seg = k % len(model.segment_labels)
            row["binding_link_xyz"] = 0.5 * (state.r_a[seg] + state.r_b[seg])
            row["binding_point_xyz"] = pts[0]
        else:
            row["binding_link_xyz"] = row["binding_point_xyz"] = None
        rows.append(row)
    unv_iv = [
        UnverifiableInterval(
            rows[k]["t"], rows[k]["t"], rows[k]["stamp_ns"], rows[k]["stamp_ns"], 1, "stale robot state"
        )
        for k in unverifiable
    ]
    info = RecordingInfo(name="fake.mcap", first_ns=T0, last_ns=T0 + (n - 1) * PERIOD)
    df = pd.DataFrame([{c: r[c] for c in CYCLE_COLUMNS} for r in rows])
    viol = _intervals(rows)
    result = RecordingResult(
        name="fake.mcap",
        info=info,
        config=cfg,
        model_sha256="0" * 64,
        model_summary={},
        cycles=df,
        violations=viol,
        unverifiable=unv_iv,
        exit_status=1 if viol else (3 if unverifiable else 0),
    )
    return FakeLog(cycles, rows, states, result)


def feed(sink, log: FakeLog) -> None:
    for c, r, s in zip(log.cycles, log.rows, log.states):
        sink.add(c, r, s)
    sink.close(log.result)
