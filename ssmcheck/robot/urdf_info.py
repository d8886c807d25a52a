"""What pinocchio does not tell us about a URDF: its root link, joint types, mimic tags, meshes."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from ..config.files import read_input_file
from ..errors import ModelError

_PACKAGE_URI = re.compile(r"package://([^/\"']+)/")


@dataclass(frozen=True)
class Mimic:
    """URDF <mimic>: value = multiplier * value(leader) + offset."""

    leader: str
    multiplier: float
    offset: float


@dataclass(frozen=True)
class UrdfInfo:
    """Facts read from the URDF XML itself.

    joint_types: URDF joint name -> type ("revolute", "continuous", "prismatic", "fixed", ...).
    mimic: follower joint name -> Mimic. root_link: the link that is nobody's child.
    package_names: names used in package:// URIs.
    """

    path: Path
    data: bytes
    root_link: str
    joint_types: dict[str, str]
    mimic: dict[str, Mimic]
    package_names: tuple[str, ...]


def read_urdf(path: Path) -> UrdfInfo:
    """Read and parse a URDF file; ModelError naming the file when unreadable or malformed."""
    data = read_input_file(path, "URDF", ModelError)  # a regular file of <= 64 MiB
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise ModelError(f"URDF is not valid XML: {exc}", file=str(path)) from None
    if root.tag != "robot":
        raise ModelError(f"not a URDF: root element is <{root.tag}>, expected <robot>", file=str(path))
    links = [l.get("name") for l in root.findall("link")]
    joint_types: dict[str, str] = {}
    mimic: dict[str, Mimic] = {}
    children: set[str] = set()
    for j in root.findall("joint"):
        name, jtype = j.get("name"), j.get("type")
        child = j.find("child")
        if not name or not jtype or child is None:
            raise ModelError("URDF joint without name, type or child", file=str(path), where=f"joint {name}")
        joint_types[name] = jtype
        children.add(child.get("link", ""))
        m = j.find("mimic")
        if m is not None:
            mimic[name] = _mimic(m, name, path)
    roots = [l for l in links if l and l not in children]
    if len(roots) != 1:
        raise ModelError(f"URDF must have exactly one root link, found {roots}", file=str(path))
    packages = tuple(sorted(set(_PACKAGE_URI.findall(data.decode("utf-8", "replace")))))
    return UrdfInfo(
        path=path, data=data, root_link=roots[0], joint_types=joint_types, mimic=mimic, package_names=packages
    )


def _mimic(elem: ET.Element, name: str, path: Path) -> Mimic:
    leader = elem.get("joint")
    if not leader:
        raise ModelError("<mimic> without joint attribute", file=str(path), where=f"joint {name}")
    try:
        return Mimic(leader, float(elem.get("multiplier", 1.0)), float(elem.get("offset", 0.0)))
    except ValueError:
        raise ModelError(
            "<mimic> multiplier/offset is not a number", file=str(path), where=f"joint {name}"
        ) from None


def package_dirs(info: UrdfInfo, extra: list[Path] | None = None) -> list[Path]:
    """Directories D such that D/<package name> exists, for every package:// name in the URDF.

    Searched: `extra` first, then the URDF's ancestors (a package is usually a parent folder).
    These are the roots to put on ROS_PACKAGE_PATH so mesh URIs resolve.
    """
    found: list[Path] = []
    candidates = list(extra or []) + list(info.path.resolve().parents)
    for pkg in info.package_names:
        for d in candidates:
            if (d / pkg).is_dir() or d.name == pkg:
                root = d if (d / pkg).is_dir() else d.parent
                if root not in found:
                    found.append(root)
                break
    return found
