"""The exit statuses of every command and of the verdict (CONTRACT §1), in one place.

Precedence when several recordings (or several findings) combine: INTERNAL_ERROR, INPUT_ERROR,
VIOLATION, NOT_VERIFIABLE, COMPLIANT. Imports nothing from ssmcheck.
"""

from __future__ import annotations

from collections.abc import Iterable
from enum import IntEnum


class ExitStatus(IntEnum):
    """Process exit status; also the `exit_status` of a verdict and of each recording."""

    COMPLIANT = 0  #: every cycle verified, none exceeds the bound
    VIOLATION = 1  #: at least one cycle exceeds the bound
    INPUT_ERROR = 2  #: usage error, or an input that cannot be read or trusted (damage included)
    NOT_VERIFIABLE = 3  #: no violation, but some cycles could not be verified
    INTERNAL_ERROR = 4  #: a bug in ssmcheck, not in the input


#: Most severe first (CONTRACT §1: 4, 2, 1, 3, 0).
PRECEDENCE: tuple[ExitStatus, ...] = (
    ExitStatus.INTERNAL_ERROR,
    ExitStatus.INPUT_ERROR,
    ExitStatus.VIOLATION,
    ExitStatus.NOT_VERIFIABLE,
    ExitStatus.COMPLIANT,
)


def most_severe(statuses: Iterable[int]) -> ExitStatus:
    """The most severe of several statuses (COMPLIANT for none)."""
    present = {ExitStatus(int(s)) for s in statuses}
    for status in PRECEDENCE:
        if status in present:
            return status
    return ExitStatus.COMPLIANT
