"""Every command and every option is documented (like sqlite-utils: a test fails when not)."""

from __future__ import annotations

from pathlib import Path

import click
import pytest
from click.testing import CliRunner

from ssmcheck.cli import main

ROOT = Path(__file__).resolve().parents[1]
EXPECTED = {
    "verify",
    "report",
    "view",
    "open",
    "inspect",
    "simulate",
    "compare",
    "limits",
    "fleet",
    "qualify",
    "rules",
}


def test_every_contract_command_exists():
    assert EXPECTED <= set(main.commands), sorted(EXPECTED - set(main.commands))


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_command_is_in_the_readme_and_the_tutorial(name):
    readme = (ROOT / "README.md").read_text()
    tutorial = (ROOT / "docs" / "tutorial.md").read_text()
    assert f"ssmcheck {name}" in readme
    assert f"ssmcheck {name}" in tutorial


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_help_has_examples_and_documents_every_option(name):
    cmd = main.commands[name]
    res = CliRunner().invoke(main, [name, "--help"])
    assert res.exit_code == 0
    assert "Example" in res.output, f"{name} --help has no examples"
    for param in cmd.params:
        if isinstance(param, click.Option) and not param.hidden:
            assert param.help, f"{name} {param.opts[0]} has no help text"
