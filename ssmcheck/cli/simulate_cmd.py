"""`ssmcheck simulate`: write a simulated ROS 2 MCAP log and the cell TOML to verify it with."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import click

from . import guarded, main


@contextlib.contextmanager
def _progress(enabled: bool) -> Iterator[Any]:
    """A rich progress bar on stderr as a callback(fraction), or None."""
    if not enabled:
        yield None
        return
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    with Progress(
        TextColumn("[bold]simulating"),
        BarColumn(),
        TextColumn("{task.percentage:>3.0f}%"),
        TimeRemainingColumn(),
        console=Console(stderr=True),
        transient=True,
    ) as bar:
        task = bar.add_task("simulate", total=1.0)
        yield lambda f: bar.update(task, completed=f)


def _refuse_overwrite(output: Path, force: bool) -> None:
    """Without --force an existing OUT.mcap or OUT.toml is a usage error (exit 2), nothing written;
    so is an output directory that does not exist (it is not created)."""
    from ..errors import UsageError

    if not output.parent.is_dir():
        raise UsageError(f"the output directory {str(output.parent)!r} does not exist", file=str(output))
    for path in (output, output.with_suffix(".toml")):
        if path.is_dir():
            raise UsageError("is a directory, not a file", file=str(path))
        if path.exists() and not force:
            raise UsageError("exists; pass --force to overwrite it", file=str(path))


@main.command("simulate")
@click.option(
    "-o",
    "--output",
    "output",
    required=True,
    type=click.Path(dir_okay=False, path_type=Path),
    help="Output log OUT.mcap; the cell configuration is written to OUT.toml beside it.",
)
@click.option(
    "--scenario",
    required=True,
    type=click.Choice(["handover", "intrusion"]),
    help="handover: the paper's shared-workspace setting; intrusion: the operator walks in and out.",
)
@click.option(
    "--policy",
    default="mixed",
    show_default=True,
    type=click.Choice(["ssm", "pfl", "mixed"]),
    help="Online speed-scaling criterion of the simulated controller.",
)
@click.option(
    "--seed", default=0, show_default=True, type=int, help="Random seed (the run is deterministic for it)."
)
@click.option(
    "--duration",
    default=10.0,
    show_default=True,
    type=click.FloatRange(0.1, 3600),
    help="Length of the log [s].",
)
@click.option(
    "--robot",
    default="panda",
    show_default=True,
    type=click.Choice(["panda", "ur5"]),
    help="Built-in robot of the cell (example-robot-data).",
)
@click.option(
    "--fault",
    default=None,
    type=click.Choice(["late", "drop", "ignore-region", "sign"]),
    help="Inject a controller fault (the log then violates the criterion).",
)
@click.option(
    "--cloud-rate", default=15.0, show_default=True, type=click.FloatRange(10, 30), help="Camera rate [Hz]."
)
@click.option(
    "--decimation",
    default=1,
    show_default=True,
    type=click.IntRange(1, 8),
    help="Keep every n-th camera pixel per direction (1 = full 512x424 density, ~5,600 points).",
)
@click.option(
    "--rule",
    default="lucci2020",
    show_default=True,
    type=click.Choice(["lucci2020", "iso15066-ssm", "iso15066-combined"]),
    help="Criterion of the online controller, written to OUT.toml [safety] rule so that the audit "
    "uses the same one (iso rules: reaction_time = 0.1 s, the ISO 13855 human speed).",
)
@click.option("--quiet", is_flag=True, help="No progress bar and no summary.")
@click.option("--force", is_flag=True, help="Overwrite OUT.mcap / OUT.toml when they exist.")
@guarded
def simulate_command(
    output: Path,
    scenario: str,
    policy: str,
    seed: int,
    duration: float,
    robot: str,
    fault: str | None,
    cloud_rate: float,
    decimation: int,
    rule: str,
    quiet: bool,
    force: bool,
) -> None:
    """Simulate a robot cell and write OUT.mcap as `ros2 bag record` would, plus OUT.toml.

    The log holds /joint_states (200 Hz), /joint_command (the commanded velocity after online
    scaling), /human/points (labelled PointCloud2 in the "camera" frame), /tf_static and
    /safety/scaling. Without --fault, the log is compliant: `ssmcheck verify` exits 0.

    \b
    Examples:
      ssmcheck simulate -o run.mcap --scenario handover
      ssmcheck simulate -o ssm.mcap --scenario handover --policy ssm --seed 3 --duration 30
      ssmcheck simulate -o ur5.mcap --scenario intrusion --robot ur5
      ssmcheck simulate -o iso.mcap --scenario handover --rule iso15066-combined --duration 3
      ssmcheck simulate -o bad.mcap --scenario handover --fault sign
      ssmcheck verify bad.mcap --config bad.toml      # exits 1
    """
    from ..simulate import SimSpec, simulate

    spec = SimSpec(
        scenario=scenario,
        policy=policy,
        seed=seed,
        duration=duration,
        robot=robot,
        fault=fault,
        cloud_rate=cloud_rate,
        decimation=decimation,
        rule=rule,
    )
    if output.suffix != ".mcap":
        output = output.with_name(output.name + ".mcap")
    _refuse_overwrite(output, force)
    with _progress(not quiet and sys.stderr.isatty()) as bar:
        summary = simulate(spec, output, progress=bar)
    if not quiet:
        click.echo(
            f"wrote {summary.mcap} ({summary.n_clouds} clouds, {summary.points_per_cloud:.0f} points "
            f"per non-empty cloud, {summary.n_states} joint states) and {summary.toml}"
        )
