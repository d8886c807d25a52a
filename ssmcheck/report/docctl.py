"""Document control of the report: who, where, which reference, when, which inputs and tool.

The title block (above the first section) of every recording's page shows the report id (from
the verdict's hashes), when it was generated (UTC), the assessor, site and reference given on
the command line, the tool and dependency versions, every input's SHA-256 and the resolved
configuration; the sign-off block (its own printed page) leaves room for signatures.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

from .coverage import Coverage
from .timefmt import now_utc, utc


@dataclass(frozen=True)
class DocumentInfo:
    """What the command line says about the document (empty: not given).

    generated_at: ISO 8601 UTC; empty means "now" when the report is written.
    """

    assessor: str = ""
    site: str = ""
    reference: str = ""
    generated_at: str = ""
    signatories: tuple[str, ...] = field(default=("Assessor", "Reviewer", "Operator of the cell"))

    def stamped(self) -> DocumentInfo:
        """A copy with generated_at set (now, UTC) when it is empty."""
        if self.generated_at:
            return self
        return DocumentInfo(self.assessor, self.site, self.reference, now_utc(), self.signatories)


def title_block(doc: DocumentInfo, verdict: dict[str, Any], rec: dict[str, Any]) -> dict[str, Any]:
    """The title block's rows (every string is escaped by the template)."""
    return {
        "report_id": verdict.get("report_id", ""),
        "generated_at": doc.generated_at,
        "assessor": doc.assessor,
        "site": doc.site,
        "reference": doc.reference,
        "tool_version": verdict["tool"]["version"],
        "dependencies": sorted((k, v) for k, v in verdict["dependencies"].items() if k != "ssmcheck"),
        "files": rec["files"],
        "config_path": rec["config_path"],
        "config_sha256": rec["config_sha256"],
        "model_sha256": rec["model"]["sha256"],
        "config_text": json.dumps(rec["config"], indent=2, sort_keys=True, ensure_ascii=False),
        "first_utc": utc(rec["first_stamp_ns"]),
        "last_utc": utc(rec["last_stamp_ns"]),
        "signatories": list(doc.signatories),
    }


def coverage_context(cov: Coverage, rec: dict[str, Any]) -> dict[str, Any]:
    """Numbers and the timeline strip (positions in % of the recording's whole length)."""
    first = cov.first_ns
    last = max([x for x in (rec.get("last_stamp_ns"), cov.last_cycle_ns) if x is not None] or [first])
    total = max(last - first, 1)

    def pos(ns: int) -> float:
        return round(100.0 * (ns - first) / total, 4)

    bars = []
    if cov.first_cloud_ns is not None and cov.first_cloud_ns > first:
        bars.append(
            {"x": 0.0, "w": pos(cov.first_cloud_ns), "kind": "before", "title": "before the first cloud"}
        )
    for s in cov.stretches:
        bars.append(
            {
                "x": pos(s.start_ns),
                "w": max(pos(s.end_ns) - pos(s.start_ns), 0.15),
                "kind": s.kind,
                "title": f"{s.kind}: {utc(s.start_ns)} to {utc(s.end_ns)}",
            }
        )
    marks = [
        {
            "x": pos(int(v["start_ns"])),
            "w": max(pos(int(v["end_ns"])) - pos(int(v["start_ns"])), 0.3),
            "title": f"violation {i + 1}: {utc(v['start_ns'])}",
        }
        for i, v in enumerate(rec["violations"])
    ]
    share = cov.verified_share
    return {
        "audited_s": cov.audited_s,
        "verified_s": cov.verified_s,
        "unverifiable_s": cov.unverifiable_s,
        "before_first_cloud_s": cov.before_first_cloud_s,
        "verified_pct": 100.0 * share,
        "by_reason": sorted(cov.by_reason.items()),
        "bars": bars,
        "marks": marks,
        "start_utc": utc(first),
        "end_utc": utc(last),
        "length_s": (last - first) / 1e9,
    }
