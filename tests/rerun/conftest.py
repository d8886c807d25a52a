"""Fixtures: strict rerun, the cell and the real Panda model (pinocchio, example-robot-data)."""

from __future__ import annotations

from pathlib import Path

import pytest
import rerun as rr
from rr_fakelog import CELL

from ssmcheck.config import parse_config
from ssmcheck.robot import RobotModel


@pytest.fixture(autouse=True)
def strict_rerun():
    rr.set_strict_mode(True)
    yield
    rr.set_strict_mode(False)


@pytest.fixture(scope="session")
def cfg():
    return parse_config(CELL, None)


@pytest.fixture(scope="session")
def model(cfg):
    return RobotModel.from_config(cfg)


@pytest.fixture
def out(tmp_path: Path) -> Path:
    return tmp_path / "rec.rrd"
