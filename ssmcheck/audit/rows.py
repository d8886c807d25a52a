"""The per-cycle table: one row (CYCLE_COLUMNS) per cycle from its input and engine outcome.

A row is a plain mapping column -> value (the table's row, as the CycleSinks receive it); a
RowStore types them block by block and spills the blocks to disk (audit.spill), a short table
is typed into the cycles DataFrame by cycles_frame.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import pandas as pd

from ..criterion.engine import delta_from_utilisation
from ..criterion.types import CycleEvaluation, RobotState
from ..errors import OutputError
from ..logs.types import Cycle
from .evaluate import EngineOutcome, ToolMetric, is_violation
from .result import CYCLE_COLUMNS
from .spill import FRAME_BOOL_COLUMNS, FRAME_INT_COLUMNS, FRAME_TEXT_COLUMNS, CycleSpill, type_frame
from .timeline import CycleInput

#: r is only defined for cycles with the tool within this distance of the human [m].
R_MAX_DISTANCE = 0.4
#: Columns kept beside CYCLE_COLUMNS in the table (not written to the cycles file).
EXTRA_COLUMNS = ("binding_velocity", "binding_point")
#: The stored table's columns, in order.
TABLE_COLUMNS = (*CYCLE_COLUMNS, *EXTRA_COLUMNS)
#: Row entries for the sinks only (3-vectors [m]), dropped before the row is stored.
SINK_ONLY = ("binding_link_xyz", "binding_point_xyz")

Row = dict[str, Any]


@dataclass(frozen=True)
class RowLabels:
    """What turns engine indices into the table's words: segment labels, region names; and T_s [s]."""

    segment_labels: Sequence[str]
    region_names: Sequence[str]
    stopping_time: float


class BindingGeometry(NamedTuple):
    """The binding pair in space: link point and human point (3,) [m], their distance [m], and
    the PFL part of the allowed speed [m/s] (allowed - d/T_s away from close range)."""

    link_xyz: np.ndarray
    point_xyz: np.ndarray
    distance: float
    pfl_speed: float


def binding_geometry(
    state: RobotState, points: np.ndarray, ref: CycleEvaluation, stopping_time: float
) -> BindingGeometry:
    """The binding pair's distance, d/T_s and PFL speed, recomputed from the evaluation's pair.

    One place for this recomputation, so that it can be swapped for the criterion's own terms.
    """
    link, point = binding_points(state, points, ref)
    distance = float(np.linalg.norm(point - link))
    pfl = ref.allowed_speed if ref.close_range else ref.allowed_speed - distance / stopping_time
    return BindingGeometry(link, point, distance, pfl)


#: Every column NaN: the start of each row (copied, in CYCLE_COLUMNS order).
_NAN_ROW: Row = {col: math.nan for col in CYCLE_COLUMNS}


def binding_points(
    state: RobotState, points: np.ndarray, ref: CycleEvaluation
) -> tuple[np.ndarray, np.ndarray]:
    """The binding pair's link point r_a + s* L and human point (3,) [m] (the sinks' 3-vectors)."""
    r_a, L = state.r_a[ref.segment], state.r_b[ref.segment] - state.r_a[ref.segment]
    point = np.array(points[ref.point], dtype=float)  # a copy: a view would pin the cloud
    return r_a + ref.s_star * L, point


def empty_row(name: str, c: Cycle, first_ns: int) -> Row:
    """A row with every column, NaN / empty where not (yet) known."""
    row: Row = _NAN_ROW.copy()
    row.update(
        log=name,
        cycle=c.index,
        stamp_ns=int(c.stamp_ns),
        t=(c.stamp_ns - first_ns) / 1e9,
        status="",
        segment="",
        body_region="",
        reason="",
        checked_velocity="",
        n_points=int(len(c.points)),
        n_dropped=int(c.n_dropped),
        close_range=False,
        event=c.event,
        cloud_stamp_ns=int(c.stamp_ns if c.cloud_stamp_ns is None else c.cloud_stamp_ns),
        cloud_age=0.0 if c.cloud_age is None else float(c.cloud_age),
        binding_velocity="",
        binding_point=-1,
        binding_link_xyz=None,
        binding_point_xyz=None,
    )
    return row


