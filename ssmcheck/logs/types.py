"""What log reading hands to the audit: cycles and a description of the recording."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .plausibility import LimitExcess


@dataclass(frozen=True)
class FileInfo:
    """One input file: path, size [bytes], SHA-256 of its bytes."""

    path: Path
    size: int
    sha256: str


@dataclass(frozen=True)
class Interval:
    """A time interval [start_ns, end_ns] (header-stamp time) with a reason."""

    start_ns: int
    end_ns: int
    reason: str


@dataclass
class Cycle:
    """One cycle: one control instant, the stamp of a cloud, command or joint state (CONTRACT §3).

    q: (n,) joint positions in the model's joint order [rad or m], interpolated; None when
    unavailable. qd_cmd / qd_meas: (n,) commanded / measured joint velocities [rad/s or m/s].
    points: (P, 3) human points in the base frame [m], finite only. region: (P,) region index
    into CellConfig.region_names(). n_dropped: points dropped (non-finite or ignored label).
    delta_applied: the online scaling held at the stamp (None without a scaling topic).
    reason: None when the cycle can be checked; otherwise why it is unverifiable.
    event: the streams with a message at this stamp, "cloud", "command", "state" joined by "+"
    in that order. points / region / n_dropped / frame_id are those of the held cloud (the
    latest at or before the stamp, stamped cloud_stamp_ns [ns], cloud_age [s] old): every cycle
    holding one cloud shares its arrays (the same objects, never copied; do not modify them).
    """

    index: int
    stamp_ns: int
    q: np.ndarray | None
    qd_cmd: np.ndarray | None
    qd_meas: np.ndarray | None
    points: np.ndarray
    region: np.ndarray
    n_dropped: int = 0
    delta_applied: float | None = None
    reason: str | None = None
    frame_id: str = ""
    event: str = "cloud"
    cloud_stamp_ns: int | None = None
    cloud_age: float | None = None


@dataclass
class RecordingInfo:
    """What is known about a recording once read (complete only after cycles are exhausted).

    name: file or bag directory name. first_ns: stamp of the recording's first message
    (t = 0 in the cycles table). velocity_source: "command" or "measured" (no command topic).
    damage: descriptions of damage found (truncation, CRC); non-empty means exit 2.
    gaps: unverifiable intervals between cycles (camera dropout, salvaged tail, ...).
    notes: informational findings (ignored extra joints, dropped points, ...).
    storage / reader: the detected storage and the library that read it.
    before_first_cloud_ns: time from the first message to the first cloud [ns], not audited
    (None: no cloud).
    """

    name: str
    files: list[FileInfo] = field(default_factory=list)
    first_ns: int | None = None
    last_ns: int | None = None
    velocity_source: str = "command"
    has_measured_velocity: bool = False
    has_scaling: bool = False
    damage: list[str] = field(default_factory=list)
    gaps: list[Interval] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    #: joint -> its largest excess beyond the URDF limits (the verdict lists them as assumptions)
    limit_excesses: dict[str, LimitExcess] = field(default_factory=dict)
    topics: dict[str, dict] = field(default_factory=dict)
    storage: str = ""  # e.g. "rosbag2 sqlite3", "rosbag1", "mcap" (logs/storage.py)
    reader: str = ""  # the reader of that storage, e.g. "rosbags 0.11.9"
    before_first_cloud_ns: int | None = None
