"""JointState messages decoded per chunk (logs.bulkcdr), handed back one by one in log order.

The reader calls JointBlocks.prepare with each chunk's messages as it loads the chunk (see
source.ChunkHook); the joint-state and command messages among them whose channel has the
standard JointState definition and whose payload has one of the channel's learned layouts
are decoded together into the JointSamples that Decoders.joint would give them. The pass
then takes each one back (take) when it reaches the message in log order; a message that was
not prepared gives None and is decoded one by one as before. Preparing never raises and never
reads ahead: where a message would fail (bad definition, malformed payload, names that do not
fit the arrays) it is left to the one-by-one path, which reports it exactly as before.
Imports logs.bulkcdr, logs.decode, logs.fastcdr, logs.source.
"""

from __future__ import annotations

from .bulkcdr import JointBlock, JointLayout, decode_block, learn_layout
from .decode import JOINT_STATE, Decoders, JointSample
from .fastcdr import JointStateDecoder
from .source import RawMessage

#: layouts kept per channel (a channel alternating between a few name lists keeps them all)
KEPT_LAYOUTS = 4
#: new layouts learned per channel and chunk at most (the rest of the chunk goes one by one)
NEW_LAYOUTS = 4

Channel = tuple[int, int]  # (file index, channel id)
MessageKey = tuple[int, int, int, bytes]  # (file index, channel id, log time [ns], payload)


class JointBlocks:
    """The JointSamples of prepared, not yet taken messages, and the layouts per channel.

    roles: topic -> role (only "joint" and "command" channels are prepared).
    """

    def __init__(self, dec: Decoders, roles: dict[str, str]) -> None:
        self.dec, self.roles = dec, roles
        self.layouts: dict[Channel, list[JointLayout]] = {}
        self.ready: dict[MessageKey, JointSample] = {}
        self._signed: dict[Channel, bool | None] = {}  # the fast decoder's stamp sign; None: not bulk

    def prepare(self, msgs: list[RawMessage]) -> None:
        """Decode the chunk's JointState messages that fit a layout (see the module doc)."""
        by_channel: dict[Channel, list[RawMessage]] = {}
        for m in msgs:
            key = (m.file_index, m.channel.id)
            signed = self._signed[key] if key in self._signed else self._learn_channel(key, m)
            if signed is not None:
                by_channel.setdefault(key, []).append(m)
        for key, group in by_channel.items():
            self._prepare_channel(key, group)

    def take(self, msg: RawMessage) -> JointSample | None:
        """The prepared JointSample of msg (removed), or None: decode it one by one."""
        if not self.ready:
            return None
        return self.ready.pop((msg.file_index, msg.channel.id, msg.log_time, msg.data), None)

    def _learn_channel(self, key: Channel, m: RawMessage) -> bool | None:
        """Whether a channel is decoded in bulk: its stamp signedness, or None (one by one)."""
        signed = None
        role = self.roles.get(m.channel.topic)
        schema = m.schema.name if m.schema is not None else ""
        if role in ("joint", "command") and m.channel.message_encoding == "cdr" and schema == JOINT_STATE:
            try:
                fast = self.dec.fast_decoder(m)
            except Exception:  # noqa: BLE001 - a bad definition: the one-by-one path reports it
                fast = None
            if isinstance(fast, JointStateDecoder):
                signed = fast.signed_sec
        self._signed[key] = signed
        return signed

    def _prepare_channel(self, key: Channel, group: list[RawMessage]) -> None:
        command = self.roles.get(group[0].channel.topic) == "command"
        known = self.layouts.setdefault(key, [])
        for layout in list(known):
            group = self._decode(group, layout)
            if not group:
                return
        signed = self._signed[key]
        assert signed is not None
        for _ in range(NEW_LAYOUTS):
            learned = learn_layout(group[0].data, signed)
            if learned is None or not fits(learned, command):
                group = group[1:]  # left to the one-by-one path (which reports the problem)
            else:
                known.insert(0, learned)
                del known[KEPT_LAYOUTS:]
                group = self._decode(group, learned)
            if not group:
                return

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
        names = block.layout.names
        has_velocity = block.layout.counts[1] > 0
        for k, i in enumerate(block.rows):
            m = group[i]
            stamp = block.stamps[k]
            self.ready[(m.file_index, m.channel.id, m.log_time, m.data)] = JointSample(
                stamp if stamp > 0 else m.log_time,  # decode.header_stamp: zero stamp -> log time
                names,
                block.position[k],
                block.velocity[k] if has_velocity else None,
            )


def fits(layout: JointLayout, command: bool) -> bool:
    """True when Decoders.joint accepts a message of this layout (the checks of _joint_sample):
    as many positions as names (a command may have none), velocities none or as many, no
    name twice."""
    n, (n_pos, n_vel, _) = len(layout.names), layout.counts
    if n_pos != n and not (command and n_pos == 0):
        return False
    return n_vel in (0, n) and len(set(layout.names)) == n
