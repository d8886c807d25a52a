"""The compiled kernels are cached per digest of the criterion's sources: numba alone keys a
cached function by its own file's stamp, so a caller would keep the machine code of a callee
that changed in another module (an edited checkout, an editable install after a pull)."""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from ssmcheck.criterion import _kernel

CRITERION = Path(_kernel.__file__).parent
ROOT = CRITERION.parents[1]


def independent_digest(folder: Path) -> str:
    h = hashlib.sha256()
    for path in sorted(folder.glob("*.py")):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def test_digest_covers_every_source(tmp_path):
    copy = tmp_path / "criterion"
    shutil.copytree(CRITERION, copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = _kernel.sources_digest(copy)
    assert before == independent_digest(copy) == _kernel.sources_digest()
    (copy / "_kernel_poly.py").write_text((copy / "_kernel_poly.py").read_text() + "\n# edited\n")
    assert _kernel.sources_digest(copy) != before


def test_cache_dir_follows_numba_cache_dir(monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert _kernel.kernel_cache_dir() == tmp_path / f"ssmcheck-kernels-{_kernel.sources_digest()}"


def run_bound(src: Path, cache: Path) -> float:
    """piece_bound (in _kernel_pieces) of a fixed pair in a fresh interpreter on the package
    copy at src; it calls q_coefficients, which lives in another module (_kernel_pfl)."""
    code = (
        "import numpy as np\n"
        "from ssmcheck.criterion import _kernel\n"
        "assert _kernel.numba_kernel() is not None, _kernel.unavailable_reason()\n"
        "from ssmcheck.criterion._kernel_pieces import piece_bound\n"
        "tab = np.arange(1.0, 31.0).reshape(1, 30)\n"
        "L, w, dw = np.array([[0.1, 0.2, 0.3]]), np.array([[0.4, -0.1, 0.2]]), np.zeros((1, 3))\n"
        "print(repr(piece_bound(0, L, w, dw, tab, 0.5, -0.25, 0.75, 1.0, 0.0, 0.5)))\n"
    )
    env = {**os.environ, "PYTHONPATH": str(src), "NUMBA_CACHE_DIR": str(cache), "SSMCHECK_KERNEL": "numba"}
    out = subprocess.run(  # cwd: `-c` puts it first on sys.path, before PYTHONPATH
        [sys.executable, "-c", code], env=env, cwd=src, capture_output=True, text=True, timeout=600
    )
    assert out.returncode == 0, out.stderr
    return float(out.stdout.strip())


@pytest.mark.slow
def test_a_changed_callee_in_another_module_is_recompiled(tmp_path):
    src = tmp_path / "src"
    shutil.copytree(ROOT / "ssmcheck", src / "ssmcheck", ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "cache"
    first = run_bound(src, cache)
    # _sym_form and q_coefficients live in _kernel_pfl; their caller piece_bound in
    # _kernel_pieces is unchanged, so numba's own stamp (the caller's file) would keep `first`
    pfl = src / "ssmcheck" / "criterion" / "_kernel_pfl.py"
    text = pfl.read_text()
    assert "        tab[k, o] * x * x\n" in text
    pfl.write_text(text.replace("        tab[k, o] * x * x\n", "        2.0 * tab[k, o] * x * x\n", 1))
    second = run_bound(src, cache)
    # a larger Q (tab[0, 0] e_x^2 doubled) raises the denominator: the bound must drop
    assert 0.0 < second < first
