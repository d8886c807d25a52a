"""OUTDIR/index.html: every recording, worst first, filterable by cell and status.

One self-contained file (inline CSS and JS, no network); every string from the inputs is
HTML-escaped; links go to each recording's report and verdict, images to the trend PNGs.
"""

from __future__ import annotations

import html
from typing import Any

from .outputs import STATUS_TEXT, worst_first

CSS = """
body{font-family:system-ui,sans-serif;margin:1.5em;color:#222}
table{border-collapse:collapse;font-size:13px}
th,td{border:1px solid #ccc;padding:3px 6px;text-align:left}
th{background:#eee}
.s0{background:#e8f5e9}.s1{background:#ffebee}.s2{background:#f3e5f5}.s3{background:#f5f5f5}
.s4{background:#ffe0b2}.num{text-align:right}
.banner{font-size:1.3em;font-weight:bold;padding:.4em;margin-bottom:.8em}
img{max-width:48%;margin:4px;border:1px solid #ddd}
"""

JS = """
function applyFilter(){
  var cell=document.getElementById('cell').value, st=document.getElementById('status').value, n=0;
  document.querySelectorAll('#fleet tbody tr').forEach(function(tr){
    var show=(cell===''||tr.dataset.cell===cell)&&(st===''||tr.dataset.status===st);
    tr.style.display=show?'':'none'; if(show){n++;}
  });
  document.getElementById('shown').textContent=n;
}
"""


def _e(value: Any) -> str:
    return html.escape("" if value is None else str(value), quote=True)


def _util(value: Any) -> str:
    if value is None:
        return ""
    return "inf" if value == "inf" else f"{float(value):.3f}"


def _link(path: str | None, text: str) -> str:
    return f'<a href="{_e(path)}">{_e(text)}</a>' if path else ""


def _row(r: dict[str, Any]) -> str:
    c = r["counts"]
    cells = [
        _e(r["id"]),
        _e(r["cell"]),
        f"{r['exit_status']} {_e(r['verdict'])}",
        f'<span class="num">{c["cycles"]}</span>',
        f'<span class="num">{c["violations"]}</span>',
        f'<span class="num">{c["unverifiable"]}</span>',
        _util(r.get("worst_utilisation")),
        _e(r.get("worst_segment") or ""),
        _link(r.get("report_path"), "report") + " " + _link(r.get("verdict_path"), "verdict"),
        _e(r.get("error") or ""),
    ]
    tds = "".join(f"<td>{x}</td>" for x in cells)
    return (
        f'<tr class="s{r["exit_status"]}" data-cell="{_e(r["cell"])}" '
        f'data-status="{r["exit_status"]}">{tds}</tr>'
    )


def _options(values: list[tuple[str, str]]) -> str:
    return "".join(f'<option value="{_e(v)}">{_e(label)}</option>' for v, label in values)


def render_index(doc: dict[str, Any]) -> str:
    """The HTML text of the fleet index (deterministic: no run timing in it)."""
    recordings = worst_first(doc["recordings"])
    status = int(doc["exit_status"])
    statuses = sorted({r["exit_status"] for r in recordings})
    head = ["recording", "cell", "status", "cycles", "violations", "unverifiable", "worst utilisation",
            "worst segment", "outputs", "error"]  # fmt: skip
    totals = doc["totals"]
    trends = "".join(
        f'<img src="{_e(path)}" alt="trend of cell {_e(cell)}">' for cell, path in doc["trends"].items()
    )
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>ssmcheck fleet: {_e(doc["verdict"])}</title>
<style>{CSS}</style><script>{JS}</script></head>
<body>
<div class="banner s{status}">Fleet: {_e(doc["verdict"])} (exit status {status})</div>
<p>{totals["recordings"]} recordings, {totals["cycles"]} cycles: {totals["violations"]} violating,
{totals["unverifiable"]} unverifiable. Most severe first (4 internal error, 2 input error,
1 violations, 3 not verifiable, 0 compliant), then by worst utilisation.</p>
<p>Cell <select id="cell" onchange="applyFilter()"><option value="">all</option>
{_options([(c, c) for c in doc["cells"]])}</select>
Status <select id="status" onchange="applyFilter()"><option value="">all</option>
{_options([(str(s), f"{s} {STATUS_TEXT[s]}") for s in statuses])}</select>
shown: <span id="shown">{len(recordings)}</span></p>
<table id="fleet"><thead><tr>{"".join(f"<th>{h}</th>" for h in head)}</tr></thead>
<tbody>
{chr(10).join(_row(r) for r in recordings)}
</tbody></table>
<h2>Trends per cell</h2>
{trends or "<p>No recording with a cycle.</p>"}
</body></html>
"""
