"""Robot descriptions as vendors ship them: xacro, ROS packages, the URDF's fixed frames.

- ``description_path(urdf, package_paths)``: the URDF file to build the model from. A
  ``.xacro`` is expanded with the `xacro` package; ``$(find pkg)`` and ``package://pkg/``
  resolve through `package_paths` ([robot] package_paths: package name -> directory), then
  ROS_PACKAGE_PATH (roots holding a folder named like the package), then the description's
  own ancestors. Resolved ``package://`` URIs are rewritten as absolute paths in the
  expanded copy (a temporary file), so meshes load without a ROS environment.
- ``fixed_frame_poses(urdf_xml, base_frame)``: the poses, relative to the base frame, of
  every link joined to it by fixed joints only (a camera mount, ``base_link`` under ``base``),
  for the frame resolver as static transforms.

Imports: errors only (plain XML and the xacro package; no pinocchio here).
"""

from __future__ import annotations

import atexit
import contextlib
import hashlib
import math
import os
import re
import shutil
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from ..errors import ModelError

PACKAGE_URI = re.compile(r"package://([^/\"'<>\s]+)/")
_TMP: list[Path] = []


@dataclass(frozen=True)
class FramePose:
    """Pose of `child` in `parent`: translation [m], quaternion (x, y, z, w); from the URDF."""

    parent: str
    child: str
    translation: tuple[float, float, float]
    rotation_xyzw: tuple[float, float, float, float]


def find_package(
    name: str, package_paths: Mapping[str, Path] | None = None, near: Path | None = None
) -> Path | None:
    """Directory of ROS package `name`: [robot] package_paths, ROS_PACKAGE_PATH, then the
    ancestors of `near` (a description usually sits inside its package)."""
    if package_paths and name in package_paths:
        return Path(package_paths[name])
    for d in Path(near).resolve().parents if near is not None else []:
        if d.name == name:
            return d
        if (d / name).is_dir():
            return d / name
    for root in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if not root:
            continue
        base = Path(root)
        if base.name == name and base.is_dir():
            return base
        if (base / name).is_dir():
            return base / name
    return None


def description_path(urdf: Path, package_paths: Mapping[str, Path] | None = None) -> Path:
    """The URDF file to read: `urdf` itself, or an expanded copy (a temporary file).

    A .xacro is expanded ($(find) and package:// resolved); a plain .urdf is copied with its
    package:// URIs resolved only when [robot] package_paths is given (otherwise it is read
    as it is, and meshes resolve as before). ModelError names the file when xacro fails.
    """
    if urdf.suffix == ".xacro":
        text = _expand_xacro(urdf, package_paths)
    elif package_paths:
        try:
            text = urdf.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            return urdf  # read_urdf reports it
    else:
        return urdf
    resolved, _ = resolve_package_uris(text, package_paths, urdf)
    return _write_copy(urdf, resolved)


def resolve_package_uris(
    text: str, package_paths: Mapping[str, Path] | None = None, near: Path | None = None
) -> tuple[str, list[str]]:
    """`text` with every resolvable package://pkg/ as an absolute path; the unresolved names."""
    missing: list[str] = []
    found: dict[str, Path | None] = {}
    for name in sorted(set(PACKAGE_URI.findall(text))):
        found[name] = find_package(name, package_paths, near)
        if found[name] is None:
            missing.append(name)

    def repl(m: re.Match[str]) -> str:
        where = found.get(m.group(1))
        return m.group(0) if where is None else f"{Path(where).resolve().as_posix()}/"

    return PACKAGE_URI.sub(repl, text), missing


@contextlib.contextmanager
def _find_through(package_paths: Mapping[str, Path] | None, source: Path) -> Iterator[None]:
    """Make xacro's $(find pkg) use package_paths / ROS_PACKAGE_PATH instead of ament."""
    from xacro import substitution_args as sa

    def find(pkg: str) -> str:
        where = find_package(pkg, package_paths)
        if where is None:
            raise ModelError(
                f"xacro: $(find {pkg}): package not found (set [robot] package_paths or ROS_PACKAGE_PATH)",
                file=str(source),
            )
        return str(Path(where).resolve())

    old, old_eval = sa._eval_find, sa._eval_dict.get("find")
    sa._eval_find = find
    sa._eval_dict["find"] = find
    try:
        yield
    finally:
        sa._eval_find = old
        sa._eval_dict["find"] = old_eval


