"""A requirement's status says what the code does: each `planned` requirement that can be probed
cheaply is probed, and the probe must find the feature absent. When another change implements it,
this test fails and names the requirement whose status (and KNOWN_PROBLEMS entry) must change.
(The implemented ones are shown present by the validation suite and the traced tests.)"""

from __future__ import annotations

import json
from importlib import resources

import pytest
from click.testing import CliRunner
from ssmcheck.audit_types import CYCLE_COLUMNS

from ssmcheck.cli import main
from ssmcheck.config import load_config
from ssmcheck.errors import SsmcheckError
from ssmcheck.qualify.cases_inputs import write_cell
from ssmcheck.qualify.requirements import load_requirements
from ssmcheck.qualify.suite import CaseContext


def _accepts(tmp_path, **cell) -> bool:
    """True when the one-joint cell with these edits loads (the key is known)."""
    ctx = CaseContext(tmp_path, runner=None)  # type: ignore[arg-type]
    try:
        load_config(write_cell(ctx, **cell))
    except SsmcheckError:
        return False
    return True


def _verify_option(name: str) -> bool:
    return any(name in p.opts for p in main.commands["verify"].params)


def _verdict_property(name: str) -> bool:
    schema = json.loads(
        resources.files("ssmcheck.report").joinpath("templates/verdict.schema.json").read_text()
    )
    return name in json.dumps(schema)


PROBES = {
    "SSM-REQ-016": lambda p: _accepts(p, extra_safety='rule = "iso15066-ssm"\nreaction_time = 0.1'),
    "SSM-REQ-018": lambda p: _accepts(p, extra_safety="human_speed = 1.6"),
    "SSM-REQ-019": lambda p: _accepts(p, extra_safety="reaction_time = 0.1"),
    "SSM-REQ-020": lambda p: "d_eff" in CYCLE_COLUMNS,
    "SSM-REQ-021": lambda p: _accepts(p, segments='segments = [["link1", "tip", 0.06]]'),
    "SSM-REQ-037": lambda p: "event" in CYCLE_COLUMNS,
    "SSM-REQ-038": lambda p: _verdict_property("before_first_cloud_s"),
    "SSM-REQ-064": lambda p: _accepts(p, extra='\n[cloud]\nunlabelled = "strictest"'),
    "SSM-REQ-080": lambda p: _accepts(p, tool_frame='tool_frame = "tip"\nassume_massless = ["tip"]'),
    "SSM-REQ-081": lambda p: _accepts(p, extra_safety="velocity_from_positions = true"),
    "SSM-REQ-133": lambda p: _verify_option("--assessor"),
    "SSM-REQ-140": lambda p: "fleet" in main.commands,
}


@pytest.mark.parametrize("req_id", sorted(PROBES))
def test_planned_feature_is_absent(req_id, tmp_path):
    req = load_requirements().by_id(req_id)
    present = PROBES[req_id](tmp_path)
    assert req.status == "planned"
    assert not present, (
        f"{req_id} looks implemented: set its status to implemented, trace its tests, move its KNOWN_PROBLEMS entry"
    )


def test_the_probes_can_see_a_present_feature(tmp_path):
    assert _accepts(tmp_path, extra_safety="force_scale = 0.5")  # a known key loads
    assert _verify_option("--jobs") and "limits" in main.commands and "utilisation" in CYCLE_COLUMNS
    assert _verdict_property("assumptions")


def test_qualify_help_documents_every_option():
    res = CliRunner().invoke(main, ["qualify", "--help"])
    assert res.exit_code == 0 and "Example" in res.output
    assert all(p.help for p in main.commands["qualify"].params if hasattr(p, "help") and p.name != "help")
