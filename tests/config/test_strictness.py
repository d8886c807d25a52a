"""Input strictness of the cell configuration (CONTRACT §2): label keys, file kinds, topic roles."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from ssmcheck.config import MAX_INPUT_FILE_BYTES, load_config, parse_config
from ssmcheck.errors import ConfigError

BASE = {
    "robot": {"builtin": "panda"},
    "topics": {"joint_states": "/joint_states", "human_cloud": "/human/points"},
    "safety": {"stopping_time": 0.25},
}


def cfg(**tables):
    data = {k: dict(v) for k, v in BASE.items()}
    for key, value in tables.items():
        data[key] = {**data.get(key, {}), **value}
    data.setdefault("labels", {"0": "hand"})
    return parse_config(data, Path("/cells/cell.toml"))


@pytest.mark.req("SSM-REQ-085")
@pytest.mark.parametrize("key", ["03", "\u0663", "3_0", "+3", "-3", " 3", "3 ", "0x3", "3.0", "", "00"])
def test_non_canonical_label_keys_are_configuration_errors(key):
    with pytest.raises(ConfigError, match="not a plain decimal integer") as err:
        cfg(labels={"0": "hand", key: "upper_arm"})
    assert err.value.one_line().startswith("configuration error: /cells/cell.toml: labels.")


@pytest.mark.parametrize("key,label", [("0", 0), ("3", 3), ("12", 12), ("1000000", 1000000)])
def test_canonical_label_keys_are_accepted(key, label):
    assert cfg(labels={key: "upper_arm"}).labels == {label: "upper_arm"}


def test_toml_label_03_no_longer_aliases_label_3(tmp_path):
    path = tmp_path / "cell.toml"
    path.write_text(
        '[robot]\nbuiltin = "panda"\n[topics]\njoint_states = "/js"\nhuman_cloud = "/h"\n'
        '[safety]\nstopping_time = 0.25\n[labels]\n3 = "hand"\n03 = "upper_arm"\n'
    )
    with pytest.raises(ConfigError, match="labels.03: label key '03'"):
        load_config(path)


@pytest.mark.parametrize(
    "topics,roles",
    [
        ({"joint_command": "/joint_states"}, "joint_states and joint_command"),
        ({"joint_command": "joint_states"}, "joint_states and joint_command"),
        ({"scaling": "/human/points"}, "human_cloud and scaling"),
    ],
)
def test_two_roles_on_one_topic_name_the_topic_and_both_roles(topics, roles):
    with pytest.raises(ConfigError, match=f"is given for two roles, {roles}"):
        cfg(topics=topics)


def test_velocity_from_positions_and_assume_massless_keys():
    c = cfg(safety={"velocity_from_positions": True}, robot={"assume_massless": ["a", "b", "a"]})
    assert c.safety.velocity_from_positions is True and c.robot.assume_massless == ("a", "b")
    assert c.resolved()["safety"]["velocity_from_positions"] is True
    assert cfg().safety.velocity_from_positions is False
    with pytest.raises(ConfigError, match="velocity_from_positions: expected true or false"):
        cfg(safety={"velocity_from_positions": 1})
    with pytest.raises(ConfigError, match="assume_massless: expected a list of link names"):
        cfg(robot={"assume_massless": "link_1"})


def test_config_from_a_device_is_refused_without_reading():
    with pytest.raises(ConfigError, match="/dev/zero: configuration is not a regular file"):
        load_config("/dev/zero")


def test_config_from_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "cell.toml"
    os.mkfifo(fifo)
    with pytest.raises(ConfigError, match="not a regular file"):
        load_config(fifo)


@pytest.mark.req("SSM-REQ-087")
def test_config_larger_than_64_mib_is_refused(tmp_path):
    big = tmp_path / "cell.toml"
    with open(big, "wb") as fh:
        fh.truncate(MAX_INPUT_FILE_BYTES + 1)  # sparse: no 64 MiB written
    with pytest.raises(ConfigError, match="above the limit of 67108864 .64 MiB."):
        load_config(big)


@pytest.mark.req("SSM-REQ-087")
def test_urdf_from_a_device_is_a_configuration_error(tmp_path):
    from ssmcheck.errors import ModelError
    from ssmcheck.robot import RobotModel

    data = {**BASE, "robot": {"urdf": "/dev/zero"}, "labels": {"0": "hand"}}
    with pytest.raises(ModelError, match="^configuration error: /dev/zero: URDF is not a regular file"):
        RobotModel.from_config(parse_config(data, Path("/cells/cell.toml")))
