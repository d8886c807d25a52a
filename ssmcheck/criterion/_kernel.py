"""Selection of the engine's kernel: the compiled numba kernel or the pure-numpy path.

Environment variable SSMCHECK_KERNEL = "auto" (default: numba if it imports, else numpy),
"numba" or "numpy"; or call set_kernel() (tests, benchmarks). Both kernels compute the same
exact quantities (tests/criterion/test_kernels.py checks them against each other).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

_CHOICES = ("auto", "numba", "numpy")
_requested = os.environ.get("SSMCHECK_KERNEL", "auto").strip().lower() or "auto"
_numba_module: ModuleType | None = None
_numba_error: str | None = None


def _load_numba() -> ModuleType | None:
    """The compiled kernel module, warmed up, or None (with the reason kept) if numba is
    unavailable or cannot compile (e.g. no writable cache directory)."""
    global _numba_module, _numba_error
    if _numba_module is None and _numba_error is None:
        try:
            with _numba_without_scipy_linalg():
                _use_cache_of_these_sources()
                from . import _kernel_numba

                _kernel_numba.warm_up()  # compiles or loads the cache; fails here, not mid-log
        except Exception as exc:  # numba missing or unusable: the numpy path stays exact
            _numba_error = f"{type(exc).__name__}: {exc}"
        else:
            _numba_module = _kernel_numba
    return _numba_module


def sources_digest(folder: Path | None = None) -> str:
    """SHA-256 (first 16 hex digits) of every source file of this package (or of folder), in
    name order."""
    h = hashlib.sha256()
    for path in sorted((folder or Path(__file__).parent).glob("*.py")):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def kernel_cache_dir() -> Path:
    """Where the compiled kernels are cached: a directory named after sources_digest().

    numba keys a cached function by its own file's time stamp only, so a kernel whose callee in
    another module changed (an edited or pulled checkout, an editable install) would load the
    old machine code; a directory per digest of every source makes any change a fresh cache.
    Inside NUMBA_CACHE_DIR when set, else the package's __pycache__ when writable, else the
    user's cache directory.
    """
    name = f"ssmcheck-kernels-{sources_digest()}"
    given = os.environ.get("NUMBA_CACHE_DIR", "").strip()
    if given:
        return Path(given) / name
    local = Path(__file__).parent / "__pycache__"
    if _writable(local):
        return local / name
    home = os.environ.get("XDG_CACHE_HOME", "").strip() or str(Path.home() / ".cache")
    return Path(home) / "ssmcheck" / name


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK | os.X_OK)


def _use_cache_of_these_sources() -> None:
    """Point numba's cache at kernel_cache_dir() before the kernel modules are compiled."""
    from numba.core import config

    config.CACHE_DIR = str(kernel_cache_dir())  # type: ignore[attr-defined]  # set at import by numba


@contextlib.contextmanager
def _numba_without_scipy_linalg() -> Iterator[None]:
    """numba imports scipy.linalg (about 0.3 s of a short run's start-up) only to learn whether
    np.dot/np.linalg can compile; the kernels use neither, so while numba loads they are hidden.
    Nothing changes when scipy.linalg is already imported; afterwards it imports normally."""
    if "scipy.linalg" in sys.modules:
        yield
        return
    sys.modules["scipy.linalg"] = None  # type: ignore[assignment]  # import -> ImportError
    try:
        yield
    finally:
        if sys.modules.get("scipy.linalg", 0) is None:
            del sys.modules["scipy.linalg"]


def set_kernel(name: str) -> None:
    """Select "auto", "numba" or "numpy" for subsequent evaluate_cycle calls."""
    global _requested
    name = name.strip().lower()
    if name not in _CHOICES:
        raise ValueError(f"unknown kernel {name!r}: expected one of {', '.join(_CHOICES)}")
    _requested = name


def active_kernel() -> str:
    """The kernel evaluate_cycle uses now: "numba" or "numpy"."""
    if _requested == "numpy" or _requested not in _CHOICES:
        return "numpy"
    return "numba" if _load_numba() is not None else "numpy"


def numba_kernel() -> ModuleType | None:
    """The compiled module when the numba kernel is active, else None."""
    return _load_numba() if active_kernel() == "numba" else None


def unavailable_reason() -> str | None:
    """Why numba could not be loaded (None if it loaded or was never tried)."""
    return _numba_error
