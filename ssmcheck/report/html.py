"""The HTML compliance report (`--report DIR`, `ssmcheck report`).

One self-contained `index.html` per recording: inline CSS, figures as base64 PNG, no script,
nothing fetched. Every string is escaped by Jinja2's autoescape (nothing from the log is marked
safe). Beside it: `figures/*.png` and `cycles.csv`. With several recordings, one sub-folder
each and a top-level `index.html` with the combined summary linking them.
"""

from __future__ import annotations

import base64
import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import jinja2
import markupsafe
import numpy as np
import pandas as pd

from ..audit.result import RecordingResult
from ..errors import UsageError
from . import plots, stats
from .budget_bar import budget_bar
from .coverage import coverage
from .docctl import DocumentInfo, coverage_context, title_block
from .evidence import write_cards
from .rule_terms import rule_params, rule_record
from .tables import write_cycles
from .timefmt import seconds, utc
from .verdict import EXIT_MEANING, VERDICT_TEXT

TEMPLATES = Path(__file__).parent / "templates"
VERDICT_CLASS = {0: "compliant", 1: "violations", 2: "damaged", 3: "unverifiable"}
FIGURES = {
    "timeline": "Utilisation and minimum distance over time",
    "speed_distance": "Approach speed against distance at the binding pair (cf. Lucci et al., Fig. 1)",
    "breakdown": "Peak utilisation per body region and per segment",
    "comparison": "SSM only / PFL only / combined: r and end-effector approach speed",
}


# --------------------------------------------------------------------------- formatting


def fmt(value: Any, digits: int = 4) -> str:
    """A number for display: None/NaN -> "—", inf -> "∞", otherwise `digits` significant."""
    if value is None:
        return "—"
    if isinstance(value, str):
        return {"inf": "∞", "-inf": "−∞"}.get(value, value)
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    f = float(value)
    if math.isnan(f):
        return "—"
    if math.isinf(f):
        return "∞" if f > 0 else "−∞"
    return f"{f:.{digits}g}"


