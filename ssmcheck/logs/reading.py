"""One pass over a recording's messages: decode, normalise, assemble cycles (CONTRACT §3).

MessagePass.run reads the whole recording; run_window reads one window of log time (see
logs.windowing) and fills its WindowReport. Either fills the recording's RecordingInfo.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

import numpy as np

from ..config import CellConfig
from ..errors import SsmcheckError
from .assembler import CycleAssembler, Sample
from .decode import Decoders, StaticTransform
from .frames import FrameTree, urdf_frames
from .joint_blocks import JointBlocks
from .normalise import CloudProcessor, JointMapper
from .pointcloud import decode_cloud
from .source import Damage, McapFile, RawMessage
from .state_gate import StateGate
from .storage import merged_messages
from .types import Cycle, Interval
from .windowing import WindowReport, time_before, window_messages

if TYPE_CHECKING:
    from .recording import Recording

TF_STATIC = "/tf_static"


def roles(cfg: CellConfig) -> dict[str, str]:
    """The role of each configured topic: joint, command, cloud, scaling."""
    t = cfg.topics
    roles = {t.joint_states: "joint", t.human_cloud: "cloud"}
    if t.joint_command:
        roles[t.joint_command] = "command"
    if t.scaling:
        roles[t.scaling] = "scaling"
    return roles


class MessagePass:
    """One pass over a recording's messages."""

    def __init__(self, rec: Recording) -> None:
        self.rec, self.cfg, self.info = rec, rec.cfg, rec.info
        self.dec = Decoders(rec._file_names, self.cfg.topics.command_joints)
        t = self.cfg.topics
        self.roles = roles(self.cfg)
        self.blocks = JointBlocks(self.dec, self.roles)  # joint states decoded per chunk
        self.states = JointMapper(self.cfg, rec.joint_names, t.joint_states, partial=True)
        self.commands = JointMapper(self.cfg, rec.joint_names, t.joint_command or "")
        robot, from_positions = self.cfg.robot, self.cfg.safety.velocity_from_positions
        self.gate = StateGate(
            rec.joint_names,
            rec.limits,
            rec.continuous,
            robot.fixed_joints,
            robot.joint_map,
            t.joint_states,
            from_positions,
        )
        self.asm = CycleAssembler(
            self.cfg.safety,
            rec.continuous,
            t.joint_command is not None,
            t.scaling is not None,
            t.joint_states,
            t.joint_command or "",
            rec.joint_names,
            rec.link_poses,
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
        self.clouds = self._cloud_processor(tree)
        try:
            for msg in merged_messages(self.rec.files, list(self.roles), self.damage, self.blocks.prepare):
                self._take(msg)
                yield from self._count(self.asm.ready(msg.log_time))
        except SsmcheckError:
            # a bad message mid-log: the clouds read before it are still cycles (nothing lost
            # from what was readable); then the error stands
            yield from self._count(self.asm.flush())
            self._finish(tree)
            raise
        for g in self.gate.finish():  # the last state of a velocity taken from positions
            self.asm.add_state(Sample(g.state.stamp_ns, g.state.q, g.state.qd, g.joints), g.state.stamp_ns)
        yield from self._count(self.asm.flush())
        self._finish(tree)
        if self.states.unseen() and self.info.topics.get(self.cfg.topics.joint_states):
            raise self.states.missing_error(self.rec._file_names[0])

    def run_window(self, lo: int | None, hi: int | None) -> Iterator[Cycle]:
        """The cycles emitted while reading messages with log time in [lo, hi) (see Recording)."""
        rep = self.report
        assert rep is not None
        tree = self._frame_tree()
        self.clouds = self._cloud_processor(tree)
        start = None if lo is None else lo - (self.rec.margin_ns or 0)
        self.counting = lo is None
        marks = (len(self.asm.gaps), self.asm.out_of_order)
        f = self.rec.files[0]
        assert isinstance(f, McapFile)  # windowable()
        damage = self.damage.setdefault(f.index, [])
        for msg in window_messages(f, list(self.roles), damage, start, self.blocks.prepare):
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

    def _cloud_processor(self, tree: FrameTree) -> CloudProcessor:
        rec = self.rec
        return CloudProcessor(self.cfg, tree, rec.base_frame, self.cfg.topics.human_cloud, rec.link_poses)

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
        rep.limit_excesses = self.gate.excesses()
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
        for t in urdf_frames(self.cfg, self.rec.base_frame):  # /tf_static and [cloud] may override
            tree.add(t, "URDF")
        if any(ch.topic == TF_STATIC for f in self.rec.files for ch in f.channels.values()):
            for msg in merged_messages(self.rec.files, [TF_STATIC], {}):
                for t in self.dec.transforms(msg):
                    tree.add(t, TF_STATIC, self.dec.file(msg))  # names the file in a changed-pose error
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
            js = self.blocks.take(msg)  # decoded with its chunk, or None: decode it now
            if js is None:
                js = self.dec.joint(msg, command=role == "command")
            stamp = js.stamp_ns
            if self.floor is not None:  # reading a window (see _behind_floor)
                self._behind_floor(stamp, self.asm.max_state_age + self.asm.max_command_age)
            if role == "joint":
                s = self.states.map(js, file)
                self.info.has_measured_velocity |= self.counting and s.velocity is not None
                log = (js.names, js.position)
                for g in self.gate.add(s.stamp_ns, s.values, s.velocity, log, file, s.joints):
                    state = Sample(g.state.stamp_ns, g.state.q, g.state.qd, g.joints)
                    self.asm.add_state(state, msg.log_time)  # through the motion plausibility gate
            else:
                s = self.commands.map(js, file)
                self.asm.add_command(Sample(stamp, s.values, s.velocity), msg.log_time)
        if self.counting:
            self._stat(msg, stamp)

    def _stat(self, msg: RawMessage, stamp: int) -> None:
        info = self.info
        # min / max spelled out: the same values (an equal stamp keeps the one held), no calls
        if info.first_ns is None or stamp < info.first_ns:
            info.first_ns = stamp
        if info.last_ns is None or stamp > info.last_ns:
            info.last_ns = stamp
        off = stamp - msg.log_time
        if self.off_min is None or off < self.off_min:
            self.off_min = off
        if self.off_max is None or off > self.off_max:
            self.off_max = off
        topic = msg.channel.topic
        st = info.topics.get(topic)
        if st is None:
            st = info.topics[topic] = {
                "role": self.roles[topic],
                "schema": msg.schema.name if msg.schema else "",
                "encoding": msg.channel.message_encoding,
                "count": 0,
                "first_ns": stamp,
                "last_ns": stamp,
            }
        st["count"] += 1
        if stamp < st["first_ns"]:
            st["first_ns"] = stamp
        if stamp > st["last_ns"]:
            st["last_ns"] = stamp

    def _finish(self, tree: FrameTree) -> None:
        info = self.info
        for st in info.topics.values():
            span = (st["last_ns"] - st["first_ns"]) / 1e9
            st["rate_hz"] = (st["count"] - 1) / span if span > 0 else None
        gaps = list(self.asm.gaps) + self.asm.edge_gaps(info.first_ns, info.last_ns)
        gaps += self._damage_gaps()
        info.gaps = sorted(gaps, key=lambda g: (g.start_ns, g.end_ns))
        info.before_first_cloud_ns = time_before(info.first_ns, self.asm.first_cloud)
        notes = self.states.notes + self.commands.notes + self.clouds.notes + tree.notes
        info.limit_excesses = self.gate.excesses()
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
