"""Test logs written as `ros2 bag record` writes them: mcap-ros2-support's writer, CDR,
message definitions as concatenated .msg text with rosbag2's "MSG: " separators."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap_ros2.writer import Writer

SEP = "=" * 80 + "\n"
HEADER = (
    "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
    + SEP
    + "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
)
JOINT_STATE_DEF = (
    "# measured joint state\nstd_msgs/Header header\n\nstring[] name\nfloat64[] position\n"
    "float64[] velocity\nfloat64[] effort\n" + SEP + HEADER
)
POINT_CLOUD2_DEF = (
    "std_msgs/Header header\nuint32 height\nuint32 width\nPointField[] fields\n"
    "bool    is_bigendian\nuint32  point_step\nuint32  row_step\nuint8[] data\n"
    "bool is_dense\n"
    + SEP
    + HEADER
    + SEP
    + "MSG: sensor_msgs/PointField\nuint8 INT8    = 1\nuint8 UINT8   = 2\nuint8 INT16   = 3\n"
    "uint8 UINT16  = 4\nuint8 INT32   = 5\nuint8 UINT32  = 6\nuint8 FLOAT32 = 7\n"
    "uint8 FLOAT64 = 8\nstring name\nuint32 offset\nuint8  datatype\nuint32 count\n"
)
TF_DEF = (
    "geometry_msgs/TransformStamped[] transforms\n"
    + SEP
    + "MSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\n"
    "Transform transform\n"
    + SEP
    + HEADER
    + SEP
    + "MSG: geometry_msgs/Transform\nVector3 translation\nQuaternion rotation\n"
    + SEP
    + "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
    + SEP
    + "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
)
FLOAT64_DEF = "float64 data\n"

PANDA = [f"panda_joint{i}" for i in range(1, 8)]
UR5 = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
]
T0 = 1_700_000_000_000_000_000  # [ns] first stamp


def traj(t: float, n: int) -> np.ndarray:
    """Analytic joint trajectory q(t) [rad]."""
    i = np.arange(n)
    return 0.3 * (1 + i / n) * np.sin(0.8 * (i + 1) * t + 0.4 * i)


def traj_d(t: float, n: int) -> np.ndarray:
    """dq/dt [rad/s] of traj."""
    i = np.arange(n)
    return 0.3 * (1 + i / n) * 0.8 * (i + 1) * np.cos(0.8 * (i + 1) * t + 0.4 * i)


def stamp(ns: int) -> dict:
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def cloud_msg(
    ns: int,
    frame: str,
    xyz: np.ndarray,
    label: np.ndarray,
    *,
    xyz_type: int = 7,
    label_type: int = 4,
    big_endian: bool = False,
    row_pad: int = 0,
    height: int = 1,
) -> dict:
    """A PointCloud2 message dict with fields x, y, z (xyz_type) and label (label_type)."""
    fdt = {7: "f4", 8: "f8"}[xyz_type]
    ldt = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4"}[label_type]
    order = ">" if big_endian else "<"
    fsize, lsize = np.dtype(fdt).itemsize, np.dtype(ldt).itemsize
    point_step = 3 * fsize + lsize + 3  # 3 bytes of padding per point
    dt = np.dtype(
        {
            "names": ["x", "y", "z", "label"],
            "formats": [order + fdt] * 3 + [order + ldt],
            "offsets": [0, fsize, 2 * fsize, 3 * fsize],
            "itemsize": point_step,
        }
    )
    n = len(xyz)
    width = n // height if n else 0
    arr = np.zeros(n, dtype=dt)
    if n:
        arr["x"], arr["y"], arr["z"], arr["label"] = xyz[:, 0], xyz[:, 1], xyz[:, 2], label
    rows = arr.tobytes()
    row_bytes = width * point_step
    data = (
        b"".join(rows[r * row_bytes : (r + 1) * row_bytes] + b"\xee" * row_pad for r in range(height))
        if n
        else b""
    )
    fields = [{"name": a, "offset": i * fsize, "datatype": xyz_type, "count": 1} for i, a in enumerate("xyz")]
    fields.append({"name": "label", "offset": 3 * fsize, "datatype": label_type, "count": 1})
    return {
        "header": {"stamp": stamp(ns), "frame_id": frame},
        "height": height if n else 1,
        "width": width,
        "fields": fields,
        "is_bigendian": big_endian,
        "point_step": point_step,
        "row_step": row_bytes + row_pad,
        "data": data,
        "is_dense": False,
    }


def quat_about_y(angle: float) -> tuple[float, float, float, float]:
    return (0.0, math.sin(angle / 2), 0.0, math.cos(angle / 2))


def tf_msg(parent: str, child: str, translation: Sequence[float], quat: Sequence[float]) -> dict:
    return {
        "transforms": [
            {
                "header": {"stamp": stamp(0), "frame_id": parent},
                "child_frame_id": child,
                "transform": {
                    "translation": dict(zip("xyz", map(float, translation))),
                    "rotation": dict(zip("xyzw", map(float, quat))),
                },
            }
        ]
    }


def human_points(t: float, k: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """Points of a 'human' near the robot [m] in the base frame, labels 0 and 3."""
    rng = np.random.default_rng(int(t * 1000) % 2**32)
    xyz = np.array([0.6, 0.1 * math.sin(t), 0.5]) + 0.1 * rng.standard_normal((k, 3))
    label = np.where(np.arange(k) % 2, 3, 0)
    return xyz, label


@dataclass
class Spec:
    """What a test log holds. Times are seconds from T0."""

    names: list[str] = field(default_factory=lambda: list(PANDA))
    duration: float = 3.0
    state_rate: float = 100.0
    cloud_rate: float = 10.0
    command: bool = True
    command_stop: float | None = None  # commands stop at this time
    state_gap: tuple[float, float] | None = None
    cloud_gap: tuple[float, float] | None = None
    nan_state_at: float | None = None  # one state around this time has NaN
    nan_points: int = 0  # per cloud
    camera_frame: str | None = None  # clouds written in this frame with a /tf_static to base
    cam_translation: tuple[float, float, float] = (1.2, -0.3, 1.5)
    cam_quat: tuple[float, float, float, float] = quat_about_y(0.7)
    base: str = "panda_link0"
    cloud_latency: float = 0.03  # log time - stamp for clouds [s]
    label_override: int | None = None
    velocity: bool = True
    cloud_kwargs: dict = field(default_factory=dict)


def to_frame(xyz: np.ndarray, translation, quat) -> np.ndarray:
    """Base-frame points -> camera-frame points for a camera pose (translation, quat) in base."""
    from ssmcheck.config import transform_matrix

    m = transform_matrix(translation, quat)
    return (xyz - m[:3, 3]) @ m[:3, :3]


def write_log(
    path: Path | str,
    spec: Spec,
    writer: Writer | None = None,
    window: tuple[float, float] | None = None,
    compression: str = "zstd",
) -> Path:
    """Write the spec's messages (those with stamps inside `window`, default all) to `path`."""
    path = Path(path)
    own = writer is None
    if own:
        from mcap.writer import CompressionType

        writer = Writer(str(path), chunk_size=64 * 1024, compression=CompressionType[compression.upper()])
    js = writer.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_DEF)
    pc = writer.register_msgdef("sensor_msgs/msg/PointCloud2", POINT_CLOUD2_DEF)
    tf = writer.register_msgdef("tf2_msgs/msg/TFMessage", TF_DEF)
    lo, hi = window if window else (-1.0, spec.duration + 1)
    n = len(spec.names)
    if spec.camera_frame:
        writer.write_message(
            "/tf_static",
            tf,
            tf_msg(spec.base, spec.camera_frame, spec.cam_translation, spec.cam_quat),
            log_time=T0 + int(lo * 1e9) if lo > 0 else T0,
        )
    events: list[tuple[int, Callable[[], None]]] = []
    for k in range(int(spec.duration * spec.state_rate) + 1):
        t = k / spec.state_rate
        if spec.state_gap and spec.state_gap[0] < t < spec.state_gap[1]:
            continue
        if not lo <= t < hi:
            continue
        q = traj(t, n)
        if spec.nan_state_at is not None and abs(t - spec.nan_state_at) < 0.5 / spec.state_rate:
            q = q.copy()
            q[2] = math.nan
        ns = T0 + round(t * 1e9)
        msg = {
            "header": {"stamp": stamp(ns), "frame_id": ""},
            "name": spec.names,
            "position": list(q),
            "velocity": list(traj_d(t, n)) if spec.velocity else [],
            "effort": [],
        }
        events.append(
            (
                ns + 1_000_000,
                lambda m=msg, ln=ns + 1_000_000: writer.write_message("/joint_states", js, m, log_time=ln),
            )
        )
        if spec.command and (spec.command_stop is None or t < spec.command_stop):
            cmd = {
                "header": {"stamp": stamp(ns), "frame_id": ""},
                "name": spec.names,
                "position": [],
                "velocity": list(traj_d(t, n)),
                "effort": [],
            }
            events.append(
                (
                    ns + 500_000,
                    lambda m=cmd, ln=ns + 500_000: writer.write_message("/joint_command", js, m, log_time=ln),
                )
            )
    for k in range(int(spec.duration * spec.cloud_rate) + 1):
        t = k / spec.cloud_rate
        if spec.cloud_gap and spec.cloud_gap[0] < t < spec.cloud_gap[1]:
            continue
        if not lo <= t < hi:
            continue
        xyz, label = human_points(t)
        if spec.label_override is not None:
            label = np.full(len(label), spec.label_override)
        if spec.nan_points:
            xyz = xyz.copy()
            xyz[: spec.nan_points] = math.nan
        frame = spec.base
        if spec.camera_frame:
            xyz, frame = to_frame(xyz, spec.cam_translation, spec.cam_quat), spec.camera_frame
        ns = T0 + round(t * 1e9)
        msg = cloud_msg(ns, frame, xyz, label, **spec.cloud_kwargs)
        ln = ns + round(spec.cloud_latency * 1e9)
        events.append((ln, lambda m=msg, ln=ln: writer.write_message("/human/points", pc, m, log_time=ln)))
    for _, write in sorted(events, key=lambda e: e[0]):
        write()
    if own:
        writer.finish()
    return path


def cell(
    tmp: Path | None = None,
    *,
    command: bool = True,
    names: Sequence[str] = PANDA,
    base: str = "panda_link0",
    extra: dict | None = None,
    safety: dict | None = None,
):
    """A CellConfig for the test logs."""
    from ssmcheck.config import parse_config

    data = {
        "robot": {"builtin": "panda" if names[0].startswith("panda") else "ur5", "base_frame": base},
        "topics": {"joint_states": "/joint_states", "human_cloud": "/human/points"},
        "safety": {"stopping_time": 0.25, **(safety or {})},
        "labels": {"0": "skull_forehead", "3": "upper_arm"},
    }
    if command:
        data["topics"]["joint_command"] = "/joint_command"
    for k, v in (extra or {}).items():
        data.setdefault(k, {}).update(v)
    return parse_config(data, None)
