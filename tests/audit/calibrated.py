"""Logs whose cycles have a chosen utilisation, calibrated by the brute-force reference.

The robot holds a fixed configuration q0 (joint states at 100 Hz) while the command is a
fixed direction qd0 scaled per cycle; a few human points sit near the arm. The reference
(tests/criterion/reference.py, sampling from the definitions — not the engine) gives the
utilisation u0 of qd0; the command of cycle k is qd0 * target_k / u0, so cycle k's utilisation
is target_k (utilisation is linear in a positive scaling of the velocity).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from criterion.reference import reference_cycle
from logs.logwriter import JOINT_STATE_DEF, POINT_CLOUD2_DEF, T0, cloud_msg, stamp
from mcap_ros2.writer import Writer

PANDA = [f"panda_joint{i}" for i in range(1, 8)]
Q0 = np.array([0.1, -0.4, 0.05, -2.0, 0.1, 1.8, 0.6])
QD0 = np.array([0.4, 0.5, -0.3, 0.6, 0.2, -0.3, 0.1])
HUMAN = (
    np.array([[0.55, 0.10, 0.45], [0.50, -0.05, 0.60], [0.62, 0.15, 0.30], [0.45, 0.25, 0.50]])
    .astype(np.float32)
    .astype(float)
)  # as stored (FLOAT32)
LABELS = np.array([3, 3, 0, 3])

CELL_TOML = """
[robot]
builtin = "panda"
base_frame = "panda_link0"
fixed_joints = {{ panda_finger_joint1 = 0.02 }}

[topics]
joint_states = "/joint_states"
joint_command = "/joint_command"
human_cloud = "/human/points"

[safety]
stopping_time = {ts}
d_min = 0.05

[labels]
0 = "skull_forehead"
3 = "upper_arm"
"""


def write_cell(folder: Path, stopping_time: float = 0.25) -> Path:
    path = folder / "cell.toml"
    path.write_text(CELL_TOML.format(ts=stopping_time))
    return path


def reference_utilisation(cfg, model, q=Q0, qd=QD0, points=HUMAN, labels=LABELS) -> float:
    """Utilisation of (q, qd) from the brute-force reference (independent of the engine)."""
    st = model.state(q)
    segments = [(st.r_a[i], st.r_b[i], st.J_a[i], st.J_b[i]) for i in range(st.n_segments)]
    C_all, mh_all = cfg.region_constants()
    idx = np.array([cfg.label_region_index(int(l)) for l in labels])
    ref = reference_cycle(
        segments, st.B_inv, qd, points, C_all[idx], mh_all[idx], cfg.safety.stopping_time, cfg.safety.d_min
    )
    return float(ref["u"])


def write_calibrated_log(
    path: Path,
    targets: Sequence[float],
    u0: float,
    *,
    cloud_period: float = 0.1,
    measured_velocity: bool = False,
    bad_label_from: int | None = None,
) -> list[int]:
    """Write the log; cycle k's commanded velocity has utilisation targets[k]. Returns stamps [ns]."""
    writer = Writer(str(path))
    js = writer.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_DEF)
    pc = writer.register_msgdef("sensor_msgs/msg/PointCloud2", POINT_CLOUD2_DEF)
    # joint states until 50 ms after the last cloud: every state cycle is a cycle too (CONTRACT
    # §3), and one more than max_command_age (0.1 s) after the last command would be unverifiable
    duration = cloud_period * (len(targets) - 0.5) + 0.05
    events = []
    for k in range(int(round(duration * 100)) + 1):
        ns = T0 + k * 10_000_000
        msg = {
            "header": {"stamp": stamp(ns), "frame_id": ""},
            "name": PANDA,
            "position": list(Q0),
            "velocity": list(np.zeros(7)) if measured_velocity else [],
            "effort": [],
        }
        events.append((ns, 0, js, "/joint_states", msg))
    stamps = []
    for k, target in enumerate(targets):
        ns = T0 + int(round((k + 0.5) * cloud_period * 1e9))
        stamps.append(ns)
        cmd = {
            "header": {"stamp": stamp(ns), "frame_id": ""},
            "name": PANDA,
            "position": [],
            "velocity": list(QD0 * (target / u0)),
            "effort": [],
        }
        events.append((ns, 1, js, "/joint_command", cmd))
        labels = LABELS if bad_label_from is None or k < bad_label_from else np.full_like(LABELS, 99)
        events.append((ns + 1, 2, pc, "/human/points", cloud_msg(ns, "panda_link0", HUMAN, labels)))
    for ns, _, sch, topic, msg in sorted(events, key=lambda e: (e[0], e[1])):
        writer.write_message(topic, sch, msg, log_time=ns + 2_000_000, publish_time=ns)
    writer.finish()
    return stamps
