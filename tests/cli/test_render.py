"""Progress totals come from the MCAP summary: the number of cloud messages."""

from __future__ import annotations

from pathlib import Path

from mcap.reader import make_reader

from ssmcheck.cli.render import expected_cycles, progress_context

LOG = Path(__file__).resolve().parents[2] / "sample_logs" / "handover_mixed.mcap"


def test_expected_cycles_counts_the_cloud_messages():
    with open(LOG, "rb") as f:
        n = sum(1 for _, c, _ in make_reader(f).iter_messages(topics=["/human/points"]))
    assert n > 0 and expected_cycles(LOG, "/human/points") == n
    assert expected_cycles(LOG, "/no/such/topic") is None


def test_unreadable_log_has_no_total(tmp_path):
    bad = tmp_path / "x.mcap"
    bad.write_bytes(b"not an mcap")
    assert expected_cycles(bad, "/human/points") is None


def test_disabled_progress_is_none():
    with progress_context(False, "x", 10) as cb:
        assert cb is None
