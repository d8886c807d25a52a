"""Fuzzing the MCAP reading path and the decoders (hypothesis).

Budget: a fixed, derandomized run in CI (FUZZ_EXAMPLES examples per property); more on demand:
``SSMCHECK_FUZZ_EXAMPLES=2000 .venv/bin/pytest tests/reliability/test_fuzz.py``.

Properties:

- verify on a mutated log (bit flips, truncation, splices of a valid small log, CRC on) never
  tracebacks, exits 2 with exactly one stderr line, or else reproduces the intact log's cycles
  table byte for byte with the intact log's exit status — a mutation it did not detect must have
  left everything it verified unchanged (e.g. a flip in a message-index record, which nothing
  reads). So a damaged log can never pass with different numbers.
- decode_cloud on a random PointCloud2 layout either raises InputError or returns exactly what an
  independent per-point struct.unpack reading of the same bytes gives.
- the JointState decoder on random CDR bytes raises InputError or returns a consistent sample.

Every failure hypothesis finds becomes a corpus case in make_corpus.py / manifest.py.
"""

from __future__ import annotations

import os
import shutil
import struct
import tempfile
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from logs.logwriter import JOINT_STATE_DEF, POINT_CLOUD2_DEF, Spec
from mcap.records import Channel, Schema
from mcap_ros2._dynamic import serialize_dynamic

from ssmcheck.cli import main
from ssmcheck.errors import InputError
from ssmcheck.logs.decode import Decoders
from ssmcheck.logs.pointcloud import ROS_TYPES, decode_cloud
from ssmcheck.logs.source import RawMessage

from .make_corpus import CELL, write_spec

FUZZ_EXAMPLES = int(os.environ.get("SSMCHECK_FUZZ_EXAMPLES", "60"))
FUZZ = settings(
    max_examples=FUZZ_EXAMPLES,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[
        HealthCheck.too_slow,
        HealthCheck.data_too_large,
        HealthCheck.function_scoped_fixture,
    ],
)


# --------------------------------------------------------------------------- the MCAP reading path


@pytest.fixture(scope="module")
def small_log(tmp_path_factory):
    """A valid 0.6 s log with uncompressed 2 KiB chunks, its cell, and the intact outcome."""
    folder = tmp_path_factory.mktemp("fuzz")
    cell = folder / "cell.toml"
    cell.write_text(CELL)
    log = write_spec(folder / "run.mcap", Spec(duration=0.6), compression="none", chunk=2048)
    code, err, cycles = run_verify(log, cell)
    assert code == 0 and not err, err  # the intact log is compliant: exit 0 would be the lie
    return {"bytes": log.read_bytes(), "cell": cell, "cycles": cycles, "code": code}


def run_verify(log: Path, cell: Path) -> tuple[int, str, bytes]:
    """(exit status, stderr, cycles CSV bytes) of `verify log` in-process."""
    with tempfile.TemporaryDirectory() as tmp:
        csv = Path(tmp) / "cycles.csv"
        res = CliRunner().invoke(
            main, ["verify", str(log), "--config", str(cell), "--cycles", str(csv), "--quiet"]
        )
        if res.exception is not None and not isinstance(res.exception, SystemExit):
            raise AssertionError("exception escaped the CLI") from res.exception
        assert "Traceback" not in res.stdout + res.stderr, res.stderr
        return res.exit_code, res.stderr, csv.read_bytes() if csv.exists() else b""


@st.composite
def mutations(draw, size: int):
    """A list of byte-level edits: bit flips, truncation, splices (overwrite, insert, delete)."""
    pos = st.integers(0, size - 1)
    edit = st.one_of(
        st.tuples(st.just("flip"), pos, st.integers(0, 7)),
        st.tuples(st.just("cut"), pos, st.just(0)),
        st.tuples(st.just("copy"), pos, pos, st.integers(1, 64)),
        st.tuples(st.just("insert"), pos, st.binary(min_size=1, max_size=16)),
        st.tuples(st.just("delete"), pos, st.integers(1, 64)),
    )
    return draw(st.lists(edit, min_size=1, max_size=3))


def mutate(data: bytes, edits) -> bytes:
    out = bytearray(data)
    for e in edits:
        kind, at = e[0], min(e[1], max(len(out) - 1, 0))
        if kind == "flip" and out:
            out[at] ^= 1 << e[2]
        elif kind == "cut":
            del out[at:]
        elif kind == "copy":
            src, n = min(e[2], len(out)), e[3]
            out[at : at + n] = out[src : src + n]
        elif kind == "insert":
            out[at:at] = e[2]
        elif kind == "delete":
            del out[at : at + e[2]]
    return bytes(out)


@pytest.mark.req("SSM-REQ-061")
def test_mutated_logs_never_pass_with_different_numbers(small_log, tmp_path_factory):
    data = small_log["bytes"]
    folder = tmp_path_factory.mktemp("mutants")
    seen = {"detected": 0, "undetected": 0}

    @FUZZ
    @given(edits=mutations(len(data)))
    def prop(edits):
        mutated = mutate(data, edits)
        if mutated == data:
            return
        sub = Path(tempfile.mkdtemp(dir=folder))
        log = sub / "run.mcap"  # same name as the intact log: the `log` column is identical
        log.write_bytes(mutated)
        code, err, cycles = run_verify(log, small_log["cell"])
        try:
            if code == 2:
                lines = [ln for ln in err.splitlines() if ln.strip()]
                assert len(lines) == 1 and lines[0].startswith("ssmcheck: error: "), err
                seen["detected"] += 1
            else:
                assert code == small_log["code"], (code, err, edits)
                assert cycles == small_log["cycles"], f"undetected mutation changed the verdict: {edits}"
                seen["undetected"] += 1
        finally:
            shutil.rmtree(sub, ignore_errors=True)

    prop()
    assert seen["detected"] > 0  # the harness does reach the damage paths


