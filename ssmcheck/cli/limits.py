"""`ssmcheck limits`: the SSM, PFL and combined allowed speeds against distance (paper Fig. 1)."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence

import click
import numpy as np

from ..criterion.limits import RuleCurve, limit_curves, rule_curve
from ..criterion.regions import CONTACT_MODES, ISO_TS_15066_TABLE, BodyRegion, region_constant
from ..criterion.rules import RULES, STOPPING_MODELS, parse_rule
from ..errors import ConfigError, UsageError
from ..report.limits_plot import plot_curves, plot_rule_curves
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
@click.option(
    "--rule",
    "rules",
    multiple=True,
    type=click.Choice([*RULES, "all"]),
    help="Draw the allowed speed under this rule with its distance budget (repeatable; all: every rule).",
)
@click.option("--reaction-time", type=float, help="T_r [s] for the iso15066 rules (required by them).")
@click.option(
    "--stopping",
    type=click.Choice(list(STOPPING_MODELS)),
    help="iso15066 stopping model (default constant-speed).",
)
@click.option("--human-speed", help='v_h [m/s] or "iso13855" (default per rule: 0 for lucci2020, iso13855).')
@click.option("--intrusion-distance", type=float, help="C_int [m] (default 0).")
@click.option("--sensor-uncertainty", type=float, help="Z_d [m] (default 0).")
@click.option("--robot-uncertainty", type=float, help="Z_r [m] (default 0).")
@click.option(
    "--radius", default=0.0, show_default=True, type=float, help="Capsule radius of the segment [m]."
)
@click.option("--cloud-age", default=0.0, show_default=True, type=float, help="Age of the cloud [s].")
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
    rules: tuple[str, ...],
    reaction_time: float | None,
    stopping: str | None,
    human_speed: str | None,
    intrusion_distance: float | None,
    sensor_uncertainty: float | None,
    robot_uncertainty: float | None,
    radius: float,
    cloud_age: float,
) -> None:
    """Print the allowed approach speed against distance for one body region.

    \b
    SSM:      v <= d / T_s
    PFL:      v <= C sqrt(m_R^-1)              quasi-static contact (the default)
              v <= C sqrt(m_R^-1 + m_H^-1)     transient contact (F_max doubled; skull/forehead
                                               and face keep the quasi-static limit)
              C = force_scale F_max / sqrt(1000 k)  (k in N/mm)
    combined: v <= d / T_s + the PFL term of the contact model

    With --rule, the allowed speed under each rule (ssmcheck rules) with its distance budget
    d_eff = d - radius - Z_d - Z_r - C_int - v_h (cloud_age + T_r + T_s) against the raw d.

    \b
    Examples:
      ssmcheck limits                                   # the paper's Fig. 1
      ssmcheck limits --region hand --mass 8 --stopping-time 0.25 --plot hand.png
      ssmcheck limits --rule all --reaction-time 0.1 --stopping-time 0.3 --plot rules.png
    """
    if not 0 < force_scale <= 1:
        raise UsageError(f"--force-scale must lie in (0, 1], got {force_scale}")
    if mass <= 0 or stopping_time <= 0 or step <= 0 or max_distance < 0:
        raise UsageError("--mass, --stopping-time and --step must be > 0, --max-distance >= 0")
    body = ISO_TS_15066_TABLE[region]
    n = int(round(max_distance / step)) + 1
    distances = np.array([round(i * step, 10) for i in range(n)])
    curves = limit_curves(
        body, mass, stopping_time, contact=contact, force_scale=force_scale, distances=distances
    )
    if rules:
        options = dict(
            reaction_time=reaction_time,
            stopping=stopping,
            human_speed=human_speed,
            intrusion_distance=intrusion_distance,
            sensor_uncertainty=sensor_uncertainty,
            robot_uncertainty=robot_uncertainty,
        )
        names = list(RULES) if "all" in rules else list(dict.fromkeys(rules))
        ruled = [
            _rule_curve(
                name, options, body, mass, stopping_time, distances, radius, cloud_age, contact, force_scale
            )
            for name in names
        ]
        if plot_path:  # dense, so the steps at d = b and at the split are drawn where they are
            dense = [float(x) for x in np.linspace(0.0, max(max_distance, 0.05), 1001)]
            fine = [
                _rule_curve(
                    name, options, body, mass, stopping_time, dense, radius, cloud_age, contact, force_scale
                )
                for name in names
            ]
            plot_rule_curves(
                fine, f"{region}, m_R = {mass:g} kg, T_s = {stopping_time:g} s, {contact}", plot_path
            )
        _print_rules(ruled, as_json, plot_path)
        return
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


def _rule_curve(
    name: str,
    options: Mapping[str, object],
    body: BodyRegion,
    mass: float,
    stopping_time: float,
    distances: Sequence[float] | np.ndarray,
    radius: float,
    cloud_age: float,
    contact: str,
    force_scale: float,
) -> RuleCurve:
    """One rule's curve; T_r and the stopping model are dropped for lucci2020 (they do not exist
    there: T_s includes every latency)."""
    table: dict[str, object] = {"rule": name}
    for key, value in options.items():
        if value is None or (name == "lucci2020" and key in ("reaction_time", "stopping")):
            continue
        table[key] = _number_or_text(value) if key == "human_speed" else value
    if radius < 0 or cloud_age < 0:
        raise UsageError("--radius and --cloud-age must be >= 0")
    try:
        rule = parse_rule(table, stopping_time, prefix="")
    except ConfigError as exc:
        option = "--" + (exc.where or "rule").replace("_", "-")
        raise UsageError(f"{option}: {exc.cause}") from exc
    return rule_curve(
        body,
        mass,
        rule,
        distances,
        radius=radius,
        cloud_age=cloud_age,
        contact=contact,
        force_scale=force_scale,
    )


def _number_or_text(value: object) -> object:
    try:
        return float(str(value))
    except ValueError:
        return value


def _print_rules(curves: list[RuleCurve], as_json: bool, plot_path: str | None) -> None:
    if as_json:
        doc = {
            "rules": [
                {
                    "rule": c.tag,
                    "ssm_time": c.ssm_time,
                    "budget_near": c.budget_near,
                    "budget_far": c.budget_far,
                    "split": c.split if c.split != float("inf") else None,
                    "rows": [
                        {"distance": float(d), "ssm": float(s), "pfl": float(p), "allowed": float(s + p)}
                        for d, s, p in zip(c.distance, c.ssm, c.pfl)
                    ],
                }
                for c in curves
            ],
        }
        click.echo(json.dumps(doc, indent=2))
        return
    for c in curves:
        split = f", split at d = {c.split:g} m" if c.split != float("inf") else ""
        click.echo(
            f"{c.tag}: T_ssm = {c.ssm_time:g} s, budget d - d_eff = {c.budget_near:.4f} m"
            + (f" (near) / {c.budget_far:.4f} m (far)" if c.budget_far != c.budget_near else "")
            + split
        )
    click.echo(f"{'d [m]':>8} " + " ".join(f"{c.tag:>20}" for c in curves))
    for i, d in enumerate(curves[0].distance):
        click.echo(f"{d:8.3f} " + " ".join(f"{float(c.allowed[i]):20.4f}" for c in curves))
    if plot_path:
        click.echo(f"plot written to {plot_path}")
