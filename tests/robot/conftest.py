"""Shared fixtures of the robot-layer tests: built-in models and small URDFs written on the fly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ssmcheck.config import parse_config
from ssmcheck.robot import RobotModel, builtin_urdf_path

PANDA_ARM = tuple(f"panda_joint{i}" for i in range(1, 8))


def cell(robot: dict, path: Path | None = None):
    """A CellConfig around a [robot] table (minimal topics, safety, labels)."""
    data = {
        "robot": robot,
        "topics": {"joint_states": "/joint_states", "human_cloud": "/human/points"},
        "safety": {"stopping_time": 0.25},
        "labels": {"0": "upper_arm"},
    }
    return parse_config(data, path)


@pytest.fixture(scope="session")
def panda_locked() -> RobotModel:
    """The built-in Panda with the fingers held at 0.02 m (7 moving joints)."""
    return RobotModel.from_builtin("panda", fixed_joints={"panda_finger_joint1": 0.02})


@pytest.fixture(scope="session")
def panda_free() -> RobotModel:
    """The built-in Panda with the finger joint in the log (8 moving joints, finger 2 mimics 1)."""
    return RobotModel.from_builtin("panda")


@pytest.fixture(scope="session")
def panda_urdf() -> Path:
    return builtin_urdf_path("panda")


def fk_positions(model: RobotModel, frames: list[str], qfull: np.ndarray) -> np.ndarray:
    """Independent forward kinematics with plain pinocchio: frame origins (F, 3) in the world."""
    data = model.model.createData()
    pin.framesForwardKinematics(model.model, data, qfull)
    return np.array([data.oMf[model.model.getFrameId(f)].translation.copy() for f in frames])


def rnea_inertia(pmodel: pin.Model, qfull: np.ndarray) -> np.ndarray:
    """B(q) column by column from inverse dynamics: rnea(q, 0, e_i) - rnea(q, 0, 0)."""
    data = pmodel.createData()
    zero = np.zeros(pmodel.nv)
    g = pin.rnea(pmodel, data, qfull, zero, zero).copy()
    cols = []
    for i in range(pmodel.nv):
        e = np.zeros(pmodel.nv)
        e[i] = 1.0
        cols.append(pin.rnea(pmodel, data, qfull, zero, e).copy() - g)
    return np.array(cols).T


def fd_jacobian(f, q: np.ndarray, h: float = 1e-3) -> np.ndarray:
    """Fourth-order central finite differences of f: R^n -> R^3 (truncation ~h^4)."""
    cols = []
    for i in range(q.size):
        e = np.zeros_like(q)
        e[i] = h
        cols.append((-f(q + 2 * e) + 8 * f(q + e) - 8 * f(q - e) + f(q - 2 * e)) / (12 * h))
    return np.array(cols).T


TWO_LINK_URDF = """<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"/>
  <link name="link1">
    <inertial><origin xyz="0.2 0 0"/><mass value="2.0"/>
      <inertia ixx="0.01" iyy="0.02" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="link2">
    <inertial><origin xyz="0.15 0 0"/><mass value="1.0"/>
      <inertia ixx="0.005" iyy="0.01" izz="0.012" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="tip"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="link1"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/>
  </joint>
  <joint name="spin" type="continuous">
    <parent link="link1"/><child link="link2"/><origin xyz="0.4 0 0"/><axis xyz="1 0 1"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/><child link="tip"/><origin xyz="0.3 0.05 0"/>
  </joint>
</robot>
"""


def pendulum_urdf(mass: float, com: float, izz: float, tip: float) -> str:
    """1-DoF pendulum about z: link mass [kg] with centre of mass at x = com [m], tip frame at x = tip."""
    return f"""<?xml version="1.0"?>
<robot name="pendulum">
  <link name="base"/>
  <link name="arm">
    <inertial><origin xyz="{com} 0 0"/><mass value="{mass}"/>
      <inertia ixx="0.001" iyy="0.001" izz="{izz}" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="tip"/>
  <joint name="hinge" type="revolute">
    <parent link="base"/><child link="arm"/><origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="arm"/><child link="tip"/><origin xyz="{tip} 0 0"/>
  </joint>
</robot>
"""


@pytest.fixture()
def write_urdf(tmp_path: Path):
    """Write URDF text to a file in tmp_path and return its path."""

    def write(text: str, name: str = "robot.urdf") -> Path:
        p = tmp_path / name
        p.write_text(text)
        return p

    return write
