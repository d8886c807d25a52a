"""Motion plausibility (CONTRACT §3): velocity vs positions, joint limits, held joints."""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ssmcheck.errors import InputError
from ssmcheck.logs.plausibility import (
    GROSS_EXCESS_M,
    GROSS_EXCESS_RAD,
    MIN_WINDOW_STATES,
    NEGLIGIBLE,
    WINDOW_NS,
    JointLimits,
    MotionChecker,
    PositionVelocity,
    _disagree,
    central_difference,
    wrap_angle,
)
from ssmcheck.logs.state_gate import StateGate

T0 = 1_700_000_000_000_000_000
MS = 1_000_000  # [ns]
NAMES = ("j1", "j2")
LIMITS = JointLimits(NAMES, np.array([-2.0, -1.0]), np.array([2.0, 1.0]), (False, False))


def checker(limits=LIMITS, continuous=(False, False), held=None, joint_map=None):
    return MotionChecker(NAMES, limits, continuous, held or {}, joint_map or {}, "/joint_states")


def driver_log(rate_hz=1000.0, duration=2.0, lag_s=0.0, zero_velocity=False, cutoff_hz=None):
    """A 1 kHz driver: q = 1.2 sin(2 t) (peak 2.4 rad/s, 4.8 rad/s^2), its velocity filtered.

    cutoff_hz: a first-order low-pass on the true velocity (the lag of a real driver's
    filter is 1 / (2 pi f_c)); lag_s: a pure delay on top.
    """
    t = np.arange(0.0, duration, 1.0 / rate_hz)
    q = np.stack([1.2 * np.sin(2 * t), 0.4 * np.cos(3 * t)], axis=1)
    qd = np.stack([2.4 * np.cos(2 * (t - lag_s)), -1.2 * np.sin(3 * (t - lag_s))], axis=1)
    if cutoff_hz is not None:
        a = 1.0 / (1.0 + rate_hz / (2 * math.pi * cutoff_hz))
        for k in range(1, len(t)):
            qd[k] = qd[k - 1] + a * (qd[k] - qd[k - 1])
    if zero_velocity:
        qd[:] = 0.0
    stamps = T0 + np.round(t * 1e9).astype(np.int64)
    return stamps, q, qd


def feed(c, stamps, q, qd):
    for s, a, b in zip(stamps, q, qd):
        c.add(int(s), a, b, file="run.mcap")


def test_filtered_slightly_lagging_velocity_at_1khz_passes():
    """A 50 Hz first-order filter (3.2 ms lag) plus 2 ms of transport delay: plausible."""
    stamps, q, qd = driver_log(cutoff_hz=50.0, lag_s=0.002)
    c = checker()
    feed(c, stamps, q, qd)
    assert c.finish() == []


@pytest.mark.req("SSM-REQ-081")
def test_zero_velocity_on_a_moving_robot_is_an_input_error_naming_joint_and_time():
    stamps, q, qd = driver_log(zero_velocity=True)
    with pytest.raises(InputError) as err:
        feed(checker(), stamps, q, qd)
    line = err.value.one_line()
    assert line.startswith("input error: run.mcap: /joint_states: the measured velocity of joint j1")
    # the first full window: 3 states suffice once 2.4 rad/s * dt exceeds 5 mrad: at t = 2 ms
    assert "t = 0.000 s after the first joint state" in line and "integrates to 0," in line
    assert "velocity_from_positions = true" in line


@pytest.mark.req("SSM-REQ-081")
def test_the_tolerance_is_exactly_the_contracts():
    """qd 19.9 % above the ramp's slope passes (relative tolerance 0.2), 21 % fails.

    The absolute part max(0.005, .) lets the shortest windows pass; the first window where
    0.21 * dq exceeds both is 0.03 s long (3 states at 10 ms, dq = 0.03: tolerance 0.006).
    """

    def run(v):
        c = checker()
        for k in range(11):  # 11 states over 0.1 s: q ramps by 0.1 rad, qd constant v
            c.add(T0 + k * 10_000_000, np.array([0.01 * k, 0.0]), np.array([v, 0.0]))

    run(1.0 + 0.199)  # integral 0.1199, moved 0.1: miss 0.0199 < 0.02
    with pytest.raises(
        InputError,
        match=r"and 0.030 s later: the velocity integrates to 0.0363, the position changed by 0.03 \(tolerance 0.006\)",
    ):
        run(1.21)


