"""The simulator's measured velocity integrates to its positions (the trust gate's motion check),
`--rule` reaches both the online controller and OUT.toml, and a missing output directory is a
usage error."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from ssmcheck.cli import main
from ssmcheck.config import load_config
from ssmcheck.errors import UsageError
from ssmcheck.simulate import SimSpec, simulate
from ssmcheck.simulate.cell import ISO_REACTION_TIME, STOPPING_TIMES
from ssmcheck.simulate.run import RateRamp

ROOT = Path(__file__).resolve().parents[2]
TINY = ["--duration", "0.3", "--cloud-rate", "10", "--decimation", "8", "--quiet"]


def _joint_states(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """stamps [s], positions (N, n), measured velocities (N, n) of /joint_states."""
    t, q, qd = [], [], []
    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _, ch, _, msg in reader.iter_decoded_messages(topics=["/joint_states"], log_time_order=True):
            t.append(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)
            q.append(msg.position)
            qd.append(msg.velocity)
    return np.array(t) - t[0], np.array(q), np.array(qd)


def test_measured_velocity_integrates_to_the_positions(sim_dir):
    """Over every 0.1 s window (the gate's, CONTRACT §3) the trapezoid integral of the measured
    velocity matches the position change to well under the gate's 5 mrad: the robot's rate ramps
    to each new delta, no one-tick jump (the run starts at rest and accelerates: deltas change)."""
    run = simulate(
        SimSpec(scenario="handover", seed=4, duration=3.0, robot="ur5", cloud_rate=25, decimation=4),
        sim_dir / "motion.mcap",
    )
    assert len(set(run.deltas)) > 5  # the scaling really changes during the run
    t, q, qd = _joint_states(run.mcap)
    step = np.diff(t)[:, None]
    integral = np.concatenate([np.zeros((1, q.shape[1])), np.cumsum(0.5 * (qd[1:] + qd[:-1]) * step, axis=0)])
    w = int(round(0.1 / np.median(step)))
    miss = np.abs((integral[w:] - integral[:-w]) - (q[w:] - q[:-w]))
    assert np.abs(q[w:] - q[:-w]).max() > 0.05  # the robot moves
    assert miss.max() < 5e-4


@pytest.mark.parametrize("rate,target,s", [(0.0, 1.0, 0.005), (1.0, 0.2, 0.0025), (0.4, 0.4, 0.003)])
def test_rate_ramp_is_the_integral_of_a_linear_rate(rate, target, s):
    tick = 0.005
    ramp = RateRamp(2.0, rate, target, tick)
    # the rate goes linearly from `rate` to `target`: its integral by a fine midpoint sum
    x = (np.arange(10_000) + 0.5) * s / 10_000
    expected = 2.0 + np.sum(rate + (target - rate) * x / tick) * s / 10_000
    assert ramp.sigma_after(s) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("rule", ["iso15066-ssm", "iso15066-combined"])
def test_iso_rule_is_written_to_the_cell(tmp_path, rule):
    out = tmp_path / "iso.mcap"
    res = CliRunner().invoke(
        main, ["simulate", "-o", str(out), "--scenario", "handover", "--rule", rule, *TINY]
    )
    assert res.exit_code == 0, res.output
    cfg = load_config(out.with_suffix(".toml"))
    params = cfg.safety.rule
    assert params is not None and params.rule == rule
    assert params.reaction_time == ISO_REACTION_TIME
    # same total latency as under lucci2020: T_r + T_s = the lucci2020 T_s of the robot
    assert cfg.safety.stopping_time + params.reaction_time == pytest.approx(STOPPING_TIMES["panda"])
    assert params.human_speed_iso13855 and (params.human_speed_near, params.human_speed_far) == (2.0, 1.6)
    assert params.stopping == "constant-speed"


def test_default_rule_is_lucci2020_without_budget(tmp_path):
    out = tmp_path / "paper.mcap"
    res = CliRunner().invoke(main, ["simulate", "-o", str(out), "--scenario", "handover", *TINY])
    assert res.exit_code == 0, res.output
    keys = [ln.split("=")[0].strip() for ln in out.with_suffix(".toml").read_text().splitlines() if "=" in ln]
    assert 'rule = "lucci2020"' in out.with_suffix(".toml").read_text()
    assert "reaction_time" not in keys and "human_speed" not in keys
    cfg = load_config(out.with_suffix(".toml"))
    assert cfg.safety.stopping_time == STOPPING_TIMES["panda"]
    assert cfg.safety.rule is None or cfg.safety.rule.is_paper_default()


def test_unknown_rule_is_a_usage_error(tmp_path):
    with pytest.raises(UsageError, match="unknown rule"):
        simulate(SimSpec(rule="iso13849", duration=0.3), tmp_path / "x.mcap")
    assert not (tmp_path / "x.mcap").exists()


def test_missing_output_directory_is_a_usage_error(tmp_path):
    out = tmp_path / "no" / "such" / "run.mcap"
    res = CliRunner().invoke(main, ["simulate", "-o", str(out), "--scenario", "handover", *TINY])
    assert res.exit_code == 2
    assert "does not exist" in res.output and str(out.parent) in res.output
    assert "Traceback" not in res.output and not (tmp_path / "no").exists()


def test_iso_sample_cell_uses_the_iso_rule():
    """The shipped ISO sample is verified under iso15066-combined (its verdict, exit 0, is
    checked with the others in test_verdicts.test_sample_log_verdict_matches_readme)."""
    cfg = load_config(ROOT / "sample_logs" / "handover_iso.toml")
    assert cfg.safety.rule is not None and cfg.safety.rule.rule == "iso15066-combined"
    assert cfg.safety.rule.reaction_time == ISO_REACTION_TIME and cfg.safety.rule.human_speed_iso13855
