"""Fixtures of the qualification-kit tests: the in-process runner of `ssmcheck`."""

from __future__ import annotations

import pytest

from ssmcheck.cli.qualify import in_process_runner


@pytest.fixture
def runner():
    return in_process_runner
