"""The documented non-ROS writer example, the JSON Schemas, and `ssmcheck inspect`."""

from __future__ import annotations

import json
import re
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from click.testing import CliRunner

from ssmcheck.cli import main
from ssmcheck.logs import open_recording

from .conformance import conformance_files, rebuild
from .logwriter import PANDA, Spec, cell, write_log

REPO = Path(__file__).resolve().parents[2]
DOC = REPO / "docs" / "log-format.md"
SCHEMAS = REPO / "schemas" / "messages"


def run_doc_example(tmp_path, monkeypatch) -> Path:
    code = re.search(r"```python\n(.*?)```", DOC.read_text(), re.S).group(1)
    code = code.replace('SCHEMAS = "schemas/messages"', f'SCHEMAS = "{SCHEMAS}"')
    monkeypatch.chdir(tmp_path)
    exec(compile(code, str(DOC), "exec"), {})
    return tmp_path / "native.mcap"


@pytest.mark.req("SSM-REQ-050")
def test_doc_example_reads_as_cycles(tmp_path, monkeypatch):
    path = run_doc_example(tmp_path, monkeypatch)
    rec = open_recording([path], cell(), PANDA, [False] * 7)
    cycles = list(rec.cycles())
    assert len(cycles) == 201 and all(c.reason is None for c in cycles)  # every state / command stamp
    clouds = [c for c in cycles if c.event.startswith("cloud")]
    assert len(clouds) == 21 and all(c.cloud_age == 0 for c in clouds)
    c = clouds[3]
    t = (c.stamp_ns - rec.info.first_ns) / 1e9
    assert np.allclose(c.q, [0.5 * np.sin(t + i) for i in range(7)])
    assert c.points.shape == (20, 3) and np.allclose(c.points[:, 0], 0.6)
    assert set(c.region) == {cell().region_names().index("upper_arm")}


def test_json_schemas_are_valid_and_match_reader():
    js = json.loads((SCHEMAS / "ssmcheck.JointState.schema.json").read_text())
    sc = json.loads((SCHEMAS / "ssmcheck.Scaling.schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(js)
    jsonschema.validate({"stamp_ns": 1, "name": ["a"], "position": [None], "velocity": [0.1]}, js)
    jsonschema.validate({"data": 0.5}, sc)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"stamp_ns": -1, "name": ["a"], "position": [0.0]}, js)


@pytest.mark.req("SSM-REQ-105")
def test_inspect_cli_ok_and_json(tmp_path):
    path = write_log(tmp_path / "a.mcap", Spec(camera_frame="cam", nan_points=2, state_gap=(1.0, 1.2)))
    r = CliRunner().invoke(main, ["inspect", str(path), "--json"])
    assert r.exit_code == 0, r.output
    rep = json.loads(r.output)
    topics = {t["topic"]: t for t in rep["topics"]}
    assert (
        topics["/joint_states"]["count"] == 282
        and topics["/human/points"]["schema"] == "sensor_msgs/msg/PointCloud2"
    )
    assert abs(topics["/human/points"]["rate_hz"] - 10) < 1e-6
    assert rep["joint_names"]["/joint_states"] == [PANDA]
    assert rep["labels"]["/human/points"] == {"0": 31 * 19, "3": 31 * 19}
    assert rep["cloud_frames"]["/human/points"] == ["cam"]
    assert rep["static_frames"][0]["child"] == "cam"
    assert any(g["kind"] == "state gap" and abs(g["duration_s"] - 0.2) < 1e-6 for g in rep["gaps"])
    r = CliRunner().invoke(main, ["inspect", str(path)])
    assert r.exit_code == 0 and "sane" in r.output


@pytest.mark.req("SSM-REQ-105")
def test_inspect_damaged_exits_2(tmp_path):
    path = write_log(tmp_path / "a.mcap", Spec(duration=3.0))
    data = path.read_bytes()
    path.write_bytes(data[: len(data) * 2 // 3])
    r = CliRunner().invoke(main, ["inspect", str(path), "--json"])
    assert r.exit_code == 2
    assert json.loads(r.output)["problems"]


def test_inspect_not_mcap_one_line(tmp_path):
    p = tmp_path / "x.mcap"
    p.write_text("version https://git-lfs.github.com/spec/v1\n")
    r = CliRunner().invoke(main, ["inspect", str(p)])
    assert r.exit_code == 2 and "Git LFS pointer" in r.output and "Traceback" not in r.output


def test_inspect_with_config_unmapped_label(tmp_path):
    import tomli_w

    path = write_log(tmp_path / "a.mcap", Spec(label_override=5))
    cfg = tmp_path / "cell.toml"
    cfg.write_text(
        tomli_w.dumps(
            {
                "robot": {"builtin": "panda", "base_frame": "panda_link0"},
                "topics": {
                    "joint_states": "/joint_states",
                    "human_cloud": "/human/points",
                    "joint_command": "/joint_command",
                },
                "safety": {"stopping_time": 0.25},
                "labels": {"0": "hand"},
            }
        )
    )
    r = CliRunner().invoke(main, ["inspect", str(path), "--config", str(cfg), "--json"])
    assert r.exit_code == 2, r.output
    assert any("unmapped label 5" in p for p in json.loads(r.output)["problems"])


CONFORMANCE = conformance_files()


@pytest.mark.parametrize("path", CONFORMANCE, ids=[p.name for p in CONFORMANCE])
def test_conformance_files_inspect_clean(path, tmp_path):
    real, n_messages = rebuild(path, tmp_path / path.name)
    r = CliRunner().invoke(main, ["inspect", str(real), "--json"])
    assert r.exit_code == 0, r.output
    rep = json.loads(r.output)
    assert sum(t["count"] for t in rep["topics"]) == n_messages and not rep["problems"]


def test_all_conformance_files_present():
    assert len(CONFORMANCE) == 416
