"""Rerun recordings of an audit (CONTRACT §1 `view`, §5 `--rrd`): see sink.RerunSink."""

from .sink import RerunSink

__all__ = ["RerunSink"]
