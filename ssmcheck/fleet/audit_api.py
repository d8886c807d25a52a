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
from ..audit import AuditOptions, RecordingResult, audit_recording, failed_result, plan_windows
from ..audit.windows import (  # the same windows `verify --jobs` uses
    WindowOutcome,
    audit_window,
    edges_agree,
    longer_margin_ns,
    merge_outcomes,
)
from ..config import CellConfig, load_config
from ..logs import open_recording
from ..logs.recording import Recording
from ..logs.source import resolve_log, sha256_file
from ..logs.windowing import Window
from ..report import verdict as _verdict
from ..report.html import write_report
from ..report.tables import cycles_table, write_cycles
from ..report.verdict import build_verdict, dependency_versions, dumps
from ..robot import RobotModel

__all__ = [
    "SSMCHECK_VERSION",
    "AuditOptions",
    "CellConfig",
    "RecordingResult",
    "RobotModel",
    "Window",
    "WindowOutcome",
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
    "write_cycles",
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
        link_poses=model,  # eye-in-hand clouds, as audit/timeline.py opens them
    )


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
    outs: list[WindowOutcome],
) -> RecordingResult | None:
    """The result of one log from its windows' audit_window outcomes (in window order).

    As audit_recording(jobs > 1): a window whose start digest differs from the previous
    window's end digest is re-read here with a longer margin. None when a window failed, saw
    damage or ran with another model, or the digests still differ: audit in one pass then.
    """
    if not all(o.ran_with(cfg, model) for o in outs):
        return None
    longer = longer_margin_ns(cfg)
    for k in range(1, len(outs)):
        if not edges_agree(outs[k - 1], outs[k]):
            outs[k] = audit_window(str(log), cfg, model, options, windows[k], longer)
            if outs[k].error or not edges_agree(outs[k - 1], outs[k]):
                return None
    rec = open_log(log, cfg, model)
    rec.hash_files()
    return merge_outcomes([log], rec, cfg, model, outs, None)
