"""The robot when meshes cannot be shown: notes say so, segments still carry the pose."""

from __future__ import annotations

from types import SimpleNamespace

from rr_fakelog import feed, make_log
from rr_readback import read_rrd

from ssmcheck.rerun_rec import RerunSink
from ssmcheck.robot import RobotModel


def test_unresolvable_package_uris_are_reported(tmp_path, cfg, model):
    text = model.urdf_path.read_text().replace("package://example-robot-data/", "package://no-such-pkg/")
    urdf = tmp_path / "panda_nopkg.urdf"
    urdf.write_text(text)
    bad = RobotModel.from_urdf(urdf)
    log = make_log(bad, cfg, n=5, violating=())
    sink = RerunSink(tmp_path / "nopkg.rrd", cfg, bad)
    feed(sink, log)
    assert any("could not be resolved" in n for n in sink.notes)
    ents = read_rrd(sink.path)
    assert not any("Asset3D:blob" in e.static for e in ents.values())
    assert len(ents["/robot/joints/panda_joint1"].rows) == 5  # the pose is still recorded
    notes = [r["TextLog:text"][0] for r in ents["/events/recording"].rows]
    assert any("could not be resolved" in n for n in notes)


def test_without_urdf_the_segments_remain(tmp_path, cfg, model):
    stub = SimpleNamespace(
        urdf_path=None,
        package_dirs=[],
        base_frame=model.base_frame,
        segment_labels=model.segment_labels,
        urdf_joint_values=model.urdf_joint_values,
        state=model.state,
        joint_names=model.joint_names,
    )
    log = make_log(model, cfg, n=4, violating=())
    sink = RerunSink(tmp_path / "nourdf.rrd", cfg, stub)
    feed(sink, log)
    ents = read_rrd(sink.path)
    assert not any(p.startswith("/robot/joints") for p in ents)
    assert len(ents["/world/segments"].rows_with("LineStrips3D:strips")) == 4
    assert any("segments only" in n for n in sink.notes)
