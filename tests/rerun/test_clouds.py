"""Cloud size control: full clouds around violations, decimated and subsampled elsewhere."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rr_fakelog import PERIOD, feed, make_log
from rr_readback import read_rrd

from ssmcheck.rerun_rec import RerunSink
from ssmcheck.rerun_rec.clouds import AUTO_EVERY, AUTO_FULL_CYCLES, CloudSelector, subsample

MS = 1_000_000


def test_subsample_is_deterministic_and_bounded():
    assert subsample(10, None) is None and subsample(10, 10) is None
    idx = subsample(1000, 7)
    assert len(idx) == 7 and np.all(np.diff(idx) > 0) and idx[0] == 0 and idx[-1] < 1000
    np.testing.assert_array_equal(idx, subsample(1000, 7))


def _run(selector: CloudSelector, violating: list[bool], period_ns: int = 100 * MS):
    out = []
    for k, bad in enumerate(violating):
        pts = np.full((50, 3), float(k))
        out += list(selector.push(k, k * period_ns, pts, np.zeros(50, np.int64), bad))
    return out + list(selector.drain())


@settings(max_examples=40, deadline=None)
@given(st.lists(st.booleans(), min_size=1, max_size=80), st.integers(1, 6), st.integers(1, 60))
def test_every_cycle_gets_one_decision_in_order(violating, every, max_points):
    sel = CloudSelector(cloud_every=every, max_points=max_points)
    decisions = _run(sel, violating)
    assert [d.cycle for d in decisions] == list(range(len(violating)))
    bad = [k for k, b in enumerate(violating) if b]
    for d in decisions:
        near = any(abs(d.cycle - b) * 100 * MS <= 1_000 * MS for b in bad)
        if near:  # within 1 s of a violation: the whole cloud
            assert d.full and d.points is not None and len(d.points) == 50
        elif d.points is not None:
            assert len(d.points) <= max_points
            assert np.all(d.points == d.cycle)  # the cycle's own points


def test_decimation_away_from_violations():
    violating = [False] * 60
    violating[30] = True
    decisions = _run(CloudSelector(cloud_every=5, max_points=20), violating)
    kept = [d.cycle for d in decisions if d.points is not None]
    full = [d.cycle for d in decisions if d.full]
    assert full == list(range(20, 41))
    assert set(kept) == set(range(20, 41)) | {k for k in range(60) if k % 5 == 0}
    assert all(len(d.points) == 20 for d in decisions if d.points is not None and not d.full)


def test_auto_default_keeps_every_cycle_of_a_short_log_then_decimates():
    n = AUTO_FULL_CYCLES + 3 * AUTO_EVERY
    decisions = _run(CloudSelector(), [False] * n, period_ns=10 * MS)
    kept = [d.cycle for d in decisions if d.points is not None]
    assert kept[:AUTO_FULL_CYCLES] == list(range(AUTO_FULL_CYCLES))
    assert kept[AUTO_FULL_CYCLES:] == list(range(AUTO_FULL_CYCLES, n, AUTO_EVERY))


@pytest.mark.parametrize("bad", [0, -3])
def test_invalid_options(bad):
    with pytest.raises(ValueError):
        CloudSelector(cloud_every=bad)
    with pytest.raises(ValueError):
        CloudSelector(max_points=bad)


def test_decimated_recording_clears_skipped_clouds(tmp_path, cfg, model):
    log = make_log(model, cfg, n=60, violating=(range(30, 31),), n_points=100)
    sink = RerunSink(tmp_path / "dec.rrd", cfg, model, cloud_every=5, max_points=20)
    feed(sink, log)
    human = read_rrd(sink.path)["/world/human"]
    clouds = {r["cycle"]: len(r["Points3D:positions"]) for r in human.rows_with("Points3D:positions")}
    cleared = [r["cycle"] for r in human.rows_with("Clear:is_recursive")]
    near = set(range(30 - 1_000 * MS // PERIOD, 30 + 1_000 * MS // PERIOD + 1))
    assert {k for k, n in clouds.items() if n == 100} == near
    assert {k for k, n in clouds.items() if n != 100} == {k for k in range(60) if k % 5 == 0} - near
    assert all(n == 20 for k, n in clouds.items() if k not in near)
    assert sorted(set(clouds) | set(cleared)) == list(range(60)) and not set(clouds) & set(cleared)
    assert sink.n_clouds == len(clouds)
    full = RerunSink(tmp_path / "full.rrd", cfg, model)
    feed(full, log)
    assert full.n_clouds == 60
