"""Windows of log time: one recording read as consecutive windows whose merge is one pass.

Window: [lo, hi) log time [ns]. window_margin_ns: how much is read before a window so that the
reader's state at lo is that of a single pass. WindowReport: what one window's pass found, with
digests of the reader's state at both edges; merge_windows: consecutive reports -> the
RecordingInfo of one pass. window_messages: an indexed file's messages from about a log time.
"""

from __future__ import annotations

import io
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from mcap.records import ChunkIndex

from ..config import CellConfig
from .assembler import REORDER_WINDOW_NS, edge_gaps
from .plausibility import LimitExcess, merge_excesses
from .source import ChunkHook, Damage, McapFile, RawMessage, _chunk_may_hold
from .types import Interval, RecordingInfo

if TYPE_CHECKING:
    from .recording import Recording

#: Extra log time [ns] read before a window, beyond the assembler's own horizons (see window_margin_ns).
WINDOW_SLACK_NS = 1_000_000_000

#: A window of log time [lo, hi) [ns]; None: the start / the end of the recording.
Window = tuple[int | None, int | None]


def window_margin_ns(cfg: CellConfig) -> int:
    """Log time [ns] read before a window: reorder wait, state / command ages, cloud period, slack."""
    s = cfg.safety
    ages = s.max_state_age + s.max_command_age + s.max_cloud_period
    return REORDER_WINDOW_NS + int(round(ages * 1e9)) + WINDOW_SLACK_NS


@dataclass
class WindowReport:
    """What one window's pass found (see open_recording(window=...)); merge with merge_windows.

    start_state / end_state: digests of the reader's state (assembler, cloud base frame) just
    before the first message at or after lo / hi (or at the end of the stream): equal digests
    of consecutive windows prove the later window's cycles are those of a single pass.
    Counts, stamps [ns], topic statistics and has_measured_velocity cover only the messages
    in the window; gaps, out_of_order and dropped only the cycles emitted in it; the notes
    lists are everything the pass noted (duplicates removed by the merge).
    """

    start_state: str | None = None
    end_state: str | None = None
    n_cycles: int = 0
    first_cloud: int | None = None
    last_emitted: int | None = None
    first_ns: int | None = None
    last_ns: int | None = None
    has_measured_velocity: bool = False
    topics: dict[str, dict[str, Any]] = field(default_factory=dict)
    gaps: list[Interval] = field(default_factory=list)
    out_of_order: int = 0
    dropped: int = 0
    notes: list[list[str]] = field(default_factory=list)
    limit_excesses: dict[str, LimitExcess] = field(default_factory=dict)
    crc_missing: bool = False
    damage: list[str] = field(default_factory=list)


def merge_windows(rec: Recording, reports: Sequence[WindowReport]) -> RecordingInfo:
    """Fill rec.info from consecutive windows' reports (in window order), as one pass would.

    Only valid when each report's start_state equals the previous report's end_state (the
    caller checks) and none found damage. Returns rec.info.
    """
    info, cfg = rec.info, rec.cfg
    for r in reports:
        for name, value in (("first_ns", r.first_ns), ("last_ns", r.last_ns)):
            old = getattr(info, name)
            if value is not None:
                pick = min if name == "first_ns" else max
                setattr(info, name, value if old is None else pick(old, value))
        info.has_measured_velocity |= r.has_measured_velocity
        _merge_topics(info.topics, r.topics)
    for st in info.topics.values():
        span = (st["last_ns"] - st["first_ns"]) / 1e9
        st["rate_hz"] = (st["count"] - 1) / span if span > 0 else None
    first_cloud = next((r.first_cloud for r in reports if r.first_cloud is not None), None)
    period = int(round(cfg.safety.max_cloud_period * 1e9))
    gaps = [g for r in reports for g in r.gaps]
    gaps += edge_gaps(info.first_ns, info.last_ns, first_cloud, reports[-1].last_emitted, period)
    info.gaps = sorted(gaps, key=lambda g: (g.start_ns, g.end_ns))
    info.before_first_cloud_ns = time_before(info.first_ns, first_cloud)
    notes = [n for i in range(len(reports[0].notes)) for r in reports for n in r.notes[i]]
    dropped, out_of_order = sum(r.dropped for r in reports), sum(r.out_of_order for r in reports)
    if dropped:
        notes.append(f"{dropped} cloud points dropped (non-finite or ignored labels)")
    if out_of_order:
        notes.append(f"{out_of_order} clouds arrived with stamps out of order")
    if any(r.crc_missing for r in reports):
        notes.append("some chunks carry no CRC: corruption there cannot be detected")
    info.notes = list(dict.fromkeys(notes))
    info.limit_excesses = merge_excesses([r.limit_excesses for r in reports])
    info.damage = list(dict.fromkeys(d for r in reports for d in r.damage))
    return info


