"""`ssmcheck open` and `view --spawn`: a recording opens in the real Rerun viewer (headless, or a
window under Xvfb) with its time cursor at the first violation's peak, paused, on `stamp`.

The peak is checked against the log writer's cloud stamps and the verdict JSON (first stamp +
peak_t), both independent of the recording; the cursor is the one the viewer itself reports
(viewer-control API). Skipped only where no Vulkan driver is installed (the viewer's renderer).
"""

from __future__ import annotations

import json
import os
import shutil
import struct
import subprocess
import time
from pathlib import Path

import numpy as np
import psutil
import pytest
import rerun as rr
from audit.calibrated import reference_utilisation, write_calibrated_log, write_cell
from click.testing import CliRunner
from rr_readback import read_rrd

from ssmcheck.cli import main
from ssmcheck.config import load_config
from ssmcheck.rerun_rec.blueprint import default_blueprint
from ssmcheck.rerun_rec.opening import Opening, open_at, read_opening
from ssmcheck.rerun_rec.viewer import Cursor, Viewer, ViewerError, free_port
from ssmcheck.robot import RobotModel

TARGETS = [0.4, 1.2, 1.3, 0.6, 0.3, 1.1, 0.5, 0.2]  # violations: clouds 1-2 (peak 2), cloud 5
FIRST_PEAK, SECOND_PEAK = 2, 5
ICD_DIRS = (Path("/usr/share/vulkan/icd.d"), Path("/etc/vulkan/icd.d"))
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

needs_vulkan = pytest.mark.skipif(
    not any(d.is_dir() and any(d.glob("*.json")) for d in ICD_DIRS),
    reason="no Vulkan driver (ICD) installed: apt-get install mesa-vulkan-drivers (lavapipe)",
)


def run(*args: str):
    res = CliRunner().invoke(main, list(args))
    return res.exit_code, res.stdout, res.stderr


@pytest.fixture(scope="module")
def recs(tmp_path_factory):
    """A violating and a compliant log, verified with --rrd and --json."""
    folder = tmp_path_factory.mktemp("open")
    cell = write_cell(folder)
    cfg = load_config(cell)
    u0 = reference_utilisation(cfg, RobotModel.from_config(cfg))
    bad, ok = folder / "bad.mcap", folder / "ok.mcap"
    stamps = write_calibrated_log(bad, TARGETS, u0)
    write_calibrated_log(ok, [0.3, 0.5, 0.4], u0)
    out = {"stamps": stamps, "folder": folder}
    for name, log, status in (("bad", bad, 1), ("ok", ok, 0)):
        rrd, verdict = folder / f"{name}.rrd", folder / f"{name}.json"
        code, _, stderr = run(
            "verify", str(log), "--config", str(cell), "--rrd", str(rrd), "--json", str(verdict)
        )
        assert code == status, stderr
        out[name], out[f"{name}_verdict"] = rrd, json.loads(verdict.read_text())
    return out


@pytest.fixture
def headless():
    viewer = Viewer.start(headless=True)
    yield viewer
    viewer.close()


def verdict_first_peak_ns(verdict: dict) -> int:
    rec = verdict["recordings"][0]
    return rec["first_stamp_ns"] + int(round(rec["violations"][0]["peak_t"] * 1e9))


@pytest.mark.req("SSM-REQ-135")
def test_the_recording_records_the_first_violation_peak(recs):
    peak = recs["stamps"][FIRST_PEAK]
    assert abs(verdict_first_peak_ns(recs["bad_verdict"]) - peak) < 1_000  # two sources agree [ns]
    assert read_opening(recs["bad"]) == Opening("stamp", peak, 2)
    assert read_opening(recs["ok"]) == Opening("stamp", None, 0)
    # the same property read by a whole-file scan (rr_readback), not the footer index
    stored = read_rrd(recs["bad"])["/__properties/ssmcheck_opening"].static
    assert stored == {"time_ns": [peak], "timeline": ["stamp"], "violations": [2]}
    stored = read_rrd(recs["ok"])["/__properties/ssmcheck_opening"].static
    assert not stored.get("time_ns") and stored["violations"] == [0]  # no time: none, or empty


@pytest.mark.req("SSM-REQ-135")
@needs_vulkan
def test_violating_recording_opens_paused_at_the_first_peak(recs, headless):
    peak = recs["stamps"][FIRST_PEAK]
    placed = open_at(headless, recs["bad"], read_opening(recs["bad"]))
    assert placed.moved and placed.cursor == Cursor("stamp", peak)
    time.sleep(1.0)  # playing, the cursor would have moved on by now
    assert headless.cursor(placed.store_id) == Cursor("stamp", peak)


