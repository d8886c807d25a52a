"""Generate the reliability corpus: damaged and hostile logs and configurations.

Run by a session-scoped pytest fixture into a temporary directory (nothing is committed), or by
hand: ``python tests/reliability/make_corpus.py OUTDIR``. ``make_corpus(out)`` returns
``{case name: Inputs}``; the expected outcome of every case is in ``manifest.py`` (the test
checks both sets of names are equal).

Every log is a ROS 2 log as ``ros2 bag record`` writes it (mcap-ros2-support writer, CDR), built
from tests/logs/logwriter.py; damaged files are byte-level edits of a valid one.
"""

from __future__ import annotations

import math
import struct
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

if __name__ == "__main__":  # run as a script: the repository root and tests/ on sys.path
    _HERE = Path(__file__).resolve()
    sys.path[:0] = [str(_HERE.parents[2]), str(_HERE.parents[1])]

import numpy as np
from logs.logwriter import (
    JOINT_STATE_DEF,
    PANDA,
    POINT_CLOUD2_DEF,
    T0,
    TF_DEF,
    Spec,
    cloud_msg,
    stamp,
    tf_msg,
    traj,
    traj_d,
    write_log,
)
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from mcap_ros2.writer import Writer

from reliability.corpus_trust import trust_cases

#: The cell every log case is verified with (unless the case brings its own).
CELL = """\
[robot]
builtin = "panda"
base_frame = "panda_link0"
fixed_joints = { panda_finger_joint1 = 0.02 }

[topics]
joint_states = "/joint_states"
joint_command = "/joint_command"
human_cloud = "/human/points"

[safety]
stopping_time = 0.25
d_min = 0.05

[labels]
0 = "skull_forehead"
3 = "upper_arm"
"""

#: Chunk size [bytes] of the corpus logs: small, so a 3 s log has ~20 chunks.
CHUNK = 8 * 1024
N_TRUNCATIONS = 20


@dataclass
class Inputs:
    """One case: the LOG arguments and the configuration file."""

    logs: list[Path]
    config: Path
    notes: dict = field(default_factory=dict)


# --------------------------------------------------------------------------- writing helpers


def write_spec(path: Path, spec: Spec, compression: str = "zstd", chunk: int = CHUNK) -> Path:
    """A log of the spec with small chunks (several chunks per second)."""
    w = Writer(str(path), chunk_size=chunk, compression=CompressionType[compression.upper()])
    write_log(path, spec, writer=w)
    w.finish()
    return path


