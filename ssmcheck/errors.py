"""One exception hierarchy for ssmcheck; only the CLI maps it to exit codes.

Every error carries enough context for one clear line on stderr:
``<file>: <topic or record>: <cause>``.
"""

from __future__ import annotations

from .status import ExitStatus


class SsmcheckError(Exception):
    """Base of every error ssmcheck raises on purpose. Exit status 2."""

    exit_code: int = ExitStatus.INPUT_ERROR

    def __init__(self, cause: str, *, file: str | None = None, where: str | None = None) -> None:
        self.cause = cause
        self.file = file
        self.where = where
        super().__init__(self.one_line())

    def one_line(self) -> str:
        """The message as one line: file, topic/record/key, cause."""
        parts = [p for p in (self.file, self.where) if p]
        text = ": ".join(parts + [self.cause])
        return " ".join(text.split())


class UsageError(SsmcheckError):
    """A command-line usage problem."""


class ConfigError(SsmcheckError):
    """The cell configuration is invalid (wrong type, unknown region or frame, bad value)."""


class ModelError(SsmcheckError):
    """The robot model cannot be built or does not fit the configuration or the log."""


class InputError(SsmcheckError):
    """A log cannot be read or trusted: bad file, missing topic, unmapped label, bad message."""
