"""Every storage reads as the MCAP log it was written from: rosbag2 sqlite3, ROS 1, zstd.

Each fixture holds the same messages as one MCAP log (bagwriter.py, rosbags' writers); the
cycles (stamps, q, velocities, points, regions), `inspect` and `verify --cycles` must be
identical, and truncated variants are damage (exit 2).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from ssmcheck.cli import main
from ssmcheck.errors import InputError, LogDamagedError
from ssmcheck.logs import open_recording
from ssmcheck.logs.inspect import inspect_log

from .bagwriter import write_rosbag1, write_rosbag2
from .logwriter import PANDA, Spec, cell, write_log

SPEC = Spec(duration=1.5, camera_frame="camera", nan_points=1)

STORAGES = {
    "sqlite3": ("bag_sqlite", "rosbag2 sqlite3"),
    "sqlite3-file": ("bag_sqlite_file", "rosbag2 sqlite3 (zstd file compression)"),
    "sqlite3-message": ("bag_sqlite_msg", "rosbag2 sqlite3 (zstd message compression)"),
    "mcap-file": ("bag_mcap_file", "rosbag2 mcap (zstd file compression)"),
    "mcap-message": ("bag_mcap_msg", "rosbag2 mcap (zstd message compression)"),
    "db3": ("bag_sqlite/bag_sqlite.db3", "rosbag2 sqlite3"),
    "ros1": ("run.bag", "rosbag1"),
    "ros1-noslash": ("noslash.bag", "rosbag1"),
    "lone-mcap-zstd": ("bag_mcap_file/bag_mcap_file.mcap.zstd", "rosbag2 mcap (zstd file compression)"),
}


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("storages")
    mcap = write_log(d / "run.mcap", SPEC)
    write_rosbag2(mcap, d / "bag_sqlite")
    write_rosbag2(mcap, d / "bag_sqlite_file", compression="file")
    write_rosbag2(mcap, d / "bag_sqlite_msg", compression="message")
    write_rosbag2(mcap, d / "bag_mcap_file", storage="mcap", compression="file")
    write_rosbag2(mcap, d / "bag_mcap_msg", storage="mcap", compression="message")
    write_rosbag1(mcap, d / "run.bag", chunk_threshold=16 * 1024)
    write_rosbag1(mcap, d / "noslash.bag", strip_slash=True)
    out = {k: d / rel for k, (rel, _) in STORAGES.items()}
    out["mcap"] = mcap
    return out


def read(path: Path):
    rec = open_recording([path], cell(), PANDA, [False] * 7)
    return rec, list(rec.cycles())


def same_cycles(a, b) -> None:
    assert len(a) == len(b) > 0
    for x, y in zip(a, b):
        assert x.stamp_ns == y.stamp_ns and x.reason == y.reason and x.frame_id == y.frame_id
        for name in ("q", "qd_cmd", "qd_meas", "points", "region"):
            u, v = getattr(x, name), getattr(y, name)
            assert (u is None) == (v is None), name
            if u is not None:
                assert np.array_equal(u, v), name
        assert x.n_dropped == y.n_dropped


@pytest.mark.req("SSM-REQ-062")
@pytest.mark.parametrize("kind", sorted(STORAGES))
def test_cycles_identical_to_mcap(logs, kind):
    ref_rec, ref = read(logs["mcap"])
    rec, cycles = read(logs[kind])
    same_cycles(cycles, ref)
    assert rec.info.storage == STORAGES[kind][1]
    assert rec.info.reader.startswith(
        "rosbags " if kind != "lone-mcap-zstd" else "ssmcheck mcap reader (after"
    )
    assert ref_rec.info.storage == "mcap" and ref_rec.info.reader == "ssmcheck mcap reader"
    assert not rec.info.damage
    assert rec.info.first_ns == ref_rec.info.first_ns and rec.info.gaps == ref_rec.info.gaps
    assert [f.path for f in rec.info.files] and all(f.path.is_file() for f in rec.info.files)


@pytest.mark.parametrize("kind", ["sqlite3", "ros1", "mcap-message"])
def test_inspect_identical_to_mcap(logs, kind):
    cfg = cell(extra={"robot": {"fixed_joints": {"panda_finger_joint1": 0.0}}})
    ref, rep = inspect_log([logs["mcap"]], cfg), inspect_log([logs[kind]], cfg)
    assert rep.exit_status == ref.exit_status == 0, rep.problems
    keep = ("count", "first_ns", "last_ns", "rate_hz", "schema", "decode_errors")
    topics = [{k: t[k] for k in keep} for t in rep.topics]
    assert topics == [{k: t[k] for k in keep} for t in ref.topics]
    for name in ("joint_names", "labels", "cloud_frames", "cloud_points", "static_frames", "gaps"):
        assert getattr(rep, name) == getattr(ref, name), name
    assert rep.config["cycles"] == ref.config["cycles"]
    assert rep.storage == STORAGES[kind][1]


def cli_cycles(tmp: Path, log: Path, tag: str) -> tuple[int, str, dict]:
    cfg = tmp / "cell.toml"
    cfg.write_text(
        '[robot]\nbuiltin = "panda"\nbase_frame = "panda_link0"\n'
        '[topics]\njoint_states = "/joint_states"\nhuman_cloud = "/human/points"\n'
        'joint_command = "/joint_command"\n[safety]\nstopping_time = 0.25\n'
        '[labels]\n0 = "skull_forehead"\n3 = "upper_arm"\n'
    )
    csv, js = tmp / f"{tag}.csv", tmp / f"{tag}.json"
    r = CliRunner().invoke(
        main, ["verify", str(log), "--config", str(cfg), "--cycles", str(csv), "--json", str(js)]
    )
    return r.exit_code, csv.read_text(), json.loads(js.read_text())


def test_verify_cycles_table_identical(logs, tmp_path):
    code0, ref, v0 = cli_cycles(tmp_path, logs["mcap"], "mcap")
    for kind in ("sqlite3", "ros1"):
        code, table, v = cli_cycles(tmp_path, logs[kind], kind)
        assert code == code0 and table == ref, kind
        entry, ref_entry = v["recordings"][0], v0["recordings"][0]
        assert entry["storage"] == STORAGES[kind][1] and entry["reader"].startswith("rosbags")
        assert entry["counts"] == ref_entry["counts"]
    assert v0["recordings"][0]["storage"] == "mcap"


def truncate(src: Path, dst: Path, frac: float) -> Path:
    data = src.read_bytes()
    dst.write_bytes(data[: int(len(data) * frac)])
    return dst


@pytest.mark.req("SSM-REQ-062")
@pytest.mark.parametrize("frac", [0.3, 0.8])
def test_truncated_db3_is_damage(logs, tmp_path, frac):
    db = truncate(logs["db3"], tmp_path / "cut.db3", frac)
    with pytest.raises(LogDamagedError, match="damaged"):
        read(db)
    cut_dir = tmp_path / "cutbag"
    shutil.copytree(logs["sqlite3"], cut_dir)
    truncate(logs["db3"], cut_dir / "bag_sqlite.db3", frac)
    code, _, v = cli_cycles(tmp_path, cut_dir, "cut")
    assert code == 2 and v["recordings"][0]["exit_status"] == 2
    assert "damaged" in v["recordings"][0]["error"]


@pytest.mark.req("SSM-REQ-062")
@pytest.mark.parametrize("frac", [0.4, 0.8])
def test_truncated_bag_salvaged_up_to_the_cut(logs, tmp_path, frac):
    bag = truncate(logs["ros1"], tmp_path / "cut.bag", frac)
    _, full = read(logs["mcap"])
    rec, cycles = read(bag)
    assert 0 < len(cycles) < len(full)
    assert rec.info.damage and "no index" in rec.info.damage[0]
    assert any(g.reason.startswith("log damaged") for g in rec.info.gaps)
    # the salvaged cycles are the first ones of the intact recording, unchanged (the last
    # one or two may lack the states after them: they are unverifiable, never different)
    same_cycles(cycles[:-2], full[: len(cycles) - 2])
    code, _, v = cli_cycles(tmp_path, bag, "cutbag")
    assert code == 2 and v["recordings"][0]["damage"]


def test_bag_cut_in_its_header_is_damage(logs, tmp_path):
    bag = truncate(logs["ros1"], tmp_path / "head.bag", 0.001)
    with pytest.raises(LogDamagedError, match="damaged"):
        read(bag)


def test_cli_truncated_db3_exit_2_one_line(logs, tmp_path):
    db = truncate(logs["db3"], tmp_path / "cut.db3", 0.5)
    r = CliRunner().invoke(main, ["inspect", str(db)])
    assert r.exit_code == 2 and "damaged" in r.output + (r.stderr or "")
    assert "Traceback" not in r.output


def test_old_messages_gone(logs):
    for kind in ("sqlite3", "ros1", "mcap-file"):
        rep = inspect_log([logs[kind]])
        text = " ".join(rep.problems)
        assert "only mcap" not in text and "magic" not in text and rep.exit_status == 0


def test_unsupported_variants_named(logs, tmp_path):
    old = tmp_path / "old.bag"
    old.write_bytes(b"#ROSBAG V1.2\n" + bytes(64))
    with pytest.raises(InputError, match=r"version 1\.2 is not supported"):
        read(old)
    bag = tmp_path / "odd"
    shutil.copytree(logs["sqlite3"], bag)
    meta = bag / "metadata.yaml"
    meta.write_text(meta.read_text().replace("storage_identifier: sqlite3", "storage_identifier: hdf5"))
    with pytest.raises(InputError, match=r"bag storage 'hdf5' is not supported \(mcap or sqlite3"):
        read(bag)
