"""`ssmcheck limits`: the SSM, PFL and combined allowed speeds against distance (paper Fig. 1)."""

from __future__ import annotations

import json

import click

from ..criterion.limits import limit_curves, plot_curves
from ..criterion.regions import CONTACT_MODES, ISO_TS_15066_TABLE, region_constant
from ..errors import UsageError
from . import guarded, main


@main.command("limits")
@click.option(
    "--region",
    default="upper_arm",
    show_default=True,
    type=click.Choice(sorted(ISO_TS_15066_TABLE)),
    help="ISO/TS 15066 body region.",
)
@click.option(
    "--mass", "mass", default=14.0, show_default=True, type=float, help="Robot reflected mass m_R [kg]."
)
@click.option("--stopping-time", default=0.5, show_default=True, type=float, help="T_s [s].")
@click.option(
    "--contact",
    default="quasi-static",
    show_default=True,
    type=click.Choice(CONTACT_MODES),
    help="Contact model: transient doubles F_max and adds m_H^-1.",
)
@click.option(
    "--force-scale", default=1.0, show_default=True, type=float, help="Multiplies F_max, in (0, 1]."
)
@click.option("--max-distance", default=0.5, show_default=True, type=float, help="Table range [m].")
@click.option("--step", default=0.05, show_default=True, type=float, help="Table step [m].")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), help="Write the curves as PNG/SVG.")
@click.option("--json", "as_json", is_flag=True, help="Print the table as JSON.")
@guarded
def limits(
    region: str,
    mass: float,
    stopping_time: float,
    contact: str,
    force_scale: float,
    max_distance: float,
    step: float,
    plot_path: str | None,
    as_json: bool,
) -> None:
    """Print the allowed approach speed against distance for one body region.

    \b
    SSM:      v <= d / T_s
    PFL:      v <= C sqrt(m_R^-1)              quasi-static contact (the default)
              v <= C sqrt(m_R^-1 + m_H^-1)     transient contact (F_max doubled; skull/forehead
                                               and face keep the quasi-static limit)
              C = force_scale F_max / sqrt(1000 k)  (k in N/mm)
    combined: v <= d / T_s + the PFL term of the contact model

    \b
    Examples:
      ssmcheck limits                                   # the paper's Fig. 1
      ssmcheck limits --region hand --mass 8 --stopping-time 0.25 --plot hand.png
    """
    if not 0 < force_scale <= 1:
        raise UsageError(f"--force-scale must lie in (0, 1], got {force_scale}")
    if mass <= 0 or stopping_time <= 0 or step <= 0 or max_distance < 0:
        raise UsageError("--mass, --stopping-time and --step must be > 0, --max-distance >= 0")
    body = ISO_TS_15066_TABLE[region]
    n = int(round(max_distance / step)) + 1
    distances = [round(i * step, 10) for i in range(n)]
    curves = limit_curves(
        body, mass, stopping_time, contact=contact, force_scale=force_scale, distances=distances
    )
    if plot_path:
        plot_curves(curves, plot_path)
    if as_json:
        click.echo(
            json.dumps(
                {
                    "region": region,
                    "reflected_mass": mass,
                    "stopping_time": stopping_time,
                    "contact": contact,
                    "force_scale": force_scale,
                    "C": region_constant(body, contact, force_scale),
                    "pfl_speed": curves.pfl_speed,
                    "rows": [
                        {"distance": float(d), "ssm": float(s), "pfl": float(p), "combined": float(c)}
                        for d, s, p, c in zip(curves.distance, curves.ssm, curves.pfl, curves.combined)
                    ],
                },
                indent=2,
            )
        )
        return
    click.echo(
        f"{region}: F_max = {body.max_force:g} N, k = {body.spring_constant:g} N/mm, "
        f"m_H = {body.effective_mass:g} kg; m_R = {mass:g} kg, T_s = {stopping_time:g} s, {contact}"
    )
    click.echo(
        f"PFL limit {curves.pfl_speed:.4f} m/s; PFL allows more than SSM below "
        f"d = {curves.crossover_distance:.4f} m"
    )
    click.echo(f"{'d [m]':>8} {'SSM [m/s]':>10} {'PFL [m/s]':>10} {'combined [m/s]':>15}")
    for d, s, p, c in zip(curves.distance, curves.ssm, curves.pfl, curves.combined):
        click.echo(f"{d:8.3f} {s:10.4f} {p:10.4f} {c:15.4f}")
    if plot_path:
        click.echo(f"plot written to {plot_path}")