def _expand_xacro(path: Path, package_paths: Mapping[str, Path] | None) -> str:
    import io

    import xacro

    if not path.is_file():
        raise ModelError("cannot read xacro: no such file", file=str(path))
    try:
        with _find_through(package_paths, path), contextlib.redirect_stderr(io.StringIO()) as err:
            doc = xacro.process_file(str(path))
        return str(doc.toprettyxml(indent="  "))
    except ModelError:
        raise
    except Exception as exc:  # noqa: BLE001 - xacro raises XacroException, ParseError, NameError...
        detail = " ".join(str(exc).split()) or exc.__class__.__name__
        hint = " ".join(err.getvalue().split())[:200] if "err" in locals() else ""
        raise ModelError(
            f"xacro expansion failed: {detail}" + (f" ({hint})" if hint else ""), file=str(path)
        ) from None


def _write_copy(source: Path, text: str) -> Path:
    """The expanded text in a temporary file (removed at exit), named after the source."""
    digest = hashlib.sha256(text.encode()).hexdigest()[:12]
    if not _TMP:
        _TMP.append(Path(tempfile.mkdtemp(prefix="ssmcheck-urdf-")))
        atexit.register(shutil.rmtree, _TMP[0], True)
    name = source.name.removesuffix(".xacro").removesuffix(".urdf")
    out = _TMP[0] / f"{name}.{digest}.urdf"
    if not out.is_file():
        out.write_text(text, encoding="utf-8")
    return out


@dataclass(frozen=True)
class VisualDescription:
    """A URDF for a viewer: package:// resolved, meshes that cannot be found removed.

    path: the file to load; dropped: visual meshes removed; packages: the unresolved names.
    """

    path: Path
    dropped: int
    packages: tuple[str, ...]


def visual_description(
    urdf: Path, package_paths: Mapping[str, Path] | None = None, roots: Sequence[Path] = ()
) -> VisualDescription:
    """The URDF with every resolvable package:// URI absolute and unresolvable meshes removed.

    roots: directories holding package folders (RobotModel.package_dirs). A viewer given this
    file never meets an unresolvable URI, so the caller can report them once, as a summary.
    """
    text = urdf.read_text(encoding="utf-8")
    known = {n: r / n for r in roots for n in set(PACKAGE_URI.findall(text)) if (Path(r) / n).is_dir()}
    resolved, missing = resolve_package_uris(text, {**known, **(package_paths or {})}, urdf)
    if not missing:
        return VisualDescription(urdf if resolved == text else _write_copy(urdf, resolved), 0, ())
    root = ET.fromstring(resolved)
    dropped = 0
    for link in root.iter("link"):
        for elem in link.findall("visual") + link.findall("collision"):
            mesh = elem.find("geometry/mesh")
            if mesh is not None and mesh.get("filename", "").startswith("package://"):
                link.remove(elem)
                dropped += elem.tag == "visual"
    return VisualDescription(
        _write_copy(urdf, ET.tostring(root, encoding="unicode")), dropped, tuple(missing)
    )


def fixed_frame_poses(urdf_xml: bytes | str, base_frame: str) -> list[FramePose]:
    """Poses of the links joined to `base_frame` by fixed joints only, as URDF parent -> child.

    Walks the fixed joints from the base frame both up (its fixed parents) and down (fixed
    children, recursively): every returned pose chains to the base frame.
    """
    root = ET.fromstring(urdf_xml)
    fixed = [_fixed_pose(j) for j in root.findall("joint") if j.get("type") == "fixed"]
    poses = [p for p in fixed if p is not None]
    reached, out, grown = {base_frame}, [], True
    while grown:
        grown = False
        for p in poses:
            if p not in out and (p.parent in reached or p.child in reached):
                out.append(p)
                reached |= {p.parent, p.child}
                grown = True
    return out


def _fixed_pose(joint: ET.Element) -> FramePose | None:
    parent, child = joint.find("parent"), joint.find("child")
    if parent is None or child is None:
        return None
    origin = joint.find("origin")
    xyz = _floats(origin.get("xyz") if origin is not None else None)
    rpy = _floats(origin.get("rpy") if origin is not None else None)
    return FramePose(parent.get("link", ""), child.get("link", ""), xyz, rpy_to_quaternion(*rpy))


def _floats(text: str | None) -> tuple[float, float, float]:
    values = [float(v) for v in (text or "0 0 0").split()]
    if len(values) != 3:
        raise ModelError(f"URDF origin needs 3 numbers, got {text!r}")
    return values[0], values[1], values[2]


def rpy_to_quaternion(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """URDF fixed-axis roll, pitch, yaw [rad] (R = Rz(yaw) Ry(pitch) Rx(roll)) as (x, y, z, w)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )
