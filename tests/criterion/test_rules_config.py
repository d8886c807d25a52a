"""The [safety] rule keys and capsule segments through the configuration parser (CONTRACT §2)."""

from __future__ import annotations

from typing import Any

import pytest

from ssmcheck.config import parse_config
from ssmcheck.errors import ConfigError


def config(safety: dict[str, Any], robot: dict[str, Any] | None = None):
    data = {
        "robot": robot or {"builtin": "panda"},
        "topics": {"joint_states": "/joint_states", "human_cloud": "/human/points"},
        "safety": {"stopping_time": 0.25, **safety},
        "labels": {"0": "upper_arm"},
    }
    return parse_config(data, None)


@pytest.mark.req("SSM-REQ-019")
def test_default_is_the_paper_rule():
    rule = config({}).safety.rule
    assert rule is not None and rule.rule == "lucci2020" and rule.is_paper_default()
    assert rule.stopping_time == 0.25


def test_iso_rule_with_every_term():
    rule = config(
        {
            "rule": "iso15066-combined",
            "reaction_time": 0.1,
            "stopping": "linear",
            "human_speed": 1.8,
            "intrusion_distance": 0.02,
            "sensor_uncertainty": 0.01,
            "robot_uncertainty": 0.005,
        }
    ).safety.rule
    assert rule is not None
    assert (rule.reaction_time, rule.k, rule.human_speed_near) == (0.1, 0.5, 1.8)
    assert rule.ssm_time == pytest.approx(0.1 + 0.5 * 0.25)
    assert rule.budget(0.03, 0.01, True) == pytest.approx(0.03 + 0.035 + 1.8 * (0.01 + 0.1 + 0.25))


@pytest.mark.req("SSM-REQ-019")
def test_missing_reaction_time_names_the_key():
    with pytest.raises(ConfigError, match=r"safety\.reaction_time.*requires T_r"):
        config({"rule": "iso15066-ssm"})


@pytest.mark.req("SSM-REQ-021")
def test_capsule_segments_carry_their_radius():
    robot = {
        "builtin": "panda",
        "segments": [["panda_link2", "panda_link3"], ["panda_link3", "panda_link4", 0.06]],
    }
    cfg = config({}, robot)
    assert cfg.robot.segments == (("panda_link2", "panda_link3"), ("panda_link3", "panda_link4"))
    assert cfg.robot.segment_radii == (0.0, 0.06)


@pytest.mark.req("SSM-REQ-021")
@pytest.mark.parametrize("bad", [["a", "b", -0.1], ["a", "b", "x"], ["a", "b", True], ["a", "b", 0.1, 2]])
def test_bad_capsule_is_a_configuration_error(bad):
    with pytest.raises(ConfigError, match="robot.segments"):
        config({}, {"builtin": "panda", "segments": [bad]})
