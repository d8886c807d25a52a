"""The cell configuration (CONTRACT §2) written next to a simulated log."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .human import LABELS

BASE_FRAMES = {"panda": "panda_link0", "ur5": "base_link"}
#: T_s [s] the controller uses under lucci2020 (includes sensing, processing and reaction latency)
STOPPING_TIMES = {"panda": 0.3, "ur5": 0.4}
#: The criteria `ssmcheck simulate --rule` offers (criterion.rules.RULES).
SIM_RULES = ("lucci2020", "iso15066-ssm", "iso15066-combined")
#: T_r [s] written for the iso15066 rules; T_s is then STOPPING_TIMES - T_r (the same total
#: latency from a cloud's stamp to standstill as under lucci2020).
ISO_REACTION_TIME = 0.1


@dataclass(frozen=True)
class CellRule:
    """The [safety] rule keys of a simulated cell: rule id, T_s [s] (the robot's stopping time
    under the iso rules, every latency under lucci2020), T_r [s] (0 under lucci2020)."""

    rule: str
    stopping_time: float
    reaction_time: float

    @classmethod
    def of(cls, rule: str, robot: str) -> CellRule:
        """The cell rule for `rule` on `robot` (STOPPING_TIMES, ISO_REACTION_TIME)."""
        total = STOPPING_TIMES[robot]
        if rule == "lucci2020":
            return cls(rule, total, 0.0)
        return cls(rule, round(total - ISO_REACTION_TIME, 9), ISO_REACTION_TIME)

    def toml_lines(self) -> list[str]:
        """The [safety] lines: rule and stopping_time, and for the iso rules T_r and the iso
        defaults written out (stopping model, ISO 13855 human speed)."""
        lines = [f'rule = "{self.rule}"', f"stopping_time = {self.stopping_time}"]
        if self.rule != "lucci2020":
            lines += [
                f"reaction_time = {self.reaction_time}",
                'stopping = "constant-speed"',
                'human_speed = "iso13855"',
            ]
        return lines


TOPICS = {
    "joint_states": "/joint_states",
    "joint_command": "/joint_command",
    "human_cloud": "/human/points",
    "scaling": "/safety/scaling",
}


def cell_toml(robot: str, rule: CellRule, d_min: float, force_scale: float, comment: str) -> str:
    """TOML text of the cell a simulated log is verified with."""
    lines = [f"# {line}" for line in comment.splitlines()]
    lines += ["", "[robot]", f'builtin = "{robot}"', f'base_frame = "{BASE_FRAMES[robot]}"', "", "[topics]"]
    lines += [f'{k} = "{v}"' for k, v in TOPICS.items()]
    lines += [
        "",
        "[safety]",
        *rule.toml_lines(),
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
