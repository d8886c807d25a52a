"""`ssmcheck rules`: the versioned rule sets, their formulas, standard clauses and defaults."""

from __future__ import annotations

import json
from typing import Any

import click

from ..criterion.rules import ISO13855_FAR, ISO13855_NEAR, ISO13855_SPLIT, RULES, STOPPING_MODELS
from . import guarded, main


@main.command("rules")
@click.option("--json", "as_json", is_flag=True, help="Print the rule sets as JSON.")
@guarded
def rules(as_json: bool) -> None:
    """List the rule sets that [safety] rule selects (CONTRACT §4), with their versions.

    \b
    Every rule uses the distance budget, per pair and per s:
      d_eff = d - radius - Z_d - Z_r - C_int - v_h (cloud_age + T_r + T_s)

    \b
    Examples:
      ssmcheck rules
      ssmcheck rules --json
    """
    doc: list[dict[str, Any]] = [
        {
            "rule": r.tag,
            "id": r.id,
            "version": r.version,
            "formula": r.formula,
            "clauses": list(r.clauses),
            "defaults": dict(r.defaults),
        }
        for r in RULES.values()
    ]
    if as_json:
        click.echo(
            json.dumps(
                {
                    "rules": doc,
                    "stopping": STOPPING_MODELS,
                    "iso13855": {"near": ISO13855_NEAR, "far": ISO13855_FAR, "split": ISO13855_SPLIT},
                },
                indent=2,
            )
        )
        return
    for entry in doc:
        click.echo(f"{entry['rule']}")
        click.echo(f"  {entry['formula']}")
        for clause in entry["clauses"]:
            click.echo(f"  implements: {clause}")
        for key, value in entry["defaults"].items():
            click.echo(f"  default {key}: {value}")
        click.echo("")
    click.echo(
        f'stopping: "constant-speed" k = 1, "linear" k = 1/2 (S_s = k v_r T_s); human_speed "iso13855": '
        f"{ISO13855_NEAR:g} m/s where d <= {ISO13855_SPLIT:g} m, else {ISO13855_FAR:g} m/s"
    )
