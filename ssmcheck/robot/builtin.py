"""Built-in robots: URDFs installed by the example-robot-data package (PyPI `example-robot-data`).

The package ships no Python module; its files live under
``<site-packages>/cmeel.prefix/share/example-robot-data/robots/``. Mesh URIs in those URDFs are
``package://example-robot-data/robots/...``, so ``<...>/cmeel.prefix/share`` is the package root
to put on ROS_PACKAGE_PATH.
"""

from __future__ import annotations

import site
import sys
from importlib import metadata
from pathlib import Path

from ..errors import ConfigError, ModelError

DISTRIBUTION = "example-robot-data"

#: builtin name -> URDF path relative to .../share/example-robot-data/robots
BUILTIN_URDFS: dict[str, str] = {
    "panda": "panda_description/urdf/panda.urdf",
    "ur3": "ur_description/urdf/ur3_robot.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "ur10": "ur_description/urdf/ur10_robot.urdf",
    "kinova": "kinova_description/robots/kinova.urdf",
    "xarm7": "xarm_description/urdf/xarm7.urdf",
}


def _candidate_roots() -> list[Path]:
    """Directories that may contain cmeel.prefix (site-packages of this interpreter)."""
    roots: list[Path] = []
    try:
        roots.extend(Path(p) for p in site.getsitepackages())
    except AttributeError:  # pragma: no cover - virtualenv without getsitepackages
        pass
    roots.extend(Path(p) for p in sys.path if p)
    try:
        dist = metadata.distribution(DISTRIBUTION)
        roots.insert(0, Path(str(dist.locate_file(""))))
    except metadata.PackageNotFoundError:
        pass
    return roots


def share_dir() -> Path:
    """The ``cmeel.prefix/share`` directory holding ``example-robot-data/robots``."""
    for root in _candidate_roots():
        share = root / "cmeel.prefix" / "share"
        if (share / "example-robot-data" / "robots").is_dir():
            return share
    raise ModelError(
        f"the {DISTRIBUTION} package is not installed (pip install {DISTRIBUTION})", where="robot.builtin"
    )


def version() -> str | None:
    """Installed version of example-robot-data, or None."""
    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        return None


def builtin_urdf_path(name: str, *, file: str | None = None) -> Path:
    """URDF path of a built-in robot; ConfigError for an unknown name."""
    if name not in BUILTIN_URDFS:
        raise ConfigError(
            f"unknown built-in robot {name!r} (known: {', '.join(BUILTIN_URDFS)})",
            file=file,
            where="robot.builtin",
        )
    path = share_dir() / "example-robot-data" / "robots" / BUILTIN_URDFS[name]
    if not path.is_file():
        raise ModelError(
            f"built-in robot {name!r}: {path} is missing from {DISTRIBUTION}",
            file=file,
            where="robot.builtin",
        )
    return path
