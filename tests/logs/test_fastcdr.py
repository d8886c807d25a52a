"""fastcdr against mcap-ros2-support's dynamic decoder, and CloudProcessor against its old form.

- Random JointState / PointCloud2 / Float64 messages written with mcap_ros2.writer (little-endian)
  or mcap-ros2-support's CdrWriter (big-endian) decode to exactly the dynamic decoder's values.
- Truncated and corrupted payloads raise InputError naming file and topic (never IndexError or
  struct.error), or, when still decodable, give exactly the dynamic decoder's values.
- Non-standard definitions and other encapsulations go to the dynamic decoder.
- CloudProcessor.process (lookup table, one matmul) equals the np.unique implementation it replaced.
"""

from __future__ import annotations

import io
import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap_ros2._cdr import CdrWriter, EncapsulationKind
from mcap_ros2._dynamic import _write_complex_type
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.writer import Writer

from ssmcheck.config import transform_matrix
from ssmcheck.errors import InputError
from ssmcheck.logs import fastcdr, fastcdr_shapes
from ssmcheck.logs.decode import Decoders
from ssmcheck.logs.frames import FrameTree
from ssmcheck.logs.normalise import CloudProcessor
from ssmcheck.logs.pointcloud import CloudData
from ssmcheck.logs.source import RawMessage

from .logwriter import FLOAT64_DEF, HEADER, JOINT_STATE_DEF, POINT_CLOUD2_DEF, SEP, cell

