"""Message decoding per role: joint states / commands, scaling, static transforms.

Supported encodings (docs/log-format.md):

- ROS 2 CDR (message_encoding "cdr", schema encoding "ros2msg") through mcap-ros2-support:
  sensor_msgs/msg/JointState, std_msgs/msg/Float64, tf2_msgs/msg/TFMessage; as the joint
  command also std_msgs/msg/Float64MultiArray (velocities in the order of
  `[topics] command_joints`, stamped with the log time: it has no header) and
  control_msgs/msg/JointTrajectoryControllerState (the `reference` point's velocities, or
  `desired` in definitions before ros2_control's Humble release).
- ssmcheck's JSON messages (message_encoding "json", schemas in schemas/messages/):
  ``ssmcheck.JointState`` {stamp_ns?, name, position, velocity?, effort?} and
  ``ssmcheck.Scaling`` {stamp_ns?, data}. ``null`` in a number array is NaN.

Every decoder returns plain values; a malformed message raises InputError naming the file
and topic. Stamps are header stamps [ns]; a zero stamp is replaced by the log time.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from mcap_ros2.decoder import DecoderFactory

from ..errors import InputError
from . import fastcdr
from .source import RawMessage

JOINT_STATE = "sensor_msgs/msg/JointState"
POINT_CLOUD2 = "sensor_msgs/msg/PointCloud2"
FLOAT64 = "std_msgs/msg/Float64"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
FLOAT64_ARRAY = "std_msgs/msg/Float64MultiArray"
JTC_STATE = "control_msgs/msg/JointTrajectoryControllerState"
FOXGLOVE_CLOUD = "foxglove.PointCloud"
JSON_JOINT_STATE = "ssmcheck.JointState"
JSON_SCALING = "ssmcheck.Scaling"

#: role -> accepted (message_encoding, schema name); a JSON channel may also be schemaless.
ACCEPTED = {
    "joint": {("cdr", JOINT_STATE), ("json", JSON_JOINT_STATE), ("json", "")},
    "command": {
        ("cdr", JOINT_STATE),
        ("json", JSON_JOINT_STATE),
        ("json", ""),
        ("cdr", FLOAT64_ARRAY),
        ("cdr", JTC_STATE),
    },
    "cloud": {("cdr", POINT_CLOUD2), ("protobuf", FOXGLOVE_CLOUD)},
    "scaling": {("cdr", FLOAT64), ("json", JSON_SCALING), ("json", "")},
    "tf": {("cdr", TF_MESSAGE)},
}


@dataclass(frozen=True)
class JointSample:
    """One JointState: stamp [ns], names, positions [rad|m], velocities [rad/s|m/s] or None."""

    stamp_ns: int
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray | None


@dataclass(frozen=True)
class StaticTransform:
    """Pose of `child` in `parent` (translation [m], quaternion x, y, z, w)."""

    parent: str
    child: str
    translation: tuple[float, float, float]
    rotation_xyzw: tuple[float, float, float, float]


def kind_of(msg_or_channel: Any, schema: Any) -> tuple[str, str]:
    """(message_encoding, schema name) of a channel ('' for a schemaless channel)."""
    return msg_or_channel.message_encoding, (schema.name if schema is not None else "")


def check_role(role: str, channel: Any, schema: Any, file: str) -> None:
    """InputError unless the channel's encoding and schema fit the role."""
    enc, name = kind_of(channel, schema)
    if (enc, name) not in ACCEPTED[role]:
        wanted = " or ".join(f"{n or 'schemaless'} ({e})" for e, n in sorted(ACCEPTED[role]))
        raise InputError(
            f"unsupported message type {name or 'schemaless'!r} with encoding {enc!r} (expected {wanted})",
            file=file,
            where=channel.topic,
        )


def frame_name(frame: str) -> str:
    """A tf frame id without a leading slash (tf2 convention)."""
    return frame[1:] if frame.startswith("/") else frame


def header_stamp(header: Any, log_time: int) -> int:
    """Header stamp [ns]; the log time when the stamp is zero (or negative)."""
    ns = int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)
    return ns if ns > 0 else log_time


