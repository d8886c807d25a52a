"""The installation a qualification ran on: OS, CPU, Python, dependency versions, the tool's hash."""

from __future__ import annotations

import hashlib
import os
import platform
import re
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

import ssmcheck

#: used when ssmcheck is not installed as a distribution (run from a source tree)
FALLBACK_DEPENDENCIES = (
    "numpy scipy pandas pyarrow click rich matplotlib jinja2 jsonschema pyyaml mcap mcap-ros2-support "
    "protobuf foxglove-schemas-protobuf rerun-sdk pin example-robot-data numba"
).split()
#: not declared but loaded by a declared one, and able to change a number (numba's compiler)
INDIRECT = ("llvmlite",)


def package_sha256(root: Path | None = None) -> tuple[str, int]:
    """SHA-256 over the package's .py files (sorted relative paths; path, NUL, bytes, NUL per
    file) and how many files went in: identifies the code that ran, whatever its version says."""
    root = root or Path(ssmcheck.__file__).resolve().parent
    digest = hashlib.sha256()
    files = sorted(p for p in root.rglob("*.py") if "__pycache__" not in p.parts)
    for path in files:
        digest.update(path.relative_to(root).as_posix().encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest(), len(files)


def dependency_names() -> list[str]:
    """The runtime dependencies declared by the installed ssmcheck (extras left out)."""
    try:
        declared = metadata.requires("ssmcheck") or []
    except metadata.PackageNotFoundError:
        return sorted(FALLBACK_DEPENDENCIES + list(INDIRECT))
    names = [re.split(r"[\s;<>=!~\[]", req, maxsplit=1)[0] for req in declared if "extra ==" not in req]
    return sorted(set(names) | set(INDIRECT))


def dependency_versions() -> dict[str, str]:
    """name -> installed version ("not installed" when absent)."""
    out = {}
    for name in dependency_names():
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def cpu_model() -> str:
    """The CPU's model name (/proc/cpuinfo on Linux, else platform.processor())."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def environment() -> dict[str, Any]:
    """Everything an assessor needs to say which installation was qualified."""
    sha, n_files = package_sha256()
    return {
        "os": {"system": platform.system(), "release": platform.release(), "platform": platform.platform()},
        "cpu": {"model": cpu_model(), "machine": platform.machine(), "count": os.cpu_count() or 0},
        "python": {
            "version": platform.python_version(),
            "implementation": platform.python_implementation(),
            "executable": sys.executable,
        },
        "dependencies": dependency_versions(),
        "tool": {
            "name": "ssmcheck",
            "version": ssmcheck.__version__,
            "package_path": str(Path(ssmcheck.__file__).resolve().parent),
            "sha256": sha,
            "hashed_files": n_files,
            "kernel_requested": os.environ.get("SSMCHECK_KERNEL", "auto"),
        },
    }
