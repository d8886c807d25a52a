"""The layout a recording opens on: 3D cell view, the time series, the event log."""

from __future__ import annotations

import rerun.blueprint as rrb
from rerun.blueprint.components import AbsoluteTimeRange

#: How long after the first violation interval the opening time selection runs [ns].
FOCUS_AFTER_NS = 1_000_000_000


def time_panel(focus: tuple[int, int] | None = None) -> rrb.TimePanel:
    """The time panel on the `stamp` timeline; with focus = (peak_ns, end_ns) of the first
    violation, a time selection from its peak to 1 s after it, played in a loop.

    The rerun 0.41 blueprint has no field for the time cursor (and a local file takes no
    `#when=` fragment): plain `rerun REC.rrd` starts playing at the recording's start, enters
    the selection and then repeats it; `ssmcheck open` puts the cursor at the peak (opening.py).
    """
    if focus is None:
        return rrb.TimePanel(timeline="stamp")
    peak_ns, end_ns = int(focus[0]), int(focus[1])
    return rrb.TimePanel(
        timeline="stamp",
        time_selection=AbsoluteTimeRange(min=peak_ns, max=max(end_ns, peak_ns) + FOCUS_AFTER_NS),
        loop_mode="selection",
        play_state="playing",
        playback_speed=1.0,
    )


def default_blueprint(focus: tuple[int, int] | None = None) -> rrb.Blueprint:
    """3D view (robot, segments, human cloud, binding pair) left; plots and events right.

    focus: (peak_ns, end_ns) of the first violation interval, where the recording opens.
    """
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
        time_panel(focus),
        rrb.SelectionPanel(state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
        collapse_panels=False,
    )