def fill_row(row: Row, inp: CycleInput, outcome: EngineOutcome, labels: RowLabels) -> None:
    """Write the evaluation of a checked cycle into its row (status, terms, binding pair)."""
    ev, ev_meas = outcome.checked, outcome.measured
    assert ev is not None and inp.humans is not None and inp.state is not None
    u = ev.utilisation
    u_meas = ev_meas.utilisation if ev_meas else math.nan
    violation = is_violation(u) or (ev_meas is not None and is_violation(u_meas))
    binding_meas = ev_meas is not None and u_meas > u
    ref = ev_meas if (binding_meas and ev_meas is not None) else ev
    region = inp.humans.region
    row.update(
        status="violation" if violation else "ok",
        delta=ev.delta,
        utilisation=u,
        margin=ref.margin,
        min_distance=ev.min_distance,
        segment=labels.segment_labels[ref.segment] if ref.segment >= 0 else "",
        body_region=labels.region_names[int(region[ref.point])] if ref.point >= 0 else "",
        delta_ssm=ev.delta_ssm,
        delta_pfl=ev.delta_pfl,
        utilisation_ssm=ev.utilisation_ssm,
        utilisation_pfl=ev.utilisation_pfl,
        utilisation_measured=u_meas,
        delta_measured=ev_meas.delta if ev_meas else math.nan,
        # the binding pair's evidence (segment, region, margin, speeds) is that of the
        # velocity that binds: the measured one when it comes closer to the bound
        approach_speed=ref.approach_speed,
        allowed_speed=ref.allowed_speed,
        s_star=ref.s_star,
        close_range=ref.close_range,
        checked_velocity=inp.source,
        binding_velocity=("measured" if binding_meas else inp.source),
        binding_point=ref.point,
    )
    _fill_scaling(row, inp.cycle, u)
    if ref.segment >= 0:
        b = ref.binding
        if b is None:  # no pair the criterion could describe (a point beyond 1e6 m binds)
            geo = binding_geometry(inp.state, inp.humans.points, ref, labels.stopping_time)
            row["binding_link_xyz"], row["binding_point_xyz"] = geo.link_xyz, geo.point_xyz
            row["binding_distance"], row["pfl_speed"] = geo.distance, geo.pfl_speed
        else:  # the terms as the criterion computed them (CONTRACT §4, §5)
            row["binding_link_xyz"], row["binding_point_xyz"] = binding_points(
                inp.state, inp.humans.points, ref
            )
            row.update(
                binding_distance=b.distance,
                d_eff=b.d_eff,
                S_h=b.S_h,
                S_r=b.S_r,
                S_s=b.S_s,
                radius=b.radius,
                v_pfl=b.pfl_term,
                pfl_speed=b.pfl_term,
            )


def _fill_scaling(row: Row, c: Cycle, u: float) -> None:
    """The scaling the controller applied and the nominal delta it implies (CONTRACT §5)."""
    if c.delta_applied is not None and math.isfinite(c.delta_applied):
        row["delta_applied"] = c.delta_applied
        if c.delta_applied > 0:
            row["delta_nominal"] = delta_from_utilisation(u / c.delta_applied) if u > 0 else 1.0


def fill_tool(row: Row, tool: ToolMetric | None) -> None:
    """d_tool [m], n . v_tool [m/s] and r = n . v_tool / d_tool [1/s] where defined (CONTRACT §4)."""
    if tool is None:
        return
    row["tool_distance"] = tool.distance
    if not tool.distance > 0:
        return
    row["tool_speed"] = tool.speed
    if tool.speed > 0 and tool.distance <= R_MAX_DISTANCE:
        row["r"] = tool.speed / tool.distance


