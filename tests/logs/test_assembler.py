"""The assembler's pruning and readiness tests against the code they replaced (0ff892a)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ssmcheck.config import SafetyConfig
from ssmcheck.logs.assembler import (
    EVENTS,
    KEEP_NS,
    REORDER_WINDOW_NS,
    CycleAssembler,
    PendingCloud,
    Sample,
    Series,
    _prune_series,
    event_name,
)

MS = 1_000_000  # [ns]
T0 = 1_700_000_000 * 1_000_000_000
SAFETY = SafetyConfig(stopping_time=0.25)  # max_state_age 20 ms, command 100 ms, cloud period 0.5 s


class ReferenceAssembler(CycleAssembler):
    """CycleAssembler with _is_ready and _prune as written before (every buffer pruned on
    every call, JointStates.max_stamp as the minimum over a list)."""

    def _is_ready(self, s, now_log):
        if now_log - self.pending[s][1] >= REORDER_WINDOW_NS:
            return True
        if self.clouds.max_stamp is None or self.clouds.max_stamp < s:
            return False
        stamps = [g.max_stamp for g in self.states.groups.values()]
        newest_state = None if not stamps or None in stamps else min(stamps)
        if newest_state is None or newest_state < s + self.max_state_age:
            return False
        if self.has_command and (self.commands.max_stamp is None or self.commands.max_stamp < s):
            return False
        return not self.has_scaling or (self.scaling.max_stamp is not None and self.scaling.max_stamp >= s)

    def _prune(self):
        lows = self._lows()
        buffers = [(g, self.max_state_age) for g in self.states.series()]
        for series, age in buffers + [(self.commands, self.max_command_age), (self.scaling, 0)]:
            if series.max_stamp is None:
                continue
            cutoff = series.max_stamp - KEEP_NS
            if lows:
                cutoff = max(cutoff, min(lows) - age - 1) if age else max(cutoff, min(lows) - 1)
            series.prune(cutoff)
        if lows:
            self.clouds.prune(min(lows))


def _value_bits(v):
    if isinstance(v, np.ndarray):
        return (v.dtype.str, v.shape, np.ascontiguousarray(v).tobytes())
    return repr(v)


def _cycle(c):
    return tuple(_value_bits(getattr(c, f.name)) for f in dataclasses.fields(c))


def _buffers(asm):
    """Every buffer's stamps and suspect stretches, the clouds kept, the pending instants."""
    series = [asm.commands, asm.scaling] + [asm.states.groups[k] for k in sorted(asm.states.groups)]
    return (
        [(s.stamps, s.max_stamp, s.suspect) for s in series],
        asm.clouds.keys,
        sorted(asm.pending.items()),
        asm.fingerprint(),
    )


STEP = st.sampled_from([0, 1, -1, 1 * MS, 5 * MS, 10 * MS, 50 * MS, -5 * MS, -30 * MS, 600 * MS, 11_000 * MS])
VALUE = st.one_of(st.floats(-3, 3), st.sampled_from([math.nan, math.inf, 1e308]))


@st.composite
def streams(draw):
    """Clouds, commands, scaling and joint states (whole, or one joint of two) with stamps
    that step, repeat, go back or jump past KEEP_NS; log time from 0 to 1.5 s behind."""
    events = []
    stamp, log = T0, T0
    for _ in range(draw(st.integers(1, 60))):
        stamp += draw(STEP)
        log = max(log, stamp) + draw(st.sampled_from([0, 1 * MS, 200 * MS, 1_500 * MS]))
        kind = draw(st.sampled_from(["state"] * 4 + ["command"] * 3 + ["cloud", "scaling"]))
        joints = draw(st.sampled_from([None, None, (0,), (1,)])) if kind == "state" else None
        values = np.array([draw(VALUE), draw(VALUE)])
        velocity = draw(st.one_of(st.none(), st.just(np.array([draw(VALUE), draw(VALUE)]))))
        events.append((kind, stamp, log, joints, values, velocity))
    return draw(st.booleans()), draw(st.booleans()), events


