"""Trust-gate cases of the reliability corpus (issue 14, CONTRACT §1-3).

Inputs that once gave a COMPLIANT lie or exhausted memory: a URDF without inertials, a driver
publishing zero velocities at 1 kHz, positions in degrees, a far point beside a violation, a
changing /tf_static, non-canonical label keys, overlapping PointFields, a held joint the log
contradicts, /dev/zero as configuration or URDF, a zstd chunk inflating to 1 GiB. Expected
outcomes: manifest_trust.py.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import mcap.writer
import numpy as np
import zstandard
from logs.logwriter import T0, cloud_msg, tf_msg, traj, traj_d
from robot.ros_industrial import irb2400_urdf

#: name: (text of the corpus CELL to replace, replacement)
TRUST_CONFIG_EDITS: dict[str, tuple[str, str]] = {
    "cfg_label_leading_zero": ('3 = "upper_arm"', '03 = "upper_arm"'),
    "cfg_label_arabic_digit": ('3 = "upper_arm"', '"\u0663" = "upper_arm"'),
    "cfg_label_underscore": ('3 = "upper_arm"', '"3_0" = "upper_arm"'),
    "cfg_label_plus": ('3 = "upper_arm"', '"+3" = "upper_arm"'),
    "cfg_velocity_from_positions_number": ("d_min = 0.05", "d_min = 0.05\nvelocity_from_positions = 1"),
    "cfg_assume_massless_unknown": (
        'base_frame = "panda_link0"',
        'base_frame = "panda_link0"\nassume_massless = ["panda_link42"]',
    ),
    "cfg_urdf_dev_zero": ('builtin = "panda"', 'urdf = "/dev/zero"'),
    "cfg_command_on_state_topic": ('joint_command = "/joint_command"', 'joint_command = "joint_states"'),
}

#: A ROS-Industrial cell: the IRB 2400 description without <inertial>, plus the armature the
#: old B(q) error message suggested.
IRB_CELL = """\
[robot]
urdf = "irb2400.urdf"
armature = [0.3, 0.3, 0.3, 0.1, 0.1, 0.1]

[topics]
joint_states = "/joint_states"
joint_command = "/joint_command"
human_cloud = "/human/points"

[safety]
stopping_time = 0.25

