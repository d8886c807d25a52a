"""Which ROS 2 message definitions the fast CDR decoders of logs.fastcdr match, exactly.

A channel's definition text is parsed (mcap-ros2-support's parser) and its wire structure
compared with the known shapes of JointState, PointCloud2 and Float64; a decoder is returned
only on an exact match (anything else keeps the dynamic decoder). FLOAT64_ARRAY_SHAPE: the
standard std_msgs/msg/Float64MultiArray (logs.joint_blocks decodes those in bulk). Imports
logs.fastcdr only.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

from .fastcdr import MAX_NESTING, JointStateDecoder, decode_float64, decode_point_cloud2

# ---------------------------------------------------------------------- message definitions


def _p(t: str, array: bool = False) -> tuple:
    return (t, array, None, False, None)


def _header(sec: str) -> tuple:
    time = (("sec", _p(sec)), ("nanosec", _p("uint32")))
    return (("stamp", (time, False, None, False, None)), ("frame_id", _p("string")))


_POINT_FIELD = (
    ("name", _p("string")),
    ("offset", _p("uint32")),
    ("datatype", _p("uint8")),
    ("count", _p("uint32")),
)


_DIMENSION = (("label", _p("string")), ("size", _p("uint32")), ("stride", _p("uint32")))
_ARRAY_LAYOUT = (("dim", (_DIMENSION, True, None, False, None)), ("data_offset", _p("uint32")))
FLOAT64_ARRAY_SHAPE = (("layout", (_ARRAY_LAYOUT, False, None, False, None)), ("data", _p("float64", True)))


def _joint_shape(sec: str) -> tuple:
    return (
        ("header", (_header(sec), False, None, False, None)),
        ("name", _p("string", True)),
        ("position", _p("float64", True)),
        ("velocity", _p("float64", True)),
        ("effort", _p("float64", True)),
    )


def _cloud_shape(sec: str) -> tuple:
    return (
        ("header", (_header(sec), False, None, False, None)),
        ("height", _p("uint32")),
        ("width", _p("uint32")),
        ("fields", (_POINT_FIELD, True, None, False, None)),
        ("is_bigendian", _p("bool")),
        ("point_step", _p("uint32")),
        ("row_step", _p("uint32")),
        ("data", _p("uint8", True)),
        ("is_dense", _p("bool")),
    )


def _shapes() -> dict[str, dict[tuple, Callable[[], Callable[[bytes], Any]]]]:
    """schema name -> {wire structure: factory of a decoder (one per channel)}."""
    joint: dict[tuple, Callable[[], Callable[[bytes], Any]]] = {}
    cloud: dict[tuple, Callable[[], Callable[[bytes], Any]]] = {}
    for sec, signed in (("int32", True), ("uint32", False)):  # uint32: the parser's built-in Time
        joint[_joint_shape(sec)] = partial(JointStateDecoder, signed)
        cloud[_cloud_shape(sec)] = partial(partial, decode_point_cloud2, signed_sec=signed)
    return {
        "sensor_msgs/msg/JointState": joint,
        "sensor_msgs/msg/PointCloud2": cloud,
        "std_msgs/msg/Float64": {(("data", _p("float64")),): lambda: decode_float64},
    }


SHAPES = _shapes()


def _msgdefs(schema_name: str, text: str) -> dict[str, Any]:
    """The definitions mcap-ros2-support's generate_dynamic builds from this schema text."""
    from mcap_ros2._dynamic import TimeDefinition, _for_each_msgdef

    defs: dict[str, Any] = {
        "builtin_interfaces/Time": TimeDefinition,
        "builtin_interfaces/Duration": TimeDefinition,
    }

    def add(name: str, short: str, msgdef: Any) -> None:
        defs[name] = defs[short] = msgdef

    _for_each_msgdef(schema_name, text, add)
    return defs


def _shape(msgdef: Any, defs: dict[str, Any], depth: int = 0) -> tuple:
    """The wire structure of a definition: ((field name, type form), ...), nested resolved."""
    if depth > MAX_NESTING:
        raise ValueError("message definition nested too deeply")
    out = []
    for f in msgdef.fields:
        t = f.type
        if t.is_primitive_type():
            out.append((f.name, (t.type, t.is_array, t.array_size, t.is_upper_bound, t.string_upper_bound)))
        else:
            nested = defs[f"{t.pkg_name}/{t.type}"]
            out.append(
                (f.name, (_shape(nested, defs, depth + 1), t.is_array, t.array_size, t.is_upper_bound, None))
            )
    return tuple(out)


def decoder_for(schema_name: str, schema_text: str) -> Callable[[bytes], Any] | None:
    """A fast decoder when the definition has exactly the standard structure, else None.

    The text is parsed once (per channel) as mcap-ros2-support parses it; anything unexpected
    (extra or reordered fields, bounded arrays, a parse error) gives None: use the dynamic decoder.
    """
    known = SHAPES.get(schema_name)
    if known is None:
        return None
    shape = wire_shape(schema_name, schema_text)
    make = known.get(shape) if shape is not None else None
    return make() if make is not None else None


def wire_shape(schema_name: str, schema_text: str) -> tuple | None:
    """The wire structure of a definition as mcap-ros2-support parses it (None: it does not)."""
    try:
        defs = _msgdefs(schema_name, schema_text)
        return _shape(defs[schema_name], defs)
    except Exception:  # noqa: BLE001 - any parse problem: the dynamic decoder reports it
        return None
