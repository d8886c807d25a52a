"""Every command and every joint state is checked, not only the cloud instants (issue 13).

- the shipped handover log with every joint command x4 except those held at a cloud stamp (a
  log the per-cloud check passed) exits 1, at exactly the spiked instants;
- the same log with a camera dropout exits 3, the commands in the gap counted as unverifiable;
- properties on a calibrated control-rate log (fixed configuration, a few human points, each
  command's utilisation chosen through the brute-force reference): a copy of a compliant
  command inserted between two clouds never changes the verdict; one between-cloud command
  scaled by k > 1/utilisation of its cycle always makes the log exit 1.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.writer import Writer

from ssmcheck.audit import audit_recording
from ssmcheck.cli import main
from ssmcheck.config import load_config
from ssmcheck.robot import RobotModel

from .calibrated import HUMAN, LABELS, PANDA, Q0, QD0, reference_utilisation, write_cell

ROOT = Path(__file__).resolve().parents[2]
HANDOVER = ROOT / "sample_logs" / "handover_mixed.mcap"
HANDOVER_CELL = ROOT / "sample_logs" / "handover_mixed.toml"
MS = 1_000_000  # [ns]


def as_dict(value):
    """A decoded ROS 2 message as the plain dicts / lists mcap_ros2's writer takes."""
    if hasattr(value, "__slots__"):
        return {k: as_dict(getattr(value, k)) for k in value.__slots__}
    if isinstance(value, list):
        return [as_dict(v) for v in value]
    return value


def stamp_of(msg) -> int:
    s = msg.header.stamp
    return int(s.sec) * 1_000_000_000 + int(s.nanosec)


def rewrite(src: Path, dst: Path, change: Callable[[str, int, dict], dict | None]) -> Path:
    """Copy a ROS 2 MCAP log message by message; change(topic, stamp_ns, msg) -> msg or None (drop)."""
    w = Writer(str(dst))
    schemas: dict[int, object] = {}
    with open(src, "rb") as f:
        for schema, channel, message, ros in make_reader(
            f, decoder_factories=[DecoderFactory()]
        ).iter_decoded_messages():
            if schema.id not in schemas:
                schemas[schema.id] = w.register_msgdef(schema.name, schema.data.decode())
            stamp = stamp_of(ros) if hasattr(ros, "header") else message.log_time
            msg = change(channel.topic, stamp, as_dict(ros))
            if msg is not None:
                w.write_message(
                    channel.topic,
                    schemas[schema.id],
                    msg,
                    log_time=message.log_time,
                    publish_time=message.publish_time,
                )
    w.finish()
    return dst


def topic_stamps(path: Path, topic: str) -> np.ndarray:
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return np.array(sorted(stamp_of(r) for _, _, _, r in reader.iter_decoded_messages(topics=[topic])))


def verify(log: Path, cell: Path, tmp: Path) -> tuple[int, dict, object]:
    import pandas as pd

    res = CliRunner().invoke(
        main,
        [
            "verify",
            str(log),
            "--config",
            str(cell),
            "--json",
            str(tmp / "v.json"),
            "--cycles",
            str(tmp / "c.csv"),
        ],
    )
    assert "Traceback" not in res.output, res.output
    return res.exit_code, json.loads((tmp / "v.json").read_text()), pd.read_csv(tmp / "c.csv")


# ---------------------------------------------------------------------- the handover log


