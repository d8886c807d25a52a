"""The criterion (CONTRACT §4): rules, the distance budget, the exact engine; pure numpy/numba.

Owns: the rule sets (rules.py), the evaluation of one cycle (evaluate.py -> engine.py for the
paper's criterion, its numpy path's pair maxima in numpy_pairs.py; budget_cycle.py for budgets
and the iso15066 rules; velocities.py for the velocities of one state, sharing what depends on
the state alone, with its compiled helpers _kernel_shared.py and _kernel_binding.py), the
allowed-speed curves (limits.py), the ISO/TS 15066 body-region table (regions.py) and the nearest human point to a
robot point (nearest.py, the tool metric; tool_nearest.py along the cycles that hold one
cloud). What depends on a cloud alone is cached on its
HumanPoints (types.py), so the cycles that share one cloud compute it once; among it the points
grouped in grid cells (cells.py), which the compiled kernel bounds cell by cell (_kernel_cells.py;
the PFL term of that bound from the segment's proved mass floor, _kernel_mass_floor.py). May import numpy, numba and
ssmcheck.errors and ssmcheck.status only: no pinocchio, nothing from audit, logs, robot, report or cli.
"""

from .engine import delta_from_utilisation
from .evaluate import evaluate_cycle
from .rules import RULES, RuleParams, SafetyRule, parse_rule
from .types import BindingPair, CycleEvaluation, HumanPoints, NonFiniteError, RobotState

__all__ = [
    "evaluate_cycle",
    "delta_from_utilisation",
    "BindingPair",
    "CycleEvaluation",
    "HumanPoints",
    "NonFiniteError",
    "RobotState",
    "RULES",
    "RuleParams",
    "SafetyRule",
    "parse_rule",
]
