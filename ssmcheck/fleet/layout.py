"""Where the fleet's outputs go inside OUTDIR (CONTRACT §5 `fleet`).

OUTDIR/fleet.json, OUTDIR/index.html, OUTDIR/trends/<cell>.png,
OUTDIR/recordings/<id>/verdict.json and report/index.html (the `verify --report` report),
OUTDIR/cycles/recording=<id>/part-0.parquet (one Parquet dataset, hive-partitioned by
recording). Outputs are staged in OUTDIR/.staging/<run token>/ and renamed into place, so an
interrupted run never leaves half a file where a reader looks; the client removes the staging
folder when the run ends, so a task that outlives its run (timed out) writes nothing.
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path

FLEET_JSON = "fleet.json"
INDEX_HTML = "index.html"
RECORDINGS = "recordings"
CYCLES = "cycles"
TRENDS = "trends"
STAGING = ".staging"
PARTITION = "recording"


@dataclass(frozen=True)
class Layout:
    """The output paths of one fleet run below `root` (OUTDIR)."""

    root: Path

    def recording_dir(self, rid: str) -> Path:
        return self.root / RECORDINGS / rid

    def verdict_path(self, rid: str) -> Path:
        return self.recording_dir(rid) / "verdict.json"

    def report_index(self, rid: str) -> Path:
        return self.recording_dir(rid) / "report" / INDEX_HTML

    def partition_dir(self, rid: str) -> Path:
        return self.root / CYCLES / f"{PARTITION}={rid}"

    def cycles_path(self, rid: str) -> Path:
        return self.partition_dir(rid) / "part-0.parquet"

    def traceback_path(self, rid: str) -> Path:
        return self.recording_dir(rid) / "traceback.txt"

    def trend_path(self, slug: str) -> Path:
        return self.root / TRENDS / f"{slug}.png"

    def relative(self, path: Path) -> str | None:
        """path relative to OUTDIR (POSIX), or None when it does not exist."""
        return path.relative_to(self.root).as_posix() if path.exists() else None

    def staging_dir(self, token: str) -> Path:
        """The run's staging folder (made by the client at the start: not created here)."""
        return self.root / STAGING / token

    def open_staging(self, token: str) -> Path:
        folder = self.staging_dir(token)
        folder.mkdir(parents=True, exist_ok=True)
        return folder

    def clear(self, rid: str) -> None:
        """Remove every output of one recording (a stale one must not outlive a failure)."""
        shutil.rmtree(self.recording_dir(rid), ignore_errors=True)
        shutil.rmtree(self.partition_dir(rid), ignore_errors=True)

    def place(self, rid: str, staged: Path) -> None:
        """Move a recording's staged outputs (verdict.json, report/, cycles.parquet) into place."""
        self.clear(rid)
        folder = self.recording_dir(rid)
        folder.mkdir(parents=True, exist_ok=True)
        os.replace(staged / "verdict.json", self.verdict_path(rid))
        if (staged / "report").is_dir():
            os.replace(staged / "report", folder / "report")
        if (staged / "cycles.parquet").is_file():
            self.partition_dir(rid).mkdir(parents=True, exist_ok=True)
            os.replace(staged / "cycles.parquet", self.cycles_path(rid))

    def prune(self, keep: set[str]) -> None:
        """Remove the outputs of recordings no longer in the fleet (a re-run into OUTDIR)."""
        for folder in sorted((self.root / RECORDINGS).glob("*")):
            if folder.is_dir() and folder.name not in keep:
                shutil.rmtree(folder, ignore_errors=True)
        prefix = f"{PARTITION}="
        for folder in sorted((self.root / CYCLES).glob(prefix + "*")):
            if folder.is_dir() and folder.name[len(prefix) :] not in keep:
                shutil.rmtree(folder, ignore_errors=True)
        shutil.rmtree(self.root / STAGING, ignore_errors=True)
