"""Shared fixtures: short simulated runs written once per session."""

from __future__ import annotations

from pathlib import Path

import pytest

from ssmcheck.simulate import SimSpec, simulate

SHORT = {"cloud_rate": 10.0, "decimation": 2}


@pytest.fixture(scope="session")
def sim_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("sim")


@pytest.fixture(scope="session")
def short_run(sim_dir):
    """A 2 s full-density mixed handover (the CLI defaults) and its summary."""
    return simulate(
        SimSpec(scenario="handover", policy="mixed", seed=3, duration=2.0), sim_dir / "short.mcap"
    )
