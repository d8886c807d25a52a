"""Model plausibility (CONTRACT §3): massless bodies, assume_massless, joint/link name clashes."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ssmcheck.errors import ConfigError
from ssmcheck.robot import RobotModel

from .ros_industrial import IRB2400_JOINTS, irb2400_urdf, z1_name_clash_urdf

ARMATURE = [0.3, 0.3, 0.3, 0.1, 0.1, 0.1]  # what the old B(q) message suggested


@pytest.mark.req("SSM-REQ-080")
def test_urdf_without_inertials_plus_armature_is_a_configuration_error(write_urdf):
    with pytest.raises(ConfigError, match='joint_1 .links "link_1". carries no mass') as err:
        RobotModel.from_urdf(write_urdf(irb2400_urdf()), armature=ARMATURE)
    assert err.value.one_line().startswith("configuration error: ")
    assert "assume_massless" in err.value.cause


def test_the_last_body_lists_the_links_welded_to_it(write_urdf):
    """link_6 and tool0 (a fixed joint) are one body: both named, in one error."""
    links = ["link_1", "link_2", "link_3", "link_4", "link_5"]
    with pytest.raises(ConfigError, match='joint_6 .links "link_6", "tool0".'):
        RobotModel.from_urdf(write_urdf(irb2400_urdf()), armature=ARMATURE, assume_massless=links)


@pytest.mark.req("SSM-REQ-080")
def test_assume_massless_excuses_the_bodies_and_is_stated(write_urdf):
    links = ["link_1", "link_2", "link_3", "link_4", "link_5", "link_6", "tool0"]
    m = RobotModel.from_urdf(write_urdf(irb2400_urdf()), armature=ARMATURE, assume_massless=links)
    stated = [a for a in m.assumptions if "assumed massless" in a]
    assert len(stated) == 6 and "links link_6, tool0 (moved by joint joint_6)" in stated[-1]
    assert m.joint_names == IRB2400_JOINTS
    np.testing.assert_allclose(m.lower[:3], [-3.1416, -1.7453, -1.0472])
    np.testing.assert_allclose(m.upper[:3], [3.1416, 1.9199, 1.1345])


def test_assume_massless_naming_an_unknown_link_is_a_configuration_error(write_urdf):
    with pytest.raises(ConfigError, match="assume_massless names no link of the model: link_9"):
        RobotModel.from_urdf(write_urdf(irb2400_urdf()), armature=ARMATURE, assume_massless=["link_9"])


def test_a_massless_tool_frame_welded_to_a_heavy_link_is_fine(panda_locked):
    """panda_hand_tcp / panda_link8 carry no inertial of their own: the body does."""
    assert not [a for a in panda_locked.assumptions if "massless" in a]


def test_a_joint_and_a_link_sharing_a_name_work(write_urdf):
    """Plain getFrameId raises "Several frames match the filter" here."""
    path = write_urdf(z1_name_clash_urdf())
    raw = pin.buildModelFromUrdf(str(path))
    with pytest.raises(ValueError, match="Several frames"):
        raw.getFrameId("gripperStator")
    m = RobotModel.from_urdf(path, segments=[("link02", "gripperStator")], tool_frame="gripperStator")
    q = np.array([0.3, 0.7])
    tip, _ = m.tool(q)
    # independent: link02 origin at z = 0.1035, rotated by joint2 about y then joint1 about z
    r = 0.35 * np.array([np.cos(0.7), 0.0, -np.sin(0.7)])
    expected = np.array([np.cos(0.3) * r[0], np.sin(0.3) * r[0], 0.1035 + r[2]])
    np.testing.assert_allclose(tip, expected, atol=1e-12)
    np.testing.assert_allclose(m.frame_position("gripperStator", q), expected, atol=1e-12)
    m2 = RobotModel.from_urdf(path, payload={"frame": "gripperStator", "mass": 0.2})
    assert m2.tool_frame == "gripperStator"
