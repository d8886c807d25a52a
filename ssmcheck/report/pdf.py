"""The report as PDF: the same index.html printed by the system's headless Chromium.

No browser is downloaded: Chromium is found on PATH (chromium, chromium-browser,
google-chrome) or given explicitly. It runs with a fresh profile, no network services, and
prints A4 with the report's own print CSS (page numbers in the page margin, the sign-off
block on its own page).
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

from ..errors import SsmcheckError

CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-pdf-header-footer",
)
#: Seconds Chromium may take to print one report.
TIMEOUT_S = 180
INSTALL_HINT = "install one with `apt-get install chromium` (or pass --chromium PATH)"


class PdfUnavailable(SsmcheckError):
    """The PDF could not be rendered (no browser, or the browser failed)."""


def find_chromium(given: Path | str | None = None) -> str:
    """The browser executable: `given` when set (it must exist), else the first on PATH."""
    if given is not None:
        path = shutil.which(str(given)) or (str(given) if Path(given).is_file() else None)
        if path is None:
            raise PdfUnavailable(f"no Chromium at {given}; {INSTALL_HINT}")
        return path
    for name in CANDIDATES:
        path = shutil.which(name)
        if path:
            return path
    raise PdfUnavailable(f"no PDF written: no headless Chromium found on PATH; {INSTALL_HINT}")


def render_pdf(index_html: Path, out_pdf: Path, chromium: Path | str | None = None) -> Path:
    """Print `index_html` to `out_pdf` (A4, the report's print CSS); returns out_pdf."""
    exe = find_chromium(chromium)
    out_pdf = Path(out_pdf).resolve()
    tmp = out_pdf.with_name(f".{out_pdf.name}.tmp")
    with tempfile.TemporaryDirectory(prefix="ssmcheck-chromium-") as profile:
        cmd = [
            exe,
            *FLAGS,
            f"--user-data-dir={profile}",
            f"--print-to-pdf={tmp}",
            Path(index_html).resolve().as_uri(),
        ]
        try:
            res = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT_S, check=False)
        except (OSError, subprocess.TimeoutExpired) as exc:
            tmp.unlink(missing_ok=True)
            raise PdfUnavailable(f"no PDF written: {exe} failed: {exc}") from None
    if res.returncode != 0 or not tmp.is_file() or tmp.stat().st_size == 0:
        tmp.unlink(missing_ok=True)
        last = (res.stderr.strip().splitlines() or ["no output"])[-1]
        raise PdfUnavailable(f"no PDF written: {exe} exited {res.returncode}: {last}")
    tmp.replace(out_pdf)
    return out_pdf
