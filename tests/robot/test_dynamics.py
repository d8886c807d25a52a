"""B(q)^-1 against inverse dynamics, the reflected mass, payload and armature by hand."""

from __future__ import annotations

import numpy as np
import pytest

from ssmcheck.config import Payload
from ssmcheck.robot import NO_ARMATURE, RobotModel

from .conftest import TWO_LINK_URDF, fd_jacobian, fk_positions, pendulum_urdf, rnea_inertia
from .test_kinematics import panda_configs, panda_qfull


@pytest.mark.req("SSM-REQ-002")
def test_panda_B_matches_rnea_columns_with_locked_fingers(panda_locked):
    for q in panda_configs(4):
        B_full = rnea_inertia(panda_locked.model, panda_qfull(q))
        B = B_full[:7, :7]  # the finger joints are locked: their rows and columns go
        np.testing.assert_allclose(panda_locked.state(q).B_inv @ B, np.eye(7), atol=1e-9)


def test_panda_B_with_mimic_finger_matches_rnea(panda_free):
    """Finger 2 follows finger 1: v_full = G v with G built by hand; B = G^T B_full G."""
    G = np.zeros((9, 8))
    G[:8, :8] = np.eye(8)
    G[8, 7] = 1.0
    for q in panda_configs(2):
        qf = np.concatenate([q, [0.01, 0.01]])
        B = G.T @ rnea_inertia(panda_free.model, qf) @ G
        st = panda_free.state(np.concatenate([q, [0.01]]))
        np.testing.assert_allclose(st.B_inv, np.linalg.inv(B), rtol=1e-9, atol=1e-9)


def test_B_inv_is_symmetric_positive_definite(panda_locked):
    for st in panda_locked.states(panda_configs(10)):
        np.testing.assert_array_equal(st.B_inv, st.B_inv.T)
        assert np.all(np.linalg.eigvalsh(st.B_inv) > 0)


@pytest.mark.req("SSM-REQ-002")
def test_reflected_mass_of_a_panda_link_point_matches_independent_computation(panda_locked):
    """u^T J B^-1 J^T u at s = 0.37 of every segment: model vs FD Jacobian + rnea B, to 1e-9."""
    m = panda_locked
    rng = np.random.default_rng(3)
    s = 0.37
    for q in panda_configs(3):
        st = m.state(q)
        B = rnea_inertia(m.model, panda_qfull(q))[:7, :7]
        for k, (a, b) in enumerate(m.segments):
            u = rng.normal(size=3)
            u /= np.linalg.norm(u)
            point = lambda x: (
                (1 - s) * fk_positions(m, [a], panda_qfull(x))[0]
                + s * fk_positions(m, [b], panda_qfull(x))[0]
            )
            J_ind = fd_jacobian(point, q)
            w = J_ind.T @ u
            ref = w @ np.linalg.solve(B, w)
            J_s = (1 - s) * st.J_a[k] + s * st.J_b[k]
            got = u @ J_s @ st.B_inv @ J_s.T @ u
            assert got == pytest.approx(ref, rel=1e-9), (a, b)


@pytest.mark.req("SSM-REQ-015")
def test_locking_is_stricter_than_a_free_joint(write_urdf):
    """Locked joint: the remaining inverse inertia is 1/B_22 <= (B^-1)_22 (Schur complement)."""
    path = write_urdf(TWO_LINK_URDF)
    free = RobotModel.from_urdf(path)
    locked = RobotModel.from_urdf(path, fixed_joints={"shoulder": 0.4})
    assert locked.joint_names == ("spin",)
    st_free, st_locked = free.state(np.array([0.4, 1.0])), locked.state(np.array([1.0]))
    B = rnea_inertia(free.model, np.array([0.4, np.cos(1.0), np.sin(1.0)]))
    assert st_locked.B_inv[0, 0] == pytest.approx(1.0 / B[1, 1], rel=1e-12)
    assert st_free.B_inv[1, 1] == pytest.approx(np.linalg.inv(B)[1, 1], rel=1e-9)
    assert st_locked.B_inv[0, 0] < st_free.B_inv[1, 1] * (1 - 1e-3)
    assert locked.segments == (("link2", "tip"),)  # base->link2 cannot move once shoulder is locked
    np.testing.assert_allclose(st_locked.J_b[-1, :, 0], st_free.J_b[-1, :, 1], atol=1e-12)


