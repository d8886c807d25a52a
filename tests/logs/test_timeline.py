"""The cycle timeline (CONTRACT §3): one cycle per cloud, command and joint-state stamp.

Most tests drive the CycleAssembler directly with hand-placed stamps (every expected number is
worked out here from the stamps); the partial-JointState tests go through a written MCAP log.
"""

from __future__ import annotations

import numpy as np
import pytest
from mcap_ros2.writer import Writer

from ssmcheck.config import SafetyConfig
from ssmcheck.errors import InputError
from ssmcheck.logs import open_recording
from ssmcheck.logs.assembler import CycleAssembler, PendingCloud, Sample, event_name

from .logwriter import JOINT_STATE_DEF, PANDA, POINT_CLOUD2_DEF, T0, cell, cloud_msg, human_points, stamp

MS = 1_000_000  # [ns]
SAFETY = SafetyConfig(stopping_time=0.25)  # max_state_age 20 ms, command 100 ms, cloud period 0.5 s


def assembler(n: int = 2, command: bool = True) -> CycleAssembler:
    return CycleAssembler(SAFETY, [False] * n, command, False, "/js", "/cmd", [f"j{i}" for i in range(n)])


def cloud(stamp_ns: int, k: int = 3) -> PendingCloud:
    return PendingCloud(
        stamp_ns, 0, stamp_ns, "base", np.full((k, 3), 0.5), np.zeros(k, dtype=np.int64), n_raw=k
    )


def q_of(t_ns: int) -> np.ndarray:
    """A linear joint trajectory [rad]: interpolation between states reproduces it exactly."""
    t = t_ns / 1e9
    return np.array([0.1 + 0.5 * t, -0.2 + 1.5 * t])


QD = np.array([0.5, 1.5])  # [rad/s] its velocity


def state(asm: CycleAssembler, t_ns: int) -> None:
    asm.add_state(Sample(t_ns, q_of(t_ns), QD.copy()), t_ns)


def command(asm: CycleAssembler, t_ns: int, scale: float = 1.0) -> None:
    asm.add_command(Sample(t_ns, q_of(t_ns), QD * scale), t_ns)


def run(asm: CycleAssembler) -> list:
    return list(asm.ready(0)) + list(asm.flush())


def test_event_names_keep_the_contract_order():
    assert event_name(7) == "cloud+command+state" and event_name(6) == "command+state"
    assert event_name(1) == "cloud" and event_name(4) == "state" and event_name(3) == "cloud+command"


@pytest.mark.req("SSM-REQ-037")
def test_stamps_shared_by_several_streams_make_one_cycle():
    asm = assembler()
    for k in range(11):
        state(asm, k * 10 * MS)
        command(asm, k * 10 * MS)
    asm.add_cloud(cloud(0))
    asm.add_cloud(cloud(50 * MS))
    cycles = run(asm)
    assert [c.stamp_ns for c in cycles] == [k * 10 * MS for k in range(11)]
    events = [c.event for c in cycles]
    assert events[0] == events[5] == "cloud+command+state"
    assert all(e == "command+state" for i, e in enumerate(events) if i not in (0, 5))
    assert all(c.reason is None for c in cycles)
    assert [c.cloud_stamp_ns for c in cycles] == [0] * 5 + [50 * MS] * 6
    assert [c.cloud_age for c in cycles] == pytest.approx(
        [k * 0.01 for k in range(5)] + [k * 0.01 for k in range(6)]
    )


@pytest.mark.req("SSM-REQ-037")
def test_states_at_another_rate_than_commands_are_interpolated_at_every_command():
    asm = assembler()
    for k in range(21):  # states at 100 Hz, 0..200 ms
        state(asm, k * 10 * MS)
    for k in range(1, 50):  # commands at 250 Hz, 4..196 ms
        command(asm, k * 4 * MS)
    asm.add_cloud(cloud(0))
    cycles = run(asm)
    stamps = sorted({k * 10 * MS for k in range(21)} | {k * 4 * MS for k in range(1, 50)})
    assert [c.stamp_ns for c in cycles] == stamps
    for c in cycles:
        # linear trajectory: the interpolation is exact, at a state's own stamp and between
        assert np.allclose(c.q, q_of(c.stamp_ns), atol=1e-12) and np.allclose(c.qd_meas, QD)
        on_state, on_command = (
            c.stamp_ns % (10 * MS) == 0,
            c.stamp_ns % (4 * MS) == 0 and 0 < c.stamp_ns < 200 * MS,
        )
        assert c.event == event_name((2 if on_command else 0) | (4 if on_state else 0) | (c.stamp_ns == 0))
        if c.stamp_ns >= 4 * MS:
            assert np.allclose(c.qd_cmd, QD)  # the held command
    # the very first cycle (the cloud at 0) has no command at or before it
    assert cycles[0].reason is not None and "no joint command" in cycles[0].reason