def drop_sink_only(row: Row) -> Row:
    """The row without the entries only the sinks use (the stored table has no 3-vectors)."""
    for key in SINK_ONLY:
        row.pop(key, None)
    return row


class RowStore:
    """Result rows, at most one block of them in memory (issue 17: memory independent of length).

    Every block_rows rows are typed once (type_frame, the cycles DataFrame's typing) and
    appended to a CycleSpill on disk; only the pending block is held. A table of one block or
    less is never spilled (finish() types it in memory, as before).
    """

    ROW_BLOCK = 4096

    def __init__(self, block_rows: int | None = None) -> None:
        self.block_rows = int(block_rows or self.ROW_BLOCK)
        self.pending: list[Row] = []
        #: the pending rows' numbers when some were added with their own (else empty)
        self.cycles: list[int] = []
        #: typed rows before the pending ones (a window's columns, add_columns), or None
        self.typed: dict[str, np.ndarray] | None = None
        self.spill: CycleSpill | None = None
        self.n = 0
        #: the first row's stamp [ns] (t counts from it when the reader knows no first stamp)
        self.first_stamp_ns: int | None = None

    def __len__(self) -> int:
        return self.n

    def add(self, row: Row, cycle: int | None = None) -> None:
        """Store one row; cycle: its number in this table when it differs from row["cycle"]
        (a window's row in the merged table), kept beside the row so that the row itself is
        neither copied nor changed (the fleet's executor may hand it to several merges)."""
        if self.first_stamp_ns is None:
            self.first_stamp_ns = int(row["stamp_ns"])
        self.pending.append(drop_sink_only(row))
        if cycle is not None or self.cycles:
            if not self.cycles:
                self.cycles = [int(r["cycle"]) for r in self.pending[:-1]]
            self.cycles.append(int(row["cycle"]) if cycle is None else cycle)
        self.n += 1
        if self._n_typed() + len(self.pending) >= self.block_rows:
            self._spill_pending()

    def add_columns(self, columns: dict[str, np.ndarray]) -> None:
        """Store rows typed by spill_columns (a window's, more than one block: a short table
        keeps cycles_frame's own typing of its rows), renumbered from this table's length;
        whole blocks go to the spill at the same row boundaries as row by row."""
        n = len(columns["stamp_ns"])
        if n <= self.block_rows:
            raise ValueError(f"add_columns takes more than one block of rows, not {n}")
        if self.first_stamp_ns is None:
            self.first_stamp_ns = int(columns["stamp_ns"][0])
        numbered = {**columns, "cycle": np.arange(self.n, self.n + n, dtype=np.int64)}
        typed = self._typed_pending()
        self.typed = numbered if typed is None else _joined(typed, numbered)
        self.n += n
        start, total = 0, self._n_typed()
        while total - start >= self.block_rows:
            block = {c: v[start : start + self.block_rows] for c, v in self.typed.items()}
            self._append(pd.DataFrame(block, columns=TABLE_COLUMNS))
            start += self.block_rows
        self.typed = {c: v[start:].copy() for c, v in self.typed.items()} if start < total else None

    def _n_typed(self) -> int:
        return 0 if self.typed is None else len(self.typed["stamp_ns"])

    def _typed_pending(self) -> dict[str, np.ndarray] | None:
        """The typed rows and the pending ones after them, as columns (None: no rows)."""
        rows = spill_columns(self.pending, self.cycles or None) if self.pending else None
        self.pending, self.cycles = [], []
        if rows is None or self.typed is None:
            return rows if self.typed is None else self.typed
        return _joined(self.typed, rows)

    def _spill_pending(self) -> None:
        block = self._typed_pending()
        self.typed = None
        if block is not None:
            self._append(pd.DataFrame(block, columns=TABLE_COLUMNS))

    def _append(self, block: pd.DataFrame) -> None:
        try:
            if self.spill is None:
                self.spill = CycleSpill()
            self.spill.append(block)
        except OSError as exc:  # no room or no right in the temporary folder: say so, exit 2
            raise spill_error(exc) from None

    def finish(self, first_ns: int) -> CycleSpill | pd.DataFrame:
        """No more rows: the spill (closed; t counts from first_ns [ns]) or, when nothing was
        spilled, the typed table itself (cycles_frame)."""
        if self.spill is None:
            rows = self.pending
            if self.cycles:  # a short merged table: its rows renumbered, as copies
                rows = [{**row, "cycle": cycle} for row, cycle in zip(rows, self.cycles)]
            table = cycles_frame(rows, first_ns)
            self.pending, self.cycles = [], []
            return table
        if self.pending or self.typed is not None:
            self._spill_pending()
        try:
            self.spill.close(first_ns)
        except OSError as exc:
            raise spill_error(exc) from None
        return self.spill


