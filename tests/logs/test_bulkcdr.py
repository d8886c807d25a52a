"""JointState decoded in bulk (logs.bulkcdr, logs.joint_blocks) against the one-by-one decoders.

- A block of payloads written by mcap_ros2.writer decodes, where it has the learned layout,
  to exactly mcap-ros2-support's dynamic decoder's stamps and values (NaN, inf, -0.0 as bits),
  and where it does not, the payload really differs outside the stamp and the values.
- JointBlocks.prepare + take gives exactly the JointSample of Decoders.joint for every message
  it prepares (random stamp bytes: zero and negative stamps give the log time), and leaves to
  the one-by-one path every message that does not fit: other layouts beyond the learned ones,
  truncated and corrupted payloads, big-endian payloads, non-standard definitions, names that
  do not fit the arrays (which Decoders.joint then reports).
- Float64MultiArray commands likewise (random dimensions shift the data's alignment); those
  Decoders.joint refuses (no or wrong `[topics] command_joints`) or of another definition
  are never prepared.
- A whole log reads to the same cycles and RecordingInfo with and without the bulk path.
"""

from __future__ import annotations

import dataclasses
import io

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ssmcheck.errors import InputError
from ssmcheck.logs import bulkcdr, open_recording
from ssmcheck.logs.decode import Decoders, JointSample
from ssmcheck.logs.joint_blocks import NEW_LAYOUTS, JointBlocks, fits
from ssmcheck.logs.reading import MessagePass

from .logwriter import PANDA, Spec, cell, write_log
from .test_fastcdr import (
    EXTRA_FIELD_DEF,
    JS,
    PROP,
    TOPIC,
    big_endian,
    bits,
    dynamic,
    floats,
    texts,
    with_payload,
)
from .test_fastcdr import written as written_with

# ------------------------------------------------------------------------------ strategies


@st.composite
def layouts(draw) -> dict:
    """What fixes a payload's layout: frame_id, names and array lengths (mostly ones that fit:
    as many positions as names, or none; velocities none or as many)."""
    names = draw(st.lists(texts, max_size=8))
    n = len(names)
    if draw(st.integers(0, 4)):
        counts = (draw(st.sampled_from([n, 0])), draw(st.sampled_from([0, n])), draw(st.integers(0, 3)))
    else:  # anything, mostly names that do not fit the arrays
        counts = tuple(draw(st.integers(0, 9)) for _ in range(3))
    return {"frame_id": draw(texts), "name": names, "counts": counts}


@st.composite
def message_of(draw, layout: dict) -> dict:
    stamp = {"sec": draw(st.integers(0, 2**31 - 1)), "nanosec": draw(st.integers(0, 2**32 - 1))}
    arrays = {
        key: draw(st.lists(floats, min_size=n, max_size=n))
        for key, n in zip(("position", "velocity", "effort"), layout["counts"], strict=True)
    }
    return {
        "header": {"stamp": stamp, "frame_id": layout["frame_id"]},
        "name": list(layout["name"]),
        **arrays,
    }


@st.composite
def blocks(draw) -> list[dict]:
    """One channel's messages in a chunk: most with the first one's layout, some with others."""
    first = draw(layouts())
    others = draw(st.lists(layouts(), max_size=3))
    if draw(st.booleans()):  # same payload length, other skeleton bytes
        others.append(sibling(first, draw(st.sampled_from("xyz"))))
    out = []
    for _ in range(draw(st.integers(1, 14))):
        pick = first if not others or draw(st.integers(0, 3)) else draw(st.sampled_from(others))
        out.append(draw(message_of(pick)))
    return out


def sibling(layout: dict, char: str) -> dict:
    """The layout with frame_id and names of the same UTF-8 lengths made of `char`."""
    frame_id = char * len(layout["frame_id"].encode())
    return {**layout, "frame_id": frame_id, "name": [char * len(n.encode()) for n in layout["name"]]}


def written(messages: list[dict]):
    return written_with(JS, messages)


