"""`limits --help` states the PFL term as computed for each contact model."""

from __future__ import annotations

from click.testing import CliRunner

from ssmcheck.cli import main


def test_help_distinguishes_quasi_static_and_transient():
    out = CliRunner().invoke(main, ["limits", "--help"]).output
    assert "v <= C sqrt(m_R^-1)              quasi-static contact" in out
    assert "v <= C sqrt(m_R^-1 + m_H^-1)     transient contact" in out
