"""The HTML report: self-contained, escaped, complete, deterministic."""

from __future__ import annotations

import base64
from html.parser import HTMLParser

import pytest

from ssmcheck.report import verdict as V
from ssmcheck.report.docctl import DocumentInfo
from ssmcheck.report.html import write_report

from .conftest import HOSTILE_REASON, HOSTILE_REGION, HOSTILE_SEGMENT, HOSTILE_TOPIC, IMG, SCRIPT

ALLOWED_TAGS = {
    "html",
    "head",
    "meta",
    "title",
    "style",
    "body",
    "h1",
    "h2",
    "h3",
    "section",
    "div",
    "span",
    "b",
    "i",
    "p",
    "table",
    "tr",
    "th",
    "td",
    "ul",
    "li",
    "nav",
    "a",
    "figure",
    "img",
    "figcaption",
    "sub",
    "sup",
    "br",
    "header",
    "pre",
}


class _Audit(HTMLParser):
    """Collects tags, URL-bearing attributes and visible text."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.tags: set[str] = set()
        self.urls: list[tuple[str, str, str]] = []
        self.event_attrs: list[str] = []
        self.text: list[str] = []
        self._skip = 0

    def handle_starttag(self, tag, attrs):
        self.tags.add(tag)
        if tag in ("style", "title"):
            self._skip += 1
        for name, value in attrs:
            if name in ("src", "href", "srcset", "action", "poster", "data"):
                self.urls.append((tag, name, value or ""))
            if name.startswith("on"):
                self.event_attrs.append(name)

    def handle_endtag(self, tag):
        if tag in ("style", "title"):
            self._skip -= 1

    def handle_data(self, data):
        if not self._skip:
            self.text.append(data)


def _audit(html: str) -> _Audit:
    a = _Audit()
    a.feed(html)
    return a


def _report(result_factory, tmp_path, results=None, name="rep"):
    results = results or [result_factory(violate=[(40, 46)], unverifiable=[(100, 115)], inf_at=250)]
    verdict = V.build_verdict(results, command=["ssmcheck", "verify", "run.mcap"])
    doc = DocumentInfo(
        assessor=f"A. Assessor {SCRIPT}",
        site=f"cell 4 {IMG}",
        reference="RA-2026/17",
        generated_at="2026-12-17T12:00:00Z",
    )
    index = write_report(tmp_path / name, results, verdict, doc=doc)
    return index, verdict


def test_single_recording_layout(result_factory, tmp_path):
    index, _ = _report(result_factory, tmp_path)
    out = index.parent
    assert index == tmp_path / "rep" / "index.html"
    figs = sorted(p.name for p in (out / "figures").iterdir())
    assert figs == ["breakdown.png", "comparison.png", "speed_distance.png", "timeline.png"]
    for f in figs:
        data = (out / "figures" / f).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
        assert base64.b64encode(data).decode() in index.read_text()  # inline copy of the file
    assert (out / "cycles.csv").read_text().startswith("log,t,stamp_ns,status")


@pytest.mark.req("SSM-REQ-130")
def test_no_external_url_no_script(result_factory, tmp_path):
    index, _ = _report(result_factory, tmp_path)
    html = index.read_text(encoding="utf-8")
    assert "http://" not in html and "https://" not in html
    a = _audit(html)
    assert "script" not in a.tags and "link" not in a.tags and "iframe" not in a.tags
    assert a.tags <= ALLOWED_TAGS, a.tags - ALLOWED_TAGS
    assert not a.event_attrs
    for tag, attr, url in a.urls:
        if tag == "img":
            assert url.startswith("data:image/png;base64,"), url[:40]
        else:
            assert url.startswith("#"), url
    assert "@import" not in html and "url(" not in html


@pytest.mark.req("SSM-REQ-130")
def test_log_strings_are_escaped(result_factory, tmp_path):
    index, _ = _report(result_factory, tmp_path)
    html = index.read_text(encoding="utf-8")
    assert SCRIPT not in html and "<img src=x" not in html and "alert(1)</" not in html
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in html
    assert "&#34;&gt;&lt;img src=x onerror=alert(2)&gt;" in html
    text = "".join(_audit(html).text)
    for hostile in (HOSTILE_SEGMENT, HOSTILE_REGION, HOSTILE_REASON, HOSTILE_TOPIC, IMG):
        assert hostile in text, hostile  # shown literally, as text


@pytest.mark.req("SSM-REQ-131")
def test_contents(result_factory, tmp_path):
    index, verdict = _report(result_factory, tmp_path)
    html = index.read_text(encoding="utf-8")
    text = " ".join("".join(_audit(html).text).split())
    rec = verdict["recordings"][0]
    assert text.index("VIOLATIONS FOUND") < text.index("Cell parameters")
    assert "exit status 1" in text
    for needle in (
        rec["files"][0]["sha256"],
        rec["config_sha256"],
        rec["model"]["sha256"],
        "stopping time",
        "0.25 s",
        "Violations",
        "Not verifiable",
        "SSM only",
        "PFL only",
        "Mann-Whitney",
        "Table I",
        "Pressure limits",
        "Human motion during the stopping time",
        "Link thickness",
        "ISO/TS 15066",
        "Lucci",
        "numpy",
        "pinocchio",
        "URDF inertia without armature",
    ):
        assert needle in text, needle
    assert text.count("panda_link2->panda_link3") >= 2


@pytest.mark.parametrize(
    "kw,word",
    [
        ({"hostile": False}, "COMPLIANT"),
        ({"violate": [(3, 5)]}, "VIOLATIONS FOUND"),
        ({"unverifiable": [(3, 5)]}, "NOT VERIFIABLE"),
        ({"damage": True}, "INPUT ERROR"),
    ],
)
def test_verdict_word_for_each_status(result_factory, tmp_path, kw, word):
    index, verdict = _report(result_factory, tmp_path, [result_factory(**kw)])
    html = index.read_text(encoding="utf-8")
    assert f'<div class="word">{word}</div>' in html
    assert verdict["verdict"] == word
    if kw.get("damage"):
        assert "The input is damaged" in html and "truncated after record 4711" in html


def test_several_recordings(result_factory, tmp_path):
    results = [
        result_factory("a/../evil.mcap", violate=[(3, 5)]),
        result_factory("b.mcap", hostile=False, seed=5),
    ]
    index, verdict = _report(result_factory, tmp_path, results)
    top = index.read_text(encoding="utf-8")
    subs = sorted(p for p in index.parent.iterdir() if p.is_dir())
    assert [p.name for p in subs] == ["01_a_.._evil.mcap", "02_b.mcap"]
    for sub in subs:
        assert (sub / "index.html").is_file() and (sub / "cycles.csv").is_file()
        assert (sub / "figures" / "timeline.png").is_file()
        assert f'href="{sub.name}/index.html"' in top
    assert '<div class="word">VIOLATIONS FOUND</div>' in top
    assert "COMPLIANT" in top and "http" not in top
    assert (index.parent / "cycles.csv").read_text().count("\n") == 601
    sub_html = (subs[1] / "index.html").read_text()
    assert '<div class="word">COMPLIANT</div>' in sub_html


def test_report_is_deterministic(result_factory, tmp_path):
    a, _ = _report(result_factory, tmp_path, [result_factory(violate=[(3, 5)], seed=7)], "a")
    b, _ = _report(result_factory, tmp_path, [result_factory(violate=[(3, 5)], seed=7)], "b")
    assert a.read_bytes() == b.read_bytes()
    for f in ("timeline", "speed_distance", "breakdown", "comparison"):
        assert (a.parent / "figures" / f"{f}.png").read_bytes() == (
            b.parent / "figures" / f"{f}.png"
        ).read_bytes()


def test_recording_without_cycles(result_factory, tmp_path):
    index, verdict = _report(result_factory, tmp_path, [result_factory(n=0, hostile=False)])
    assert verdict["exit_status"] == 3
    html = index.read_text(encoding="utf-8")
    assert "NOT VERIFIABLE" in html and "no cycle could be checked" in html


def test_mismatched_verdict_is_rejected(result_factory, tmp_path):
    r = result_factory(hostile=False)
    with pytest.raises(ValueError):
        write_report(tmp_path / "x", [r, r], V.build_verdict([r]))


def test_banner_counts_unverifiable_intervals_between_cycles(result_factory, tmp_path):
    """A log that exits 3 only because of a gap (no unverifiable cycle) must not read "0 not
    verifiable" alone: the banner names the interval and its duration."""
    from ssmcheck.audit.result import UnverifiableInterval

    res = result_factory(hostile=False)
    t0 = int(res.cycles["stamp_ns"].iloc[100])
    gap = UnverifiableInterval(100 / 30, 100 / 30 + 1.5, t0, t0 + 1_500_000_000, 0, "camera dropout")
    res.unverifiable = [gap]
    res.exit_status = 3
    index, verdict = _report(result_factory, tmp_path, [res])
    assert verdict["exit_status"] == 3 and res.counts()["unverifiable"] == 0
    html = index.read_text(encoding="utf-8")
    banner = html.split('<section id="verdict"')[1].split("</section>")[0]
    assert "NOT VERIFIABLE" in banner
    assert "0 not verifiable; 1 not-verifiable interval (1.500 s of the audited span)" in banner


@pytest.mark.parametrize("contact", ["quasi-static", "transient"])
def test_formula_is_the_one_computed_for_the_contact_model(result_factory, tmp_path, contact):
    import dataclasses

    res = result_factory(hostile=False)
    res.config = dataclasses.replace(
        res.config, safety=dataclasses.replace(res.config.safety, contact=contact)
    )
    index, _ = _report(result_factory, tmp_path, [res])
    html = index.read_text(encoding="utf-8")
    with_mh = "C √(m<sub>R</sub><sup>−1</sup>(n) + m<sub>H</sub><sup>−1</sup>)"
    without = "C √(m<sub>R</sub><sup>−1</sup>(n)),"
    if contact == "transient":
        assert with_mh in html and without not in html
    else:
        assert without in html and with_mh not in html
        assert "m<sub>H</sub><sup>−1</sup> does not enter" in html