def test_a_still_robot_with_velocity_noise_passes():
    rng = np.random.default_rng(5)
    c = checker()
    for k in range(2000):
        c.add(T0 + k * 1_000_000, np.array([0.3, -0.2]), rng.normal(0, 0.02, 2))
    assert c.finish() == []


def test_continuous_joints_integrate_across_the_wrap():
    c = checker(limits=None, continuous=(True, False))
    for k in range(400):  # 10 rad/s through +-pi
        t = k * 0.001
        c.add(
            T0 + k * 1_000_000,
            np.array([(3.0 + 10 * t + math.pi) % (2 * math.pi) - math.pi, 0.0]),
            np.array([10.0, 0.0]),
        )


@pytest.mark.req("SSM-REQ-082")
def test_small_limit_excesses_are_listed_gross_ones_are_errors_with_a_degrees_hint():
    c = checker()
    c.add(T0, np.array([2.03, 0.0]), None)
    c.add(T0 + 1_000_000, np.array([2.05, -1.01]), None)
    c.add(T0 + 2_000_000, np.array([2.04, 0.0]), None)
    lines = c.finish()  # one line per joint, by name
    assert len(lines) == 2
    assert lines[0].startswith(
        "joint j1 lies outside its URDF limit by up to 0.05 rad (value 2.05 rad, limit 2 rad"
    )
    assert lines[1].startswith("joint j2 lies outside its URDF limit by up to 0.01 rad (value -1.01 rad")
    with pytest.raises(
        InputError, match=r"joint j1 = 57.3 rad .* beyond its URDF limit 2 rad .*read as degrees"
    ):
        checker().add(T0, np.array([57.3, -30.0]), None)  # 1 rad and -0.52 rad in degrees
    with pytest.raises(InputError) as err:  # 200 degrees = 3.49 rad: beyond the limit either way
        checker().add(T0, np.array([200.0, 0.0]), None)
    assert "degrees" not in err.value.one_line()


def test_prismatic_limits_use_half_a_metre():
    lim = JointLimits(("slide",), np.array([0.0]), np.array([0.5]), (True,))
    c = MotionChecker(("slide",), lim, (False,), {}, {}, "/js")
    c.add(T0, np.array([0.9]), None)  # 0.4 m beyond: listed
    assert "0.4 m" in c.finish()[0]
    with pytest.raises(InputError, match="slide = 1.1 m .* 0.6 m beyond"):
        MotionChecker(("slide",), lim, (False,), {}, {}, "/js").add(T0, np.array([1.1]), None)


@pytest.mark.req("SSM-REQ-083")
def test_held_joint_contradicted_by_the_log_is_an_input_error():
    lim = JointLimits(NAMES, LIMITS.lower, LIMITS.upper, (False, False), frozenset({"finger"}))
    c = MotionChecker(
        NAMES, lim, (False, False), {"finger": 0.04, "wrist": 0.5}, {"log_wrist": "wrist"}, "/js"
    )
    c.check_held(T0, ["j1", "finger", "log_wrist"], np.array([0.0, 0.0405, 0.509]))  # within 1 mm, 0.01 rad
    with pytest.raises(InputError, match=r"joint finger is held at 0.04 m .* the log gives 0.042 m"):
        c.check_held(T0 + 1, ["finger"], np.array([0.042]))
    with pytest.raises(InputError, match=r"joint wrist is held at 0.5 rad .* gives 0.52 rad"):
        c.check_held(T0 + 2, ["log_wrist"], np.array([0.52]))


def test_central_difference_against_the_analytic_velocity():
    stamps, q, _ = driver_log(duration=0.5)
    pv = PositionVelocity((False, False))
    out = []
    for s, a in zip(stamps, q):
        out += pv.add(int(s), a)
    out += pv.finish()
    assert [o.stamp_ns for o in out] == [int(s) for s in stamps]
    t = (stamps - T0) / 1e9
    exact = np.stack([2.4 * np.cos(2 * t), -1.2 * np.sin(3 * t)], axis=1)
    got = np.array([o.qd for o in out])
    # central: error ~ q''' h^2 / 6 = 9.6 * 1e-6 / 6; the two ends are one-sided: ~ q'' h / 2
    np.testing.assert_allclose(got[1:-1], exact[1:-1], atol=2e-6)
    np.testing.assert_allclose(got[[0, -1]], exact[[0, -1]], atol=3e-3)


