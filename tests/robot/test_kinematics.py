"""Positions and Jacobians against independent forward kinematics and finite differences."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ssmcheck.robot import RobotModel

from .conftest import PANDA_ARM, TWO_LINK_URDF, fd_jacobian, fk_positions

RNG = np.random.default_rng(42)


def panda_qfull(q: np.ndarray, finger: float = 0.02) -> np.ndarray:
    """Pinocchio configuration of the Panda, built by hand: arm, finger 1, finger 2 = finger 1."""
    return np.concatenate([q, [finger, finger]])


def panda_configs(k: int) -> np.ndarray:
    lo = np.array([-2.8, -1.7, -2.8, -3.0, -2.8, 0.0, -2.8])
    hi = np.array([2.8, 1.7, 2.8, -0.1, 2.8, 3.7, 2.8])
    return RNG.uniform(lo, hi, size=(k, 7))


def test_panda_joint_names(panda_locked, panda_free):
    assert panda_locked.joint_names == PANDA_ARM
    assert panda_locked.continuous == (False,) * 7
    assert panda_free.joint_names == PANDA_ARM + ("panda_finger_joint1",)
    assert "panda_finger_joint2" not in panda_free.joint_names  # mimic follower


@pytest.mark.parametrize("q", list(panda_configs(3)))
def test_panda_jacobians_match_finite_differences(panda_locked, q):
    m = panda_locked
    st = m.state(q)
    frames_a = [a for a, _ in m.segments]
    frames_b = [b for _, b in m.segments]
    pa = fk_positions(m, frames_a, panda_qfull(q))
    pb = fk_positions(m, frames_b, panda_qfull(q))
    np.testing.assert_allclose(st.r_a, pa, atol=1e-12)
    np.testing.assert_allclose(st.r_b, pb, atol=1e-12)
    for k, (a, b) in enumerate(m.segments):
        Ja = fd_jacobian(lambda x: fk_positions(m, [a], panda_qfull(x))[0], q)
        Jb = fd_jacobian(lambda x: fk_positions(m, [b], panda_qfull(x))[0], q)
        np.testing.assert_allclose(st.J_a[k], Ja, atol=1e-9)
        np.testing.assert_allclose(st.J_b[k], Jb, atol=1e-9)


def test_panda_jacobians_match_pinocchio_frame_jacobian(panda_locked):
    m = panda_locked
    q = panda_configs(1)[0]
    st = m.state(q)
    data = m.model.createData()
    for k, (a, b) in enumerate(m.segments):
        for frame, J in ((a, st.J_a[k]), (b, st.J_b[k])):
            ref = pin.computeFrameJacobian(
                m.model, data, panda_qfull(q), m.model.getFrameId(frame), pin.LOCAL_WORLD_ALIGNED
            )[:3, :7]
            np.testing.assert_allclose(J, ref, atol=1e-12)


def test_segments_are_rigid_in_the_jacobians(panda_locked):
    """(J_b - J_a)^T (r_b - r_a) = 0: the beam length never changes."""
    for st in panda_locked.states(panda_configs(20)):
        d = st.r_b - st.r_a
        dJ = st.J_b - st.J_a
        assert np.max(np.abs(np.einsum("si,sij->sj", d, dJ))) < 1e-12


def test_batch_equals_single(panda_free):
    Q = np.hstack([panda_configs(5), RNG.uniform(0, 0.04, size=(5, 1))])
    batch = panda_free.states(Q)
    for q, b in zip(Q, batch):
        s = panda_free.state(q)
        for f in ("r_a", "r_b", "J_a", "J_b", "B_inv"):
            np.testing.assert_array_equal(getattr(s, f), getattr(b, f))


def test_batch_larger_than_one_chunk(panda_locked):
    Q = panda_configs(1100)
    states = panda_locked.states(Q)
    assert len(states) == 1100
    np.testing.assert_allclose(states[1050].r_b, panda_locked.state(Q[1050]).r_b, atol=0)


def test_tool_point(panda_locked):
    q = panda_configs(1)[0]
    p, J = panda_locked.tool(q)
    assert panda_locked.tool_frame == "panda_hand_tcp"
    np.testing.assert_allclose(
        p, fk_positions(panda_locked, ["panda_hand_tcp"], panda_qfull(q))[0], atol=1e-12
    )
    Jfd = fd_jacobian(lambda x: fk_positions(panda_locked, ["panda_hand_tcp"], panda_qfull(x))[0], q)
    np.testing.assert_allclose(J, Jfd, atol=1e-9)
    np.testing.assert_allclose(panda_locked.frame_position("panda_hand_tcp", q), p, atol=1e-12)


def test_mimic_finger_follows_leader(panda_free):
    q = np.concatenate([panda_configs(1)[0], [0.03]])
    vals = panda_free.urdf_joint_values(q)
    assert vals["panda_finger_joint2"] == pytest.approx(0.03)
    assert vals["panda_finger_joint1"] == pytest.approx(0.03)
    assert set(vals) == set(PANDA_ARM) | {"panda_finger_joint1", "panda_finger_joint2"}
    left = panda_free.frame_position("panda_leftfinger", q)
    right = panda_free.frame_position("panda_rightfinger", q)
    assert np.linalg.norm(left - right) == pytest.approx(0.06, abs=1e-12)  # both fingers open 0.03


# ----------------------------------------------------------------------------- continuous joints


def two_link_qfull(q: np.ndarray) -> np.ndarray:
    """shoulder angle, then the continuous joint as (cos, sin)."""
    return np.array([q[0], np.cos(q[1]), np.sin(q[1])])


def test_continuous_joint(write_urdf):
    m = RobotModel.from_urdf(write_urdf(TWO_LINK_URDF))
    assert m.joint_names == ("shoulder", "spin")
    assert m.continuous == (False, True)
    assert m.model.nq == 3 and m.model.nv == 2
    assert m.segments == (("link1", "link2"), ("link2", "tip"))
    assert m.tool_frame == "tip"
    q = np.array([0.4, 2.5])
    st = m.state(q)
    for k, (a, b) in enumerate(m.segments):
        Jb = fd_jacobian(lambda x: fk_positions(m, [b], two_link_qfull(x))[0], q)
        np.testing.assert_allclose(st.J_b[k], Jb, atol=1e-9)
        np.testing.assert_allclose(st.r_b[k], fk_positions(m, [b], two_link_qfull(q))[0], atol=1e-12)
    # the joint wraps: q and q + 2 pi give the same state
    st2 = m.state(q + np.array([0.0, 2 * np.pi]))
    np.testing.assert_allclose(st2.r_b, st.r_b, atol=1e-12)
    np.testing.assert_allclose(st2.B_inv, st.B_inv, atol=1e-9)
    assert m.urdf_joint_values(q) == {"shoulder": 0.4, "spin": 2.5}


def test_kinova_continuous_joints_against_finite_differences():
    m = RobotModel.from_builtin("kinova")
    assert m.continuous == (True, False, False, True, False, True)
    q = np.array([0.3, 2.9, 1.3, -2.0, 1.5, 4.0])

    def qfull(x):
        out = []
        for v, c in zip(x, m.continuous):
            out += [np.cos(v), np.sin(v)] if c else [v]
        return np.array(out)

    st = m.state(q)
    for k, (_, b) in enumerate(m.segments):
        Jb = fd_jacobian(lambda x: fk_positions(m, [b], qfull(x))[0], q)
        np.testing.assert_allclose(st.J_b[k], Jb, atol=1e-9)


# ----------------------------------------------------------------------------- base frame


def test_base_frame_other_than_root():
    root = RobotModel.from_builtin("ur5")
    assert root.base_frame == "world"
    based = RobotModel.from_builtin("ur5", base_frame="base")
    q = np.array([0.1, -1.2, 1.4, -0.3, 0.8, 0.2])
    T = pin.SE3(fk_pose(root, "base", q))
    s0, s1 = root.state(q), based.state(q)
    np.testing.assert_allclose(s1.r_b, np.array([T.actInv(p) for p in s0.r_b]), atol=1e-12)
    np.testing.assert_allclose(s1.J_b, np.einsum("ji,sjk->sik", T.rotation, s0.J_b), atol=1e-12)
    np.testing.assert_allclose(s1.B_inv, s0.B_inv, atol=0)
    assert not T.isIdentity()


def fk_pose(m: RobotModel, frame: str, q: np.ndarray) -> pin.SE3:
    data = m.model.createData()
    pin.framesForwardKinematics(m.model, data, q)
    return data.oMf[m.model.getFrameId(frame)].copy()


def test_non_finite_or_misshaped_q_is_refused(panda_locked):
    from ssmcheck.errors import InputError

    q = np.zeros(7)
    q[3] = np.nan
    with pytest.raises(InputError, match="panda_joint4"):
        panda_locked.state(q)
    with pytest.raises(ValueError, match="shape"):
        panda_locked.states(np.zeros((3, 8)))
