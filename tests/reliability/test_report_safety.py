"""The HTML report is no attack path: every log-derived string escaped, nothing fetched, no script.

A log whose topic names, frame ids, joint names and body-region (label) names carry markup, and
a matching cell, go through `verify --report`; index.html must show those strings escaped only.
"""

from __future__ import annotations

import html
import re
from html.parser import HTMLParser

import markupsafe
import numpy as np
import pytest
import tomli_w
from click.testing import CliRunner
from logs.logwriter import (
    JOINT_STATE_DEF,
    PANDA,
    POINT_CLOUD2_DEF,
    T0,
    TF_DEF,
    cloud_msg,
    stamp,
    tf_msg,
    traj,
    traj_d,
)
from mcap_ros2.writer import Writer

from ssmcheck.cli import main

STATES = "/js<script>alert(1)</script>"
COMMANDS = "/cmd<img src=x onerror=alert(2)>"
CLOUDS = '/h"><iframe src="//evil.example/x"></iframe>'
FRAME = "cam<b onmouseover=alert(3)>x</b>"
JOINTS = [f"<i>j{i}</i>" for i in range(1, 8)]
EXTRA_JOINT = "<svg onload=alert(4)>"
REGION = "<marquee>elbow & co</marquee>"
HOSTILE = {
    "topic": STATES,
    "command topic": COMMANDS,
    "cloud topic": CLOUDS,
    "frame": FRAME,
    "joint": JOINTS[0],
    "extra joint": EXTRA_JOINT,
    "region": REGION,
}


def write_hostile_log(path) -> None:
    w = Writer(str(path), chunk_size=16 * 1024)
    js = w.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_DEF)
    pc = w.register_msgdef("sensor_msgs/msg/PointCloud2", POINT_CLOUD2_DEF)
    tf = w.register_msgdef("tf2_msgs/msg/TFMessage", TF_DEF)
    w.write_message(
        "/tf_static", tf, tf_msg("panda_link0", FRAME, (0.0, 0.0, 0.0), (0, 0, 0, 1)), log_time=T0
    )
    for k in range(101):
        ns, t = T0 + k * 10_000_000, k / 100
        names = JOINTS + [EXTRA_JOINT]
        w.write_message(
            COMMANDS,
            js,
            {
                "header": {"stamp": stamp(ns), "frame_id": FRAME},
                "name": names,
                "position": [],
                "velocity": [*map(float, 3 * traj_d(t, 7)), 0.0],
                "effort": [],
            },
            log_time=ns + 500_000,
        )
        w.write_message(
            STATES,
            js,
            {
                "header": {"stamp": stamp(ns), "frame_id": ""},
                "name": names,
                "position": [*map(float, traj(t, 7)), 0.0],
                "velocity": [*map(float, traj_d(t, 7)), 0.0],
                "effort": [],
            },
            log_time=ns + 1_000_000,
        )
        if k % 10 == 0:
            xyz = np.array([[0.45, 0.05, 0.45], [0.5, -0.05, 0.55], [0.4, 0.0, 0.5]])
            w.write_message(
                CLOUDS, pc, cloud_msg(ns, FRAME, xyz, np.array([3, 3, 5])), log_time=ns + 2_000_000
            )
    w.finish()


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    folder = tmp_path_factory.mktemp("hostile")
    log = folder / "hostile.mcap"
    write_hostile_log(log)
    cell = {
        "robot": {
            "builtin": "panda",
            "base_frame": "panda_link0",
            "joint_map": dict(zip(JOINTS, PANDA)),
            "fixed_joints": {"panda_finger_joint1": 0.02},
        },
        "topics": {"joint_states": STATES, "joint_command": COMMANDS, "human_cloud": CLOUDS},
        "safety": {"stopping_time": 0.25},
        "labels": {"3": REGION, "5": "strictest"},
        "body_regions": {REGION: {"max_force": 150.0, "spring_constant": 30.0, "effective_mass": 3.0}},
    }
    (folder / "cell.toml").write_text(tomli_w.dumps(cell))
    out = folder / "report"
    res = CliRunner().invoke(
        main, ["verify", str(log), "--config", str(folder / "cell.toml"), "--report", str(out), "--quiet"]
    )
    assert res.exit_code in (0, 1, 3), res.stderr  # read and judged (not an input error)
    assert "Traceback" not in res.stderr
    return (out / "index.html").read_text(encoding="utf-8")


@pytest.mark.parametrize("what", sorted(HOSTILE))
def test_log_strings_are_escaped(report, what):
    raw = HOSTILE[what]
    assert raw not in report, f"{what} appears unescaped"
    forms = {html.escape(raw, quote=False), html.escape(raw), str(markupsafe.escape(raw))}
    assert any(f in report for f in forms), (
        f"{what} does not reach the report at all (the test would prove nothing)"
    )


class Tags(HTMLParser):
    """Every start tag and its attributes."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict]] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))


def parsed(report: str) -> list[tuple[str, dict]]:
    p = Tags()
    p.feed(report)
    return p.tags


@pytest.mark.req("SSM-REQ-130")
def test_no_markup_injected_and_no_script(report):
    tags = parsed(report)
    names = {t for t, _ in tags}
    assert not names & {"script", "iframe", "svg", "marquee", "object", "embed", "frame", "base", "form"}, (
        names
    )
    handlers = [(t, a) for t, attrs in tags for a in attrs if a.lower().startswith("on")]
    assert not handlers  # no event handler anywhere: the report needs no script to be read


@pytest.mark.req("SSM-REQ-130")
def test_no_external_resources(report):
    assert "http://" not in report and "https://" not in report
    for tag, attrs in parsed(report):
        for key in ("src", "href", "srcset", "poster", "data", "action"):
            value = (attrs.get(key) or "").strip()
            if not value:
                continue
            external = value.startswith("//") or re.match(r"^[a-z][a-z0-9+.-]*:", value, re.I)
            assert not external or value.startswith("data:image/"), (tag, key, value[:80])
    assert "@import" not in report and not re.search(r"url\((?!\s*['\"]?data:)", report)
    assert "<link" not in report.lower()  # no external stylesheet: the CSS is inline
