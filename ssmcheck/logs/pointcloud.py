"""Point clouds to numpy without per-point Python: ROS 2 PointCloud2 and foxglove.PointCloud.

The packed point buffer is viewed through a structured dtype (field names, offsets and
types, itemsize = point step) with row strides; nothing is allocated before the buffer
length has been checked against width * height * point_step (and row_step). Fields that
overlap or run past point_step are an input error (x, y and z all at offset 0 would read as
data). A finite point farther than MAX_RANGE_M from the cloud frame's origin is set to NaN,
so it is dropped and counted like a non-finite one (CONTRACT §3): 1e160 m would otherwise
overflow into inf / NaN in the squared distances of the checks.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config import STRICTEST, CellConfig
from ..errors import InputError
from .decode import Decoders, frame_name, header_stamp
from .source import RawMessage

#: ROS sensor_msgs/PointField datatypes -> numpy type codes.
ROS_TYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
#: foxglove PackedElementField.NumericType -> numpy type codes (numbering differs from ROS).
FOXGLOVE_TYPES = {1: "u1", 2: "i1", 3: "u2", 4: "i2", 5: "u4", 6: "i4", 7: "f4", 8: "f8"}
AXES = ("x", "y", "z")
#: Points farther than this from the cloud frame's origin are dropped [m].
MAX_RANGE_M = 1000.0


@dataclass
class CloudData:
    """A decoded cloud: stamp [ns], frame, xyz (N, 3) float64 [m] in that frame, labels (N,)."""

    stamp_ns: int
    frame_id: str
    xyz: np.ndarray
    label: np.ndarray | None


@dataclass(frozen=True)
class Layout:
    """Field name -> (byte offset, numpy type code) plus the point / row geometry [bytes]."""

    fields: dict[str, tuple[int, str]]
    point_step: int
    width: int
    height: int
    row_step: int
    big_endian: bool


def decode_cloud(dec: Decoders, msg: RawMessage) -> CloudData:
    """Decode a PointCloud2 (CDR) or foxglove.PointCloud (protobuf) message."""
    if msg.channel.message_encoding == "protobuf":
        return _foxglove(dec, msg)
    m = dec.cdr(msg)
    fields = _ros_fields(dec, msg, m.fields)
    layout = Layout(
        fields, int(m.point_step), int(m.width), int(m.height), int(m.row_step), bool(m.is_bigendian)
    )
    xyz, label = unpack(dec, msg, layout, bytes_of(m.data))
    return CloudData(header_stamp(m.header, msg.log_time), frame_name(m.header.frame_id), xyz, label)


def bytes_of(data: Any) -> bytes | bytearray | memoryview:
    """The uint8[] payload as bytes (mcap-ros2-support gives bytes; be lenient with lists)."""
    return bytes(data) if not isinstance(data, bytes) else data


def _ros_fields(dec: Decoders, msg: RawMessage, fields: Sequence[Any]) -> dict[str, tuple[int, str]]:
    out: dict[str, tuple[int, str]] = {}
    spans = []
    for f in fields:
        size = np.dtype(ROS_TYPES[int(f.datatype)]).itemsize if int(f.datatype) in ROS_TYPES else 0
        spans.append((str(f.name), int(f.offset), size * max(int(f.count), 1)))
        if f.name not in AXES + ("label",):
            continue
        code = ROS_TYPES.get(int(f.datatype))
        if code is None:
            raise dec.fail(msg, f"PointField {f.name!r} has unknown datatype {f.datatype}")
        if int(f.count) != 1:
            raise dec.fail(msg, f"PointField {f.name!r} has count {f.count}; only count 1 is supported")
        if f.name in out:
            raise dec.fail(msg, f"PointField {f.name!r} appears twice")
        out[f.name] = (int(f.offset), code)
    problem = _overlap(spans)
    if problem:
        raise dec.fail(msg, problem)
    return out


def _overlap(spans: Sequence[tuple[str, int, int]]) -> str | None:
    """The first two fields whose byte ranges [offset, offset + size) overlap, described."""
    ordered = sorted((o, o + n, name) for name, o, n in spans if n > 0)
    for (a0, a1, a), (b0, b1, b) in zip(ordered, ordered[1:]):
        if b0 < a1:
            return (
                f"PointFields {a!r} (bytes {a0}..{a1 - 1}) and {b!r} (bytes {b0}..{b1 - 1}) overlap: "
                "the layout is inconsistent"
            )
    return None


def _drop_far(xyz: np.ndarray) -> None:
    """Set points farther than MAX_RANGE_M [m] to NaN, in place (no overflow: inf > R^2)."""
    with np.errstate(over="ignore", invalid="ignore"):
        far = np.einsum("ij,ij->i", xyz, xyz) > MAX_RANGE_M * MAX_RANGE_M
    if far.any():
        xyz[far] = np.nan


def unpack(
    dec: Decoders, msg: RawMessage, layout: Layout, data: bytes | bytearray | memoryview
) -> tuple[np.ndarray, np.ndarray | None]:
    """(xyz (N, 3) float64, label (N,) int64 or None) from a packed buffer, checked first."""
    _check_layout(dec, msg, layout, len(data))
    n = layout.width * layout.height
    if n == 0:
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int64) if "label" in layout.fields else None
    order = ">" if layout.big_endian else "<"
    names = list(layout.fields)
    dtype = np.dtype(
        {
            "names": names,
            "formats": [order + layout.fields[k][1] for k in names],
            "offsets": [layout.fields[k][0] for k in names],
            "itemsize": layout.point_step,
        }
    )
    view = np.ndarray(
        shape=(layout.height, layout.width),
        dtype=dtype,
        buffer=data,
        strides=(layout.row_step, layout.point_step),
    )
    xyz = np.empty((n, 3), dtype=np.float64)
    for i, axis in enumerate(AXES):
        xyz[:, i] = view[axis].reshape(-1)
    label = view["label"].reshape(-1).astype(np.int64) if "label" in layout.fields else None
    _drop_far(xyz)
    return xyz, label


def _check_layout(dec: Decoders, msg: RawMessage, lay: Layout, length: int) -> None:
    missing = [a for a in AXES if a not in lay.fields]
    if missing:
        raise dec.fail(msg, f"point cloud has no field(s) {', '.join(missing)}")
    for name, (offset, code) in lay.fields.items():
        if name in AXES and code[0] != "f":
            raise dec.fail(msg, f"field {name!r} must be a float type, got {np.dtype(code).name}")
        if name == "label" and code[0] == "f":
            raise dec.fail(msg, f"field 'label' must be an integer type, got {np.dtype(code).name}")
        if offset < 0 or offset + np.dtype(code).itemsize > lay.point_step:
            raise dec.fail(msg, f"field {name!r} (offset {offset}) does not fit point_step {lay.point_step}")
    if lay.width < 0 or lay.height < 0:
        raise dec.fail(msg, "negative cloud width or height")
    if lay.width * lay.height == 0:
        if length:
            raise dec.fail(
                msg, f"cloud data has {length} bytes but width {lay.width} * height {lay.height} = 0 points"
            )
        return
    if lay.row_step < lay.width * lay.point_step:
        raise dec.fail(msg, f"row_step {lay.row_step} < width {lay.width} * point_step {lay.point_step}")
    need = (lay.height - 1) * lay.row_step + lay.width * lay.point_step
    if length < need:
        raise dec.fail(
            msg,
            f"cloud data has {length} bytes, its layout needs {need} "
            f"(width {lay.width}, height {lay.height}, point_step {lay.point_step}, "
            f"row_step {lay.row_step})",
        )


def _foxglove(dec: Decoders, msg: RawMessage) -> CloudData:
    from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud

    try:
        m = PointCloud.FromString(msg.data)
    except Exception as exc:  # noqa: BLE001 - protobuf DecodeError and friends
        raise dec.fail(msg, f"cannot decode foxglove.PointCloud: {exc}") from None
    fields: dict[str, tuple[int, str]] = {}
    spans = [
        (
            f.name,
            int(f.offset),
            np.dtype(FOXGLOVE_TYPES[int(f.type)]).itemsize if int(f.type) in FOXGLOVE_TYPES else 0,
        )
        for f in m.fields
    ]
    for f in m.fields:
        if f.name in AXES + ("label",):
            code = FOXGLOVE_TYPES.get(int(f.type))
            if code is None:
                raise dec.fail(msg, f"field {f.name!r} has unknown numeric type {f.type}")
            fields[f.name] = (int(f.offset), code)
    problem = _overlap(spans)
    if problem:
        raise dec.fail(msg, problem)
    stride = int(m.point_stride)
    if stride <= 0:
        if len(m.data):
            raise dec.fail(msg, "point_stride must be > 0")
        stride = 1
    if len(m.data) % stride:
        raise dec.fail(msg, f"data length {len(m.data)} is not a multiple of point_stride {stride}")
    width = len(m.data) // stride
    layout = Layout(fields, stride, width, 1, width * stride, False)
    xyz, label = unpack(dec, msg, layout, m.data)
    if m.HasField("pose"):
        xyz = _apply_pose(xyz, m.pose)
    stamp = m.timestamp.seconds * 1_000_000_000 + m.timestamp.nanos
    return CloudData(stamp if stamp > 0 else msg.log_time, frame_name(m.frame_id), xyz, label)


def _apply_pose(xyz: np.ndarray, pose: Any) -> np.ndarray:
    from ..config import transform_matrix

    q = pose.orientation
    quat = (q.x, q.y, q.z, q.w) if (q.x, q.y, q.z, q.w) != (0, 0, 0, 0) else (0.0, 0.0, 0.0, 1.0)
    t = transform_matrix((pose.position.x, pose.position.y, pose.position.z), quat)
    return xyz @ t[:3, :3].T + t[:3, 3]


def unlabelled_region(cfg: CellConfig, file: str, topic: str) -> int:
    """Region index for every point of a cloud without a 'label' field ([cloud] unlabelled).

    Without [cloud] unlabelled such a cloud cannot be checked: InputError.
    """
    name = cfg.cloud_unlabelled
    if name is None:
        raise InputError(
            "point cloud has no 'label' field (set [cloud] unlabelled = \"strictest\" or a region "
            "to take every point as that body region)",
            file=file,
            where=topic,
        )
    return cfg.region_names().index(cfg.strictest_region() if name == STRICTEST else name)
