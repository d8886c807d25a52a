"""`ssmcheck compare`: the paper's Table I (r and approach speed) on SSM, PFL and Mixed runs."""

from __future__ import annotations

import json
from pathlib import Path

import click

from ..errors import InputError, UsageError
from . import guarded, main


@main.command("compare")
@click.argument("log_ssm", type=click.Path(path_type=Path))
@click.argument("log_pfl", type=click.Path(path_type=Path))
@click.argument("log_mixed", type=click.Path(path_type=Path))
@click.option(
    "--config",
    "config_path",
    required=True,
    type=click.Path(dir_okay=False, path_type=Path),
    help="Cell configuration (the same cell for the three runs).",
)
@click.option(
    "--json",
    "json_path",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Also write the tables and tests as JSON.",
)
@click.option(
    "--period",
    default=0.12,
    show_default=True,
    type=click.FloatRange(0.001, 10),
    help="Sampling period [s] (the paper: 120 ms).",
)
@guarded
def compare_command(
    log_ssm: Path, log_pfl: Path, log_mixed: Path, config_path: Path, json_path: Path | None, period: float
) -> None:
    """Compare three runs of one cell: SSM-only, PFL-only and Mixed (combined) online scaling.

    Prints Table I of Lucci et al. (RA-L 2020): mean, std, quartiles and max of
    r = n.v_tool / d_tool and of the end-effector approach speed, sampled every 120 ms,
    with one-sided Mann-Whitney tests (Mixed > SSM, SSM > PFL, Mixed > PFL) and effect sizes.

    \b
    Examples:
      for p in ssm pfl mixed; do
        ssmcheck simulate -o $p.mcap --scenario handover --policy $p --seed 1 --duration 60
      done
      ssmcheck compare ssm.mcap pfl.mcap mixed.mcap --config mixed.toml
    """
    from ..audit import audit_recording
    from ..config import load_config
    from ..report.compare import compare_results, format_comparison
    from ..robot import RobotModel

    for p in (log_ssm, log_pfl, log_mixed):
        if not p.exists():
            raise UsageError("no such file or directory", file=str(p))
    cfg = load_config(config_path)
    model = RobotModel.from_config(cfg)
    logs = {"SSM": log_ssm, "PFL": log_pfl, "Mixed": log_mixed}
    audited = {name: audit_recording(log, cfg, model) for name, log in logs.items()}
    for res in audited.values():
        if res.error:  # as before the audit was shared: a log that cannot be read fails the command
            raise InputError(res.error)
    result = compare_results(audited, period)
    click.echo(format_comparison(result))
    if json_path is not None:
        data = {
            "period_s": period,
            "r": result.table_r.to_dict(orient="index"),
            "approach_speed": result.table_speed.to_dict(orient="index"),
            "tests": result.tests.to_dict(orient="records"),
            "cycles": result.n_cycles,
        }
        json_path.write_text(json.dumps(data, indent=2, default=float), encoding="utf-8")
