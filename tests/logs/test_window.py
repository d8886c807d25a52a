"""open_recording(window=...): windows of log time reproduce the single pass exactly (issue 8).

A log with every awkward feature near some window edge (camera dropout across an edge, NaN
state, repeated and backward stamps on states and clouds, empty clouds, dropped points, a
command stream that stops, a scaling topic) is read once in one pass and once window by
window; the concatenated cycles and the merged RecordingInfo must be equal, and the state
digests of neighbouring windows must chain.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from mcap.writer import CompressionType
from mcap_ros2.writer import Writer

from ssmcheck.logs import open_recording
from ssmcheck.logs.windowing import merge_windows

from .logwriter import (
    FLOAT64_DEF,
    JOINT_STATE_DEF,
    PANDA,
    POINT_CLOUD2_DEF,
    T0,
    cell,
    cloud_msg,
    human_points,
    stamp,
    traj,
    traj_d,
)

DURATION = 12.0  # [s]
COMMAND_STOP = 7.0  # [s] commands stop: later cycles are unverifiable (command too old)
DROPOUT = (3.05, 4.95)  # [s] no cloud in between (longer than max_cloud_period)
EMPTY = (1.45, 1.75)  # [s] clouds with zero points
CLOUD_END = 11.0  # [s] no cloud after: a gap at the end of the recording

RICH_CELL = """
[robot]
builtin = "panda"
base_frame = "panda_link0"
fixed_joints = {{ panda_finger_joint1 = 0.02 }}

[topics]
joint_states = "/joint_states"
joint_command = "/joint_command"
human_cloud = "/human/points"
scaling = "/scaling"

[safety]
stopping_time = {ts}