def time_before(first_ns: int | None, first_cloud: int | None) -> int | None:
    """Time [ns] from the first message to the first cloud (not audited); None without a cloud."""
    return None if first_ns is None or first_cloud is None else max(0, first_cloud - first_ns)


def _merge_topics(into: dict[str, dict[str, Any]], part: dict[str, dict[str, Any]]) -> None:
    for topic, st in part.items():
        have = into.get(topic)
        if have is None:
            into[topic] = {k: v for k, v in st.items() if k != "rate_hz"}
            continue
        have["count"] += st["count"]
        have["first_ns"], have["last_ns"] = (
            min(have["first_ns"], st["first_ns"]),
            max(have["last_ns"], st["last_ns"]),
        )


def window_messages(
    f: McapFile,
    topics: Iterable[str],
    damage: list[Damage],
    start_ns: int | None,
    hook: ChunkHook | None = None,
) -> Iterator[RawMessage]:
    """An indexed file's messages of `topics` in log-time order from about start_ns [ns].

    Every chunk ending at or after start_ns is read (so every message from start_ns on comes,
    in the order of McapFile.messages), plus, per channel, its last message in the last chunk
    ending before start_ns that holds it (the newest history a single pass would still hold).
    `hook`: see source.ChunkHook (not called for those last messages).
    """
    if start_ns is None:
        yield from f.messages(topics, damage, hook)
        return
    assert f.summary is not None
    wanted = set(topics)
    ids = {c.id for c in f.channels.values() if c.topic in wanted}
    chunks = [ci for ci in f.summary.chunk_indexes if _chunk_may_hold(ci, ids)]
    later = sorted(
        (ci for ci in chunks if ci.message_end_time >= start_ns),
        key=lambda c: (c.message_start_time, c.chunk_start_offset),
    )
    with open(f.path, "rb") as stream:
        seed = _seed_messages(f, stream, chunks, ids, start_ns, damage)
        yield from f.merge_chunks(stream, later, ids, damage, seed, hook)


def _seed_messages(
    f: McapFile,
    stream: io.BufferedReader,
    chunks: list[ChunkIndex],
    ids: set[int],
    start_ns: int,
    damage: list[Damage],
) -> list[RawMessage]:
    """Per channel, its newest message in the last chunk that ends before start_ns and holds it."""
    picks: dict[int, tuple[ChunkIndex, set[int]]] = {}
    for cid in sorted(ids):
        before = [
            ci
            for ci in chunks
            if ci.message_end_time < start_ns
            and (not ci.message_index_offsets or cid in ci.message_index_offsets)
        ]
        if before:
            ci = max(before, key=lambda c: (c.message_end_time, c.chunk_start_offset))
            picks.setdefault(ci.chunk_start_offset, (ci, set()))[1].add(cid)
    out: list[RawMessage] = []
    for _, (ci, cids) in sorted(picks.items()):
        newest: dict[int, RawMessage] = {}
        for msg in f._load_chunk(stream, ci, ids, damage):
            cid = msg.channel.id
            if cid in cids and (cid not in newest or msg.log_time >= newest[cid].log_time):
                newest[cid] = msg
        out.extend(newest.values())
    return sorted(out, key=lambda m: m.log_time)