# --------------------------------------------------------------------------- PointCloud2 layouts

CLOUD_ENCODE = serialize_dynamic("sensor_msgs/msg/PointCloud2", POINT_CLOUD2_DEF)[
    "sensor_msgs/msg/PointCloud2"
]
JS_ENCODE = serialize_dynamic("sensor_msgs/msg/JointState", JOINT_STATE_DEF)["sensor_msgs/msg/JointState"]


def raw(topic: str, schema_name: str, text: str, data: bytes) -> RawMessage:
    schema = Schema(id=1, name=schema_name, encoding="ros2msg", data=text.encode())
    channel = Channel(id=1, topic=topic, message_encoding="cdr", schema_id=1, metadata={})
    return RawMessage(1_000, channel, schema, data, 0)


@st.composite
def cloud_layouts(draw):
    names = draw(st.lists(st.sampled_from(["x", "y", "z", "label", "rgb"]), min_size=2, max_size=6))
    fields = [
        {
            "name": n,
            "offset": draw(st.integers(0, 40)),
            "datatype": draw(st.integers(0, 9)),
            "count": draw(st.sampled_from([1, 1, 1, 0, 3])),
        }
        for n in names
    ]
    point_step = draw(st.integers(0, 48))
    width, height = draw(st.integers(0, 6)), draw(st.integers(0, 3))
    row_step = draw(st.one_of(st.just(width * point_step), st.integers(0, 400)))
    need = max(0, (height - 1) * row_step + width * point_step) if width * height else 0
    length = draw(st.one_of(st.just(need), st.integers(0, need + 64)))
    data = draw(st.binary(min_size=length, max_size=length))
    return {
        "header": {"stamp": {"sec": 1, "nanosec": 0}, "frame_id": "base"},
        "height": height,
        "width": width,
        "fields": fields,
        "is_bigendian": draw(st.booleans()),
        "point_step": point_step,
        "row_step": row_step,
        "data": data,
        "is_dense": False,
    }


def reference_points(m: dict) -> tuple[np.ndarray, np.ndarray]:
    """Per-point struct.unpack reading of x, y, z, label (the slow, obvious way)."""
    order = ">" if m["is_bigendian"] else "<"
    f = {x["name"]: x for x in m["fields"]}
    out, labels = [], []
    for r in range(m["height"]):
        for c in range(m["width"]):
            base = r * m["row_step"] + c * m["point_step"]
            out.append(
                [
                    struct.unpack_from(order + ROS_TYPES[f[a]["datatype"]], m["data"], base + f[a]["offset"])[
                        0
                    ]
                    for a in "xyz"
                ]
            )
            labels.append(
                struct.unpack_from(
                    order + ROS_TYPES[f["label"]["datatype"]], m["data"], base + f["label"]["offset"]
                )[0]
            )
    return np.array(out, dtype=float).reshape(-1, 3), np.array(labels, dtype=np.int64)


@FUZZ
@given(m=cloud_layouts())
def test_random_cloud_layouts_decode_exactly_or_fail_cleanly(m):
    msg = raw("/human/points", "sensor_msgs/msg/PointCloud2", POINT_CLOUD2_DEF, CLOUD_ENCODE(m))
    try:
        cloud = decode_cloud(Decoders(["f.mcap"]), msg)
    except InputError as exc:
        assert exc.file == "f.mcap" and exc.where == "/human/points"
        return
    xyz, label = reference_points(m)
    assert cloud.xyz.shape == (m["width"] * m["height"], 3)
    np.testing.assert_array_equal(cloud.xyz, xyz)
    if cloud.label is not None:
        np.testing.assert_array_equal(cloud.label, label)


def check_joint_payload(payload: bytes) -> None:
    """InputError naming the topic, or a sample whose arrays match its names."""
    msg = raw("/joint_states", "sensor_msgs/msg/JointState", JOINT_STATE_DEF, payload)
    try:
        s = Decoders(["f.mcap"]).joint(msg)
    except InputError as exc:
        assert exc.where == "/joint_states"
        return
    assert len(s.position) == len(s.names) and len(set(s.names)) == len(s.names)
    assert s.velocity is None or len(s.velocity) == len(s.names)


@FUZZ
@given(data=st.binary(max_size=200), prefix=st.sampled_from([b"", b"\x00\x01\x00\x00"]))
def test_random_cdr_joint_states_fail_cleanly(data, prefix):
    check_joint_payload(prefix + data)


@FUZZ
@given(n=st.integers(0, 5), cut=st.integers(0, 400), pos=st.integers(0, 400), bit=st.integers(0, 7))
def test_mutated_valid_joint_state_payloads(n, cut, pos, bit):
    good = JS_ENCODE(
        {
            "header": {"stamp": {"sec": 1, "nanosec": 5}, "frame_id": ""},
            "name": [f"j{i}" for i in range(n)],
            "position": [0.1 * i for i in range(n)],
            "velocity": [0.0] * n,
            "effort": [],
        }
    )
    data = bytearray(good[:cut])
    if data:
        data[pos % len(data)] ^= 1 << bit
    check_joint_payload(bytes(data))
