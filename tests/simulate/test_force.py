"""`simulate` refuses to overwrite an existing output without --force."""

from __future__ import annotations

from click.testing import CliRunner

from ssmcheck.cli import main

ARGS = ["--scenario", "handover", "--duration", "0.5", "--cloud-rate", "10", "--decimation", "8", "--quiet"]


def test_existing_output_needs_force(tmp_path):
    out = tmp_path / "run.mcap"
    out.write_bytes(b"precious")
    res = CliRunner().invoke(main, ["simulate", "-o", str(out), *ARGS])
    assert res.exit_code == 2
    assert "--force" in res.output and str(out) in res.output
    assert out.read_bytes() == b"precious" and not (tmp_path / "run.toml").exists()


def test_existing_toml_needs_force_too(tmp_path):
    (tmp_path / "run.toml").write_text("keep")
    res = CliRunner().invoke(main, ["simulate", "-o", str(tmp_path / "run.mcap"), *ARGS])
    assert res.exit_code == 2 and not (tmp_path / "run.mcap").exists()
    assert (tmp_path / "run.toml").read_text() == "keep"


def test_force_overwrites(tmp_path):
    out = tmp_path / "run.mcap"
    out.write_bytes(b"old")
    res = CliRunner().invoke(main, ["simulate", "-o", str(out), *ARGS, "--force"])
    assert res.exit_code == 0, res.output
    assert out.read_bytes()[:8] == b"\x89MCAP0\r\n" and (tmp_path / "run.toml").is_file()
