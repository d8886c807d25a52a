"""The combined SSM+PFL criterion: pure numpy, no robot model inside."""

from .engine import delta_from_utilisation, evaluate_cycle
from .types import CycleEvaluation, HumanPoints, RobotState

__all__ = ["evaluate_cycle", "delta_from_utilisation", "CycleEvaluation", "HumanPoints", "RobotState"]
