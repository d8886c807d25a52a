"""One evidence card per violation interval: what an assessor needs to check the finding.

Everything comes from the cycles table (rows of the interval and its peak) and, when the audit
ran with a PeakSink, the peak cycle's scene (segment ends, cloud, binding pair, q and the
checked velocity). Budget terms (d_eff, S_h, S_r, S_s, radius, v_pfl) are shown when the
cycles table has them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from ..audit.result import PeakSnapshot, RecordingResult, ViolationInterval
from ..criterion.rules import RuleParams
from .rule_terms import peak_row, rule_params

#: Budget terms at the binding pair: column, label, unit (shown when the column is present).
BUDGET_TERMS = (
    ("binding_distance", "d (point to segment axis)", "m"),
    ("d_eff", "d_eff (distance after the budget)", "m"),
    ("S_h", "S_h = v_h (T_r + T_s) (human motion)", "m"),
    ("S_r", "S_r = v_r T_r (robot reaction)", "m"),
    ("S_s", "S_s = k v_r T_s (robot stopping)", "m"),
    ("radius", "link radius", "m"),
    ("v_pfl", "v_pfl (PFL term of the allowed speed)", "m/s"),
    ("min_distance", "minimum distance of the cycle (any pair)", "m"),
    ("cloud_age", "age of the cloud at the cycle", "s"),
)


@dataclass(frozen=True)
class CardFiles:
    """Paths (relative to the report folder) of one card's evidence files ("" when not written)."""

    snapshot: str = ""
    mcap: str = ""


def cycle_width_ns(df: pd.DataFrame) -> int:
    """The typical time between cycles [ns] (median stamp difference; 0 with < 2 cycles)."""
    if len(df) < 2:
        return 0
    d = np.diff(np.sort(df["stamp_ns"].to_numpy(dtype=np.int64)))
    d = d[d > 0]
    return int(np.median(d)) if d.size else 0


def _value(row: pd.Series, col: str) -> float | None:
    if col not in row.index:
        return None
    try:
        v = float(row[col])
    except (TypeError, ValueError):
        return None
    return None if math.isnan(v) else v


def _speeds(peak: pd.Series, rule: RuleParams) -> dict[str, Any]:
    """Approach vs allowed speed at the peak, split into the rule's SSM and PFL parts [m/s].

    SSM part: d_eff / T_s (lucci2020) or max(d_eff, 0) / (T_r + k T_s) (iso rules), 0 when the
    close-range check binds; the PFL part is v_pfl (0 under iso15066-ssm).
    """
    allowed = _value(peak, "allowed_speed")
    d = _value(peak, "d_eff")
    d = _value(peak, "binding_distance") if d is None else d
    close = bool(peak.get("close_range")) if "close_range" in peak.index else False
    if d is not None and rule.rule != "lucci2020":
        d = max(d, 0.0)
    ssm = 0.0 if close else (d / rule.ssm_time if d is not None else None)
    pfl = _value(peak, "v_pfl")
    pfl = _value(peak, "pfl_speed") if pfl is None else pfl
    if pfl is None and allowed is not None and ssm is not None:
        pfl = allowed - ssm
    return {
        "approach": _value(peak, "approach_speed"),
        "allowed": allowed,
        "ssm": ssm,
        "pfl": pfl,
        "margin": _value(peak, "margin"),
        "close_range": close,
    }


def _joints(snap: PeakSnapshot | None) -> list[dict[str, Any]]:
    if snap is None or snap.q is None:
        return []
    qd = snap.qd if snap.qd is not None else np.full(len(snap.q), np.nan)
    return [{"name": n, "q": float(a), "qd": float(b)} for n, a, b in zip(snap.joint_names, snap.q, qd)]


def _xyz(v: np.ndarray | None) -> str:
    return "—" if v is None else "(" + ", ".join(f"{x:.4f}" for x in np.asarray(v, float)) + ") m"


def evidence_card(
    index: int,
    interval: ViolationInterval,
    result: RecordingResult,
    snap: PeakSnapshot | None,
    files: CardFiles,
    width_ns: int,
) -> dict[str, Any]:
    """The context of one card (index from 1)."""
    df = result.cycles
    stamps = df["stamp_ns"].to_numpy(dtype=np.int64)
    rows = df[(stamps >= interval.start_ns) & (stamps <= interval.end_ns)]
    violating = rows[rows["status"] == "violation"]
    peak = peak_row(violating if len(violating) else rows)
    terms = [
        {"key": col, "label": label, "value": _value(peak, col), "unit": unit}
        for col, label, unit in BUDGET_TERMS
        if col in peak.index and _value(peak, col) is not None
    ]
    rule = rule_params(result.config)
    # the budget's constants of the configuration (CONTRACT §4), shown beside the pair's terms
    terms += [
        {"key": key, "label": label, "value": value, "unit": "m"}
        for key, label, value in (
            ("C_int", "C_int (intrusion distance)", rule.intrusion_distance),
            ("Z_d", "Z_d (sensor uncertainty)", rule.sensor_uncertainty),
            ("Z_r", "Z_r (robot uncertainty)", rule.robot_uncertainty),
        )
    ]
    duration_ns = max(int(interval.end_ns - interval.start_ns), width_ns)
    return {
        "index": index,
        "id": f"violation-{index:02d}",
        "start_ns": int(interval.start_ns),
        "end_ns": int(interval.end_ns),
        "start_t": interval.start_t,
        "end_t": interval.end_t,
        "duration_s": duration_ns / 1e9,
        "n_cycles": int(interval.n_cycles),
        "peak_utilisation": interval.peak_utilisation,
        "peak_delta": _value(peak, "delta"),
        "peak_t": float(peak["t"]),
        "peak_ns": int(peak["stamp_ns"]),
        "segment": str(peak["segment"]),
        "body_region": str(peak["body_region"]),
        "segments": sorted({str(s) for s in violating["segment"] if str(s)}),
        "regions": sorted({str(s) for s in violating["body_region"] if str(s)}),
        "terms": terms,
        "speeds": _speeds(peak, rule),
        "binding_velocity": str(peak.get("binding_velocity") or peak.get("checked_velocity") or ""),
        "human_point": _xyz(snap.point_xyz if snap else None),
        "link_point": _xyz(snap.link_xyz if snap else None),
        "joints": _joints(snap),
        "snapshot": files.snapshot,
        "mcap": files.mcap,
        "has_snapshot": snap is not None,
    }


def match_peaks(result: RecordingResult) -> list[PeakSnapshot | None]:
    """For each violation interval, the PeakSink snapshot taken inside it (None without one)."""
    out: list[PeakSnapshot | None] = []
    for v in result.violations:
        inside = [p for p in result.peaks if v.start_ns <= p.stamp_ns <= v.end_ns]
        out.append(max(inside, key=lambda p: p.utilisation) if inside else None)
    return out
