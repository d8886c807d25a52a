"""The suite's ground truth is itself checked: hand B(q) and Jacobians against pinocchio, the
byte-level damage against mcap's own reader, the generated logs read back, the tool hash.
Then single cases that show requirements no other test shows."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pinocchio as pin
import pytest
from mcap.reader import make_reader

from ssmcheck.qualify import cases_exact, damage, environment
from ssmcheck.qualify.cases_inputs import base_plan
from ssmcheck.qualify.kit import all_cases
from ssmcheck.qualify.robots import ANNEX_A, PlanarArm, region_constant
from ssmcheck.qualify.rosgen import T0, write_log
from ssmcheck.qualify.suite import run_case


@pytest.mark.parametrize("arm", [PlanarArm((0.5,), (2.0,)), PlanarArm((0.4, 0.3), (3.0, 1.5))])
def test_hand_inertia_and_jacobians_match_pinocchio(arm, tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(arm.urdf())
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    tip = model.getFrameId("tip")
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-2, 2, model.nq)
        b = pin.crba(model, data, q)
        assert np.allclose(np.triu(b) + np.triu(b, 1).T, arm.inertia(q), atol=1e-12)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        jac = pin.getFrameJacobian(model, data, tip, pin.LOCAL_WORLD_ALIGNED)[:3]
        assert np.allclose(
            np.reshape(jac, (3, -1)), arm.point_jacobian(q, len(arm.lengths) - 1, 1.0), atol=1e-12
        )
        assert np.allclose(data.oMf[tip].translation, arm.point(q, len(arm.lengths) - 1, 1.0), atol=1e-12)


def test_one_joint_formula_is_the_textbook_one():
    case = cases_exact.OneJoint(omega=1.0)
    c = 150 / math.sqrt(30_000)
    assert case.allowed() == pytest.approx(0.3 / 0.25 + c * math.sqrt(1 / 2.0), rel=1e-15)
    assert region_constant("face", transient=True) == (65 / math.sqrt(75_000), 0.0)
    assert region_constant("hand", transient=True) == (280 / math.sqrt(75_000), 1 / 0.6)
    assert len(ANNEX_A) == 12


def test_generated_log_reads_back_with_mcaps_reader(tmp_path):
    plan = base_plan()
    log = write_log(tmp_path / "run.mcap", plan)
    with open(log, "rb") as f:
        reader = make_reader(f)
        topics = [c.topic for _, c, _ in reader.iter_messages()]
        summary = reader.get_summary()
    assert topics.count("/joint_states") == topics.count("/joint_command") == len(plan.state_times()) == 51
    assert topics.count("/human/points") == len(plan.cloud_times()) == 11
    assert summary.statistics.message_start_time == T0 + 500_000
    spans = damage.chunk_spans(log.read_bytes())
    assert [s for s, _ in spans] == sorted(ix.chunk_start_offset for ix in summary.chunk_indexes)


def _decoded(log):
    from mcap_ros2.decoder import DecoderFactory

    with open(log, "rb") as f:
        return [
            (c.topic, m.log_time, d)
            for _, c, m, d in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages()
        ]


def test_the_0_2_generator_options_write_what_they_say(tmp_path):
    """The log options the 0.2.0 cases rely on, read back with mcap's own decoder."""
    import dataclasses

    from ssmcheck.qualify.cases_rules import SPIKE_T, _spiked
    from ssmcheck.qualify.rosgen import StaticTransform, stamp_ns

    plan = base_plan(command_qd=_spiked, split_states=True)
    msgs = _decoded(write_log(tmp_path / "a.mcap", plan))
    commands = {
        m.header.stamp.sec * 10**9 + m.header.stamp.nanosec: m.velocity[0]
        for t, _, m in msgs
        if t == "/joint_command"
    }
    assert {k for k, v in commands.items() if v != 1.0} == {stamp_ns(SPIKE_T)} and commands[
        stamp_ns(SPIKE_T)
    ] == 6.0
    states = [m for t, _, m in msgs if t == "/joint_states"]
    assert all(m.velocity[0] == 1.0 and len(m.name) == 1 for m in states)  # the state is not spiked
    two = dataclasses.replace(
        plan,
        joints=["j1", "j2"],
        q=lambda t: np.array([t, -t]),
        qd=lambda t: np.array([1.0, -1.0]),
        command_qd=None,
    )
    names = [
        list(m.name) for t, _, m in _decoded(write_log(tmp_path / "b.mcap", two)) if t == "/joint_states"
    ]
    assert names[:4] == [["j1"], ["j2"], ["j1"], ["j2"]] and len(names) == 2 * 51
    arr = [
        (lt, m.data)
        for t, lt, m in _decoded(write_log(tmp_path / "c.mcap", base_plan(command_array=True)))
        if t == "/joint_command"
    ]
    assert arr[0] == (T0 + 500_000, [1.0]) and len(arr) == 51
    clouds = [
        m
        for t, _, m in _decoded(
            write_log(tmp_path / "d.mcap", base_plan(labelled=False, overlap_fields=True))
        )
        if t == "/human/points"
    ]
    assert [f.name for f in clouds[0].fields] == ["x", "y", "z"] and [f.offset for f in clouds[0].fields] == [
        0,
        0,
        16,
    ]
    tf = StaticTransform("base", "camera", (1.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))
    moved = tf._replace(translation=(1.2, 0.0, 1.0))
    poses = [
        (lt, m.transforms[0].transform.translation.x)
        for t, lt, m in _decoded(
            write_log(tmp_path / "e.mcap", base_plan(static_tf=tf, static_tf_change=moved))
        )
        if t == "/tf_static"
    ]
    assert poses == [(T0, 1.0), (stamp_ns(0.5), 1.2)]


