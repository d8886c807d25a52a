"""Nothing hangs: a task that does not finish is reported after --task-timeout, and when it
finishes later it writes nothing into OUTDIR (its run's staging folder is gone)."""

from __future__ import annotations

import threading
from pathlib import Path

from ssmcheck.fleet import audit_api, tasks
from ssmcheck.fleet.executors import Dask
from ssmcheck.fleet.fleet import audit_fleet
from ssmcheck.fleet.run import FleetOptions


def test_a_stuck_task_is_reported_and_writes_nothing_later(small_fleet, thread_client, tmp_path, monkeypatch):
    release, finished = threading.Event(), threading.Event()
    stuck = small_fleet / "cell_1" / "run_06.mcap"
    real_audit, real_finish = audit_api.audit_recording, tasks.finish

    def audit(paths, *args, **kwargs):
        if Path(paths[0]) == stuck:
            release.wait(120)  # a worker stuck on an unreachable file
        return real_audit(paths, *args, **kwargs)

    def finish(job, *args, **kwargs):
        try:
            return real_finish(job, *args, **kwargs)
        finally:
            if job.entry.log == stuck:
                finished.set()

    monkeypatch.setattr(audit_api, "audit_recording", audit)
    monkeypatch.setattr(tasks, "finish", finish)
    out = tmp_path / "out"
    options = FleetOptions(out, None, reports=False, window_s=None, task_timeout=5.0)
    doc = audit_fleet(small_fleet, options, executor=Dask(thread_client)).document
    entries = {r["id"]: r for r in doc["recordings"]}
    late = entries["cell_1__run_06"]
    assert late["exit_status"] == 2 and "no result from the workers within 5 s" in late["error"]
    assert late["verdict_path"] is None
    assert all(r["verdict_path"] for rid, r in entries.items() if rid != "cell_1__run_06")
    assert doc["exit_status"] == 2
    release.set()
    assert finished.wait(120)
    assert not (out / "recordings" / "cell_1__run_06").exists()
    assert not (out / "cycles" / "recording=cell_1__run_06").exists()
    assert not (out / ".staging").exists()