@pytest.mark.req("SSM-REQ-037")
def test_commands_spiked_between_clouds_are_caught(tmp_path):
    clouds = topic_stamps(HANDOVER, "/human/points")
    commands = topic_stamps(HANDOVER, "/joint_command")
    held = set(
        commands[np.searchsorted(commands, clouds, side="right") - 1].tolist()
    )  # held at a cloud stamp

    def spike(topic: str, stamp: int, msg: dict) -> dict:
        if topic == "/joint_command" and stamp not in held:
            msg["velocity"] = [4.0 * v for v in msg["velocity"]]
        return msg

    log = rewrite(HANDOVER, tmp_path / "spiked.mcap", spike)
    code, verdict, df = verify(log, HANDOVER_CELL, tmp_path)
    assert code == 1
    rec = verdict["recordings"][0]
    assert rec["events"]["command"] == len(commands) - int((commands < clouds[0]).sum())
    # every violating cycle holds a spiked command; no cloud cycle violates (it holds an unspiked one)
    held_cmd = commands[np.searchsorted(commands, df["stamp_ns"].to_numpy(), side="right") - 1]
    spiked = ~np.isin(held_cmd, list(held))
    viol = (df["status"] == "violation").to_numpy()
    assert viol.any() and not (viol & ~spiked).any()
    assert not (viol & df["event"].str.startswith("cloud").to_numpy()).any()
    # the verdict names them: every interval starts and ends at a spiked command's cycle
    stamps = set(df.loc[viol, "stamp_ns"].tolist())
    assert rec["violations"] and all(
        v["start_ns"] in stamps and v["end_ns"] in stamps for v in rec["violations"]
    )
    assert sum(v["n_cycles"] for v in rec["violations"]) == int(viol.sum())


def test_commands_in_a_camera_dropout_are_unverifiable(tmp_path):
    lo, hi = 2.05, 3.55  # [s] after the first stamp: clouds dropped there
    t0 = int(topic_stamps(HANDOVER, "/joint_states")[0])

    def drop(topic: str, stamp: int, msg: dict) -> dict | None:
        return None if topic == "/human/points" and lo * 1e9 < stamp - t0 < hi * 1e9 else msg

    log = rewrite(HANDOVER, tmp_path / "dropout.mcap", drop)
    clouds = topic_stamps(log, "/human/points")
    code, verdict, df = verify(log, HANDOVER_CELL, tmp_path)
    assert code == 3
    rec = verdict["recordings"][0]
    k = int(np.argmax(np.diff(clouds)))
    last, nxt = int(clouds[k]), int(clouds[k + 1])
    period = load_config(HANDOVER_CELL).safety.max_cloud_period
    (gap,) = [u for u in rec["unverifiable"] if "camera dropout" in u["reason"]]
    assert gap["start_ns"] == last + round(period * 1e9) and gap["end_ns"] == nxt
    inside = (df["stamp_ns"] > gap["start_ns"]) & (df["stamp_ns"] < nxt)
    assert inside.sum() > 100 and (df.loc[inside, "status"] == "unverifiable").all()
    assert df.loc[inside, "reason"].str.startswith("cloud too old").all()
    assert gap["n_cycles"] == int(inside.sum())
    held = (df["stamp_ns"] > last) & (df["stamp_ns"] <= gap["start_ns"])
    assert held.sum() > 50 and (df.loc[held, "status"] != "unverifiable").all()  # the cloud is held 0.5 s
    assert rec["counts"]["violations"] == 0


# ---------------------------------------------------------------------- calibrated properties

STATE_PERIOD, COMMAND_OFFSET, CLOUD_PERIOD, CLOUD_OFFSET = 10 * MS, 5 * MS, 100 * MS, 2 * MS
T0 = 1_700_000_000_000_000_000


def write_control_log(path: Path, commands: Sequence[tuple[int, float]], u0: float, duration_ns: int) -> Path:
    """States at 100 Hz (fixed Q0), clouds at 10 Hz (HUMAN), commands (stamp [ns from T0], target)."""
    from logs.logwriter import JOINT_STATE_DEF, POINT_CLOUD2_DEF, cloud_msg, stamp

    w = Writer(str(path))
    js = w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_DEF)
    pc = w.register_msgdef("sensor_msgs/msg/PointCloud2", POINT_CLOUD2_DEF)

    def joint(ns, pos, vel):
        return {"header": {"stamp": stamp(ns), "frame_id": ""}, "name": PANDA, "position": pos, "velocity": vel, "effort": []}  # fmt: skip

    events = []
    for ns in range(0, duration_ns + 1, STATE_PERIOD):
        events.append((T0 + ns, 0, js, "/joint_states", joint(T0 + ns, list(Q0), [])))
    for ns, target in commands:
        events.append((T0 + ns, 1, js, "/joint_command", joint(T0 + ns, [], list(QD0 * (target / u0)))))
    for ns in range(CLOUD_OFFSET, duration_ns, CLOUD_PERIOD):
        events.append((T0 + ns, 2, pc, "/human/points", cloud_msg(T0 + ns, "panda_link0", HUMAN, LABELS)))
    for ns, _, sch, topic, msg in sorted(events, key=lambda e: (e[0], e[1])):
        w.write_message(topic, sch, msg, log_time=ns + 2 * MS, publish_time=ns)
    w.finish()
    return path


