"""Write a demo recording and screenshot it in the Rerun viewer (for docs/img/).

Usage (needs an X display, e.g. `Xvfb :99 &` and DISPLAY=:99; software Vulkan works):

    .venv/bin/python tests/rerun/screenshot.py REC.rrd [OUT.png]

A hand-built 4 s Panda log with two violation intervals (the first at the first cycle) is
recorded; the viewer is opened paused on the first cycle (a blueprint file overriding the
time panel) and `rerun --screenshot-to` writes the PNG.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import rerun.blueprint as rrb

sys.path.insert(0, str(Path(__file__).parent))


def demo_recording(path: Path) -> None:
    from rr_fakelog import CELL, feed, make_log  # noqa: E402

    from ssmcheck.config import parse_config
    from ssmcheck.rerun_rec import RerunSink
    from ssmcheck.robot import RobotModel

    cfg = parse_config(CELL, None)
    model = RobotModel.from_config(cfg)
    log = make_log(model, cfg, n=40, violating=(range(0, 4), range(26, 31)), n_points=400)
    sink = RerunSink(path, cfg, model, recording_name="demo.mcap")
    feed(sink, log)
    print(f"wrote {path} ({sink.size_bytes} bytes)")


def paused_blueprint(path: Path) -> None:
    """The default layout, paused (the viewer then shows the first cycle: a violation)."""
    from ssmcheck.rerun_rec.blueprint import default_blueprint

    bp = default_blueprint()
    bp.time_panel = rrb.TimePanel(timeline="stamp", play_state="paused")
    bp.save("ssmcheck", path)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("rrd", type=Path)
    ap.add_argument("png", type=Path, nargs="?")
    a = ap.parse_args()
    demo_recording(a.rrd)
    if a.png:
        rbl = a.rrd.with_suffix(".rbl")
        paused_blueprint(rbl)
        subprocess.run(
            [
                sys.executable,
                "-m",
                "rerun",
                str(a.rrd),
                str(rbl),
                "--renderer",
                "vulkan",
                "--window-size",
                "1600x1000",
                "--screenshot-to",
                str(a.png),
            ],
            check=True,
            timeout=300,
        )


if __name__ == "__main__":
    main()
