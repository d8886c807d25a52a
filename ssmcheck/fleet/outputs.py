"""OUTDIR/fleet.json (schemas/fleet.schema.json): one entry per recording, the fleet status.

Everything outside `run` is deterministic (same inputs -> same bytes, whatever the executor,
cache hit or not); timing, hosts, the executor and the command line live under `run` only.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
from pathlib import Path
from typing import Any

from ..status import ExitStatus, most_severe
from . import audit_api as api
from .layout import Layout
from .run import FleetRun

FORMAT = "ssmcheck-fleet/1"
COUNT_KEYS = ("cycles", "ok", "violations", "unverifiable", "no_human")
STATUS_TEXT = {
    0: "COMPLIANT",
    1: "VIOLATIONS FOUND",
    2: "INPUT ERROR",
    3: "NOT VERIFIABLE",
    4: "INTERNAL ERROR",
}
#: Sort rank, most severe first (CONTRACT §1: 4, 2, 1, 3, 0).
SEVERITY_RANK = {4: 0, 2: 1, 1: 2, 3: 3, 0: 4}


def recording_entry(layout: Layout, run: FleetRun, k: int) -> dict[str, Any]:
    """The fleet.json entry of the k-th recording."""
    entry, outcome = run.entries[k], run.outcomes[k]
    s = outcome.summary
    status = int(outcome.exit_status)
    counts = s.get("counts") or {key: 0 for key in COUNT_KEYS}
    return {
        "id": entry.rid,
        "log": str(entry.log),
        "config": str(entry.config) if entry.config else None,
        "cell": entry.cell,
        "exit_status": status,
        "verdict": STATUS_TEXT[status],
        "counts": {key: int(counts[key]) for key in COUNT_KEYS},
        "hashes": {
            "files": s.get("files", []),
            "config_sha256": s.get("config_sha256"),
            "model_sha256": s.get("model_sha256"),
        },
        "worst_utilisation": s.get("worst_utilisation"),
        "worst_segment": s.get("worst_segment"),
        "first_stamp_ns": s.get("first_stamp_ns"),
        "last_stamp_ns": s.get("last_stamp_ns"),
        "violation_intervals": int(s.get("violation_intervals", 0)),
        "unverifiable_intervals": int(s.get("unverifiable_intervals", 0)),
        "error": outcome.message,
        "verdict_path": layout.relative(layout.verdict_path(entry.rid)) if "counts" in s else None,
        "report_path": layout.relative(layout.report_index(entry.rid)) if "counts" in s else None,
        "cycles_path": layout.relative(layout.partition_dir(entry.rid)) if "counts" in s else None,
    }


def fleet_document(
    layout: Layout, run: FleetRun, command: list[str], started: _dt.datetime, trends: dict[str, str]
) -> dict[str, Any]:
    """The whole fleet.json document."""
    recordings = [recording_entry(layout, run, k) for k in range(len(run.entries))]
    status = (
        int(most_severe(r["exit_status"] for r in recordings)) if recordings else int(ExitStatus.INPUT_ERROR)
    )
    by_status = {str(code): sum(r["exit_status"] == code for r in recordings) for code in STATUS_TEXT}
    totals: dict[str, Any] = {key: sum(r["counts"][key] for r in recordings) for key in COUNT_KEYS}
    totals.update(recordings=len(recordings), by_status=by_status)
    finished = started + _dt.timedelta(seconds=run.seconds)
    return {
        "format": FORMAT,
        "tool": {"name": "ssmcheck", "version": api.SSMCHECK_VERSION},
        "exit_status": status,
        "verdict": STATUS_TEXT[status],
        "totals": totals,
        "cells": sorted({r["cell"] for r in recordings}),
        "trends": dict(sorted(trends.items())),
        "recordings": recordings,
        "run": {
            "command": [str(c) for c in command],
            "started_at": _iso(started),
            "finished_at": _iso(finished),
            "seconds": round(run.seconds, 3),
            "executor": run.executor,
            "hosts": run.hosts,
            "cache_hits": sum(o.cached for o in run.outcomes),
            "audited": sum(not o.cached and "counts" in o.summary for o in run.outcomes),
            "recordings": {
                o.rid: {
                    "cached": o.cached,
                    "seconds": round(o.seconds, 3),
                    "host": o.host,
                    "windows": o.windows,
                }
                for o in run.outcomes
            },
        },
    }


def _iso(t: _dt.datetime) -> str:
    return t.astimezone(_dt.UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")


def worst_first(recordings: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Most severe status first, then the highest worst utilisation, then the id."""

    def utilisation(r: dict[str, Any]) -> float:
        u = r.get("worst_utilisation")
        if u == "inf":
            return math.inf
        return float(u) if isinstance(u, (int, float)) else -math.inf

    return sorted(recordings, key=lambda r: (SEVERITY_RANK[r["exit_status"]], -utilisation(r), r["id"]))


def dumps(document: dict[str, Any]) -> str:
    """Canonical JSON text (sorted keys, 2-space indent, trailing newline)."""
    return json.dumps(document, sort_keys=True, indent=2, ensure_ascii=False, allow_nan=False) + "\n"


def write_atomic(path: Path, text: str) -> None:
    """Write text to a temporary file beside path, then rename it over path."""
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
