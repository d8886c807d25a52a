"""Exact, fast CDR decoders for the hot message types: JointState, PointCloud2, Float64.

mcap-ros2-support's dynamic decoder walks the message definition per field (about 150 us per
sensor_msgs/msg/JointState). These decoders read the same bytes with precompiled structs and
``np.frombuffer``, and give the same values as that decoder (attribute for attribute; number
arrays come back as float64 ndarrays, ``uint8[]`` as a zero-copy memoryview).

They are used only when a channel's ROS 2 message definition, parsed exactly as
mcap-ros2-support parses it, has the standard structure (field names, types, nesting; constants
are free); see :func:`decoder_for`. Every length is checked against the buffer before anything
is read or allocated; a problem raises :class:`CdrError` (a ValueError), which the caller turns
into an InputError naming the file and topic.

CDR (XCDR1) as written by ROS 2: a 4-byte encapsulation header (0x00 0x00 big-endian,
0x00 0x01 little-endian), then the fields, each primitive aligned to its size relative to the
end of that header; sequences are a uint32 count then the elements (an empty sequence is not
aligned); strings are a uint32 length that counts the terminating NUL.
"""

from __future__ import annotations

import struct
from typing import Any, NamedTuple

import numpy as np

#: the encapsulation headers handled here (anything else goes to the dynamic decoder)
PLAIN_CDR = (b"\x00\x00", b"\x00\x01")
#: bytes an element of these sequences occupies at least (bounds a count before looping)
MIN_STRING = 4
MIN_POINT_FIELD = 12
MAX_NESTING = 8


class CdrError(ValueError):
    """A CDR payload that does not fit its message definition (truncated, bad length, ...)."""


class Time(NamedTuple):
    """builtin_interfaces/Time: seconds and nanoseconds."""

    sec: int
    nanosec: int


class Header(NamedTuple):
    """std_msgs/Header."""

    stamp: Time
    frame_id: str


class JointState(NamedTuple):
    """sensor_msgs/msg/JointState; arrays are float64 [rad|m], [rad/s|m/s], [N|Nm]."""

    header: Header
    name: list[str]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


class PointField(NamedTuple):
    """sensor_msgs/msg/PointField: name, byte offset, ROS datatype code, count."""

    name: str
    offset: int
    datatype: int
    count: int  # type: ignore[assignment]  # the ROS field name shadows tuple.count on purpose


class PointCloud2(NamedTuple):
    """sensor_msgs/msg/PointCloud2; `data` is a read-only memoryview into the payload."""

    header: Header
    height: int
    width: int
    fields: list[PointField]
    is_bigendian: bool
    point_step: int
    row_step: int
    data: memoryview
    is_dense: bool


class Float64(NamedTuple):
    """std_msgs/msg/Float64."""

    data: float


_LE = {
    "i4": struct.Struct("<i").unpack_from,
    "u4": struct.Struct("<I").unpack_from,
    "f8": struct.Struct("<d").unpack_from,
}
_BE = {
    "i4": struct.Struct(">i").unpack_from,
    "u4": struct.Struct(">I").unpack_from,
    "f8": struct.Struct(">d").unpack_from,
}


