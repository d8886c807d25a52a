"""The batch path keeps the per-configuration cost low (loose bound: the machine is shared)."""

from __future__ import annotations

import time

import numpy as np


def test_panda_batch_cost_per_configuration(panda_locked):
    Q = panda_locked.coords.sample(np.random.default_rng(5), 2000)
    panda_locked.states(Q[:50])
    best = np.inf
    for _ in range(2):
        t = time.perf_counter()
        states = panda_locked.states(Q)
        best = min(best, time.perf_counter() - t)
    assert len(states) == 2000
    assert best / len(Q) < 250e-6  # ~15-25 us idle on this machine; generous for a loaded CI box
