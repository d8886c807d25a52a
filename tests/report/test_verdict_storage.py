"""The verdict's recording entry: storage and reader, and velocity_source of a failed run."""

from __future__ import annotations

import json

from click.testing import CliRunner

from ssmcheck.cli import main
from tests.logs.logwriter import Spec, write_log

CELL = (
    '[robot]\nbuiltin = "panda"\nbase_frame = "panda_link0"\n[robot.fixed_joints]\npanda_finger_joint1 = 0.0\n'
    '[topics]\njoint_states = "/joint_states"\nhuman_cloud = "{cloud}"\n{command}'
    '[safety]\nstopping_time = 0.25\n[labels]\n0 = "skull_forehead"\n3 = "upper_arm"\n'
)


def verify(tmp_path, cloud="/human/points", command=""):
    log = write_log(tmp_path / "a.mcap", Spec(duration=0.5))
    cfg = tmp_path / "cell.toml"
    cfg.write_text(CELL.format(cloud=cloud, command=command))
    out = tmp_path / "v.json"
    r = CliRunner().invoke(main, ["verify", str(log), "--config", str(cfg), "--json", str(out)])
    return r.exit_code, json.loads(out.read_text())["recordings"][0]


def test_failed_run_without_command_topic_says_measured(tmp_path):
    code, entry = verify(tmp_path, cloud="/no/such/topic")
    assert code == 2 and entry["error"]
    assert entry["velocity_source"] == "measured"


def test_failed_run_with_command_topic_says_command(tmp_path):
    code, entry = verify(tmp_path, cloud="/no/such/topic", command='joint_command = "/joint_command"\n')
    assert code == 2 and entry["velocity_source"] == "command"


def test_storage_and_reader_recorded(tmp_path):
    code, entry = verify(tmp_path)
    assert code in (0, 1, 3)
    assert entry["storage"] == "mcap" and entry["reader"] == "ssmcheck mcap reader"