def test_a_cloud_exactly_at_a_command_stamp_is_one_cycle_of_age_zero():
    asm = assembler()
    for k in range(8):
        state(asm, k * 10 * MS)
    for k in range(7):
        command(asm, k * 10 * MS + 5 * MS)
    asm.add_cloud(cloud(25 * MS))
    cycles = run(asm)
    at = [c for c in cycles if c.stamp_ns == 25 * MS]
    assert len(at) == 1 and at[0].event == "cloud+command" and at[0].cloud_age == 0.0
    assert at[0].reason is None and np.allclose(at[0].q, q_of(25 * MS))


def test_a_command_before_the_first_cloud_is_not_audited_but_counted():
    asm = assembler()
    for k in range(10):
        state(asm, k * 10 * MS)
        command(asm, k * 10 * MS + 5 * MS)
    asm.add_cloud(cloud(42 * MS))
    cycles = run(asm)
    assert cycles[0].stamp_ns == 42 * MS and cycles[0].event == "cloud"
    assert all(c.stamp_ns >= 42 * MS for c in cycles)
    # stamps before 42 ms: states 0..40 (5) and commands 5..35 (4)
    assert asm.before_first_cloud == 9 and asm.first_cloud == 42 * MS


def test_the_last_commands_after_the_last_cloud_are_held_then_too_old():
    asm = assembler()
    for k in range(101):  # 0..1 s
        state(asm, k * 10 * MS)
        command(asm, k * 10 * MS)
    asm.add_cloud(cloud(0))
    asm.add_cloud(cloud(300 * MS))
    cycles = run(asm)
    for c in cycles[1:]:
        old = c.stamp_ns - 300 * MS > 500 * MS
        assert (c.reason is not None) == old
        if old:
            assert c.reason.startswith(f"cloud too old: {(c.stamp_ns - 300 * MS) / 1e9:.2f} s")
    gaps = asm.edge_gaps(0, 1000 * MS)
    assert [(g.start_ns, g.end_ns) for g in gaps] == [(800 * MS, 1000 * MS)]


@pytest.mark.req("SSM-REQ-037")
def test_a_dropout_is_unverifiable_from_the_last_cloud_plus_the_period():
    asm = assembler()
    for k in range(201):
        state(asm, k * 10 * MS)
        command(asm, k * 10 * MS)
    for t in (0, 100, 1900, 2000):
        asm.add_cloud(cloud(t * MS))
    cycles = run(asm)
    (gap,) = asm.gaps
    assert (gap.start_ns, gap.end_ns) == (600 * MS, 1900 * MS) and "1.80 s" in gap.reason
    bad = [c.stamp_ns for c in cycles if c.reason]
    assert bad == [k * 10 * MS for k in range(61, 190)]  # (600 ms, 1900 ms): strictly older than 0.5 s


def test_every_cycle_holding_one_cloud_shares_its_arrays():
    asm = assembler()
    for k in range(21):
        state(asm, k * 10 * MS)
        command(asm, k * 10 * MS)
    asm.add_cloud(cloud(0))
    asm.add_cloud(cloud(100 * MS))
    cycles = run(asm)
    first = [c for c in cycles if c.cloud_stamp_ns == 0]
    assert len(first) == 10 and all(
        c.points is first[0].points and c.region is first[0].region for c in first
    )
    assert cycles[-1].points is not first[0].points


def test_measured_velocity_is_interpolated_too():
    asm = assembler(command=False)
    for k in range(5):
        asm.add_state(Sample(k * 10 * MS, q_of(k * 10 * MS), np.array([k, 2.0 * k])), k * 10 * MS)
    asm.add_cloud(cloud(15 * MS))
    c = next(c for c in run(asm) if c.stamp_ns == 15 * MS)
    assert np.allclose(c.qd_meas, [1.5, 3.0]) and c.reason is None


# ---------------------------------------------------------------------- partial joint states

ARM = PANDA
FINGER = "panda_finger_joint1"


def write_split_states(
    path, *, finger_rate: float = 25.0, finger_stop: float | None = None, twice: bool = False
):
    """Arm states at 100 Hz and, separately on the same topic, the finger at finger_rate [Hz]."""
    w = Writer(str(path))
    js = w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_DEF)
    pc = w.register_msgdef("sensor_msgs/msg/PointCloud2", POINT_CLOUD2_DEF)
    events = []

    def js_msg(ns, names, pos, vel=0.0):
        # the velocity is the positions' own rate (the trust gate checks them against each other)
        return {"header": {"stamp": stamp(ns), "frame_id": ""}, "name": names, "position": pos,
                "velocity": [vel] * len(pos), "effort": []}  # fmt: skip

    for k in range(101):
        ns = T0 + k * 10 * MS
        names = ARM + ([ARM[0]] if twice and k == 50 else [])
        events.append((ns + MS, js, "/joint_states", js_msg(ns, names, [0.1 * (k / 100)] * len(names), 0.1)))
        cmd = js_msg(ns, ARM + [FINGER], [])  # one controller commands every joint
        cmd["velocity"] = [0.0] * 8
        events.append((ns + MS, js, "/joint_command", cmd))
    n_finger = int(finger_rate * 1.0) + 1
    for k in range(n_finger):
        t = k / finger_rate
        if finger_stop is not None and t > finger_stop:
            break
        ns = T0 + int(round(t * 1e9)) + 3 * MS  # off the arm's grid
        events.append((ns + MS, js, "/joint_states", js_msg(ns, [FINGER], [0.01 + 0.02 * t], 0.02)))
    for k in range(11):
        ns = T0 + k * 100 * MS + 7 * MS
        xyz, label = human_points(k / 10)
        events.append((ns + 20 * MS, pc, "/human/points", cloud_msg(ns, "panda_link0", xyz, label)))
    for ln, sch, topic, msg in sorted(events, key=lambda e: e[0]):
        w.write_message(topic, sch, msg, log_time=ln, publish_time=ln)
    w.finish()
    return path


