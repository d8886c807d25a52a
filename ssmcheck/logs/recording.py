"""open_recording: one LOG argument (file or bag directory) -> a stream of verified Cycles."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ..config import CellConfig
from ..errors import InputError
from .decode import check_role
from .eye_in_hand import LinkPoses
from .plausibility import JointLimits
from .reading import TF_STATIC, MessagePass, roles
from .source import sha256_file
from .storage import LogFile, open_log
from .types import Cycle, FileInfo, RecordingInfo
from .windowing import Window, WindowReport, window_margin_ns


@dataclass
class Recording:
    """One recording: `info` (complete once `cycles()` is exhausted) and the cycle stream."""

    info: RecordingInfo
    cfg: CellConfig
    files: list[LogFile]
    joint_names: list[str]
    continuous: list[bool]
    base_frame: str | None = None
    _file_names: list[str] = field(default_factory=list)
    window: Window | None = None
    margin_ns: int | None = None
    window_report: WindowReport | None = None
    data_files: list[Path] = field(default_factory=list)  # the input files, hashed
    limits: JointLimits | None = None  # the model's joint limits for the motion plausibility checks
    link_poses: LinkPoses | None = None  # the robot's moving links, for eye-in-hand clouds

    def cycles(self) -> Iterator[Cycle]:
        """Cycles in stamp order; every one is yielded (unverifiable ones carry a reason).

        With a window (see open_recording) only the cycles a single pass emits while reading
        the window's messages are yielded, and `window_report` is filled instead of `info`.
        """
        self._reset_info()
        run = MessagePass(self)
        if self.window is None:
            yield from run.run()
        else:
            self.window_report = run.report = WindowReport()
            yield from run.run_window(*self.window)

    def hash_files(self) -> None:
        """Record every file's size and SHA-256 in info.files (once; see hash_files= of open_recording)."""
        if not self.info.files:
            self.info.files = [FileInfo(p, p.stat().st_size, sha256_file(p)) for p in self.data_files]

    def windowable(self) -> bool:
        """True when windows can be read: one undamaged MCAP file with chunk indexes and statistics."""
        if len(self.files) != 1:
            return False
        f = self.files[0]
        stats = f.summary.statistics if f.summary is not None else None
        return bool(f.indexed and not f.damage and stats is not None and stats.message_count)

    def message_count(self, topics: Sequence[str]) -> int | None:
        """Messages on these topics by every file's summary statistics, before reading; None
        when a file has no statistics (a bag directory, an unindexed or damaged MCAP)."""
        total = 0
        for f in self.files:
            summary = getattr(f, "summary", None)
            stats = summary.statistics if summary is not None else None
            if summary is None or stats is None:
                return None
            ids = [c.id for c in summary.channels.values() if c.topic in topics]
            total += sum(int(stats.channel_message_counts.get(i, 0)) for i in ids)
        return total

    def log_time_span(self) -> tuple[int, int]:
        """(first, last) log time [ns] of the messages, from the summary's statistics."""
        summary = self.files[0].summary
        stats = summary.statistics if summary is not None else None
        if stats is None:
            raise ValueError("no summary statistics: the recording is not windowable")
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
    limits: JointLimits | None = None,
    link_poses: LinkPoses | None = None,
) -> Recording:
    """Open one LOG argument (an .mcap file or a ROS 2 bag directory) for the audit.

    base_frame: the robot model's base frame, used when [robot] base_frame is not configured.
    window: (lo, hi) log time [ns] (None: open end). `cycles()` then yields only the cycles
    a single pass emits while reading messages with log time in [lo, hi) (and, with hi None,
    at the end of the stream), reading from lo - margin_ns (default window_margin_ns(cfg))
    plus, per topic, its last message before that; `window_report` describes the window
    (merge several with merge_windows). Needs `windowable()` (else ValueError).
    hash_files: False skips the SHA-256 of the files (info.files left empty).
    limits: the model's joint limits for the motion plausibility checks (None: not checked).
    link_poses: the robot's link poses by forward kinematics (robot.RobotModel): a cloud in (or
    fixed to) a moving link's frame is placed at its stamp (None: such a cloud is an input error).
    Raises InputError for unreadable input (not MCAP, missing topic, unsupported schema).
    """
    if len(joint_names) != len(continuous):
        raise ValueError("joint_names and continuous differ in length")
    log = open_log([Path(p) for p in paths])
    info = RecordingInfo(name=log.name, storage=log.storage, reader=log.reader)
    rec = Recording(
        info,
        cfg,
        log.files,
        list(joint_names),
        list(continuous),
        cfg.robot.base_frame or base_frame,
        [str(f.path) for f in log.files],
        limits=limits,
        data_files=log.data_files,
        link_poses=link_poses,
    )
    for f in log.files:
        f.scan_channels()
    if hash_files:
        rec.hash_files()
    _check_topics(rec, str(paths[0]))
    if window is not None:
        if not rec.windowable():
            raise ValueError("windows need one undamaged, indexed MCAP file with statistics")
        rec.window = window
        rec.margin_ns = window_margin_ns(cfg) if margin_ns is None else int(margin_ns)
    rec._reset_info()
    return rec


def _check_topics(rec: Recording, log: str) -> None:
    topic_roles = roles(rec.cfg)
    t = rec.cfg.topics
    configured = [x for x in (t.joint_states, t.human_cloud, t.joint_command, t.scaling) if x]
    if len(set(configured)) != len(configured):
        raise InputError("the same topic is configured for two roles", file=log, where="[topics]")
    present: dict[str, int] = {}
    for f in rec.files:
        for ch in f.channels.values():
            present[ch.topic] = present.get(ch.topic, 0) + 1
            role = topic_roles.get(ch.topic)
            if role is not None:
                check_role(role, ch, f.schemas.get(ch.schema_id), str(f.path))
            elif ch.topic == TF_STATIC:
                check_role("tf", ch, f.schemas.get(ch.schema_id), str(f.path))
    for topic in topic_roles:
        if topic not in present:
            known = ", ".join(sorted(present)) or "none"
            damage = [d.text for f in rec.files for d in f.damage]
            hint = f"; the file is damaged: {damage[0]}" if damage else ""
            raise InputError(
                f"topic not found in the log (topics present: {known}{hint})", file=log, where=topic
            )
