"""xacro descriptions, ROS package resolution and the URDF's fixed frames (robot/description.py)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from ssmcheck.errors import ModelError
from ssmcheck.robot import RobotModel
from ssmcheck.robot.description import description_path, find_package, fixed_frame_poses, rpy_to_quaternion

from .conftest import cell

LINK = """<link name="{name}"><inertial><origin xyz="0 0 0.1"/><mass value="{mass}"/>
<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
<visual><geometry><mesh filename="package://{pkg}/meshes/{name}.stl"/></geometry></visual></link>"""

ARM_MACRO = """<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="arm" params="prefix">
    <link name="${prefix}base"/>
    <joint name="${prefix}mount" type="fixed"><parent link="${prefix}base"/><child link="${prefix}base_link"/>
      <origin xyz="0.1 0 0.2" rpy="0 0 ${pi/2}"/></joint>
    <link name="${prefix}base_link"/>
    <joint name="${prefix}j1" type="revolute"><parent link="${prefix}base_link"/><child link="${prefix}l1"/>
      <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
    %s
    <joint name="${prefix}j2" type="revolute"><parent link="${prefix}l1"/><child link="${prefix}l2"/>
      <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
    %s
    <joint name="${prefix}tip" type="fixed"><parent link="${prefix}l2"/><child link="${prefix}tool"/>
      <origin xyz="0 0 0.25"/></joint>
    <link name="${prefix}tool"/>
  </xacro:macro>
</robot>
"""


def write_package(root, pkg="my_arm_description"):
    """A ROS package folder (its name differs from the package's) with a macro file and a mesh."""
    d = root / "src" / "arm_pkg_checkout"
    (d / "urdf").mkdir(parents=True)
    (d / "meshes").mkdir()
    (d / "meshes" / "l1.stl").write_text("solid l1\nendsolid l1\n")
    links = (
        LINK.format(name="${prefix}l1", mass=2.0, pkg=pkg),
        LINK.format(name="${prefix}l2", mass=1.0, pkg=pkg),
    )
    (d / "urdf" / "arm.xacro").write_text(ARM_MACRO % links)
    return d


def write_cell_xacro(root, pkg="my_arm_description"):
    top = root / "cell" / "cell.urdf.xacro"
    top.parent.mkdir(parents=True)
    top.write_text(
        f"""<?xml version="1.0"?>
<robot name="cell" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:include filename="$(find {pkg})/urdf/arm.xacro"/>
  <xacro:arm prefix=""/>
  <link name="camera_mount"/>
  <joint name="camera_joint" type="fixed"><parent link="base"/><child link="camera_mount"/>
    <origin xyz="1.0 -0.5 1.5" rpy="0.1 0.6 -0.3"/></joint>
</robot>
"""
    )
    return top


def robot_cfg(top, paths=None):
    table = {"urdf": str(top), "base_frame": "base", "segments": [["l1", "l2"], ["l2", "tool"]]}
    if paths is not None:
        table["package_paths"] = paths
    return cell(table)


@pytest.mark.req("SSM-REQ-022")
def test_xacro_with_package_paths_builds_the_model(tmp_path):
    pkg_dir = write_package(tmp_path)
    top = write_cell_xacro(tmp_path)
    model = RobotModel.from_config(robot_cfg(top, {"my_arm_description": str(pkg_dir)}))
    assert model.joint_names == ("j1", "j2")
    text = model.urdf_path.read_text()
    # package:// resolved to the package's real folder, so meshes load without ROS
    assert f"{pkg_dir.resolve().as_posix()}/meshes/l1.stl" in text and "package://" not in text
    # the same kinematics as pinocchio on a hand-expanded URDF: tool height at q = 0
    data = model.model.createData()
    pin.framesForwardKinematics(model.model, data, pin.neutral(model.model))
    tool = data.oMf[model.model.getFrameId("tool")].translation
    assert np.allclose(tool, [0.1, 0.0, 0.2 + 0.3 + 0.25])


def test_xacro_package_relative_to_config_file(tmp_path):
    write_package(tmp_path)
    top = write_cell_xacro(tmp_path)
    cfg_file = tmp_path / "cell" / "cell.toml"
    from ssmcheck.config import parse_config

    cfg = parse_config(
        {
            "robot": {
                "urdf": "cell.urdf.xacro",
                "base_frame": "base",
                "package_paths": {"my_arm_description": "../src/arm_pkg_checkout"},
            },
            "topics": {"joint_states": "/j", "human_cloud": "/c"},
            "safety": {"stopping_time": 0.25},
            "labels": {"0": "hand"},
        },
        cfg_file,
    )
    assert cfg.robot.package_paths["my_arm_description"] == (tmp_path / "src" / "arm_pkg_checkout").resolve()
    assert RobotModel.from_config(cfg).joint_names == ("j1", "j2")
    assert top.is_file()


@pytest.mark.req("SSM-REQ-022")
def test_ros_package_path_resolves_find(tmp_path, monkeypatch):
    pkg_dir = write_package(tmp_path, pkg="arm_pkg_checkout")  # folder named like the package
    top = write_cell_xacro(tmp_path, pkg="arm_pkg_checkout")
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(pkg_dir.parent))
    assert find_package("arm_pkg_checkout") == pkg_dir
    assert RobotModel.from_config(robot_cfg(top)).joint_names == ("j1", "j2")


