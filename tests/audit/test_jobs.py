"""--jobs N gives byte-identical outputs to --jobs 1 (CONTRACT §5, issue 8)."""

from __future__ import annotations

import sys

import pytest
from click.testing import CliRunner

from ssmcheck.cli import main
from ssmcheck.config import load_config
from ssmcheck.robot import RobotModel

from .calibrated import reference_utilisation, write_calibrated_log, write_cell


@pytest.mark.req("SSM-REQ-102")
def test_jobs_2_is_byte_identical_to_jobs_1(tmp_path):
    cell = write_cell(tmp_path)
    cfg = load_config(cell)
    u0 = reference_utilisation(cfg, RobotModel.from_config(cfg))
    log = tmp_path / "long.mcap"
    write_calibrated_log(log, [0.3, 0.9, 1.2, 0.5, 1.05, 0.7] * 100, u0)  # 600 cycles, 3 batches
    outputs = {}
    for jobs in (1, 2):
        j, c = tmp_path / f"v{jobs}.json", tmp_path / f"c{jobs}.csv"
        res = CliRunner().invoke(
            main,
            [
                "verify",
                str(log),
                "--config",
                str(cell),
                "--jobs",
                str(jobs),
                "--json",
                str(j),
                "--cycles",
                str(c),
                "--quiet",
            ],
        )
        assert res.exit_code == 1, res.output
        outputs[jobs] = (j.read_bytes(), c.read_bytes())
    assert outputs[1][1] == outputs[2][1]
    # the verdict records the command line, which differs only in the --jobs value and paths
    import json

    v1, v2 = json.loads(outputs[1][0]), json.loads(outputs[2][0])
    assert v1.pop("command") != v2.pop("command")
    assert v1 == v2
    assert outputs[1][0].count(b"\n") == outputs[2][0].count(b"\n")


# ----------------------------------------------------------------------------- windows
# One log over several workers, window by window (issue 8): results must be those of one pass.

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from logs.test_window import write_rich_cell, write_rich_log  # noqa: E402

from ssmcheck.audit import AuditOptions, audit_recording, plan_windows  # noqa: E402
from ssmcheck.audit.windows import audit_windows  # noqa: E402
from ssmcheck.logs import open_recording  # noqa: E402
from ssmcheck.report.tables import write_cycles  # noqa: E402
from ssmcheck.report.verdict import build_verdict, dumps  # noqa: E402


def _outputs(tmp_path, name, result):
    csv, parquet = tmp_path / f"{name}.csv", tmp_path / f"{name}.parquet"
    write_cycles(csv, [result])
    write_cycles(parquet, [result])
    return dumps(build_verdict([result])), csv.read_bytes(), parquet.read_bytes()


