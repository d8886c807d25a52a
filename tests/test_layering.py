"""The package layering of docs/architecture.md, checked on every import of every module (ast).

Every `import` / `from ... import` anywhere in a module counts (function-level, TYPE_CHECKING
and lazy imports included): a layer that imports against the table fails here.
"""

from __future__ import annotations

import ast
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "ssmcheck"

#: Which ssmcheck modules each package may import (itself always; a prefix allows its submodules).
#: Same table as docs/architecture.md, "Layering".
BASE = ("ssmcheck.errors", "ssmcheck.status")
ALLOWED: dict[str, tuple[str, ...]] = {
    "ssmcheck.status": (),
    "ssmcheck.errors": ("ssmcheck.status",),
    "ssmcheck.config": (*BASE, "ssmcheck.criterion"),
    "ssmcheck.criterion": BASE,
    "ssmcheck.robot": (*BASE, "ssmcheck.config", "ssmcheck.criterion"),
    "ssmcheck.logs": (*BASE, "ssmcheck.config"),
    "ssmcheck.audit": (*BASE, "ssmcheck.config", "ssmcheck.criterion", "ssmcheck.logs", "ssmcheck.robot"),
    "ssmcheck.report": (
        *BASE,
        "ssmcheck.config",
        "ssmcheck.criterion",
        "ssmcheck.audit.result",
        "ssmcheck.logs.types",
    ),
    "ssmcheck.rerun_rec": (
        *BASE,
        "ssmcheck.config",
        "ssmcheck.criterion",
        "ssmcheck.audit.result",
        "ssmcheck.logs.types",
    ),
    "ssmcheck.simulate": (*BASE, "ssmcheck.config", "ssmcheck.criterion", "ssmcheck.robot"),
    # the fleet runs audits on a cluster and writes their verdicts and reports
    "ssmcheck.fleet": (
        *BASE,
        "ssmcheck.config",
        "ssmcheck.logs",
        "ssmcheck.robot",
        "ssmcheck.audit",
        "ssmcheck.report",
    ),
    # the qualification kit drives the installed tool as a user would (python -m ssmcheck)
    "ssmcheck.qualify": (),
    "ssmcheck.cli": ("ssmcheck",),  # the top: anything
    "ssmcheck.__main__": ("ssmcheck.cli",),
}
#: Third-party packages the criterion may import (it stays pure numpy/numba: no pinocchio).
CRITERION_EXTERNAL = {"numpy", "numba", "scipy"}

#: Imports against the table that exist today, each with its reason; the test fails when one
#: disappears, so that the exception is removed with it.
KNOWN_EXCEPTIONS = {
    # `inspect --config` builds the robot model to check joint names and segments (lazily)
    ("ssmcheck.logs.inspect_config", "ssmcheck.robot"),
    # the frame resolver reads the URDF's fixed-frame poses from the robot description (lazily)
    ("ssmcheck.logs.frames", "ssmcheck.robot"),
}


@dataclass(frozen=True)
class Import:
    """One imported name as seen from a module: the importing module and the target module."""

    module: str
    target: str


