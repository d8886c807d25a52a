"""The robot model layer on pinocchio (CONTRACT §2): segments, Jacobians, B(q)^-1 per configuration.

Owns: RobotModel (URDF or builtin, joint mapping, batched RobotStates and tool poses).
May import: ssmcheck.criterion (its types), ssmcheck.config, ssmcheck.errors, ssmcheck.status.
"""

from .builtin import BUILTIN_URDFS, builtin_urdf_path
from .mapping import JointMapping
from .model import NO_ARMATURE, RobotModel

__all__ = ["BUILTIN_URDFS", "JointMapping", "NO_ARMATURE", "RobotModel", "builtin_urdf_path"]