@pytest.fixture(scope="module")
def rich_cell(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rich_audit")
    log = write_rich_log(folder / "rich.mcap")
    cell = write_rich_cell(folder, stopping_time=2.0)  # long enough for some violations
    cfg = load_config(cell)
    model = RobotModel.from_config(cfg)
    return log, cfg, model, audit_recording(log, cfg, model)


@pytest.mark.parametrize("jobs,window_s", [(2, 1.3), (3, 2.0), (2, 3.1)])
def test_windows_give_the_one_pass_outputs(tmp_path, rich_cell, jobs, window_s):
    log, cfg, model, one = rich_cell
    statuses = set(one.cycles["status"])
    assert statuses == {"ok", "violation", "unverifiable"}, statuses
    opts = AuditOptions(jobs=jobs, window_s=window_s)
    rec = open_recording([log], cfg, model.joint_names, model.continuous, hash_files=False)
    assert len(plan_windows(rec, cfg, opts)) >= 4
    windowed = audit_windows([log], rec, cfg, model, opts, None)
    assert windowed is not None  # the window path itself, not the one-pass fallback
    assert _outputs(tmp_path, "w", windowed) == _outputs(tmp_path, "one", one)


def test_sinks_keep_the_one_pass(rich_cell):
    log, cfg, model, one = rich_cell

    class Sink:
        def __init__(self):
            self.stamps = []

        def add(self, cycle, row, state):
            self.stamps.append(cycle.stamp_ns)

        def close(self, result):
            pass

    sink = Sink()
    res = audit_recording(log, cfg, model, sinks=[sink], options=AuditOptions(jobs=2, window_s=1.3))
    assert sink.stamps == list(one.cycles["stamp_ns"]) and res.cycles.equals(one.cycles)


def test_calibrated_long_log_takes_the_window_path(tmp_path):
    cell = write_cell(tmp_path)
    cfg = load_config(cell)
    model = RobotModel.from_config(cfg)
    u0 = reference_utilisation(cfg, model)
    log = tmp_path / "long.mcap"
    write_calibrated_log(log, [0.3, 0.9, 1.2, 0.5, 1.05, 0.7] * 100, u0)
    rec = open_recording([log], cfg, model.joint_names, model.continuous, hash_files=False)
    opts = AuditOptions(jobs=2)
    assert len(plan_windows(rec, cfg, opts)) == 2  # the CLI test above runs the window path
    windowed = audit_windows([log], rec, cfg, model, opts, None)
    assert windowed is not None
    assert _outputs(tmp_path, "w", windowed) == _outputs(tmp_path, "one", audit_recording(log, cfg, model))


def test_light_log_by_its_cycles_not_its_duration(tmp_path, monkeypatch):
    from ssmcheck.audit import pipeline
    from ssmcheck.audit.timeline import open_timeline

    cell = write_cell(tmp_path)
    cfg = load_config(cell)
    model = RobotModel.from_config(cfg)
    log = tmp_path / "short.mcap"
    write_calibrated_log(log, [0.3, 0.9] * 50, reference_utilisation(cfg, model))
    rec = open_timeline([log], cfg, model)  # as audit_recording opens it
    expected = pipeline.expected_cycles(rec, cfg)
    assert expected is not None and expected >= 100  # every message counted by the summary
    assert pipeline.is_light(rec, cfg)
    monkeypatch.setattr(pipeline, "LIGHT_LOG_CYCLES", expected)  # as many cycles: worth a pool
    assert not pipeline.is_light(rec, cfg)


def test_progress_gets_the_summarys_cycle_bound(tmp_path):
    """The progress callback is given a total before reading (it was None: the count was
    taken from what had been read so far, i.e. nothing)."""
    cell = write_cell(tmp_path)
    cfg = load_config(cell)
    model = RobotModel.from_config(cfg)
    log = tmp_path / "p.mcap"
    write_calibrated_log(log, [0.3, 0.9] * 20, reference_utilisation(cfg, model))
    seen: list[tuple[int, int | None]] = []
    result = audit_recording(log, cfg, model, progress=lambda n, total: seen.append((n, total)))
    totals = {total for _, total in seen}
    assert len(totals) == 1 and None not in totals
    assert len(result.cycles) <= totals.pop()


def _loaded_models() -> dict[str, str]:
    """In a window worker: the config paths it holds a model for, and the models' hashes."""
    from ssmcheck.audit import windows

    return {path: model.sha256 for path, (_, model) in windows._WORKER.loaded.items()}


def test_workers_load_their_own_model_as_the_pool_starts(rich_cell, monkeypatch):
    """A window worker starts as its pool is made and loads the config and model itself: it
    holds the pool's config only, never an entry its parent held (a forked worker inherits the
    parent's memory; here the parent holds a stale one under another path)."""
    from ssmcheck.audit import window_pool, windows

    _, cfg, model, _ = rich_cell
    monkeypatch.setattr(windows._WORKER, "loaded", {"/elsewhere/cell.toml": (cfg, model)})
    with window_pool(cfg.path, 2) as pool:
        assert pool is not None
        assert len(pool._processes) == 1  # started with the pool, not at the first window
        held = pool.submit(_loaded_models).result()
    assert held == {str(cfg.path): model.sha256}


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="window workers fork on Linux only")
def test_a_config_edited_at_the_same_path_reaches_the_workers(tmp_path, rich_cell):
    """Two windowed audits in one process, the cell file rewritten at the same path in between
    (a longer stopping time): the second audit's forked workers use the second config, so its
    windows give the one-pass outputs of that config (a worker that kept the first config
    would audit its window with the old stopping time)."""
    log = rich_cell[0]
    folder = tmp_path / "cell"
    folder.mkdir()
    outputs = []
    for stopping_time in (0.25, 2.0):
        cell = write_rich_cell(folder, stopping_time=stopping_time)  # the same path both times
        cfg = load_config(cell)
        model = RobotModel.from_config(cfg)
        opts = AuditOptions(jobs=2, window_s=1.3)
        rec = open_recording([log], cfg, model.joint_names, model.continuous, hash_files=False)
        windowed = audit_windows([log], rec, cfg, model, opts, None)
        assert windowed is not None
        one = audit_recording(log, cfg, model)
        assert _outputs(tmp_path, f"w{stopping_time}", windowed) == _outputs(
            tmp_path, f"one{stopping_time}", one
        )
        outputs.append(one.cycles["utilisation"].to_numpy())
    assert not np.array_equal(outputs[0], outputs[1])  # the two configs do audit differently


def test_a_window_audited_with_another_config_is_not_merged(tmp_path, rich_cell, monkeypatch):
    """A worker that audited its window with another config than this process's (a spawned
    worker reads the file itself; it may have been edited since) is caught by the config hash
    of its outcome: the log is then audited in one pass (None here), never merged."""
    from concurrent.futures import ThreadPoolExecutor

    from ssmcheck.audit import windows

    log, cfg, model, _ = rich_cell
    stale = load_config(write_rich_cell(tmp_path, stopping_time=0.25))  # another stopping time
    assert stale.sha256() != cfg.sha256()
    monkeypatch.setattr(windows._WORKER, "loaded", {str(cfg.path): (stale, model)})
    opts = AuditOptions(jobs=2, window_s=1.3)
    rec = open_recording([log], cfg, model.joint_names, model.continuous, hash_files=False)
    with ThreadPoolExecutor(1) as pool:  # window_job in this process: it finds the stale config
        assert audit_windows([log], rec, cfg, model, opts, None, given=pool) is None
