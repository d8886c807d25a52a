"""Cycles from ROS 2 logs (CONTRACT §3): interpolation, hold, staleness, frames, gaps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ssmcheck.errors import InputError
from ssmcheck.logs import open_recording

from .logwriter import PANDA, T0, UR5, Spec, cell, traj, traj_d


def read(path, cfg, names=PANDA, continuous=None):
    rec = open_recording([path], cfg, names, continuous or [False] * len(names))
    return rec, list(rec.cycles())


def t_of(c):
    return (c.stamp_ns - T0) / 1e9


@pytest.mark.req("SSM-REQ-030")
@pytest.mark.parametrize("names,base", [(PANDA, "panda_link0"), (UR5, "base_link")])
def test_q_at_cloud_stamp_matches_trajectory(make_log, names, base):
    # clouds on the state grid here; off-grid interpolation: test_interpolation_error_within_bound
    path = make_log(names=names, base=base, cloud_kwargs={})
    cfg = cell(names=names, base=base)
    rec, cycles = read(path, cfg, names)
    # one cycle per state / command stamp (100 Hz over 3 s), the 31 clouds among them
    assert len(cycles) == 301 and all(c.reason is None for c in cycles)
    assert sum(c.event == "cloud+command+state" for c in cycles) == 31
    assert {c.event for c in cycles} == {"cloud+command+state", "command+state"}
    for c in cycles:
        assert np.allclose(c.q, traj(t_of(c), len(names)), atol=1e-12)
        assert np.allclose(c.qd_cmd, traj_d(t_of(c), len(names)), atol=1e-12)
    assert rec.info.velocity_source == "command" and rec.info.has_measured_velocity
    assert rec.info.first_ns == T0 and not rec.info.damage and not rec.info.gaps


@pytest.mark.req("SSM-REQ-030")
def test_interpolation_error_within_bound(tmp_path):
    from .logwriter import write_log

    spec = Spec(state_rate=100.0, cloud_rate=7.0, duration=2.0)  # cloud stamps off the state grid
    path = write_log(tmp_path / "a.mcap", spec)
    _, cycles = read(path, cell())
    h = 0.01
    errs = []
    for c in cycles:
        assert c.reason is None
        err = np.abs(c.q - traj(t_of(c), 7))
        # linear interpolation error <= h^2/8 max|q''|; |q''| <= 0.3*2*(0.8*7)^2
        bound = h * h / 8 * 0.3 * 2 * (0.8 * 7) ** 2
        assert err.max() <= bound
        errs.append(err.max())
    assert max(errs) > 0  # really interpolated, not sampled on the grid


@pytest.mark.req("SSM-REQ-030")
def test_continuous_joint_interpolates_on_circle():
    from ssmcheck.logs.assembler import interpolate

    a, b = np.array([math.pi - 0.1, 0.0]), np.array([-math.pi + 0.1, 1.0])
    out = interpolate(a, b, 0.5, np.array([True, True]))
    assert abs(abs(out[0]) - math.pi) < 1e-12 and out[1] == 0.5
    out = interpolate(a, b, 0.5, np.array([False, False]))
    assert abs(out[0]) < 1e-12


@pytest.mark.req("SSM-REQ-032")
def test_old_command_makes_cycle_unverifiable(make_log):
    path = make_log(command_stop=1.5)
    _, cycles = read(path, cell())
    for c in cycles:
        if t_of(c) < 1.5 + 1e-9:
            assert c.reason is None
        elif t_of(c) > 1.5 + 0.1:
            assert c.reason and "too old" in c.reason and c.qd_cmd is None


@pytest.mark.req("SSM-REQ-031")
def test_state_gap_makes_cycle_unverifiable(make_log):
    path = make_log(state_gap=(0.95, 1.25))
    _, cycles = read(path, cell())
    bad = {round(t_of(c), 1) for c in cycles if c.reason}
    assert bad == {1.0, 1.1, 1.2}
    assert all("stale joint state" in c.reason and c.q is None for c in cycles if c.reason)


@pytest.mark.req("SSM-REQ-034")
def test_nan_joint_state_is_unverifiable(make_log):
    path = make_log(nan_state_at=1.0)
    _, cycles = read(path, cell())
    bad = [c for c in cycles if c.reason]
    assert [round(t_of(c), 1) for c in bad] == [1.0]
    assert "non-finite joint position" in bad[0].reason


@pytest.mark.req("SSM-REQ-055")
def test_nan_points_dropped_and_counted(make_log):
    path = make_log(nan_points=5)
    rec, cycles = read(path, cell())
    assert all(c.n_dropped == 5 and len(c.points) == 35 and c.reason is None for c in cycles)
    assert np.isfinite(cycles[0].points).all()
    assert any("175" in n or "dropped" in n for n in rec.info.notes)


@pytest.mark.req("SSM-REQ-055")
def test_all_points_nan_is_unverifiable(make_log):
    path = make_log(nan_points=40)
    _, cycles = read(path, cell())
    assert all(c.reason and "all 40 cloud points dropped" in c.reason for c in cycles)


@pytest.mark.req("SSM-REQ-058")
def test_camera_frame_with_tf_static_gives_same_points(tmp_path):
    from .logwriter import write_log

    base = write_log(tmp_path / "base.mcap", Spec())
    cam = write_log(tmp_path / "cam.mcap", Spec(camera_frame="camera_depth_optical_frame"))
    _, a = read(base, cell())
    rec, b = read(cam, cell())
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert y.frame_id == "camera_depth_optical_frame"
        # float32 storage in the camera frame: compare with the base log's float32 points
        assert np.abs(x.points - y.points).max() < 1e-6
    assert any("transformed" in n for n in rec.info.notes)


@pytest.mark.req("SSM-REQ-059")
def test_camera_frame_identical_to_1e9_with_float64(tmp_path):
    from .logwriter import write_log

    kw = {"cloud_kwargs": {"xyz_type": 8}}
    base = write_log(tmp_path / "base.mcap", Spec(**kw))
    cam = write_log(tmp_path / "cam.mcap", Spec(camera_frame="cam", **kw))
    _, a = read(base, cell())
    _, b = read(cam, cell())
    assert max(np.abs(x.points - y.points).max() for x, y in zip(a, b)) < 1e-9


@pytest.mark.req("SSM-REQ-058")
def test_fixed_config_transform(tmp_path):
    from .logwriter import human_points, write_log

    spec = Spec(camera_frame="cam", cloud_kwargs={"xyz_type": 8})
    path = write_log(tmp_path / "cam.mcap", spec)
    # remove /tf_static knowledge by using a config transform for a differently named frame
    cfg = cell(
        extra={
            "cloud": {
                "transform": {
                    "parent": "panda_link0",
                    "child": "cam",
                    "translation": list(spec.cam_translation),
                    "rotation_xyzw": list(spec.cam_quat),
                }
            }
        }
    )
    _, cycles = read(path, cfg)
    xyz, _ = human_points(0.0)
    assert np.abs(cycles[0].points - xyz).max() < 1e-9


@pytest.mark.req("SSM-REQ-058")
def test_unknown_frame_is_input_error(tmp_path):
    from .logwriter import write_log

    path = write_log(tmp_path / "cam.mcap", Spec(camera_frame="cam"))
    rec = open_recording([path], cell(base="world"), PANDA, [False] * 7)
    with pytest.raises(InputError, match="no transform from cloud frame 'cam' to base frame 'world'"):
        list(rec.cycles())


@pytest.mark.req("SSM-REQ-033")
def test_camera_dropout_is_unverifiable_interval(make_log):
    path = make_log(duration=5.0, cloud_gap=(1.0, 3.0))
    rec, cycles = read(path, cell())
    gaps = [g for g in rec.info.gaps if "camera dropout" in g.reason]
    assert len(gaps) == 1
    g = gaps[0]
    # unverifiable from the last cloud + max_cloud_period (0.5 s, held until then) to the next cloud
    assert g.start_ns == T0 + 1_500_000_000 and g.end_ns == T0 + 3_000_000_000
    assert "2.00 s" in g.reason
    for c in cycles:
        old = c.stamp_ns - c.cloud_stamp_ns > 500_000_000
        assert old == (g.start_ns < c.stamp_ns < g.end_ns)
        assert (c.reason is not None and c.reason.startswith("cloud too old")) == old


@pytest.mark.req("SSM-REQ-014")
def test_no_command_topic_uses_measured_velocity(make_log):
    path = make_log(command=False)
    rec, cycles = read(path, cell(command=False))
    assert rec.info.velocity_source == "measured"
    for c in cycles:
        assert c.qd_cmd is None and c.reason is None
        assert np.allclose(c.qd_meas, traj_d(t_of(c), 7), atol=1e-12)


@pytest.mark.req("SSM-REQ-036")
def test_no_velocity_no_command_is_unverifiable(make_log):
    path = make_log(command=False, velocity=False)
    rec, cycles = read(path, cell(command=False))
    assert not rec.info.has_measured_velocity
    assert all("no measured joint velocity" in c.reason for c in cycles)


@pytest.mark.req("SSM-REQ-057")
def test_unmapped_label_is_input_error(make_log):
    path = make_log(label_override=7)
    rec = open_recording([path], cell(), PANDA, [False] * 7)
    with pytest.raises(InputError, match="unmapped label 7") as exc:
        list(rec.cycles())
    assert exc.value.where == "/human/points" and str(path) in exc.value.file


@pytest.mark.req("SSM-REQ-057")
def test_ignored_label_dropped(make_log):
    path = make_log(label_override=9)
    cfg = cell(extra={"labels": {"ignore": [9]}})
    _, cycles = read(path, cfg)
    assert all(len(c.points) == 0 and c.n_dropped == 40 and c.reason is None for c in cycles)


@pytest.mark.req("SSM-REQ-054")
def test_missing_topic_is_input_error(make_log):
    path = make_log(command=False)
    with pytest.raises(InputError, match="topic not found") as exc:
        open_recording([path], cell(command=True), PANDA, [False] * 7)
    assert exc.value.where == "/joint_command"


@pytest.mark.req("SSM-REQ-060")
def test_missing_model_joint_is_input_error(make_log):
    path = make_log()
    rec = open_recording([path], cell(), PANDA + ["panda_joint8"], [False] * 8)
    with pytest.raises(InputError, match="panda_joint8"):
        list(rec.cycles())


@pytest.mark.req("SSM-REQ-060")
def test_joint_map_and_extra_joints(make_log):
    fr3 = [n.replace("panda", "fr3") for n in PANDA] + ["fr3_finger_joint1"]
    path = make_log(names=fr3)
    cfg = cell(extra={"robot": {"joint_map": {a: b for a, b in zip(fr3, PANDA)}}})
    rec, cycles = read(path, cfg)
    assert cycles[5].reason is None
    assert np.allclose(cycles[5].q, traj(t_of(cycles[5]), 8)[:7])
    assert any("fr3_finger_joint1" in n for n in rec.info.notes)


@pytest.mark.req("SSM-REQ-060")
def test_duplicate_joint_names_is_input_error(make_log):
    path = make_log(names=PANDA[:6] + ["panda_joint1"])
    rec = open_recording([path], cell(), PANDA[:6], [False] * 6)
    with pytest.raises(InputError, match="duplicate joint names"):
        list(rec.cycles())


@pytest.mark.req("SSM-REQ-054")
def test_not_mcap_is_input_error(tmp_path):
    p = tmp_path / "x.mcap"
    p.write_bytes(b"hello world, not a log")
    with pytest.raises(InputError, match="not an MCAP file"):
        open_recording([p], cell(), PANDA, [False] * 7)
