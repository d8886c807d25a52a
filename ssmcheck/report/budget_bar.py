"""The distance budget of the worst cycle as a stacked bar (inline HTML/CSS, no script).

d at the binding pair is split into what the rule subtracts from it (CONTRACT §4: radius, Z_d,
Z_r, C_int, S_h = v_h (T_r + T_s), and v_h cloud_age, the human's motion while the cloud
aged) and what remains, d_eff. When the budget exceeds d (d_eff < 0) the bar spans the budget
and a marker shows where d ends. Widths are percentages of the bar; every value is a number.
"""

from __future__ import annotations

from typing import Any

#: Pieces of the budget in the order they are stacked: key, label, CSS class.
PIECES = (
    ("radius", "link radius", "b-radius"),
    ("Z_d", "Z_d sensor uncertainty", "b-zd"),
    ("Z_r", "Z_r robot uncertainty", "b-zr"),
    ("C_int", "C_int intrusion distance", "b-cint"),
    ("S_h", "S_h = v_h (T_r + T_s) human motion", "b-sh"),
    ("S_age", "v_h · cloud_age (human motion while the cloud aged)", "b-age"),
)
#: Pieces below this [m] are rounding residue, not drawn.
_TINY = 1e-12


def _num(value: Any) -> float | None:
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else None


def budget_bar(worst: dict[str, Any] | None, parameters: dict[str, Any]) -> dict[str, Any] | None:
    """The bar's context from the verdict's worst cycle and rule parameters (None: no pair).

    worst: `worst_cycle` of the verdict (its `terms`); parameters: `rule.parameters`.
    Values [m]; `pct` in % of the bar's length, `d_pct` where d ends.
    """
    terms = (worst or {}).get("terms") or {}
    d, d_eff = _num(terms.get("d")), _num(terms.get("d_eff"))
    if d is None or d_eff is None:
        return None
    values = {
        "radius": _num(terms.get("radius")) or 0.0,
        "Z_d": float(parameters["Z_d"]),
        "Z_r": float(parameters["Z_r"]),
        "C_int": float(parameters["C_int"]),
        "S_h": _num(terms.get("S_h")) or 0.0,
    }
    # what d - d_eff holds beyond the listed terms: v_h cloud_age (never negative on screen)
    values["S_age"] = max(d - d_eff - sum(values.values()), 0.0)
    budget = sum(values.values())
    remaining = max(d_eff, 0.0)
    total = max(d, budget + remaining, _TINY)
    pieces = [
        {"key": key, "label": label, "cls": cls, "value": values[key], "pct": 100.0 * values[key] / total}
        for key, label, cls in PIECES
        if values[key] > _TINY
    ]
    if remaining > _TINY:
        pieces.append(
            {
                "key": "d_eff",
                "label": "d_eff what remains of d",
                "cls": "b-rest",
                "value": remaining,
                "pct": 100.0 * remaining / total,
            }
        )
    return {
        "d": d,
        "d_eff": d_eff,
        "budget": budget,
        "exceeded": d_eff < 0,
        "d_pct": 100.0 * d / total,
        "pieces": pieces,
        "all": [{"key": k, "label": lab, "value": values[k]} for k, lab, _ in PIECES],
    }
