"""The layout a recording opens on: 3D cell view, the time series, the event log."""

from __future__ import annotations

import rerun.blueprint as rrb


def default_blueprint() -> rrb.Blueprint:
    """3D view (robot, segments, human cloud, binding pair) left; plots and events right."""
    cell = rrb.Spatial3DView(name="cell", origin="/", contents=["+ /**", "- /metrics/**", "- /events/**"])
    plots = rrb.Vertical(
        rrb.TimeSeriesView(name="δ (combined, SSM, PFL)", origin="/metrics/delta"),
        rrb.TimeSeriesView(name="utilisation (limit 1)", origin="/metrics/utilisation"),
        rrb.Tabs(
            rrb.TimeSeriesView(name="margin [m/s]", origin="/metrics/speed"),
            rrb.TimeSeriesView(name="min distance [m]", origin="/metrics/distance"),
        ),
        rrb.TextLogView(name="events", origin="/events"),
        row_shares=[2, 2, 2, 2],
    )
    return rrb.Blueprint(
        rrb.Horizontal(cell, plots, column_shares=[3, 2]),
        rrb.TimePanel(timeline="stamp"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
        collapse_panels=False,
    )
