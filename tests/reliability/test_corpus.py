"""The whole corpus through `ssmcheck verify`: exit status, message, no traceback, time, memory.

Every case runs in-process through click's CliRunner (fast); the cases flagged `subprocess` in
the manifest also run as real `python -m ssmcheck` processes, in parallel, with their peak RSS
measured by os.wait4.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from ssmcheck.cli import main

from .make_corpus import Inputs
from .manifest import CASES, Expect

ROOT = Path(__file__).resolve().parents[2]
TIME_LIMIT = 60.0  # [s] per case
MEMORY_LIMIT = 2 * 1024**3  # [bytes]


def fragments(expect: Expect, inputs: Inputs) -> list[str]:
    """The message fragments with {log} and {config} resolved to file names."""
    return [f.format(log=inputs.logs[0].name, config=inputs.config.name) for f in expect.message]


def verify_args(inputs: Inputs, json_path: Path) -> list[str]:
    return ["verify", *map(str, inputs.logs), "--config", str(inputs.config), "--json", str(json_path)]


def check_outcome(
    name: str, expect: Expect, inputs: Inputs, code: int, out: str, err: str, json_path: Path
) -> None:
    """Exit status, message fragments, one stderr line on exit 2, salvage, violations."""
    assert "Traceback" not in out + err, f"{name}: traceback\n{err}"
    assert code == expect.exit, f"{name}: exit {code}, expected {expect.exit}\n{err}\n{out}"
    verdict = json.loads(json_path.read_text()) if json_path.exists() else None
    if expect.exit == 2:
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1 and lines[0].startswith("ssmcheck: error: "), f"{name}: stderr {err!r}"
        text = lines[0]
    else:
        assert not err.strip(), f"{name}: unexpected stderr {err!r}"  # e.g. a numpy warning
        assert verdict is not None, f"{name}: no verdict written"
        text = " | ".join(u["reason"] for r in verdict["recordings"] for u in r["unverifiable"])
    for frag in fragments(expect, inputs):
        assert frag in text, f"{name}: {frag!r} not in {text!r}"
    if verdict is not None:
        assert verdict["exit_status"] == expect.exit
    if expect.salvage or expect.violations:
        assert verdict is not None, f"{name}: no verdict written for a salvaged log"
        counts = verdict["recordings"][0]["counts"]
        assert counts["cycles"] > 0, f"{name}: the cycles before the damage were not verified"
        if expect.salvage:
            assert verdict["recordings"][0]["damage"], f"{name}: damage not described"
        if expect.violations:
            assert counts["violations"] > 0, f"{name}: the violation was not reported"


def test_manifest_lists_every_case(corpus):
    assert set(corpus) == set(CASES), (sorted(set(corpus) - set(CASES)), sorted(set(CASES) - set(corpus)))
    assert len(corpus) >= 100
    assert sum(n.startswith("trunc_") for n in corpus) == 20


@pytest.mark.req("SSM-REQ-012", "SSM-REQ-024", "SSM-REQ-031", "SSM-REQ-052", "SSM-REQ-122", "SSM-REQ-123")
@pytest.mark.parametrize("name", sorted(CASES))
def test_case(corpus, name, tmp_path):
    expect, inputs = CASES[name], corpus[name]
    json_path = tmp_path / "verdict.json"
    start = time.perf_counter()
    res = CliRunner().invoke(main, verify_args(inputs, json_path))
    elapsed = time.perf_counter() - start
    if res.exception is not None and not isinstance(res.exception, SystemExit):
        raise AssertionError(f"{name}: exception escaped the CLI") from res.exception
    check_outcome(name, expect, inputs, res.exit_code, res.stdout, res.stderr, json_path)
    assert elapsed < TIME_LIMIT, f"{name}: {elapsed:.1f} s"


def test_in_process_memory_bounded(corpus):
    """After the whole corpus ran in this process, its peak RSS is still far below 2 GiB."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: KiB
    assert peak < MEMORY_LIMIT, peak


def _spawn(inputs: Inputs, json_path: Path, folder: Path) -> tuple[subprocess.Popen, Path, Path]:
    out, err = folder / "stdout.txt", folder / "stderr.txt"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    with open(out, "w") as fo, open(err, "w") as fe:
        proc = subprocess.Popen(
            [sys.executable, "-m", "ssmcheck", *verify_args(inputs, json_path)],
            stdout=fo,
            stderr=fe,
            env=env,
            cwd=str(ROOT),
        )
    return proc, out, err


def test_subprocess_cases_time_and_peak_rss(corpus, tmp_path):
    """The flagged cases as real processes (two at a time): status, message, < 60 s, < 2 GiB."""
    names = sorted(n for n, e in CASES.items() if e.subprocess)
    assert 4 <= len(names) <= 8
    for pair in (names[i : i + 2] for i in range(0, len(names), 2)):
        running = {}
        for name in pair:
            folder = tmp_path / name
            folder.mkdir()
            running[name] = (*_spawn(corpus[name], folder / "verdict.json", folder), time.perf_counter())
        for name, (proc, out, err, start) in running.items():
            _, status, usage = os.wait4(proc.pid, 0)
            proc.returncode = os.waitstatus_to_exitcode(status)
            elapsed = time.perf_counter() - start
            check_outcome(
                name,
                CASES[name],
                corpus[name],
                proc.returncode,
                out.read_text(),
                err.read_text(),
                tmp_path / name / "verdict.json",
            )
            assert elapsed < TIME_LIMIT, f"{name}: {elapsed:.1f} s"
            assert usage.ru_maxrss * 1024 < MEMORY_LIMIT, f"{name}: peak RSS {usage.ru_maxrss} KiB"