def test_central_difference_wraps_continuous_joints():
    qd = central_difference(0, np.array([3.1]), 10_000_000, np.array([-3.1]), np.array([True]))
    assert qd[0] == pytest.approx((2 * math.pi - 6.2) / 0.01)


@pytest.mark.req("SSM-REQ-081")
def test_gate_with_velocity_from_positions_skips_the_check_and_says_so():
    stamps, q, qd = driver_log(zero_velocity=True, duration=0.2)
    gate = StateGate(NAMES, LIMITS, (False, False), {}, {}, "/js", velocity_from_positions=True)
    out = []
    for s, a, b in zip(stamps, q, qd):
        out += gate.add(int(s), a, b, (list(NAMES), a))
    out += gate.finish()
    assert len(out) == len(stamps) and abs(out[100].state.qd[0] - 2.4 * math.cos(0.2)) < 1e-4
    assert gate.excesses() == {}  # the verdict's assumption line comes from the audit (tests/audit)


@settings(max_examples=60, deadline=None)
@given(
    amp=st.floats(0.05, 2.0),
    freq=st.floats(0.2, 3.0),
    lag_ms=st.floats(0.0, 4.0),
)
def test_any_smooth_motion_with_a_few_ms_of_lag_passes(amp, freq, lag_ms):
    """|int qd dt - dq| ~ lag * |dqd| <= 4 ms * 0.1 s * amp w^2 (w <= 19 rad/s: within tolerance)."""
    t = np.arange(0.0, 0.6, 0.001)
    w = 2 * math.pi * freq
    if lag_ms * 1e-3 * 0.1 * amp * w**2 > 0.005:
        return  # beyond the contract's promise ("a few ms" at moderate accelerations)
    q = np.stack([amp * np.sin(w * t), np.zeros_like(t)], axis=1)
    qd = np.stack([amp * w * np.cos(w * (t - lag_ms * 1e-3)), np.zeros_like(t)], axis=1)
    feed(checker(limits=None), T0 + np.round(t * 1e9).astype(np.int64), q, qd)


