"""Byte-level damage of a valid MCAP file: truncation, bit flips, deterministic mutations.

The record layout is read here from the MCAP specification (opcode u8, length u64, chunk
fields), not through ssmcheck's reader: the damage is placed without trusting the code under test.
"""

from __future__ import annotations

import random
import struct
from pathlib import Path

CHUNK_OPCODE = 0x06
#: a chunk's uncompressed_crc field, after opcode (1), length (8) and three u64 fields
CHUNK_CRC_OFFSET = 9 + 24


def chunk_spans(data: bytes) -> list[tuple[int, int]]:
    """(start, end) byte offsets of every chunk record of an MCAP file with a summary."""
    footer = len(data) - 8 - 29
    summary_start = struct.unpack_from("<Q", data, footer + 9)[0]
    spans, pos = [], 8
    while pos < (summary_start or footer):
        opcode, length = struct.unpack_from("<BQ", data, pos)
        if opcode == CHUNK_OPCODE:
            spans.append((pos, pos + 9 + length))
        pos += 9 + length
    return spans


def truncate(src: Path, dst: Path, fraction: float) -> Path:
    """dst = the first `fraction` of src's bytes."""
    data = src.read_bytes()
    dst.write_bytes(data[: int(len(data) * fraction)])
    return dst


def flip_in_chunk(src: Path, dst: Path, chunk: int, *, where: str = "data") -> Path:
    """dst = src with one bit flipped in chunk `chunk`: in its records ("data") or its CRC."""
    data = bytearray(src.read_bytes())
    start, end = chunk_spans(bytes(data))[chunk]
    pos = start + CHUNK_CRC_OFFSET if where == "crc" else (start + end) // 2
    data[pos] ^= 0x10
    dst.write_bytes(bytes(data))
    return dst


def mutations(src: Path, out_dir: Path, count: int, seed: int) -> list[Path]:
    """`count` copies of src, each with 1-3 random bytes replaced (deterministic for a seed)."""
    data = src.read_bytes()
    rng = random.Random(seed)
    paths = []
    for i in range(count):
        mutated = bytearray(data)
        for _ in range(rng.randint(1, 3)):
            mutated[rng.randrange(len(data))] = rng.randrange(256)
        path = out_dir / f"mutated_{i:02d}.mcap"
        path.write_bytes(bytes(mutated))
        paths.append(path)
    return paths