def same_structure(a: dict, b: dict) -> bool:
    """Same frame_id, names and array lengths: the writer then writes the same skeleton."""
    keys = ("position", "velocity", "effort")
    return (a["header"]["frame_id"], a["name"], [len(a[k]) for k in keys]) == (
        b["header"]["frame_id"],
        b["name"],
        [len(b[k]) for k in keys],
    )


def assert_same_sample(got: JointSample, ref: JointSample) -> None:
    assert got.stamp_ns == ref.stamp_ns and type(got.stamp_ns) is int
    assert got.names == ref.names
    assert got.position.dtype == np.float64 and got.position.shape == ref.position.shape
    assert bits(got.position) == bits(ref.position)
    assert (got.velocity is None) == (ref.velocity is None)
    if ref.velocity is not None:
        assert got.velocity.dtype == np.float64 and bits(got.velocity) == bits(ref.velocity)


def one_by_one(msg, role: str) -> JointSample | None:
    """Decoders.joint of a fresh decoder (None: it raises InputError naming file and topic)."""
    try:
        return Decoders(["f.mcap"]).joint(msg, command=role == "command")
    except InputError as exc:
        assert exc.file == "f.mcap" and exc.where == msg.channel.topic
        return None


# ------------------------------------------------------------------------------ bulkcdr


@pytest.mark.req("SSM-REQ-050")
@PROP
@given(block=blocks(), signed=st.booleans())
def test_block_decodes_exactly_as_the_dynamic_decoder(block, signed):
    msgs = written(block)
    layout = bulkcdr.learn_layout(msgs[0].data, signed)
    assert layout is not None
    got = bulkcdr.decode_block([m.data for m in msgs], layout)
    assert got.rows[:1] == [0]  # the learned payload has its own layout: the test can fail
    for k, i in enumerate(got.rows):
        slow = dynamic(msgs[i])
        # seconds drawn in [0, 2**31): int32 and uint32 read them alike
        assert got.stamps[k] == slow.header.stamp.sec * 1_000_000_000 + slow.header.stamp.nanosec
        assert (layout.frame_id, list(layout.names)) == (slow.header.frame_id, slow.name)
        for key, column in zip(("position", "velocity", "effort"), got.values, strict=True):
            values = column[k]
            assert values.dtype == np.float64 and bits(values) == bits(getattr(slow, key))
    for i, m in enumerate(block):
        # exactly the payloads written with the first one's structure have its layout
        assert (i in got.rows) == same_structure(m, block[0])


def test_block_stamp_sign_follows_the_definition():
    (msg,) = written([{"header": {"stamp": {"sec": 1, "nanosec": 5}, "frame_id": ""}, "name": [],
                       "position": [], "velocity": [], "effort": []}])  # fmt: skip
    raw = msg.data[:4] + b"\xff\xff\xff\xff" + msg.data[8:]  # sec = -1 (int32) or 2**32 - 1 (uint32)
    for signed, sec in ((True, -1), (False, 2**32 - 1)):
        layout = bulkcdr.learn_layout(raw, signed)
        assert bulkcdr.decode_block([raw], layout).stamps == [sec * 1_000_000_000 + 5]


def test_learn_layout_rejects_big_endian_and_truncated_payloads():
    m = {"header": {"stamp": {"sec": 1, "nanosec": 2}, "frame_id": "b"}, "name": ["a"], "position": [1.0],
         "velocity": [], "effort": []}  # fmt: skip
    assert bulkcdr.learn_layout(big_endian(JS, m), True) is None
    (msg,) = written([m])
    assert bulkcdr.learn_layout(msg.data[:-9], True) is None
    assert bulkcdr.learn_layout(msg.data, True) is not None


# ------------------------------------------------------------------------------ joint_blocks