@pytest.mark.req("SSM-REQ-135")
@needs_vulkan
def test_compliant_recording_opens_without_seeking(recs, headless):
    placed = open_at(headless, recs["ok"], read_opening(recs["ok"]))
    assert not placed.moved and placed.opening == Opening("stamp", None, 0)


@pytest.mark.req("SSM-REQ-135")
@needs_vulkan
def test_open_screenshot_at_the_peak_writes_a_png(recs, tmp_path):
    png = tmp_path / "first.png"
    inputs = sorted(recs["folder"].iterdir())
    code, stdout, stderr = run("open", str(recs["bad"]), "--screenshot", str(png))
    assert code == 0, stderr
    assert sorted(recs["folder"].iterdir()) == inputs  # nothing written beside the recording
    peak = recs["stamps"][FIRST_PEAK]
    assert (
        "opened at the first violation's peak" in stdout and f"(stamp {peak} ns on stamp), paused" in stdout
    )
    data = png.read_bytes()
    assert data[:8] == PNG_MAGIC and len(data) > 20_000 and f"wrote {png}" in stdout
    width, height = struct.unpack(">II", data[16:24])  # IHDR
    assert (width, height) == (1600, 1000)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["first.png"]  # nothing else written


@pytest.mark.req("SSM-REQ-135")
@needs_vulkan
def test_open_at_a_given_time_and_without_a_violation(recs, tmp_path):
    second = recs["stamps"][SECOND_PEAK]
    iso = np.datetime_as_string(np.datetime64(second, "ns"), unit="ns") + "Z"
    port = str(free_port())
    code, stdout, stderr = run(
        "open", str(recs["bad"]), "--at", iso, "--port", port, "--screenshot", str(tmp_path / "a.png")
    )
    assert code == 0, stderr
    assert "opened at --at" in stdout and f"(stamp {second} ns on stamp), paused" in stdout
    code, stdout, stderr = run("open", str(recs["ok"]), "--screenshot", str(tmp_path / "b.png"))
    assert code == 0, stderr
    assert "no violation: opened at the start" in stdout


@pytest.mark.req("SSM-REQ-135")
@needs_vulkan
def test_at_outside_the_recording_is_exit_2(recs, tmp_path):
    late = recs["stamps"][-1] + 10**12
    code, _, stderr = run(
        "open", str(recs["bad"]), "--at", str(late), "--screenshot", str(tmp_path / "x.png")
    )
    assert code == 2 and stderr.count("\n") == 1 and "outside the recording's stamp range" in stderr
    assert not (tmp_path / "x.png").exists()


def one_error_line(stderr: str, *words: str) -> bool:
    return stderr.count("\n") == 1 and "Traceback" not in stderr and all(w in stderr for w in words)


@pytest.mark.parametrize(
    ("name", "content", "words"),
    [
        ("missing.rrd", None, ("usage error", "no such file")),
        ("run.mcap", b"\x89MCAP0\r\n", ("usage error", "not a .rrd file")),
        ("text.rrd", b"hello\n", ("input error", "not a readable Rerun recording")),
    ],
)
def test_not_a_recording_is_exit_2_one_line(tmp_path, name, content, words):
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    code, stdout, stderr = run("open", str(path))
    assert code == 2 and stdout == "" and one_error_line(stderr, name, *words), stderr


def test_a_directory_and_a_cut_recording_are_exit_2(recs, tmp_path):
    code, _, stderr = run("open", str(tmp_path))
    assert code == 2 and one_error_line(stderr, "not a file")
    cut = tmp_path / "cut.rrd"
    cut.write_bytes(recs["bad"].read_bytes()[:100_000])
    code, _, stderr = run("open", str(cut))
    assert code == 2 and one_error_line(stderr, "cut.rrd", "input error"), stderr


def test_bad_at_and_screenshot_over_the_input_are_usage_errors(recs):
    before = recs["bad"].read_bytes()
    code, _, stderr = run("open", str(recs["bad"]), "--at", "2024-05-31T16:08:38+02:00")
    assert code == 2 and one_error_line(stderr, "--at", "UTC")
    code, _, stderr = run("open", str(recs["bad"]), "--screenshot", str(recs["bad"]))
    assert code == 2 and one_error_line(stderr, "would overwrite the input")
    assert recs["bad"].read_bytes() == before


