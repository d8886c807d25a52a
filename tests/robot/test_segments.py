"""Segment validation (rigid attachment) and derivation from the joint chain."""

from __future__ import annotations

import numpy as np
import pytest

from ssmcheck.errors import ConfigError
from ssmcheck.robot import RobotModel

from .conftest import TWO_LINK_URDF

HELD = {"panda_finger_joint1": 0.02}


def test_rigid_segment_across_a_joint_whose_axis_passes_through_frame_b(panda_urdf):
    """panda_link3 rotates about joint 3, but its origin is fixed in panda_link2: accepted."""
    m = RobotModel.from_urdf(panda_urdf, segments=[["panda_link2", "panda_link3"]], fixed_joints=HELD)
    assert m.segments == (("panda_link2", "panda_link3"),)
    assert m.segment_labels == ("panda_link2->panda_link3",)
    assert not m.segments_derived
    assert m.tool_frame == "panda_link3"
    st = m.state(np.array([0.3, -0.5, 1.1, -2.0, 0.2, 1.5, 0.4]))
    assert np.linalg.norm(st.r_b[0] - st.r_a[0]) == pytest.approx(0.316, abs=1e-12)


@pytest.mark.req("SSM-REQ-015")
def test_segment_across_a_moving_joint_is_rejected_naming_it(panda_urdf):
    """panda_link4's origin is offset 0.0825 m from joint 3's axis: it moves in panda_link2."""
    segs = [["panda_link2", "panda_link3"], ["panda_link2", "panda_link4"]]
    with pytest.raises(ConfigError) as err:
        RobotModel.from_urdf(panda_urdf, segments=segs, fixed_joints=HELD, config_file="cell.toml")
    e = err.value
    assert e.where == "robot.segments[1]" and e.file == "cell.toml"
    assert "[panda_link2, panda_link4]" in e.cause and "not fixed" in e.cause


def test_unknown_frame_is_rejected(panda_urdf):
    with pytest.raises(ConfigError, match="no frame 'panda_link9'") as err:
        RobotModel.from_urdf(panda_urdf, segments=[["panda_link2", "panda_link9"]])
    assert err.value.where == "robot.segments[0]"


def test_panda_zero_length_segments_are_dropped_when_derived(panda_locked):
    m = panda_locked
    assert m.segments_derived
    assert m.segments == (
        ("panda_link2", "panda_link3"),
        ("panda_link3", "panda_link4"),
        ("panda_link4", "panda_link5"),
        ("panda_link6", "panda_link7"),
        ("panda_link7", "panda_hand_tcp"),
    )
    notes = " | ".join(m.notes)
    assert "panda_link5->panda_link6 dropped: zero length" in notes
    assert "panda_link1->panda_link2 dropped: zero length" in notes
    assert "panda_link0->panda_link1 dropped: it cannot move" in notes
    for st in m.states(np.random.default_rng(1).uniform(-1, 1, size=(5, 7))):
        assert np.all(np.linalg.norm(st.r_b - st.r_a, axis=1) > 0.05)


def test_explicit_zero_length_segment_is_kept_as_a_point(panda_urdf):
    m = RobotModel.from_urdf(panda_urdf, segments=[["panda_link5", "panda_link6"]], fixed_joints=HELD)
    st = m.state(np.array([0.3, -0.5, 1.1, -2.0, 0.2, 1.5, 0.4]))
    np.testing.assert_allclose(st.r_a, st.r_b, atol=1e-12)
    np.testing.assert_allclose(st.J_a, st.J_b, atol=1e-12)
    assert any("zero length" in n for n in m.notes)


def test_panda_with_moving_fingers_stops_at_the_branch(panda_free):
    assert panda_free.segments[-1] == ("panda_link7", "panda_hand_tcp")
    assert any("branches" in n for n in panda_free.notes)


def test_tool_frame_bounds_the_derived_chain(panda_urdf):
    m = RobotModel.from_urdf(panda_urdf, tool_frame="panda_link7", fixed_joints=HELD)
    assert m.tool_frame == "panda_link7"
    assert m.segments[-1] == ("panda_link6", "panda_link7")
    with pytest.raises(ConfigError, match="no frame") as err:
        RobotModel.from_urdf(panda_urdf, tool_frame="tcp")
    assert err.value.where == "robot.tool_frame"


@pytest.mark.req("SSM-REQ-015")
def test_derived_ur5_segments():
    m = RobotModel.from_builtin("ur5")
    assert m.segments[0] == ("shoulder_link", "upper_arm_link")
    assert m.segments[-1] == ("wrist_3_link", "tool0") and m.tool_frame == "tool0"
    assert len(m.segments) == 6


def test_prismatic_chain_cannot_be_derived(write_urdf):
    text = TWO_LINK_URDF.replace('type="continuous"', 'type="prismatic"').replace(
        '<axis xyz="1 0 1"/>', '<axis xyz="1 0 0"/><limit lower="0" upper="0.2" effort="1" velocity="1"/>'
    )
    with pytest.raises(ConfigError, match="prismatic") as err:
        RobotModel.from_urdf(write_urdf(text))
    assert err.value.where == "robot.segments"
    # explicit segments around the prismatic joint are fine
    m = RobotModel.from_urdf(write_urdf(text), segments=[["base", "link1"], ["link2", "tip"]])
    assert m.segments == (("base", "link1"), ("link2", "tip"))
