"""The one adapter between the fleet and the audit core, the config, the robot and the report.

Every name the fleet uses from the rest of ssmcheck is imported here and nowhere else in
ssmcheck.fleet, so that a move of the audit (audit.py -> a package) is fixed in this file.
`windows_result` rebuilds a recording's result from its windows exactly as
`audit_recording(jobs > 1)` does (same row numbering, same merge, same digest check).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .. import __version__ as SSMCHECK_VERSION
from ..audit import (  # the same windows `verify --jobs` uses
    AuditOptions,
    _result,
    _RowStore,
    audit_recording,
    audit_window,
    failed_result,
    plan_windows,
    recording_name,
)
from ..audit_types import RecordingResult
from ..config import CellConfig, load_config
from ..logs import open_recording
from ..logs.assembler import KEEP_NS
from ..logs.recording import Recording, Window, WindowReport, merge_windows, window_margin_ns
from ..logs.source import resolve_log, sha256_file
from ..report import verdict as _verdict
from ..report.html import write_report
from ..report.tables import cycles_table
from ..report.verdict import build_verdict, dependency_versions, dumps
from ..robot import RobotModel

__all__ = [
    "SSMCHECK_VERSION",
    "AuditOptions",
    "CellConfig",
    "RecordingResult",
    "RobotModel",
    "Window",
    "audit_recording",
    "audit_window",
    "build_verdict",
    "cycles_table",
    "dependency_versions",
    "dumps",
    "failed_result",
    "load_config",
    "longer_margin_ns",
    "open_log",
    "plan_windows",
    "resolve_log",
    "rule_identity",
    "sha256_file",
    "windows_result",
    "write_report",
]


def open_log(log: Path, cfg: CellConfig, model: RobotModel) -> Recording:
    """The recording opened as audit_recording opens it (files not hashed yet)."""
    return open_recording(
        [log],
        cfg,
        model.joint_names,
        model.continuous,
        base_frame=getattr(model, "base_frame", None),
        hash_files=False,
    )


def longer_margin_ns(cfg: CellConfig) -> int:
    """The margin [ns] a window is re-read with when its start digest does not match."""
    return KEEP_NS + 2 * window_margin_ns(cfg)


def rule_identity() -> dict[str, Any]:
    """What identifies the rule a verdict applies: verdict format, criterion text, rule version."""
    criterion = build_verdict([], command=None)["criterion"]
    return {
        "format": _verdict.FORMAT,
        "criterion": criterion,
        "rule_version": getattr(_verdict, "RULE_VERSION", None),
    }


def windows_result(
    log: Path,
    cfg: CellConfig,
    model: RobotModel,
    options: AuditOptions,
    windows: Sequence[Window],
    outs: list[dict[str, Any]],
) -> RecordingResult | None:
    """The result of one log from its windows' audit_window outputs (in window order).

    As audit_recording(jobs > 1): a window whose start digest differs from the previous
    window's end digest is re-read here with a longer margin. None when a window failed, saw
    damage or ran with another model, or the digests still differ: audit in one pass then.
    """
    if any(o.get("error") or o["model_sha256"] != model.sha256 for o in outs):
        return None
    longer = longer_margin_ns(cfg)
    for k in range(1, len(outs)):
        if outs[k]["report"].start_state != outs[k - 1]["report"].end_state:
            outs[k] = audit_window(str(log), cfg, model, options, windows[k], longer)
            if outs[k].get("error") or outs[k]["report"].start_state != outs[k - 1]["report"].end_state:
                return None
    reports: list[WindowReport] = [o["report"] for o in outs]
    if any(r.damage for r in reports):
        return None
    rec = open_log(log, cfg, model)
    rec.hash_files()
    table = _RowStore()
    for o in outs:
        for row in o["rows"]:
            row = dict(row)  # the outputs may be shared (an in-process executor)
            row["cycle"] = len(table)
            table.add(row)
    info = merge_windows(rec, reports)
    info.notes.append(f"engine kernel: {outs[0]['kernel']}")
    return _result(table.rows(), info, cfg, model, recording_name([log]))
