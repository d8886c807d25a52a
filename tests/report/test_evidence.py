"""Evidence: per-violation cards, scene snapshots and evidence MCAPs that re-verify to the same
violation; the PDF; the document control on the command line."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner
from mcap.reader import make_reader

from ssmcheck.cli import main
from ssmcheck.report.cards import cycle_width_ns

ROOT = Path(__file__).resolve().parents[2]
LOG = ROOT / "sample_logs" / "handover_mixed_fault_sign.mcap"
CELL = ROOT / "sample_logs" / "handover_mixed_fault_sign.toml"
HAS_CHROMIUM = any(shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome"))


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("evidence") / "rep"
    args = [
        "verify",
        str(LOG),
        "--config",
        str(CELL),
        "--report",
        str(out),
        "--json",
        str(out.parent / "v.json"),
        "--cycles",
        str(out.parent / "c.csv"),
        "--assessor",
        "J. Doe <script>",
        "--site",
        "cell & 4",
        "--reference",
        "RA-17",
        "-q",
    ]
    if HAS_CHROMIUM:
        args.append("--pdf")
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 1, res.output
    return out


def _verdict(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


@pytest.mark.req("SSM-REQ-134")
def test_evidence_mcap_reverifies_to_the_same_violation(report_dir, tmp_path):
    original = _verdict(report_dir.parent / "v.json")["recordings"][0]
    assert original["violations"], "the sample log must violate"
    for i, v in enumerate(original["violations"], start=1):
        mcap = report_dir / "evidence" / f"violation-{i:02d}.mcap"
        out = tmp_path / f"e{i}.json"
        res = CliRunner().invoke(main, ["verify", str(mcap), "--config", str(CELL), "--json", str(out), "-q"])
        assert res.exit_code == 1, res.output
        again = [w for w in _verdict(out)["recordings"][0]["violations"] if w["start_ns"] == v["start_ns"]]
        assert len(again) == 1, f"violation {i} not found again"
        w = again[0]
        assert (w["end_ns"], w["n_cycles"], w["segment"], w["body_region"]) == (
            v["end_ns"],
            v["n_cycles"],
            v["segment"],
            v["body_region"],
        )
        assert w["peak_utilisation"] == v["peak_utilisation"]


@pytest.mark.req("SSM-REQ-134")
def test_evidence_mcap_holds_the_window_and_tf_static(report_dir):
    v = _verdict(report_dir.parent / "v.json")["recordings"][0]["violations"][0]
    with open(LOG, "rb") as f:
        source = list(make_reader(f, validate_crcs=True).iter_messages())
    with open(report_dir / "evidence" / "violation-01.mcap", "rb") as f:
        copied = list(make_reader(f, validate_crcs=True).iter_messages())
    topics = {"/joint_states", "/human/points", "/joint_command", "/safety/scaling"}
    # the interval's header stamps on the log-time clock: the first cloud's log time - stamp
    from mcap_ros2.decoder import DecoderFactory

    with open(LOG, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        _, _, msg, cloud = next(iter(reader.iter_decoded_messages(topics=["/human/points"])))
    offset = msg.log_time - (cloud.header.stamp.sec * 1_000_000_000 + cloud.header.stamp.nanosec)
    assert 0 <= offset < 200_000_000  # the simulator's sensing latency
    lo, hi = v["start_ns"] + offset - 1_000_000_000, v["end_ns"] + offset + 1_000_000_000
    expected = [(c.topic, m.data) for _, c, m in source if c.topic in topics and lo <= m.log_time <= hi]
    got = [(c.topic, m.data) for _, c, m in copied if c.topic != "/tf_static"]
    assert sorted(got) == sorted(expected) and expected
    static_src = sorted(m.data for _, c, m in source if c.topic == "/tf_static")
    assert sorted(m.data for _, c, m in copied if c.topic == "/tf_static") == static_src


@pytest.mark.req("SSM-REQ-134")
def test_cards_state_the_peak(report_dir):
    html = (report_dir / "index.html").read_text(encoding="utf-8")
    rec = _verdict(report_dir.parent / "v.json")["recordings"][0]
    assert html.count('<section class="card"') == len(rec["violations"])
    for i in range(1, len(rec["violations"]) + 1):
        assert (report_dir / "evidence" / f"violation-{i:02d}.png").stat().st_size > 10_000
        assert f"evidence/violation-{i:02d}.mcap" in html
    assert "J. Doe &lt;script&gt;" in html and "cell &amp; 4" in html and "RA-17" in html
    assert rec["coverage"]["audited_s"] > 0
    # the first violation's start in UTC (ISO 8601, ms), formatted here independently
    import datetime as dt

    start = dt.datetime.fromtimestamp(rec["violations"][0]["start_ns"] // 1_000_000 / 1000, dt.UTC)
    assert start.strftime("%Y-%m-%dT%H:%M:%S.") + f"{start.microsecond // 1000:03d}Z" in html


def test_card_numbers_agree_with_the_cycles_table(report_dir):
    import pandas as pd

    df = pd.read_csv(report_dir.parent / "c.csv")
    rec = _verdict(report_dir.parent / "v.json")["recordings"][0]
    v = rec["violations"][0]
    rows = df[(df.stamp_ns >= v["start_ns"]) & (df.stamp_ns <= v["end_ns"])]
    peak = rows.loc[rows.utilisation.idxmax()]
    # utilisation = approach / allowed at the binding pair, an independent relation
    assert math.isclose(peak.approach_speed / peak.allowed_speed, v["peak_utilisation"], rel_tol=1e-9)
    html = (report_dir / "index.html").read_text(encoding="utf-8")
    assert f"{peak.approach_speed:.6g} m/s" in html and f"{peak.allowed_speed:.6g} m/s" in html
    width = cycle_width_ns(df)
    # every control instant is a cycle (CONTRACT §3): the 200 Hz joint states set the width
    assert width == 5_000_000


@pytest.mark.req("SSM-REQ-135")
def test_cards_give_the_command_that_opens_the_recording_at_each_peak(report_dir):
    import pandas as pd

    df = pd.read_csv(report_dir.parent / "c.csv")
    html = (report_dir / "index.html").read_text(encoding="utf-8")
    violations = _verdict(report_dir.parent / "v.json")["recordings"][0]["violations"]
    for v in violations:
        rows = df[(df.stamp_ns >= v["start_ns"]) & (df.stamp_ns <= v["end_ns"])]
        peak_ns = int(rows.loc[rows.utilisation.idxmax()].stamp_ns)
        assert f"ssmcheck open REC.rrd --at {peak_ns}</span> opens the viewer there, paused" in html
    assert (
        len(violations) > 1 and html.count('<span class="mono">ssmcheck open REC.rrd</span> opens here') == 1
    )


@pytest.mark.req("SSM-REQ-133")
@pytest.mark.skipif(not HAS_CHROMIUM, reason="chromium is not installed (apt-get install chromium)")
def test_pdf_renders_a4_with_page_numbers(report_dir):
    pdf = report_dir / "report.pdf"
    data = pdf.read_bytes()
    assert data.startswith(b"%PDF")
    if shutil.which("pdftotext") and shutil.which("pdfinfo"):
        import subprocess

        info = subprocess.run(["pdfinfo", str(pdf)], capture_output=True, text=True, check=True).stdout
        assert "A4" in info
        pages = int(next(line.split()[-1] for line in info.splitlines() if line.startswith("Pages:")))
        last = subprocess.run(
            ["pdftotext", "-f", str(pages), "-l", str(pages), str(pdf), "-"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        assert "Sign-off" in last and f"page {pages} of {pages}" in last
        # the sign-off block starts its own page: nothing of the methods before it on that page
        assert "Not verified" not in last


def test_pdf_without_browser_writes_html_and_says_how(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))  # no browser on PATH
    out = tmp_path / "rep"
    res = CliRunner().invoke(main, ["report", str(LOG), "--config", str(CELL), "-o", str(out), "--pdf", "-q"])
    assert res.exit_code == 1
    assert (out / "index.html").is_file() and not (out / "report.pdf").exists()
    lines = [ln for ln in res.output.splitlines() if "apt-get install chromium" in ln]
    assert len(lines) == 1, res.output


@pytest.mark.req("SSM-REQ-133")
def test_document_options_need_a_report():
    res = CliRunner().invoke(main, ["verify", str(LOG), "--config", str(CELL), "--pdf"])
    assert res.exit_code == 2 and "--report" in res.output


def test_several_recordings_get_their_own_evidence_folder(tmp_path):
    ok_log = ROOT / "sample_logs" / "handover_mixed.mcap"
    out = tmp_path / "rep"
    args = ["verify", str(LOG), str(ok_log), "--config", str(CELL), "--report", str(out), "-q"]
    if HAS_CHROMIUM:
        args.append("--pdf")
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 1, res.output
    bad, good = out / "01_handover_mixed_fault_sign.mcap", out / "02_handover_mixed.mcap"
    assert sorted(p.name for p in (bad / "evidence").iterdir())[:2] == [
        "violation-01.mcap",
        "violation-01.png",
    ]
    assert not (good / "evidence").exists()
    top = (out / "index.html").read_text(encoding="utf-8")
    assert "report id" in top
    if HAS_CHROMIUM:
        assert all((p / "report.pdf").is_file() for p in (out, bad, good))


def _shift_log_time(src: Path, dst: Path, shift_ns: int) -> None:
    """A copy of `src` whose log times are `shift_ns` later (payloads, header stamps unchanged),
    as a bag recorded on the wall clock while the headers carry another clock."""
    from mcap.writer import Writer

    with open(src, "rb") as f, open(dst, "wb") as out:
        reader = make_reader(f, validate_crcs=True)
        header = reader.get_header()
        writer = Writer(out)
        writer.start(profile=header.profile, library=header.library)
        schemas, channels = {}, {}
        for schema, channel, msg in reader.iter_messages():
            if schema is not None and schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(
                    channel.topic,
                    channel.message_encoding,
                    schemas.get(channel.schema_id, 0),
                    channel.metadata,
                )
            writer.add_message(
                channels[channel.id],
                log_time=msg.log_time + shift_ns,
                data=msg.data,
                publish_time=msg.publish_time + shift_ns,
                sequence=msg.sequence,
            )
        writer.finish()


def test_evidence_window_follows_the_header_clock(tmp_path):
    shifted = tmp_path / "shifted.mcap"
    _shift_log_time(LOG, shifted, 3600 * 1_000_000_000)  # log time one hour after the stamps
    out = tmp_path / "rep"
    res = CliRunner().invoke(
        main,
        [
            "verify",
            str(shifted),
            "--config",
            str(CELL),
            "--report",
            str(out),
            "--json",
            str(tmp_path / "v.json"),
            "-q",
        ],
    )
    assert res.exit_code == 1, res.output
    v = _verdict(tmp_path / "v.json")["recordings"][0]["violations"][0]
    evidence = out / "evidence" / "violation-01.mcap"
    res = CliRunner().invoke(
        main, ["verify", str(evidence), "--config", str(CELL), "--json", str(tmp_path / "e.json"), "-q"]
    )
    assert res.exit_code == 1, res.output
    again = _verdict(tmp_path / "e.json")["recordings"][0]["violations"]
    assert any(
        w["start_ns"] == v["start_ns"] and w["peak_utilisation"] == v["peak_utilisation"] for w in again
    )


def test_camera_dropout_is_not_verified_time(tmp_path):
    """The issue's case: a camera dropout exits 3; its stale stretch is the unverified time."""
    from mcap.writer import Writer

    ok_log = ROOT / "sample_logs" / "handover_mixed.mcap"
    cut = tmp_path / "dropout.mcap"
    with open(ok_log, "rb") as f, open(cut, "wb") as out:
        reader = make_reader(f, validate_crcs=True)
        writer = Writer(out)
        writer.start(profile=reader.get_header().profile, library="test")
        schemas, channels, first = {}, {}, None
        for schema, channel, msg in reader.iter_messages():
            first = msg.log_time if first is None else first
            if channel.topic == "/human/points" and 3e9 <= msg.log_time - first <= 4.5e9:
                continue  # the camera drops out for 1.5 s
            if schema is not None and schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(
                    channel.topic,
                    channel.message_encoding,
                    schemas.get(channel.schema_id, 0),
                    channel.metadata,
                )
            writer.add_message(
                channels[channel.id],
                log_time=msg.log_time,
                data=msg.data,
                publish_time=msg.publish_time,
                sequence=msg.sequence,
            )
        writer.finish()
    out = tmp_path / "rep"
    res = CliRunner().invoke(
        main,
        [
            "verify",
            str(cut),
            "--config",
            str(CELL),
            "--report",
            str(out),
            "--json",
            str(tmp_path / "v.json"),
            "-q",
        ],
    )
    assert res.exit_code == 3, res.output
    rec = _verdict(tmp_path / "v.json")["recordings"][0]
    # every control instant is a cycle: the instants more than max_cloud_period (0.5 s) after
    # the last cloud are unverifiable cycles, so about 1.5 - 0.5 s of the dropout is unverified
    assert rec["counts"]["unverifiable"] > 0 and rec["violations"] == []
    cov = rec["coverage"]
    assert 0.9 <= cov["unverifiable_s"] <= 1.1, cov
    assert cov["verified_s"] == pytest.approx(cov["audited_s"] - cov["unverifiable_s"], abs=1e-9)
    html = (out / "index.html").read_text(encoding="utf-8")
    assert "1 not-verifiable interval" in html and 'class="bar unverifiable"' in html
