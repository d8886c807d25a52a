"""The recording of a short violating log, read back from the .rrd file (strict mode on)."""

from __future__ import annotations

import numpy as np
import pytest
from rr_fakelog import PERIOD, T0, feed, make_log
from rr_readback import read_rrd, stamps_ns

from ssmcheck.rerun_rec import RerunSink
from ssmcheck.rerun_rec.series import SERIES


@pytest.fixture(scope="module")
def recorded(tmp_path_factory, cfg, model):
    import rerun as rr

    rr.set_strict_mode(True)
    log = make_log(model, cfg, n=30, unverifiable=(14,), empty=(25,))
    path = tmp_path_factory.mktemp("rrd") / "violating.rrd"
    sink = RerunSink(path, cfg, model)
    feed(sink, log)
    return log, sink, read_rrd(path)


@pytest.mark.req("SSM-REQ-132")
def test_size_is_reported_and_file_exists(recorded):
    log, sink, _ = recorded
    assert sink.size_bytes == sink.path.stat().st_size > 0
    assert sink.n_cycles == len(log.cycles)


def test_one_labelled_cloud_per_cycle(recorded, cfg):
    log, _, ents = recorded
    human = ents["/world/human"]
    clouds = human.rows_with("Points3D:positions")
    assert [r["cycle"] for r in clouds] == list(range(len(log.cycles)))
    for row, cycle in zip(clouds, log.cycles):
        pos = np.array(row["Points3D:positions"], dtype=float).reshape(-1, 3)
        np.testing.assert_allclose(pos, cycle.points, atol=1e-6)  # float32 on disk
        assert (row["Points3D:class_ids"] or []) == cycle.region.tolist()
    assert len(clouds[25]["Points3D:positions"]) == 0  # empty cloud: logged, no human shown
    assert set(clouds[0]["Points3D:class_ids"]) == {
        cfg.region_names().index(n) for n in ("upper_arm", "hand", "chest")
    }
    assert human.static["CoordinateFrame:frame"] == ["panda_link0"]


def test_annotation_context_names_every_region(recorded, cfg):
    _, _, ents = recorded
    (ctx,) = ents["/world"].static["AnnotationContext:context"]
    by_id = {c["class_id"]: c["class_description"]["info"] for c in ctx}
    names = cfg.region_names()
    assert sorted(by_id) == list(range(len(names)))
    for i, name in enumerate(names):
        assert by_id[i]["label"] == name
        assert by_id[i]["color"] is not None


def test_every_time_column_is_non_null_and_equals_the_stamps(recorded):
    log, _, ents = recorded
    stamps = log.stamps
    checked = 0
    for path, ent in ents.items():
        for row in ent.rows:
            assert row.get("stamp") is not None, path
            if "cycle" in row and row["cycle"] is not None:
                assert stamps_ns([row["stamp"]])[0] == stamps[row["cycle"]], path
                checked += 1
            else:  # events: at a stamp of the log
                assert stamps_ns([row["stamp"]])[0] in set(stamps.tolist()), path
    assert checked > 10 * len(stamps)


def test_robot_meshes_and_joint_transforms(recorded, model):
    log, sink, ents = recorded
    meshes = [p for p, e in ents.items() if "/visual_geometries/" in p and "Asset3D:blob" in e.static]
    assert len(meshes) >= 8, "panda visual meshes resolved through ROS_PACKAGE_PATH"
    assert not any("/collision_geometries/" in p for p in ents)
    assert sink.notes == []
    posed = [c.index for c in log.cycles if c.q is not None]
    j1 = ents["/robot/joints/panda_joint1"]
    assert [r["cycle"] for r in j1.rows] == posed
    # joint 1 is a revolute z joint: the logged quaternion encodes q1 (clamp=False keeps it)
    for row in j1.rows:
        x, y, z, w = row["Transform3D:quaternion"][0]
        q1 = log.cycles[row["cycle"]].q[0]
        assert 2 * np.arctan2(z, w) == pytest.approx(q1, abs=1e-5)
        assert row["Transform3D:parent_frame"] == ["panda_link0"]


def test_segments_follow_the_state(recorded, model):
    log, _, ents = recorded
    seg = ents["/world/segments"]
    strips = seg.rows_with("LineStrips3D:strips")
    assert [r["cycle"] for r in strips] == [c.index for c in log.cycles if c.q is not None]
    for row in strips:
        st = log.states[row["cycle"]]
        got = np.array(row["LineStrips3D:strips"], dtype=float)
        np.testing.assert_allclose(got[:, 0], st.r_a, atol=1e-6)
        np.testing.assert_allclose(got[:, 1], st.r_b, atol=1e-6)
    cleared = [r["cycle"] for r in seg.rows_with("Clear:is_recursive")]
    assert cleared == [14]


