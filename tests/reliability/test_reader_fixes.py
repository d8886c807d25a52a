"""Regression tests of the reader fixes found by the corpus (see also the corpus cases named)."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from ssmcheck.cli import main
from ssmcheck.config import SafetyConfig
from ssmcheck.logs.assembler import CycleAssembler, PendingCloud, Sample, Series

from .make_corpus import CELL, RosLog, regular_log

MS = 1_000_000  # [ns]


@pytest.mark.req("SSM-REQ-035")
def test_series_flags_backward_and_conflicting_stamps_only():
    s = Series(margin=20 * MS)
    for k in range(5):
        s.add(Sample(k * 10 * MS, np.array([float(k)])))
    s.add(Sample(40 * MS, np.array([4.0])))  # an exact repeat: dropped, harmless
    assert not s.suspect and len(s.samples) == 5
    s.add(Sample(40 * MS, np.array([9.0])))  # same stamp, other value: ambiguous
    assert s.suspect_at(40 * MS) and s.suspect_at(25 * MS) and not s.suspect_at(10 * MS)
    s.add(Sample(5 * MS, np.array([0.5])))  # the clock went back
    assert s.suspect_at(0) and not s.suspect_at(100 * MS)  # [5 - 20, 40 + 20] ms, merged
    assert Series().suspect == [] and Series().margin is None  # untracked by default


@pytest.mark.req("SSM-REQ-035")
def test_cloud_with_repeated_or_backward_stamp_is_unverifiable():
    safety = SafetyConfig(stopping_time=0.25)
    asm = CycleAssembler(safety, [False], has_command=False, has_scaling=False, state_topic="/js")
    for k in range(30):
        asm.states.add(Sample(k * 10 * MS, np.array([0.0]), np.array([0.0])))
    pts, reg = np.zeros((1, 3)), np.zeros(1, dtype=np.int64)
    for stamp in (100 * MS, 200 * MS, 200 * MS, 150 * MS):
        asm.add_cloud(PendingCloud(stamp, 0, stamp, "base", pts, reg, n_raw=1))
    reasons = [c.reason for c in asm.flush()]
    # one cycle per distinct stamp (CONTRACT §3): the two clouds stamped 200 ms make one cycle,
    # which holds the later one (same stamp twice); the one at 150 ms went back
    assert reasons[0] is None and reasons.count(None) == 1 and len(reasons) == 3
    assert sum("not after the previous cloud" in (r or "") for r in reasons) == 2


@pytest.mark.req("SSM-REQ-035")
def test_exact_duplicate_states_still_verify(tmp_path):
    """A republished joint state (same stamp, same values) is not a fault: the log still passes."""

    def state(log: RosLog, k: int, ns: int) -> None:
        log.state(ns)
        if k == 50:
            log.state(ns, log_ns=ns + 1_200_000)

    log = regular_log(tmp_path / "dup.mcap", 1.0, state=state)
    (tmp_path / "cell.toml").write_text(CELL)
    res = CliRunner().invoke(main, ["verify", str(log), "--config", str(tmp_path / "cell.toml"), "--quiet"])
    assert res.exit_code == 0, res.stderr