@pytest.mark.req("SSM-REQ-022")
def test_unresolved_find_is_one_clear_model_error(tmp_path, monkeypatch):
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    top = write_cell_xacro(tmp_path)
    with pytest.raises(ModelError, match=r"\$\(find my_arm_description\).*package_paths"):
        RobotModel.from_config(robot_cfg(top))


def test_broken_xacro_names_the_file(tmp_path):
    bad = tmp_path / "bad.xacro"
    bad.write_text('<robot xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:nosuchmacro/></robot>')
    with pytest.raises(ModelError, match="bad.xacro: xacro expansion failed"):
        description_path(bad)


def rot(rpy):
    """R = Rz(yaw) Ry(pitch) Rx(roll), written out independently of rpy_to_quaternion."""
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def test_fixed_frame_poses_are_the_fixed_component(tmp_path):
    write_package(tmp_path)
    top = write_cell_xacro(tmp_path)
    model = RobotModel.from_config(
        robot_cfg(top, {"my_arm_description": str(tmp_path / "src" / "arm_pkg_checkout")})
    )
    poses = {p.child: p for p in model.fixed_frame_poses()}
    # base_link and camera_mount hang on base by fixed joints; tool is behind the moving j1, j2
    assert set(poses) == {"base_link", "camera_mount"}
    from ssmcheck.config import transform_matrix

    cam = poses["camera_mount"]
    m = transform_matrix(cam.translation, cam.rotation_xyzw)
    assert np.allclose(m[:3, :3], rot((0.1, 0.6, -0.3))) and np.allclose(m[:3, 3], [1.0, -0.5, 1.5])
    # against pinocchio's own placement of the frame
    data = model.model.createData()
    pin.framesForwardKinematics(model.model, data, pin.neutral(model.model))
    ref = data.oMf[model.model.getFrameId("camera_mount")]
    assert np.allclose(m[:3, :3], ref.rotation) and np.allclose(m[:3, 3], ref.translation)


@pytest.mark.parametrize("rpy", [(0.0, 0.0, 0.0), (0.3, -1.2, 2.5), (math.pi, 0.1, -0.4)])
def test_rpy_quaternion(rpy):
    from ssmcheck.config import transform_matrix

    assert np.allclose(transform_matrix((0, 0, 0), rpy_to_quaternion(*rpy))[:3, :3], rot(rpy))


def test_upward_fixed_parent_included():
    xml = """<robot name="r"><link name="world"/><link name="base"/><link name="cam"/>
    <joint name="a" type="fixed"><parent link="world"/><child link="base"/><origin xyz="0 0 1"/></joint>
    <joint name="b" type="fixed"><parent link="world"/><child link="cam"/><origin xyz="2 0 0"/></joint></robot>"""
    assert {p.child for p in fixed_frame_poses(xml, "base")} == {"base", "cam"}
