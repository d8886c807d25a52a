"""index.html of a qualification: one self-contained, inert page (no script, no network), every
string escaped. States each requirement, its tests and result, and the environment."""

from __future__ import annotations

from html import escape
from typing import Any

from .kit import NOT_APPLICABLE

_STYLE = """
body{font-family:system-ui,sans-serif;margin:2em;max-width:75em;color:#222}
table{border-collapse:collapse;width:100%;margin:1em 0}th,td{border:1px solid #ccc;padding:.3em .5em;
vertical-align:top;text-align:left;font-size:.9em}th{background:#f3f3f3}
.passed{color:#176f2c;font-weight:bold}.failed,.not-validated{color:#b00020;font-weight:bold}
.na,.not-run{color:#666}.banner{font-size:1.4em;padding:.5em;border:2px solid}
.ok{border-color:#176f2c}.bad{border-color:#b00020}code{font-size:.85em}
"""

_CLASS = {
    "passed": "passed",
    "failed": "failed",
    "not validated": "not-validated",
    "not run": "not-run",
    NOT_APPLICABLE: "na",
}


def _rows(pairs: list[tuple[str, str]]) -> str:
    return "".join(f"<tr><th>{escape(k)}</th><td>{escape(v)}</td></tr>" for k, v in pairs)


def _environment(env: dict[str, Any]) -> str:
    tool, py, cpu, os_ = env["tool"], env["python"], env["cpu"], env["os"]
    pairs = [
        ("ssmcheck", f"{tool['version']} at {tool['package_path']}"),
        ("tool SHA-256", f"{tool['sha256']} (over {tool['hashed_files']} .py files)"),
        ("engine kernel requested", tool["kernel_requested"]),
        ("OS", os_["platform"]),
        ("CPU", f"{cpu['model']} ({cpu['machine']}, {cpu['count']} logical)"),
        ("Python", f"{py['implementation']} {py['version']} ({py['executable']})"),
    ]
    pairs += [(f"dependency {k}", v) for k, v in sorted(env["dependencies"].items())]
    return f"<table>{_rows(pairs)}</table>"


def _requirement_rows(doc: dict[str, Any]) -> str:
    out = []
    for r in doc["requirements"]:
        cls = _CLASS[r["result"]]
        tests = "<br>".join(escape(t) for t in r["tests"]) or "&mdash;"
        fails = "".join(f"<br><code>{escape(f[:600])}</code>" for f in r["failures"][:5])
        fails += f"<br><small>{escape(r['why'])}</small>" if r.get("why") else ""
        out.append(
            f"<tr><td>{escape(r['id'])}</td><td>{escape(r['text'])}<br><small>{escape(r['source'])}</small></td>"
            f'<td>{tests}</td><td class="{cls}">{escape(r["result"])}{fails}</td></tr>'
        )
    return "".join(out)


def render(doc: dict[str, Any]) -> str:
    """The whole page."""
    s = doc["summary"]
    ok = doc["exit_status"] == 0
    verdict = "QUALIFIED" if ok and doc["complete"] else "PASSED (partial run)" if ok else "NOT QUALIFIED"
    cases = "".join(
        f"<tr><td>{escape(c['name'])}</td><td>{escape(', '.join(c['requirements']))}</td><td>{escape(c['summary'])}</td>"
        f'<td class="{_CLASS[c["result"]]}">{escape(c["result"])}</td><td>{c["seconds"]:.1f} s</td></tr>'
        for c in doc["cases"]
    )
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>ssmcheck qualification</title><style>{_STYLE}</style></head>
<body>
<h1>ssmcheck qualification report</h1>
<p class="banner {"ok" if ok else "bad"}">{escape(verdict)} &mdash; exit status {doc["exit_status"]}:
{s["passed"]} requirements passed, {s["failed"]} failed, {s["not validated"]} not validated,
{s["not run"]} not run, {s["not applicable in this version"]} not applicable in this version.</p>
<p>Each requirement below was shown on this installation by the validation cases named in its
<em>tests</em> column (cases shipped in <code>ssmcheck/qualify/</code>, whose expected outcomes come
from hand formulas and generated inputs, not from the engine). Requirements with status
<em>planned</em> are stated by the contract but not implemented in this version: they are listed
as <em>not applicable in this version</em> &mdash; neither passed nor failed &mdash; and the tool must
not be relied on for them. The development test suite traces every requirement to its pytest tests
as well (<code>@pytest.mark.req</code>, docs/requirements.md).</p>
<h2>Environment</h2>{_environment(doc["environment"])}
<h2>Requirements</h2>
<table><tr><th>id</th><th>requirement (source)</th><th>tests</th><th>result</th></tr>{_requirement_rows(doc)}</table>
<h2>Validation cases</h2>
<table><tr><th>case</th><th>requirements</th><th>what it shows</th><th>result</th><th>time</th></tr>{cases}</table>
</body></html>
"""
