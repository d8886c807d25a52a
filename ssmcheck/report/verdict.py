"""The machine-readable verdict (CONTRACT §5 `--json`), valid against schemas/verdict.schema.json.

Deterministic: identical inputs give byte-identical JSON (sorted keys, no wall-clock field
unless `include_time=True`). Non-finite numbers: +inf is written as the string "inf" (CONTRACT
§4; -inf as "-inf"), NaN as null.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
from collections.abc import Iterable
from importlib import metadata, resources
from pathlib import Path
from typing import Any

import numpy as np

from ..audit.result import RecordingResult, UnverifiableInterval, ViolationInterval
from ..status import ExitStatus, most_severe
from .coverage import coverage
from .rule_terms import budget_terms, interval_peak, rule_record

#: Identifies the layout of the verdict document; bump on incompatible changes.
FORMAT = "ssmcheck-verdict/1"

#: The statuses a verdict can carry (precedence: ssmcheck.status.PRECEDENCE) and their meaning.
EXIT_MEANING: dict[int, str] = {
    ExitStatus.COMPLIANT: "every cycle verified, none exceeds the bound",
    ExitStatus.VIOLATION: "at least one cycle exceeds the bound (a violation)",
    ExitStatus.INPUT_ERROR: "an input could not be read or trusted (damaged file, bad configuration or log)",
    ExitStatus.NOT_VERIFIABLE: "no violation, but some cycles or intervals could not be verified",
}

VERDICT_TEXT: dict[int, str] = {
    ExitStatus.COMPLIANT: "COMPLIANT",
    ExitStatus.VIOLATION: "VIOLATIONS FOUND",
    ExitStatus.INPUT_ERROR: "INPUT ERROR",
    ExitStatus.NOT_VERIFIABLE: "NOT VERIFIABLE",
}

#: Distribution names whose versions the verdict records (key -> candidate distributions).
DEPENDENCIES = {
    "ssmcheck": ("ssmcheck",),
    "numpy": ("numpy",),
    "pinocchio": ("pin", "pinocchio"),
    "mcap": ("mcap",),
    "mcap-ros2-support": ("mcap-ros2-support",),
    "rerun-sdk": ("rerun-sdk",),
    "pandas": ("pandas",),
    "scipy": ("scipy",),
    "numba": ("numba",),
    "matplotlib": ("matplotlib",),
}


# --------------------------------------------------------------------------- exit status


def combine_exit_status(statuses: Iterable[int]) -> ExitStatus:
    """The most severe status (ssmcheck.status.most_severe; COMPLIANT for an empty list).

    ValueError for a status a verdict cannot carry (not in EXIT_MEANING).
    """
    present = {int(s) for s in statuses}
    unknown = present - {int(s) for s in EXIT_MEANING}
    if unknown:
        raise ValueError(f"unknown exit status {sorted(unknown)}")
    return most_severe(present)


def recording_exit_status(result: RecordingResult) -> ExitStatus:
    """Exit status of one recording: the audit's own, made stricter by what the result shows.

    Damage or an error -> 2; a violating cycle -> 1; an unverifiable cycle or interval, or no
    cycle at all -> 3 (nothing checked is never reported compliant).
    """
    counts = result.counts()
    derived = ExitStatus.COMPLIANT
    if result.info.damage or result.error:
        derived = ExitStatus.INPUT_ERROR
    elif counts["violations"] or result.violations:
        derived = ExitStatus.VIOLATION
    elif counts["unverifiable"] or result.unverifiable or counts["cycles"] == 0:
        derived = ExitStatus.NOT_VERIFIABLE
    return combine_exit_status([int(result.exit_status), derived])


# --------------------------------------------------------------------------- JSON values


def _number(value: Any) -> Any:
    """A JSON-safe number: inf -> "inf", -inf -> "-inf", NaN/None -> None, numpy -> Python."""
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    try:
        f = float(value)
    except (TypeError, ValueError):
        return None
    if math.isnan(f):
        return None
    if math.isinf(f):
        return "inf" if f > 0 else "-inf"
    return f


def jsonable(value: Any) -> Any:
    """Recursively convert to plain JSON data (numpy scalars, paths, non-finite floats)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [jsonable(v) for v in value]
    if isinstance(value, (str, Path)):
        return str(value)
    if value is None or isinstance(value, (bool, int, float, np.generic)):
        return _number(value)
    return str(value)