def test_no_display_is_exit_2_one_line(recs, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    code, stdout, stderr = run("open", str(recs["bad"]))
    assert code == 2 and stdout == "" and one_error_line(stderr, "viewer error", "no display"), stderr


@needs_vulkan
def test_a_viewer_that_cannot_render_is_exit_2_one_line(recs, tmp_path, monkeypatch):
    """No Vulkan driver (an ICD list naming none, Vulkan only): the viewer panics at its start;
    the line gives its reason, its other output is not shown."""
    monkeypatch.setenv("VK_ICD_FILENAMES", str(tmp_path / "no_such_icd.json"))
    monkeypatch.setenv("WGPU_BACKEND", "vulkan")  # no fallback to a working OpenGL
    code, stdout, stderr = run("open", str(recs["bad"]), "--screenshot", str(tmp_path / "x.png"))
    assert code == 2 and stdout == "", stderr
    assert one_error_line(stderr, "viewer error", "stopped at its start", "No graphics adapter"), stderr
    assert not (tmp_path / "x.png").exists()


def test_a_0_2_recording_opens_at_its_blueprint_selection(tmp_path):
    """ssmcheck 0.2 wrote no opening property; its blueprint's selection starts at the peak."""
    path, peak = tmp_path / "old.rrd", 1_717_171_718_250_000_002
    rec = rr.RecordingStream("ssmcheck", recording_id="old")
    rec.save(path, default_blueprint=default_blueprint())
    rec.set_time("stamp", timestamp=np.datetime64(peak, "ns"))
    rec.log("metrics/x", rr.Scalars([1.0]))
    rec.send_blueprint(default_blueprint((peak, peak + 10)), make_active=True, make_default=True)
    rec.flush()
    rec.disconnect()
    assert read_opening(path) == Opening("stamp", peak, None)
    other = tmp_path / "other.rrd"
    rec = rr.RecordingStream("not-ssmcheck", recording_id="other")
    rec.save(other, default_blueprint=default_blueprint((peak, peak + 10)))
    rec.log("x", rr.Scalars([1.0]))
    rec.flush()
    rec.disconnect()
    assert read_opening(other) is None


@pytest.fixture
def xvfb(monkeypatch):
    """An X server of its own (Xvfb picks a free display number)."""
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb not installed (apt-get install xvfb): no display for the viewer's window")
    read_end, write_end = os.pipe()
    server = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write_end), "-screen", "0", "1600x1000x24"],
        pass_fds=(write_end,),
        stderr=subprocess.DEVNULL,
    )
    os.close(write_end)
    with os.fdopen(read_end) as numbers:  # the whole line: Xvfb exits if its write fails
        number = numbers.readline().strip()
    monkeypatch.setenv("DISPLAY", f":{number}")
    yield number
    server.terminate()
    server.wait(timeout=10)


def our_viewers() -> list[psutil.Process]:
    """The viewers this test's ssmcheck started (detached, yet children of this process)."""
    found = []
    for child in psutil.Process(os.getpid()).children():
        try:
            if "--hide-welcome-screen" in child.cmdline():
                found.append(child)
        except psutil.Error:  # a child that already exited (e.g. a zombie)
            continue
    return found


@pytest.mark.req("SSM-REQ-135")
@needs_vulkan
def test_view_spawn_opens_a_window_at_the_first_peak(recs, xvfb, tmp_path):
    from rerun.experimental import ViewerClient

    log, cell = recs["folder"] / "bad.mcap", recs["folder"] / "cell.toml"
    before = {p.pid for p in our_viewers()}
    try:
        code, stdout, stderr = run(
            "view", str(log), "--config", str(cell), "-o", str(tmp_path / "v.rrd"), "--spawn"
        )
        assert code == 1, stderr
        peak = recs["stamps"][FIRST_PEAK]
        assert "opened at the first violation's peak" in stdout and f"(stamp {peak} ns on stamp)" in stdout, (
            stderr
        )
        (viewer,) = [p for p in our_viewers() if p.pid not in before]
        port = viewer.cmdline()[viewer.cmdline().index("--port") + 1]
        assert "--headless" not in viewer.cmdline()
        state = ViewerClient.connect(f"rerun+http://127.0.0.1:{port}/proxy").get_state()
        assert [(r.current_timeline, r.current_time) for r in state.recordings] == [("stamp", peak)]
    finally:
        for viewer in our_viewers():
            if viewer.pid not in before:
                viewer.terminate()
                viewer.wait(timeout=10)


def test_viewer_error_is_an_ssmcheck_error():
    assert ViewerError("x").one_line() == "viewer error: x"
