"""Without --fault every simulated log is compliant as audited (`ssmcheck verify` exits 0):
the controller's delta is safe, by construction, on every cloud the auditor checks it against.

The combinations cover both scenarios, all policies, both robots and cloud rates 10-30 Hz
(30 Hz: the reaction delay is longer than the cloud period). The first one covers the episode
of handover / mixed / 30 Hz / seed 1 at t ~ 8.5 s that an earlier controller got wrong (the
hand and the robot closing at ~3 m/s; the switch to close-range pure PFL not anticipated)."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from ssmcheck.cli import main
from ssmcheck.simulate.scenarios import HumanMotion

COMBOS = [  # scenario, policy, robot, cloud rate [Hz], seed, duration [s]
    ("handover", "mixed", "panda", 30, 1, 9.5),
    ("handover", "ssm", "panda", 20, 2, 5),
    ("handover", "pfl", "ur5", 15, 3, 5),
    ("handover", "mixed", "ur5", 25, 4, 5),
    ("handover", "mixed", "panda", 10, 7, 5),
    ("intrusion", "mixed", "panda", 30, 1, 5),
    ("intrusion", "mixed", "ur5", 10, 2, 5),
    ("intrusion", "ssm", "panda", 15, 5, 5),
]


@pytest.mark.req("SSM-REQ-107")
@pytest.mark.parametrize("scenario,policy,robot,rate,seed,duration", COMBOS)
def test_no_fault_log_is_compliant(sim_dir, scenario, policy, robot, rate, seed, duration):
    out = sim_dir / f"ok_{scenario}_{policy}_{robot}_{rate}_{seed}.mcap"
    args = [
        "simulate",
        "-o",
        str(out),
        "--scenario",
        scenario,
        "--policy",
        policy,
        "--seed",
        str(seed),
        "--duration",
        str(duration),
        "--robot",
        robot,
        "--cloud-rate",
        str(rate),
        "--decimation",
        "3",
        "--quiet",
    ]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    res = CliRunner().invoke(main, ["verify", str(out), "--config", str(out.with_suffix(".toml"))])
    assert res.exit_code == 0, res.output
    assert " 0 violations" in res.output


@pytest.mark.parametrize("scenario", ["handover", "intrusion"])
def test_human_motion_is_continuous_and_bounded(scenario):
    """The speed bound the controller uses is finite and realistic: no pose jumps (a jump
    would be a teleport no bound covers)."""
    motion = HumanMotion(scenario, np.random.default_rng(1), 12.0)
    t, v = motion.speed_profile(12.0)
    assert len(v) == len(t) - 1 and np.all(np.isfinite(v))
    assert 0.8 < v.max() < (2.0 if scenario == "handover" else 8.0)