def test_binding_arrow_from_link_to_human_point(recorded):
    log, _, ents = recorded
    arrows = ents["/world/binding"].rows_with("Arrows3D:origins")
    expected = [k for k, r in enumerate(log.rows) if r["binding_point_xyz"] is not None]
    assert [r["cycle"] for r in arrows] == expected
    for row in arrows:
        r = log.rows[row["cycle"]]
        np.testing.assert_allclose(row["Arrows3D:origins"][0], r["binding_link_xyz"], atol=1e-6)
        tip = np.add(row["Arrows3D:origins"][0], row["Arrows3D:vectors"][0])
        np.testing.assert_allclose(tip, r["binding_point_xyz"], atol=1e-5)
        label = row["Arrows3D:labels"][0]
        assert f"u={r['utilisation']:.3f}" in label and f"margin={r['margin']:.3f}" in label


def test_violation_highlight_only_on_violating_cycles(recorded):
    log, _, ents = recorded
    hi = ents["/world/violation"]
    bad = [k for k, r in enumerate(log.rows) if r["status"] == "violation"]
    assert [r["cycle"] for r in hi.rows_with("Arrows3D:origins")] == bad
    assert [r["cycle"] for r in hi.rows_with("Clear:is_recursive")] == [11, 22]


def test_time_series(recorded):
    log, _, ents = recorded
    for entity, (key, _, _) in SERIES.items():
        ent = ents["/" + entity]
        assert [r["cycle"] for r in ent.rows] == list(range(len(log.cycles)))
        got = np.array([r["Scalars:scalars"][0] for r in ent.rows], dtype=float)
        want = np.array([r[key] for r in log.rows], dtype=float)
        np.testing.assert_allclose(got, want, equal_nan=True)
        assert ent.static["SeriesLines:names"]


def test_each_violation_interval_is_marked_at_start_peak_and_end(recorded):
    log, _, ents = recorded
    assert len(log.result.violations) == 2
    rows = ents["/events/violations"].rows
    assert len(rows) == 3 * len(log.result.violations)
    assert all(r["TextLog:level"] == ["WARN"] for r in rows)
    first = log.result.info.first_ns
    expected = []
    for v in log.result.violations:
        expected += [v.start_ns, first + round(v.peak_t * 1e9), v.end_ns]
    assert sorted(stamps_ns([r["stamp"] for r in rows]).tolist()) == sorted(expected)
    texts = [r["TextLog:text"][0] for r in rows]
    assert any(t.startswith("violation 1: t=") for t in texts)
    assert "violation 1: peak" in texts and "violation 2: end" in texts
    unv = ents["/events/unverifiable"].rows
    assert len(unv) == 1 and "stale robot state" in unv[0]["TextLog:text"][0]


def test_blueprint_is_stored(recorded):
    from rerun.chunk import RrdReader

    _, sink, _ = recorded
    reader = RrdReader(sink.path)
    # the default layout, and (the log violates) the one that opens at the first violation
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 2
    for store in reader.blueprints():
        paths = {c.entity_path for c in reader.stream(store=store)}
        assert any("view" in p for p in paths)


def test_first_violation_is_selected_and_looped_from_its_peak(recorded):
    from rerun.chunk import RrdReader

    log, sink, _ = recorded
    v = log.result.violations[0]
    peak = log.result.info.first_ns + round(v.peak_t * 1e9)
    reader = RrdReader(sink.path)
    selections, loops = [], []
    for store in reader.blueprints():
        for chunk in reader.stream(store=store):
            if chunk.entity_path == "/time_panel":
                data = chunk.to_record_batch().to_pydict()
                selections += [x for x in data.get("TimePanelBlueprint:time_selection", []) if x]
                loops += [x for x in data.get("TimePanelBlueprint:loop_mode", []) if x]
    assert selections == [[{"min": peak, "max": v.end_ns + 1_000_000_000}]]
    assert loops  # played in a loop: once the cursor enters the selection it repeats from the peak


def test_stamps_are_the_log_stamps():
    assert T0 % 1_000_000_000 != 0 and PERIOD == 100_000_000  # ns precision is exercised
