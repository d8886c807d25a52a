"""The time series of a recording: one Scalars entity per quantity, sent as columns at the end."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import rerun as rr

#: Utilisation plotted in place of inf (allowed speed 0 with motion): the plot stays readable;
#: the binding label and the event log say "inf".
UTILISATION_PLOT_CAP = 10.0

#: entity path -> (row key, legend name, RGB); grouped by unit for the blueprint's plots.
SERIES: dict[str, tuple[str, str, tuple[int, int, int]]] = {
    "metrics/delta/combined": ("delta", "δ combined", (31, 119, 180)),
    "metrics/delta/ssm": ("delta_ssm", "δ SSM", (44, 160, 44)),
    "metrics/delta/pfl": ("delta_pfl", "δ PFL", (255, 127, 14)),
    "metrics/utilisation/combined": ("utilisation", "utilisation", (214, 39, 40)),
    "metrics/speed/margin": ("margin", "margin [m/s]", (148, 103, 189)),
    "metrics/distance/min_distance": ("min_distance", "min distance [m]", (23, 190, 207)),
}
LIMIT_ENTITY = "metrics/utilisation/limit"


def _finite_or_nan(value: Any, cap: float | None = None) -> float:
    """A plottable float: None/empty/non-numeric -> nan; +inf -> cap (or nan without one)."""
    if value is None or value == "":
        return math.nan
    try:
        v = float(value)
    except (TypeError, ValueError):
        return math.nan
    if math.isinf(v):
        return cap if (cap is not None and v > 0) else math.nan
    return v


class SeriesBuffer:
    """Collects one value per cycle and series; `flush` sends them with their stamps."""

    def __init__(self, rec: rr.RecordingStream) -> None:
        self.rec = rec
        self._stamps: list[int] = []
        self._cycles: list[int] = []
        self._values: dict[str, list[float]] = {e: [] for e in SERIES}
        for entity, (_, name, color) in SERIES.items():
            rec.log(entity, rr.SeriesLines(names=name, colors=[color]), static=True)
        rec.log(LIMIT_ENTITY, rr.SeriesLines(names="limit 1", colors=[(120, 120, 120)]), static=True)

    def add(self, cycle_index: int, stamp_ns: int, row: Mapping[str, Any]) -> None:
        self._stamps.append(int(stamp_ns))
        self._cycles.append(int(cycle_index))
        for entity, (key, _, _) in SERIES.items():
            cap = UTILISATION_PLOT_CAP if key == "utilisation" else None
            self._values[entity].append(_finite_or_nan(row.get(key), cap))

    def __len__(self) -> int:
        return len(self._stamps)

    def flush(self) -> None:
        if not self._stamps:
            return
        indexes = [
            rr.TimeColumn("stamp", timestamp=np.array(self._stamps, dtype="datetime64[ns]")),
            rr.TimeColumn("cycle", sequence=np.array(self._cycles, dtype=np.int64)),
        ]
        for entity, values in self._values.items():
            rr.send_columns(
                entity,
                indexes=indexes,
                columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)),
                recording=self.rec,
            )
        rr.send_columns(
            LIMIT_ENTITY,
            indexes=indexes,
            columns=rr.Scalars.columns(scalars=np.ones(len(self._stamps))),
            recording=self.rec,
        )
        self._stamps, self._cycles = [], []
        self._values = {e: [] for e in SERIES}
