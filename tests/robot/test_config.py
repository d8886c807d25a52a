"""Loading from the cell configuration, built-ins, errors, joint mapping, summary and hash."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from ssmcheck.config import load_config
from ssmcheck.errors import ConfigError, ModelError
from ssmcheck.robot import BUILTIN_URDFS, RobotModel, builtin_urdf_path

from .conftest import PANDA_ARM, TWO_LINK_URDF, cell


@pytest.mark.req("SSM-REQ-015")
@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_builtin_and_by_path_give_the_same_model(name, tmp_path):
    urdf = builtin_urdf_path(name)
    assert urdf.is_file() and "example-robot-data/robots" in str(urdf)
    by_name = RobotModel.from_config(cell({"builtin": name}))
    toml = tmp_path / "cell.toml"
    toml.write_text(
        f'[robot]\nurdf = "{urdf}"\n[topics]\njoint_states = "/js"\nhuman_cloud = "/h"\n'
        '[safety]\nstopping_time = 0.25\n[labels]\n0 = "hand"\n'
    )
    by_path = RobotModel.from_config(load_config(toml))
    assert by_name.joint_names == by_path.joint_names
    assert by_name.segments == by_path.segments
    q = np.linspace(-0.5, 0.5, len(by_name.joint_names))
    np.testing.assert_array_equal(by_name.state(q).B_inv, by_path.state(q).B_inv)
    assert by_name.summary()["source"] == f"builtin:{name}" and by_path.summary()["source"] == "urdf"
    assert by_name.urdf_path == by_path.urdf_path == urdf


def test_urdf_relative_to_config_file_and_meshes_resolve(tmp_path):
    """Copy the Panda description tree: package:// URIs resolve from the package_dirs."""
    share = builtin_urdf_path("panda").parents[3]  # .../share/example-robot-data
    dest = tmp_path / "pkgs" / "example-robot-data" / "robots"
    shutil.copytree(share / "robots" / "panda_description", dest / "panda_description")
    (tmp_path / "cells").mkdir()
    toml = tmp_path / "cells" / "cell.toml"
    toml.write_text(
        '[robot]\nurdf = "../pkgs/example-robot-data/robots/panda_description/urdf/panda.urdf"\n'
        "fixed_joints = { panda_finger_joint1 = 0.0 }\n"
        '[topics]\njoint_states = "/js"\nhuman_cloud = "/h"\n[safety]\nstopping_time = 0.25\n'
        '[labels]\n0 = "hand"\n'
    )
    m = RobotModel.from_config(load_config(toml))
    assert m.joint_names == PANDA_ARM
    assert m.package_dirs == [tmp_path / "pkgs"]
    text = m.urdf_path.read_text()
    mesh = text.split('filename="package://')[1].split('"')[0]
    assert (m.package_dirs[0] / mesh).is_file()


def test_every_builtin_loads():
    for name in BUILTIN_URDFS:
        m = RobotModel.from_builtin(name)
        assert m.joint_names and m.segments and m.tool_frame
        st = m.state(np.zeros(len(m.joint_names)))
        assert st.J_a.shape == (len(m.segments), 3, len(m.joint_names))


def test_summary_is_json_and_lists_segments(panda_locked):
    s = json.loads(json.dumps(panda_locked.summary()))
    assert s["segments"][0] == {
        "frame_a": "panda_link2",
        "frame_b": "panda_link3",
        "label": "panda_link2->panda_link3",
        "derived": True,
    }
    assert s["base_frame"] == "panda_link0" and s["tool_frame"] == "panda_hand_tcp"
    assert s["sha256"] == panda_locked.sha256 and len(s["sha256"]) == 64
    assert s["example_robot_data_version"]
    assert s["mimic"] == {"panda_finger_joint2": "panda_finger_joint1"}


def test_hash_is_stable_and_follows_the_options(panda_urdf):
    a = RobotModel.from_urdf(panda_urdf, fixed_joints={"panda_finger_joint1": 0.02})
    b = RobotModel.from_urdf(panda_urdf, fixed_joints={"panda_finger_joint1": 0.02})
    c = RobotModel.from_urdf(panda_urdf, fixed_joints={"panda_finger_joint1": 0.02}, armature=[0.1] * 7)
    assert a.sha256 == b.sha256 != c.sha256


# ----------------------------------------------------------------------------- errors


def test_armature_length_mismatch(panda_urdf):
    with pytest.raises(ConfigError, match="expected 8 rotor inertias") as err:
        RobotModel.from_config(cell({"urdf": str(panda_urdf), "armature": [0.1] * 7}, Path("/x/cell.toml")))
    assert err.value.where == "robot.armature" and err.value.file == "/x/cell.toml"


def test_payload_frame_unknown(panda_urdf):
    robot = {"urdf": str(panda_urdf), "payload": {"frame": "gripper", "mass": 1.0}}
    with pytest.raises(ConfigError, match="no frame 'gripper'") as err:
        RobotModel.from_config(cell(robot))
    assert err.value.where == "robot.payload.frame"


