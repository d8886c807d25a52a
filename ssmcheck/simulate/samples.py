"""Regenerate sample_logs/: ``python -m ssmcheck.simulate.samples [DIR [NAME ...]]``.

Each entry: file name, the `ssmcheck simulate` options, and the expected `verify` exit status.
The sample logs keep clouds modest (10 Hz, pixel decimation 2: ~1,400 points per cloud) so the
committed files stay small; the CLI defaults are 15 Hz at full density (~5,600 points).
"""

from __future__ import annotations

import sys
from pathlib import Path

from .run import SimSpec, simulate

COMMON = {"cloud_rate": 10.0, "decimation": 2}
SAMPLES: list[tuple[str, dict, int, str]] = [
    (
        "handover_mixed",
        {"scenario": "handover", "policy": "mixed", "seed": 1, "duration": 8.0},
        0,
        "compliant: combined SSM+PFL online scaling (used by `make demo`)",
    ),
    (
        "handover_mixed_fault_sign",
        {"scenario": "handover", "policy": "mixed", "seed": 1, "duration": 8.0, "fault": "sign"},
        1,
        "the same run with a sign error in the controller's approach direction: violations",
    ),
    (
        "handover_ssm",
        {"scenario": "handover", "policy": "ssm", "seed": 1, "duration": 8.0},
        0,
        "compliant: SSM-only online scaling (slower)",
    ),
    (
        "handover_pfl",
        {"scenario": "handover", "policy": "pfl", "seed": 1, "duration": 8.0},
        0,
        "compliant: PFL-only online scaling (slowest)",
    ),
    (
        "ur5_intrusion_mixed",
        {"scenario": "intrusion", "policy": "mixed", "seed": 2, "duration": 10.0, "robot": "ur5"},
        0,
        "compliant UR5 cell; the operator walks in and out (empty clouds while away)",
    ),
    (
        # short and sparse: the budgeted engine (iso rules) is numpy-only, ~0.1 s per cycle
        "handover_iso",
        {
            "scenario": "handover",
            "policy": "mixed",
            "seed": 1,
            "duration": 2.0,
            "rule": "iso15066-combined",
            "decimation": 4,
        },
        0,
        "compliant under iso15066-combined (T_r = 0.1 s, ISO 13855 human speed), online and audited",
    ),
]


def command(name: str, options: dict) -> str:
    """The exact `ssmcheck simulate` command that writes sample `name`."""
    opts = {**COMMON, **options}
    parts = [
        f"ssmcheck simulate -o sample_logs/{name}.mcap --scenario {opts['scenario']}",
        f"--policy {opts['policy']} --seed {opts['seed']} --duration {opts['duration']:g}",
    ]
    if opts.get("robot", "panda") != "panda":
        parts.append(f"--robot {opts['robot']}")
    if opts.get("fault"):
        parts.append(f"--fault {opts['fault']}")
    if opts.get("rule", "lucci2020") != "lucci2020":
        parts.append(f"--rule {opts['rule']}")
    parts.append(f"--cloud-rate {opts['cloud_rate']:g} --decimation {opts['decimation']}")
    return " ".join(parts)


def main(argv: list[str] | None = None) -> int:
    """Write every sample log (and its .toml) into DIR (default: sample_logs), or only NAMEs."""
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0] if argv else "sample_logs")
    out.mkdir(parents=True, exist_ok=True)
    names = set(argv[1:])  # optional: only these samples
    for name, options, _, _ in SAMPLES:
        if names and name not in names:
            continue
        summary = simulate(SimSpec(**{**COMMON, **options}), out / f"{name}.mcap")
        print(f"{summary.mcap}: {summary.mcap.stat().st_size / 1e6:.2f} MB, {summary.n_clouds} clouds")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
