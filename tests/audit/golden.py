"""Golden outputs: SHA-256 of every output of `ssmcheck verify` on the sample logs and `make demo`.

The audit's restructuring (issue 12) must not change behaviour: the verdict JSON, the cycles
table (CSV and Parquet), the HTML report with its figures and the terminal summary of every
case below stay byte-identical. This module runs the cases in one process (click's CliRunner),
normalises only what is volatile by nature (the output directory's absolute path, the versions
of the installed dependencies, the Parquet writer's `created_by` string) and hashes the rest.

    python tests/audit/golden.py            # write tests/audit/golden_outputs.json
    python tests/audit/golden.py --check    # compare with it (what test_byte_identical does)

Cases: every sample log (compliant, violating: handover_mixed_fault_sign), a calibrated log
with a cloud gap (unverifiable, exit 3), handover_mixed with --jobs 2 (the window driver), and
`make demo`'s `limits --plot` and `verify` (its --rrd is left out: a Rerun recording carries a
random recording id and the writer's time), and `compare` (Table I) on the three handover runs.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# the report's generation time, fixed (as in tests/conftest.py) so that reports compare by bytes
os.environ.setdefault("SOURCE_DATE_EPOCH", "1765929600")
GOLDEN = Path(__file__).with_name("golden_outputs.json")
SAMPLES = ROOT / "sample_logs"
SAMPLE_NAMES = (
    "handover_mixed",
    "handover_mixed_fault_sign",
    "handover_ssm",
    "handover_pfl",
    "ur5_intrusion_mixed",
)


@dataclass(frozen=True)
class Case:
    """One CLI run: its name, the arguments before the outputs, and what it writes (kind:
    "verify", "limits" or "compare")."""

    name: str
    args: tuple[str, ...]
    kind: str = "verify"


def normalise_text(text: str, out: Path) -> str:
    """The output directory, the temporary inputs' directory and the repository root replaced."""
    return text.replace(str(out), "<OUT>").replace(str(out.parent), "<TMP>").replace(str(ROOT), "<ROOT>")


def normalise_verdict(text: str, out: Path) -> str:
    """The verdict JSON without the versions of the installed packages (the environment's)."""
    data = json.loads(normalise_text(text, out))
    data["dependencies"] = {k: "<version>" for k in data.get("dependencies", {})}
    if "version" in data.get("tool", {}):
        data["tool"]["version"] = "<version>"
    return json.dumps(data, indent=2, sort_keys=True)


def parquet_digest_text(path: Path) -> str:
    """Schema (without the writer's metadata) and every value of a Parquet table, as text."""
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    schema = table.schema.remove_metadata()
    buf = io.StringIO()
    buf.write(schema.to_string())
    buf.write("\n")
    buf.write(table.to_pandas().to_csv(index=False, float_format=repr))
    pandas_meta = (table.schema.metadata or {}).get(b"pandas", b"{}")
    meta = json.loads(pandas_meta)
    meta.pop("creator", None)
    meta.pop("pandas_version", None)
    buf.write(json.dumps(meta, sort_keys=True))
    return buf.getvalue()


def sha256(data: str | bytes) -> str:
    raw = data.encode("utf-8") if isinstance(data, str) else data
    return hashlib.sha256(raw).hexdigest()


def digest_outputs(out: Path, stdout: str, exit_code: int) -> dict[str, str]:
    """SHA-256 of each normalised file under `out` (relative path -> digest) plus stdout, exit."""
    digests = {"<exit>": str(exit_code), "<stdout>": sha256(normalise_text(stdout, out))}
    for path in sorted(p for p in out.rglob("*") if p.is_file()):
        rel = path.relative_to(out).as_posix()
        if path.suffix == ".parquet":
            digests[rel] = sha256(parquet_digest_text(path))
        elif rel == "verdict.json":
            digests[rel] = sha256(normalise_verdict(path.read_text(encoding="utf-8"), out))
        elif path.suffix in (".json", ".csv", ".html", ".txt"):
            digests[rel] = sha256(normalise_text(path.read_text(encoding="utf-8"), out))
        else:
            digests[rel] = sha256(path.read_bytes())
    return digests


