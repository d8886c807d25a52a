"""Rerun recordings of an audit (CONTRACT §1 `view`, §5 `--rrd`): see sink.RerunSink.

Owns: the .rrd writer (a CycleSink fed by the audit), its entities, styles and blueprint; the
opening time it stores and the Rerun viewer that opens a recording there (opening.py, viewer.py).
May import: ssmcheck.audit.result, ssmcheck.logs.types, ssmcheck.criterion, ssmcheck.config,
ssmcheck.errors, ssmcheck.status.
"""

from .sink import RerunSink

__all__ = ["RerunSink"]