@pytest.fixture(scope="module")
def cal(tmp_path_factory):
    folder = tmp_path_factory.mktemp("instant")
    cfg = load_config(write_cell(folder))
    model = RobotModel.from_config(cfg)
    return folder, cfg, model, reference_utilisation(cfg, model)


DURATION = 600 * MS
N_COMMANDS = DURATION // STATE_PERIOD + 1  # commands at 0 (held by the first cloud), 5, 15, ..., 595 ms
PROPS = settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def command_stamps() -> list[int]:
    return [0] + [COMMAND_OFFSET + k * STATE_PERIOD for k in range(N_COMMANDS - 1)]


@PROPS
@given(
    targets=st.lists(st.floats(0.0, 1.3), min_size=N_COMMANDS, max_size=N_COMMANDS),
    pick=st.integers(1, N_COMMANDS - 1),
    where=st.floats(0.0, 1.0),
)
def test_a_copy_of_a_compliant_command_never_changes_the_verdict(cal, targets, pick, where):
    folder, cfg, model, u0 = cal
    targets = [min(t, 0.95) if k == pick else t for k, t in enumerate(targets)]  # the copied one is compliant
    cmds = list(zip(command_stamps(), targets))
    base = audit_recording([write_control_log(folder / "base.mcap", cmds, u0, DURATION)], cfg, model)
    # the copy goes between the two clouds around the original (a stamp no message has)
    lo = (cmds[pick][0] - CLOUD_OFFSET) // CLOUD_PERIOD * CLOUD_PERIOD + CLOUD_OFFSET
    hi = min(lo + CLOUD_PERIOD, DURATION - 8 * MS)  # before the next cloud and the last state
    at = lo + 1 + int(where * (hi - lo - 3))
    at += at % STATE_PERIOD in (0, COMMAND_OFFSET)  # a stamp no message has
    more = sorted([*cmds, (at, targets[pick])])
    copy = audit_recording([write_control_log(folder / "copy.mcap", more, u0, DURATION)], cfg, model)
    assert copy.exit_status == base.exit_status and base.exit_status in (0, 1)
    assert len(copy.cycles) == len(base.cycles) + 1
    assert (base.counts()["violations"] > 0) == (copy.counts()["violations"] > 0)


@pytest.mark.req("SSM-REQ-037")
@PROPS
@given(
    targets=st.lists(st.floats(0.05, 0.95), min_size=N_COMMANDS, max_size=N_COMMANDS),
    pick=st.integers(1, N_COMMANDS - 1),
    excess=st.floats(1e-3, 2.0),
)
def test_one_command_scaled_past_its_bound_always_exits_1(cal, targets, pick, excess):
    folder, cfg, model, u0 = cal
    cmds = list(zip(command_stamps(), targets))
    base = audit_recording([write_control_log(folder / "ok.mcap", cmds, u0, DURATION)], cfg, model)
    assert base.exit_status == 0
    df = base.cycles
    row = df[df["stamp_ns"] == T0 + cmds[pick][0]].iloc[0]
    assert "cloud" not in row["event"]  # between two clouds
    k = (1.0 / row["utilisation"]) * (1.0 + excess)  # > 1/delta of its cycle (utilisation > 1)
    cmds[pick] = (cmds[pick][0], targets[pick] * k)
    bad = audit_recording([write_control_log(folder / "bad.mcap", cmds, u0, DURATION)], cfg, model)
    assert bad.exit_status == 1
    viol = bad.cycles[bad.cycles["status"] == "violation"]
    assert T0 + cmds[pick][0] in set(viol["stamp_ns"])