def unverifiable_log(folder: Path) -> tuple[Path, Path]:
    """A calibrated log with a 0.7 s cloud gap (> max_cloud_period): exit 3."""
    for p in (ROOT, ROOT / "tests"):
        if str(p) not in sys.path:
            sys.path.insert(0, str(p))
    from audit.calibrated import reference_utilisation, write_calibrated_log, write_cell
    from ssmcheck.config import load_config
    from ssmcheck.robot import RobotModel

    cell = write_cell(folder)
    cfg = load_config(cell)
    u0 = reference_utilisation(cfg, RobotModel.from_config(cfg))
    log = folder / "gap.mcap"
    write_calibrated_log(log, [0.4, 0.9, 0.6] * 4, u0, cloud_period=0.7)
    return log, cell


def sample(name: str) -> tuple[str, str, str]:
    return (str(SAMPLES / f"{name}.mcap"), "--config", str(SAMPLES / f"{name}.toml"))


def cases(inputs: Path) -> list[Case]:
    gap_log, gap_cell = unverifiable_log(inputs)
    out = [Case(name, ("verify", *sample(name))) for name in SAMPLE_NAMES]
    out.append(Case("calibrated_gap", ("verify", str(gap_log), "--config", str(gap_cell))))
    out.append(Case("handover_mixed_jobs2", ("verify", *sample("handover_mixed"), "--jobs", "2")))
    out.append(
        Case(
            "demo_limits",
            ("limits", "--region", "upper_arm", "--mass", "14", "--stopping-time", "0.5"),
            kind="limits",
        )
    )
    runs = [str(SAMPLES / f"handover_{p}.mcap") for p in ("ssm", "pfl", "mixed")]
    out.append(
        Case(
            "sample_compare",
            ("compare", *runs, "--config", str(SAMPLES / "handover_mixed.toml")),
            kind="compare",
        )
    )
    return out


def run_case(case: Case, out: Path, invoke: Callable[[list[str]], tuple[int, str]]) -> dict[str, str]:
    """Run one case into `out` (created) and digest what it wrote."""
    out.mkdir(parents=True)
    if case.kind == "verify":
        extra = ["--json", str(out / "verdict.json"), "--report", str(out / "report")]
        code, stdout = invoke([*case.args, *extra, "--cycles", str(out / "cycles.csv")])
        # the Parquet table from a second run (one --cycles per run); its exit status must agree
        pq_dir = out.parent / f"{out.name}-parquet"
        pq_dir.mkdir()
        code_pq, _ = invoke([*case.args, "--quiet", "--cycles", str(pq_dir / "cycles.parquet")])
        (out / "cycles.parquet").write_bytes((pq_dir / "cycles.parquet").read_bytes())
        code = code if code == code_pq else -1
    elif case.kind == "limits":
        code, stdout = invoke([*case.args, "--plot", str(out / "fig1.png")])
    else:
        code, stdout = invoke([*case.args, "--json", str(out / "compare.json")])
    return digest_outputs(out, stdout, code)


def cli_invoke(args: list[str]) -> tuple[int, str]:
    """Run `ssmcheck ARGS` in this process: (exit code, stdout)."""
    from click.testing import CliRunner

    from ssmcheck.cli import main

    res = CliRunner().invoke(main, args)
    if res.exception is not None and not isinstance(res.exception, SystemExit):
        raise res.exception
    return res.exit_code, res.stdout


def compute_all() -> dict[str, dict[str, str]]:
    """Digests of every case, computed in a fresh temporary directory."""
    with tempfile.TemporaryDirectory(prefix="ssmcheck-golden-") as tmp:
        base = Path(tmp)
        inputs = base / "inputs"
        inputs.mkdir()
        result = {}
        for case in cases(inputs):
            result[case.name] = run_case(case, base / case.name, cli_invoke)
        return result


def differences(expected: dict[str, dict[str, str]], actual: dict[str, dict[str, str]]) -> list[str]:
    """Human-readable list of every (case, output) whose digest differs or is missing."""
    out = []
    for name in sorted(set(expected) | set(actual)):
        exp, act = expected.get(name, {}), actual.get(name, {})
        for key in sorted(set(exp) | set(act)):
            if exp.get(key) != act.get(key):
                out.append(f"{name}: {key}: expected {exp.get(key)}, got {act.get(key)}")
    return out


def main(argv: list[str]) -> int:
    actual = compute_all()
    if "--check" in argv:
        diff = differences(json.loads(GOLDEN.read_text(encoding="utf-8")), actual)
        print("\n".join(diff) if diff else "byte-identical")
        return 1 if diff else 0
    GOLDEN.write_text(json.dumps(actual, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    print(f"wrote {GOLDEN}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
