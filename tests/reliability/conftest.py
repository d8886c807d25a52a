"""The corpus, generated once per session into a temporary directory."""

from __future__ import annotations

import pytest

from .make_corpus import Inputs, make_corpus


@pytest.fixture(scope="session")
def corpus(tmp_path_factory) -> dict[str, Inputs]:
    """{case name: Inputs} of the whole reliability corpus (see make_corpus.py)."""
    return make_corpus(tmp_path_factory.mktemp("corpus"))
