"""Deterministic generator of ROS 2 MCAP logs for the validation suite (no dependency on tests/).

Logs are written as `ros2 bag record` writes them: mcap-ros2-support's writer, CDR, message
definitions as concatenated .msg text. A `LogPlan` says which messages go at which stamps; the
trajectory, the velocities and the clouds come from callables so that each case knows exactly
what the log holds (its ground truth).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from mcap.writer import CompressionType
from mcap_ros2.writer import Writer

SEP = "=" * 80 + "\n"
_HEADER = (
    "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
    + SEP
    + "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
)
JOINT_STATE_DEF = (
    "std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
    "float64[] effort\n" + SEP + _HEADER
)
POINT_CLOUD2_DEF = (
    "std_msgs/Header header\nuint32 height\nuint32 width\nPointField[] fields\n"
    "bool    is_bigendian\nuint32  point_step\nuint32  row_step\nuint8[] data\nbool is_dense\n"
    + SEP
    + _HEADER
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
    + _HEADER
    + SEP
    + "MSG: geometry_msgs/Transform\nVector3 translation\nQuaternion rotation\n"
    + SEP
    + "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
    + SEP
    + "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
)

ARRAY_DEF = (
    "MultiArrayLayout layout\nfloat64[] data\n"
    + SEP
    + "MSG: std_msgs/MultiArrayLayout\nMultiArrayDimension[] dim\nuint32 data_offset\n"
    + SEP
    + "MSG: std_msgs/MultiArrayDimension\nstring label\nuint32 size\nuint32 stride\n"
)

T0 = 1_700_000_000_000_000_000  #: [ns] stamp of the first message of every generated log
CHUNK = 8 * 1024  #: [bytes] small chunks: a 2 s log has many, so damage hits one of several

#: q(t) [rad] or qd(t) [rad/s] of every joint at t [s] since T0
Trajectory = Callable[[float], np.ndarray]
#: the cloud at t [s]: points (n, 3) [m] in `frame` and their label ids (n,)
CloudAt = Callable[[float], tuple[np.ndarray, np.ndarray]]


class StaticTransform(NamedTuple):
    """A /tf_static entry: the pose of `child` in `parent` (translation [m], quaternion xyzw)."""

    parent: str
    child: str
    translation: tuple[float, float, float]
    rotation_xyzw: tuple[float, float, float, float]


@dataclass(frozen=True)
class LogPlan:
    """What one generated log holds; rates in Hz, times in s since T0."""

    joints: Sequence[str]
    q: Trajectory
    qd: Trajectory
    cloud: CloudAt
    duration: float = 1.0
    state_rate: int = 100
    cloud_rate: int = 10
    command: bool = True
    state_velocity: bool = True
    frame: str = "base"
    float64_cloud: bool = True
    #: stamps [s] of states / commands / clouds to leave out (a gap, a dropout)
    skip_state: Callable[[float], bool] = field(default=lambda t: False)
    skip_command: Callable[[float], bool] = field(default=lambda t: False)
    skip_cloud: Callable[[float], bool] = field(default=lambda t: False)
    #: extra clouds (t [s], points (n, 3) [m], labels (n,)), e.g. a second cloud on one stamp
    extra_clouds: Sequence[tuple[float, np.ndarray, np.ndarray]] = ()
    #: register the cloud topic even when no cloud is written (a recording without any cycle)
    cloud_channel: bool = False
    static_tf: StaticTransform | None = None
    #: a second /tf_static pose of the same child at 0.5 s (a transform that changes)
    static_tf_change: StaticTransform | None = None
    #: the commanded velocity [rad/s] when it differs from qd (a spiked command)
    command_qd: Trajectory | None = None
    #: commands as std_msgs/Float64MultiArray (joints in `joints` order) instead of JointState
    command_array: bool = False
    #: one JointState message per joint at every state stamp (partial messages)
    split_states: bool = False
    #: clouds without a label field; clouds whose y field overlaps x
    labelled: bool = True
    overlap_fields: bool = False

    def state_times(self) -> list[float]:
        n = round(self.duration * self.state_rate)
        return [k / self.state_rate for k in range(n + 1)]

    def cloud_times(self) -> list[float]:
        n = round(self.duration * self.cloud_rate)
        return [k / self.cloud_rate for k in range(n + 1) if not self.skip_cloud(k / self.cloud_rate)]


def stamp_ns(t: float) -> int:
    """The header stamp [ns] of time t [s] since T0 (rounded to the nanosecond)."""
    return T0 + round(t * 1e9)


def _stamp(ns: int) -> dict:
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def cloud_msg(
    ns: int,
    frame: str,
    xyz: np.ndarray,
    label: np.ndarray,
    *,
    float64: bool = True,
    labelled: bool = True,
    overlap: bool = False,
) -> dict:
    """A PointCloud2 message: fields x, y, z (float64 or float32) and label (uint16), 2 pad bytes;
    without the label field when not `labelled`; y declared at x's offset when `overlap`."""
    fdt = "<f8" if float64 else "<f4"
    fsize = 8 if float64 else 4
    step = 3 * fsize + 4
    dt = np.dtype(
        {
            "names": ["x", "y", "z", "label"],
            "formats": [fdt] * 3 + ["<u2"],
            "offsets": [0, fsize, 2 * fsize, 3 * fsize],
            "itemsize": step,
        }
    )
    arr = np.zeros(len(xyz), dtype=dt)
    if len(xyz):
        arr["x"], arr["y"], arr["z"], arr["label"] = xyz[:, 0], xyz[:, 1], xyz[:, 2], label
    fields = [
        {"name": a, "offset": i * fsize, "datatype": 8 if float64 else 7, "count": 1}
        for i, a in enumerate("xyz")
    ]
    if labelled:
        fields.append({"name": "label", "offset": 3 * fsize, "datatype": 4, "count": 1})
    if overlap:
        fields[1]["offset"] = 0
    return {
        "header": {"stamp": _stamp(ns), "frame_id": frame},
        "height": 1,
        "width": len(xyz),
        "fields": fields,
        "is_bigendian": False,
        "point_step": step,
        "row_step": step * len(xyz),
        "data": arr.tobytes(),
        "is_dense": True,
    }


