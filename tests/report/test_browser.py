"""The report renders in headless Chromium and the verdict is visible (CI installs chromium)."""

from __future__ import annotations

import os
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


# --------------------------------------------------------------------------- a real violating log

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "sample_logs" / "handover_mixed_fault_sign.mcap"
IMG_DIR = ROOT / "docs" / "img"
#: Set to 1 to (re)write the screenshots shown in docs/report.md.
UPDATE_ENV = "SSMCHECK_UPDATE_SCREENSHOTS"
PARTS = {
    "report-title-block": (r'<header id="document-control".*?</header>', 1000),
    "report-evidence-card": (r'<section class="card" id="violation-01">.*?</section>', 1500),
    "report-coverage-strip": (r'<h2 id="coverage">.*?</figure>', 600),
}
INK, RED, GREEN = (0x1F, 0x23, 0x28), (0xB7, 0x1C, 0x1C), (0x2E, 0x7D, 0x32)


@pytest.fixture(scope="module")
def sample_report(tmp_path_factory):
    from click.testing import CliRunner

    from ssmcheck.cli import main

    out = tmp_path_factory.mktemp("browser") / "rep"
    res = CliRunner().invoke(
        main,
        [
            "report",
            str(SAMPLE),
            "--config",
            str(SAMPLE.with_suffix(".toml")),
            "-o",
            str(out),
            "-q",
            "--assessor",
            "A. Assessor",
            "--site",
            "Cell 4, line 2",
            "--reference",
            "RA-2026-017",
        ],
    )
    assert res.exit_code == 1, res.output
    return out / "index.html"


def _mask(img: np.ndarray, rgb: tuple[int, int, int], tol: int = 24) -> np.ndarray:
    return np.abs(img - np.array(rgb)).sum(axis=2) < tol


def _crop(path: Path) -> np.ndarray:
    """The screenshot without its empty white bottom."""
    img = np.asarray(Image.open(path).convert("RGB")).astype(int)
    used = np.flatnonzero((img < 245).any(axis=(1, 2)))
    return img[: used[-1] + 12] if used.size else img


def _shoot_part(tmp_path: Path, html: str, name: str) -> np.ndarray:
    import re

    pattern, height = PARTS[name]
    css = re.search(r"<style>(.*?)</style>", html, re.S).group(1)
    part = re.search(pattern, html, re.S)
    assert part, f"{name} not found in the report"
    page = tmp_path / f"{name}.html"
    page.write_text(
        f'<!DOCTYPE html><html><head><meta charset="utf-8"><style>{css}</style></head>'
        f"<body>{part.group(0)}</body></html>",
        encoding="utf-8",
    )
    shot = tmp_path / f"{name}.png"
    res = _chromium(tmp_path, f"--window-size=1100,{height}", f"--screenshot={shot}", page.as_uri())
    assert res.returncode == 0 and shot.is_file(), res.stderr[-2000:]
    img = _crop(shot)
    if os.environ.get(UPDATE_ENV) == "1":
        IMG_DIR.mkdir(parents=True, exist_ok=True)
        Image.fromarray(img.astype(np.uint8)).save(IMG_DIR / f"{name}.png", optimize=True)
    return img


@pytest.mark.req("SSM-REQ-133")
def test_title_block_card_and_strip_render(sample_report, tmp_path):
    html = sample_report.read_text(encoding="utf-8")
    title = _shoot_part(tmp_path, html, "report-title-block")
    box = _mask(title, INK)
    assert (box.mean(axis=1) > 0.8).sum() >= 2, "the title block's frame is not drawn"
    card = _shoot_part(tmp_path, html, "report-evidence-card")
    border = _mask(card, RED).mean(axis=0)
    assert border.max() > 0.8, "the evidence card's red edge is not drawn down the card"
    assert card.shape[0] > 700, "the card (table, joints, scene snapshot) is too short"
    strip = _shoot_part(tmp_path, html, "report-coverage-strip")
    assert _mask(strip, GREEN).mean() > 0.03, "no verified (green) stretch on the coverage strip"
    assert _mask(strip, RED).any(), "no violation mark on the coverage strip"


def test_docs_show_the_screenshots():
    doc = (ROOT / "docs" / "report.md").read_text(encoding="utf-8")
    for name in PARTS:
        assert (IMG_DIR / f"{name}.png").is_file(), f"run the browser tests with {UPDATE_ENV}=1"
        assert f"img/{name}.png" in doc


def _page_requests(netlog: Path) -> list[str]:
    """URLs the page itself asked for (the browser's own service traffic has no origin)."""
    import json
    import re

    text = netlog.read_text(encoding="utf-8", errors="replace")
    try:
        data = json.loads(text)
    except json.JSONDecodeError:  # the log can be cut when the browser exits: scan the text
        found = re.findall(r'"initiator":"([^"]*)"[^{}]*?"url":"([^"]*)"', text)
        return [u for i, u in found if i != "not an origin"]
    types = {v: k for k, v in data["constants"]["logEventTypes"].items()}
    out = []
    for e in data["events"]:
        p = e.get("params") or {}
        if types.get(e["type"]) == "URL_REQUEST_START_JOB" and "url" in p:
            if p.get("initiator") != "not an origin" and not p["url"].startswith(("file:", "data:")):
                out.append(p["url"])
    return out


def test_report_makes_no_network_request(sample_report, tmp_path):
    control = tmp_path / "control.html"
    control.write_text('<img src="http://127.0.0.1:9/x.png">', encoding="utf-8")
    for page, expect in ((control, 1), (sample_report, 0)):
        netlog = tmp_path / f"{page.stem}.netlog.json"
        res = _chromium(
            tmp_path,
            f"--log-net-log={netlog}",
            "--net-log-capture-mode=Everything",
            "--dump-dom",
            page.resolve().as_uri(),
        )
        assert res.returncode == 0, res.stderr[-2000:]
        urls = _page_requests(netlog)
        assert len(urls) == expect, urls  # the control proves the check sees a page's request


def test_hostile_strings_stay_text_in_the_browser(result_factory, tmp_path):
    from ssmcheck.report.docctl import DocumentInfo

    from .conftest import HOSTILE_REASON, HOSTILE_SEGMENT

    results = [result_factory(violate=[(40, 46)], unverifiable=[(90, 99)])]
    doc = DocumentInfo(
        assessor="<script>document.title='pwned'</script>", site='"><b id=x>', reference="&amp;"
    )
    index = write_report(tmp_path / "rep", results, V.build_verdict(results), doc=doc)
    dom = _chromium(tmp_path, "--dump-dom", index.resolve().as_uri())
    assert dom.returncode == 0
    assert "<script" not in dom.stdout and 'id="x"' not in dom.stdout and "<b id=x>" not in dom.stdout
    assert "pwned" not in dom.stdout.split("<title>")[1].split("</title>")[0]
    for s in (HOSTILE_SEGMENT, HOSTILE_REASON):
        assert s.replace("<", "&lt;").replace(">", "&gt;") in dom.stdout or s not in dom.stdout
    assert "&amp;amp;" in dom.stdout  # an entity typed by the user is shown, not interpreted
