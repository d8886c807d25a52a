"""Read a .rrd back with rerun.chunk.RrdReader: rows per entity, as plain Python data."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from rerun.chunk import RrdReader

TIMELINES = ("stamp", "cycle")


@dataclass
class Entity:
    """All rows of one entity: static component values, and temporal rows in time order."""

    static: dict[str, Any] = field(default_factory=dict)
    rows: list[dict[str, Any]] = field(default_factory=list)

    def column(self, name: str) -> list[Any]:
        return [r[name] for r in self.rows if r.get(name) is not None]

    def rows_with(self, component: str) -> list[dict[str, Any]]:
        return [r for r in self.rows if r.get(component) is not None]


def read_rrd(path: Path) -> dict[str, Entity]:
    """entity path -> Entity, from the first recording store of the file."""
    out: dict[str, Entity] = defaultdict(Entity)
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        data = batch.to_pydict()
        names = [n for n in batch.schema.names if n != "rerun.controls.RowId"]
        ent = out[chunk.entity_path]
        if chunk.is_static:
            for n in names:
                ent.static[n] = data[n][-1]
            continue
        for i in range(chunk.num_rows):
            ent.rows.append({n: data[n][i] for n in names})
    for ent in out.values():
        ent.rows.sort(key=lambda r: (r.get("cycle") is None, r.get("cycle") or 0))
    return dict(out)


def stamps_ns(values: list[Any]) -> np.ndarray:
    """pandas/py datetimes from arrow timestamp[ns] -> int64 ns."""
    return np.array(
        [np.datetime64(v, "ns").astype(np.int64) if not hasattr(v, "value") else v.value for v in values],
        dtype=np.int64,
    )