def test_base_frame_errors(panda_urdf):
    with pytest.raises(ConfigError, match="no frame") as err:
        RobotModel.from_urdf(panda_urdf, base_frame="world")
    assert err.value.where == "robot.base_frame"
    with pytest.raises(ConfigError, match="moves with the joints"):
        RobotModel.from_urdf(panda_urdf, base_frame="panda_link3")


@pytest.mark.req("SSM-REQ-015")
def test_fixed_joint_errors(panda_urdf):
    with pytest.raises(ConfigError, match="no joint 'finger'") as err:
        RobotModel.from_urdf(panda_urdf, fixed_joints={"finger": 0.0})
    assert err.value.where == "robot.fixed_joints.finger"
    with pytest.raises(ConfigError, match="fixed joint in the URDF"):
        RobotModel.from_urdf(panda_urdf, fixed_joints={"panda_hand_joint": 0.0})
    with pytest.raises(ConfigError, match="mimic joint"):
        RobotModel.from_urdf(panda_urdf, fixed_joints={"panda_finger_joint2": 0.0})


@pytest.mark.parametrize(
    "text, cause",
    [
        ("<robot name='x'><link", "not valid XML"),
        ("<sdf version='1.6'/>", "not a URDF"),
        ("<robot name='x'><link name='a'/><link name='b'/></robot>", "exactly one root link"),
        (
            "<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/>"
            "<child link='zz'/><axis xyz='0 0 1'/></joint></robot>",
            "pinocchio cannot parse",
        ),
    ],
)
def test_unreadable_urdf_is_a_model_error(write_urdf, text, cause):
    path = write_urdf(text)
    with pytest.raises(ModelError, match=cause) as err:
        RobotModel.from_urdf(path)
    assert err.value.file == str(path)


def test_missing_urdf_file(tmp_path):
    with pytest.raises(ModelError, match="cannot read URDF"):
        RobotModel.from_config(cell({"urdf": "nope.urdf"}, tmp_path / "cell.toml"))


def test_floating_joint_is_rejected(write_urdf):
    text = TWO_LINK_URDF.replace('type="continuous"', 'type="floating"')
    with pytest.raises(ModelError, match="degrees of freedom"):
        RobotModel.from_urdf(write_urdf(text))


# ----------------------------------------------------------------------------- joint mapping


def test_joint_mapping_by_name_and_extras(panda_locked):
    log = ["panda_finger_joint1", "panda_finger_joint2", "extra"] + list(reversed(PANDA_ARM))
    mapping = panda_locked.map_log_joints(log)
    values = np.arange(len(log), dtype=float)
    assert [log[i] for i in mapping.indices] == list(PANDA_ARM)
    np.testing.assert_array_equal(mapping.pick(values), values[mapping.indices])
    assert set(mapping.ignored) == {"panda_finger_joint1", "panda_finger_joint2", "extra"}
    notes = " | ".join(mapping.notes)
    assert "panda_finger_joint1 ignored (held by fixed_joints)" in notes
    assert "panda_finger_joint2 ignored (mimic joint, follows panda_finger_joint1)" in notes
    assert "extra ignored (not in the model)" in notes


@pytest.mark.req("SSM-REQ-060")
def test_joint_mapping_through_joint_map(panda_urdf):
    jm = {f"fr3_joint{i}": f"panda_joint{i}" for i in range(1, 8)}
    m = RobotModel.from_urdf(panda_urdf, joint_map=jm, fixed_joints={"panda_finger_joint1": 0.0})
    log = [f"fr3_joint{i}" for i in range(1, 8)] + ["panda_joint1"]
    mapping = m.map_log_joints(log)
    assert list(mapping.indices) == list(range(7))
    assert mapping.ignored == ("panda_joint1",)


def test_missing_model_joint_is_an_error(panda_locked):
    with pytest.raises(ModelError, match="missing from the log: panda_joint7") as err:
        panda_locked.map_log_joints(list(PANDA_ARM[:6]), file="run.mcap", where="/joint_states")
    assert err.value.file == "run.mcap" and err.value.where == "/joint_states"


def test_joint_map_errors(panda_urdf):
    with pytest.raises(ConfigError, match="no moving joint 'panda_joint9'") as err:
        RobotModel.from_urdf(panda_urdf, joint_map={"a": "panda_joint9"})
    assert err.value.where == "robot.joint_map.a"
    with pytest.raises(ConfigError, match="both map onto"):
        RobotModel.from_urdf(panda_urdf, joint_map={"a": "panda_joint1", "b": "panda_joint1"})
    with pytest.raises(ConfigError, match="mimic"):
        RobotModel.from_urdf(panda_urdf, joint_map={"a": "panda_finger_joint2"})
