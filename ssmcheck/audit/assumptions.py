"""The assumptions in force for a verdict, in plain words (listed in the verdict and the report)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..config import CellConfig
from ..logs.types import RecordingInfo

if TYPE_CHECKING:
    from ..robot import RobotModel


def assumptions(cfg: CellConfig, model: RobotModel, info: RecordingInfo) -> list[str]:
    """The assumptions in force for this verdict, in plain words."""
    out = list(model.assumptions)
    s = cfg.safety
    if info.velocity_source == "measured":
        out.append("no command topic: the measured joint velocity was checked instead of the commanded one")
    elif info.has_measured_velocity:
        out.append("both the commanded and the measured joint velocity were checked")
    out.append(
        f"contact model: {s.contact}"
        + (
            " (F_max doubled and m_H^-1 added, except skull_forehead and face)"
            if s.contact == "transient"
            else " (m_H^-1 = 0)"
        )
    )
    if s.force_scale != 1.0:
        out.append(f"force_scale = {s.force_scale:g}: every F_max multiplied by it")
    out.append(
        f"stopping time T_s = {s.stopping_time:g} s includes every latency (sensing, processing, reaction)"
    )
    out.append(
        f"pairs closer than d_min = {s.d_min:g} m are also checked by pure PFL on the full point speed"
    )
    out.append(
        "human points are taken as static during T_s; link thickness is not modelled; "
        "ISO/TS 15066 force limits only (no pressure limits)"
    )
    if s.velocity_from_positions:
        out.append(
            "velocity_from_positions = true: the measured joint velocity checked is the central "
            "difference of the logged positions, not the published velocity"
        )
    out += [excess.text(joint) for joint, excess in info.limit_excesses.items()]
    if any(v == "strictest" for v in cfg.labels.values()):
        out.append(f"label(s) mapped to 'strictest' use region {cfg.strictest_region()}")
    return list(dict.fromkeys(out))
