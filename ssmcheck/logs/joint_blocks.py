"""Joint states and commands decoded per chunk (logs.bulkcdr), handed back in log order.

The reader calls JointBlocks.prepare with each chunk's messages as it loads the chunk (see
source.ChunkHook); the joint-state and command messages among them whose channel has the
standard JointState definition (or, commands, the standard Float64MultiArray one) and whose
payload has one of the channel's learned layouts are decoded together into the JointSamples
that Decoders.joint would give them. The pass
then takes each one back (take) when it reaches the message in log order; a message that was
not prepared gives None and is decoded one by one as before. Preparing never raises and never
reads ahead: where a message would fail (bad definition, malformed payload, names that do not
fit the arrays) it is left to the one-by-one path, which reports it exactly as before.
Imports logs.bulkcdr, logs.decode, logs.fastcdr, logs.source.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .bulkcdr import JointBlock, JointLayout, decode_block, learn_array_layout, learn_layout
from .decode import FLOAT64_ARRAY, JOINT_STATE, Decoders, JointSample
from .fastcdr import JointStateDecoder
from .fastcdr_shapes import FLOAT64_ARRAY_SHAPE, wire_shape
from .source import RawMessage

#: layouts kept per channel (a channel alternating between a few name lists keeps them all)
KEPT_LAYOUTS = 4
#: new layouts learned per channel and chunk at most (the rest of the chunk goes one by one)
NEW_LAYOUTS = 4

Channel = tuple[int, int]  # (file index, channel id)
MessageKey = tuple[int, int, int, bytes]  # (file index, channel id, log time [ns], payload)


class Kind(NamedTuple):
    """How a channel is decoded in bulk: a command (True) or a joint state; a Float64MultiArray
    (True) or a JointState, then with its stamp's signedness."""

    command: bool
    array: bool
    signed_sec: bool | None


class JointBlocks:
    """The JointSamples of prepared, not yet taken messages, and the layouts per channel.

    roles: topic -> role (only "joint" and "command" channels are prepared).
    """

    def __init__(self, dec: Decoders, roles: dict[str, str]) -> None:
        self.dec, self.roles = dec, roles
        self.layouts: dict[Channel, list[JointLayout]] = {}
        self.ready: dict[MessageKey, JointSample] = {}
        self._kinds: dict[Channel, Kind | None] = {}  # None: decoded one by one

    def prepare(self, msgs: list[RawMessage]) -> None:
        """Decode the chunk's JointState messages that fit a layout (see the module doc)."""
        by_channel: dict[Channel, list[RawMessage]] = {}
        for m in msgs:
            key = (m.file_index, m.channel.id)
            kind = self._kinds[key] if key in self._kinds else self._learn_channel(key, m)
            if kind is not None:
                by_channel.setdefault(key, []).append(m)
        for key, group in by_channel.items():
            self._prepare_channel(key, group)

    def take(self, msg: RawMessage) -> JointSample | None:
        """The prepared JointSample of msg (removed), or None: decode it one by one."""
        if not self.ready:
            return None
        return self.ready.pop((msg.file_index, msg.channel.id, msg.log_time, msg.data), None)

    def _learn_channel(self, key: Channel, m: RawMessage) -> Kind | None:
        """How a channel is decoded in bulk, or None (one by one)."""
        self._kinds[key] = kind = self._kind(m)
        return kind

    def _kind(self, m: RawMessage) -> Kind | None:
        role = self.roles.get(m.channel.topic)
        if role not in ("joint", "command") or m.channel.message_encoding != "cdr" or m.schema is None:
            return None
        try:
            fast = self.dec.fast_decoder(m)  # the definition parses (else reported one by one)
        except Exception:  # noqa: BLE001
            return None
        if m.schema.name == JOINT_STATE and isinstance(fast, JointStateDecoder):
            return Kind(role == "command", False, fast.signed_sec)
        if (
            m.schema.name == FLOAT64_ARRAY
            and role == "command"
            and wire_shape(m.schema.name, m.schema.data.decode(errors="replace")) == FLOAT64_ARRAY_SHAPE
        ):
            return Kind(True, True, None)
        return None

    def _prepare_channel(self, key: Channel, group: list[RawMessage]) -> None:
        kind = self._kinds[key]
        assert kind is not None
        known = self.layouts.setdefault(key, [])
        for layout in list(known):
            group = self._decode(group, layout)
            if not group:
                return
        for _ in range(NEW_LAYOUTS):
            learned = self._learn(group[0], kind)
            if learned is None:
                group = group[1:]  # left to the one-by-one path (which reports the problem)
            else:
                known.insert(0, learned)
                del known[KEPT_LAYOUTS:]
                group = self._decode(group, learned)
            if not group:
                return

    def _learn(self, m: RawMessage, kind: Kind) -> JointLayout | None:
        """The layout of m's payload when every message of it is accepted by Decoders.joint."""
        if not kind.array:
            layout = learn_layout(m.data, bool(kind.signed_sec))
            return layout if layout is not None and fits(layout, kind.command) else None
        names = self.dec.command_joints
        layout = learn_array_layout(m.data)
        if layout is None or names is None or layout.counts != (len(names),) or len(set(names)) != len(names):
            return None
        try:  # the dynamic decoder (Decoders.joint's) reads the same values there
            data = np.asarray(self.dec.cdr(m).data, dtype=np.float64)
        except Exception:  # noqa: BLE001 - reported by the one-by-one path
            return None
        ((offset, count),) = layout.arrays
        return layout if data.tobytes() == m.data[offset : offset + 8 * count] else None

    def _decode(self, group: list[RawMessage], layout: JointLayout) -> list[RawMessage]:
        """Prepare the messages of `group` that have `layout`; returns the others."""
        block = decode_block([m.data for m in group], layout)
        if not block.rows:
            return group
        self._store(group, block)
        if len(block.rows) == len(group):
            return []
        taken = set(block.rows)
        return [m for i, m in enumerate(group) if i not in taken]

    def _store(self, group: list[RawMessage], block: JointBlock) -> None:
        if block.layout.signed_sec is None:  # Float64MultiArray: velocities of command_joints
            self._store_array(group, block)
            return
        names = block.layout.names
        position, velocity = block.values[0], block.values[1]
        has_velocity = block.layout.counts[1] > 0
        for k, i in enumerate(block.rows):
            m = group[i]
            stamp = block.stamps[k]
            self.ready[(m.file_index, m.channel.id, m.log_time, m.data)] = JointSample(
                stamp if stamp > 0 else m.log_time,  # decode.header_stamp: zero stamp -> log time
                names,
                position[k],
                velocity[k] if has_velocity else None,
            )

    def _store_array(self, group: list[RawMessage], block: JointBlock) -> None:
        assert self.dec.command_joints is not None
        names = tuple(self.dec.command_joints)
        (data,) = block.values
        empty = np.zeros((len(block.rows), 0))  # no positions
        for k, i in enumerate(block.rows):
            m = group[i]  # no header: stamped with the log time
            key = (m.file_index, m.channel.id, m.log_time, m.data)
            self.ready[key] = JointSample(m.log_time, names, empty[k], data[k])


def fits(layout: JointLayout, command: bool) -> bool:
    """True when Decoders.joint accepts a message of this layout (the checks of _joint_sample):
    as many positions as names (a command may have none), velocities none or as many, no
    name twice."""
    n, (n_pos, n_vel, _) = len(layout.names), layout.counts
    if n_pos != n and not (command and n_pos == 0):
        return False
    return n_vel in (0, n) and len(set(layout.names)) == n
