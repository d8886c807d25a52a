"""The `ssmcheck` command line: click only. Parse, call the core, render, exit.

Each command lives in its own module of this package; this module holds the group and
the one place where ssmcheck's errors become a one-line message and exit status 2.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from typing import Any, TypeVar

import click

from .. import __version__
from ..errors import SsmcheckError

F = TypeVar("F", bound=Callable[..., Any])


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
            sys.exit(2)
        except Exception as exc:  # the last line of defence: still one line, still exit 2
            click.echo(
                f"ssmcheck: internal error: {exc.__class__.__name__}: {' '.join(str(exc).split())}", err=True
            )
            sys.exit(2)

    return wrapper  # type: ignore[return-value]


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="ssmcheck")
def main() -> None:
    """Audit collaborative-robot logs against the combined SSM+PFL criterion (ISO/TS 15066).

    \b
    Examples:
      ssmcheck verify run.mcap --config cell.toml --json verdict.json --report out/
      ssmcheck inspect run.mcap --config cell.toml
      ssmcheck limits --region upper_arm --mass 14 --stopping-time 0.5 --plot fig1.png
    """


def _register() -> None:
    """Import the command modules; each adds its command to `main`."""
    import importlib

    for name in ("limits", "verify", "inspect_cmd", "view", "simulate_cmd", "compare", "qualify"):
        importlib.import_module(f"{__name__}.{name}")


_register()