def read_split(path):
    """The recording and its cycles up to 0.99 s (after it the arm has no state after: the end)."""
    rec = open_recording([path], cell(), ARM + [FINGER], [False] * 8)
    cycles = list(rec.cycles())
    tail = [c for c in cycles if c.stamp_ns > T0 + 990 * MS]
    assert tail and all(
        "no joint state on /joint_states" in c.reason for c in tail if c.stamp_ns > T0 + 1000 * MS
    )
    return rec, [c for c in cycles if c.stamp_ns <= T0 + 990 * MS]


@pytest.mark.req("SSM-REQ-039")
def test_partial_joint_states_merge_each_joint_from_its_own_messages(tmp_path):
    rec, cycles = read_split(write_split_states(tmp_path / "split.mcap", finger_rate=100.0))
    assert len(cycles) > 100 and all(c.reason is None for c in cycles), {c.reason for c in cycles}
    for c in cycles:
        t = (c.stamp_ns - T0) / 1e9
        # arm: linear 0.1 t on the 10 ms grid; finger: 0.01 + 0.02 t on its own grid (+3 ms)
        assert np.allclose(c.q[:7], 0.1 * t, atol=1e-12)
        assert c.q[7] == pytest.approx(0.01 + 0.02 * (t - 0.003), abs=1e-12)
    assert not rec.info.damage
    assert rec.info.before_first_cloud_ns == 7 * MS  # first message at T0, first cloud at T0 + 7 ms


@pytest.mark.req("SSM-REQ-039")
def test_each_joint_has_its_own_max_state_age(tmp_path):
    # the finger at 25 Hz: 40 ms between its states, more than twice max_state_age (20 ms)
    _, cycles = read_split(write_split_states(tmp_path / "slow.mcap", finger_rate=25.0))
    bad = [c for c in cycles if c.reason]
    good = [c for c in cycles if not c.reason]
    assert bad and good
    for c in bad:
        assert "stale joint state on /joint_states (panda_finger_joint1)" in c.reason
    for c in good:  # within 20 ms of a finger state on both sides
        t = (c.stamp_ns - T0) / 1e9 - 0.003
        before, after = np.floor(t * 25 + 1e-9) / 25, np.ceil(t * 25 - 1e-9) / 25
        assert t - before <= 0.02 + 1e-9 and after - t <= 0.02 + 1e-9


def test_a_joint_that_stops_publishing_makes_the_rest_unverifiable(tmp_path):
    _, cycles = read_split(write_split_states(tmp_path / "stop.mcap", finger_rate=100.0, finger_stop=0.5))
    late = [c for c in cycles if (c.stamp_ns - T0) / 1e9 > 0.53]
    assert late and all(c.reason and "panda_finger_joint1" in c.reason for c in late)


@pytest.mark.req("SSM-REQ-039")
def test_a_joint_named_twice_in_one_message_is_an_input_error(tmp_path):
    rec = open_recording(
        [write_split_states(tmp_path / "twice.mcap", twice=True)], cell(), ARM + [FINGER], [False] * 8
    )
    with pytest.raises(InputError, match="duplicate joint names in one message: panda_joint1"):
        list(rec.cycles())


def test_a_joint_never_published_is_an_input_error_naming_it(tmp_path):
    path = write_split_states(tmp_path / "arm.mcap", finger_rate=100.0)
    rec = open_recording([path], cell(), ARM + [FINGER, "panda_finger_joint2"], [False] * 9)
    with pytest.raises(InputError, match="panda_finger_joint2"):
        list(rec.cycles())


def test_a_late_stamp_behind_the_checked_cycles_is_unverifiable_not_dropped():
    asm = assembler()
    for k in range(31):
        state(asm, k * 10 * MS)
        command(asm, k * 10 * MS)
    asm.add_cloud(cloud(0))
    asm.add_cloud(cloud(150 * MS))
    first = list(asm.ready(10**12))  # everything emitted, the first cloud pruned
    asm.add_command(Sample(105 * MS, q_of(105 * MS), QD.copy()), 10**12)  # the clock went back
    (late,) = list(asm.flush())
    assert len(first) == 31 and late.stamp_ns == 105 * MS and late.reason
    assert "behind the cycles already checked" in late.reason or "non-monotonic" in late.reason