class RosLog:
    """A hand-driven ROS 2 log: joint states, commands and clouds at chosen stamps."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.w = Writer(str(path), chunk_size=CHUNK)
        self.js = self.w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_DEF)
        self.pc = self.w.register_msgdef("sensor_msgs/msg/PointCloud2", POINT_CLOUD2_DEF)
        self.tf = self.w.register_msgdef("tf2_msgs/msg/TFMessage", TF_DEF)

    def state(
        self,
        ns: int,
        *,
        names=PANDA,
        q=None,
        qd=None,
        log_ns: int | None = None,
        topic: str = "/joint_states",
    ) -> None:
        t = (ns - T0) / 1e9
        q = traj(t, len(names)) if q is None else q
        qd = traj_d(t, len(names)) if qd is None else qd
        msg = {
            "header": {"stamp": stamp(ns), "frame_id": ""},
            "name": list(names),
            "position": [float(x) for x in q],
            "velocity": [float(x) for x in qd],
            "effort": [],
        }
        self.w.write_message(topic, self.js, msg, log_time=log_ns or ns + 1_000_000)

    def command(self, ns: int, *, names=PANDA, qd=None, log_ns: int | None = None) -> None:
        t = (ns - T0) / 1e9
        qd = traj_d(t, len(names)) if qd is None else qd
        msg = {
            "header": {"stamp": stamp(ns), "frame_id": ""},
            "name": list(names),
            "position": [],
            "velocity": [float(x) for x in qd],
            "effort": [],
        }
        self.w.write_message("/joint_command", self.js, msg, log_time=log_ns or ns + 500_000)

    def cloud(
        self,
        ns: int,
        msg: dict | None = None,
        *,
        frame: str = "panda_link0",
        xyz=None,
        label=None,
        log_ns: int | None = None,
        topic: str = "/human/points",
    ) -> None:
        if msg is None:
            xyz = np.array([[0.6, 0.1, 0.5], [0.55, -0.1, 0.6]]) if xyz is None else xyz
            label = np.array([3] * len(xyz)) if label is None else label
            msg = cloud_msg(ns, frame, np.asarray(xyz, float), np.asarray(label))
        self.w.write_message(topic, self.pc, msg, log_time=log_ns or ns + 2_000_000)

    def static_tf(self, parent: str, child: str) -> None:
        self.w.write_message(
            "/tf_static", self.tf, tf_msg(parent, child, (1.0, 0.0, 1.0), (0, 0, 0, 1)), log_time=T0
        )

    def finish(self) -> Path:
        self.w.finish()
        return self.path


def regular_log(
    path: Path,
    duration: float = 1.0,
    *,
    cloud: Callable[[RosLog, int, int], None] | None = None,
    state: Callable[[RosLog, int, int], None] | None = None,
) -> Path:
    """100 Hz states and commands, 10 Hz clouds; `cloud(log, k, ns)` / `state(log, k, ns)` override."""
    log = RosLog(path)
    events = []
    for k in range(int(duration * 100) + 1):
        ns = T0 + k * 10_000_000
        events.append((ns + 500_000, lambda k=k, ns=ns: log.command(ns)))
        events.append(
            (ns + 1_000_000, lambda k=k, ns=ns: (state or (lambda lg, k, ns: lg.state(ns)))(log, k, ns))
        )
    for k in range(int(duration * 10) + 1):
        ns = T0 + k * 100_000_000
        events.append(
            (ns + 2_000_000, lambda k=k, ns=ns: (cloud or (lambda lg, k, ns: lg.cloud(ns)))(log, k, ns))
        )
    for _, write in sorted(events, key=lambda e: e[0]):
        write()
    return log.finish()


# --------------------------------------------------------------------------- byte-level structure


def mcap_layout(data: bytes) -> dict:
    """Offsets of the records of an MCAP file: chunks (start, end), summary start, footer start."""
    footer = len(data) - 8 - 29
    summary_start = struct.unpack_from("<Q", data, footer + 9)[0]
    chunks, pos = [], 8
    while pos < (summary_start or footer):
        opcode, length = struct.unpack_from("<BQ", data, pos)
        if opcode == 0x06:
            chunks.append((pos, pos + 9 + length))
        pos += 9 + length
    return {"chunks": chunks, "summary": summary_start, "footer": footer, "size": len(data)}


def flip(data: bytes, pos: int, bit: int = 4) -> bytes:
    out = bytearray(data)
    out[pos] ^= 1 << bit
    return bytes(out)


# --------------------------------------------------------------------------- the corpus


def make_corpus(out: Path) -> dict[str, Inputs]:
    """Write every case into `out`; returns {name: Inputs}."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cell = out / "cell.toml"
    cell.write_text(CELL)
    cases: dict[str, Inputs] = {}

    def log_case(name: str, path: Path, config: Path = cell, **notes) -> None:
        cases[name] = Inputs([path], config, notes)

    base = write_spec(out / "base.mcap", Spec(duration=3.0))
    plain = write_spec(out / "base_plain.mcap", Spec(duration=3.0), compression="none")
    _damaged(out, base, plain, log_case)
    _not_mcap(out, log_case)
    _encodings(out, log_case)
    _clouds(out, log_case)
    _states(out, log_case)
    _stamps(out, log_case)
    _frames_and_gaps(out, log_case)
    _configs(out, base, cases)
    _violations(out, cell, log_case)
    trust_cases(out, CELL, base, cases, Inputs, RosLog)  # issue 14: corpus_trust.py
    return cases