def _feed(asm, kind, stamp, log, joints, values, velocity):
    if kind == "cloud":
        asm.add_cloud(
            PendingCloud(stamp, 0, log, "base", np.full((2, 3), 0.5), np.zeros(2, dtype=np.int64), n_raw=2)
        )
    elif kind == "command":
        asm.add_command(Sample(stamp, values, velocity), log)
    elif kind == "scaling":
        asm.scaling.add(Sample(stamp, values[:1]))
    else:
        asm.add_state(Sample(stamp, values, velocity, joints), log)


@settings(max_examples=300, deadline=None)
@given(streams())
def test_the_assembler_emits_and_keeps_what_it_did_before(stream):
    """After every message the same cycles (bit for bit) and the same buffers: a prune that
    is skipped is one that would have dropped nothing."""
    has_command, has_scaling, events = stream
    args = (SAFETY, [False, False], has_command, has_scaling, "/js", "/cmd", ["j0", "j1"])
    new, old = CycleAssembler(*args), ReferenceAssembler(*args)
    with np.errstate(all="ignore"):
        for kind, stamp, log, joints, values, velocity in events:
            for asm in (new, old):
                _feed(
                    asm,
                    kind,
                    stamp,
                    log,
                    joints,
                    values.copy(),
                    None if velocity is None else velocity.copy(),
                )
            assert [_cycle(c) for c in new.ready(log)] == [_cycle(c) for c in old.ready(log)]
            assert _buffers(new) == _buffers(old)
        assert [_cycle(c) for c in new.flush()] == [_cycle(c) for c in old.flush()]


def test_the_comparison_sees_a_prune_that_drops_too_much():
    """The comparison above can fail: an assembler that prunes states up to the newest stamp
    keeps different buffers (and interpolates from other samples)."""

    class Greedy(CycleAssembler):
        def _prune(self):
            for g in self.states.groups.values():
                if g.max_stamp is not None:
                    g.prune(g.max_stamp)

    args = (SAFETY, [False, False], False, False, "/js", "/cmd", ["j0", "j1"])
    greedy, old = Greedy(*args), ReferenceAssembler(*args)
    for asm in (greedy, old):
        for k in range(5):
            asm.add_state(Sample(T0 + k * 10 * MS, np.array([0.1 * k, 0.0]), np.zeros(2)), T0 + k * 10 * MS)
            list(asm.ready(T0 + k * 10 * MS))
    assert _buffers(greedy) != _buffers(old)


NEAR_EDGES = st.sampled_from([d + k for d in (-2 * KEEP_NS, -KEEP_NS, 0) for k in range(-3, 4)])


@settings(max_examples=500, deadline=None)
@given(
    st.lists(st.integers(-4, 4), max_size=6),
    st.lists(st.tuples(NEAR_EDGES, NEAR_EDGES), max_size=3),
    st.sampled_from([0, 1, 20 * MS]),
    st.one_of(st.none(), st.integers(-3, 3)),
    st.sampled_from([0, KEEP_NS - 2, KEEP_NS, KEEP_NS + 2]),
)
def test_a_series_is_pruned_as_before(offsets, suspect, age, low_offset, newest_offset):
    """_prune_series against the old cutoff and an unconditional prune, stamps within a few
    ns of every boundary (low - age - 1, newest - KEEP_NS, the suspect stretches' ends)."""
    low = None if low_offset is None else T0 + low_offset
    edge = T0 - age - 1
    new, old = Series(), Series()
    for series in (new, old):
        series.stamps = sorted(edge + o for o in offsets)
        series.samples = [Sample(t, np.zeros(1)) for t in series.stamps]
        series.suspect = sorted((edge + a, edge + b, "why") for a, b in suspect)
        series.max_stamp = max(series.stamps + [edge]) + newest_offset if series.stamps else None
    _prune_series(new, age, low)
    if old.max_stamp is not None:
        cutoff = old.max_stamp - KEEP_NS
        if low is not None:
            cutoff = max(cutoff, low - age - 1) if age else max(cutoff, low - 1)
        old.prune(cutoff)
    assert (new.stamps, new.suspect) == (old.stamps, old.suspect)


def test_the_event_table_is_event_name():
    assert list(EVENTS) == [event_name(flags) for flags in range(8)]
    assert EVENTS[7] == "cloud+command+state" and EVENTS[0] == ""