@pytest.mark.req("SSM-REQ-050")
@PROP
@given(block=blocks(), role=st.sampled_from(["joint", "command"]), data=st.data())
def test_prepared_samples_equal_the_one_by_one_decoder(block, role, data):
    msgs = written(block)
    # any 8 bytes are a stamp: zero or negative ones give the log time
    stamp_bytes = st.sampled_from([b"\0" * 8, b"\xff" * 8, b"\0\0\0\x80\0\0\0\0"]) | st.binary(
        min_size=8, max_size=8
    )
    msgs = [with_payload(m, m.data[:4] + data.draw(stamp_bytes) + m.data[12:]) for m in msgs]
    blocks_ = JointBlocks(Decoders(["f.mcap"]), {TOPIC[JS]: role})
    blocks_.prepare(msgs)
    for i, m in enumerate(msgs):
        got, ref = blocks_.take(m), one_by_one(m, role)
        if ref is None:  # the one-by-one path reports it: never prepared
            assert got is None
            continue
        if same_structure(block[i], block[0]):  # the first layout fits (ref decoded): prepared
            assert got is not None
        if got is not None:
            assert_same_sample(got, ref)
        assert blocks_.take(m) is None  # taken once
    assert not blocks_.ready


def _named(names: list[str], k: int = 0) -> dict:
    return {"header": {"stamp": {"sec": 10 + k, "nanosec": 0}, "frame_id": "base"}, "name": names,
            "position": [0.1 * k] * len(names), "velocity": [], "effort": []}  # fmt: skip


def test_layouts_beyond_the_learned_ones_are_decoded_one_by_one():
    # names of one length: same payload length, other skeleton bytes
    msgs = written([_named([f"j{i}"], i) for i in range(NEW_LAYOUTS + 2)] + [_named(["j0"], 9)])
    blocks_ = JointBlocks(Decoders(["f.mcap"]), {TOPIC[JS]: "joint"})
    blocks_.prepare(msgs)
    got = [blocks_.take(m) for m in msgs]
    assert [g is not None for g in got] == [True] * NEW_LAYOUTS + [False, False, True]
    for m, g in zip(msgs, got, strict=True):
        if g is not None:
            assert_same_sample(g, one_by_one(m, "joint"))
    # the next chunk: learned layouts are kept, the new ones learned
    more = written([_named([f"j{i}"], i) for i in range(NEW_LAYOUTS + 2)])
    blocks_.prepare(more)
    assert all(blocks_.take(m) is not None for m in more)


@pytest.mark.req("SSM-REQ-050")
@PROP
@given(data=st.data())
def test_damaged_payloads_are_left_to_the_one_by_one_path(data):
    template = data.draw(layouts().filter(lambda lay: fits_layout(lay)))
    block = [data.draw(message_of(template)) for _ in range(4)]
    msgs = written(block)
    raw = bytearray(msgs[1].data)
    if data.draw(st.booleans()):
        raw = raw[: data.draw(st.integers(0, len(raw) - 1))]  # truncated
    else:  # a bit flipped outside the stamp and the values: the skeleton
        layout = bulkcdr.learn_layout(msgs[0].data, True)
        assert layout is not None
        lo, hi = data.draw(st.sampled_from(layout.segments))
        raw[data.draw(st.integers(lo, hi - 1))] ^= 1 << data.draw(st.integers(0, 7))
    msgs[1] = with_payload(msgs[1], bytes(raw))
    blocks_ = JointBlocks(Decoders(["f.mcap"]), {TOPIC[JS]: "joint"})
    blocks_.prepare(msgs)
    assert blocks_.take(msgs[0]) is not None and blocks_.take(msgs[2]) is not None
    got, ref = blocks_.take(msgs[1]), one_by_one(msgs[1], "joint")
    if got is not None:  # the damaged payload parsed to a layout of its own: then exactly
        assert ref is not None
        assert_same_sample(got, ref)


def fits_layout(lay: dict) -> bool:
    n, (n_pos, n_vel, _) = len(lay["name"]), lay["counts"]
    return n_pos == n and n_vel in (0, n) and len(set(lay["name"])) == n