# ----------------------------------------------------------------------------- by hand

MASS, COM, IZZ, TIP = 2.0, 0.25, 0.03, 0.6


def pendulum(write_urdf, **options) -> RobotModel:
    return RobotModel.from_urdf(write_urdf(pendulum_urdf(MASS, COM, IZZ, TIP)), **options)


def tip_inverse_mass(model: RobotModel, q: float = 0.7) -> float:
    """m_R^-1 of the tip point along its direction of motion [1/kg]."""
    st = model.state(np.array([q]))
    J = st.J_b[-1]
    u = J[:, 0] / np.linalg.norm(J[:, 0])
    return float(u @ J @ st.B_inv @ J.T @ u)


@pytest.mark.req("SSM-REQ-002")
def test_pendulum_reflected_mass_by_hand(write_urdf):
    m = pendulum(write_urdf)
    assert m.segments == (("arm", "tip"),) and m.joint_names == ("hinge",)
    inertia = IZZ + MASS * COM**2  # about the hinge axis [kg m^2]
    assert tip_inverse_mass(m) == pytest.approx(TIP**2 / inertia, rel=1e-12)
    assert NO_ARMATURE in m.assumptions


@pytest.mark.req("SSM-REQ-023")
def test_armature_changes_reflected_mass_by_hand(write_urdf):
    m = pendulum(write_urdf, armature=[0.5])
    inertia = IZZ + MASS * COM**2 + 0.5
    assert tip_inverse_mass(m) == pytest.approx(TIP**2 / inertia, rel=1e-12)
    assert NO_ARMATURE not in m.assumptions
    assert m.summary()["armature"] == [0.5]


@pytest.mark.req("SSM-REQ-023")
def test_payload_changes_reflected_mass_by_hand(write_urdf):
    payload = Payload(frame="tip", mass=1.5, com=(0.1, 0.0, 0.0))
    m = pendulum(write_urdf, payload=payload, armature=[0.2])
    inertia = IZZ + MASS * COM**2 + 1.5 * (TIP + 0.1) ** 2 + 0.2
    assert tip_inverse_mass(m) == pytest.approx(TIP**2 / inertia, rel=1e-12)
    assert any("point mass" in a for a in m.assumptions)


@pytest.mark.req("SSM-REQ-023")
def test_payload_com_off_axis_by_hand(write_urdf):
    """A payload along the hinge axis adds nothing; sideways it adds m (x^2 + y^2)."""
    on_axis = pendulum(write_urdf, payload={"frame": "base", "mass": 3.0, "com": [0, 0, 0.2]})
    assert tip_inverse_mass(on_axis) == pytest.approx(TIP**2 / (IZZ + MASS * COM**2), rel=1e-12)
    side = pendulum(write_urdf, payload={"frame": "tip", "mass": 1.0, "com": [0.0, 0.2, 0.3]})
    inertia = IZZ + MASS * COM**2 + 1.0 * (TIP**2 + 0.2**2)
    assert tip_inverse_mass(side) == pytest.approx(TIP**2 / inertia, rel=1e-12)


def test_massless_body_is_a_configuration_error_naming_its_links(write_urdf):
    from ssmcheck.errors import ConfigError

    with pytest.raises(ConfigError, match='joint hinge .links "arm", "tip". carries no mass') as err:
        RobotModel.from_urdf(write_urdf(pendulum_urdf(0.0, COM, 0.0, TIP)))
    assert err.value.one_line().startswith("configuration error: ")


def test_mass_on_the_axis_is_named_as_the_joint_moving_no_mass(write_urdf):
    """Mass > 0 but all of it on the hinge axis with izz = 0: B = 0, the hinge is named."""
    from ssmcheck.errors import ModelError

    with pytest.raises(ModelError, match=r"not positive definite .*joint\(s\) hinge move no mass"):
        RobotModel.from_urdf(write_urdf(pendulum_urdf(1.0, 0.0, 0.0, TIP)))