def _text(value: Any) -> str:
    """A string field: NaN/None -> ""."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return str(value)


def _int(value: Any) -> int | None:
    v = _number(value)
    return int(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


# --------------------------------------------------------------------------- pieces


def dependency_versions() -> dict[str, str | None]:
    """Installed versions of the tool and its dependencies (None when not installed)."""
    out: dict[str, str | None] = {}
    for key, dists in DEPENDENCIES.items():
        out[key] = None
        for dist in dists:
            try:
                out[key] = metadata.version(dist)
                break
            except metadata.PackageNotFoundError:
                continue
    return out


def _worst(result: RecordingResult) -> dict[str, Any] | None:
    row = result.worst_row()  # = worst_cycle(result.cycles), without loading the table
    if row is None:
        return None
    return {
        "cycle": _int(row.get("cycle")),
        "t": _number(row.get("t")),
        "stamp_ns": _int(row.get("stamp_ns")),
        "status": _text(row.get("status")),
        "utilisation": _number(row.get("utilisation")),
        "delta": _number(row.get("delta")),
        "margin": _number(row.get("margin")),
        "min_distance": _number(row.get("min_distance")),
        "segment": _text(row.get("segment")),
        "body_region": _text(row.get("body_region")),
        "checked_velocity": _text(row.get("checked_velocity")),
        "terms": budget_terms(row),
    }


def _violations(result: RecordingResult) -> list[dict[str, Any]]:
    """The violation intervals, each with the budget terms of its peak row (read by position)."""
    if not result.violations:
        return []
    df = result.cycle_columns(("stamp_ns", "status", "utilisation", "utilisation_measured"))
    out = []
    for v in result.violations:
        at = interval_peak(df, v.start_ns, v.end_ns)
        out.append(_violation(v, None if at is None else result.cycle_row(df.index.get_loc(at.name))))
    return out


def _violation(v: ViolationInterval, peak: Any) -> dict[str, Any]:
    return {
        "start_t": _number(v.start_t),
        "end_t": _number(v.end_t),
        "start_ns": int(v.start_ns),
        "end_ns": int(v.end_ns),
        "duration": _number(v.duration),
        "n_cycles": int(v.n_cycles),
        "peak_utilisation": _number(v.peak_utilisation),
        "peak_t": _number(v.peak_t),
        "segment": str(v.segment),
        "body_region": str(v.body_region),
        # the budget terms at the interval's peak (CONTRACT §4); None where not computed
        "peak_terms": budget_terms(peak if peak is not None else {}),
    }


def _unverifiable(u: UnverifiableInterval) -> dict[str, Any]:
    return {
        "start_t": _number(u.start_t),
        "end_t": _number(u.end_t),
        "start_ns": int(u.start_ns),
        "end_ns": int(u.end_ns),
        "duration": _number(u.end_t - u.start_t),
        "n_cycles": int(u.n_cycles),
        "reason": str(u.reason),
    }


def _column_stat(result: RecordingResult, column: str, how: str) -> Any:
    df = result.cycle_columns((column,))
    if column not in df or not len(df):
        return None
    values = df[column].to_numpy(dtype=float)
    values = values[~np.isnan(values)]
    if not values.size:
        return None
    return _number(getattr(np, how)(values))


def productivity(result: RecordingResult) -> dict[str, Any] | None:
    """Speed the online controller gave away (scaling topic only): δ_applied vs δ_nominal.

    δ_nominal is the δ recomputed for the nominal velocity (command / δ_applied); the speed
    given away per cycle is max(0, min(δ_nominal, 1) - δ_applied) as a fraction of the
    nominal speed. A productivity finding, not a violation.
    """
    df = result.cycle_columns(("delta_applied", "delta_nominal"))
    if not result.info.has_scaling or "delta_applied" not in df or "delta_nominal" not in df:
        return None
    applied = df["delta_applied"].to_numpy(dtype=float)
    nominal = np.minimum(df["delta_nominal"].to_numpy(dtype=float), 1.0)
    both = ~np.isnan(applied) & ~np.isnan(nominal)
    if not both.any():
        return {
            "cycles": 0,
            "mean_delta_applied": None,
            "mean_delta_nominal": None,
            "mean_speed_given_away": None,
            "max_speed_given_away": None,
            "cycles_giving_away": 0,
        }
    gap = np.maximum(nominal[both] - applied[both], 0.0)
    return {
        "cycles": int(both.sum()),
        "mean_delta_applied": _number(applied[both].mean()),
        "mean_delta_nominal": _number(nominal[both].mean()),
        "mean_speed_given_away": _number(gap.mean()),
        "max_speed_given_away": _number(gap.max()),
        "cycles_giving_away": int((gap > 1e-9).sum()),
    }


def cloud_assumptions(cfg: Any) -> list[str]:
    """The assumption [cloud] unlabelled makes, in plain words (none when not configured)."""
    name = getattr(cfg, "cloud_unlabelled", None)
    if not name:
        return []
    region = cfg.strictest_region() if name == "strictest" else name
    return [
        f"clouds without a label field: every point taken as body region {region!r} "
        f"([cloud] unlabelled = {name!r})"
    ]


def recording_verdict(result: RecordingResult) -> dict[str, Any]:
    """The verdict of one recording (one entry of `recordings`)."""
    status = recording_exit_status(result)
    info, cfg = result.info, result.config
    return {
        "name": str(result.name),
        "files": [{"path": str(f.path), "size": int(f.size), "sha256": str(f.sha256)} for f in info.files],
        "config": jsonable(cfg.resolved()),
        "config_sha256": cfg.sha256(),
        "config_path": str(cfg.path) if cfg.path else None,
        "model": {"sha256": str(result.model_sha256), "summary": jsonable(dict(result.model_summary or {}))},
        "storage": str(info.storage),
        "reader": str(info.reader),
        # without a command topic only the measured velocity can have been checked, even when
        # the recording failed before it was read
        "velocity_source": str(info.velocity_source) if cfg.topics.joint_command else "measured",
        "measured_velocity_checked": bool(info.has_measured_velocity),
        "scaling_topic": bool(info.has_scaling),
        "first_stamp_ns": _int(info.first_ns),
        "last_stamp_ns": _int(info.last_ns),
        "counts": {k: int(v) for k, v in result.counts().items()},
        "events": result.event_counts(),
        "worst_cycle": _worst(result),
        "max_utilisation_measured": _column_stat(result, "utilisation_measured", "max"),
        "min_delta": {c: _column_stat(result, c, "min") for c in ("delta", "delta_ssm", "delta_pfl")},
        "rule": rule_record(cfg),
        "violations": _violations(result),
        "unverifiable": [_unverifiable(u) for u in result.unverifiable],
        "productivity": productivity(result),
        "coverage": coverage(result).as_json(),
        "damage": [str(d) for d in info.damage],
        "notes": [str(n) for n in info.notes],
        "assumptions": [str(a) for a in [*result.assumptions, *cloud_assumptions(cfg)]],
        "error": str(result.error) if result.error else None,
        "verdict": VERDICT_TEXT[status],
        "exit_status": int(status),
        "exit_meaning": EXIT_MEANING[status],
    }


def _criterion(recordings: list[dict[str, Any]]) -> str:
    """What was checked, in words: the rule tags in force (each recording names its own)."""
    tags = sorted({r["rule"]["tag"] for r in recordings}) or ["lucci2020@1"]
    return "rule " + ", ".join(tags) + " (formula, clauses and parameters: recordings[].rule)"


def _totals(recordings: list[dict[str, Any]]) -> dict[str, int]:
    keys = ("cycles", "ok", "violations", "unverifiable", "no_human")
    return {k: sum(r["counts"][k] for r in recordings) for k in keys}


# --------------------------------------------------------------------------- public API


def build_verdict(
    results: list[RecordingResult], *, command: list[str] | None = None, include_time: bool = False
) -> dict[str, Any]:
    """The whole verdict document for the audited recordings (one entry each, in order).

    command: the command line to record (None: not recorded). include_time: add a
    `generated_at` UTC timestamp (off by default, so the output is reproducible).
    """
    recordings = [recording_verdict(r) for r in results]
    status = (
        combine_exit_status(r["exit_status"] for r in recordings) if recordings else ExitStatus.INPUT_ERROR
    )
    versions = dependency_versions()
    verdict: dict[str, Any] = {
        "format": FORMAT,
        "tool": {"name": "ssmcheck", "version": versions["ssmcheck"]},
        "dependencies": versions,
        "command": [str(c) for c in command] if command is not None else None,
        "criterion": _criterion(recordings),
        "recordings": recordings,
        "totals": _totals(recordings),
        "verdict": VERDICT_TEXT[status],
        "exit_status": int(status),
        "exit_meaning": EXIT_MEANING[status],
    }
    verdict["report_id"] = report_id(verdict)
    if include_time:
        now = _dt.datetime.now(_dt.UTC).replace(microsecond=0)
        verdict["generated_at"] = now.isoformat().replace("+00:00", "Z")
    return verdict


def report_id(verdict: dict[str, Any]) -> str:
    """A short document id derived from what was audited: every input's SHA-256, each
    resolved configuration's and model's hash, and the tool version ("SSM-" + 16 hex digits).
    The same inputs with the same tool give the same id; any change gives another."""
    import hashlib

    parts = [str(verdict["tool"]["version"])]
    for rec in verdict["recordings"]:
        parts += [f["sha256"] for f in rec["files"]] + [rec["config_sha256"], rec["model"]["sha256"]]
    return "SSM-" + hashlib.sha256("\n".join(parts).encode()).hexdigest()[:16].upper()


def dumps(verdict: dict[str, Any]) -> str:
    """Canonical JSON text: sorted keys, 2-space indent, no NaN, trailing newline."""
    return json.dumps(jsonable(verdict), sort_keys=True, indent=2, ensure_ascii=False, allow_nan=False) + "\n"


def write_verdict(path: str | Path, verdict: dict[str, Any]) -> None:
    """Write the verdict as canonical JSON (UTF-8) to `path`."""
    Path(path).write_text(dumps(verdict), encoding="utf-8")


def load_schema() -> dict[str, Any]:
    """The verdict JSON Schema (2020-12), from the installed package."""
    text = (
        resources.files("ssmcheck.report")
        .joinpath("templates/verdict.schema.json")
        .read_text(encoding="utf-8")
    )
    return json.loads(text)


def validate_verdict(verdict: dict[str, Any]) -> None:
    """Raise jsonschema.ValidationError when the verdict does not match the schema."""
    import jsonschema

    data = json.loads(dumps(verdict))
    jsonschema.Draft202012Validator(load_schema(), format_checker=jsonschema.FormatChecker()).validate(data)