def test_names_that_do_not_fit_are_reported_by_the_one_by_one_path():
    cases = {
        "duplicate joint names in one message: a": _named(["a", "a"]),
        "2 joint names but 1 positions": {**_named(["a", "b"]), "position": [1.0]},
        "1 joint names but 2 velocities": {**_named(["a"]), "velocity": [1.0, 2.0]},
    }
    for cause, m in cases.items():
        msgs = written([m, m])
        blocks_ = JointBlocks(Decoders(["f.mcap"]), {TOPIC[JS]: "joint"})
        blocks_.prepare(msgs)
        assert not blocks_.ready
        with pytest.raises(InputError, match=cause):
            Decoders(["f.mcap"]).joint(msgs[0])
    # a command may have no positions: that fits (commands only)
    cmd = written([{**_named(["a", "b"]), "position": [], "velocity": [1.0, 2.0]}] * 2)
    lay = bulkcdr.learn_layout(cmd[0].data, True)
    assert fits(lay, command=True) and not fits(lay, command=False)


def test_big_endian_and_non_standard_channels_are_not_prepared():
    m = _named(["a", "b"])
    (template,) = written([m])
    be = [with_payload(template, big_endian(JS, m))] * 3
    other = written_with(JS, [m, m], EXTRA_FIELD_DEF)  # a definition with an extra field
    for msgs in (be, other):
        blocks_ = JointBlocks(Decoders(["f.mcap"]), {TOPIC[JS]: "joint"})
        blocks_.prepare(msgs)
        assert not blocks_.ready and blocks_.take(msgs[0]) is None
        assert one_by_one(msgs[0], "joint") is not None
    # a topic that is no joint state nor command (here: unknown to the pass) is not prepared
    blocks_ = JointBlocks(Decoders(["f.mcap"]), {})
    blocks_.prepare(written([m, m]))
    assert not blocks_.ready


# ------------------------------------------------------------------------------ whole logs


def _digest(rec) -> tuple[list, str]:
    cycles = []
    for c in rec.cycles():
        cycles.append(
            [
                v.tobytes() + str(v.shape).encode() if isinstance(v, np.ndarray) else repr(v)
                for v in dataclasses.astuple(c)
            ]
        )
    return cycles, repr(rec.info)


@pytest.mark.req("SSM-REQ-050")
@pytest.mark.parametrize("velocity", [True, False])
def test_a_log_reads_the_same_with_and_without_bulk_decoding(tmp_path, monkeypatch, velocity):
    path = write_log(tmp_path / "a.mcap", Spec(duration=2.0, velocity=velocity, nan_state_at=1.0))
    cfg = cell()
    taken = []
    real_take = JointBlocks.take

    def counting_take(self, msg):
        got = real_take(self, msg)
        taken.append(got is not None)
        return got

    monkeypatch.setattr(JointBlocks, "take", counting_take)
    bulk = _digest(open_recording([path], cfg, PANDA, [False] * 7))
    assert taken and all(taken)  # every joint state and command came in bulk: the test can fail
    monkeypatch.setattr(MessagePass, "__init__", _without_bulk(MessagePass.__init__))
    taken.clear()
    single = _digest(open_recording([path], cfg, PANDA, [False] * 7))
    assert taken and not any(taken)
    assert bulk == single


def _without_bulk(init):
    def wrapped(self, rec):
        init(self, rec)
        self.blocks.prepare = lambda msgs: None  # nothing prepared: every message one by one

    return wrapped


# ------------------------------------------------------------------------------ Float64MultiArray

ARRAY = "std_msgs/msg/Float64MultiArray"
COMMAND_JOINTS = ["c", "b", "a"]
dimensions = st.fixed_dictionaries(
    {"label": texts, "size": st.integers(0, 2**32 - 1), "stride": st.integers(0, 9)}
)


@st.composite
def array_messages(draw) -> dict:
    """A Float64MultiArray: random dimensions (labels shift the data's alignment), mostly as
    many values as COMMAND_JOINTS."""
    n = len(COMMAND_JOINTS) if draw(st.integers(0, 3)) else draw(st.integers(0, 5))
    dims = draw(st.lists(dimensions, max_size=2))
    layout = {"dim": dims, "data_offset": draw(st.integers(0, 2**32 - 1))}
    return {"layout": layout, "data": draw(st.lists(floats, min_size=n, max_size=n))}


