"""The report's outputs beyond the HTML: evidence MCAPs per violation, the PDF, document control.

Shared by `ssmcheck verify --report DIR` and `ssmcheck report`. The evidence MCAPs are cut
from the input logs here (the report package never reads logs); the HTML cards link them.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import click

from ..errors import SsmcheckError

F = TypeVar("F", bound=Callable[..., Any])


def report_options(func: F) -> F:
    """--assessor, --site, --reference, --pdf, --chromium (document control and the PDF)."""
    options = [
        click.option("--assessor", default="", help="Assessor's name, printed in the report's title block."),
        click.option("--site", default="", help="Site / cell, printed in the title block."),
        click.option("--reference", default="", help="Document or risk-assessment reference."),
        click.option("--pdf", is_flag=True, help="Also render DIR/report.pdf with headless Chromium."),
        click.option(
            "--chromium",
            "chromium",
            type=click.Path(dir_okay=False, path_type=Path),
            default=None,
            help="The Chromium/Chrome executable for --pdf [default: found on PATH].",
        ),
    ]
    for option in reversed(options):
        func = option(func)
    return func


def evidence_topics(cfg: Any) -> list[str]:
    """Every configured topic (joint states, cloud, command, scaling)."""
    t = cfg.topics
    return [x for x in (t.joint_states, t.human_cloud, t.joint_command, t.scaling) if x]


def write_evidence_logs(folder: Path, result: Any) -> list[str]:
    """DIR/evidence/violation-NN.mcap for each violation interval; paths relative to `folder`.

    An interval whose log cannot be cut (not MCAP, unreadable) gets "" and a note on stderr.
    """
    from ..logs.evidence import write_evidence
    from ..report.evidence import EVIDENCE_DIR, evidence_name

    if not result.violations:
        return []
    paths = [Path(f.path) for f in result.info.files if str(f.path).endswith(".mcap")]
    out: list[str] = []
    (folder / EVIDENCE_DIR).mkdir(parents=True, exist_ok=True)
    for i, v in enumerate(result.violations, start=1):
        rel = f"{EVIDENCE_DIR}/{evidence_name(i)}.mcap"
        try:
            if not paths:
                raise SsmcheckError("the log has no MCAP file to cut evidence from")
            topics = evidence_topics(result.config)
            cloud = result.config.topics.human_cloud
            write_evidence(paths, folder / rel, int(v.start_ns), int(v.end_ns), topics, cloud)
        except SsmcheckError as exc:
            click.echo(
                f"ssmcheck: note: evidence log of violation {i} not written: {exc.one_line()}", err=True
            )
            rel = ""
        out.append(rel)
    return out


def write_report_outputs(
    report_dir: str,
    results: list[Any],
    verdict: dict[str, Any],
    doc: Any,
    pdf: bool = False,
    chromium: Path | None = None,
) -> Path:
    """The HTML report with its evidence folder, and the PDF when asked; returns index.html."""
    from ..report.html import recording_folders, write_report

    folders = recording_folders(report_dir, results)
    logs = [write_evidence_logs(folder, result) for folder, result in zip(folders, results)]
    index = write_report(report_dir, results, verdict, doc=doc, evidence_logs=logs)
    if pdf:
        from ..report.pdf import PdfUnavailable, render_pdf

        # several recordings: the summary page and each recording's page, one PDF each
        pages = [(index, Path(report_dir) / "report.pdf")]
        if len(results) > 1:
            pages += [(f / "index.html", f / "report.pdf") for f in folders]
        try:
            for page, out in pages:
                render_pdf(page, out, chromium)
        except PdfUnavailable as exc:
            click.echo(f"ssmcheck: {exc} (the HTML report was written: {index})", err=True)
    return index
