"""The `ssmcheck` command line: click only. Parse, call the core, render, exit.

Each command lives in its own module of this package; this module holds the group and
the one place where ssmcheck's errors become a one-line message and exit status 2, and where
anything else (a bug) becomes exit 4 with its traceback in a crash file (CONTRACT §1).

Owns: the commands, their options, the terminal output and the exit statuses (ssmcheck.status).
May import: anything in ssmcheck (the top layer); nothing imports it (but ssmcheck.__main__).
"""

from __future__ import annotations

import functools
import importlib
import os
import pkgutil
import sys
from collections.abc import Callable, Iterator, MutableMapping
from typing import Any, TypeVar

import click

from .. import __version__
from ..errors import SsmcheckError
from ..status import ExitStatus
from .crash import write_crash_report

F = TypeVar("F", bound=Callable[..., Any])

#: --max-chunk-mib on the commands that read logs (verify, report, view, inspect).
MAX_CHUNK_OPT = click.option(
    "--max-chunk-mib",
    type=click.IntRange(min=1),
    default=None,
    help="Largest decompressed MCAP chunk accepted [MiB]; a larger declared size is damage [default: 1024].",
)


def apply_max_chunk(mib: int | None) -> None:
    """Pass --max-chunk-mib to the reader (through the environment: worker processes see it)."""
    from ..logs.chunks import MAX_CHUNK_ENV

    if mib is not None:
        os.environ[MAX_CHUNK_ENV] = str(mib)


def guarded(func: F) -> F:
    """Run a command body; SsmcheckError -> one line on stderr, exit 2; never a traceback."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except SsmcheckError as exc:
            click.echo(f"ssmcheck: error: {exc.one_line()}", err=True)
            sys.exit(exc.exit_code)
        except (click.exceptions.Exit, click.ClickException, click.Abort, SystemExit):
            raise
        except KeyboardInterrupt:
            click.echo("ssmcheck: interrupted", err=True)
            sys.exit(130)
        except MemoryError:
            click.echo("ssmcheck: error: out of memory", err=True)
            sys.exit(ExitStatus.INPUT_ERROR)
        except Exception:  # a bug, not the input: exit 4, never 0 or 2 (CONTRACT §1)
            where = write_crash_report(sys.argv)
            click.echo(f"ssmcheck: internal error, please report: {where}", err=True)
            sys.exit(int(ExitStatus.INTERNAL_ERROR))

    return wrapper  # type: ignore[return-value]


# command name -> the module that defines it. A command's module (and what it imports:
# pandas, pinocchio, matplotlib, rerun ...) is imported only when that command runs or its
# help is shown, so a short `verify` pays only for what verify needs.
_COMMAND_MODULES = {
    "limits": "limits",
    "verify": "verify",
    "report": "verify",
    "inspect": "inspect_cmd",
    "view": "view",
    "open": "open",
    "simulate": "simulate_cmd",
    "compare": "compare",
    "rules": "rules",
    "fleet": "fleet",
    "qualify": "qualify",
}


class _LazyCommands(MutableMapping[str, click.Command]):
    """The group's command table: every name in `modules` is known at once, and its module is
    imported on the first look-up of that name (click's Group only uses this mapping). A
    command whose module is not in `modules` is still found: an unknown name, or listing the
    commands, imports every module of this package first (each registers its commands)."""

    def __init__(self, modules: dict[str, str]) -> None:
        self._modules = modules
        self._loaded: dict[str, click.Command] = {}
        self._all = False

    def _load(self, name: str) -> None:
        if name not in self._loaded and name in self._modules:
            importlib.import_module(f"{__name__}.{self._modules[name]}")  # registers itself
        if name not in self._loaded:
            self._load_all()

    def _load_all(self) -> None:
        if not self._all:
            self._all = True
            for info in pkgutil.iter_modules(__path__):
                importlib.import_module(f"{__name__}.{info.name}")

    def __getitem__(self, name: str) -> click.Command:
        self._load(name)
        return self._loaded[name]

    def __setitem__(self, name: str, command: click.Command) -> None:
        self._loaded[name] = command

    def __delitem__(self, name: str) -> None:
        del self._loaded[name]

    def __contains__(self, name: object) -> bool:
        if isinstance(name, str) and name not in self._modules:
            self._load(name)
        return name in self._loaded or name in self._modules

    def __iter__(self) -> Iterator[str]:
        self._load_all()
        return iter(sorted(set(self._loaded) | set(self._modules)))

    def __len__(self) -> int:
        self._load_all()
        return len(set(self._loaded) | set(self._modules))


@click.group(
    context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100},
    commands=_LazyCommands(_COMMAND_MODULES),
)
@click.version_option(__version__, prog_name="ssmcheck")
def main() -> None:
    """Audit collaborative-robot logs against the combined SSM+PFL criterion (ISO/TS 15066).

    \b
    Examples:
      ssmcheck verify run.mcap --config cell.toml --json verdict.json --report out/
      ssmcheck inspect run.mcap --config cell.toml
      ssmcheck limits --region upper_arm --mass 14 --stopping-time 0.5 --plot fig1.png
    """
