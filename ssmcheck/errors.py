"""One exception hierarchy for ssmcheck; only the CLI maps it to exit codes.

Every error carries enough context for one clear line on stderr:
``<category>: <file>: <topic or record>: <cause>``, the category being "usage error",
"output error", "configuration error", "input error" or "input damaged". Anything else that escapes is a bug:
the CLI reports it as an internal error (exit 4). Imports nothing from ssmcheck.
"""

from __future__ import annotations

from .status import ExitStatus


class SsmcheckError(Exception):
    """Base of every error ssmcheck raises on purpose. Exit status 2."""

    exit_code: int = ExitStatus.INPUT_ERROR
    #: The category word the CLI prints before the message (CONTRACT §1).
    category: str = ""

    def __init__(self, cause: str, *, file: str | None = None, where: str | None = None) -> None:
        self.cause = cause
        self.file = file
        self.where = where
        super().__init__(self.one_line())

    def one_line(self) -> str:
        """The message as one line: category, file, topic/record/key, cause.

        E.g. "input error: run.mcap: /points: field y overlaps x" (CONTRACT §1: the category
        tells "your file is bad" from "your configuration is bad" from "your file is damaged").
        """
        parts = [p for p in (self.category, self.file, self.where) if p]
        text = ": ".join(parts + [self.cause])
        return " ".join(text.split())


class UsageError(SsmcheckError):
    """A command-line usage problem."""

    category = "usage error"


class OutputError(SsmcheckError):
    """An output could not be written (disk full, permission): names the path and the OS error."""

    category = "output error"


class ConfigError(SsmcheckError):
    """The cell configuration is invalid (wrong type, unknown region or frame, bad value)."""

    category = "configuration error"


class ModelError(SsmcheckError):
    """The robot model cannot be built or does not fit the configuration or the log.

    The model is part of the cell configuration ([robot]), hence its category word.
    """

    category = "configuration error"


class InputError(SsmcheckError):
    """A log cannot be read or trusted: bad file, missing topic, unmapped label, bad message."""

    category = "input error"


class LogDamagedError(InputError):
    """A log is damaged (truncated, CRC failure); what was readable before it was salvaged."""

    category = "input damaged"