def written_arrays(messages: list[dict]):
    from mcap.reader import make_reader
    from mcap_ros2.writer import Writer

    from ssmcheck.logs.source import RawMessage

    from .test_command_types import FLOAT64_ARRAY_DEF

    buf = io.BytesIO()
    w = Writer(buf)
    schema = w.register_msgdef(ARRAY, FLOAT64_ARRAY_DEF)
    for i, m in enumerate(messages):
        w.write_message("/joint_command", schema, m, log_time=i + 1, publish_time=i + 1)
    w.finish()
    buf.seek(0)
    return [RawMessage(m.log_time, ch, s, m.data, 0) for s, ch, m in make_reader(buf).iter_messages()]


@pytest.mark.req("SSM-REQ-063")
@PROP
@given(first=array_messages(), more=st.lists(array_messages(), max_size=8), data=st.data())
def test_prepared_array_commands_equal_the_one_by_one_decoder(first, more, data):
    block = [first] + [
        {"layout": first["layout"], "data": data.draw(st.lists(floats, min_size=len(first["data"]),
                                                                max_size=len(first["data"])))}
        if data.draw(st.booleans()) else m
        for m in more
    ]  # fmt: skip
    msgs = written_arrays(block)
    blocks_ = JointBlocks(Decoders(["f.mcap"], COMMAND_JOINTS), {"/joint_command": "command"})
    blocks_.prepare(msgs)
    for i, m in enumerate(msgs):
        got = blocks_.take(m)
        try:
            ref = Decoders(["f.mcap"], COMMAND_JOINTS).joint(m, command=True)
        except InputError as exc:  # as many values as command_joints, or reported
            assert got is None and exc.where == "/joint_command"
            continue
        if block[i]["layout"] == first["layout"] and len(block[i]["data"]) == len(first["data"]):
            assert got is not None  # the first layout: prepared (the test can fail)
        if got is not None:
            assert_same_sample(got, ref)
    assert not blocks_.ready


def test_array_commands_without_command_joints_or_with_other_definitions_are_not_prepared():
    m = {"layout": {"dim": [], "data_offset": 0}, "data": [1.0, 2.0, 3.0]}
    msgs = written_arrays([m, m])
    for joints in (None, ["a", "a", "b"], ["a", "b"]):  # missing, duplicate, too few
        blocks_ = JointBlocks(Decoders(["f.mcap"], joints), {"/joint_command": "command"})
        blocks_.prepare(msgs)
        assert not blocks_.ready
        with pytest.raises(InputError):
            Decoders(["f.mcap"], joints).joint(msgs[0], command=True)
    # as joint states (not a command role) or with a definition of another structure: not in bulk
    blocks_ = JointBlocks(Decoders(["f.mcap"], COMMAND_JOINTS), {"/joint_command": "joint"})
    blocks_.prepare(msgs)
    assert not blocks_.ready
    other = [
        m._replace(schema=dataclasses.replace(m.schema, data=m.schema.data + b"\nuint8 extra")) for m in msgs
    ]
    blocks_ = JointBlocks(Decoders(["f.mcap"], COMMAND_JOINTS), {"/joint_command": "command"})
    blocks_.prepare(other)
    assert not blocks_.ready
    ok = JointBlocks(Decoders(["f.mcap"], COMMAND_JOINTS), {"/joint_command": "command"})
    ok.prepare(msgs)
    assert len(ok.ready) == 2  # the standard one is: the test can fail


def test_prepared_arrays_are_writeable_copies_of_their_own():
    (msg,) = written([_named(["a", "b"], 1)])  # one payload: its columns are contiguous slices
    blocks_ = JointBlocks(Decoders(["f.mcap"]), {TOPIC[JS]: "joint"})
    blocks_.prepare([msg])
    got = blocks_.take(msg)
    assert got is not None and got.position.flags.writeable  # as the one-by-one decoder's copy
    got.position[0] = 7.0
    assert bulkcdr.decode_block([msg.data], blocks_.layouts[(0, msg.channel.id)][0]).values[0].tolist() == [
        [0.1, 0.1]
    ]
