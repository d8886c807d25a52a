"""Bounded chunk decompression: declared size limit, overrun and shortfall are damage."""

from __future__ import annotations

import time
import zlib

import lz4.frame
import pytest
import zstandard
from mcap.exceptions import McapError
from mcap.records import Channel, Chunk

from ssmcheck.logs.chunks import MAX_CHUNK_ENV, chunk_records, max_chunk_bytes


def _records_bytes() -> bytes:
    """One Channel record as it sits inside a chunk (opcode, length, body)."""
    from mcap.data_stream import RecordBuilder

    b = RecordBuilder()
    Channel(id=1, schema_id=0, topic="/t", message_encoding="cdr", metadata={}).write(b)
    return b.end()


def _chunk(data: bytes, compression: str, declared: int, crc: int = 0) -> Chunk:
    return Chunk(
        compression=compression,
        data=data,
        message_start_time=0,
        message_end_time=0,
        uncompressed_crc=crc,
        uncompressed_size=declared,
    )


def _zeros_zstd(total: int) -> bytes:
    """`total` zero bytes, zstd-compressed in pieces (never `total` bytes in memory)."""
    cobj = zstandard.ZstdCompressor(level=1).compressobj()
    piece = bytes(1 << 20)
    out = [cobj.compress(piece) for _ in range(total >> 20)]
    return b"".join(out) + cobj.flush()


@pytest.mark.parametrize("compression", ["", "zstd", "lz4"])
def test_genuine_chunks_read(compression):
    raw = _records_bytes()
    data = {"": raw, "zstd": zstandard.compress(raw), "lz4": lz4.frame.compress(raw)}[compression]
    (rec,) = chunk_records(_chunk(data, compression, len(raw), zlib.crc32(raw)))
    assert rec.topic == "/t"


@pytest.mark.req("SSM-REQ-087")
def test_a_small_chunk_inflating_to_1_gib_stops_at_its_declared_size():
    bomb = _zeros_zstd(1 << 30)
    assert len(bomb) < 100_000  # about 40 kB
    start = time.perf_counter()
    with pytest.raises(McapError, match="inflates to more bytes than its declared 65536"):
        chunk_records(_chunk(bomb, "zstd", 65536))
    assert time.perf_counter() - start < 0.5  # 64 KiB inflated, not 1 GiB


def test_lz4_overrun_is_damage():
    raw = _records_bytes()
    with pytest.raises(McapError, match="inflates to more bytes"):
        chunk_records(_chunk(lz4.frame.compress(raw * 50), "lz4", len(raw)))


def test_a_shortfall_is_damage():
    raw = _records_bytes()
    with pytest.raises(McapError, match=f"inflates to only {len(raw)} bytes"):
        chunk_records(_chunk(zstandard.compress(raw), "zstd", len(raw) + 10))


@pytest.mark.req("SSM-REQ-087")
def test_a_declared_size_above_the_limit_is_damage_and_the_limit_can_be_raised(monkeypatch):
    monkeypatch.delenv(MAX_CHUNK_ENV, raising=False)
    assert max_chunk_bytes() == 1 << 30
    with pytest.raises(McapError, match="claims 1073741825 bytes uncompressed, above the limit of 1024 MiB"):
        chunk_records(_chunk(b"", "zstd", (1 << 30) + 1))
    monkeypatch.setenv(MAX_CHUNK_ENV, "2")
    assert max_chunk_bytes() == 2 << 20
    with pytest.raises(McapError, match="above the limit of 2 MiB"):
        chunk_records(_chunk(b"", "zstd", (2 << 20) + 1))
