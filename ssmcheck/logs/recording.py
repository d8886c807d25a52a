"""open_recording: one LOG argument (file or bag directory) -> a stream of verified Cycles."""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..config import CellConfig
from ..errors import InputError, SsmcheckError
from .assembler import REORDER_WINDOW_NS, CycleAssembler, PendingCloud, Sample, edge_gaps
from .decode import Decoders, JointSample, StaticTransform, check_role
from .frames import FrameTree
from .pointcloud import CloudData, decode_cloud
from .source import Damage, McapFile, RawMessage, _chunk_may_hold, merged_messages, open_files, sha256_file
from .types import Cycle, FileInfo, Interval, RecordingInfo

TF_STATIC = "/tf_static"
#: labels below this go through CloudProcessor's lookup table [entries]
LABEL_LUT_SIZE = 1 << 16
UNRESOLVED = -2
#: Extra log time [ns] read before a window, beyond the assembler's own horizons (see window_margin_ns).
WINDOW_SLACK_NS = 1_000_000_000

#: A window of log time [lo, hi) [ns]; None: the start / the end of the recording.
Window = tuple[int | None, int | None]


class JointMapper:
    """Log joint names -> model order, per distinct name list (cached)."""

    def __init__(
        self, cfg: CellConfig, joint_names: Sequence[str], topic: str, partial: bool = False
    ) -> None:
        self.model = list(joint_names)
        self.joint_map = dict(cfg.robot.joint_map)
        self.fixed = dict(cfg.robot.fixed_joints)
        self.topic = topic
        self.partial = partial  # messages may name a subset of the joints (merged by JointStates)
        self._cache: dict[tuple[str, ...], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._joints: dict[tuple[str, ...], tuple[int, ...]] = {}
        self.notes: list[str] = []

    def layout(self, names: tuple[str, ...], file: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(index into the message per model joint or -1, fixed values, mask of fixed joints)."""
        hit = self._cache.get(names)
        if hit is not None:
            return hit
        where: dict[str, int] = {}
        for i, n in enumerate(names):
            model_name = self.joint_map.get(n, n)
            if model_name in where:
                raise InputError(
                    f"joint {n!r} named twice in one message"
                    if names[where[model_name]] == n
                    else f"joint names {names[where[model_name]]!r} and {n!r} both map to "
                    f"model joint {model_name!r}",
                    file=file,
                    where=self.topic,
                )
            where[model_name] = i
        idx = np.full(len(self.model), -1, dtype=np.int64)
        fixed = np.zeros(len(self.model))
        missing = []
        for j, m in enumerate(self.model):
            if m in where:
                idx[j] = where[m]
            elif m in self.fixed:
                fixed[j] = self.fixed[m]
            else:
                missing.append(m)
        if missing and not self.partial:
            raise InputError(
                f"no value for model joint(s) {', '.join(missing)} (log names: "
                f"{', '.join(names) or 'none'}; map them with [robot] joint_map)",
                file=file,
                where=self.topic,
            )
        extra = [n for n in names if self.joint_map.get(n, n) not in set(self.model)]
        if extra:
            self.notes.append(f"{self.topic}: log joints not in the model ignored: {', '.join(extra)}")
        self._cache[names] = (idx, fixed, idx < 0)
        self._joints[names] = tuple(j for j, m in enumerate(self.model) if m in where or m in self.fixed)
        return self._cache[names]

    def unseen(self) -> list[str]:
        """Model joints no message has carried (fixed joints excepted)."""
        have = {j for joints in self._joints.values() for j in joints}
        return [m for j, m in enumerate(self.model) if j not in have]

    def missing_error(self, file: str) -> InputError:
        """The input error for joints no message carried (see unseen)."""
        names = ", ".join(dict.fromkeys(n for k in self._joints for n in k)) or "none"
        return InputError(
            f"no value for model joint(s) {', '.join(self.unseen())} (log names: {names}; "
            "map them with [robot] joint_map)",
            file=file,
            where=self.topic,
        )

    def map(self, s: JointSample, file: str) -> Sample:
        """The sample's positions and velocities in model order (fixed joints: value, speed 0)."""
        idx, fixed, mask = self.layout(s.names, file)
        safe = np.where(mask, 0, idx)
        q = np.where(mask, fixed, s.position[safe]) if len(s.position) else fixed.copy()
        v = None
        if s.velocity is not None:
            v = np.where(mask, 0.0, s.velocity[safe])
        return Sample(s.stamp_ns, q, v, self._joints[s.names] if self.partial else None)


class CloudProcessor:
    """Decoded cloud -> finite points in the base frame with region indices."""

    def __init__(self, cfg: CellConfig, tree: FrameTree, base_frame: str | None, topic: str) -> None:
        self.cfg, self.tree, self.base, self.topic = cfg, tree, base_frame, topic
        self._frames: dict[str, np.ndarray | None] = {}
        self._labels: dict[int, int] = {}
        self._lut = np.zeros(0, dtype=np.int64)  # label -> region index, -1 ignored, UNRESOLVED
        self.notes: list[str] = []

    def transform(self, frame: str, file: str) -> np.ndarray | None:
        """4x4 cloud-frame -> base matrix; None for the identity."""
        if frame in self._frames:
            return self._frames[frame]
        if self.base is None:
            self.notes.append(
                f"no base frame configured: clouds in frame {frame!r} taken as in the robot base frame"
            )
            self.base = frame
        if frame == self.base:
            m = None
        else:
            if not frame:
                raise InputError(
                    f"cloud has an empty frame_id (base frame is {self.base!r})", file=file, where=self.topic
                )
            m = self.tree.lookup(self.base, frame)
            if m is None:
                known = ", ".join(sorted(self.tree.edges)) or "none"
                raise InputError(
                    f"no transform from cloud frame {frame!r} to base frame {self.base!r} "
                    f"(static frames known: {known}; add /tf_static or [cloud] transform)",
                    file=file,
                    where=self.topic,
                )
            self.notes.append(
                f"clouds in frame {frame!r} transformed to {self.base!r} ({self.tree.path(self.base, frame)})"
            )
        self._frames[frame] = m
        return m

    def region_of(self, label: int, file: str) -> int:
        hit = self._labels.get(label)
        if hit is None:
            try:
                r = self.cfg.label_region_index(int(label))
            except KeyError:
                raise InputError(
                    f"unmapped label {label} (map it in [labels] or list it in [labels] ignore)",
                    file=file,
                    where=self.topic,
                ) from None
            hit = -1 if r is None else r
            self._labels[label] = hit
        return hit

    def regions(self, label: np.ndarray, file: str) -> np.ndarray:
        """Region index per point (-1: ignored label); InputError for the smallest unmapped one.

        Labels in [0, LABEL_LUT_SIZE) go through a lookup table filled on first sight of each
        label (one gather per cloud, no sort); others through np.unique.
        """
        if len(label) == 0:
            return np.zeros(0, dtype=np.int64)
        lo, hi = int(label.min()), int(label.max())
        if lo < 0 or hi >= LABEL_LUT_SIZE:
            uniq, inv = np.unique(label, return_inverse=True)
            return np.array([self.region_of(int(u), file) for u in uniq], dtype=np.int64)[inv.reshape(-1)]
        if hi >= len(self._lut):
            grown = np.full(hi + 1, UNRESOLVED, dtype=np.int64)
            grown[: len(self._lut)] = self._lut
            self._lut = grown
        regions = self._lut[label]
        unresolved = regions == UNRESOLVED
        if unresolved.any():
            for u in np.unique(label[unresolved]):
                self._lut[u] = self.region_of(int(u), file)
            regions = self._lut[label]
        return regions

    def process(self, cloud: CloudData, log_time: int, file: str) -> PendingCloud:
        """Finite points with a region (ignored labels dropped), in the base frame [m]."""
        if cloud.label is None:
            raise InputError("point cloud has no 'label' field", file=file, where=self.topic)
        m = self.transform(cloud.frame_id, file)
        xyz, label = cloud.xyz, cloud.label
        n_raw = len(xyz)
        finite = np.isfinite(xyz).all(axis=1)
        n_finite = int(np.count_nonzero(finite))
        if n_finite < n_raw:
            xyz, label = xyz[finite], label[finite]
        regions = self.regions(label, file)
        keep = regions >= 0
        if not keep.all():
            xyz, regions = xyz[keep], regions[keep]
        if m is not None and len(xyz):
            moved = xyz @ m[:3, :3].T
            moved += m[:3, 3]
            xyz = moved
        return PendingCloud(
            cloud.stamp_ns,
            0,
            log_time,
            cloud.frame_id,
            np.ascontiguousarray(xyz),
            regions,
            n_dropped=n_raw - len(xyz),
            n_nonfinite=n_raw - n_finite,
            n_raw=n_raw,
        )


@dataclass
class Recording:
    """One recording: `info` (complete once `cycles()` is exhausted) and the cycle stream."""

    info: RecordingInfo
    cfg: CellConfig
    files: list[McapFile]
    joint_names: list[str]
    continuous: list[bool]
    base_frame: str | None = None
    _file_names: list[str] = field(default_factory=list)
    window: Window | None = None
    margin_ns: int | None = None
    window_report: WindowReport | None = None

    def cycles(self) -> Iterator[Cycle]:
        """Cycles in stamp order; every one is yielded (unverifiable ones carry a reason).

        With a window (see open_recording) only the cycles a single pass emits while reading
        the window's messages are yielded, and `window_report` is filled instead of `info`.
        """
        self._reset_info()
        run = _Run(self)
        if self.window is None:
            yield from run.run()
        else:
            self.window_report = run.report = WindowReport()
            yield from run.run_window(*self.window)

    def hash_files(self) -> None:
        """Record every file's size and SHA-256 in info.files (once; see hash_files= of open_recording)."""
        if not self.info.files:
            self.info.files = [FileInfo(f.path, f.size, sha256_file(f.path)) for f in self.files]

    def windowable(self) -> bool:
        """True when windows can be read: one undamaged MCAP file with chunk indexes and statistics."""
        if len(self.files) != 1:
            return False
        f = self.files[0]
        stats = f.summary.statistics if f.summary is not None else None
        return bool(f.indexed and not f.damage and stats is not None and stats.message_count)

    def log_time_span(self) -> tuple[int, int]:
        """(first, last) log time [ns] of the messages, from the summary's statistics."""
        stats = self.files[0].summary.statistics  # type: ignore[union-attr]
        return int(stats.message_start_time), int(stats.message_end_time)

    def _reset_info(self) -> None:
        info = self.info
        info.first_ns = info.last_ns = None
        info.velocity_source = "command" if self.cfg.topics.joint_command else "measured"
        info.has_measured_velocity = False
        info.has_scaling = self.cfg.topics.scaling is not None
        info.damage, info.gaps, info.notes, info.topics = [], [], [], {}


def open_recording(
    paths: Sequence[Path],
    cfg: CellConfig,
    joint_names: Sequence[str],
    continuous: Sequence[bool],
    base_frame: str | None = None,
    *,
    window: Window | None = None,
    margin_ns: int | None = None,
    hash_files: bool = True,
) -> Recording:
    """Open one LOG argument (an .mcap file or a ROS 2 bag directory) for the audit.

    base_frame: the robot model's base frame, used when [robot] base_frame is not configured.
    window: (lo, hi) log time [ns] (None: open end). `cycles()` then yields only the cycles
    a single pass emits while reading messages with log time in [lo, hi) (and, with hi None,
    at the end of the stream), reading from lo - margin_ns (default window_margin_ns(cfg))
    plus, per topic, its last message before that; `window_report` describes the window
    (merge several with merge_windows). Needs `windowable()` (else ValueError).
    hash_files: False skips the SHA-256 of the files (info.files left empty).
    Raises InputError for unreadable input (not MCAP, missing topic, unsupported schema).
    """
    if len(joint_names) != len(continuous):
        raise ValueError("joint_names and continuous differ in length")
    name, files = open_files([Path(p) for p in paths])
    info = RecordingInfo(name=name)
    rec = Recording(
        info,
        cfg,
        files,
        list(joint_names),
        list(continuous),
        cfg.robot.base_frame or base_frame,
        [str(f.path) for f in files],
    )
    for f in files:
        f.scan_channels()
        if hash_files:
            info.files.append(FileInfo(f.path, f.size, sha256_file(f.path)))
    _check_topics(rec, str(paths[0]))
    if window is not None:
        if not rec.windowable():
            raise ValueError("windows need one undamaged, indexed MCAP file with statistics")
        rec.window = window
        rec.margin_ns = window_margin_ns(cfg) if margin_ns is None else int(margin_ns)
    rec._reset_info()
    return rec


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
    topics: dict[str, dict] = field(default_factory=dict)
    gaps: list[Interval] = field(default_factory=list)
    out_of_order: int = 0
    dropped: int = 0
    notes: list[list[str]] = field(default_factory=list)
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
    info.before_first_cloud_ns = _before(info.first_ns, first_cloud)
    notes = [n for i in range(len(reports[0].notes)) for r in reports for n in r.notes[i]]
    dropped, out_of_order = sum(r.dropped for r in reports), sum(r.out_of_order for r in reports)
    if dropped:
        notes.append(f"{dropped} cloud points dropped (non-finite or ignored labels)")
    if out_of_order:
        notes.append(f"{out_of_order} clouds arrived with stamps out of order")
    if any(r.crc_missing for r in reports):
        notes.append("some chunks carry no CRC: corruption there cannot be detected")
    info.notes = list(dict.fromkeys(notes))
    info.damage = list(dict.fromkeys(d for r in reports for d in r.damage))
    return info


def _before(first_ns: int | None, first_cloud: int | None) -> int | None:
    """Time [ns] from the first message to the first cloud (not audited); None without a cloud."""
    return None if first_ns is None or first_cloud is None else max(0, first_cloud - first_ns)


def _merge_topics(into: dict[str, dict], part: dict[str, dict]) -> None:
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
    f: McapFile, topics: Iterable[str], damage: list[Damage], start_ns: int | None
) -> Iterator[RawMessage]:
    """An indexed file's messages of `topics` in log-time order from about start_ns [ns].

    Every chunk ending at or after start_ns is read (so every message from start_ns on comes,
    in the order of McapFile.messages), plus, per channel, its last message in the last chunk
    ending before start_ns that holds it (the newest history a single pass would still hold).
    """
    if start_ns is None:
        yield from f.messages(topics, damage)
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
        yield from f.merge_chunks(stream, later, ids, damage, seed)


def _seed_messages(
    f: McapFile, stream, chunks: list, ids: set[int], start_ns: int, damage: list[Damage]
) -> list[RawMessage]:
    """Per channel, its newest message in the last chunk that ends before start_ns and holds it."""
    picks: dict[int, tuple[object, set[int]]] = {}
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


def _roles(cfg: CellConfig) -> dict[str, str]:
    t = cfg.topics
    roles = {t.joint_states: "joint", t.human_cloud: "cloud"}
    if t.joint_command:
        roles[t.joint_command] = "command"
    if t.scaling:
        roles[t.scaling] = "scaling"
    return roles


def _check_topics(rec: Recording, log: str) -> None:
    roles = _roles(rec.cfg)
    t = rec.cfg.topics
    configured = [x for x in (t.joint_states, t.human_cloud, t.joint_command, t.scaling) if x]
    if len(set(configured)) != len(configured):
        raise InputError("the same topic is configured for two roles", file=log, where="[topics]")
    present: dict[str, int] = {}
    for f in rec.files:
        for ch in f.channels.values():
            present[ch.topic] = present.get(ch.topic, 0) + 1
            role = roles.get(ch.topic)
            if role is not None:
                check_role(
                    "joint" if role == "command" else role, ch, f.schemas.get(ch.schema_id), str(f.path)
                )
            elif ch.topic == TF_STATIC:
                check_role("tf", ch, f.schemas.get(ch.schema_id), str(f.path))
    for topic in roles:
        if topic not in present:
            known = ", ".join(sorted(present)) or "none"
            damage = [d.text for f in rec.files for d in f.damage]
            hint = f"; the file is damaged: {damage[0]}" if damage else ""
            raise InputError(
                f"topic not found in the log (topics present: {known}{hint})", file=log, where=topic
            )


class _Run:
    """One pass over a recording's messages."""

    def __init__(self, rec: Recording) -> None:
        self.rec, self.cfg, self.info = rec, rec.cfg, rec.info
        self.dec = Decoders(rec._file_names)
        t = self.cfg.topics
        self.roles = _roles(self.cfg)
        self.states = JointMapper(self.cfg, rec.joint_names, t.joint_states, partial=True)
        self.commands = JointMapper(self.cfg, rec.joint_names, t.joint_command or "")
        self.asm = CycleAssembler(
            self.cfg.safety,
            rec.continuous,
            t.joint_command is not None,
            t.scaling is not None,
            t.joint_states,
            t.joint_command or "",
            rec.joint_names,
        )
        self.damage: dict[int, list[Damage]] = {}
        # range of (stamp - log time) [ns] over the messages: damage found in log time is widened
        # by it to cover every stamp the lost messages could have had
        self.off_min: int | None = None
        self.off_max: int | None = None
        self.dropped = 0
        self.counting = True  # messages count in info (False: read before a window)
        self.floor: int | None = None  # see CycleAssembler.forget_floor
        self.unsafe = False
        self.report: WindowReport | None = None

    def run(self) -> Iterator[Cycle]:
        tree = self._frame_tree()
        self.clouds = CloudProcessor(self.cfg, tree, self.rec.base_frame, self.cfg.topics.human_cloud)
        try:
            for msg in merged_messages(self.rec.files, list(self.roles), self.damage):
                self._take(msg)
                yield from self._count(self.asm.ready(msg.log_time))
        except SsmcheckError:
            # a bad message mid-log: the clouds read before it are still cycles (nothing lost
            # from what was readable); then the error stands
            yield from self._count(self.asm.flush())
            self._finish(tree)
            raise
        yield from self._count(self.asm.flush())
        self._finish(tree)
        if self.states.unseen() and self.info.topics.get(self.cfg.topics.joint_states):
            raise self.states.missing_error(self.rec._file_names[0])

    def run_window(self, lo: int | None, hi: int | None) -> Iterator[Cycle]:
        """The cycles emitted while reading messages with log time in [lo, hi) (see Recording)."""
        rep = self.report
        assert rep is not None
        tree = self._frame_tree()
        self.clouds = CloudProcessor(self.cfg, tree, self.rec.base_frame, self.cfg.topics.human_cloud)
        start = None if lo is None else lo - (self.rec.margin_ns or 0)
        self.counting = lo is None
        marks = (len(self.asm.gaps), self.asm.out_of_order)
        f = self.rec.files[0]
        for msg in window_messages(f, list(self.roles), self.damage.setdefault(f.index, []), start):
            if not self.counting and msg.log_time >= lo:  # type: ignore[operator]
                marks = self._open_window(rep)
            if hi is not None and msg.log_time >= hi:
                break
            self._take(msg)
            cycles = self.asm.ready(msg.log_time)
            if self.counting:
                yield from self._count(cycles)
            else:
                for _ in cycles:
                    pass
        if not self.counting:  # the stream ended before lo
            marks = self._open_window(rep)
        if hi is None:
            yield from self._count(self.asm.flush())
        else:
            rep.end_state = self._state()
        if self.unsafe:  # something reached behind the start digest's horizon: not provably exact
            rep.start_state = f"unsafe: {rep.start_state}"
        self._finish_window(tree, rep, marks)

    def _open_window(self, rep: WindowReport) -> tuple[int, int]:
        """At the window's start: digest the state, arm the horizon checks, start counting."""
        rep.start_state, self.counting = self._state(), True
        self.floor = self.asm.forget_floor()
        return len(self.asm.gaps), self.asm.out_of_order

    def _state(self) -> str:
        return f"{self.asm.fingerprint()}:{self.clouds.base!r}"

    def _behind_floor(self, stamp: int, reach: int) -> None:
        if self.floor is not None and stamp < self.floor + reach:
            self.unsafe = True

    def _finish_window(self, tree: FrameTree, rep: WindowReport, marks: tuple[int, int]) -> None:
        info = self.info
        rep.first_ns, rep.last_ns, rep.topics = info.first_ns, info.last_ns, info.topics
        rep.has_measured_velocity = info.has_measured_velocity
        rep.gaps = list(self.asm.gaps[marks[0] :])
        rep.out_of_order = self.asm.out_of_order - marks[1]
        rep.dropped, rep.last_emitted = self.dropped, self.asm.last_emitted
        rep.notes = [self.states.notes, self.commands.notes, self.clouds.notes, tree.notes]
        rep.crc_missing = any(f.crc_missing for f in self.rec.files)
        rep.damage = [
            f"{f.path}: {d.text}"
            for f in self.rec.files
            for d in list(f.damage) + self.damage.get(f.index, [])
        ]

    def _count(self, cycles: Iterator[Cycle]) -> Iterator[Cycle]:
        for c in cycles:
            self.dropped += c.n_dropped if c.event.startswith("cloud") else 0  # once per cloud
            self._behind_floor(c.stamp_ns, 0)
            if self.report is not None:
                self.report.n_cycles += 1
                if self.report.first_cloud is None:
                    self.report.first_cloud = c.stamp_ns
            yield c

    def _frame_tree(self) -> FrameTree:
        tree = FrameTree()
        if any(ch.topic == TF_STATIC for f in self.rec.files for ch in f.channels.values()):
            for msg in merged_messages(self.rec.files, [TF_STATIC], {}):
                for t in self.dec.transforms(msg):
                    tree.add(t, TF_STATIC)
        ct = self.cfg.cloud_transform
        if ct is not None:
            tree.add(
                StaticTransform(ct.parent, ct.child, ct.translation, ct.rotation_xyzw), "[cloud] transform"
            )
        return tree

    def _take(self, msg: RawMessage) -> None:
        role = self.roles[msg.channel.topic]
        file = self.dec.file(msg)
        if role == "cloud":
            cloud = decode_cloud(self.dec, msg)
            stamp = cloud.stamp_ns
            self.asm.add_cloud(self.clouds.process(cloud, msg.log_time, file))
        elif role == "scaling":
            stamp, delta = self.dec.scaling(msg)
            self.asm.scaling.add(Sample(stamp, np.array([delta if np.isfinite(delta) else np.nan])))
        else:
            js = self.dec.joint(msg, command=role == "command")
            stamp = js.stamp_ns
            self._behind_floor(stamp, self.asm.max_state_age + self.asm.max_command_age)
            if role == "joint":
                s = self.states.map(js, file)
                self.info.has_measured_velocity |= self.counting and s.velocity is not None
                self.asm.add_state(s, msg.log_time)
            else:
                s = self.commands.map(js, file)
                self.asm.add_command(Sample(stamp, s.values, s.velocity), msg.log_time)
        if self.counting:
            self._stat(msg, stamp)

    def _stat(self, msg: RawMessage, stamp: int) -> None:
        info = self.info
        info.first_ns = stamp if info.first_ns is None else min(info.first_ns, stamp)
        info.last_ns = stamp if info.last_ns is None else max(info.last_ns, stamp)
        off = stamp - msg.log_time
        self.off_min = off if self.off_min is None else min(self.off_min, off)
        self.off_max = off if self.off_max is None else max(self.off_max, off)
        st = info.topics.setdefault(
            msg.channel.topic,
            {
                "role": self.roles[msg.channel.topic],
                "schema": msg.schema.name if msg.schema else "",
                "encoding": msg.channel.message_encoding,
                "count": 0,
                "first_ns": stamp,
                "last_ns": stamp,
            },
        )
        st["count"] += 1
        st["first_ns"], st["last_ns"] = min(st["first_ns"], stamp), max(st["last_ns"], stamp)

    def _finish(self, tree: FrameTree) -> None:
        info = self.info
        for st in info.topics.values():
            span = (st["last_ns"] - st["first_ns"]) / 1e9
            st["rate_hz"] = (st["count"] - 1) / span if span > 0 else None
        gaps = list(self.asm.gaps) + self.asm.edge_gaps(info.first_ns, info.last_ns)
        gaps += self._damage_gaps()
        info.gaps = sorted(gaps, key=lambda g: (g.start_ns, g.end_ns))
        info.before_first_cloud_ns = _before(info.first_ns, self.asm.first_cloud)
        notes = self.states.notes + self.commands.notes + self.clouds.notes + tree.notes
        if self.dropped:
            notes.append(f"{self.dropped} cloud points dropped (non-finite or ignored labels)")
        if self.asm.out_of_order:
            notes.append(f"{self.asm.out_of_order} clouds arrived with stamps out of order")
        if any(f.crc_missing for f in self.rec.files):
            notes.append("some chunks carry no CRC: corruption there cannot be detected")
        info.notes = list(dict.fromkeys(notes))

    def _damage_gaps(self) -> list[Interval]:
        out = []
        last = self.info.last_ns if self.info.last_ns is not None else 0
        for f in self.rec.files:
            items = list(f.damage) + self.damage.get(f.index, [])
            for d in items:
                self.info.damage.append(f"{f.path}: {d.text}")
                if d.start_ns is None:
                    continue
                start = d.start_ns + (self.off_min or 0)
                end = last if d.tail or d.end_ns is None else d.end_ns + (self.off_max or 0)
                out.append(Interval(start, max(start, end), f"log damaged: {d.text}"))
        return out
