"""Eye-in-hand clouds: a camera fixed to panda_hand while the arm moves (CONTRACT §3, issue 15).

The camera frame is fixed to panda_hand by /tf_static or by the [cloud] transform; the cloud
points are written in the camera frame. The expected base-frame points come from pinocchio
called directly on the URDF (not the project's robot code) at q linearly interpolated, in the
test, between the joint states on both sides of each cloud's stamp (clouds are stamped 3 ms
after a joint state, so q at the stamp is never a logged sample).
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from mcap.writer import CompressionType
from mcap_ros2.writer import Writer

from ssmcheck.audit.timeline import open_timeline
from ssmcheck.config import parse_config, transform_matrix
from ssmcheck.errors import InputError
from ssmcheck.logs.windowing import merge_windows
from ssmcheck.robot import RobotModel, builtin_urdf_path

from .logwriter import (
    JOINT_STATE_DEF,
    PANDA,
    POINT_CLOUD2_DEF,
    T0,
    TF_DEF,
    cell,
    cloud_msg,
    stamp,
    tf_msg,
    traj,
    traj_d,
)

CAM_T = (0.05, -0.02, 0.06)  # camera in panda_hand [m]
CAM_Q = (0.0, math.sin(0.35), 0.0, math.cos(0.35))  # xyzw: 0.7 rad about y
STATE_RATE, CLOUD_RATE = 100.0, 10.0  # [Hz]
CLOUD_SHIFT = 0.003  # [s] cloud stamps after the state at k / STATE_RATE
DURATION = 3.0  # [s]
STALE = (0.95, 1.06)  # [s] no joint state strictly inside: the cloud at 1.003 s has no q


def cam_points(t: float) -> tuple[np.ndarray, np.ndarray]:
    """Cloud points in the camera frame [m] (a 'human' about 0.5 m along its z axis), labels 0 / 3."""
    rng = np.random.default_rng(round(t * 1000))  # the stamp in whole ms: the same on both sides
    xyz = np.array([0.0, 0.1 * math.sin(t), 0.5]) + 0.1 * rng.standard_normal((40, 3))
    return xyz, np.where(np.arange(40) % 2, 3, 0)


def write(
    path: Path, *, frame: str = "camera", tf: bool = True, stale: bool = False, placed: bool = False
) -> Path:
    """States at STATE_RATE, clouds at CLOUD_RATE + CLOUD_SHIFT in `frame`, /tf_static camera.

    placed: the clouds carry expected_points (base frame, float64) instead of the camera's.
    """
    events = []
    with open(path, "wb") as fh:
        w = Writer(fh, chunk_size=32 * 1024, compression=CompressionType.ZSTD)
        js = w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_DEF)
        pc = w.register_msgdef("sensor_msgs/msg/PointCloud2", POINT_CLOUD2_DEF)
        if tf:
            tfs = w.register_msgdef("tf2_msgs/msg/TFMessage", TF_DEF)
            w.write_message("/tf_static", tfs, tf_msg("panda_hand", "camera", CAM_T, CAM_Q), log_time=T0)
        for k in range(int(DURATION * STATE_RATE) + 1):
            t = k / STATE_RATE
            if stale and STALE[0] < t < STALE[1]:
                continue
            ns = T0 + round(t * 1e9)
            msg = {
                "header": {"stamp": stamp(ns), "frame_id": ""},
                "name": PANDA,
                "position": list(traj(t, 7)),
                "velocity": list(traj_d(t, 7)),
                "effort": [],
            }
            events.append((ns + 1_000_000, "/joint_states", js, msg))
        for k in range(int(DURATION * CLOUD_RATE)):
            t = k / CLOUD_RATE + CLOUD_SHIFT
            ns = T0 + round(t * 1e9)
            xyz, label = cam_points(t)
            kind = 8 if placed else 7  # float64 / float32 coordinates
            xyz = expected_points(round(t * 1000) / 1000) if placed else xyz
            msg = cloud_msg(ns, frame, xyz, label, xyz_type=kind)
            events.append((ns + 20_000_000, "/human/points", pc, msg))
        for log_time, topic, schema, msg in sorted(events, key=lambda e: e[0]):
            w.write_message(topic, schema, msg, log_time=log_time)
        w.finish()
    return path


def q_at(t: float) -> np.ndarray:
    """q [rad] at t [s]: linear between the logged states on both sides (computed here)."""
    k = math.floor(t * STATE_RATE + 1e-9)
    t0, t1 = k / STATE_RATE, (k + 1) / STATE_RATE
    a = (t - t0) / (t1 - t0)
    return (1 - a) * traj(t0, 7) + a * traj(t1, 7)


def expected_points(t: float, in_hand: bool = False) -> np.ndarray:
    """Base-frame points [m] of the cloud stamped t, by pinocchio on the URDF directly.

    in_hand: the cloud's points are in panda_hand's frame (else in the camera's).
    """
    model = pin.buildModelFromUrdf(str(builtin_urdf_path("panda")))
    data = model.createData()
    q = np.concatenate([q_at(t), np.zeros(model.nq - 7)])  # the fingers do not move the hand
    pin.framesForwardKinematics(model, data, q)
    hand = data.oMf[model.getFrameId("panda_hand", pin.FrameType.BODY)]
    link0 = data.oMf[model.getFrameId("panda_link0", pin.FrameType.BODY)]
    base_hand = link0.inverse() * hand
    cam = transform_matrix(CAM_T, CAM_Q)
    xyz = cam_points(t)[0].astype(np.float32).astype(float)  # as the float32 cloud carries them
    if not in_hand:
        xyz = xyz @ cam[:3, :3].T + cam[:3, 3]
    return xyz @ base_hand.rotation.T + base_hand.translation


HELD = {"robot": {"fixed_joints": {"panda_finger_joint1": 0.0}}}


def eih_cell(extra: dict | None = None):
    """The test cell: measured velocities (no command topic), the fingers held."""
    return cell(command=False, extra={**HELD, **(extra or {})})


CLOUD_TRANSFORM = {
    "cloud": {
        "transform": {
            "parent": "panda_hand",
            "child": "camera",
            "translation": list(CAM_T),
            "rotation_xyzw": list(CAM_Q),
        }
    }
}


@pytest.fixture(scope="module")
def model() -> RobotModel:
    return RobotModel.from_config(eih_cell())


def timeline_cycles(log: Path, cfg, model, window=None) -> list:
    rec = open_timeline([log], cfg, model, window=window)
    return list(rec.cycles()), rec


def cloud_time(c) -> float:
    """The cloud's stamp [s from T0], as written (whole milliseconds)."""
    return round((c.cloud_stamp_ns - T0) / 1e6) / 1e3


@pytest.mark.req("SSM-REQ-065")
@pytest.mark.parametrize("how", ["tf_static", "cloud_transform", "hand_frame"])
def test_points_follow_the_hand_at_the_cloud_stamp(tmp_path, model, how):
    extra = CLOUD_TRANSFORM if how == "cloud_transform" else None
    cfg = eih_cell(extra)
    if how == "hand_frame":  # the cloud published in panda_hand itself: no static transform at all
        log = write(tmp_path / "a.mcap", frame="panda_hand", tf=False)
    else:
        log = write(tmp_path / "a.mcap", tf=how == "tf_static")
    got, rec = timeline_cycles(log, cfg, model)
    assert len(got) > 250
    checked = [c for c in got if c.reason is None]
    assert len(checked) > 250
    held = {}
    for c in checked:
        t = cloud_time(c)
        want = expected_points(t, in_hand=how == "hand_frame")
        assert np.allclose(c.points, want, rtol=0.0, atol=1e-9), c.stamp_ns
        held.setdefault(c.cloud_stamp_ns, c.points)
        assert c.points is held[c.cloud_stamp_ns]  # every cycle keeps the points of the cloud's stamp
    assert any("eye-in-hand" in n for n in rec.info.notes)


def test_points_move_with_the_arm(tmp_path, model):
    """The same camera-frame cloud lands elsewhere as the hand moves (the test is not vacuous)."""
    got, _ = timeline_cycles(write(tmp_path / "a.mcap"), eih_cell(), model)
    firsts = {c.cloud_stamp_ns: c.points.mean(axis=0) for c in got if c.reason is None}
    centres = np.array(list(firsts.values()))
    assert np.ptp(centres, axis=0).max() > 0.1  # [m]


@pytest.mark.req("SSM-REQ-065")
def test_stale_joint_state_at_the_cloud_stamp_is_unverifiable(tmp_path, model):
    got, _ = timeline_cycles(write(tmp_path / "s.mcap", stale=True), eih_cell(), model)
    stale_cloud = T0 + round((1.0 + CLOUD_SHIFT) * 1e9)
    holding = [c for c in got if c.cloud_stamp_ns == stale_cloud]
    assert len(holding) > 5
    for c in holding:
        assert (
            c.reason is not None and "pose of camera link 'panda_hand' at the cloud stamp unknown" in c.reason
        )
    # cycles with fresh states of their own still hold the cloud: unverifiable for the cloud alone
    fresh = [c for c in holding if (c.stamp_ns - T0) / 1e9 > STALE[1]]
    want = "stale joint state on /joint_states: 0.053 s before, 0.057 s after the cloud stamp"
    assert fresh and all(c.reason.startswith("pose of camera link") and want in c.reason for c in fresh)
    assert all(";" not in c.reason for c in fresh)  # their own q is fine: the cloud is the only reason
    assert all(c.reason is None for c in got if c.cloud_stamp_ns > stale_cloud and c.stamp_ns - T0 > 1.2e9)


def test_unknown_frame_is_an_input_error(tmp_path, model):
    log = write(tmp_path / "u.mcap", frame="somewhere", tf=True)
    with pytest.raises(InputError, match="no transform from cloud frame 'somewhere'"):
        timeline_cycles(log, eih_cell(), model)


def test_windows_equal_one_pass(tmp_path, model):
    log = write(tmp_path / "w.mcap")
    cfg = eih_cell()
    one, rec_one = timeline_cycles(log, cfg, model)
    edges = [None, T0 + 700_000_000, T0 + 1_450_000_000, T0 + 2_200_000_000, None]
    parts, reports = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        cycles, rec = timeline_cycles(log, cfg, model, window=(lo, hi))
        parts += cycles
        reports.append(rec.window_report)
    for a, b in zip(reports[:-1], reports[1:]):
        assert a.end_state == b.start_state
    assert len(parts) == len(one)
    for a, b in zip(one, parts):
        assert a.stamp_ns == b.stamp_ns and a.reason == b.reason and a.cloud_stamp_ns == b.cloud_stamp_ns
        assert a.points.tobytes() == b.points.tobytes()
    merged = merge_windows(rec, reports)
    assert merged.notes == rec_one.info.notes
    assert any("eye-in-hand" in n for n in merged.notes)


CELL_TOML = (
    '[robot]\nbuiltin = "panda"\nbase_frame = "panda_link0"\n'
    "fixed_joints = { panda_finger_joint1 = 0.0 }\n"
    '[topics]\njoint_states = "/joint_states"\nhuman_cloud = "/human/points"\n'
    "[safety]\nstopping_time = 0.25\n"
    '[labels]\n0 = "skull_forehead"\n3 = "upper_arm"\n'
)


def verify(tmp: Path, log: Path) -> tuple[subprocess.CompletedProcess, list[dict]]:
    """`ssmcheck verify` of log with the test cell; (the run, the cycles table's rows)."""
    toml = tmp / "cell.toml"
    toml.write_text(CELL_TOML)
    out = tmp / f"{log.stem}.csv"
    run = [sys.executable, "-m", "ssmcheck", "verify", str(log), "--config", str(toml), "--cycles", str(out)]
    done = subprocess.run(run, capture_output=True, text=True)
    rows = list(csv.DictReader(out.open())) if out.exists() else []
    return done, rows


def segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance [m] of each point p (N, 3) to the segment a-b."""
    ab = b - a
    s = np.clip((p - a) @ ab / max(float(ab @ ab), 1e-300), 0.0, 1.0)
    return np.linalg.norm(p - (a + s[:, None] * ab), axis=1)


@pytest.mark.req("SSM-REQ-065")
def test_verdict_against_independent_kinematics(tmp_path, model):
    """The eye-in-hand log gives the cycles table of the same scene logged in the base frame.

    The base-frame log's clouds are the test's own pinocchio placement of the camera points
    (float64); the eye-in-hand minimum distances also match the test's own computation from
    pinocchio's segment end points at the cycle's q and the cloud's placement at its stamp.
    """
    eih_run, eih = verify(tmp_path, write(tmp_path / "eih.mcap"))
    base_run, base = verify(
        tmp_path, write(tmp_path / "base.mcap", frame="panda_link0", tf=False, placed=True)
    )
    assert eih_run.returncode == base_run.returncode == 0, eih_run.stderr + base_run.stderr
    assert len(eih) == len(base) > 250
    for a, b in zip(eih, base):
        # the binding segment is not compared: the nearest point often lies nearest to a joint
        # two segments share, and the last bit of rounding picks one of them
        assert (a["stamp_ns"], a["status"], a["cloud_stamp_ns"]) == (
            b["stamp_ns"],
            b["status"],
            b["cloud_stamp_ns"],
        )
        for col in ("utilisation", "min_distance", "margin", "delta"):
            if a[col] == "" or b[col] == "":
                assert a[col] == b[col], col
            else:
                assert float(a[col]) == pytest.approx(float(b[col]), abs=1e-9), col
    pm = pin.buildModelFromUrdf(str(builtin_urdf_path("panda")))
    data = pm.createData()
    for row in eih[::7]:
        t = round((int(row["stamp_ns"]) - T0) / 1e6) / 1e3
        pin.framesForwardKinematics(pm, data, np.concatenate([q_at(t), np.zeros(pm.nq - 7)]))
        pos = {f.name: data.oMf[i].translation for i, f in enumerate(pm.frames)}
        points = expected_points(round((int(row["cloud_stamp_ns"]) - T0) / 1e6) / 1e3)
        d = min(segment_distance(points, pos[x], pos[y]).min() for x, y in model.segments)
        assert float(row["min_distance"]) == pytest.approx(d, abs=1e-6)


def test_unknown_frame_exits_2(tmp_path):
    done, _ = verify(tmp_path, write(tmp_path / "b.mcap", frame="somewhere"))
    assert done.returncode == 2
    assert "no transform from cloud frame 'somewhere'" in done.stderr


def inspect_json(tmp: Path, log: Path) -> dict:
    """`ssmcheck inspect LOG --config --json` of log with the test cell."""
    toml = tmp / "cell.toml"
    toml.write_text(CELL_TOML)
    run = [sys.executable, "-m", "ssmcheck", "inspect", str(log), "--config", str(toml), "--json"]
    return json.loads(subprocess.run(run, capture_output=True, text=True, check=False).stdout)


def test_inspect_config_accepts_the_wrist_camera_and_flags_an_unknown_frame(tmp_path):
    good = inspect_json(tmp_path, write(tmp_path / "g.mcap"))
    assert good["problems"] == []
    assert good["config"]["cycles"]["cycles"] > 250 and good["config"]["cycles"]["unverifiable"] == 0
    bad = inspect_json(tmp_path, write(tmp_path / "u.mcap", frame="somewhere"))
    assert any("no transform from cloud frame 'somewhere'" in p for p in bad["problems"])


@pytest.mark.parametrize("window_s", [0.7, 1.3])
def test_audit_windows_give_the_one_pass_outputs(tmp_path, window_s):
    """The audit split over windows (--jobs) writes the one pass's cycles table and verdict."""
    from ssmcheck.audit import AuditOptions, audit_recording, plan_windows
    from ssmcheck.audit.windows import audit_windows
    from ssmcheck.config import load_config
    from ssmcheck.logs import open_recording
    from ssmcheck.report.tables import write_cycles
    from ssmcheck.report.verdict import build_verdict, dumps

    toml = tmp_path / "cell.toml"
    toml.write_text(CELL_TOML)
    cfg = load_config(toml)
    model = RobotModel.from_config(cfg)
    log = write(tmp_path / "s.mcap", stale=True)  # with cycles unverifiable for their cloud alone
    one = audit_recording(log, cfg, model)
    assert any("pose of camera link" in str(r) for r in one.cycles["reason"])
    opts = AuditOptions(jobs=2, window_s=window_s)
    rec = open_recording([log], cfg, model.joint_names, model.continuous, hash_files=False)
    assert len(plan_windows(rec, cfg, opts)) >= 3
    windowed = audit_windows([log], rec, cfg, model, opts, None)
    assert windowed is not None  # the window path itself, not the one-pass fallback

    def outputs(name: str, result) -> tuple:
        path = tmp_path / f"{name}.csv"
        write_cycles(path, [result])
        return dumps(build_verdict([result])), path.read_bytes()

    assert outputs("w", windowed) == outputs("one", one)


def test_model_moving_frames_and_link_pose(model):
    """RobotModel as the reader's LinkPoses: which frames move, and their poses by pinocchio."""
    moving = model.moving_frames
    assert {"panda_hand", "panda_link7", "panda_link1", "panda_hand_tcp"} <= moving
    assert not {"panda_link0", "universe"} & moving
    assert model.link_pose("no_such_frame", q_at(0.5)) is None
    pm = pin.buildModelFromUrdf(str(builtin_urdf_path("panda")))
    data = pm.createData()
    for t in (0.0, 0.505, 1.7):
        pin.framesForwardKinematics(pm, data, np.concatenate([q_at(t), np.zeros(pm.nq - 7)]))
        want = data.oMf[pm.getFrameId("panda_hand", pin.FrameType.BODY)].homogeneous
        assert np.allclose(model.link_pose("panda_hand", q_at(t)), want, rtol=0.0, atol=1e-12)


def test_base_frame_above_the_urdf_root(tmp_path):
    """base_frame is not the URDF root (the arm on a tilted pedestal): poses are in base_frame."""
    text = builtin_urdf_path("panda").read_text()
    pedestal = (
        '<link name="world"/><link name="base"/>'
        '<joint name="to_base" type="fixed"><parent link="world"/><child link="base"/>'
        '<origin xyz="2.0 -1.0 0.3" rpy="0.0 0.0 1.1"/></joint>'
        '<joint name="pedestal" type="fixed"><parent link="base"/><child link="panda_link0"/>'
        '<origin xyz="0.1 0.2 0.8" rpy="0.3 -0.2 0.5"/></joint>'
    )
    urdf = tmp_path / "panda_on_pedestal.urdf"
    urdf.write_text(text.replace("</robot>", pedestal + "</robot>"))
    cfg = parse_config(
        {
            "robot": {"urdf": str(urdf), "base_frame": "base", "fixed_joints": {"panda_finger_joint1": 0.0}},
            "topics": {"joint_states": "/joint_states", "human_cloud": "/human/points"},
            "safety": {"stopping_time": 0.25},
            "labels": {"0": "skull_forehead", "3": "upper_arm"},
        },
        None,
    )
    model = RobotModel.from_config(cfg)
    got, _ = timeline_cycles(write(tmp_path / "p.mcap"), cfg, model)
    checked = [c for c in got if c.reason is None]
    assert len(checked) > 250
    pm = pin.buildModelFromUrdf(str(urdf))
    data = pm.createData()
    cam = transform_matrix(CAM_T, CAM_Q)
    for c in checked[::5]:
        t = cloud_time(c)
        pin.framesForwardKinematics(pm, data, np.concatenate([q_at(t), np.zeros(pm.nq - 7)]))
        base = data.oMf[pm.getFrameId("base", pin.FrameType.BODY)]
        hand = base.inverse() * data.oMf[pm.getFrameId("panda_hand", pin.FrameType.BODY)]
        xyz = cam_points(t)[0].astype(np.float32).astype(float) @ cam[:3, :3].T + cam[:3, 3]
        want = xyz @ hand.rotation.T + hand.translation
        assert np.allclose(c.points, want, rtol=0.0, atol=1e-9)
