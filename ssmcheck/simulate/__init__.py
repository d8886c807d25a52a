"""Simulated collaborative cells: ROS 2 MCAP logs and their cell configuration.

``simulate(SimSpec(...), "out.mcap")`` writes out.mcap and out.toml; see docs/simulator.md.

Owns: scenarios, the human and camera models, the scaling controller and the log writer. It
writes logs; it does not audit them (the paper comparison is report.compare over audits).
May import: ssmcheck.robot, ssmcheck.criterion, ssmcheck.config, ssmcheck.errors, ssmcheck.status.
"""

from .controller import FAULTS, POLICIES
from .run import SimSpec, SimSummary, simulate
from .scenarios import SCENARIOS

__all__ = ["FAULTS", "POLICIES", "SCENARIOS", "SimSpec", "SimSummary", "simulate"]
