"""The rule in force and the distance-budget terms at a binding pair (CONTRACT §4, §5).

`rule_record(cfg)` describes the versioned rule set of a configuration for the verdict: its tag,
clauses and formula come from `criterion.rules.RULES` (not repeated here); the resolved
parameters come from the config's RuleParams; `defaults` says which of them were not given in
the configuration file. `budget_terms(row)` picks the terms of one cycles-table row (d, d_eff,
S_h, S_r, S_s, radius, v_pfl, approach and allowed speed). `interval_peak(df, start, end)` is
the row of a violation interval's peak, shared by the verdict and the evidence cards.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from ..config import CellConfig
from ..criterion.rules import RuleParams, paper_rule

#: Verdict key -> cycles-table column of the terms at the binding pair ([m] or [m/s]).
TERM_COLUMNS = {
    "d": "binding_distance",
    "d_eff": "d_eff",
    "S_h": "S_h",
    "S_r": "S_r",
    "S_s": "S_s",
    "radius": "radius",
    "v_pfl": "v_pfl",
    "approach_speed": "approach_speed",
    "allowed_speed": "allowed_speed",
}

#: [safety] keys that may take a default, and the name of the resolved parameter each sets.
_DEFAULTABLE = (
    ("human_speed", "v_h"),
    ("stopping", "stopping"),
    ("intrusion_distance", "C_int"),
    ("sensor_uncertainty", "Z_d"),
    ("robot_uncertainty", "Z_r"),
)


def rule_params(cfg: CellConfig) -> RuleParams:
    """The configuration's RuleParams (lucci2020 with every default when none was parsed)."""
    return cfg.safety.rule if cfg.safety.rule is not None else paper_rule(cfg.safety.stopping_time)


def human_speed(rule: RuleParams) -> float | str:
    """v_h as configured: "iso13855" for the piecewise ISO 13855 value, else [m/s]."""
    return "iso13855" if rule.human_speed_iso13855 else rule.human_speed_near


def parameters(rule: RuleParams) -> dict[str, Any]:
    """The resolved parameters: times [s], distances [m], speeds [m/s], k (S_s = k v_r T_s)."""
    return {
        "T_s": rule.stopping_time,
        "T_r": rule.reaction_time,
        "stopping": rule.stopping,
        "k": rule.k if rule.definition.iso else 1.0,
        "v_h": human_speed(rule),
        "v_h_near": rule.human_speed_near,
        "v_h_far": rule.human_speed_far,
        "v_h_split": rule.split_distance,
        "C_int": rule.intrusion_distance,
        "Z_d": rule.sensor_uncertainty,
        "Z_r": rule.robot_uncertainty,
    }


def _given_keys(cfg: CellConfig) -> set[str]:
    safety = cfg.raw.get("safety") if isinstance(cfg.raw, dict) else None
    return set(safety) if isinstance(safety, dict) else set()


def rule_record(cfg: CellConfig) -> dict[str, Any]:
    """The verdict's `rule`: tag, id, version, clauses, formula, defaults used, parameters."""
    rule = rule_params(cfg)
    d = rule.definition
    given = _given_keys(cfg)
    resolved = parameters(rule)
    defaults = [
        {"key": key, "parameter": name, "value": resolved[name]}
        for key, name in _DEFAULTABLE
        if key not in given and not (key == "stopping" and not d.iso)
    ]
    return {
        "tag": d.tag,
        "id": d.id,
        "version": d.version,
        "clauses": list(d.clauses),
        "formula": d.formula,
        "formula_computed": formula_text(rule, cfg.safety.contact),
        "has_pfl": d.has_pfl,
        "defaults": defaults,
        "default_texts": [{"key": k, "text": t} for k, t in d.defaults],
        "parameters": resolved,
        "assumptions": list(rule.assumptions),
    }


def formula_text(rule: RuleParams, contact: str) -> str:
    """The allowed speed as computed for this rule and contact model (plain text)."""
    pfl = "C sqrt(m_R^-1(n) + m_H^-1)" if contact == "transient" else "C sqrt(m_R^-1(n))"
    if rule.rule == "lucci2020":
        ssm = "d_eff / T_s"
    else:
        k = "T_s" if rule.k == 1.0 else "T_s / 2"
        ssm = f"max(d_eff, 0) / (T_r + {k})"
    allowed = f"{ssm} + {pfl}" if rule.has_pfl else ssm
    return f"allowed = {allowed}; {budget_text(rule)}"


def budget_text(rule: RuleParams) -> str:
    """d_eff as computed: the terms that are not identically zero for this configuration."""
    parts = ["d", "radius"]
    for name, value in (
        ("Z_d", rule.sensor_uncertainty),
        ("Z_r", rule.robot_uncertainty),
        ("C_int", rule.intrusion_distance),
    ):
        if value:
            parts.append(name)
    if rule.human_speed_near or rule.human_speed_far:
        horizon = "cloud_age + T_r + T_s" if rule.rule != "lucci2020" else "cloud_age + T_s"
        parts.append(f"v_h ({horizon})")
    return "d_eff = " + " - ".join(parts)


def _float(row: Any, column: str) -> float | None:
    try:
        v = float(row[column]) if column in row else math.nan
    except (TypeError, ValueError):
        return None
    return None if math.isnan(v) else v


def budget_terms(row: Any) -> dict[str, float | None]:
    """The budget terms of one cycles-table row (dict or Series); None where not computed."""
    return {key: _float(row, col) for key, col in TERM_COLUMNS.items()}


def peak_row(rows: pd.DataFrame) -> pd.Series:
    """The first row of largest max(utilisation, utilisation_measured) (NaN never peaks)."""
    util = np.nan_to_num(rows["utilisation"].to_numpy(float), nan=-np.inf)
    if "utilisation_measured" in rows:
        util = np.maximum(util, np.nan_to_num(rows["utilisation_measured"].to_numpy(float), nan=-np.inf))
    return rows.iloc[int(np.argmax(util))]


def interval_peak(df: pd.DataFrame, start_ns: int, end_ns: int) -> pd.Series | None:
    """The peak row among the violating cycles stamped in [start_ns, end_ns] (None: no row)."""
    if not len(df):
        return None
    stamps = df["stamp_ns"].to_numpy(dtype=np.int64)
    rows = df[(stamps >= start_ns) & (stamps <= end_ns)]
    violating = rows[rows["status"] == "violation"]
    rows = violating if len(violating) else rows
    return peak_row(rows) if len(rows) else None
