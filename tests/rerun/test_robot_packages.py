"""Unresolvable package:// meshes: one summary note, not one importer warning per mesh."""

from __future__ import annotations

from rr_fakelog import feed, make_log
from rr_readback import read_rrd

from ssmcheck.config import parse_config
from ssmcheck.rerun_rec import RerunSink
from ssmcheck.robot import RobotModel


def test_one_summary_note_and_no_per_mesh_warnings(tmp_path, cfg, model, capfd):
    text = model.urdf_path.read_text().replace("package://example-robot-data/", "package://no-such-pkg/")
    urdf = tmp_path / "panda_nopkg.urdf"
    urdf.write_text(text)
    n_meshes = text.count("<visual")
    bad = RobotModel.from_urdf(urdf)
    capfd.readouterr()
    sink = RerunSink(tmp_path / "nopkg.rrd", cfg, bad)
    feed(sink, make_log(bad, cfg, n=3, violating=()))
    err = capfd.readouterr().err
    assert "Could not resolve" not in err
    notes = [n for n in sink.notes if "could not be resolved" in n]
    assert len(notes) == 1 and f"{n_meshes} URDF visual meshes" in notes[0] and "no-such-pkg" in notes[0]


def test_package_paths_resolve_meshes_for_rerun(tmp_path, cfg, model):
    # the meshes' package under another name, found only through [robot] package_paths
    share = model.package_dirs[0] / "example-robot-data"
    text = model.urdf_path.read_text().replace("package://example-robot-data/", "package://renamed_pkg/")
    urdf = tmp_path / "panda_renamed.urdf"
    urdf.write_text(text)
    raw = dict(cfg.raw)
    raw["robot"] = {**raw["robot"], "urdf": str(urdf), "package_paths": {"renamed_pkg": str(share)}}
    raw["robot"].pop("builtin", None)
    cfg2 = parse_config(raw, None)
    m = RobotModel.from_config(cfg2)
    sink = RerunSink(tmp_path / "renamed.rrd", cfg2, m)
    feed(sink, make_log(m, cfg2, n=2, violating=()))
    assert not [n for n in sink.notes if "could not be resolved" in n]
    ents = read_rrd(sink.path)
    assert any("Asset3D:blob" in e.static for e in ents.values())
