"""Simulated collaborative cells: ROS 2 MCAP logs and their cell configuration.

``simulate(SimSpec(...), "out.mcap")`` writes out.mcap and out.toml; see docs/simulator.md.
"""

from .controller import FAULTS, POLICIES
from .run import SimSpec, SimSummary, simulate
from .scenarios import SCENARIOS

__all__ = ["FAULTS", "POLICIES", "SCENARIOS", "SimSpec", "SimSummary", "simulate"]
