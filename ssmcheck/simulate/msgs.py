"""ROS 2 message definitions (as rosbag2 stores them) and dict builders for the simulator.

rosbag2's MCAP storage stores each schema as the message's .msg text followed by every
dependency, each introduced by a line of 80 '=' and ``MSG: pkg/Type``. mcap-ros2-support
encodes plain dicts against those definitions (CDR).
"""

from __future__ import annotations

import numpy as np

SEPARATOR = "=" * 80

_TIME = "int32 sec\nuint32 nanosec\n"
_HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"
_POINT_FIELD = (
    "uint8 INT8    = 1\nuint8 UINT8   = 2\nuint8 INT16   = 3\nuint8 UINT16  = 4\n"
    "uint8 INT32   = 5\nuint8 UINT32  = 6\nuint8 FLOAT32 = 7\nuint8 FLOAT64 = 8\n"
    "string name\nuint32 offset\nuint8  datatype\nuint32 count\n"
)
_VECTOR3 = "float64 x\nfloat64 y\nfloat64 z\n"
_QUATERNION = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
_TRANSFORM = "Vector3 translation\nQuaternion rotation\n"
_TRANSFORM_STAMPED = "std_msgs/Header header\nstring child_frame_id\nTransform transform\n"

_DEPS = {
    "builtin_interfaces/Time": _TIME,
    "std_msgs/Header": _HEADER,
    "sensor_msgs/PointField": _POINT_FIELD,
    "geometry_msgs/TransformStamped": _TRANSFORM_STAMPED,
    "geometry_msgs/Transform": _TRANSFORM,
    "geometry_msgs/Vector3": _VECTOR3,
    "geometry_msgs/Quaternion": _QUATERNION,
}


def _definition(main: str, deps: list[str]) -> str:
    parts = [main]
    for name in deps:
        parts.append(f"{SEPARATOR}\nMSG: {name}\n{_DEPS[name]}")
    return "\n".join(parts)


JOINT_STATE = (
    "sensor_msgs/msg/JointState",
    _definition(
        "std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
        ["std_msgs/Header", "builtin_interfaces/Time"],
    ),
)
POINT_CLOUD2 = (
    "sensor_msgs/msg/PointCloud2",
    _definition(
        "std_msgs/Header header\n\nuint32 height\nuint32 width\n\nPointField[] fields\n\n"
        "bool    is_bigendian\nuint32  point_step\nuint32  row_step\nuint8[] data\n\nbool is_dense\n",
        ["std_msgs/Header", "builtin_interfaces/Time", "sensor_msgs/PointField"],
    ),
)
TF_MESSAGE = (
    "tf2_msgs/msg/TFMessage",
    _definition(
        "geometry_msgs/TransformStamped[] transforms\n",
        [
            "geometry_msgs/TransformStamped",
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/Transform",
            "geometry_msgs/Vector3",
            "geometry_msgs/Quaternion",
        ],
    ),
)
FLOAT64 = ("std_msgs/msg/Float64", "float64 data\n")

FLOAT32, UINT8 = 7, 2
#: The cloud's point layout: x, y, z FLOAT32 and a UINT8 label, 13 bytes per point.
CLOUD_DTYPE = np.dtype(
    {
        "names": ["x", "y", "z", "label"],
        "formats": ["<f4", "<f4", "<f4", "u1"],
        "offsets": [0, 4, 8, 12],
        "itemsize": 13,
    }
)


def stamp(ns: int) -> dict:
    """builtin_interfaces/Time from integer nanoseconds."""
    return {"sec": int(ns // 1_000_000_000), "nanosec": int(ns % 1_000_000_000)}


def header(ns: int, frame_id: str) -> dict:
    """std_msgs/Header."""
    return {"stamp": stamp(ns), "frame_id": frame_id}


def joint_state(ns: int, names: list[str], position: np.ndarray, velocity: np.ndarray) -> dict:
    """sensor_msgs/JointState [rad, rad/s] with an empty effort list."""
    return {
        "header": header(ns, ""),
        "name": list(names),
        "position": [float(v) for v in position],
        "velocity": [float(v) for v in velocity],
        "effort": [],
    }


def point_cloud(ns: int, frame_id: str, xyz: np.ndarray, label: np.ndarray) -> dict:
    """Unorganised sensor_msgs/PointCloud2 with fields x, y, z (FLOAT32) and label (UINT8)."""
    data = np.zeros(len(xyz), dtype=CLOUD_DTYPE)
    data["x"], data["y"], data["z"] = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    data["label"] = label
    fields = [
        {"name": n, "offset": o, "datatype": FLOAT32, "count": 1} for n, o in (("x", 0), ("y", 4), ("z", 8))
    ]
    fields.append({"name": "label", "offset": 12, "datatype": UINT8, "count": 1})
    return {
        "header": header(ns, frame_id),
        "height": 1,
        "width": int(len(xyz)),
        "fields": fields,
        "is_bigendian": False,
        "point_step": CLOUD_DTYPE.itemsize,
        "row_step": CLOUD_DTYPE.itemsize * int(len(xyz)),
        "data": data.tobytes(),
        "is_dense": True,
    }


def tf_message(ns: int, parent: str, child: str, translation: np.ndarray, quat_xyzw: np.ndarray) -> dict:
    """tf2_msgs/TFMessage with one transform: pose of `child` in `parent` [m, quaternion]."""
    tx, ty, tz = (float(v) for v in translation)
    qx, qy, qz, qw = (float(v) for v in quat_xyzw)
    return {
        "transforms": [
            {
                "header": header(ns, parent),
                "child_frame_id": child,
                "transform": {
                    "translation": {"x": tx, "y": ty, "z": tz},
                    "rotation": {"x": qx, "y": qy, "z": qz, "w": qw},
                },
            }
        ]
    }


def float64(value: float) -> dict:
    """std_msgs/Float64."""
    return {"data": float(value)}