def test_damage_helpers(tmp_path):
    log = write_log(tmp_path / "run.mcap", base_plan())
    data = log.read_bytes()
    cut = damage.truncate(log, tmp_path / "cut.mcap", 0.5).read_bytes()
    assert cut == data[: len(data) // 2]
    flipped = damage.flip_in_chunk(log, tmp_path / "flip.mcap", 1).read_bytes()
    diff = [i for i in range(len(data)) if data[i] != flipped[i]]
    start, end = damage.chunk_spans(data)[1]
    assert len(diff) == 1 and start < diff[0] < end
    a = damage.mutations(log, tmp_path, 3, seed=1)
    first = [p.read_bytes() for p in a]
    assert [p.read_bytes() for p in damage.mutations(log, tmp_path, 3, seed=1)] == first
    assert all(m != data for m in first)


def test_tool_hash_follows_every_py_file(tmp_path):
    import ssmcheck

    src = tmp_path / "pkg"
    shutil.copytree(ssmcheck.__path__[0], src, ignore=shutil.ignore_patterns("__pycache__"))
    sha, n = environment.package_sha256(src)
    assert (sha, n) == environment.package_sha256(src) and n > 50
    (src / "criterion" / "engine.py").write_text((src / "criterion" / "engine.py").read_text() + "\n")
    changed = environment.package_sha256(src)[0]
    assert changed != sha
    (src / "notes.txt").write_text("not code")  # only .py files count
    assert environment.package_sha256(src)[0] == changed


def _case(name: str):
    return next(c for c in all_cases() if c.name == name)


@pytest.mark.req("SSM-REQ-011")
def test_strictest_label_uses_the_smallest_c(tmp_path, runner):
    result = run_case(_case("strictest_label"), tmp_path, runner)
    assert result.passed, result.failures


@pytest.mark.req("SSM-REQ-106")
def test_limits_prints_the_hand_speeds(tmp_path, runner):
    result = run_case(_case("limits_by_hand"), tmp_path, runner)
    assert result.passed, result.failures


def test_a_case_checks_numbers_not_only_exit_statuses(tmp_path, runner, monkeypatch):
    """A hand value of C off by 1e-6 relative fails the one-joint case (the case can fail)."""

    def off(region, **kw):
        c, inv_mh = region_constant(region, **kw)
        return c * (1 + 1e-6), inv_mh

    monkeypatch.setattr(cases_exact, "region_constant", off)
    result = run_case(_case("one_joint_compliant"), tmp_path, runner)
    assert not result.passed and any("utilisation" in f for f in result.failures)