def _joint_msg(
    ns: int, names: Sequence[str], q: Sequence[float] | np.ndarray, qd: Sequence[float] | np.ndarray
) -> dict:
    return {
        "header": {"stamp": _stamp(ns), "frame_id": ""},
        "name": list(names),
        "position": [float(x) for x in q],
        "velocity": [float(x) for x in qd],
        "effort": [],
    }


class _Event(NamedTuple):
    """One message to write: log time [ns], tie-break order, topic, schema, message."""

    log_time: int
    order: int
    topic: str
    schema: Any
    msg: dict


def _tf_event(tf: Any, static_tf: StaticTransform, at_ns: int = T0) -> _Event:
    transform = {
        "header": {"stamp": _stamp(at_ns), "frame_id": static_tf.parent},
        "child_frame_id": static_tf.child,
        "transform": {
            "translation": dict(zip("xyz", static_tf.translation, strict=True)),
            "rotation": dict(zip("xyzw", static_tf.rotation_xyzw, strict=True)),
        },
    }
    return _Event(at_ns, 0, "/tf_static", tf, {"transforms": [transform]})


def _array_msg(qd: np.ndarray) -> dict:
    return {"layout": {"dim": [], "data_offset": 0}, "data": [float(x) for x in qd]}


def _state_events(plan: LogPlan, js: Any, ns: int, t: float) -> list[_Event]:
    """The joint state(s) at t: one message, or one per joint (split_states)."""
    q, qd = plan.q(t), plan.qd(t)
    vel = qd if plan.state_velocity else np.array([])
    if not plan.split_states:
        return [_Event(ns + 1_000_000, 2, "/joint_states", js, _joint_msg(ns, plan.joints, q, vel))]
    return [
        _Event(ns + 1_000_000 + k, 2, "/joint_states", js, _joint_msg(ns, [j], q[k : k + 1], vel[k : k + 1]))
        for k, j in enumerate(plan.joints)
    ]


def write_log(path: Path, plan: LogPlan, *, compression: str = "none") -> Path:
    """Write the plan's log; every message's log time is its stamp plus a small, fixed delay."""
    writer = Writer(str(path), chunk_size=CHUNK, compression=CompressionType[compression.upper()])
    js = writer.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_DEF)
    pc = writer.register_msgdef("sensor_msgs/msg/PointCloud2", POINT_CLOUD2_DEF)
    events: list[_Event] = []
    if plan.static_tf is not None:
        tf = writer.register_msgdef("tf2_msgs/msg/TFMessage", TF_DEF)
        events.append(_tf_event(tf, plan.static_tf))
        if plan.static_tf_change is not None:
            events.append(_tf_event(tf, plan.static_tf_change, stamp_ns(0.5)))
    arr = writer.register_msgdef("std_msgs/msg/Float64MultiArray", ARRAY_DEF) if plan.command_array else None
    for t in plan.state_times():
        ns = stamp_ns(t)
        if plan.command and not plan.skip_command(t):
            cqd = (plan.command_qd or plan.qd)(t)
            if arr is not None:
                events.append(_Event(ns + 500_000, 1, "/joint_command", arr, _array_msg(cqd)))
            else:
                events.append(
                    _Event(ns + 500_000, 1, "/joint_command", js, _joint_msg(ns, plan.joints, [], cqd))
                )
        if not plan.skip_state(t):
            events += _state_events(plan, js, ns, t)
    clouds = [(t, *plan.cloud(t)) for t in plan.cloud_times()] + list(plan.extra_clouds)
    for t, xyz, label in clouds:
        ns = stamp_ns(t)
        points = np.asarray(xyz, float).reshape(-1, 3)
        msg = cloud_msg(
            ns,
            plan.frame,
            points,
            np.asarray(label),
            float64=plan.float64_cloud,
            labelled=plan.labelled,
            overlap=plan.overlap_fields,
        )
        events.append(_Event(ns + 2_000_000, 3, "/human/points", pc, msg))
    if plan.cloud_channel and not clouds:
        # mcap-ros2-support opens a channel only with a first message; its MCAP writer can
        # register one alone (the attribute is stable in the pinned 0.6 series)
        writer._writer.register_channel(topic="/human/points", message_encoding="cdr", schema_id=pc.id)
    for ev in sorted(events, key=lambda e: (e.log_time, e.order)):
        writer.write_message(ev.topic, ev.schema, ev.msg, log_time=ev.log_time)
    writer.finish()
    return path
