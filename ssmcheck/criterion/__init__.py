"""The combined SSM+PFL criterion: pure numpy, no robot model inside.

Owns: the bound of Lucci et al. (RA-L 2020) with ISO/TS 15066 Annex A limits, evaluated per
cycle (evaluate_cycle -> CycleEvaluation), its kernels (numba / numpy) and region constants.
May import: ssmcheck.errors, ssmcheck.status; third party numpy, numba, scipy only (no
pinocchio: importable and testable without it).
"""

from .engine import delta_from_utilisation, evaluate_cycle
from .types import CycleEvaluation, HumanPoints, RobotState

__all__ = ["evaluate_cycle", "delta_from_utilisation", "CycleEvaluation", "HumanPoints", "RobotState"]
