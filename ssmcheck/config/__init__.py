"""The cell configuration (CONTRACT §2): TOML -> frozen, validated dataclasses.

Every invalid value raises ConfigError naming the file and the key. Paths are resolved
relative to the configuration file; the file itself must be a regular file of at most 64 MiB.
Owns: types (the dataclasses), reader (typed TOML access), parse ([robot], [topics], [safety],
[cloud]), labels ([labels], [body_regions]), files (bounded reading of input files).
May import ssmcheck.errors and ssmcheck.criterion.regions only.
"""

from .files import MAX_INPUT_FILE_BYTES, read_input_file
from .parse import load_config, parse_config
from .types import (
    BUILTIN_ROBOTS,
    STRICTEST,
    CellConfig,
    FixedTransform,
    Payload,
    RobotConfig,
    SafetyConfig,
    Topics,
    transform_matrix,
)

__all__ = [
    "BUILTIN_ROBOTS",
    "MAX_INPUT_FILE_BYTES",
    "STRICTEST",
    "CellConfig",
    "FixedTransform",
    "Payload",
    "RobotConfig",
    "SafetyConfig",
    "Topics",
    "load_config",
    "parse_config",
    "read_input_file",
    "transform_matrix",
]