[labels]
3 = "upper_arm"
"""


def trust_cases(out: Path, cell_text: str, base: Path, cases: dict, inputs: type, roslog: type) -> None:
    """Write every trust-gate case into `out` and add it to `cases` ({name: Inputs})."""

    def log_case(name: str, path: Path, config: Path | None = None) -> None:
        cases[name] = inputs([path], config or out / "cell.toml", {})

    for name, (old, new) in TRUST_CONFIG_EDITS.items():
        assert old in cell_text, name
        p = out / f"{name}.toml"
        p.write_text(cell_text.replace(old, new))
        cases[name] = inputs([base], p, {})
    cases["cfg_dev_zero"] = inputs([base], Path("/dev/zero"), {})
    (out / "irb2400.urdf").write_text(irb2400_urdf())
    (out / "cfg_urdf_no_inertial.toml").write_text(IRB_CELL)
    cases["cfg_urdf_no_inertial"] = inputs([base], out / "cfg_urdf_no_inertial.toml", {})
    log_case("state_zero_velocity_1khz", driver_log(out / "state_zero_velocity_1khz.mcap", roslog, zero=True))
    log_case("state_degrees_1khz", driver_log(out / "state_degrees_1khz.mcap", roslog, degrees=True))
    log_case("state_held_joint_moves", held_joint_log(out / "state_held_joint_moves.mcap", roslog))
    log_case("cloud_fields_overlap", overlap_log(out / "cloud_fields_overlap.mcap", roslog))
    log_case("tf_static_changes", tf_change_log(out / "tf_static_changes.mcap", roslog))
    log_case("chunk_zstd_bomb", bomb_log(out / "chunk_zstd_bomb.mcap", roslog))
    p = out / "cloud_far_point_beside_violation.mcap"
    log_case("cloud_far_point_beside_violation", far_point_violation_log(p, out / "cell.toml"))


def _events_log(path: Path, roslog: type, state: Callable, cloud: Callable | None = None, state_hz=100):
    """1 s of states at state_hz, commands at 100 Hz, clouds at 10 Hz, in log-time order."""
    log = roslog(path)
    events = []
    for k in range(state_hz + 1):
        ns = T0 + k * (1_000_000_000 // state_hz)
        events.append((ns + 1_000_000, lambda k=k, ns=ns: state(log, k, ns)))
    for k in range(101):
        ns = T0 + k * 10_000_000
        events.append((ns + 500_000, lambda ns=ns: log.command(ns)))
    for k in range(11):
        ns = T0 + k * 100_000_000
        events.append(
            (ns + 2_000_000, lambda k=k, ns=ns: (cloud or (lambda lg, k, ns: lg.cloud(ns)))(log, k, ns))
        )
    for _, write in sorted(events, key=lambda e: e[0]):
        write()
    return log.finish()


def driver_log(path: Path, roslog: type, zero: bool = False, degrees: bool = False) -> Path:
    """A 1 kHz driver: joint 1 sweeps q = 1.0 sin(4 t) (4 rad/s at t = 0), the others hold.

    zero: the velocity field is all zeros (the issue's driver); degrees: positions published
    in degrees, velocities in rad/s (a half-converted driver).
    """
    hold = np.zeros(7)  # 0 is 0 in degrees too: only joint 1 tells the units apart

    def state(log, k: int, ns: int) -> None:
        t = (ns - T0) / 1e9
        q, qd = hold.copy(), np.zeros(7)
        q[0], qd[0] = math.sin(4 * t), 4 * math.cos(4 * t)
        if zero:
            qd[:] = 0.0
        if degrees:
            q = np.degrees(q)
        log.state(ns, q=q, qd=qd)

    return _events_log(path, roslog, state, state_hz=1000)


def held_joint_log(path: Path, roslog: type) -> Path:
    """The finger is held at 0.02 by the cell; the log carries it at 0.05 (it moved)."""
    from logs.logwriter import PANDA

    names = list(PANDA) + ["panda_finger_joint1"]

    def state(log, k: int, ns: int) -> None:
        t = (ns - T0) / 1e9
        log.state(ns, names=names, q=list(traj(t, 7)) + [0.05], qd=list(traj_d(t, 7)) + [0.0])

    return _events_log(path, roslog, state)


def overlap_log(path: Path, roslog: type) -> Path:
    """The clouds' x, y and z PointFields all at offset 0."""

    def cloud(log, k: int, ns: int) -> None:
        msg = cloud_msg(ns, "panda_link0", np.array([[0.6, 0.1, 0.5], [0.55, -0.1, 0.6]]), np.array([3, 3]))
        for f in msg["fields"][:3]:
            f["offset"] = 0
        log.cloud(ns, msg)

    return _events_log(path, roslog, lambda log, k, ns: log.state(ns), cloud)


def tf_change_log(path: Path, roslog: type) -> Path:
    """Clouds in `camera`; /tf_static gives its pose twice, 0.1 m apart in z."""
    log = roslog(path)
    for z, at in ((1.5, T0), (1.6, T0 + 500_000_000)):
        log.w.write_message(
            "/tf_static", log.tf, tf_msg("panda_link0", "camera", (1.2, 0.0, z), (0, 0, 0, 1)), log_time=at
        )
    for k in range(101):
        ns = T0 + k * 10_000_000
        log.command(ns)
        log.state(ns)
        if k % 10 == 0:
            log.cloud(ns, frame="camera", xyz=np.array([[-0.6, 0.1, -1.0]]), label=np.array([3]))
    return log.finish()


class _BombZstd:
    """Stands in for zstandard in mcap's writer: the 5th chunk becomes 1 GiB of zeros.

    The chunk record keeps its true (small) uncompressed size and CRC, so its index matches;
    only its data inflates far beyond the declared size.
    """

    def __init__(self) -> None:
        self.calls = 0

    def compress(self, data: bytes) -> bytes:
        self.calls += 1
        if self.calls != 5:
            return zstandard.compress(data)
        cobj = zstandard.ZstdCompressor(level=1).compressobj()
        piece = bytes(1 << 20)
        return b"".join(cobj.compress(piece) for _ in range(1024)) + cobj.flush()


def bomb_log(path: Path, roslog: type) -> Path:
    real = mcap.writer.zstandard
    mcap.writer.zstandard = _BombZstd()  # type: ignore[assignment]
    try:
        return _events_log(path, roslog, lambda log, k, ns: log.state(ns))
    finally:
        mcap.writer.zstandard = real


def far_point_violation_log(path: Path, cell: Path) -> Path:
    """Calibrated violations (utilisation 1.5) whose float64 clouds also hold a point at 1e160 m."""
    import audit.calibrated as cal

    from ssmcheck.config import load_config
    from ssmcheck.robot import RobotModel

    cfg = load_config(cell)
    u0 = cal.reference_utilisation(cfg, RobotModel.from_config(cfg))
    real = cal.cloud_msg

    def with_far_point(ns, frame, xyz, labels, **kw):
        xyz = np.vstack([xyz, [[1e160, 0.0, 0.0], [0.0, 1.7e308, 0.0]]])
        return real(ns, frame, xyz, np.concatenate([labels, [3, 3]]), xyz_type=8)

    cal.cloud_msg = with_far_point
    try:
        cal.write_calibrated_log(path, [0.4, 1.5, 0.6, 1.5, 0.3], u0)
    finally:
        cal.cloud_msg = real
    return path
