"""Random test material for the engine: rigid segments, velocities, points, regions, cycles.

Everything is drawn from a numpy Generator seeded by hypothesis (so failures shrink to a seed
and CI is deterministic with derandomize=True).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ssmcheck.criterion import HumanPoints, RobotState
from ssmcheck.criterion.regions import ISO_TS_15066_TABLE, region_constant, region_inverse_mass

from .reference import random_inverse_inertia, random_rigid_segment

REGIONS = list(ISO_TS_15066_TABLE.values())


@dataclass
class Cycle:
    """One random cycle: engine inputs plus the flat per-pair arrays the reference needs."""

    state: RobotState
    qd: np.ndarray
    humans: HumanPoints
    T: float
    d_min: float
    contact: str

    def pair_arrays(self):
        """Arrays over all S x P pairs, segment-major (pair k = (k // P, k % P))."""
        S, P = self.state.n_segments, self.humans.n_points
        si = np.repeat(np.arange(S), P)
        pj = np.tile(np.arange(P), S)
        n = self.qd.size
        return (
            si,
            pj,
            dict(
                r_a=self.state.r_a[si],
                r_b=self.state.r_b[si],
                J_a=self.state.J_a[si],
                J_b=self.state.J_b[si],
                B_inv=np.broadcast_to(self.state.B_inv, (si.size, n, n)),
                qd=np.broadcast_to(self.qd, (si.size, n)),
                p=self.humans.points[pj],
                C=self.humans.C[pj],
                mh=self.humans.mh_inv[pj],
                T=np.full(si.size, self.T),
            ),
        )


def random_regions(rng: np.random.Generator, P: int, contact: str, force_scale: float):
    """C [sqrt(N m)] and m_H^-1 [1/kg] of P points with random ISO/TS 15066 regions."""
    idx = rng.integers(0, len(REGIONS), P)
    C = np.array([region_constant(REGIONS[i], contact, force_scale) for i in idx])
    mh = np.array([region_inverse_mass(REGIONS[i], contact) for i in idx])
    return C, mh, idx


def random_points(rng: np.random.Generator, r_a, r_b, P: int, near: float, far: float):
    """P points around a random segment point, at a distance in [near, far] [m] of it."""
    base = r_a + rng.uniform(-0.2, 1.2, (P, 1)) * (r_b - r_a)
    direction = rng.normal(size=(P, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    return base + direction * rng.uniform(near, far, (P, 1))


def random_cycle(
    rng: np.random.Generator, S: int, P: int, close: bool, contact: str, n: int | None = None
) -> Cycle:
    """A cycle of S independent rigid segments (n joints, one B^-1) and P human points.

    close=True: d_min in [0.05, 0.3] m and some points nearer than it; else d_min = 0.
    """
    n = int(rng.integers(2, 8)) if n is None else n
    segs = [random_rigid_segment(rng, n, length=(0.0 if rng.random() < 0.05 else None)) for _ in range(S)]
    r_a, r_b, J_a, J_b = (np.stack(x) for x in zip(*segs))
    B_inv = random_inverse_inertia(rng, n) * rng.uniform(0.05, 2.0)
    qd = rng.normal(size=n) * rng.uniform(0.1, 3.0)
    if rng.random() < 0.1:
        qd[rng.integers(0, n)] = 0.0
    owner = rng.integers(0, S, P)
    near = 0.01 if close else 0.02
    pts = np.concatenate([random_points(rng, r_a[o], r_b[o], 1, near, 0.8) for o in owner])
    force_scale = float(rng.choice([1.0, rng.uniform(0.01, 1.0)]))
    C, mh, idx = random_regions(rng, P, contact, force_scale)
    T = float(np.exp(rng.uniform(np.log(0.02), np.log(5.0))))
    d_min = float(rng.uniform(0.05, 0.3)) if close else 0.0
    state = RobotState(r_a, r_b, J_a, J_b, B_inv)
    return Cycle(state, qd, HumanPoints(pts, C, mh, idx), T, d_min, contact)