[labels]
0 = "skull_forehead"
3 = "upper_arm"
"""


def ns(t: float) -> int:
    return T0 + round(t * 1e9)


def _joint(t: float, q: np.ndarray, v: np.ndarray) -> dict:
    return {
        "header": {"stamp": stamp(ns(t)), "frame_id": ""},
        "name": PANDA,
        "position": list(q),
        "velocity": list(v),
        "effort": [],
    }


def _state_events(js) -> list[tuple]:
    out = []
    for k in range(int(DURATION * 100) + 1):
        t = k / 100
        q = traj(t, 7)
        if abs(t - 2.0) < 1e-9:  # a NaN state next to the cloud at 2.0 s
            q = q.copy()
            q[2] = math.nan
        out.append((ns(t) + 1_000_000, "/joint_states", js, _joint(t, q, traj_d(t, 7))))
        if t < COMMAND_STOP:
            out.append((ns(t) + 500_000, "/joint_command", js, _joint(t, [], traj_d(t, 7))))
    # a stamp repeated with other values, and a stamp that goes back by 50 ms
    out.append((ns(5.5) + 2_000_000, "/joint_states", js, _joint(5.5, traj(5.5, 7) + 1e-3, traj_d(5.5, 7))))
    out.append((ns(7.3) + 1_500_000, "/joint_states", js, _joint(7.25, traj(7.25, 7), traj_d(7.25, 7))))
    return out


def _cloud_events(pc) -> list[tuple]:
    out = []
    stamps = [k / 10 for k in range(int(CLOUD_END * 10) + 1) if not DROPOUT[0] < k / 10 < DROPOUT[1]]
    stamps += [6.0, 8.15]  # the same stamp twice; a stamp that goes back (logged after 8.2 is emitted)
    for i, t in enumerate(stamps):
        xyz, label = human_points(t)
        if EMPTY[0] < t < EMPTY[1]:
            xyz, label = xyz[:0], label[:0]
        elif i % 7 == 0:
            xyz = xyz.copy()
            xyz[:2] = math.nan
        log = ns(t) + 30_000_000 + (1_100_000_000 if abs(t - 8.15) < 1e-9 else 0)
        out.append((log, "/human/points", pc, cloud_msg(ns(t), "panda_link0", xyz, label)))
    return out


def write_rich_log(path: Path, chunk_size: int = 16 * 1024) -> Path:
    """The awkward log described in the module docstring (12 s, small chunks)."""
    writer = Writer(str(path), chunk_size=chunk_size, compression=CompressionType.ZSTD)
    js = writer.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_DEF)
    pc = writer.register_msgdef("sensor_msgs/msg/PointCloud2", POINT_CLOUD2_DEF)
    f64 = writer.register_msgdef("std_msgs/msg/Float64", FLOAT64_DEF)
    events = _state_events(js) + _cloud_events(pc)
    for k in range(int(DURATION * 20) + 1):
        t = k / 20
        events.append((ns(t) + 2_000_000, "/scaling", f64, {"data": 0.5 + 0.4 * math.sin(t)}))
    for i, (log, topic, schema, msg) in enumerate(sorted(events, key=lambda e: e[0])):
        writer.write_message(topic, schema, msg, log_time=log, publish_time=log, sequence=i)
    writer.finish()
    return path


def write_rich_cell(folder: Path, stopping_time: float = 0.25) -> Path:
    path = folder / "rich.toml"
    path.write_text(RICH_CELL.format(ts=stopping_time))
    return path


def windows_of(rec, window_s: float) -> list:
    t0, t1 = rec.log_time_span()
    k = math.ceil((t1 - t0) / (window_s * 1e9))
    edges = [t0 + (t1 - t0) * i // k for i in range(1, k)]
    return [(None, edges[0]), *zip(edges[:-1], edges[1:]), (edges[-1], None)]


def read_windows(path: Path, cfg, window_s: float, margin_ns: int | None = None):
    """(cycles, merged info, chain ok per edge, windows, reports) read window by window."""
    main = open_recording([path], cfg, PANDA, [False] * 7)
    windows = windows_of(main, window_s)
    cycles, reports = [], []
    for w in windows:
        rec = open_recording([path], cfg, PANDA, [False] * 7, window=w, margin_ns=margin_ns, hash_files=False)
        cycles += list(rec.cycles())
        reports.append(rec.window_report)
    chain = [reports[i].start_state == reports[i - 1].end_state for i in range(1, len(reports))]
    return cycles, merge_windows(main, reports), chain, windows, reports


def same_cycle(a, b) -> bool:
    def eq(x, y):
        if x is None or y is None:
            return x is None and y is None
        return np.array_equal(np.asarray(x), np.asarray(y), equal_nan=True)

    return (
        a.stamp_ns == b.stamp_ns
        and a.event == b.event
        and a.cloud_stamp_ns == b.cloud_stamp_ns
        and a.cloud_age == b.cloud_age
        and a.reason == b.reason
        and a.n_dropped == b.n_dropped
        and a.frame_id == b.frame_id
        and eq(a.q, b.q)
        and eq(a.qd_cmd, b.qd_cmd)
        and eq(a.qd_meas, b.qd_meas)
        and eq(a.points, b.points)
        and eq(a.region, b.region)
        and eq(a.delta_applied, b.delta_applied)
    )


@pytest.fixture(scope="module")
def rich(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rich")
    path = write_rich_log(folder / "rich.mcap")
    cfg = cell(extra={"topics": {"scaling": "/scaling"}})
    rec = open_recording([path], cfg, PANDA, [False] * 7)
    return path, cfg, list(rec.cycles()), rec.info


def test_the_log_has_every_feature(rich):
    _, _, cycles, info = rich
    reasons = " | ".join(c.reason or "" for c in cycles)
    assert "non-finite joint position" in reasons and "too old" in reasons
    assert "repeated with different values" in reasons and "went back" in reasons
    assert "same stamp twice" in reasons
    assert any(len(c.points) == 0 and c.reason is None for c in cycles)  # empty: checkable
    assert any("camera dropout" in g.reason for g in info.gaps)
    assert any("at the end of the recording" in g.reason for g in info.gaps)
    assert any("dropped" in n for n in info.notes) and any("out of order" in n for n in info.notes)
    assert sum(c.delta_applied is not None for c in cycles) > 0.9 * len(cycles)


@pytest.mark.parametrize("window_s", [0.9, 1.3, 2.0, 3.1])
def test_windows_reproduce_the_single_pass(rich, window_s):
    path, cfg, cycles, info = rich
    got, merged, chain, windows, reports = read_windows(path, cfg, window_s)
    assert len(windows) >= 4 and all(chain)
    assert [c.stamp_ns for c in got] == [c.stamp_ns for c in cycles]
    assert all(same_cycle(a, b) for a, b in zip(got, cycles))
    for key in (
        "first_ns",
        "last_ns",
        "gaps",
        "notes",
        "topics",
        "has_measured_velocity",
        "damage",
        "velocity_source",
        "has_scaling",
        "before_first_cloud_ns",
    ):
        assert getattr(merged, key) == getattr(info, key), key
    assert sum(r.n_cycles for r in reports) == len(cycles)


@pytest.mark.req("SSM-REQ-033")
def test_a_dropout_across_an_edge_is_reported_once(rich):
    path, cfg, _, info = rich
    _, merged, chain, windows, _ = read_windows(path, cfg, 0.9)
    inside = [w for w in windows[1:] if ns(DROPOUT[0]) < w[0] < ns(DROPOUT[1])]
    assert inside and all(chain)  # an edge falls inside the dropout
    assert (
        sum("camera dropout" in g.reason for g in merged.gaps)
        == sum("camera dropout" in g.reason for g in info.gaps)
        == 1
    )


def test_history_of_a_stopped_stream_comes_from_the_chunk_before(rich):
    from ssmcheck.logs.windowing import window_margin_ns

    path, cfg, cycles, _ = rich
    got, _, chain, windows, _ = read_windows(path, cfg, 0.9)
    assert any(w[0] is not None and w[0] - window_margin_ns(cfg) > ns(COMMAND_STOP) + 5e8 for w in windows)
    assert all(chain) and [c.reason for c in got] == [c.reason for c in cycles]


def test_a_margin_too_short_is_detected(rich):
    path, cfg, _, _ = rich
    _, _, chain, _, _ = read_windows(path, cfg, 0.9, margin_ns=0)
    assert not all(chain)  # the digests disagree: the caller must not trust these windows


def test_a_linear_only_file_is_not_windowable(tmp_path):
    from mcap.writer import Writer as McapWriter

    from ssmcheck.logs.source import MAGIC

    path = write_rich_log(tmp_path / "rich.mcap")
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])  # truncated: no summary
    assert McapWriter and data.startswith(MAGIC)
    rec = open_recording([cut], cell(extra={"topics": {"scaling": "/scaling"}}), PANDA, [False] * 7)
    assert not rec.windowable()
    with pytest.raises(ValueError):
        open_recording(
            [cut],
            cell(extra={"topics": {"scaling": "/scaling"}}),
            PANDA,
            [False] * 7,
            window=(None, T0 + 10**9),
        )
