"""Digests of the cycle assembler's buffers (CycleAssembler.fingerprint): the pieces of state
that shape the cycles still to come, hashed bit for bit, so that a reader started part-way
through a log can be proven to be in the single-pass state at a window edge."""

from __future__ import annotations

import hashlib

import numpy as np

from .series import PendingCloud, Series


def hash_cloud(h: hashlib.blake2b, c: PendingCloud) -> None:
    """Every field of a buffered cloud that shapes a cycle; its points and regions bit for bit."""
    h.update(
        repr(
            (
                c.stamp_ns,
                c.log_time,
                c.frame_id,
                c.n_dropped,
                c.n_nonfinite,
                c.n_raw,
                c.stamp_problem,
                None if c.link is None else c.link.link,
                c.place_problem,
                c.points.dtype.str,
                c.points.shape,
                c.region.dtype.str,
            )
        ).encode()
    )
    h.update(np.ascontiguousarray(c.points).tobytes())
    h.update(np.ascontiguousarray(c.region).tobytes())


def hash_series(h: hashlib.blake2b, series: Series, floor: int | None) -> None:
    """A buffered series: its stamps, its stamp-order stretches from floor [ns] on (all when
    None), its samples bit for bit."""
    suspect = [x for x in series.suspect if floor is None or x[1] >= floor]
    h.update(repr((len(series.stamps), series.max_stamp, suspect)).encode())
    h.update(np.asarray(series.stamps, dtype=np.int64).tobytes())
    for s in series.samples:
        h.update(
            repr(
                (
                    s.stamp_ns,
                    s.values.dtype.str,
                    s.values.shape,
                    None if s.velocity is None else (s.velocity.dtype.str, s.velocity.shape),
                )
            ).encode()
        )
        h.update(np.ascontiguousarray(s.values).tobytes())
        if s.velocity is not None:
            h.update(np.ascontiguousarray(s.velocity).tobytes())
