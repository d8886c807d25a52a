"""Sample logs match their README verdicts; every --fault is caught by `ssmcheck verify`."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from click.testing import CliRunner

from ssmcheck.cli import main
from ssmcheck.simulate.samples import SAMPLES, command

ROOT = Path(__file__).resolve().parents[2]
SAMPLE_DIR = ROOT / "sample_logs"


def _verify(log: Path) -> int:
    res = CliRunner().invoke(main, ["verify", str(log), "--config", str(log.with_suffix(".toml")), "--quiet"])
    assert res.exit_code in (0, 1, 3), res.output
    return res.exit_code


def _readme_rows() -> dict[str, tuple[str, int]]:
    rows = {}
    for line in (SAMPLE_DIR / "README.md").read_text().splitlines():
        m = re.match(r"\| (\S+\.mcap) \|[^|]*\| `([^`]+)` \|[^|]*\| (\d) \|", line)
        if m:
            rows[m.group(1)] = (m.group(2), int(m.group(3)))
    return rows


def test_readme_lists_every_sample_with_its_command():
    rows = _readme_rows()
    assert sorted(rows) == sorted(f"{n}.mcap" for n, *_ in SAMPLES)
    for name, options, status, _ in SAMPLES:
        assert rows[f"{name}.mcap"] == (command(name, options), status)


@pytest.mark.parametrize("name", [f"{n}.mcap" for n, *_ in SAMPLES])
def test_sample_log_verdict_matches_readme(name):
    expected = _readme_rows()[name][1]
    assert _verify(SAMPLE_DIR / name) == expected


@pytest.mark.req("SSM-REQ-107")
@pytest.mark.parametrize("fault", [None, "late", "drop", "ignore-region", "sign"])
def test_each_fault_is_caught_by_verify(sim_dir, fault):
    """The same 8 s mixed handover: compliant without a fault, exit 1 with each fault."""
    out = sim_dir / f"fault_{fault or 'none'}.mcap"
    args = [
        "simulate",
        "-o",
        str(out),
        "--scenario",
        "handover",
        "--policy",
        "mixed",
        "--seed",
        "4",
        "--duration",
        "8",
        "--cloud-rate",
        "10",
        "--decimation",
        "2",
        "--quiet",
    ]
    if fault:
        args += ["--fault", fault]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    assert _verify(out) == (1 if fault else 0)


def test_simulate_rejects_bad_options(tmp_path):
    res = CliRunner().invoke(main, ["simulate", "-o", str(tmp_path / "x.mcap"), "--scenario", "nope"])
    assert res.exit_code == 2 and not (tmp_path / "x.mcap").exists()