class Decoders:
    """CDR decoders per file (schema ids are per file) plus the JSON and protobuf paths."""

    def __init__(self, file_names: list[str], command_joints: Sequence[str] | None = None) -> None:
        self.file_names = file_names
        self.command_joints = list(command_joints) if command_joints else None
        self._factories: dict[int, DecoderFactory] = {}
        self._cache: dict[tuple[int, int], tuple[Callable[[bytes], Any] | None, Callable[[bytes], Any]]] = {}

    def file(self, msg: RawMessage) -> str:
        return self.file_names[msg.file_index]

    def fail(self, msg: RawMessage, cause: str) -> InputError:
        return InputError(cause, file=self.file(msg), where=msg.channel.topic)

    def cdr(self, msg: RawMessage) -> Any:
        """Decode a CDR message with its file's ros2msg schema.

        Standard JointState / PointCloud2 / Float64 definitions go through fastcdr (same values;
        arrays as ndarrays, uint8[] as a memoryview); anything else, and payloads with another
        encapsulation header, through mcap-ros2-support's dynamic decoder.
        """
        fast, slow = self._decoders(msg)
        dec = fast if fast is not None and fastcdr.plain_cdr(msg.data) else slow
        try:
            return dec(msg.data)
        except Exception as exc:  # noqa: BLE001 - truncated / malformed CDR
            raise self.fail(
                msg, f"cannot decode CDR message at log time {msg.log_time}: {exc.__class__.__name__}: {exc}"
            ) from None

    def fast_decoder(self, msg: RawMessage) -> Callable[[bytes], Any] | None:
        """The fastcdr decoder of a CDR message's channel, or None (dynamic decoder only)."""
        return self._decoders(msg)[0]

    def _decoders(self, msg: RawMessage) -> tuple[Callable[[bytes], Any] | None, Callable[[bytes], Any]]:
        key = (msg.file_index, msg.channel.id)
        pair = self._cache.get(key)
        if pair is None:
            pair = self._cache[key] = self._make_decoders(msg)
        return pair

    def _make_decoders(self, msg: RawMessage) -> tuple[Callable[[bytes], Any] | None, Callable[[bytes], Any]]:
        """(fast decoder or None, dynamic decoder) of a channel; the definition is parsed once."""
        factory = self._factories.setdefault(msg.file_index, DecoderFactory())
        try:
            with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()):
                slow = factory.decoder_for(msg.channel.message_encoding, msg.schema)  # prints on bad text
                schema = msg.schema
                fast = fastcdr.decoder_for(schema.name, schema.data.decode()) if slow and schema else None
        except Exception as exc:  # noqa: BLE001 - bad message definition text
            raise self.fail(msg, f"cannot parse the message definition: {exc}") from None
        if slow is None:
            raise self.fail(msg, "no ros2msg schema for this CDR channel")
        return fast, slow

    def json(self, msg: RawMessage) -> dict:
        try:
            value = json.loads(msg.data)
        except (ValueError, UnicodeDecodeError) as exc:
            raise self.fail(msg, f"invalid JSON message at log time {msg.log_time}: {exc}") from None
        if not isinstance(value, dict):
            raise self.fail(msg, "JSON message must be an object")
        return value

    # ------------------------------------------------------------------ roles

    def joint(self, msg: RawMessage, command: bool = False) -> JointSample:
        """A joint state (or, command=True, a command: positions may be empty) as a JointSample."""
        if msg.channel.message_encoding == "json":
            return self._joint_json(msg, command)
        kind = msg.schema.name if msg.schema is not None else ""
        if kind == FLOAT64_ARRAY:
            return self._array_command(msg)
        if kind == JTC_STATE:
            return self._controller_command(msg)
        m = self.cdr(msg)
        stamp = header_stamp(m.header, msg.log_time)
        return self._joint_sample(msg, stamp, list(m.name), m.position, m.velocity, command)

    def _array_command(self, msg: RawMessage) -> JointSample:
        """A Float64MultiArray command: velocities [rad/s|m/s] of `[topics] command_joints`."""
        if self.command_joints is None:
            raise self.fail(
                msg,
                "a std_msgs/msg/Float64MultiArray command needs [topics] command_joints (its joint order)",
            )
        data = self._numbers(msg, "data", self.cdr(msg).data)
        if len(data) != len(self.command_joints):
            raise self.fail(
                msg,
                f"Float64MultiArray with {len(data)} values at log time {msg.log_time}, but "
                f"[topics] command_joints names {len(self.command_joints)} joints",
            )
        return self._joint_sample(msg, msg.log_time, self.command_joints, [], data, True)

    def _controller_command(self, msg: RawMessage) -> JointSample:
        """A JointTrajectoryControllerState: its reference (or desired) velocities."""
        m = self.cdr(msg)
        # Humble and later: `reference` (`desired` kept empty); before: `desired` only
        points = [p for p in (getattr(m, k, None) for k in ("reference", "desired")) if p is not None]
        point = next((p for p in points if len(p.velocities)), None)
        if point is None:
            raise self.fail(msg, f"controller state without reference velocities at log time {msg.log_time}")
        stamp = header_stamp(m.header, msg.log_time)
        return self._joint_sample(msg, stamp, list(m.joint_names), [], point.velocities, True)

    def _joint_json(self, msg: RawMessage, command: bool) -> JointSample:
        v = self.json(msg)
        names = v.get("name")
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise self.fail(msg, "JSON joint state needs 'name': a list of strings")
        stamp = self._json_stamp(msg, v)
        return self._joint_sample(msg, stamp, names, v.get("position", []), v.get("velocity", []), command)

    def _json_stamp(self, msg: RawMessage, v: dict) -> int:
        stamp = v.get("stamp_ns", 0)
        if isinstance(stamp, bool) or not isinstance(stamp, int) or stamp < 0:
            raise self.fail(msg, f"'stamp_ns' must be a non-negative integer [ns], got {stamp!r}")
        return stamp if stamp > 0 else msg.log_time

    def _joint_sample(
        self, msg: RawMessage, stamp: int, names: list, pos: Any, vel: Any, command: bool
    ) -> JointSample:
        position = self._numbers(msg, "position", pos if pos is not None else [])
        velocity = self._numbers(msg, "velocity", vel if vel is not None else [])
        if len(position) != len(names) and not (command and len(position) == 0):
            raise self.fail(msg, f"{len(names)} joint names but {len(position)} positions")
        if len(velocity) not in (0, len(names)):
            raise self.fail(msg, f"{len(names)} joint names but {len(velocity)} velocities")
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise self.fail(msg, f"duplicate joint names in one message: {', '.join(dup)}")
        return JointSample(stamp, tuple(names), position, velocity if len(velocity) else None)

    def _numbers(self, msg: RawMessage, key: str, values: Any) -> np.ndarray:
        if isinstance(values, np.ndarray) and values.dtype == np.float64:  # fastcdr: a buffer view
            return values.copy()
        if not isinstance(values, (list, tuple, np.ndarray)):
            raise self.fail(msg, f"'{key}' must be a list of numbers")
        try:
            return np.array([math.nan if x is None else x for x in values], dtype=np.float64)
        except (TypeError, ValueError):
            raise self.fail(msg, f"'{key}' must be a list of numbers") from None

    def scaling(self, msg: RawMessage) -> tuple[int, float]:
        """(stamp [ns], delta) of a scaling message; Float64 has no header: log time."""
        if msg.channel.message_encoding == "json":
            v = self.json(msg)
            data = v.get("data")
            if isinstance(data, bool) or not isinstance(data, (int, float)):
                raise self.fail(msg, "JSON scaling message needs 'data': a number")
            return self._json_stamp(msg, v), float(data)
        return msg.log_time, float(self.cdr(msg).data)

    def transforms(self, msg: RawMessage) -> list[StaticTransform]:
        """The transforms of one tf2_msgs/msg/TFMessage."""
        out = []
        for t in self.cdr(msg).transforms:
            tr, rot = t.transform.translation, t.transform.rotation
            out.append(
                StaticTransform(
                    frame_name(t.header.frame_id),
                    frame_name(t.child_frame_id),
                    (float(tr.x), float(tr.y), float(tr.z)),
                    (float(rot.x), float(rot.y), float(rot.z), float(rot.w)),
                )
            )
        return out
