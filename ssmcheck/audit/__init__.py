"""The audit: one recording -> typed per-cycle results and a RecordingResult (CONTRACT §1, §4, §5).

Owns the pipeline log -> timeline -> criterion -> result:
  timeline    which instants are checked, with what robot state, command and cloud
  evaluate    the engine work of one cycle (CycleTask -> EngineOutcome; calls the criterion)
  rows        the per-cycle table's rows; binding_geometry (the binding pair in space)
  spill       the per-cycle table's typed blocks on disk (a long log's table is not held)
  auditor     the one-pass cycle auditor (batches, optional engine pool)
  windows     the --jobs driver (one log window by window over a process pool)
  intervals   violation / unverifiable intervals; assumptions: the verdict's assumptions
  summarise   rows -> RecordingResult (exit status); result: the result types
  pipeline    audit_recording, the entry point
Nothing here prints, formats text or exits.

May import: ssmcheck.logs, ssmcheck.robot, ssmcheck.criterion, ssmcheck.config,
ssmcheck.errors, ssmcheck.status (never cli, report, rerun_rec, simulate).
"""

from .auditor import AuditedCycle, AuditOptions, ProgressFn
from .pipeline import audit_recording
from .result import CYCLE_COLUMNS, CycleSink, RecordingResult, UnverifiableInterval, ViolationInterval
from .summarise import failed_result
from .windows import plan_windows, window_pool

__all__ = [
    "CYCLE_COLUMNS",
    "AuditOptions",
    "AuditedCycle",
    "CycleSink",
    "ProgressFn",
    "RecordingResult",
    "UnverifiableInterval",
    "ViolationInterval",
    "audit_recording",
    "failed_result",
    "plan_windows",
    "window_pool",
]