JS, PC2, F64 = "sensor_msgs/msg/JointState", "sensor_msgs/msg/PointCloud2", "std_msgs/msg/Float64"
DEFS = {JS: JOINT_STATE_DEF, PC2: POINT_CLOUD2_DEF, F64: FLOAT64_DEF}
TOPIC = {JS: "/joint_states", PC2: "/human/points", F64: "/safety/scaling"}
PROP = settings(
    max_examples=40,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

# ------------------------------------------------------------------------------ strategies

floats = st.floats(allow_nan=True, allow_infinity=True)
texts = st.text(max_size=12)
stamps = st.fixed_dictionaries({"sec": st.integers(0, 2**31 - 1), "nanosec": st.integers(0, 2**32 - 1)})
headers = st.fixed_dictionaries({"stamp": stamps, "frame_id": texts})


@st.composite
def joint_states(draw) -> dict:
    return {
        "header": draw(headers),
        "name": draw(st.lists(texts, max_size=9)),
        "position": draw(st.lists(floats, max_size=9)),
        "velocity": draw(st.lists(floats, max_size=9)),
        "effort": draw(st.lists(floats, max_size=3)),
    }


@st.composite
def joint_state_runs(draw) -> list[dict]:
    """A few messages on one channel; some repeat the previous name list (fastcdr reuses it)."""
    out = draw(st.lists(joint_states(), min_size=1, max_size=4))
    for prev, m in zip(out, out[1:]):
        if draw(st.booleans()):
            m["name"] = list(prev["name"])
    return out


point_fields = st.fixed_dictionaries(
    {
        "name": st.sampled_from(["x", "y", "z", "label", "rgb", ""]) | texts,
        "offset": st.integers(0, 2**32 - 1),
        "datatype": st.integers(0, 255),
        "count": st.integers(0, 2**32 - 1),
    }
)
clouds = st.fixed_dictionaries(
    {
        "header": headers,
        "height": st.integers(0, 2**32 - 1),
        "width": st.integers(0, 2**32 - 1),
        "fields": st.lists(point_fields, max_size=5),
        "is_bigendian": st.booleans(),
        "point_step": st.integers(0, 2**32 - 1),
        "row_step": st.integers(0, 2**32 - 1),
        "data": st.binary(max_size=300),
        "is_dense": st.booleans(),
    }
)
float64s = st.fixed_dictionaries({"data": floats})
MESSAGES = {JS: joint_states(), PC2: clouds, F64: float64s}

# ------------------------------------------------------------------------------ helpers


def written(schema_name: str, messages: list[dict], definition: str | None = None) -> list[RawMessage]:
    """The messages written to an MCAP by mcap_ros2.writer and read back as RawMessages."""
    buf = io.BytesIO()
    w = Writer(buf)
    schema = w.register_msgdef(schema_name, definition or DEFS[schema_name])
    for i, m in enumerate(messages):
        w.write_message(TOPIC[schema_name], schema, m, log_time=i + 1, publish_time=i + 1)
    w.finish()
    buf.seek(0)
    return [
        RawMessage(m.log_time, ch, sch, m.data, 0)
        for sch, ch, m in make_reader(buf, validate_crcs=True).iter_messages()
    ]


def big_endian(schema_name: str, message: dict) -> bytes:
    """message as big-endian CDR (0x00 0x00 header) with mcap-ros2-support's CdrWriter."""
    defs = fastcdr_shapes._msgdefs(schema_name, DEFS[schema_name])
    out = io.BytesIO()
    writer = CdrWriter(out, kind=EncapsulationKind.CDR_BE)
    _write_complex_type(defs[schema_name].msg_name, defs[schema_name].fields, defs, message, writer)
    return out.getvalue()


def with_payload(msg: RawMessage, data: bytes) -> RawMessage:
    return msg._replace(data=data)


def dynamic(msg: RawMessage):
    return DecoderFactory().decoder_for("cdr", msg.schema)(msg.data)


def bits(values) -> bytes:
    return np.asarray(values, dtype=np.float64).tobytes()


def assert_same(fast, slow, schema_name: str) -> None:
    """Every field the dynamic decoder gives, bit for bit (floats compared as bytes: NaN, -0.0)."""
    assert (
        (fast.header.stamp.sec, fast.header.stamp.nanosec, fast.header.frame_id)
        == (slow.header.stamp.sec, slow.header.stamp.nanosec, slow.header.frame_id)
        if schema_name != F64
        else True
    )
    if schema_name == JS:
        assert list(fast.name) == slow.name
        for key in ("position", "velocity", "effort"):
            assert getattr(fast, key).dtype == np.float64
            assert bits(getattr(fast, key)) == bits(getattr(slow, key))
    elif schema_name == PC2:
        assert [tuple(f) for f in fast.fields] == [
            (f.name, f.offset, f.datatype, f.count) for f in slow.fields
        ]
        for key in ("height", "width", "is_bigendian", "point_step", "row_step", "is_dense"):
            assert getattr(fast, key) == getattr(slow, key), key
        assert isinstance(fast.data, memoryview) and bytes(fast.data) == slow.data
    else:
        assert bits([fast.data]) == bits([slow.data])


def decode_checked(msg: RawMessage):
    """Decoders.cdr: InputError naming file and topic, or exactly the dynamic decoder's values."""
    dec = Decoders(["f.mcap"])
    try:
        fast = dec.cdr(msg)
    except InputError as exc:
        assert exc.file == "f.mcap" and exc.where == msg.channel.topic
        return None
    assert_same(fast, dynamic(msg), msg.schema.name)
    return fast


# ------------------------------------------------------------------------------ exact values


@pytest.mark.req("SSM-REQ-050")
@PROP
@given(run=joint_state_runs())
def test_joint_states_exactly_as_dynamic_decoder(run):
    dec = Decoders(["f.mcap"])
    for msg in written(JS, run):
        fast = dec.cdr(msg)
        assert isinstance(fast, fastcdr.JointState)
        assert_same(fast, dynamic(msg), JS)


@pytest.mark.req("SSM-REQ-050")
@PROP
@given(m=clouds)
def test_point_clouds_exactly_as_dynamic_decoder(m):
    (msg,) = written(PC2, [m])
    fast = Decoders(["f.mcap"]).cdr(msg)
    assert isinstance(fast, fastcdr.PointCloud2)
    assert_same(fast, dynamic(msg), PC2)


@PROP
@given(m=float64s)
def test_float64_exactly_as_dynamic_decoder(m):
    (msg,) = written(F64, [m])
    fast = Decoders(["f.mcap"]).cdr(msg)
    assert isinstance(fast, fastcdr.Float64)
    assert_same(fast, dynamic(msg), F64)


@PROP
@given(data=st.data(), schema_name=st.sampled_from([JS, PC2, F64]))
def test_big_endian_exactly_as_dynamic_decoder(data, schema_name):
    m = data.draw(MESSAGES[schema_name])
    (template,) = written(schema_name, [m])
    msg = with_payload(template, big_endian(schema_name, m))
    assert msg.data[:2] == b"\x00\x00"
    fast = Decoders(["f.mcap"]).cdr(msg)
    assert isinstance(fast, (fastcdr.JointState, fastcdr.PointCloud2, fastcdr.Float64))
    assert_same(fast, dynamic(msg), schema_name)


def test_cdr_alignment_of_float64_arrays_is_relative_to_the_payload():
    """frame_id 'abcdef' ends at byte 24, no names: the position count sits at byte 28, and its
    values are padded to byte 36 (8-aligned from the payload start at byte 4, not from byte 0)."""
    m = {
        "header": {"stamp": {"sec": 1, "nanosec": 2}, "frame_id": "abcdef"},
        "name": [],
        "position": [1.5],
        "velocity": [],
        "effort": [-2.0],
    }
    (msg,) = written(JS, [m])
    assert struct.unpack_from("<I", msg.data, 28)[0] == 1 and struct.unpack_from("<d", msg.data, 36)[0] == 1.5
    fast = Decoders(["f.mcap"]).cdr(msg)
    assert fast.position.tolist() == [1.5] and fast.velocity.size == 0 and fast.effort.tolist() == [-2.0]
    assert_same(fast, dynamic(msg), JS)


# ------------------------------------------------------------------------------ damaged payloads


@PROP
@given(data=st.data(), schema_name=st.sampled_from([JS, PC2, F64]))
def test_truncated_payloads_raise_input_error(data, schema_name):
    (msg,) = written(schema_name, [data.draw(MESSAGES[schema_name])])
    cuts = sorted(set(data.draw(st.lists(st.integers(0, len(msg.data) - 1), min_size=1, max_size=8))))
    for cut in cuts:
        with pytest.raises(InputError) as err:
            Decoders(["f.mcap"]).cdr(with_payload(msg, msg.data[:cut]))
        assert err.value.file == "f.mcap" and err.value.where == TOPIC[schema_name]


@PROP
@given(data=st.data(), schema_name=st.sampled_from([JS, PC2]))
def test_corrupted_payloads_raise_input_error_or_decode_exactly(data, schema_name):
    (msg,) = written(schema_name, [data.draw(MESSAGES[schema_name])])
    raw = bytearray(msg.data)
    for _ in range(data.draw(st.integers(1, 3))):
        pos = data.draw(st.integers(4, len(raw) - 1))
        if data.draw(st.booleans()):  # a huge length / count where a uint32 sits
            pos -= (pos - 4) % 4
            raw[pos : pos + 4] = struct.pack("<I", data.draw(st.sampled_from([2**32 - 1, 2**31, 10**6, 255])))
            del raw[len(msg.data) :]
        else:
            raw[pos] ^= 1 << data.draw(st.integers(0, 7))
    decode_checked(with_payload(msg, bytes(raw)))


def joint_payload(names: list[str]) -> RawMessage:
    (msg,) = written(
        JS,
        [
            {
                "header": {"stamp": {"sec": 1, "nanosec": 0}, "frame_id": "f"},
                "name": names,
                "position": [0.0] * len(names),
                "velocity": [],
                "effort": [],
            }
        ],
    )
    return msg


@pytest.mark.parametrize(
    "offset,value,cause",
    [
        (20, 2**32 - 1, "name claims 4294967295 elements"),  # names count
        (24, 2**31, "name needs 2147483648 bytes"),  # first name's length
        (24, 1, "no NUL terminator"),  # 'j1' cut to 1 byte: its 'j' is no NUL
        (40, 2**29, "position claims 536870912 float64"),  # position count
    ],
)
def test_absurd_lengths_raise_before_allocating(offset, value, cause):
    msg = joint_payload(["j1", "j2"])
    raw = bytearray(msg.data)
    raw[offset : offset + 4] = struct.pack("<I", value)
    with pytest.raises(InputError, match=cause) as err:
        Decoders(["f.mcap"]).cdr(with_payload(msg, bytes(raw)))
    assert err.value.file == "f.mcap" and err.value.where == "/joint_states"


def test_string_without_nul_is_rejected_although_the_dynamic_decoder_takes_it():
    msg = joint_payload(["j1"])
    raw = bytearray(msg.data)
    nul = raw.index(b"j1\x00") + 2
    raw[nul] = ord("x")
    dynamic(with_payload(msg, bytes(raw)))  # reads 'j1' and skips the byte without looking
    with pytest.raises(InputError, match="no NUL terminator"):
        Decoders(["f.mcap"]).cdr(with_payload(msg, bytes(raw)))


@pytest.mark.req("SSM-REQ-059")
def test_huge_cloud_data_length_and_field_count():
    (msg,) = written(
        PC2,
        [
            {
                "header": {"stamp": {"sec": 1, "nanosec": 0}, "frame_id": ""},
                "height": 1,
                "width": 1,
                "fields": [],
                "is_bigendian": False,
                "point_step": 1,
                "row_step": 1,
                "data": b"\x07",
                "is_dense": True,
            }
        ],
    )
    raw = bytearray(msg.data)
    raw[28:32] = struct.pack("<I", 2**32 - 1)  # fields count (after header, height, width)
    with pytest.raises(InputError, match="fields claims"):
        Decoders(["f.mcap"]).cdr(with_payload(msg, bytes(raw)))
    raw = bytearray(msg.data)
    raw[44:48] = struct.pack("<I", 2**32 - 16)  # data length
    with pytest.raises(InputError, match="data needs"):
        Decoders(["f.mcap"]).cdr(with_payload(msg, bytes(raw)))


# ------------------------------------------------------------------------------ fallback


EXTRA_FIELD_DEF = JOINT_STATE_DEF.replace("float64[] effort\n", "float64[] effort\nfloat64[] extra\n")
BOUNDED_DEF = JOINT_STATE_DEF.replace("float64[] position\n", "float64[<=9] position\n")
NO_TIME_DEF = JOINT_STATE_DEF.replace(SEP + "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n", "")


@pytest.mark.parametrize("definition", [EXTRA_FIELD_DEF, BOUNDED_DEF], ids=["extra-field", "bounded-array"])
def test_non_standard_joint_state_definition_falls_back(definition):
    m = {
        "header": {"stamp": {"sec": 3, "nanosec": 4}, "frame_id": "w"},
        "name": ["a", "b"],
        "position": [1.0, 2.0],
        "velocity": [],
        "effort": [],
        "extra": [9.0],
    }
    (msg,) = written(JS, [m], definition)
    assert fastcdr.decoder_for(JS, definition) is None
    dec = Decoders(["f.mcap"])
    out = dec.cdr(msg)
    assert not isinstance(out, fastcdr.JointState)
    if definition is EXTRA_FIELD_DEF:
        assert out.extra == [9.0]
    s = dec.joint(msg)
    assert s.names == ("a", "b") and s.position.tolist() == [1.0, 2.0] and s.stamp_ns == 3_000_000_004


def test_definition_without_time_section_reads_sec_as_the_dynamic_decoder_does():
    """Without a builtin_interfaces/Time section mcap-ros2-support reads sec as uint32: so does fastcdr."""
    assert HEADER in JOINT_STATE_DEF and "int32 sec" not in NO_TIME_DEF
    m = {
        "header": {"stamp": {"sec": 2**31 + 5, "nanosec": 1}, "frame_id": ""},
        "name": [],
        "position": [],
        "velocity": [],
        "effort": [],
    }
    (msg,) = written(JS, [m], NO_TIME_DEF)
    fast = Decoders(["f.mcap"]).cdr(msg)
    assert isinstance(fast, fastcdr.JointState) and fast.header.stamp.sec == 2**31 + 5
    assert_same(fast, dynamic(msg), JS)


def test_other_encapsulation_goes_to_the_dynamic_decoder():
    msg = joint_payload(["j1"])
    pl = with_payload(msg, msg.data[:1] + b"\x03" + msg.data[2:])  # PL_CDR_LE: not handled by fastcdr
    out = Decoders(["f.mcap"]).cdr(pl)
    assert not isinstance(out, fastcdr.JointState) and out.name == ["j1"]


def test_unknown_schema_names_are_not_fast():
    assert fastcdr.decoder_for("tf2_msgs/msg/TFMessage", JOINT_STATE_DEF) is None
    assert fastcdr.decoder_for(JS, "this is not a definition [[[") is None


# ------------------------------------------------------------------------------ CloudProcessor


def reference_process(cfg, m, cloud: CloudData):
    """CloudProcessor.process as it was (np.unique per cloud, two temporaries in the transform)."""
    finite = np.isfinite(cloud.xyz).all(axis=1)
    xyz, label = cloud.xyz[finite], cloud.label[finite]
    regions = np.zeros(0, dtype=np.int64)
    if len(label):
        uniq, inv = np.unique(label, return_inverse=True)
        table = [cfg.label_region_index(int(u)) for u in uniq]
        regions = np.array([-1 if r is None else r for r in table], dtype=np.int64)[inv]
    keep = regions >= 0
    xyz, regions = xyz[keep], regions[keep]
    if m is not None and len(xyz):
        xyz = xyz @ m[:3, :3].T + m[:3, 3]
    return xyz, regions, int(len(finite) - finite.sum())


CLOUD_CELL = {"labels": {"1": "hand", "5": "chest", "7": "face", "70000": "neck", "ignore": [2, 9]}}


@PROP
@given(n=st.integers(0, 300), seed=st.integers(0, 2**31), moved=st.booleans(), big=st.booleans())
def test_cloud_processor_equals_the_np_unique_version(n, seed, moved, big):
    rng = np.random.default_rng(seed)
    cfg = cell(extra=CLOUD_CELL)
    mapped = [0, 1, 2, 3, 5, 7, 9] + ([70000] if big else [])
    tree, base, m = FrameTree(), "panda_link0", None
    proc = CloudProcessor(cfg, tree, base, "/human/points")
    if moved:
        m = transform_matrix(tuple(rng.normal(size=3)), tuple(rng.normal(size=4) / 2 + [0, 0, 0, 1]))
        proc._frames["cam"] = m
    for _ in range(3):  # the lookup table persists across clouds
        xyz = rng.normal(size=(n, 3)) * 3
        xyz[rng.random(n) < 0.1, rng.integers(0, 3)] = rng.choice([np.nan, np.inf, -np.inf])
        label = rng.choice(mapped, size=n).astype(np.int64)
        cloud = CloudData(5, "cam" if moved else base, xyz, label)
        got = proc.process(cloud, 7, "f.mcap")
        want_xyz, want_regions, nonfinite = reference_process(cfg, m, cloud)
        assert (
            got.points.flags.c_contiguous and got.points.tobytes() == np.ascontiguousarray(want_xyz).tobytes()
        )
        assert got.region.dtype == np.int64 and got.region.tolist() == want_regions.tolist()
        assert (got.n_raw, got.n_nonfinite, got.n_dropped) == (n, nonfinite, n - len(want_xyz))


@pytest.mark.req("SSM-REQ-057")
@pytest.mark.parametrize("labels", [[0, 4, 6, 3], [70001, 0, 4]], ids=["table", "np.unique"])
def test_cloud_processor_names_the_smallest_unmapped_label(labels):
    proc = CloudProcessor(cell(extra=CLOUD_CELL), FrameTree(), "panda_link0", "/human/points")
    xyz = np.zeros((len(labels), 3))
    want = min(set(labels) - {0, 1, 2, 3, 5, 7, 9, 70000})
    with pytest.raises(InputError, match=f"unmapped label {want} ") as err:
        proc.process(CloudData(1, "panda_link0", xyz, np.array(labels, dtype=np.int64)), 1, "f.mcap")
    assert err.value.where == "/human/points"


def test_unmapped_label_on_a_non_finite_point_is_not_looked_up():
    proc = CloudProcessor(cell(extra=CLOUD_CELL), FrameTree(), "panda_link0", "/human/points")
    xyz = np.array([[0.0, 0, 0], [np.nan, 0, 0]])
    got = proc.process(CloudData(1, "panda_link0", xyz, np.array([0, 4])), 1, "f.mcap")
    assert got.region.tolist() == [cell(extra=CLOUD_CELL).label_region_index(0)] and got.n_nonfinite == 1