def module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def imports_of(source: str, module: str, is_package: bool = False) -> list[Import]:
    """Every module imported by `source` (the text of `module`), relative imports resolved."""
    here = module.split(".") if is_package else module.split(".")[:-1]
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [Import(module, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = here[: len(here) - node.level + 1] if node.level else []
            target = ".".join(base + ([node.module] if node.module else []))
            if node.module is None:  # from . import x: x may be a submodule
                out += [Import(module, f"{target}.{alias.name}") for alias in node.names]
            else:
                out.append(Import(module, target))
    return out


def layer_of(module: str) -> str:
    """The package whose rule applies to `module` (ssmcheck.<package>)."""
    parts = module.split(".")
    return ".".join(parts[:2])


def _within(target: str, prefix: str) -> bool:
    return target == prefix or target.startswith(prefix + ".")


def violation(imp: Import) -> str | None:
    """Why `imp` breaks the layering (None when allowed)."""
    layer = layer_of(imp.module)
    top = imp.target.split(".")[0]
    if top != "ssmcheck":
        if layer == "ssmcheck.criterion" and top not in CRITERION_EXTERNAL | set(sys.stdlib_module_names):
            return f"{imp.module} imports {top}: the criterion may import only numpy, numba, scipy"
        return None
    if imp.target in ("ssmcheck", "ssmcheck.__version__") or _within(imp.target, layer):
        return None  # the root (version) and the package itself
    if _within(imp.target, "ssmcheck.cli") and layer != "ssmcheck.__main__":
        return f"{imp.module} imports {imp.target}: nothing imports the CLI"
    allowed = ALLOWED.get(layer)
    if allowed is None:
        return f"{imp.module}: package {layer} has no rule in the layering table"
    if any(_within(imp.target, a) for a in allowed):
        return None
    return f"{imp.module} imports {imp.target}: {layer} may import only {', '.join(allowed) or 'nothing'}"


def all_imports() -> list[Import]:
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        out += imports_of(path.read_text(encoding="utf-8"), module_name(path), path.name == "__init__.py")
    return out


def _exception_key(imp: Import) -> tuple[str, str]:
    return imp.module, imp.target.split(".")[0] if not imp.target.startswith("ssmcheck") else layer_of(
        imp.target
    )


def test_every_import_follows_the_layering():
    found = [(imp, violation(imp)) for imp in all_imports()]
    bad = [why for imp, why in found if why and _exception_key(imp) not in KNOWN_EXCEPTIONS]
    assert not bad, "imports against the layering (docs/architecture.md):\n" + "\n".join(sorted(set(bad)))


def test_known_exceptions_still_exist():
    keys = {_exception_key(imp) for imp in all_imports() if violation(imp)}
    stale = KNOWN_EXCEPTIONS - keys
    assert not stale, f"exceptions no longer needed, remove them from the table: {sorted(stale)}"


def test_every_package_has_a_rule():
    packages = {module_name(p.parent) for p in PACKAGE.glob("*/__init__.py")}
    modules = {module_name(p) for p in PACKAGE.glob("*.py") if p.name != "__init__.py"}
    assert packages | modules <= set(ALLOWED)


@pytest.mark.parametrize(
    "module, source, expected",
    [
        ("ssmcheck.report.html", "from ..audit import audit_recording", "report may import only"),
        ("ssmcheck.report.html", "from ..audit.result import RecordingResult", None),
        ("ssmcheck.criterion.engine", "import pinocchio as pin", "criterion may import only numpy"),
        ("ssmcheck.criterion.engine", "from ..robot import RobotModel", "criterion may import only"),
        ("ssmcheck.logs.source", "def f():\n    from ..audit import rows", "logs may import only"),
        ("ssmcheck.audit.windows", "from ssmcheck.cli import main", "nothing imports the CLI"),
        ("ssmcheck.audit.windows", "from ..logs.windowing import Window", None),
        ("ssmcheck.simulate.run", "from ..audit import audit_recording", "simulate may import only"),
        ("ssmcheck.cli.verify", "from ..report import html", None),
    ],
)
def test_the_rule_rejects_a_violating_import(module, source, expected):
    # a fake module's imports through the same check: the test above can fail
    whys = [violation(imp) for imp in imports_of(source, module)]
    if expected is None:
        assert whys == [None]
    else:
        assert len(whys) == 1 and whys[0] is not None and expected in whys[0]


def test_relative_imports_resolve():
    assert imports_of("from . import guarded", "ssmcheck.cli", is_package=True) == [
        Import("ssmcheck.cli", "ssmcheck.cli.guarded")
    ]
    assert imports_of("from ..errors import X", "ssmcheck.audit.rows") == [
        Import("ssmcheck.audit.rows", "ssmcheck.errors")
    ]
    assert imports_of("from .result import X", "ssmcheck.audit", is_package=True) == [
        Import("ssmcheck.audit", "ssmcheck.audit.result")
    ]
