"""`ssmcheck inspect`: log sanity for this job, like `mcap doctor` (one streaming pass).

Without a config: topics (schema, encodings, count, rate, period jitter), time range, joint
names, cloud frames and label histograms, /tf_static frames, state gaps, CRC and record
problems. With a config also: the configured topics and their roles, labels mapped to
regions, the robot segments used, and the cycle stream (unverifiable reasons, gaps).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..config import CellConfig
from ..errors import SsmcheckError
from ..status import ExitStatus
from .decode import (
    FLOAT64,
    FLOAT64_ARRAY,
    FOXGLOVE_CLOUD,
    JOINT_STATE,
    JSON_JOINT_STATE,
    JTC_STATE,
    POINT_CLOUD2,
    TF_MESSAGE,
    Decoders,
)
from .inspect_config import with_config
from .pointcloud import decode_cloud
from .source import Damage, RawMessage, sha256_file
from .storage import LogFile, merged_messages, open_log

MAX_LISTED_GAPS = 20
DEFAULT_STATE_AGE = 0.02  # [s] state-gap threshold without a config


@dataclass
class TopicStats:
    """Per-topic counters; periods from stamps [ns] (log time for header-less messages)."""

    topic: str
    schema: str
    schema_encoding: str
    message_encoding: str
    count: int = 0
    first_ns: int | None = None
    last_ns: int | None = None
    max_period_ns: int = 0
    _sum: float = 0.0
    _sum2: float = 0.0
    _prev: int | None = None
    decode_errors: int = 0

    def add(self, t: int) -> None:
        self.count += 1
        self.first_ns = t if self.first_ns is None else min(self.first_ns, t)
        self.last_ns = t if self.last_ns is None else max(self.last_ns, t)
        if self._prev is not None:
            dt = t - self._prev
            self._sum += dt
            self._sum2 += float(dt) * dt
            self.max_period_ns = max(self.max_period_ns, dt)
        self._prev = t

    def as_dict(self) -> dict[str, Any]:
        n = self.count - 1
        mean = self._sum / n if n > 0 else None
        std = math.sqrt(max(self._sum2 / n - mean * mean, 0.0)) if mean is not None else None
        first, last = self.first_ns, self.last_ns
        span = (last - first) / 1e9 if self.count > 1 and first is not None and last is not None else 0.0
        return {
            "topic": self.topic,
            "schema": self.schema,
            "schema_encoding": self.schema_encoding,
            "message_encoding": self.message_encoding,
            "count": self.count,
            "first_ns": self.first_ns,
            "last_ns": self.last_ns,
            "rate_hz": n / span if span > 0 else None,
            "period_mean_s": mean / 1e9 if mean is not None else None,
            "period_std_s": std / 1e9 if std is not None else None,
            "period_max_s": self.max_period_ns / 1e9 if n > 0 else None,
            "decode_errors": self.decode_errors,
        }


@dataclass
class InspectReport:
    """Everything `inspect` found; `exit_status` COMPLIANT (0) when sane, INPUT_ERROR (2) when
    unreadable or damaged."""

    log: str
    storage: str = ""
    reader: str = ""
    files: list[dict[str, Any]] = field(default_factory=list)
    log_time: dict[str, Any] = field(default_factory=dict)
    topics: list[dict[str, Any]] = field(default_factory=list)
    joint_names: dict[str, list[list[str]]] = field(default_factory=dict)
    labels: dict[str, dict[str, int]] = field(default_factory=dict)
    cloud_frames: dict[str, list[str]] = field(default_factory=dict)
    cloud_points: dict[str, dict[str, int]] = field(default_factory=dict)
    static_frames: list[dict[str, str]] = field(default_factory=list)
    gaps: list[dict[str, Any]] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    config: dict[str, Any] | None = None
    exit_status: int = ExitStatus.COMPLIANT

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class _Inspector:
    def __init__(self, files: list[LogFile], cfg: CellConfig | None) -> None:
        self.files, self.cfg = files, cfg
        self.dec = Decoders([str(f.path) for f in files], cfg.topics.command_joints if cfg else None)
        self.stats: dict[str, TopicStats] = {}
        self.names: dict[str, Counter] = {}
        self.labels: dict[str, Counter] = {}
        self.frames: dict[str, set[str]] = {}
        self.unlabelled: Counter = Counter()  # clouds without a label field, per topic
        self.points: dict[str, Counter] = {}
        self.static: dict[str, tuple[str, str]] = {}
        self.state_gaps: dict[str, list[tuple[int, int]]] = {}
        self.state_gap_count: Counter = Counter()
        self.prev_state: dict[str, int] = {}
        self.problems: list[str] = []
        self.log_range: list[int] = []
        age = cfg.safety.max_state_age if cfg else DEFAULT_STATE_AGE
        self.state_age_ns = int(round(age * 1e9))

    def run(self, damage: dict[int, list[Damage]]) -> None:
        for f in self.files:
            for ch in f.channels.values():
                schema = f.schemas.get(ch.schema_id)
                self._stats_for(ch.topic, schema, ch)
        for msg in merged_messages(self.files, None, damage):
            self._take(msg)

    def _stats_for(self, topic: str, schema: Any, ch: Any) -> TopicStats:
        st = self.stats.get(topic)
        if st is None:
            st = TopicStats(
                topic, schema.name if schema else "", schema.encoding if schema else "", ch.message_encoding
            )
            self.stats[topic] = st
        return st

    def _take(self, msg: RawMessage) -> None:
        st = self._stats_for(msg.channel.topic, msg.schema, msg.channel)
        lt = msg.log_time
        self.log_range = (
            [min(self.log_range[0], lt), max(self.log_range[1], lt)] if self.log_range else [lt, lt]
        )
        try:
            t = self._decode(msg)
        except SsmcheckError as exc:
            st.decode_errors += 1
            if st.decode_errors == 1:
                self.problems.append(exc.one_line())
            t = lt
        st.add(t)

    def _decode(self, msg: RawMessage) -> int:
        name = msg.schema.name if msg.schema else ""
        enc = msg.channel.message_encoding
        topic = msg.channel.topic
        if (enc, name) == ("cdr", FLOAT64_ARRAY) and self.dec.command_joints is None:
            self.dec.cdr(msg)  # decodable; its joint order comes from [topics] command_joints
            return msg.log_time
        if (enc, name) in (
            ("cdr", JOINT_STATE),
            ("json", JSON_JOINT_STATE),
            ("cdr", FLOAT64_ARRAY),
            ("cdr", JTC_STATE),
        ):
            js = self.dec.joint(msg, command=True)
            self.names.setdefault(topic, Counter())[js.names] += 1
            self._state_gap(topic, js.stamp_ns)
            return js.stamp_ns
        if (enc, name) in (("cdr", POINT_CLOUD2), ("protobuf", FOXGLOVE_CLOUD)):
            cloud = decode_cloud(self.dec, msg)
            self.frames.setdefault(topic, set()).add(cloud.frame_id)
            pts = self.points.setdefault(topic, Counter())
            finite = np.isfinite(cloud.xyz).all(axis=1)
            pts["points"] += len(finite)
            pts["non_finite"] += int(len(finite) - finite.sum())
            pts["empty_clouds"] += int(len(finite) == 0)
            self.unlabelled[topic] += cloud.label is None
            if cloud.label is not None:
                uniq, counts = np.unique(cloud.label[finite], return_counts=True)
                hist = self.labels.setdefault(topic, Counter())
                for u, c in zip(uniq.tolist(), counts.tolist()):
                    hist[u] += c
            return cloud.stamp_ns
        if (enc, name) == ("cdr", TF_MESSAGE):
            for t in self.dec.transforms(msg):
                if topic == "/tf_static":
                    self.static[t.child] = (t.parent, topic)
            return msg.log_time
        if (enc, name) == ("cdr", FLOAT64):
            self.dec.scaling(msg)
        return msg.log_time

    def _state_gap(self, topic: str, stamp: int) -> None:
        prev = self.prev_state.get(topic)
        self.prev_state[topic] = stamp if prev is None else max(prev, stamp)
        if prev is not None and stamp - prev > self.state_age_ns:
            self.state_gap_count[topic] += 1
            gaps = self.state_gaps.setdefault(topic, [])
            if len(gaps) < MAX_LISTED_GAPS:
                gaps.append((prev, stamp))


def inspect_log(paths: Sequence[Path], cfg: CellConfig | None = None) -> InspectReport:
    """Inspect one LOG argument; InputError only when it cannot be opened at all."""
    log = open_log([Path(p) for p in paths])
    files = log.files
    report = InspectReport(log=str(paths[0]), storage=log.storage, reader=log.reader)
    damage: dict[int, list[Damage]] = {}
    for f in files:
        f.scan_channels()
        report.files.extend(_file_info(f, p) for p in getattr(f, "data_files", None) or [f.path])
    ins = _Inspector(files, cfg)
    ins.run(damage)
    _fill(report, ins, files, damage)
    if cfg is not None:
        report.config = with_config(paths, cfg, ins, report)
    report.exit_status = ExitStatus.INPUT_ERROR if report.problems else ExitStatus.COMPLIANT
    return report


def _file_info(f: LogFile, path: Path) -> dict[str, Any]:
    """One data file of `f` (a rosbag2 directory read by rosbags has several)."""
    stats = f.summary.statistics if f.summary else None
    return {
        "path": str(path),
        "size": path.stat().st_size,
        "sha256": sha256_file(path),
        "indexed": f.indexed,
        "chunks": len(f.summary.chunk_indexes) if f.summary else None,
        "messages": stats.message_count if stats else None,
        "attachments": stats.attachment_count if stats else None,
        "metadata": stats.metadata_count if stats else None,
    }


def _fill(
    report: InspectReport, ins: _Inspector, files: list[LogFile], damage: dict[int, list[Damage]]
) -> None:
    report.topics = [s.as_dict() for s in sorted(ins.stats.values(), key=lambda s: s.topic)]
    if ins.log_range:
        lo, hi = ins.log_range
        report.log_time = {"start_ns": lo, "end_ns": hi, "duration_s": (hi - lo) / 1e9}
    report.joint_names = {t: [list(n) for n, _ in c.most_common()] for t, c in ins.names.items()}
    report.labels = {t: {str(k): v for k, v in sorted(c.items())} for t, c in ins.labels.items()}
    report.cloud_frames = {t: sorted(s) for t, s in ins.frames.items()}
    report.cloud_points = {t: dict(c) for t, c in ins.points.items()}
    report.static_frames = [{"parent": p, "child": c, "topic": t} for c, (p, t) in sorted(ins.static.items())]
    for topic, gaps in ins.state_gaps.items():
        for a, b in gaps:
            report.gaps.append(
                {"topic": topic, "kind": "state gap", "start_ns": a, "end_ns": b, "duration_s": (b - a) / 1e9}
            )
        extra = ins.state_gap_count[topic] - len(gaps)
        if extra > 0:
            report.notes.append(f"{topic}: {extra} more state gaps not listed")
    for f in files:
        for d in list(f.damage) + damage.get(f.index, []):
            report.problems.append(f"{f.path}: {d.text}")
        if f.crc_missing:
            report.notes.append(f"{f.path}: some chunks carry no CRC (corruption undetectable)")
    report.problems.extend(ins.problems)
