"""Damaged logs: truncation and bit flips are salvaged up to the damage and reported."""

from __future__ import annotations

import pytest
import yaml

from ssmcheck.logs import open_recording
from ssmcheck.logs.source import McapFile

from .logwriter import PANDA, T0, Spec, cell, write_log


def read(path, cfg=None):
    rec = open_recording([path], cfg or cell(), PANDA, [False] * 7)
    return rec, list(rec.cycles())


@pytest.mark.req("SSM-REQ-052")
def test_truncated_log_yields_cycles_before_cut(tmp_path):
    full = write_log(tmp_path / "full.mcap", Spec(duration=4.0))
    _, all_cycles = read(full)
    cut = tmp_path / "cut.mcap"
    data = full.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    rec, cycles = read(cut)
    assert 0 < len(cycles) < len(all_cycles)
    assert rec.info.damage, "truncation must be reported"
    # the salvaged cycles are the first ones of the intact log, unchanged; only the last ones
    # (their neighbours lost in the cut: no extrapolation, a held cloud) are unverifiable there
    last = cycles[-1].stamp_ns
    for a, b in zip(cycles, all_cycles):
        assert a.stamp_ns == b.stamp_ns
        if a.reason is None:
            assert (a.q == b.q).all() and (a.qd_cmd == b.qd_cmd).all()
        else:
            assert last - a.stamp_ns <= 200_000_000, a.reason
    assert any(g.reason.startswith("log damaged") for g in rec.info.gaps)


@pytest.mark.req("SSM-REQ-053")
@pytest.mark.parametrize("compression", ["none", "zstd"])
def test_bit_flip_in_chunk_detected(tmp_path, compression):
    full = write_log(tmp_path / "full.mcap", Spec(duration=4.0), compression=compression)
    f = McapFile.open(full)
    ci = sorted(f.summary.chunk_indexes, key=lambda c: c.chunk_start_offset)[2]
    data = bytearray(full.read_bytes())
    pos = ci.chunk_start_offset + ci.chunk_length - 50
    data[pos] ^= 0x10
    bad = tmp_path / "flip.mcap"
    bad.write_bytes(bytes(data))
    rec, cycles = read(bad)
    assert len(rec.info.damage) == 1, rec.info.damage
    if compression == "none":  # only the chunk CRC can see it
        assert "CRC check failed" in rec.info.damage[0]
    gap = [g for g in rec.info.gaps if g.reason.startswith("log damaged")]
    assert (
        gap and gap[0].start_ns <= ci.message_start_time and gap[0].end_ns >= ci.message_end_time - 1_000_000
    )
    _, good = read(full)
    assert 0 < len(cycles) < len(good)
    kept = {c.stamp_ns for c in cycles}
    assert all(
        c.stamp_ns in kept or ci.message_start_time - 10**9 <= c.stamp_ns <= ci.message_end_time for c in good
    )


@pytest.mark.req("SSM-REQ-053")
def test_crc_validation_matters(tmp_path):
    """Without CRCs the same flip would go unnoticed: our reader must not read it silently."""
    full = write_log(tmp_path / "full.mcap", Spec(duration=2.0))
    f = McapFile.open(full)
    assert all(ci.uncompressed_size for ci in f.summary.chunk_indexes)
    assert not f.crc_missing


@pytest.mark.req("SSM-REQ-051")
def test_split_bag_reads_as_one_timeline(tmp_path):
    bag = tmp_path / "bag"
    bag.mkdir()
    spec = Spec(duration=4.0, camera_frame="cam")
    write_log(bag / "bag_0.mcap", spec, window=(-1.0, 2.0))
    write_log(bag / "bag_1.mcap", spec, window=(2.0, 9.0))
    meta = {
        "rosbag2_bagfile_information": {
            "version": 5,
            "storage_identifier": "mcap",
            "relative_file_paths": ["bag_0.mcap", "bag_1.mcap"],
        }
    }
    (bag / "metadata.yaml").write_text(yaml.safe_dump(meta))
    rec = open_recording([bag], cell(), PANDA, [False] * 7)
    cycles = list(rec.cycles())
    assert rec.info.name == "bag" and len(rec.info.files) == 2
    stamps = [c.stamp_ns for c in cycles]
    # a cycle per state / command stamp (100 Hz over 4 s), 41 of them clouds
    assert stamps == sorted(stamps) and len(stamps) == 401
    assert sum(c.event.startswith("cloud") for c in cycles) == 41
    assert all(c.reason is None for c in cycles), [c.reason for c in cycles if c.reason]
    assert not rec.info.gaps and rec.info.first_ns == T0
