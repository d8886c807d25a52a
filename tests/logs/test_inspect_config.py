"""`inspect --config` reports every configuration problem at once; its table survives a pipe."""

from __future__ import annotations

import json

from click.testing import CliRunner

from ssmcheck.cli import main
from ssmcheck.logs.inspect import inspect_log

from .logwriter import Spec, cell, write_log

HELD = {"robot": {"fixed_joints": {"panda_finger_joint1": 0.0}}}


def toml(tmp_path, *, cloud_topic="/human/points", labels='0 = "skull_forehead"', joint_map=""):
    path = tmp_path / "cell.toml"
    path.write_text(
        '[robot]\nbuiltin = "panda"\nbase_frame = "panda_link0"\n'
        f"{joint_map}"
        "[robot.fixed_joints]\npanda_finger_joint1 = 0.0\n"
        f'[topics]\njoint_states = "/joint_states"\nhuman_cloud = "{cloud_topic}"\n'
        f"[safety]\nstopping_time = 0.25\n[labels]\n{labels}\n"
    )
    return path


def test_every_problem_at_once(tmp_path):
    # wrong joint names, an unmapped label, a cloud frame nobody knows: three problems, one run
    log = write_log(
        tmp_path / "a.mcap",
        Spec(
            names=[f"fr3_joint{i}" for i in range(1, 8)],
            base="camera_optical",
            duration=0.5,
            label_override=7,
        ),
    )
    rep = inspect_log([log], cell(extra=HELD))
    text = "\n".join(rep.problems)
    assert rep.exit_status == 2
    assert "no value for model joint(s) panda_joint1" in text
    assert "unmapped label 7" in text
    assert "no transform from cloud frame 'camera_optical'" in text
    assert "cycles" not in rep.config
    assert any("cycles not computed" in n for n in rep.notes)


def test_joint_names_checked_when_cloud_topic_missing(tmp_path):
    log = write_log(tmp_path / "a.mcap", Spec(names=[f"fr3_joint{i}" for i in range(1, 8)], duration=0.5))
    r = CliRunner().invoke(
        main, ["inspect", str(log), "--config", str(toml(tmp_path, cloud_topic="/no/such"))]
    )
    assert r.exit_code == 2
    assert "configured human_cloud topic not found" in r.output
    assert "no value for model joint(s) panda_joint1" in r.output


def test_unmapped_label_is_named_not_none(tmp_path):
    log = write_log(tmp_path / "a.mcap", Spec(duration=0.5))
    r = CliRunner().invoke(main, ["inspect", str(log), "--config", str(toml(tmp_path))])
    assert r.exit_code == 2
    assert "label 3:" in r.output and "unmapped" in r.output and "-> None" not in r.output


def test_piped_table_not_cut(tmp_path):
    log = write_log(tmp_path / "a.mcap", Spec(duration=0.5))
    r = CliRunner().invoke(main, ["inspect", str(log)])  # CliRunner's stdout is not a tty
    assert r.exit_code == 0
    assert (
        "/joint_states" in r.output
        and "/joint_command" in r.output
        and "…" not in r.output.split("topics")[1]
    )
    assert "storage mcap, read by ssmcheck mcap reader" in r.output


def test_clean_config_still_gives_cycles(tmp_path):
    log = write_log(tmp_path / "a.mcap", Spec(duration=0.5))
    r = CliRunner().invoke(
        main,
        ["inspect", str(log), "--config", str(toml(tmp_path, labels='0 = "face"\n3 = "hand"')), "--json"],
    )
    assert r.exit_code == 0, r.output
    rep = json.loads(r.output)
    assert rep["config"]["cycles"]["cycles"] > 0 and rep["storage"] == "mcap"


def test_held_and_mimic_joints_not_called_missing_from_model(tmp_path):
    names = [f"panda_joint{i}" for i in range(1, 8)] + ["panda_finger_joint1", "panda_finger_joint2"]
    log = write_log(tmp_path / "a.mcap", Spec(names=names, duration=0.5, command=False))
    rep = inspect_log([log], cell(extra=HELD))
    notes = "\n".join(rep.notes)
    assert "not in the model" not in notes
    assert "held by [robot] fixed_joints: panda_finger_joint1" in notes
    assert "mimic followers" in notes and "panda_finger_joint2" in notes
