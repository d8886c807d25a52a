"""Fixtures for the log-reading tests: ROS 2 logs written with mcap-ros2-support."""

from __future__ import annotations

from pathlib import Path

import pytest

from .logwriter import Spec, write_log


@pytest.fixture
def make_log(tmp_path: Path):
    """make_log(name, **spec fields) -> path of a freshly written ROS 2 MCAP log."""

    def _make(name: str = "run.mcap", **kw) -> Path:
        return write_log(tmp_path / name, Spec(**kw))

    return _make