def _joined(first: dict[str, np.ndarray], then: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {c: np.concatenate([first[c], then[c]]) for c in TABLE_COLUMNS}


def spill_error(exc: OSError) -> OutputError:
    """The one line for a cycles table that could not be spilled to the temporary folder."""
    folder = exc.filename or tempfile.gettempdir()
    return OutputError(
        f"cannot write the cycles table's temporary file: {exc.strerror or exc} (set TMPDIR to a "
        "folder with room)",
        file=str(folder),
    )


def spill_block(rows: Sequence[Row], cycles: Sequence[int] | None = None) -> pd.DataFrame:
    """A block of rows typed for the spill (spill_columns) as a DataFrame."""
    return pd.DataFrame(spill_columns(rows, cycles), columns=TABLE_COLUMNS)


def spill_columns(rows: Sequence[Row], cycles: Sequence[int] | None = None) -> dict[str, np.ndarray]:
    """Rows typed for the spill, column by column (cycles: the rows' numbers, else their
    "cycle"): the columns of type_frame(rows_frame(rows)) holding what CycleSpill stores of
    them. Integer and boolean columns as type_frame makes them, text as Python objects; a
    number column as float64, None as NaN, which the spill stores as null like the None of an
    untyped column (a table that is never spilled keeps cycles_frame's own typing). Typing is
    value by value, so the columns of consecutive rows are the concatenation of theirs."""
    data: dict[str, np.ndarray] = {}
    for column in TABLE_COLUMNS:
        if column == "cycle" and cycles is not None:
            data[column] = np.asarray(cycles, dtype=np.int64)
            continue
        values = [row.get(column) for row in rows]
        if column in FRAME_INT_COLUMNS:
            data[column] = np.array(values, dtype=np.int64)
        elif column in FRAME_BOOL_COLUMNS:
            data[column] = pd.Series(values, dtype=object).astype(bool).to_numpy()
        elif column in FRAME_TEXT_COLUMNS:
            data[column] = np.array(values, dtype=object)
        else:
            data[column] = np.array(values, dtype=np.float64)
    return data


def rows_frame(rows: Sequence[Row]) -> pd.DataFrame:
    """Rows as an (untyped) DataFrame with CYCLE_COLUMNS then EXTRA_COLUMNS."""
    columns = list(TABLE_COLUMNS)
    return pd.DataFrame([dict(zip(columns, map(r.get, columns))) for r in rows], columns=columns)


def cycles_frame(rows: Sequence[Row] | pd.DataFrame, first_ns: int) -> pd.DataFrame:
    """The per-cycle DataFrame: CYCLE_COLUMNS first, typed, t recomputed from first_ns."""
    df = rows.copy() if isinstance(rows, pd.DataFrame) else rows_frame(rows)
    if len(df):
        df["t"] = (df["stamp_ns"].astype("int64") - int(first_ns)) / 1e9
    return type_frame(df)