def _violations(out: Path, cell: Path, log_case) -> None:
    """Violations must still be reported beside unverifiable stretches and damage."""
    from audit.calibrated import reference_utilisation, write_calibrated_log

    from ssmcheck.config import load_config
    from ssmcheck.robot import RobotModel

    cfg = load_config(cell)
    u0 = reference_utilisation(cfg, RobotModel.from_config(cfg))
    p = out / "violation_and_dropout.mcap"
    write_calibrated_log(p, [0.4, 1.5, 0.6] * 4, u0, cloud_period=0.7)
    log_case("violation_and_dropout", p)
    full = out / "violation_full.mcap"
    write_calibrated_log(full, [0.4, 1.5, 0.6, 0.3] * 6, u0)
    data = full.read_bytes()
    p = out / "violation_truncated.mcap"
    p.write_bytes(data[: len(data) * 3 // 4])
    log_case("violation_truncated", p)


def _damaged(out: Path, base: Path, plain: Path, log_case) -> None:
    data = base.read_bytes()
    lay = mcap_layout(data)
    ch = lay["chunks"]
    cuts = {
        "magic": 3,
        "after_magic": 8,
        "in_header": 20,
        "chunk0_head": ch[0][0] + 5,
        "summary_in": lay["summary"] + 1,
        "summary_mid": (lay["summary"] + lay["footer"]) // 2,
        "footer": lay["footer"] + 4,
        "closing_magic": lay["size"] - 1,
    }
    spread = N_TRUNCATIONS - len(cuts)
    for i in range(spread):  # inside chunks, spread over the data section (chunk 1 .. the last)
        k = 1 + (len(ch) - 2) * i // max(1, spread - 1)
        cuts[f"mid_{i:02d}"] = (ch[k][0] + ch[k][1]) // 2
    for where, cut in cuts.items():
        p = out / f"trunc_{where}.mcap"
        p.write_bytes(data[:cut])
        log_case(p.stem, p, offset=cut)
    pdata = plain.read_bytes()
    play = mcap_layout(pdata)
    pch = play["chunks"]
    k = len(pch) // 2
    mid = (pch[k][0] + pch[k][1]) // 2
    for name, pos, src in (
        ("flip_chunk_data_plain", mid, pdata),
        ("flip_chunk_crc_plain", pch[k][0] + 9 + 24, pdata),  # uncompressed_crc
        ("flip_chunk_start_time", pch[k][0] + 9 + 2, pdata),  # message_start_time
        ("flip_chunk_length", pch[k][0] + 3, pdata),  # record length field
        ("flip_chunk_zstd", (ch[k][0] + ch[k][1]) // 2, data),
        ("flip_last_chunk_zstd", ch[-1][1] - 20, data),
        ("flip_summary_schema", play["summary"] + 20, pdata),
        ("flip_summary_end", play["footer"] - 3, pdata),
        ("flip_footer_offset", play["footer"] + 9 + 2, pdata),
        ("flip_closing_magic", len(pdata) - 2, pdata),
    ):
        p = out / f"{name}.mcap"
        p.write_bytes(flip(src, pos))
        log_case(name, p)
    # the summary gone: the data section of a file whose writer died before finish()
    p = out / "no_summary.mcap"
    p.write_bytes(pdata[: play["summary"]])
    log_case("no_summary", p, salvage=True)


def _not_mcap(out: Path, log_case) -> None:
    rng = np.random.default_rng(7)
    files = {
        "zero_length": b"",
        "text_file": b"this is not a log\n" * 20,
        "random_bytes": rng.integers(0, 256, 4096, dtype=np.uint8).tobytes(),
        "lfs_pointer": (
            b"version https://git-lfs.github.com/spec/v1\n"
            b"oid sha256:4d7a214614ab2935c943f9e0ff69d22eadbb8f32b1258daaa5e2ca24d17e2393\n"
            b"size 12345\n"
        ),
        "magic_only": bytes([137, 77, 67, 65, 80, 48, 13, 10]),
        "magic_then_garbage": bytes([137, 77, 67, 65, 80, 48, 13, 10]) + b"\xff" * 64,
    }
    for name, blob in files.items():
        p = out / f"{name}.mcap"
        p.write_bytes(blob)
        log_case(name, p)
    empty_dir = out / "empty_bag"
    empty_dir.mkdir(exist_ok=True)
    log_case("empty_directory", empty_dir)
    bag = out / "bag_missing_split"
    bag.mkdir(exist_ok=True)
    (bag / "metadata.yaml").write_text(
        "rosbag2_bagfile_information:\n  storage_identifier: mcap\n  relative_file_paths: [bag_0.mcap]\n"
    )
    log_case("bag_missing_split", bag)
    bag = out / "bag_bad_metadata"
    bag.mkdir(exist_ok=True)
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n")
    log_case("bag_bad_metadata", bag)


def _raw_log(path: Path, topic_kinds: dict[str, tuple[str, str, str]]) -> Path:
    """A log whose channels have given (schema name, schema encoding, message encoding)."""
    with open(path, "wb") as f:
        w = McapWriter(f)
        w.start("ros2", "corpus")
        for i, (topic, (name, senc, menc)) in enumerate(topic_kinds.items()):
            sid = w.register_schema(name, senc, b"float64 data\n") if name else 0
            cid = w.register_channel(topic, menc, sid)
            for k in range(5):
                w.add_message(
                    cid, T0 + k * 10_000_000, b"\x00\x01\x00\x00" + b"\x00" * 8, T0 + k * 10_000_000
                )
        w.finish()
    return path


def _encodings(out: Path, log_case) -> None:
    ok_js = ("sensor_msgs/msg/JointState", "ros2msg", "cdr")
    ok_pc = ("sensor_msgs/msg/PointCloud2", "ros2msg", "cdr")
    kinds = {
        "cloud_ros1": {
            "/joint_states": ok_js,
            "/joint_command": ok_js,
            "/human/points": ("sensor_msgs/PointCloud2", "ros1msg", "ros1"),
        },
        "cloud_wrong_type": {
            "/joint_states": ok_js,
            "/joint_command": ok_js,
            "/human/points": ("sensor_msgs/msg/Image", "ros2msg", "cdr"),
        },
        "states_unknown_encoding": {
            "/joint_states": ("sensor_msgs/msg/JointState", "ros2msg", "flatbuffer"),
            "/joint_command": ok_js,
            "/human/points": ok_pc,
        },
        "cdr_schema_not_ros2msg": {
            "/joint_states": ("sensor_msgs/msg/JointState", "omgidl", "cdr"),
            "/joint_command": ok_js,
            "/human/points": ok_pc,
        },
    }
    for name, topics in kinds.items():
        log_case(name, _raw_log(out / f"{name}.mcap", topics))
    # a well-typed channel whose message definition text is not valid ros2msg
    p = out / "bad_msgdef.mcap"
    with open(p, "wb") as f:
        mw = McapWriter(f)
        mw.start("ros2", "corpus")
        bad = mw.register_schema(
            "sensor_msgs/msg/JointState", "ros2msg", b"std_msgs/Header header\nstring[ name\n%%%\n"
        )
        good = mw.register_schema("sensor_msgs/msg/JointState", "ros2msg", JOINT_STATE_DEF.encode())
        pid = mw.register_schema("sensor_msgs/msg/PointCloud2", "ros2msg", POINT_CLOUD2_DEF.encode())
        cs = mw.register_channel("/joint_states", "cdr", bad)
        mw.register_channel("/joint_command", "cdr", good)
        mw.register_channel("/human/points", "cdr", pid)
        mw.add_message(cs, T0, b"\x00\x01\x00\x00" + b"\x00" * 16, T0)
        mw.finish()
    log_case("bad_msgdef", p)
    # a topic on the right type but with a CDR payload cut short
    p = out / "cdr_truncated_payload.mcap"
    with open(p, "wb") as f:
        mw = McapWriter(f)
        mw.start("ros2", "corpus")
        sid = mw.register_schema("sensor_msgs/msg/JointState", "ros2msg", JOINT_STATE_DEF.encode())
        pid = mw.register_schema("sensor_msgs/msg/PointCloud2", "ros2msg", POINT_CLOUD2_DEF.encode())
        cs = mw.register_channel("/joint_states", "cdr", sid)
        cc = mw.register_channel("/joint_command", "cdr", sid)
        mw.register_channel("/human/points", "cdr", pid)
        mw.add_message(cc, T0, b"\x00\x01\x00\x00\x01", T0)
        mw.add_message(cs, T0, b"\x00\x01\x00\x00\x10\x00\x00\x00", T0)
        mw.finish()
    log_case("cdr_truncated_payload", p)


def _cloud_variant(out: Path, name: str, edit: Callable[[dict], dict], log_case, **notes) -> None:
    def cloud(log: RosLog, k: int, ns: int) -> None:
        msg = cloud_msg(
            ns,
            "panda_link0",
            np.array([[0.6, 0.1, 0.5], [0.55, -0.1, 0.6], [0.5, 0.0, 0.4]]),
            np.array([3, 3, 0]),
        )
        log.cloud(ns, edit(msg) if k >= 3 else msg)  # the first clouds are good, then the bad one

    log_case(name, regular_log(out / f"{name}.mcap", 1.0, cloud=cloud), **notes)


def _fields(msg: dict, **changes) -> dict:
    fields = [dict(f) for f in msg["fields"]]
    for f in fields:
        for key, value in changes.get(f["name"], {}).items():
            f[key] = value
    return dict(msg, fields=fields)


def _clouds(out: Path, log_case) -> None:
    variants: dict[str, Callable[[dict], dict]] = {
        "cloud_width_too_big": lambda m: dict(
            m, width=m["width"] + 1, row_step=m["row_step"] + m["point_step"]
        ),
        "cloud_height_too_big": lambda m: dict(m, height=2),
        "cloud_claims_1e9_points": lambda m: dict(m, width=10**9, row_step=2**32 - 1),
        "cloud_1e9_grid": lambda m: dict(m, width=31_623, height=31_623, row_step=31_623 * m["point_step"]),
        "cloud_1e9_rows": lambda m: dict(m, height=10**9),
        "cloud_row_step_short": lambda m: dict(m, row_step=m["row_step"] - 1),
        "cloud_point_step_short": lambda m: dict(m, point_step=8, row_step=8 * m["width"]),
        "cloud_point_step_zero": lambda m: dict(m, point_step=0, row_step=0),
        "cloud_data_short": lambda m: dict(m, data=m["data"][:-5]),
        "cloud_zero_height_with_data": lambda m: dict(m, height=0),
        "cloud_zero_width_with_data": lambda m: dict(m, width=0),
        "cloud_no_label_field": lambda m: dict(m, fields=m["fields"][:3]),
        "cloud_no_z_field": lambda m: dict(m, fields=[f for f in m["fields"] if f["name"] != "z"]),
        "cloud_label_float": lambda m: _fields(m, label={"datatype": 7}),
        "cloud_xyz_integer": lambda m: _fields(m, x={"datatype": 5}),
        "cloud_unknown_datatype": lambda m: _fields(m, y={"datatype": 42}),
        "cloud_field_count_3": lambda m: _fields(m, x={"count": 3}),
        "cloud_field_offset_outside": lambda m: _fields(m, z={"offset": 4000}),
        "cloud_duplicate_field": lambda m: dict(m, fields=m["fields"] + [dict(m["fields"][0])]),
        "cloud_label_unmapped": lambda m: _relabel(m, 7),
        "cloud_label_negative": lambda m: _relabel(m, -1),
        "cloud_all_nan": lambda m: _nan_points(m, all_points=True),
        "cloud_all_inf": lambda m: _nan_points(m, all_points=True, value=math.inf),
    }
    for name, edit in variants.items():
        _cloud_variant(out, name, edit, log_case)


def _relabel(msg: dict, label: int) -> dict:
    n = msg["width"] * msg["height"]
    xyz = np.array([[0.6, 0.1, 0.5]] * n)
    return cloud_msg(0, msg["header"]["frame_id"], xyz, np.full(n, label), label_type=5) | {
        "header": msg["header"]
    }


def _nan_points(msg: dict, all_points: bool, value: float = math.nan) -> dict:
    n = msg["width"] * msg["height"]
    xyz = np.array([[0.6, 0.1, 0.5]] * n)
    xyz[: n if all_points else 1] = value
    return cloud_msg(0, msg["header"]["frame_id"], xyz, np.full(n, 3)) | {"header": msg["header"]}


def _state_variant(out: Path, name: str, edit: Callable[[RosLog, int, int], None], log_case) -> None:
    log_case(name, regular_log(out / f"{name}.mcap", 1.0, state=edit))


def _states(out: Path, log_case) -> None:
    def nan_at(value, field_name):
        def state(log: RosLog, k: int, ns: int) -> None:
            t = (ns - T0) / 1e9
            q, qd = traj(t, 7), traj_d(t, 7)
            if k == 50:
                (q if field_name == "position" else qd)[3] = value
            log.state(ns, q=q, qd=qd)

        return state

    _state_variant(out, "state_nan_position", nan_at(math.nan, "position"), log_case)
    _state_variant(out, "state_inf_position", nan_at(math.inf, "position"), log_case)
    _state_variant(out, "state_nan_velocity", nan_at(math.nan, "velocity"), log_case)
    _state_variant(
        out,
        "state_duplicate_names",
        lambda log, k, ns: log.state(ns, names=PANDA[:6] + [PANDA[0]]) if k == 40 else log.state(ns),
        log_case,
    )
    _state_variant(
        out,
        "state_missing_joint",
        lambda log, k, ns: log.state(ns, names=PANDA[:6]) if k >= 30 else log.state(ns),
        log_case,
    )
    _state_variant(
        out,
        "state_names_positions_mismatch",
        lambda log, k, ns: log.state(ns, q=np.zeros(5)) if k == 30 else log.state(ns),
        log_case,
    )
    # commands with NaN / Inf velocity
    p = out / "command_inf_velocity.mcap"
    log = RosLog(p)
    for k in range(101):
        ns = T0 + k * 10_000_000
        qd = traj_d(k / 100, 7)
        if 40 <= k <= 60:
            qd[0] = math.inf
        log.command(ns, qd=qd)
        log.state(ns)
        if k % 10 == 0:
            log.cloud(ns)
    log_case("command_inf_velocity", log.finish())


def _stamps(out: Path, log_case) -> None:
    def back(log: RosLog, k: int, ns: int) -> None:  # the state clock jumps back by 0.3 s at k = 50
        log.state(ns - 300_000_000 if k >= 50 else ns, log_ns=ns + 1_000_000)

    _state_variant(out, "state_stamps_backwards", back, log_case)

    def dup(log: RosLog, k: int, ns: int) -> None:  # two different states at one stamp
        log.state(ns)
        if k == 50:
            log.state(ns, q=traj(0.2, 7), log_ns=ns + 1_200_000)

    _state_variant(out, "state_duplicate_stamp_conflict", dup, log_case)

    def cloud_back(log: RosLog, k: int, ns: int) -> None:
        log.cloud(ns - 250_000_000 if k == 6 else ns, log_ns=ns + 2_000_000)

    log_case("cloud_stamp_backwards", regular_log(out / "cloud_stamp_backwards.mcap", 1.0, cloud=cloud_back))

    def cloud_dup(log: RosLog, k: int, ns: int) -> None:
        log.cloud(ns - 100_000_000 if k == 6 else ns, log_ns=ns + 2_000_000)

    log_case("cloud_stamp_duplicate", regular_log(out / "cloud_stamp_duplicate.mcap", 1.0, cloud=cloud_dup))


def _frames_and_gaps(out: Path, log_case) -> None:
    log_case(
        "cloud_unknown_frame",
        regular_log(
            out / "cloud_unknown_frame.mcap", 1.0, cloud=lambda lg, k, ns: lg.cloud(ns, frame="camera_9")
        ),
    )
    log_case(
        "cloud_empty_frame",
        regular_log(out / "cloud_empty_frame.mcap", 1.0, cloud=lambda lg, k, ns: lg.cloud(ns, frame="")),
    )
    specs = {
        "camera_dropout": Spec(duration=2.0, cloud_gap=(0.5, 1.5)),
        "stale_state": Spec(duration=2.0, state_gap=(0.8, 1.2)),
        "command_stops": Spec(duration=2.0, command_stop=1.0),
        "no_velocity_no_command": Spec(duration=1.0, command=False, velocity=False),
        "nan_state_spec": Spec(duration=1.0, nan_state_at=0.5),
        "no_cloud_at_start": Spec(duration=2.0, cloud_gap=(-1.0, 0.9)),
    }
    nocmd = out / "cell_nocmd.toml"
    nocmd.write_text(CELL.replace('joint_command = "/joint_command"\n', ""))
    for name, spec in specs.items():
        log_case(name, write_spec(out / f"{name}.mcap", spec), **({} if spec.command else {"config": nocmd}))
    # a recording with the cloud channel but not a single cloud message
    p = out / "no_cloud_message.mcap"
    _drop_topic_messages(p, "/human/points", states=True)
    log_case("no_cloud_message", p)


def _drop_topic_messages(path: Path, topic: str, states: bool) -> None:
    """Rewrite `path` with the channel of `topic` kept but none of its messages, plus states."""
    with open(path, "wb") as f:
        mw = McapWriter(f)
        mw.start("ros2", "corpus")
        sj = mw.register_schema("sensor_msgs/msg/JointState", "ros2msg", JOINT_STATE_DEF.encode())
        sp = mw.register_schema("sensor_msgs/msg/PointCloud2", "ros2msg", POINT_CLOUD2_DEF.encode())
        cs = mw.register_channel("/joint_states", "cdr", sj)
        cc = mw.register_channel("/joint_command", "cdr", sj)
        mw.register_channel(topic, "cdr", sp)
        from mcap_ros2._dynamic import serialize_dynamic

        enc = serialize_dynamic("sensor_msgs/msg/JointState", JOINT_STATE_DEF)["sensor_msgs/msg/JointState"]
        for k in range(101 if states else 0):
            ns = T0 + k * 10_000_000
            msg = {
                "header": {"stamp": stamp(ns), "frame_id": ""},
                "name": PANDA,
                "position": [float(x) for x in traj(k / 100, 7)],
                "velocity": [float(x) for x in traj_d(k / 100, 7)],
                "effort": [],
            }
            mw.add_message(cs, ns, enc(msg), ns)
            mw.add_message(cc, ns, enc(dict(msg, position=[])), ns)
        mw.finish()


# --------------------------------------------------------------------------- configurations

CONFIG_EDITS: dict[str, tuple[str, str]] = {
    # name: (text to replace in CELL, replacement)
    "cfg_ts_string": ("stopping_time = 0.25", 'stopping_time = "fast"'),
    "cfg_ts_zero": ("stopping_time = 0.25", "stopping_time = 0"),
    "cfg_ts_negative": ("stopping_time = 0.25", "stopping_time = -0.25"),
    "cfg_ts_nan": ("stopping_time = 0.25", "stopping_time = nan"),
    "cfg_ts_inf": ("stopping_time = 0.25", "stopping_time = inf"),
    "cfg_ts_bool": ("stopping_time = 0.25", "stopping_time = true"),
    "cfg_ts_missing": ("stopping_time = 0.25", ""),
    "cfg_force_scale_zero": ("d_min = 0.05", "d_min = 0.05\nforce_scale = 0"),
    "cfg_force_scale_two": ("d_min = 0.05", "d_min = 0.05\nforce_scale = 2"),
    "cfg_d_min_negative": ("d_min = 0.05", "d_min = -0.01"),
    "cfg_state_age_zero": ("d_min = 0.05", "d_min = 0.05\nmax_state_age = 0"),
    "cfg_contact_unknown": ("d_min = 0.05", 'd_min = 0.05\ncontact = "sticky"'),
    "cfg_unknown_region": ('3 = "upper_arm"', '3 = "elbow"'),
    "cfg_label_not_int": ('3 = "upper_arm"', '"three" = "upper_arm"'),
    "cfg_label_region_not_string": ('3 = "upper_arm"', "3 = 7"),
    "cfg_missing_labels": ('[labels]\n0 = "skull_forehead"\n3 = "upper_arm"\n', ""),
    "cfg_labels_only_ignore": (
        '[labels]\n0 = "skull_forehead"\n3 = "upper_arm"\n',
        "[labels]\nignore = [0, 3]\n",
    ),
    "cfg_unknown_key": ("d_min = 0.05", "d_min = 0.05\nstoping_time = 0.3"),
    "cfg_unknown_table": ("[topics]", "[topic]"),
    "cfg_unknown_base_frame": ('base_frame = "panda_link0"', 'base_frame = "panda_link99"'),
    "cfg_unknown_segment_frame": (
        'base_frame = "panda_link0"',
        'base_frame = "panda_link0"\nsegments = [["panda_link2", "nowhere"]]',
    ),
    "cfg_unknown_tool_frame": (
        'base_frame = "panda_link0"',
        'base_frame = "panda_link0"\ntool_frame = "tcp_x"',
    ),
    "cfg_unknown_builtin": ('builtin = "panda"', 'builtin = "r2d2"'),
    "cfg_missing_urdf": ('builtin = "panda"', 'urdf = "no_such_robot.urdf"'),
    "cfg_region_override_bad": ("[labels]", "[body_regions.upper_arm]\nmax_force = -5\n\n[labels]"),
    "cfg_new_region_incomplete": ("[labels]", "[body_regions.elbow]\nmax_force = 100\n\n[labels]"),
    "cfg_fixed_joint_unknown": (
        "panda_finger_joint1 = 0.02",
        "panda_finger_joint1 = 0.02, no_such_joint = 0.1",
    ),
    "cfg_joint_map_wrong_type": ('base_frame = "panda_link0"', 'base_frame = "panda_link0"\njoint_map = 3'),
    "cfg_invalid_toml": ("[safety]", "[safety"),
    "cfg_topic_missing_in_log": ('human_cloud = "/human/points"', 'human_cloud = "/people"'),
    "cfg_same_topic_twice": ('joint_command = "/joint_command"', 'joint_command = "/joint_states"'),
    "cfg_transform_zero_quat": (
        "[labels]",
        '[cloud]\ntransform = { parent = "panda_link0", child = "cam", '
        "translation = [0, 0, 0], rotation_xyzw = [0, 0, 0, 0] }\n\n[labels]",
    ),
}


def _configs(out: Path, base: Path, cases: dict[str, Inputs]) -> None:
    for name, (old, new) in CONFIG_EDITS.items():
        assert old in CELL, name
        p = out / f"{name}.toml"
        p.write_text(CELL.replace(old, new))
        cases[name] = Inputs([base], p)
    p = out / "cfg_binary.toml"
    p.write_bytes(b"\xff\xfe\x00garbage")
    cases["cfg_binary"] = Inputs([base], p)


if __name__ == "__main__":
    target = Path(sys.argv[1] if len(sys.argv) > 1 else "corpus")
    made = make_corpus(target)
    print(f"{len(made)} cases written to {target}")
