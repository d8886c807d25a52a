"""The cell configuration (CONTRACT §2) written next to a simulated log."""

from __future__ import annotations

from pathlib import Path

from .human import LABELS

BASE_FRAMES = {"panda": "panda_link0", "ur5": "base_link"}
#: T_s [s] the controller uses (includes sensing, processing and reaction latency)
STOPPING_TIMES = {"panda": 0.3, "ur5": 0.4}

TOPICS = {
    "joint_states": "/joint_states",
    "joint_command": "/joint_command",
    "human_cloud": "/human/points",
    "scaling": "/safety/scaling",
}


def cell_toml(robot: str, stopping_time: float, d_min: float, force_scale: float, comment: str) -> str:
    """TOML text of the cell a simulated log is verified with."""
    lines = [f"# {line}" for line in comment.splitlines()]
    lines += ["", "[robot]", f'builtin = "{robot}"', f'base_frame = "{BASE_FRAMES[robot]}"', "", "[topics]"]
    lines += [f'{k} = "{v}"' for k, v in TOPICS.items()]
    lines += [
        "",
        "[safety]",
        f"stopping_time = {stopping_time}",
        f"d_min = {d_min}",
        'contact = "quasi-static"',
        f"force_scale = {force_scale}",
        "",
        "[labels]",
    ]
    lines += [f'{i} = "{name}"' for i, name in LABELS.items()]
    return "\n".join(lines) + "\n"


def write_cell(path: Path, text: str) -> None:
    """Write the cell TOML."""
    path.write_text(text, encoding="utf-8")
