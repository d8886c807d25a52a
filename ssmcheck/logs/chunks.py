"""Bounded chunk decompression (CONTRACT §2-3): never more than the declared size, checked first.

A chunk's declared uncompressed size above the limit (1 GiB, `--max-chunk-mib` raises it) is
damage, not an allocation. The data is inflated through a streaming decompressor that stops
one byte past the declared size: a 40 kB zstd chunk that would inflate to 1 GiB while
declaring less costs at most its declared size, and the overrun is damage. The CLI passes the
limit through the environment (SSMCHECK_MAX_CHUNK_MIB) so worker processes see it too.
"""

from __future__ import annotations

import dataclasses
import io
import os

from mcap.exceptions import McapError
from mcap.records import Chunk, McapRecord
from mcap.stream_reader import breakup_chunk

#: Environment variable holding the chunk limit [MiB] (set by --max-chunk-mib).
MAX_CHUNK_ENV = "SSMCHECK_MAX_CHUNK_MIB"
#: Default largest decompressed chunk [MiB] (1 GiB).
DEFAULT_MAX_CHUNK_MIB = 1024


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


def chunk_records(chunk: Chunk) -> list[McapRecord]:
    """The records of a chunk: size limit, bounded inflation, exact size, CRC (0: unchecked)."""
    check_declared_size(int(chunk.uncompressed_size))
    data = _inflate(chunk)
    if len(data) != chunk.uncompressed_size:
        how = "more" if len(data) > chunk.uncompressed_size else f"only {len(data)}"
        raise McapError(
            f"chunk inflates to {how} bytes than its declared {chunk.uncompressed_size} bytes uncompressed"
        )
    plain = dataclasses.replace(chunk, compression="", data=data)
    return breakup_chunk(plain, validate_crc=True)
