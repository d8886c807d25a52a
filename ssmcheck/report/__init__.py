"""Outputs of an audit: the JSON verdict, the per-cycle table and the HTML compliance report.

Consumes `ssmcheck.audit.result.RecordingResult`; never reads logs or builds models itself.

- `verdict.build_verdict(results) -> dict`, `verdict.write_verdict(path, verdict)`,
  `verdict.load_schema()`, `verdict.validate_verdict(verdict)`
- `tables.write_cycles(path, results)` (CSV or Parquet by suffix)
- `html.write_report(out_dir, results, verdict)`
- `stats`: sampling, the paper's Table I statistics, one-sided Mann-Whitney U tests
- `compare`: Table I over three audited runs (SSM, PFL, Mixed) and its text

May import: ssmcheck.audit.result (the result types only), ssmcheck.criterion, ssmcheck.config,
ssmcheck.errors, ssmcheck.status.
"""

from __future__ import annotations

__all__ = ["verdict", "tables", "html", "stats", "plots"]
