"""Bounded chunk decompression (CONTRACT §2-3): never more than the declared size, checked first.

A chunk's declared uncompressed size above the limit (1 GiB, `--max-chunk-mib` raises it) is
damage, not an allocation. The data is inflated through a streaming decompressor that stops
one byte past the declared size: a 40 kB zstd chunk that would inflate to 1 GiB while
declaring less costs at most its declared size, and the overrun is damage. The CLI passes the
limit through the environment (SSMCHECK_MAX_CHUNK_MIB) so worker processes see it too.

A chunk whose records are all well-formed Message records (nearly every chunk but the first,
which carries the Schema and Channel records) is split by `message_table` in one loop of
`struct.unpack_from` over the fixed record layout, instead of mcap's record-by-record stream
reads; any other chunk goes through mcap's `breakup_chunk` as before (its errors unchanged).
"""

from __future__ import annotations

import dataclasses
import io
import os
import struct
import zlib
from typing import NamedTuple

from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Chunk, McapRecord
from mcap.stream_reader import CRCValidationError, breakup_chunk

#: Environment variable holding the chunk limit [MiB] (set by --max-chunk-mib).
MAX_CHUNK_ENV = "SSMCHECK_MAX_CHUNK_MIB"
#: Default largest decompressed chunk [MiB] (1 GiB).
DEFAULT_MAX_CHUNK_MIB = 1024
#: A Message record's head: opcode u8, record length u64, channel id u16, sequence u32,
#: log time u64, publish time u64 (little-endian, no padding), then the payload.
MESSAGE_HEAD = struct.Struct("<BQHIQQ")
#: Bytes of a Message record's body before its payload (channel id to publish time).
MESSAGE_FIELDS = MESSAGE_HEAD.size - 9


def max_chunk_bytes() -> int:
    """The largest declared uncompressed chunk size accepted [bytes]."""
    raw = os.environ.get(MAX_CHUNK_ENV, "")
    try:
        mib = int(raw) if raw else DEFAULT_MAX_CHUNK_MIB
    except ValueError:
        mib = DEFAULT_MAX_CHUNK_MIB
    return max(1, mib) * 1024 * 1024


def check_declared_size(size: int) -> None:
    """McapError (damage) when a chunk declares more than the limit."""
    limit = max_chunk_bytes()
    if size > limit:
        raise McapError(
            f"chunk claims {size} bytes uncompressed, above the limit of {limit // (1024 * 1024)} MiB "
            "(raise it with --max-chunk-mib if the file is genuine)"
        )


def _inflate(chunk: Chunk) -> bytes:
    """The chunk's data inflated to at most declared size + 1 bytes."""
    want = int(chunk.uncompressed_size)
    if chunk.compression == "zstd":
        import zstandard

        reader = zstandard.ZstdDecompressor().stream_reader(io.BytesIO(chunk.data), read_across_frames=True)
        return bytes(reader.read(want + 1))
    if chunk.compression == "lz4":
        import lz4.frame

        return bytes(lz4.frame.LZ4FrameDecompressor().decompress(chunk.data, max_length=want + 1))
    if chunk.compression == "":
        return bytes(chunk.data)
    raise McapError(f"unsupported chunk compression {chunk.compression!r}")


class ChunkMessage(NamedTuple):
    """One Message record of a chunk: channel id, log time [ns], payload."""

    channel_id: int
    log_time: int
    data: bytes


def chunk_records(chunk: Chunk) -> list[McapRecord]:
    """The records of a chunk: size limit, bounded inflation, exact size, CRC (0: unchecked)."""
    return _records(chunk, inflated(chunk))


class ChunkContents(NamedTuple):
    """A chunk's records: `messages` when all are Message records (message_table), else None
    and `records` as chunk_records gives them."""

    messages: list[ChunkMessage] | None
    records: list[McapRecord]


def chunk_contents(chunk: Chunk) -> ChunkContents:
    """The chunk's messages, or its mcap records; checked as chunk_records checks."""
    data = inflated(chunk)
    table = message_table(data)
    return ChunkContents(table, []) if table is not None else ChunkContents(None, _records(chunk, data))


def inflated(chunk: Chunk) -> bytes:
    """The chunk's uncompressed records: size limit, bounded inflation, exact size, then the
    CRC (0: unchecked) with mcap's own error (breakup_chunk's check, done once here)."""
    check_declared_size(int(chunk.uncompressed_size))
    data = _inflate(chunk)
    if len(data) != chunk.uncompressed_size:
        how = "more" if len(data) > chunk.uncompressed_size else f"only {len(data)}"
        raise McapError(
            f"chunk inflates to {how} bytes than its declared {chunk.uncompressed_size} bytes uncompressed"
        )
    if chunk.uncompressed_crc != 0:
        crc = zlib.crc32(data)
        if crc != chunk.uncompressed_crc:
            plain = dataclasses.replace(chunk, compression="", data=data)
            raise CRCValidationError(expected=chunk.uncompressed_crc, actual=crc, record=plain)
    return data


def _records(chunk: Chunk, data: bytes) -> list[McapRecord]:
    """mcap's parse of the (checked) uncompressed records."""
    return breakup_chunk(dataclasses.replace(chunk, compression="", data=data), validate_crc=False)


def message_table(data: bytes) -> list[ChunkMessage] | None:
    """Every record of `data` as a ChunkMessage, or None unless every record is a Message
    record that lies wholly inside `data` (then breakup_chunk reads exactly these fields)."""
    out: list[ChunkMessage] = []
    unpack, append = MESSAGE_HEAD.unpack_from, out.append
    head, opcode_message = MESSAGE_HEAD.size, Opcode.MESSAGE
    at, end = 0, len(data)
    while at < end:
        if end - at < head:
            return None
        opcode, length, channel, _, log_time, _ = unpack(data, at)
        stop = at + 9 + length
        if opcode != opcode_message or length < MESSAGE_FIELDS or stop > end:
            return None
        append(ChunkMessage(channel, log_time, data[at + head : stop]))
        at = stop
    return out
