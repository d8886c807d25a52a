"""Bounded chunk decompression: declared size limit, overrun and shortfall are damage; the
struct parser of Message chunks against mcap's breakup_chunk."""

from __future__ import annotations

import dataclasses
import struct
import time
import zlib

import lz4.frame
import pytest
import zstandard
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.data_stream import RecordBuilder
from mcap.exceptions import McapError
from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import CRCValidationError, breakup_chunk

from ssmcheck.logs.chunks import (
    MAX_CHUNK_ENV,
    _inflate,
    check_declared_size,
    chunk_contents,
    chunk_records,
    max_chunk_bytes,
    message_table,
)


def _records_bytes() -> bytes:
    """One Channel record as it sits inside a chunk (opcode, length, body)."""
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


# ------------------------------------------------ the struct parser vs mcap's breakup_chunk


def _reference(chunk: Chunk):
    """What chunk_records did before message_table (0ff892a): the checks, then mcap's parse
    with its CRC check: (records, None) or (None, the error's type and text)."""
    try:
        check_declared_size(int(chunk.uncompressed_size))
        data = _inflate(chunk)
        if len(data) != chunk.uncompressed_size:
            raise McapError("size")  # never reached here: the chunks below have their size
        plain = dataclasses.replace(chunk, compression="", data=data)
        return breakup_chunk(plain, validate_crc=True), None
    except Exception as exc:  # noqa: BLE001 - compared below
        return None, (type(exc), str(exc))


def _contents(chunk: Chunk):
    try:
        return chunk_contents(chunk), None
    except Exception as exc:  # noqa: BLE001 - compared below
        return None, (type(exc), str(exc))


MESSAGES = st.builds(
    Message,
    channel_id=st.integers(0, 0xFFFF),
    sequence=st.integers(0, 0xFFFFFFFF),
    log_time=st.integers(0, 2**64 - 1),
    publish_time=st.integers(0, 2**64 - 1),
    data=st.binary(max_size=40),
)
OTHERS = st.one_of(
    st.builds(
        Channel,
        id=st.integers(0, 9),
        schema_id=st.integers(0, 9),
        topic=st.text(max_size=5),
        message_encoding=st.just("cdr"),
        metadata=st.just({}),
    ),
    st.builds(
        Schema,
        id=st.integers(1, 9),
        name=st.text(max_size=5),
        encoding=st.just("ros2msg"),
        data=st.binary(max_size=8),
    ),
)


def _one_record(rec) -> bytes:
    b = RecordBuilder()
    rec.write(b)
    return b.end()


@st.composite
def chunk_data(draw) -> bytes:
    """Records as a writer puts them in a chunk (mostly messages, now and then a Channel, a
    Schema or an unknown opcode), then perhaps damaged: cut, a byte changed, a length field
    overwritten (short, long, below a Message's 22 bytes)."""
    parts = []
    for _ in range(draw(st.integers(0, 8))):
        kind = draw(st.sampled_from(["message"] * 6 + ["other", "unknown"]))
        if kind == "message":
            parts.append(_one_record(draw(MESSAGES)))
        elif kind == "other":
            parts.append(_one_record(draw(OTHERS)))
        else:
            body = draw(st.binary(max_size=12))
            parts.append(struct.pack("<BQ", draw(st.sampled_from([0x7F, 0x06, 0x0D])), len(body)) + body)
    data = b"".join(parts)
    damage = draw(st.sampled_from(["none"] * 5 + ["cut", "byte", "length"]))
    if damage == "cut" and data:
        data = data[: draw(st.integers(0, len(data) - 1))]
    elif damage == "byte" and data:
        at = draw(st.integers(0, len(data) - 1))
        data = data[:at] + bytes([draw(st.integers(0, 255))]) + data[at + 1 :]
    elif damage == "length" and parts:
        k = draw(st.integers(0, len(parts) - 1))
        start = sum(len(p) for p in parts[:k])
        length = draw(st.sampled_from([0, 1, 21, 22, 23, len(parts[k]) + 5, 2**63]))
        data = data[: start + 1] + struct.pack("<Q", length) + data[start + 9 :]
    return data


@settings(max_examples=500, deadline=None)
@given(chunk_data(), st.sampled_from(["", "zstd", "lz4"]), st.sampled_from(["right", "none", "wrong"]))
def test_chunk_contents_are_what_breakup_chunk_gave(data, compression, crc):
    """Every chunk, whole or damaged: the same messages (channel id, log time, payload) or
    the same records, or the same error (type and text, CRC failures included)."""
    packed = {"": data, "zstd": zstandard.compress(data), "lz4": lz4.frame.compress(data)}[compression]
    value = {"right": zlib.crc32(data), "none": 0, "wrong": zlib.crc32(data) ^ 1}[crc]
    chunk = _chunk(packed, compression, len(data), value)
    want, want_error = _reference(chunk)
    got, error = _contents(chunk)
    assert error == want_error
    if want is None:
        return
    if got.messages is None:
        assert got.records == want
    else:  # only when every record is a Message
        assert all(isinstance(r, Message) for r in want)
        assert got.messages == [(m.channel_id, m.log_time, m.data) for m in want]
        assert all(type(m.data) is bytes for m in got.messages)
    assert chunk_records(chunk) == want


def test_the_struct_path_takes_message_chunks_and_leaves_the_rest_to_mcap():
    """Whole Message chunks are split by message_table (and the comparison above would see a
    wrong field); a Channel record or a cut record sends the chunk to breakup_chunk."""
    msgs = [
        Message(channel_id=3, sequence=k, log_time=10 + k, publish_time=99, data=bytes([k]) * k)
        for k in range(4)
    ]
    data = b"".join(_one_record(m) for m in msgs)
    assert message_table(data) == [(3, 10 + k, bytes([k]) * k) for k in range(4)]
    assert message_table(_records_bytes() + data) is None  # a Channel record first
    assert message_table(data[:-1]) is None  # the last payload cut
    assert message_table(data + b"\x05") is None  # a stray byte after the last record
    assert message_table(b"") == []
    # a Message record shorter than its fields: mcap reads them across the next record (and
    # the rest as payload), so the record after it must not be taken as one
    assert message_table(struct.pack("<BQ", 5, 0) + data) is None
    contents = chunk_contents(_chunk(_records_bytes() + data, "", len(data) + len(_records_bytes())))
    assert (
        contents.messages is None
        and [type(r).__name__ for r in contents.records] == ["Channel"] + ["Message"] * 4
    )


def test_a_crc_mismatch_reads_as_mcaps_own_error():
    raw = b"".join(
        _one_record(m) for m in [Message(channel_id=1, sequence=0, log_time=5, publish_time=5, data=b"x")]
    )
    chunk = _chunk(raw, "", len(raw), zlib.crc32(raw) ^ 0xFF)
    with pytest.raises(CRCValidationError) as err:
        chunk_contents(chunk)
    assert (
        str(err.value)
        == f"crc validation failed in Chunk, expected: {zlib.crc32(raw) ^ 0xFF}, calculated: {zlib.crc32(raw)}"
    )