def _degrees_log(path, rate_hz=1000, duration=0.5, degrees=True):
    """A real-format log whose driver publishes positions in degrees and velocities in deg/s."""
    from mcap_ros2.writer import Writer

    from .logwriter import JOINT_STATE_DEF, PANDA, POINT_CLOUD2_DEF, cloud_msg, stamp

    q0 = np.array([0.1, -0.4, 0.05, -2.0, 0.1, 1.8, 0.6])
    w = Writer(str(path))
    js = w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_DEF)
    pc = w.register_msgdef("sensor_msgs/msg/PointCloud2", POINT_CLOUD2_DEF)
    for k in range(int(duration * rate_hz) + 1):
        ns = T0 + k * (1_000_000_000 // rate_hz)
        t = k / rate_hz
        q, qd = q0.copy(), np.zeros(7)
        q[0], qd[0] = 0.1 + 0.5 * math.sin(2 * t), math.cos(2 * t)
        msg = {
            "header": {"stamp": stamp(ns), "frame_id": ""},
            "name": PANDA,
            "position": list(np.degrees(q) if degrees else q),
            "velocity": list(np.degrees(qd) if degrees else qd),
            "effort": [],
        }
        w.write_message("/joint_states", js, msg, log_time=ns + 1_000_000)
        if k % (rate_hz // 10) == 0:
            cloud = cloud_msg(ns, "panda_link0", np.array([[0.6, 0.1, 0.5]]), np.array([3]))
            w.write_message("/human/points", pc, cloud, log_time=ns + 2_000_000)
    w.finish()
    return path


@pytest.mark.req("SSM-REQ-082")
def test_a_degrees_log_is_an_input_error_with_the_degrees_hint(tmp_path, panda_model):
    """Through the real reader with the model's limits (the audit's hook passes them)."""
    from ssmcheck.logs import open_recording

    from .logwriter import cell

    path = _degrees_log(tmp_path / "degrees.mcap")
    limits = JointLimits.of(panda_model)
    rec = open_recording(
        [path], cell(command=False), panda_model.joint_names, panda_model.continuous, limits=limits
    )
    with pytest.raises(InputError) as err:
        list(rec.cycles())
    line = err.value.one_line()
    # 0.1 rad logged as 5.72958 "rad": 2.832 beyond the limit 2.8973 (independently: 180/pi * 0.1)
    assert f"input error: {path}: /joint_states: joint panda_joint1 = 5.72958 rad at t = 0.000 s" in line
    assert "lies 2.832 rad beyond its URDF limit 2.8973 rad [-2.8973, 2.8973]" in line
    assert "the positions fit the limits when read as degrees" in line


def test_the_same_log_in_radians_passes_with_limits(tmp_path, panda_model):
    """The radian version: consistent velocity, within the limits (joint 4 at -2.0): no error."""
    from ssmcheck.logs import open_recording

    from .logwriter import cell

    path = _degrees_log(tmp_path / "r.mcap", degrees=False)
    limits = JointLimits.of(panda_model)
    rec = open_recording(
        [path], cell(command=False), panda_model.joint_names, panda_model.continuous, limits=limits
    )
    cycles = list(rec.cycles())  # every joint state (1 kHz) from the first cloud on, 6 clouds
    assert len(cycles) == 501 and sum("cloud" in c.event for c in cycles) == 6
    assert all(c.reason is None for c in cycles)
    assert not [n for n in rec.info.notes if "outside its URDF limit" in n]


@pytest.fixture(scope="module")
def panda_model():
    from ssmcheck.robot import RobotModel

    return RobotModel.from_builtin("panda", fixed_joints={"panda_finger_joint1": 0.02})


def test_gate_checks_each_joint_group_of_partial_messages_on_its_own():
    """An arm message and a gripper message on one topic: each group's velocity is checked
    against its own positions; the joints a message does not carry are not read as 0."""
    gate = StateGate(NAMES, LIMITS, (False, False), {}, {}, "/js", velocity_from_positions=False)
    for k in range(200):
        t = k / 1000
        q = np.array([0.5 * math.sin(t), 0.0])
        qd = np.array([0.5 * math.cos(t), 0.0])
        gate.add(T0 + k * 1_000_000, q, qd, ([NAMES[0]], q[:1]), joints=(0,))
        q2 = np.array([0.0, 0.3 + 0.1 * t])
        gate.add(T0 + k * 1_000_000 + 500_000, q2, np.array([0.0, 0.1]), ([NAMES[1]], q2[1:]), joints=(1,))
    # a group whose velocity is zero while it moves is still caught
    with pytest.raises(InputError, match="disagrees with its positions"):
        for k in range(200):
            q2 = np.array([0.0, 0.3 + 2.0 * k / 1000])
            gate.add(T0 + 10**9 + k * 1_000_000, q2, np.zeros(2), ([NAMES[1]], q2[1:]), joints=(1,))


# ---------------------------------------------------------------- the float path vs numpy


class NumpyChecker(MotionChecker):
    """MotionChecker with its limit and velocity checks as written before the float path
    (numpy on every sample, 0ff892a): the reference the float path must match exactly."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._ref_window = deque()
        self._ref_last = None

    def _check_limits(self, stamp_ns, q, file):
        lim = self.limits
        with np.errstate(invalid="ignore"):
            below, above = lim.lower - q, q - lim.upper
        excess = np.where(np.isfinite(q), np.fmax(np.fmax(below, above), 0.0), 0.0)
        for k in np.nonzero(excess > NEGLIGIBLE)[0]:
            limit = float(lim.lower[k] if below[k] > 0 else lim.upper[k])
            gross = GROSS_EXCESS_M if lim.prismatic[k] else GROSS_EXCESS_RAD
            if excess[k] > gross:
                raise self._gross(int(k), stamp_ns, q, limit, file)
            best = self._excess.get(int(k))
            if best is None or excess[k] > best[0]:
                self._excess[int(k)] = (float(excess[k]), float(q[k]), limit, stamp_ns)

    def _check_velocity(self, t, q, qd, file):
        if qd is None or not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            self._ref_window.clear()
            self._ref_last = None
            return
        last = self._ref_last
        if last is not None and t == last[0]:
            return
        if last is None or t < last[0]:
            self._ref_window.clear()
            U, I = q.astype(float).copy(), np.zeros(q.shape)
        else:
            t0, q0, qd0 = last
            dq = np.where(self.continuous, wrap_angle(q - q0), q - q0)
            U = self._ref_window[-1][1] + dq
            I = self._ref_window[-1][2] + 0.5 * (qd0 + qd) * ((t - t0) / 1e9)
        self._ref_last = (t, q, qd)
        window = self._ref_window
        window.append((t, U, I))
        while t - window[0][0] > WINDOW_NS:
            window.popleft()
        if len(window) >= MIN_WINDOW_STATES:
            self._compare(window[0], window[-1], file)


def _bits(values):
    return np.asarray(values, dtype=np.float64).tobytes()


def _window_state(c):
    """The velocity window (stamps, U and I bit for bit) and the last stamp integrated."""
    if isinstance(c, NumpyChecker):
        window, last = c._ref_window, None if c._ref_last is None else c._ref_last[0]
    else:
        window, last = c._window, None if c._last is None else c._last.t
    return [(t, _bits(u), _bits(i)) for t, u, i in window], last


def _outcome(c, samples):
    """Per sample the window state, up to the first sample c rejects; that sample's index and
    error text (None, None: all pass), and what c.excesses() then holds."""
    states = []
    for i, (t, q, qd) in enumerate(samples):
        try:
            c.add(t, q, qd, file="run.mcap")
        except InputError as exc:
            return states, i, exc.one_line(), c.excesses()
        states.append(_window_state(c))
    return states, None, None, c.excesses()


SPECIAL = st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 1.5e308, 1e-300, -0.0, math.pi])


@st.composite
def joint_streams(draw):
    """A stream of joint states: a random walk with velocities that are right, zero, scaled or
    noise, stamps that step, repeat, go back or jump a window; sometimes a special value, an
    excess, float32 or int arrays; continuous joints and limits (finite, none, NaN) at random."""
    n = draw(st.integers(1, 4))
    continuous = tuple(draw(st.lists(st.booleans(), min_size=n, max_size=n)))
    bound = st.one_of(st.floats(0.1, 4.0), st.just(math.inf), st.just(math.nan))
    upper = np.array(draw(st.lists(bound, min_size=n, max_size=n)))
    lower = -np.array(draw(st.lists(bound, min_size=n, max_size=n)))
    prismatic = tuple(draw(st.lists(st.booleans(), min_size=n, max_size=n)))
    limits = draw(
        st.sampled_from([None, JointLimits(tuple(f"j{i}" for i in range(n)), lower, upper, prismatic)])
    )
    scale = draw(st.sampled_from([1.0, 0.0, 1.15, 1.3, -1.0]))
    t, q = T0, np.array(draw(st.lists(st.floats(-2.0, 2.0), min_size=n, max_size=n)))
    samples = []
    for _ in range(draw(st.integers(1, 40))):
        step = draw(st.sampled_from([1_000_000, 5_000_000, 10_000_000, 0, -3_000_000, 150_000_000]))
        dq = np.array(draw(st.lists(st.floats(-0.2, 0.2), min_size=n, max_size=n)))
        t, q = t + step, q + dq
        qd = dq / (step / 1e9) * scale if step > 0 else np.zeros(n)
        qd = qd + np.array(draw(st.lists(st.floats(-0.05, 0.05), min_size=n, max_size=n)))
        pos, vel = q.copy(), qd.copy()
        for values in (pos, vel):  # a special value now and then, sometimes two (a sum overflows)
            for _ in range(draw(st.sampled_from([0] * 6 + [1, 2]))):
                values[draw(st.integers(0, n - 1))] = draw(SPECIAL)
        kind = draw(st.sampled_from(["f64"] * 8 + ["f32", "int", "none"]))
        with np.errstate(all="ignore"):  # special values do not fit float32 or int64
            if kind == "f32":
                pos, vel = pos.astype(np.float32), vel.astype(np.float32)
            elif kind == "int":
                pos, vel = (np.round(np.nan_to_num(a)).astype(np.int64) for a in (pos, vel))
        samples.append((t, pos, None if kind == "none" else vel))
    return n, continuous, limits, samples


@settings(max_examples=400, deadline=None)
@given(joint_streams())
def test_the_float_path_rejects_and_lists_exactly_what_numpy_did(stream):
    """The same window (bit for bit) after every sample, the same first rejected sample and
    error text, the same excesses: on floats, numpy's element-wise operations (float64, no
    continuous joint) give the same bits."""
    n, continuous, limits, samples = stream
    names = tuple(f"j{i}" for i in range(n))
    with np.errstate(all="ignore"):
        got = _outcome(MotionChecker(names, limits, continuous, {}, {}, "/js"), samples)
        want = _outcome(NumpyChecker(names, limits, continuous, {}, {}, "/js"), samples)
    assert got == want


def test_the_reference_comparison_sees_a_wrong_integral_and_an_overflowing_sum():
    """The comparison above can fail: a velocity 30 % high is rejected by both paths at the
    same sample with the same text (a float path that missed it would differ), and finite
    positions whose float sum overflows are integrated (not taken as non-finite) by both."""
    samples = [(T0 + k * 10_000_000, np.array([0.01 * k]), np.array([1.3])) for k in range(11)]
    got = _outcome(MotionChecker(("j0",), None, (False,), {}, {}, "/js"), samples)
    want = _outcome(NumpyChecker(("j0",), None, (False,), {}, {}, "/js"), samples)
    assert got == want and got[1] is not None
    assert _outcome(MotionChecker(("j0",), None, (False,), {}, {}, "/js"), samples[:2]) != want
    huge = [(T0 + k * 10_000_000, np.array([1e308, 1e308]), np.zeros(2)) for k in range(4)]
    got = _outcome(MotionChecker(NAMES, None, (False, False), {}, {}, "/js"), huge)
    assert got == _outcome(NumpyChecker(NAMES, None, (False, False), {}, {}, "/js"), huge)
    assert len(got[0][-1][0]) == 4  # all four in the window


@settings(max_examples=300, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.one_of(st.floats(-4, 4), st.floats()),
            st.one_of(st.floats(-4, 4), st.floats()),
            st.floats(-1, 1),
            st.sampled_from([0.0, 0.5, 0.8, 1.0, 1.2, 1.25, 2.0]),
        ),
        min_size=1,
        max_size=5,
    ),
    st.sampled_from([0.0, 0.005, -0.005, 0.004999999, 0.005000001, math.nan]),
)
def test_the_float_window_test_is_numpys(values, near):
    """_disagree(a, b) is True exactly when MotionChecker._compare (numpy) finds a joint out
    of tolerance: random entries, and entries within an ulp of either tolerance (the integral
    moved * f + near, f around 1 + REL_TOL, near around ABS_TOL)."""
    ua, ia = [v[0] for v in values], [v[1] for v in values]
    ub = [u + v[2] for u, v in zip(ua, values)]
    ib = [i + v[2] * v[3] + near for i, v in zip(ia, values)]
    a, b = (0, ua, ia), (10_000_000, ub, ib)
    c = MotionChecker(tuple(f"j{k}" for k in range(len(ua))), None, (False,) * len(ua), {}, {}, "/js")
    with np.errstate(all="ignore"):
        try:
            c._compare((0, np.array(ua), np.array(ia)), (10_000_000, np.array(ub), np.array(ib)), None)
            numpy_bad = False
        except InputError:
            numpy_bad = True
    assert _disagree(a, b) == numpy_bad


def test_a_sample_of_another_length_fails_as_numpy_did():
    """Not a log's case (the gate gives every sample the group's length), but the float path
    must not zip over it: the same numpy broadcasting error as before."""

    def error(cls, limits, second):
        c = cls(NAMES, limits, (False, False), {}, {}, "/js")
        try:
            for k, q in enumerate([np.zeros(2), np.zeros(2), second]):
                c.add(T0 + k * MS, q, q * 0.0)
        except ValueError as exc:
            return str(exc)
        return None

    for limits in (None, LIMITS):
        want = error(NumpyChecker, limits, np.zeros(3))
        assert want is not None and error(MotionChecker, limits, np.zeros(3)) == want
