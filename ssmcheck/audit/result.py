"""The audit's result types: the per-cycle table's columns, intervals, RecordingResult, CycleSink.

Consumed by report/, rerun_rec/ and the CLI (they import this module, nothing else of the
audit). Values only: nothing here reads a log or formats text.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import pandas as pd

from ..config import CellConfig
from ..criterion.types import RobotState
from ..logs.types import Cycle, RecordingInfo
from ..status import ExitStatus

#: Columns of the per-cycle table, in order (CONTRACT §5 plus evidence columns).
CYCLE_COLUMNS = (
    "log",
    "cycle",
    "t",
    "stamp_ns",
    "status",
    "delta",
    "utilisation",
    "margin",
    "min_distance",
    "segment",
    "body_region",
    "delta_ssm",
    "delta_pfl",
    "utilisation_ssm",
    "utilisation_pfl",
    "utilisation_measured",
    "delta_measured",
    "delta_applied",
    "delta_nominal",
    "r",
    "tool_speed",
    "tool_distance",
    "n_points",
    "n_dropped",
    "approach_speed",
    "allowed_speed",
    "binding_distance",
    "d_eff",
    "S_h",
    "S_r",
    "S_s",
    "radius",
    "v_pfl",
    "pfl_speed",
    "s_star",
    "close_range",
    "checked_velocity",
    "reason",
    "event",
    "cloud_stamp_ns",
    "cloud_age",
)

#: The streams a cycle can be an instant of (the `event` column joins them with "+").
EVENTS = ("cloud", "command", "state")


@dataclass(frozen=True)
class ViolationInterval:
    """Consecutive violating cycles: times [s since first message], stamps [ns], peak, binding."""

    start_t: float
    end_t: float
    start_ns: int
    end_ns: int
    n_cycles: int
    peak_utilisation: float
    peak_t: float
    segment: str
    body_region: str

    @property
    def duration(self) -> float:
        return self.end_t - self.start_t


@dataclass(frozen=True)
class UnverifiableInterval:
    """A stretch that could not be checked: times [s], stamps [ns], reason, cycles in it."""

    start_t: float
    end_t: float
    start_ns: int
    end_ns: int
    n_cycles: int
    reason: str


@dataclass(frozen=True)
class PeakSnapshot:
    """The scene at the peak cycle of one violation interval (kept by report.peaks.PeakSink).

    stamp_ns: the peak cycle's stamp. r_a, r_b: (S, 3) segment ends [m] in the base frame;
    segments: their labels. points: (P, 3) the cloud [m] (subsampled, binding point kept),
    region: (P,) region names' indices. link_xyz / point_xyz: the binding pair [m] (None when
    no pair binds). q [rad or m], qd [rad/s or m/s] (the checked velocity), its source.
    """

    stamp_ns: int
    utilisation: float
    r_a: np.ndarray
    r_b: np.ndarray
    segments: tuple[str, ...]
    points: np.ndarray
    region: np.ndarray
    link_xyz: np.ndarray | None
    point_xyz: np.ndarray | None
    joint_names: tuple[str, ...]
    q: np.ndarray | None
    qd: np.ndarray | None
    velocity_source: str


@dataclass
class RecordingResult:
    """Everything known about one audited recording."""

    name: str
    info: RecordingInfo
    config: CellConfig
    model_sha256: str
    model_summary: dict[str, Any]
    cycles: pd.DataFrame
    violations: list[ViolationInterval] = field(default_factory=list)
    unverifiable: list[UnverifiableInterval] = field(default_factory=list)
    assumptions: list[str] = field(default_factory=list)
    exit_status: int = ExitStatus.COMPLIANT
    error: str | None = None
    #: the scene at each violation interval's peak, when a PeakSink ran (report evidence)
    peaks: list[PeakSnapshot] = field(default_factory=list)

    def event_counts(self) -> dict[str, int]:
        """Cycles per stream: how many have a cloud, command or joint-state message at their stamp."""
        df = self.cycles
        if not len(df) or "event" not in df:
            return dict.fromkeys(EVENTS, 0)
        parts = df["event"].astype(str).str.split("+")
        return {e: int(parts.map(lambda p, e=e: e in p).sum()) for e in EVENTS}

    def counts(self) -> dict[str, int]:
        """cycles, ok, violations, unverifiable, no_human (ok cycles with an empty cloud)."""
        df = self.cycles
        status = df["status"] if len(df) else pd.Series([], dtype=object)
        return {
            "cycles": int(len(df)),
            "ok": int((status == "ok").sum()),
            "violations": int((status == "violation").sum()),
            "unverifiable": int((status == "unverifiable").sum()),
            "no_human": int(((status == "ok") & (df["n_points"] == 0)).sum()) if len(df) else 0,
        }


class CycleSink(Protocol):
    """Receives every audited cycle in order (e.g. the Rerun recording writer)."""

    def add(self, cycle: Cycle, row: dict[str, Any], state: RobotState | None) -> None: ...

    def close(self, result: RecordingResult) -> None: ...


def worst_cycle(df: pd.DataFrame) -> dict[str, Any] | None:
    """The checked cycle with the largest utilisation (None when no cycle was checked)."""
    checked = df[df["status"] != "unverifiable"]
    if checked.empty:
        return None
    util = checked["utilisation"].to_numpy(dtype=float)
    i = int(np.nanargmax(np.where(np.isnan(util), -np.inf, util)))
    return checked.iloc[i].to_dict()