def fmt_p(value: Any) -> str:
    """A p-value: '< 1e-12' below that, 3 significant digits otherwise."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "—"
    return "< 1e-12" if value < 1e-12 else f"{value:.3g}"


def _environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES)),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["fmt"] = fmt
    env.filters["fmt_p"] = fmt_p
    env.filters["utc"] = utc
    env.filters["secs"] = seconds
    env.globals["css"] = markupsafe.Markup((TEMPLATES / "_style.css").read_text(encoding="utf-8"))
    return env


def slug(name: str) -> str:
    """A safe folder name from a recording name (letters, digits, . _ - only)."""
    s = re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._-")[:60]
    return s or "recording"


def _data_uri(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def _rows(table: pd.DataFrame) -> list[dict[str, Any]]:
    records = table.to_dict("records")
    return [{"name": str(k), **rec} for k, rec in zip(table.index, records)]


# --------------------------------------------------------------------------- context


def cell_parameters(result: RecordingResult) -> dict[str, Any]:
    """Safety parameters, robot, topics and the body-region limits in force."""
    cfg = result.config
    c, mh = cfg.region_constants()
    used = set(cfg.labels.values())
    strict = cfg.strictest_region() if "strictest" in used else None
    regions = []
    for i, (name, r) in enumerate(cfg.regions.items()):
        labels = sorted(
            k for k, v in cfg.labels.items() if v == name or (v == "strictest" and name == strict)
        )
        regions.append(
            {
                "name": name,
                "max_force": r.max_force,
                "spring_constant": r.spring_constant,
                "effective_mass": r.effective_mass,
                "C": float(c[i]),
                "mh_inv": float(mh[i]),
                "labels": ", ".join(str(k) for k in labels),
                "transient_allowed": r.transient_allowed,
            }
        )
    resolved = cfg.resolved()
    return {
        "safety": resolved["safety"],
        "robot": resolved["robot"],
        "topics": resolved["topics"],
        "regions": regions,
        "ignore_labels": resolved["ignore_labels"],
    }


def comparison_context(df: pd.DataFrame) -> tuple[dict[str, Any], dict[str, dict[str, np.ndarray]]]:
    """Tables of the SSM / PFL / combined comparison, and the samples for its figure."""
    comp = stats.comparison(df)
    df = stats.cloud_rows(df)  # per cloud, as in the paper (see stats.cloud_rows)
    checked = df[df["status"].isin(["ok", "violation"])] if "status" in df else df
    sampled = stats.sample_every(checked, comp["period_s"])
    samples = {m: stats.criterion_samples(sampled, m) for m in ("r", "tool_speed")}
    deltas = stats.delta_samples(checked)
    delta_rows = _rows(comp["deltas"])
    for row in delta_rows:
        vals = deltas[row["name"]]
        row["min"] = float(vals.min()) if vals.size else None
        row["below_one"] = int((vals < 1 - 1e-12).sum())
    ctx = {
        "deltas": delta_rows,
        "r": _rows(comp["r"]),
        "tool_speed": _rows(comp["tool_speed"]),
        "tests": comp["tests"],
        "n_sampled": comp["n_sampled"],
        "period_ms": comp["period_s"] * 1000,
    }
    return ctx, samples


def _breakdown(df: pd.DataFrame, by: str) -> list[dict[str, Any]]:
    return _rows(plots.breakdown_table(df, by))


def render_figures(result: RecordingResult, samples: dict[str, dict[str, np.ndarray]]) -> dict[str, bytes]:
    """PNG bytes of every figure of one recording."""
    df = result.cycles
    ts = result.config.safety.stopping_time
    return {
        "timeline": plots.timeline(df, result.violations, result.unverifiable),
        "speed_distance": plots.speed_distance(
            df, ts, result.config.safety.contact, rule_params(result.config)
        ),
        "breakdown": plots.breakdown(df),
        "comparison": plots.comparison(samples),
    }


def recording_context(
    result: RecordingResult,
    rec: dict[str, Any],
    verdict: dict[str, Any],
    figures: dict[str, bytes],
    comp: dict[str, Any],
    doc: DocumentInfo | None = None,
    cards: list[dict[str, Any]] | None = None,
) -> dict[str, Any]:
    """Everything the recording template shows (comp: from comparison_context, {} if no cycle)."""
    status = int(rec["exit_status"])
    _, pfl_origin = plots.pfl_term(result.cycles, result.config.safety.stopping_time)
    doc = (doc or DocumentInfo()).stamped()
    rule = rec.get("rule") or rule_record(result.config)
    return {
        "title": title_block(doc, verdict, rec),
        "rule": rule,
        "budget": budget_bar(rec.get("worst_cycle"), rule["parameters"]),
        # capsule radii [m] > 0 of the configured segments (derived segments are lines)
        "capsules": [r for r in (result.config.robot.segment_radii or ()) if r > 0],
        "n_segments": len(result.config.robot.segments or ()),
        "coverage": coverage_context(coverage(result), rec),
        "cards": cards or [],
        "transient": result.config.safety.contact == "transient",
        "rec": rec,
        "verdict": verdict,
        "status": status,
        "verdict_text": VERDICT_TEXT[status],
        "verdict_class": VERDICT_CLASS[status],
        "exit_meaning": EXIT_MEANING[status],
        "cell": cell_parameters(result),
        "figures": [
            {"key": k, "title": FIGURES[k], "src": _data_uri(v), "file": f"figures/{k}.png"}
            for k, v in figures.items()
        ],
        "pfl_origin": pfl_origin,
        "regions": _breakdown(result.cycles, "body_region"),
        "segments": _breakdown(result.cycles, "segment"),
        "comparison": comp,
        "has_cycles": bool(len(result.cycles)),
    }


# --------------------------------------------------------------------------- writing


def _write_recording(
    folder: Path,
    result: RecordingResult,
    rec: dict[str, Any],
    verdict: dict[str, Any],
    env: jinja2.Environment,
    doc: DocumentInfo,
    mcaps: Sequence[str],
) -> None:
    (folder / "figures").mkdir(parents=True, exist_ok=True)
    if len(result.cycles):
        comp, samples = comparison_context(result.cycles)
    else:
        comp, samples = {}, {m: {n: np.array([]) for n in stats.CRITERIA} for m in ("r", "tool_speed")}
    figures = render_figures(result, samples)
    for key, png in figures.items():
        (folder / "figures" / f"{key}.png").write_bytes(png)
    write_cycles(folder / "cycles.csv", [result])
    cards = write_cards(folder, result, mcaps)
    html = env.get_template("recording.html.j2").render(
        **recording_context(result, rec, verdict, figures, comp, doc, cards)
    )
    (folder / "index.html").write_text(html, encoding="utf-8")


def _write_index(
    out: Path,
    results: list[RecordingResult],
    verdict: dict[str, Any],
    folders: list[str],
    env: jinja2.Environment,
    doc: DocumentInfo,
) -> None:
    status = int(verdict["exit_status"])
    entries = [
        {
            "rec": rec,
            "href": f"{folder}/index.html",
            "folder": folder,
            "verdict_class": VERDICT_CLASS[int(rec["exit_status"])],
        }
        for rec, folder in zip(verdict["recordings"], folders)
    ]
    html = env.get_template("index.html.j2").render(
        verdict=verdict,
        status=status,
        verdict_text=VERDICT_TEXT[status],
        verdict_class=VERDICT_CLASS[status],
        exit_meaning=EXIT_MEANING[status],
        entries=entries,
        title=title_block(doc, verdict, verdict["recordings"][0]) if verdict["recordings"] else None,
        n_unverifiable_intervals=sum(len(r["unverifiable"]) for r in verdict["recordings"]),
    )
    (out / "index.html").write_text(html, encoding="utf-8")
    write_cycles(out / "cycles.csv", results)


def recording_folders(out_dir: str | Path, results: list[RecordingResult]) -> list[Path]:
    """Where each recording's page goes: out_dir itself for one, 01_<name>/ ... for several."""
    out = Path(out_dir)
    if len(results) == 1:
        return [out]
    return [out / f"{i + 1:02d}_{slug(r.name)}" for i, r in enumerate(results)]


def write_report(
    out_dir: str | Path,
    results: list[RecordingResult],
    verdict: dict[str, Any],
    doc: DocumentInfo | None = None,
    evidence_logs: Sequence[Sequence[str]] | None = None,
) -> Path:
    """Write the report into `out_dir` (created); returns the path of the top `index.html`.

    doc: the document control (assessor, site, reference; generated now when not given).
    evidence_logs: per recording, per violation interval, the evidence MCAP's path relative to
    the recording's folder ("" when none was written).
    """
    out = Path(out_dir)
    if len(verdict.get("recordings", [])) != len(results):
        raise ValueError("the verdict does not describe the given results")
    doc = (doc or DocumentInfo()).stamped()
    mcaps = list(evidence_logs) if evidence_logs is not None else [[] for _ in results]
    try:
        out.mkdir(parents=True, exist_ok=True)
        env = _environment()
        folders = recording_folders(out, results)
        for result, rec, folder, logs in zip(results, verdict["recordings"], folders, mcaps):
            _write_recording(folder, result, rec, verdict, env, doc, logs)
        if len(results) > 1:
            _write_index(out, results, verdict, [f.name for f in folders], env, doc)
        return out / "index.html"
    except OSError as exc:
        raise UsageError(f"cannot write the report: {exc.strerror or exc}", file=str(out)) from None
