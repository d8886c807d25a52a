"""[cloud] unlabelled: a camera cloud without a label field (x, y, z only).

Without the key such a cloud is exit 2 with a message naming the key; with it every point is
the configured region (or the strictest configured one), and the verdict states it.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner
from mcap_ros2.writer import Writer

from ssmcheck.cli import main
from ssmcheck.errors import InputError
from ssmcheck.logs import open_recording

from .logwriter import PANDA, Spec, cell, write_log

SPEC = Spec(duration=1.0)


class StripLabels:
    """A writer that drops the 'label' PointField from every cloud (the bytes stay as padding)."""

    def __init__(self, path):
        self.w = Writer(str(path))

    def register_msgdef(self, *a):
        return self.w.register_msgdef(*a)

    def write_message(self, topic, schema, msg, log_time):
        if topic == "/human/points":
            msg = {**msg, "fields": [f for f in msg["fields"] if f["name"] != "label"]}
        self.w.write_message(topic, schema, msg, log_time=log_time)

    def finish(self):
        self.w.finish()


@pytest.fixture
def logs(tmp_path):
    labelled = write_log(tmp_path / "labelled.mcap", SPEC)
    w = StripLabels(tmp_path / "plain.mcap")
    write_log(tmp_path / "plain.mcap", SPEC, writer=w)
    w.finish()
    return labelled, tmp_path / "plain.mcap"


def cycles(path, cfg):
    rec = open_recording([path], cfg, PANDA, [False] * 7)
    return list(rec.cycles())


@pytest.mark.req("SSM-REQ-064")
def test_without_key_exit_2_naming_it(logs):
    with pytest.raises(InputError, match=r"no 'label' field .*\[cloud\] unlabelled"):
        cycles(logs[1], cell())


@pytest.mark.req("SSM-REQ-064")
@pytest.mark.parametrize("value", ["strictest", "upper_arm", "hand"])
def test_every_point_is_the_region(logs, value):
    cfg = cell(extra={"cloud": {"unlabelled": value}})
    ref, got = cycles(logs[0], cfg), cycles(logs[1], cfg)
    # [labels] maps 0 -> skull_forehead, 3 -> upper_arm: the strictest configured is skull_forehead
    expect = {"strictest": "skull_forehead"}.get(value, value)
    index = cfg.region_names().index(expect)
    assert len(got) == len(ref) > 5
    for a, b in zip(got, ref):
        assert np.array_equal(a.points, b.points) and len(a.region) == len(a.points) > 0
        assert (a.region == index).all()


def test_unknown_region_is_config_error():
    from ssmcheck.errors import ConfigError

    with pytest.raises(ConfigError, match="unlabelled"):
        cell(extra={"cloud": {"unlabelled": "elbow"}})


def test_verdict_states_the_assumption(logs, tmp_path):
    toml = tmp_path / "cell.toml"
    toml.write_text(
        '[robot]\nbuiltin = "panda"\nbase_frame = "panda_link0"\n'
        "[robot.fixed_joints]\npanda_finger_joint1 = 0.0\n"
        '[cloud]\nunlabelled = "strictest"\n'
        '[topics]\njoint_states = "/joint_states"\nhuman_cloud = "/human/points"\n'
        '[safety]\nstopping_time = 0.25\n[labels]\n0 = "skull_forehead"\n3 = "upper_arm"\n'
    )
    out = tmp_path / "v.json"
    r = CliRunner().invoke(main, ["verify", str(logs[1]), "--config", str(toml), "--json", str(out)])
    assert r.exit_code in (0, 1, 3), r.output
    entry = json.loads(out.read_text())["recordings"][0]
    assert any("without a label field" in a and "skull_forehead" in a for a in entry["assumptions"])
    assert entry["velocity_source"] == "measured"
