"""ros2_control commands: std_msgs/Float64MultiArray and control_msgs/JointTrajectoryControllerState.

The same commanded velocities written as a sensor_msgs/JointState command, as a
Float64MultiArray (joints in `[topics] command_joints` order, here permuted) and as a
controller state (Humble `reference` and pre-Humble `desired` definitions) give identical
cycles; every commanded velocity equals the analytic trajectory's derivative.
"""

from __future__ import annotations

import numpy as np
import pytest
from mcap_ros2.writer import Writer

from ssmcheck.errors import InputError
from ssmcheck.logs import open_recording

from .logwriter import HEADER, JOINT_STATE_DEF, PANDA, SEP, T0, Spec, cell, stamp, traj_d, write_log

FLOAT64_ARRAY_DEF = (
    "MultiArrayLayout layout\nfloat64[] data\n"
    + SEP
    + "MSG: std_msgs/MultiArrayLayout\nMultiArrayDimension[] dim\nuint32 data_offset\n"
    + SEP
    + "MSG: std_msgs/MultiArrayDimension\nstring label\nuint32 size\nuint32 stride\n"
)
POINT_DEF = (
    "MSG: trajectory_msgs/JointTrajectoryPoint\nfloat64[] positions\nfloat64[] velocities\n"
    "float64[] accelerations\nfloat64[] effort\nbuiltin_interfaces/Duration time_from_start\n"
    + SEP
    + "MSG: builtin_interfaces/Duration\nint32 sec\nuint32 nanosec\n"
)
JTC_HUMBLE_DEF = (
    "std_msgs/Header header\nstring[] joint_names\n"
    "trajectory_msgs/JointTrajectoryPoint reference\ntrajectory_msgs/JointTrajectoryPoint feedback\n"
    "trajectory_msgs/JointTrajectoryPoint error\ntrajectory_msgs/JointTrajectoryPoint output\n"
    "trajectory_msgs/JointTrajectoryPoint desired\ntrajectory_msgs/JointTrajectoryPoint actual\n"
    + SEP
    + HEADER
    + SEP
    + POINT_DEF
)
JTC_FOXY_DEF = (
    "std_msgs/Header header\nstring[] joint_names\ntrajectory_msgs/JointTrajectoryPoint desired\n"
    "trajectory_msgs/JointTrajectoryPoint actual\ntrajectory_msgs/JointTrajectoryPoint error\n"
    + SEP
    + HEADER
    + SEP
    + POINT_DEF
)
ORDER = list(reversed(PANDA))  # the controller's joint order differs from the model's
SPEC = Spec(duration=1.0, command=False)


def point(vel=()):
    return {
        "positions": [],
        "velocities": list(vel),
        "accelerations": [],
        "effort": [],
        "time_from_start": stamp(0),
    }


def write(path, kind: str):
    """The SPEC log plus commands at every state stamp (log time = stamp) of the given kind."""
    w = Writer(str(path))
    write_log(path, SPEC, writer=w)
    defs = {
        "joint_state": JOINT_STATE_DEF,
        "array": FLOAT64_ARRAY_DEF,
        "humble": JTC_HUMBLE_DEF,
        "foxy": JTC_FOXY_DEF,
    }
    names = {
        "joint_state": "sensor_msgs/msg/JointState",
        "array": "std_msgs/msg/Float64MultiArray",
        "humble": "control_msgs/msg/JointTrajectoryControllerState",
        "foxy": "control_msgs/msg/JointTrajectoryControllerState",
    }
    schema = w.register_msgdef(names[kind], defs[kind])
    perm = [PANDA.index(n) for n in ORDER]
    for k in range(int(SPEC.duration * SPEC.state_rate) + 1):
        t = k / SPEC.state_rate
        ns = T0 + round(t * 1e9)
        vel = traj_d(t, 7)
        header = {"stamp": stamp(ns), "frame_id": ""}
        if kind == "joint_state":
            msg = {"header": header, "name": PANDA, "position": [], "velocity": list(vel), "effort": []}
        elif kind == "array":
            msg = {"layout": {"dim": [], "data_offset": 0}, "data": list(vel[perm])}
        else:
            ref = point(vel[perm])
            empty = point()
            fields = ("reference", "feedback", "error", "output", "desired", "actual")
            if kind == "foxy":
                fields = ("desired", "actual", "error")
            msg = {"header": header, "joint_names": ORDER, **{f: empty for f in fields}}
            msg["reference" if kind == "humble" else "desired"] = ref
        w.write_message("/joint_command", schema, msg, log_time=ns)
    w.finish()
    return path


def config(command_joints=True):
    extra = {"topics": {"command_joints": ORDER}} if command_joints else None
    return cell(extra=extra)


def cycles(path, cfg=None):
    rec = open_recording([path], cfg or config(), PANDA, [False] * 7)
    return list(rec.cycles())


@pytest.mark.req("SSM-REQ-063")
@pytest.mark.parametrize("kind", ["array", "humble", "foxy"])
def test_command_types_match_joint_state_command(tmp_path, kind):
    ref = cycles(write(tmp_path / "js.mcap", "joint_state"))
    got = cycles(write(tmp_path / f"{kind}.mcap", kind))
    assert len(got) == len(ref) > 5
    checked = 0
    for a, b in zip(got, ref):
        assert a.stamp_ns == b.stamp_ns and a.reason == b.reason
        assert np.array_equal(a.qd_cmd, b.qd_cmd)
        t = (a.stamp_ns - T0) / 1e9
        if a.qd_cmd is not None and abs(t * SPEC.state_rate - round(t * SPEC.state_rate)) < 1e-6:
            assert np.allclose(a.qd_cmd, traj_d(t, 7), atol=1e-12)  # independent: the analytic qd
            checked += 1
    assert checked > 5


@pytest.mark.req("SSM-REQ-063")
def test_array_without_command_joints_is_one_clear_error(tmp_path):
    path = write(tmp_path / "a.mcap", "array")
    with pytest.raises(InputError, match=r"command_joints"):
        cycles(path, config(command_joints=False))


def test_array_length_mismatch(tmp_path):
    path = write(tmp_path / "a.mcap", "array")
    cfg = cell(extra={"topics": {"command_joints": ORDER[:6]}})
    with pytest.raises(InputError, match=r"7 values .* names 6 joints"):
        cycles(path, cfg)


def test_command_joints_config_validated():
    from ssmcheck.errors import ConfigError

    with pytest.raises(ConfigError, match="command_joints"):
        cell(extra={"topics": {"command_joints": "panda_joint1"}})
    assert config().topics.command_joints == tuple(ORDER)
    assert "command_joints" not in cell().resolved()["topics"]  # existing configs keep their hash
