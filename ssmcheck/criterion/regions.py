"""ISO/TS 15066:2016 Annex A body-region limits, and the region constant C.

Source: ISO/TS 15066:2016, Annex A, Table A.2 (maximum permissible quasi-static force
F_max [N]) and Table A.3 (effective spring constant k [N/mm]); effective masses m_H [kg]
from Table A.3 as well. The same limits stand in ISO 10218-2:2025 Annex A.

C = force_scale * F_max / sqrt(1000 k): F_max in [N], k in [N/mm] (x 1000 -> [N/m]),
so C is in [N / sqrt(N/m)] = [sqrt(N m)] = [m/s * sqrt(kg)]; C * sqrt(m_R^-1) is a speed [m/s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class BodyRegion:
    """Limits of one body region.

    max_force: quasi-static F_max [N]; spring_constant: k [N/mm]; effective_mass: m_H [kg].
    transient_allowed: False for skull/forehead and face (transient contact not permissible).
    """

    name: str
    max_force: float
    spring_constant: float
    effective_mass: float
    transient_allowed: bool = True


ISO_TS_15066_TABLE: dict[str, BodyRegion] = {
    r.name: r
    for r in (
        BodyRegion("skull_forehead", 130.0, 150.0, 4.4, transient_allowed=False),
        BodyRegion("face", 65.0, 75.0, 4.4, transient_allowed=False),
        BodyRegion("neck", 150.0, 50.0, 1.2),
        BodyRegion("back_shoulders", 210.0, 35.0, 40.0),
        BodyRegion("chest", 140.0, 25.0, 40.0),
        BodyRegion("abdomen", 110.0, 10.0, 40.0),
        BodyRegion("pelvis", 180.0, 25.0, 40.0),
        BodyRegion("upper_arm", 150.0, 30.0, 3.0),
        BodyRegion("lower_arm", 160.0, 40.0, 2.0),
        BodyRegion("hand", 140.0, 75.0, 0.6),
        BodyRegion("thigh", 220.0, 50.0, 75.0),
        BodyRegion("lower_leg", 130.0, 60.0, 75.0),
    )
}

CONTACT_MODES = ("quasi-static", "transient")


def region_constant(region: BodyRegion, contact: str = "quasi-static", force_scale: float = 1.0) -> float:
    """C = force_scale * F_max / sqrt(1000 k) for the contact mode [sqrt(N m)].

    Transient contact doubles F_max, except where transient contact is not permissible.
    """
    force = region.max_force
    if contact == "transient" and region.transient_allowed:
        force *= 2.0
    return force_scale * force / math.sqrt(1000.0 * region.spring_constant)


def region_inverse_mass(region: BodyRegion, contact: str = "quasi-static") -> float:
    """m_H^-1 [1/kg] entering the bound: 0 for quasi-static contact or non-permissible transient."""
    if contact == "transient" and region.transient_allowed:
        return 1.0 / region.effective_mass
    return 0.0
