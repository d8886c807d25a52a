"""Outputs of an audit: the JSON verdict, the per-cycle table and the HTML compliance report.

Consumes `ssmcheck.audit.result.RecordingResult`; never reads logs or builds models itself
(the evidence MCAPs are cut by `ssmcheck.logs.evidence`, called from the CLI).

- `verdict.build_verdict(results) -> dict`, `verdict.write_verdict(path, verdict)`,
  `verdict.load_schema()`, `verdict.validate_verdict(verdict)`
- `tables.write_cycles(path, results)` (CSV or Parquet by suffix)
- `html.write_report(out_dir, results, verdict)`
- `stats`: sampling, the paper's Table I statistics, one-sided Mann-Whitney U tests
- `compare`: Table I over three audited runs (SSM, PFL, Mixed) and its text

- `coverage.coverage(result)`: audited / verified / unverifiable seconds, the timeline strip
- `docctl`: document control (DocumentInfo: assessor, site, reference; the title block)
- `peaks.PeakSink`: a CycleSink keeping the scene at each violation's peak
- `cards`, `evidence`, `snapshot`: the evidence cards and their scene PNGs
- `pdf.render_pdf(index_html, out_pdf, chromium=None)`: the PDF via headless Chromium
- `timefmt`: UTC (ISO 8601) and duration formatting
- `rule_terms`: the verdict's `rule` (from criterion.rules) and the budget terms at a binding pair
- `budget_bar`: the worst cycle's distance budget as an inline stacked bar

May import: ssmcheck.audit.result (the result types only), ssmcheck.criterion, ssmcheck.config,
ssmcheck.logs.types, ssmcheck.errors, ssmcheck.status.
"""

from __future__ import annotations

__all__ = ["verdict", "tables", "html", "stats", "plots"]
