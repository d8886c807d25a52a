"""The audit's result types: the per-cycle table's columns, intervals, RecordingResult, CycleSink.

Consumed by report/, rerun_rec/ and the CLI (they import this module, nothing else of the
audit). Values only: nothing here reads a log or formats text.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, overload

import numpy as np
import pandas as pd

from ..config import CellConfig
from ..criterion.types import RobotState
from ..logs.types import Cycle, RecordingInfo
from ..status import ExitStatus

if TYPE_CHECKING:
    from .spill import CycleSpill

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


class LazyCycles:
    """The descriptor of RecordingResult.cycles: the table held, or, for a result whose table
    was spilled to disk (audit.spill, issue 17), loaded from the spill on first access and then
    held. Assigning a table replaces it (and the spill is no longer read for `cycles`)."""

    @overload
    def __get__(self, obj: None, owner: type | None = None) -> LazyCycles: ...
    @overload
    def __get__(self, obj: RecordingResult, owner: type | None = None) -> pd.DataFrame: ...
    def __get__(self, obj: RecordingResult | None, owner: type | None = None) -> Any:
        if obj is None:  # no class-level default: `cycles` stays a required field
            raise AttributeError("cycles")
        held = obj.__dict__.get("_cycles")
        if held is None and obj.spill is not None:
            held = obj.__dict__["_cycles"] = obj.spill.frame()
        return held

    def __set__(self, obj: RecordingResult, value: pd.DataFrame | None) -> None:
        obj.__dict__["_cycles"] = value


@dataclass
class RecordingResult:
    """Everything known about one audited recording.

    cycles: the per-cycle table. For a long log it is spilled (spill: typed blocks on disk,
    cycles=None given): `cycles` loads it whole on first access; cycle_columns, cycle_blocks,
    cycle_row, n_cycles and the counts read the spill without holding the table. Pickling
    ships the table itself, never the spill (a temporary file of this process).
    """

    name: str
    info: RecordingInfo
    config: CellConfig
    model_sha256: str
    model_summary: dict[str, Any]
    cycles: LazyCycles = LazyCycles()
    violations: list[ViolationInterval] = field(default_factory=list)
    unverifiable: list[UnverifiableInterval] = field(default_factory=list)
    assumptions: list[str] = field(default_factory=list)
    exit_status: int = ExitStatus.COMPLIANT
    error: str | None = None
    #: the scene at each violation interval's peak, when a PeakSink ran (report evidence)
    peaks: list[PeakSnapshot] = field(default_factory=list)
    #: the table's typed blocks on disk (None: the table is held in `cycles`)
    spill: CycleSpill | None = field(default=None, repr=False, compare=False)

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        if self.spill is not None:
            state["_cycles"], state["spill"] = self.cycles, None
        return state

    def _from_spill(self) -> CycleSpill | None:
        """The spill to read, while the table is not held (None: read `cycles`)."""
        return self.spill if self.__dict__.get("_cycles") is None else None

    @property
    def n_cycles(self) -> int:
        """Rows of the table (without loading a spilled one)."""
        spill = self._from_spill()
        return spill.n_rows if spill is not None else len(self.cycles)

    def cycle_columns(self, columns: Sequence[str]) -> pd.DataFrame:
        """Only these columns of the table (those it has), in that order, read from the spill
        without holding the table; the same values and dtypes as cycles[columns]."""
        spill = self._from_spill()
        if spill is not None:
            return spill.frame([c for c in columns if c in spill.columns or c == "t"])
        df = self.cycles
        return df[[c for c in columns if c in df.columns]]

    def cycle_blocks(self) -> Iterator[pd.DataFrame]:
        """The table in consecutive blocks (the spill's; a held table is one block)."""
        spill = self._from_spill()
        if spill is not None:
            yield from spill.blocks()
        elif self.cycles is not None:
            yield self.cycles

    def cycle_row(self, position: int) -> pd.Series:
        """The row at this position (0-based), every column."""
        spill = self._from_spill()
        return spill.row(position) if spill is not None else self.cycles.iloc[position]

    def cycle_column_names(self) -> list[str]:
        """The table's columns (none for a result without a table)."""
        spill = self._from_spill()
        if spill is not None:
            return list(spill.columns)
        return list(self.cycles.columns) if self.cycles is not None else []

    def event_counts(self) -> dict[str, int]:
        """Cycles per stream: how many have a cloud, command or joint-state message at their stamp."""
        df = self.cycle_columns(["event"])
        if not len(df) or "event" not in df:
            return dict.fromkeys(EVENTS, 0)
        # each distinct `event` split once (a long log has a handful of them, not one per row)
        per_value = df["event"].astype(str).value_counts(sort=False)
        parts = {value: value.split("+") for value in per_value.index}
        return {e: int(sum(n for v, n in per_value.items() if e in parts[v])) for e in EVENTS}

    def counts(self) -> dict[str, int]:
        """cycles, ok, violations, unverifiable, no_human (ok cycles with an empty cloud)."""
        df = self.cycle_columns(["status", "n_points"])
        status = df["status"] if len(df) else pd.Series([], dtype=object)
        return {
            "cycles": int(len(df)),
            "ok": int((status == "ok").sum()),
            "violations": int((status == "violation").sum()),
            "unverifiable": int((status == "unverifiable").sum()),
            "no_human": int(((status == "ok") & (df["n_points"] == 0)).sum()) if len(df) else 0,
        }

    def worst_row(self) -> dict[str, Any] | None:
        """worst_cycle(cycles), reading two columns and one row (not the whole table)."""
        if not self.n_cycles:
            return None
        df = self.cycle_columns(["status", "utilisation"])
        position = _worst_position(df)
        return None if position is None else self.cycle_row(position).to_dict()


class CycleSink(Protocol):
    """Receives every audited cycle in order (e.g. the Rerun recording writer)."""

    def add(self, cycle: Cycle, row: dict[str, Any], state: RobotState | None) -> None: ...

    def close(self, result: RecordingResult) -> None: ...


def worst_cycle(df: pd.DataFrame) -> dict[str, Any] | None:
    """The checked cycle with the largest utilisation (None when no cycle was checked)."""
    position = _worst_position(df)
    return None if position is None else df.iloc[position].to_dict()


def _worst_position(df: pd.DataFrame) -> int | None:
    """The position of the first checked row of largest utilisation (None: none checked)."""
    checked = np.flatnonzero((df["status"] != "unverifiable").to_numpy(bool))
    if not checked.size:
        return None
    util = df["utilisation"].to_numpy(dtype=float)[checked]
    return int(checked[np.nanargmax(np.where(np.isnan(util), -np.inf, util))])
