"""Rounding to the safe side: every utilisation is rounded up, delta never up (CONTRACT §4)."""

from __future__ import annotations

import math

#: Relative round-up of every utilisation (so delta errs to the safe side).
SAFETY_ROUNDING = 4e-12


def delta_from_utilisation(u: float) -> float:
    """delta = min(1, 1/u), computed from the rounded-up utilisation, never rounded up."""
    if not u > 1.0:
        return 1.0
    if math.isinf(u):
        return 0.0
    return math.nextafter(1.0 / u, 0.0)


def round_up(u: float) -> float:
    """Utilisation rounded up by SAFETY_ROUNDING relative (0 and inf unchanged)."""
    if u > 0 and math.isfinite(u):
        return u * (1.0 + SAFETY_ROUNDING)
    return u
