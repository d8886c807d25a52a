"""Bulk decoding of joint states and commands: many payloads of one layout in one numpy pass.

A channel's sensor_msgs/msg/JointState payloads nearly always share one layout: the same
frame_id, joint names and array lengths, hence the same length and the same bytes everywhere
except the stamp (bytes 4-12) and the float64 values. A JointLayout is learned from one
payload by the exact parser of logs.fastcdr. A payload of the same length whose every other
byte (the "skeleton": encapsulation header, frame_id, names, counts, padding) equals the
learned one is parsed by any CDR parser along the same path byte for byte: the stamp and the
arrays sit at the learned offsets, and the structure (names, counts) is the learned one. So
the stamps and arrays of a whole block of such payloads are read at once; a payload that does
not match is left out and the caller decodes it one by one as before (which also reports its
errors). std_msgs/msg/Float64MultiArray commands likewise (no stamp; one array, `data`).
Little-endian payloads only (big-endian ones always go one by one). Imports logs.fastcdr.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .fastcdr import CdrError, _Reader

LITTLE_ENDIAN_CDR = b"\x00\x01"
MIN_DIMENSION = 12  # bytes of a MultiArrayDimension at least (label length, size, stride)
STAMP = slice(4, 12)  # header.stamp: int32 / uint32 sec, uint32 nanosec (aligned after the 4-byte header)


@dataclass(frozen=True)
class JointLayout:
    """The layout of one JointState payload.

    length: payload size [bytes]; segments: the (start, end) byte ranges of the skeleton and
    reference: the learned payload's bytes there; arrays: (offset [bytes], count) of
    position, velocity and effort (JointState) or of data (Float64MultiArray); names,
    frame_id and the stamp's signedness (signed_sec; None: no stamp, Float64MultiArray).
    """

    length: int
    segments: tuple[tuple[int, int], ...]
    reference: tuple[bytes, ...]
    arrays: tuple[tuple[int, int], ...]
    names: tuple[str, ...]
    frame_id: str
    signed_sec: bool | None

    @property
    def counts(self) -> tuple[int, ...]:
        """Number of values of position, velocity, effort."""
        return tuple(count for _, count in self.arrays)


def learn_layout(payload: bytes, signed_sec: bool) -> JointLayout | None:
    """The layout of a little-endian payload (None: big-endian, or the exact parser rejects it)."""
    if payload[:2] != LITTLE_ENDIAN_CDR:
        return None
    try:
        r = _Reader(payload)
        header = r.header(signed_sec)
        names = tuple(r.strings("name"))
        arrays = []
        for what in ("position", "velocity", "effort"):
            values = r.float64s(what)
            arrays.append((r.pos - 8 * len(values), len(values)))
    except CdrError:
        return None
    return _layout(payload, [(STAMP.start, STAMP.stop)], arrays, names, header.frame_id, signed_sec)


def learn_array_layout(payload: bytes) -> JointLayout | None:
    """The layout of a little-endian std_msgs/msg/Float64MultiArray payload (None: big-endian,
    or the parser rejects it): layout.dim (label, size, stride each), data_offset, data."""
    if payload[:2] != LITTLE_ENDIAN_CDR:
        return None
    try:
        r = _Reader(payload)
        for _ in range(r.count("layout.dim", MIN_DIMENSION)):
            r.string("layout.dim.label")
            r.uint32("layout.dim.size")
            r.uint32("layout.dim.stride")
        r.uint32("layout.data_offset")
        data = r.float64s("data")
    except CdrError:
        return None
    return _layout(payload, [], [(r.pos - 8 * len(data), len(data))], (), "", None)


def _layout(
    payload: bytes,
    stamp: list[tuple[int, int]],
    arrays: list[tuple[int, int]],
    names: tuple[str, ...],
    frame_id: str,
    signed_sec: bool | None,
) -> JointLayout:
    """The layout whose skeleton is everything outside `stamp` and the arrays' values."""
    holes = stamp + [(off, off + 8 * n) for off, n in arrays if n]
    segments, at = [], 0
    for lo, hi in holes:  # in payload order: the stamp first, then the arrays
        if lo > at:
            segments.append((at, lo))
        at = hi
    if at < len(payload):
        segments.append((at, len(payload)))
    reference = tuple(payload[lo:hi] for lo, hi in segments)
    return JointLayout(len(payload), tuple(segments), reference, tuple(arrays), names, frame_id, signed_sec)


@dataclass(frozen=True)
class JointBlock:
    """The payloads of a block that have one layout, decoded together.

    rows: their indices in the block; stamps: header stamps [ns] (sec * 1e9 + nanosec, as
    decode.header_stamp computes them before its zero check; empty without a stamp); values:
    per array of the layout, (len(rows), count) float64 values in native order.
    """

    layout: JointLayout
    rows: list[int]
    stamps: list[int]
    values: tuple[np.ndarray, ...]


def decode_block(payloads: Sequence[bytes], layout: JointLayout) -> JointBlock:
    """The payloads that have `layout`, decoded in one pass (rows may be empty)."""
    which = [i for i, p in enumerate(payloads) if len(p) == layout.length]
    if which:
        rows = np.frombuffer(b"".join([payloads[i] for i in which]), dtype=np.uint8)
        rows = rows.reshape(len(which), layout.length)
        same = np.ones(len(which), dtype=bool)
        for (lo, hi), ref in zip(layout.segments, layout.reference, strict=True):
            same &= (rows[:, lo:hi] == np.frombuffer(ref, dtype=np.uint8)).all(axis=1)
        if not same.all():
            rows = rows[same]
            which = [i for i, ok in zip(which, same.tolist(), strict=True) if ok]
    else:
        rows = np.zeros((0, layout.length), dtype=np.uint8)
    values = tuple(_column(rows, offset, count) for offset, count in layout.arrays)
    return JointBlock(layout, which, _stamps(rows, layout.signed_sec), values)


def _stamps(rows: np.ndarray, signed_sec: bool | None) -> list[int]:
    """Header stamps [ns] of every row (none without a stamp)."""
    if signed_sec is None:
        return []
    sec = np.ascontiguousarray(rows[:, 4:8]).view("<i4" if signed_sec else "<u4")
    nanosec = np.ascontiguousarray(rows[:, 8:12]).view("<u4")
    stamps = sec[:, 0].astype(np.int64) * 1_000_000_000 + nanosec[:, 0].astype(np.int64)
    return stamps.tolist()


def _column(rows: np.ndarray, offset: int, count: int) -> np.ndarray:
    """(N, count) float64 values at byte `offset` of every row (native order; a writeable copy,
    never a view of the payloads, as the one-by-one decoder's arrays are)."""
    if count == 0:
        return np.zeros((len(rows), 0))
    raw = rows[:, offset : offset + 8 * count].copy()
    return raw.view("<f8").astype(np.float64, copy=False)
