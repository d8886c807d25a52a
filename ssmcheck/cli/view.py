"""`ssmcheck view LOG --config CELL -o REC.rrd [--spawn]`: audit a log into a Rerun recording."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from ..status import ExitStatus
from . import MAX_CHUNK_OPT, apply_max_chunk, guarded, main
from .render import expected_cycles, progress_context


def _human_size(n: int) -> str:
    """Bytes as B / kB / MB (powers of 1000)."""
    for unit, scale in (("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.1f} {unit}"
    return f"{n} B"


def spawn_viewer(path: Path) -> str:
    """Open `path` in a Rerun viewer of the installed rerun-sdk (a detached window), its cursor
    at the first violation's peak (as `ssmcheck open`); the line saying where it opened, or
    raises SsmcheckError (ViewerError: the viewer cannot start, e.g. no display)."""
    from .open import show

    line, _ = show(path, None, headless=False, port=None)
    return line


def _spawn(output: Path) -> None:
    """--spawn: open the viewer; a viewer that cannot start is a note, not the audit's status."""
    from ..errors import SsmcheckError

    try:
        click.echo(spawn_viewer(output))
    except SsmcheckError as exc:
        click.echo(
            f"ssmcheck: could not start the Rerun viewer ({exc.cause}); "
            f"open it with: ssmcheck open {output} (or rerun {output})",
            err=True,
        )


@main.command("view")
@click.argument("log", type=click.Path(exists=True, path_type=Path))
@click.option(
    "--config",
    "config_path",
    required=True,
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    help="Cell configuration (TOML).",
)
@click.option(
    "-o",
    "--output",
    required=True,
    type=click.Path(dir_okay=False, path_type=Path),
    help="Rerun recording to write (.rrd).",
)
@click.option(
    "--spawn", is_flag=True, help="Open the Rerun viewer on the recording when done, at the first violation."
)
@click.option(
    "--quiet", "-q", is_flag=True, help="No progress bar and no summary (errors still go to stderr)."
)
@click.option(
    "--cloud-every",
    type=click.IntRange(min=1),
    default=None,
    help="Away from violations keep the human cloud of every N-th cycle only "
    "[default: every cycle for the first 3000 cycles, then every 10th].",
)
@click.option(
    "--max-points",
    type=click.IntRange(min=1),
    default=None,
    help="Away from violations keep at most N points per cloud (evenly strided) [default: all].",
)
@MAX_CHUNK_OPT
@guarded
def view(
    log: Path,
    config_path: Path,
    output: Path,
    spawn: bool,
    quiet: bool,
    cloud_every: int | None,
    max_points: int | None,
    max_chunk_mib: int | None,
) -> None:
    """Audit LOG and write a Rerun recording of it for review in the Rerun viewer.

    The recording holds the robot (URDF meshes) and its checked segments, the labelled human
    cloud, the binding link-point -> human-point pair per cycle, the time series of delta,
    utilisation, margin and minimum distance, and every violation interval as a warning.
    Clouds within 1 s of a violation are always kept whole. The recording records the first
    violation's peak: --spawn (and `ssmcheck open REC.rrd`) opens the viewer there, paused;
    plain `rerun REC.rrd` shows the first violation selected (peak to 1 s after it), looped.
    A progress bar (cycles done of the cloud messages in the MCAP summary) shows on a
    terminal unless --quiet. Exits with the audit's status
    (0 ok, 1 violation, 2 unreadable input, 3 unverifiable cycles).

    \b
    Examples:
      ssmcheck view run.mcap --config cell.toml -o run.rrd
      ssmcheck view run.mcap --config cell.toml -o run.rrd --spawn
      ssmcheck view bag_dir/ --config cell.toml -o long.rrd --cloud-every 5 --max-points 2000
      ssmcheck open run.rrd   # open it later, at the first violation
    """
    from ..audit import audit_recording
    from ..config import load_config
    from ..rerun_rec import RerunSink
    from ..robot import RobotModel
    from .outputs import Wanted, plan_outputs

    apply_max_chunk(max_chunk_mib)
    cfg = load_config(config_path)
    plan_outputs([Wanted("-o/--output", output)], [log, config_path, cfg.robot.urdf])  # before any work
    model = RobotModel.from_config(cfg)
    sink = RerunSink(
        output, cfg, model, cloud_every=cloud_every, max_points=max_points, recording_name=log.name
    )
    show = not quiet and sys.stderr.isatty()
    total = expected_cycles(log, cfg.topics.human_cloud) if show else None
    try:
        with progress_context(show, log.name, total) as progress:
            result = audit_recording([log], cfg, model, sinks=[sink], progress=progress)
    except BaseException:
        sink.abort()
        raise
    sink.close(result)  # idempotent: the audit may already have closed it
    counts = result.counts()
    if result.error:
        click.echo(f"ssmcheck: error: {result.error}", err=True)
    if quiet:
        sys.exit(result.exit_status)
    click.echo(
        f"wrote {output} ({_human_size(sink.size_bytes or 0)}): {counts['cycles']} cycles, "
        f"{sink.n_clouds} clouds, {counts['violations']} violating cycles in "
        f"{len(result.violations)} intervals, {counts['unverifiable']} unverifiable; "
        f"exit status {result.exit_status}"
    )
    for note in sink.notes:
        click.echo(f"note: {note}", err=True)
    if spawn:
        _spawn(output)
    sys.exit(ExitStatus(result.exit_status))