class _Reader:
    """Bounds-checked cursor over one CDR payload (offsets in bytes from the buffer start)."""

    __slots__ = ("buf", "pos", "end", "le", "_i4", "_u4", "_f8")

    def __init__(self, buf: bytes) -> None:
        if len(buf) < 4:
            raise CdrError(f"payload of {len(buf)} bytes is shorter than the 4-byte CDR header")
        if buf[:2] not in PLAIN_CDR:
            raise CdrError(f"encapsulation {buf[:2].hex()} is not plain CDR (00 00 or 00 01)")
        self.buf, self.pos, self.end = buf, 4, len(buf)
        self.le = buf[1] == 1
        un = _LE if self.le else _BE
        self._i4, self._u4, self._f8 = un["i4"], un["u4"], un["f8"]

    def _need(self, n: int, what: str) -> None:
        if n > self.end - self.pos:
            raise CdrError(
                f"{what} needs {n} bytes at offset {self.pos}, the payload has {self.end - self.pos} left"
            )

    def _align(self, size: int) -> None:
        self.pos += -(self.pos - 4) % size

    def uint32(self, what: str) -> int:
        self._align(4)
        self._need(4, what)
        v = self._u4(self.buf, self.pos)[0]
        self.pos += 4
        return v

    def int32(self, what: str) -> int:
        self._align(4)
        self._need(4, what)
        v = self._i4(self.buf, self.pos)[0]
        self.pos += 4
        return v

    def uint8(self, what: str) -> int:
        self._need(1, what)
        v = self.buf[self.pos]
        self.pos += 1
        return v

    def float64(self, what: str) -> float:
        self._align(8)
        self._need(8, what)
        v = self._f8(self.buf, self.pos)[0]
        self.pos += 8
        return v

    def count(self, what: str, min_size: int) -> int:
        """A sequence length, checked against the bytes its elements need at least."""
        n = self.uint32(what)
        if n * min_size > self.end - self.pos:
            raise CdrError(f"{what} claims {n} elements, the payload has {self.end - self.pos} bytes left")
        return n

    def string(self, what: str) -> str:
        n = self.uint32(what)
        if n == 0:
            return ""
        self._need(n, what)
        last = self.pos + n - 1
        if self.buf[last] != 0:
            raise CdrError(f"{what}: string of length {n} at offset {self.pos} has no NUL terminator")
        try:
            s = self.buf[self.pos : last].decode("utf-8")
        except UnicodeDecodeError as exc:
            raise CdrError(f"{what}: string is not UTF-8 ({exc.reason})") from None
        self.pos = last + 1
        return s

    def strings(self, what: str) -> list[str]:
        """string[]: the loop of `string` inlined (this is the JointState hot spot)."""
        n = self.count(what, MIN_STRING)
        buf, pos, end, u4 = self.buf, self.pos, self.end, self._u4
        out = []
        for _ in range(n):
            pos += -(pos - 4) % 4
            if pos + 4 > end:
                raise CdrError(f"{what} needs 4 bytes at offset {pos}, the payload has {end - pos} left")
            size = u4(buf, pos)[0]
            pos += 4
            if size == 0:
                out.append("")
                continue
            if size > end - pos:
                raise CdrError(f"{what} needs {size} bytes at offset {pos}, the payload has {end - pos} left")
            last = pos + size - 1
            if buf[last] != 0:
                raise CdrError(f"{what}: string of length {size} at offset {pos} has no NUL terminator")
            try:
                out.append(buf[pos:last].decode("utf-8"))
            except UnicodeDecodeError as exc:
                raise CdrError(f"{what}: string is not UTF-8 ({exc.reason})") from None
            pos = last + 1
        self.pos = pos
        return out

    def float64s(self, what: str) -> np.ndarray:
        """float64[] as a native-order ndarray (read-only view for a little-endian payload)."""
        n = self.uint32(what)
        if n == 0:
            return np.zeros(0)
        self._align(8)
        if n > (self.end - self.pos) // 8:
            raise CdrError(
                f"{what} claims {n} float64 values, the payload has {self.end - self.pos} bytes left"
            )
        arr = np.frombuffer(self.buf, dtype="<f8" if self.le else ">f8", count=n, offset=self.pos)
        self.pos += 8 * n
        return arr if self.le else arr.astype(np.float64)

    def uint8s(self, what: str) -> memoryview:
        n = self.uint32(what)
        self._need(n, what)
        view = memoryview(self.buf)[self.pos : self.pos + n]
        self.pos += n
        return view

    def header(self, signed_sec: bool) -> Header:
        """std_msgs/Header (the first field: the stamp sits at offset 4, already aligned)."""
        self._need(8, "header.stamp")
        sec = self._i4(self.buf, 4)[0] if signed_sec else self._u4(self.buf, 4)[0]
        nanosec = self._u4(self.buf, 8)[0]
        self.pos = 12
        return Header(Time(sec, nanosec), self.string("header.frame_id"))


def _payload(data: Any) -> bytes:
    return data if isinstance(data, bytes) else bytes(data)


def decode_joint_state(data: bytes, signed_sec: bool = True) -> JointState:
    """sensor_msgs/msg/JointState from a CDR payload."""
    return JointStateDecoder(signed_sec)(data)


class JointStateDecoder:
    """sensor_msgs/msg/JointState decoder of one channel.

    The name list rarely changes: the bytes of the last one (from the end of frame_id, padding
    included, at the same alignment phase) are kept, and a message repeating them byte for byte
    reuses its names (same bytes at the same phase parse to the same names and end offset).
    """

    __slots__ = ("signed_sec", "_phase", "_raw", "_names")

    def __init__(self, signed_sec: bool = True) -> None:
        self.signed_sec = signed_sec
        self._phase, self._raw = -1, b""
        self._names: tuple[str, ...] = ()

    def __call__(self, data: bytes) -> JointState:
        r = _Reader(_payload(data))
        header = r.header(self.signed_sec)
        start, phase = r.pos, (r.pos - 4) % 4
        if phase == self._phase and self._raw and r.buf.startswith(self._raw, start):
            r.pos, names = start + len(self._raw), list(self._names)
        else:
            names = r.strings("name")
            self._phase, self._raw, self._names = phase, r.buf[start : r.pos], tuple(names)
        return JointState(header, names, r.float64s("position"), r.float64s("velocity"), r.float64s("effort"))


def decode_point_cloud2(data: bytes, signed_sec: bool = True) -> PointCloud2:
    """sensor_msgs/msg/PointCloud2 from a CDR payload (data: zero-copy view into `data`)."""
    r = _Reader(_payload(data))
    header = r.header(signed_sec)
    height, width = r.uint32("height"), r.uint32("width")
    fields = [
        PointField(
            r.string("fields.name"),
            r.uint32("fields.offset"),
            r.uint8("fields.datatype"),
            r.uint32("fields.count"),
        )
        for _ in range(r.count("fields", MIN_POINT_FIELD))
    ]
    is_bigendian = r.uint8("is_bigendian") != 0
    point_step, row_step = r.uint32("point_step"), r.uint32("row_step")
    cloud = r.uint8s("data")
    return PointCloud2(
        header, height, width, fields, is_bigendian, point_step, row_step, cloud, r.uint8("is_dense") != 0
    )


def decode_float64(data: bytes) -> Float64:
    """std_msgs/msg/Float64 from a CDR payload."""
    return Float64(_Reader(_payload(data)).float64("data"))


def plain_cdr(data: bytes) -> bool:
    """True for a payload with a plain CDR header (big- or little-endian), as handled here."""
    return data[:2] in PLAIN_CDR


# the message definitions a fast decoder matches (logs.fastcdr_shapes): decoder_for
from .fastcdr_shapes import decoder_for  # noqa: E402

__all__ = ["decoder_for", "plain_cdr"]
