"""Clouds in a fixed frame of the robot's own URDF (no /tf_static): transformed to the base frame.

The Panda URDF gets a `base` link (the configured base frame) carrying panda_link0 and a
camera mount by fixed joints; the clouds are published in `camera_mount` (and in
`panda_link0`). Expected points come from rotation matrices written out in the test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ssmcheck.errors import InputError
from ssmcheck.logs import open_recording
from ssmcheck.robot import builtin_urdf_path

from .logwriter import PANDA, T0, Spec, human_points, write_log

CAM_XYZ, CAM_RPY = (1.1, -0.4, 1.3), (0.2, 0.5, -1.0)
LINK0_XYZ = (0.0, 0.0, 0.8)  # the robot on a pedestal


def rot(r, p, y):
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


@pytest.fixture(scope="module")
def urdf(tmp_path_factory):
    text = builtin_urdf_path("panda").read_text()
    extra = (
        '<link name="base"/><link name="camera_mount"/>'
        '<joint name="pedestal" type="fixed"><parent link="base"/><child link="panda_link0"/>'
        f'<origin xyz="{" ".join(map(str, LINK0_XYZ))}" rpy="0 0 0"/></joint>'
        '<joint name="camera_joint" type="fixed"><parent link="base"/><child link="camera_mount"/>'
        f'<origin xyz="{" ".join(map(str, CAM_XYZ))}" rpy="{" ".join(map(str, CAM_RPY))}"/></joint>'
    )
    path = tmp_path_factory.mktemp("urdf") / "panda_cell.urdf"
    path.write_text(text.replace("</robot>", extra + "</robot>"))
    return path


def cycles(log, urdf):
    from ssmcheck.config import parse_config

    data = {
        "robot": {"urdf": str(urdf), "base_frame": "base", "fixed_joints": {"panda_finger_joint1": 0.0}},
        "topics": {"joint_states": "/joint_states", "human_cloud": "/human/points"},
        "safety": {"stopping_time": 0.25},
        "labels": {"0": "skull_forehead", "3": "upper_arm"},
    }
    cfg = parse_config(data, None)
    return list(open_recording([log], cfg, PANDA, [False] * 7).cycles())


@pytest.mark.parametrize("frame", ["camera_mount", "panda_link0"])
def test_cloud_in_urdf_fixed_frame(tmp_path, urdf, frame):
    log = write_log(tmp_path / "a.mcap", Spec(duration=0.5, base=frame))
    got = cycles(log, urdf)
    assert len(got) > 3
    if frame == "camera_mount":
        r, t = rot(*CAM_RPY), np.array(CAM_XYZ)
    else:
        r, t = np.eye(3), np.array(LINK0_XYZ)
    for c in got:
        secs = (c.cloud_stamp_ns - T0) / 1e9  # every cycle holds the cloud of its cloud_stamp_ns
        xyz, _ = human_points(round(secs * 10) / 10)
        assert np.allclose(c.points, xyz @ r.T + t, atol=1e-9)


def test_moving_link_frame_is_still_an_error(tmp_path, urdf):
    log = write_log(tmp_path / "b.mcap", Spec(duration=0.5, base="panda_hand"))
    with pytest.raises(InputError, match="no transform from cloud frame 'panda_hand'"):
        cycles(log, urdf)
