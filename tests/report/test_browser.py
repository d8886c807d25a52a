"""The report renders in headless Chromium and the verdict is visible (CI installs chromium)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from ssmcheck.report import verdict as V
from ssmcheck.report.html import write_report

CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None)
pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(
        CHROMIUM is None, reason="chromium is not installed (apt-get install chromium); .ci/run installs it"
    ),
]
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
]
#: Banner colours of the stylesheet (RGB).
BANNER = {"VIOLATIONS FOUND": (0xB7, 0x1C, 0x1C), "COMPLIANT": (0x1B, 0x5E, 0x20)}


def _chromium(tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    profile = tmp_path / "profile"
    profile.mkdir(exist_ok=True)
    return subprocess.run(
        [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args], capture_output=True, text=True, timeout=120
    )


@pytest.mark.parametrize(
    "kw,word",
    [
        ({"violate": [(40, 46)], "unverifiable": [(90, 99)]}, "VIOLATIONS FOUND"),
        ({"hostile": False}, "COMPLIANT"),
    ],
)
def test_verdict_is_visible_in_chromium(result_factory, tmp_path, kw, word):
    results = [result_factory(**kw)]
    index = write_report(tmp_path / "rep", results, V.build_verdict(results))
    url = index.resolve().as_uri()

    dom = _chromium(tmp_path, "--dump-dom", url)
    assert dom.returncode == 0, dom.stderr[-2000:]
    assert f'<div class="word">{word}</div>' in dom.stdout
    assert "<script" not in dom.stdout  # no markup from the log came alive
    assert "onerror" not in dom.stdout.replace("onerror=alert(2)&gt;", "")

    shot = tmp_path / "shot.png"
    res = _chromium(tmp_path, "--window-size=1200,900", f"--screenshot={shot}", url)
    assert res.returncode == 0 and shot.is_file(), res.stderr[-2000:]
    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    top = img[:300]
    colour = np.array(BANNER[word])
    banner = np.abs(top - colour).sum(axis=2) < 12
    assert banner.mean() > 0.15, f"verdict banner not visible ({banner.mean():.3f} of the top area)"
    rows = np.flatnonzero(banner.mean(axis=1) > 0.3)
    cols = np.flatnonzero(banner.mean(axis=0) > 0.3)
    inside = img[rows[0] + 10 : rows[-1] - 10, cols[0] + 10 : cols[-1] - 10]
    white = (inside > 230).all(axis=2).mean()
    assert 0.03 < white < 0.6, f"no verdict text drawn on the banner ({white:.3f} white)"
