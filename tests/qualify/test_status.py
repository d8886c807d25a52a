"""A requirement's status says what the code does: each requirement that can be probed cheaply is
probed, and the probe must find the feature present exactly when the status is `implemented`.
When a change implements a planned feature (or removes one), this test fails and names the
requirement whose status (and KNOWN_PROBLEMS entry) must change. The probes are themselves
checked to see both a present and an absent feature, so none can pass whatever the code does."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from ssmcheck.audit import CYCLE_COLUMNS
from ssmcheck.cli import main
from ssmcheck.config import load_config
from ssmcheck.errors import SsmcheckError
from ssmcheck.qualify.cases_inputs import base_plan, write_cell
from ssmcheck.qualify.requirements import load_requirements
from ssmcheck.qualify.rosgen import write_log
from ssmcheck.qualify.suite import CaseContext


def _accepts(tmp_path, **cell) -> bool:
    """True when the one-joint cell with these edits loads (the key is known)."""
    ctx = CaseContext(tmp_path, runner=None)  # type: ignore[arg-type]
    try:
        load_config(write_cell(ctx, **cell))
    except SsmcheckError:
        return False
    return True


def _loads(path: str) -> bool:
    try:
        load_config(Path(path))
    except SsmcheckError:
        return False
    return True


def _option(command: str, name: str) -> bool:
    cmd = main.commands.get(command)
    return cmd is not None and any(name in p.opts for p in cmd.params)


def _verdict_property(name: str) -> bool:
    schema = json.loads(
        resources.files("ssmcheck.report").joinpath("templates/verdict.schema.json").read_text()
    )
    return name in json.dumps(schema)


def _verifies_eye_in_hand(tmp_path) -> bool:
    """True when a cloud in the moving link's frame (link1) is audited (exit 0/1/3), not refused.
    The point is 0.3 m along link1's y axis: h ahead of the tip's tangent at the link's root."""
    from ssmcheck.cli.qualify import in_process_runner

    ctx = CaseContext(tmp_path, in_process_runner)
    plan = base_plan(frame="link1", cloud=lambda t: (np.array([[0.5, 0.3, 0.0]]), np.array([3])))
    run = ctx.verify([write_log(ctx.path("run.mcap"), plan)], write_cell(ctx))
    return run.outcome.exit_code in (0, 1, 3)


PROBES = {
    "SSM-REQ-016": lambda p: _accepts(p, extra_safety='rule = "iso15066-ssm"\nreaction_time = 0.1'),
    "SSM-REQ-017": lambda p: _accepts(p, extra_safety='rule = "iso15066-combined"\nreaction_time = 0.1'),
    "SSM-REQ-018": lambda p: _accepts(p, extra_safety="human_speed = 1.6"),
    "SSM-REQ-019": lambda p: (
        _accepts(p, extra_safety="reaction_time = 0.1") is False
        and _accepts(p, extra_safety='rule = "iso15066-ssm"') is False
    ),
    "SSM-REQ-020": lambda p: {"d_eff", "S_h", "S_r", "S_s", "radius", "v_pfl"} <= set(CYCLE_COLUMNS),
    "SSM-REQ-021": lambda p: _accepts(p, segments='segments = [["link1", "tip", 0.06]]'),
    "SSM-REQ-022": lambda p: _accepts(p, tool_frame='tool_frame = "tip"\npackage_paths = { pkg = "." }'),
    "SSM-REQ-037": lambda p: {"event", "cloud_age", "cloud_stamp_ns"} <= set(CYCLE_COLUMNS),
    "SSM-REQ-038": lambda p: _verdict_property("before_first_cloud_s"),
    "SSM-REQ-063": lambda p: _accepts(
        p, human_cloud='human_cloud = "/human/points"\ncommand_joints = ["j1"]'
    ),
    "SSM-REQ-064": lambda p: _accepts(p, extra='\n[cloud]\nunlabelled = "strictest"'),
    "SSM-REQ-065": _verifies_eye_in_hand,
    "SSM-REQ-080": lambda p: _accepts(p, tool_frame='tool_frame = "tip"\nassume_massless = ["tip"]'),
    "SSM-REQ-081": lambda p: _accepts(p, extra_safety="velocity_from_positions = true"),
    "SSM-REQ-085": lambda p: not _accepts(p, extra='03 = "upper_arm"'),
    "SSM-REQ-087": lambda p: _option("verify", "--max-chunk-mib") and not _loads("/dev/zero"),
    "SSM-REQ-135": lambda p: _option("open", "--at") and _option("view", "--spawn"),
    "SSM-REQ-133": lambda p: all(
        _option("verify", o) for o in ("--assessor", "--site", "--reference", "--pdf")
    ),
    "SSM-REQ-140": lambda p: "fleet" in main.commands,
    "SSM-REQ-141": lambda p: _option("fleet", "--cache") and _option("fleet", "--no-cache"),
}


@pytest.mark.parametrize("req_id", sorted(PROBES))
def test_a_probed_feature_is_present_exactly_when_implemented(req_id, tmp_path):
    req = load_requirements().by_id(req_id)
    present = bool(PROBES[req_id](tmp_path))
    if req.applicable:
        assert present, f"{req_id} is implemented but its probe finds the feature absent"
    else:
        assert not present, (
            f"{req_id} looks implemented: set its status to implemented, trace its tests, "
            "add a validation case, move its KNOWN_PROBLEMS entry"
        )


def test_every_planned_requirement_that_can_be_probed_is():
    """Every planned requirement has a probe (none is planned in this build)."""
    planned = {r.id for r in load_requirements().requirements if not r.applicable}
    assert planned <= set(PROBES), sorted(planned - set(PROBES))


def test_the_probes_can_see_a_present_and_an_absent_feature(tmp_path):
    assert _accepts(tmp_path, extra_safety="force_scale = 0.5")  # a known key loads
    assert not _accepts(tmp_path, extra_safety="no_such_key = 0.5")  # an unknown one does not
    assert not _accepts(tmp_path, extra_safety='rule = "no-such-rule"\nreaction_time = 0.1')
    assert _accepts(tmp_path, extra='4 = "upper_arm"') and not _loads(str(tmp_path / "missing.toml"))
    assert _loads(str(write_cell(CaseContext(tmp_path, runner=None))))  # type: ignore[arg-type]
    assert _option("verify", "--jobs") and not _option("verify", "--no-such-option")
    assert not _option("no-such-command", "--jobs")
    assert "limits" in main.commands and "utilisation" in CYCLE_COLUMNS and "no_such" not in CYCLE_COLUMNS
    assert _verdict_property("assumptions") and not _verdict_property("no_such_property_anywhere")


def test_the_eye_in_hand_probe_sees_an_audited_cloud(tmp_path):
    """The same probe with the cloud in the base frame is audited: it can say present."""
    from ssmcheck.cli.qualify import in_process_runner

    ctx = CaseContext(tmp_path, in_process_runner)
    run = ctx.verify([write_log(ctx.path("run.mcap"), base_plan())], write_cell(ctx))
    assert run.outcome.exit_code in (0, 1, 3)


def test_qualify_help_documents_every_option():
    res = CliRunner().invoke(main, ["qualify", "--help"])
    assert res.exit_code == 0 and "Example" in res.output
    assert all(p.help for p in main.commands["qualify"].params if hasattr(p, "help") and p.name != "help")
