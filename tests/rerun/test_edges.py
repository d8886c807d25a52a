"""Edge cases: unwritable output, inf utilisation, abort, idempotent close."""

from __future__ import annotations

import numpy as np
import pytest
from rr_fakelog import feed, make_log
from rr_readback import read_rrd

from ssmcheck.errors import UsageError
from ssmcheck.rerun_rec import RerunSink
from ssmcheck.rerun_rec.series import UTILISATION_PLOT_CAP


def test_missing_directory_is_a_usage_error(tmp_path, cfg, model):
    with pytest.raises(UsageError) as err:
        RerunSink(tmp_path / "nope" / "x.rrd", cfg, model)
    assert "nope" in err.value.one_line()


def test_infinite_utilisation_is_labelled_inf_and_plotted_at_the_cap(tmp_path, cfg, model):
    log = make_log(model, cfg, n=6, violating=(range(2, 3),))
    log.rows[2]["utilisation"] = float("inf")
    log.rows[2]["delta"] = 0.0
    sink = RerunSink(tmp_path / "inf.rrd", cfg, model)
    feed(sink, log)
    ents = read_rrd(sink.path)
    util = [r["Scalars:scalars"][0] for r in ents["/metrics/utilisation/combined"].rows]
    assert util[2] == UTILISATION_PLOT_CAP and np.isfinite(util).all()
    label = ents["/world/violation"].rows_with("Arrows3D:labels")[0]["Arrows3D:labels"][0]
    assert label.startswith("VIOLATION u=inf")
    assert ents["/world/binding"].rows_with("Arrows3D:colors")[2]["Arrows3D:colors"] is not None


def test_unverifiable_values_are_gaps_not_zeros(tmp_path, cfg, model):
    log = make_log(model, cfg, n=5, violating=(), unverifiable=(3,))
    sink = RerunSink(tmp_path / "gap.rrd", cfg, model)
    feed(sink, log)
    delta = [r["Scalars:scalars"][0] for r in read_rrd(sink.path)["/metrics/delta/combined"].rows]
    assert np.isnan(delta[3]) and not np.isnan(delta[:3]).any()


def test_abort_removes_the_file_and_close_is_idempotent(tmp_path, cfg, model):
    sink = RerunSink(tmp_path / "a.rrd", cfg, model)
    sink.abort()
    assert not sink.path.exists()
    log = make_log(model, cfg, n=3, violating=())
    done = RerunSink(tmp_path / "b.rrd", cfg, model)
    feed(done, log)
    size = done.size_bytes
    done.close(log.result)
    assert done.size_bytes == size == done.path.stat().st_size
