"""Output safety (CONTRACT §1): every output path checked before the audit, written atomically.

plan_outputs() runs before any work: an output that is an input (log, config, URDF; compared
by resolved path and by device/inode, so hard links and symlinks count), two outputs on one
file, a directory where a file is meant (or a file where a directory is), a missing or
unwritable parent folder — each a usage error, nothing written. `-` names stdout (--json and
--cycles only, not both). write_output() writes a regular-file target through a temporary
file in the same folder, then renames it over the target: a failed write leaves no temporary
file and an existing file unchanged, and raises OutputError naming the path and the OS error.
Targets that exist and are not regular files (a device, a FIFO) are written directly.
write_output_stream() does the same for a document written piece by piece (a long cycles table).
The writers in ssmcheck.report produce the bytes; this module is the one file-writing policy.
"""

from __future__ import annotations

import os
import stat
import sys
import tempfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

from ..errors import OutputError, UsageError

STDOUT = "-"


@dataclass(frozen=True)
class Output:
    """One output: the option naming it, its path (None: stdout), a file or a directory."""

    option: str
    path: Path | None
    is_dir: bool = False

    @property
    def to_stdout(self) -> bool:
        return self.path is None


@dataclass(frozen=True)
class Wanted:
    """An output as given on the command line: option, value (a path or "-"), file or folder."""

    option: str
    value: str | Path | None
    is_dir: bool = False
    stdout_ok: bool = False


def _identity(path: Path) -> tuple[int, int] | None:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_dev, st.st_ino


def input_files(paths: Iterable[Path | None]) -> list[Path]:
    """The inputs to protect: each path, and the files of an input directory (a bag)."""
    out: list[Path] = []
    for p in paths:
        if p is None:
            continue
        out.append(Path(p))
        if Path(p).is_dir():
            out.extend(sorted(c for c in Path(p).iterdir() if c.is_file()))
    return out


def plan_outputs(wanted: Sequence[Wanted], inputs: Iterable[Path | None]) -> dict[str, Output]:
    """Validate every output before the audit; option -> Output (absent options left out)."""
    protected = input_files(inputs)
    by_path = {p.resolve(): p for p in protected}
    by_inode = {i: p for p in protected if (i := _identity(p)) is not None}
    seen: dict[Path, str] = {}
    plan: dict[str, Output] = {}
    stdout_users = [w.option for w in wanted if str(w.value) == STDOUT and w.value is not None]
    if len(stdout_users) > 1:
        raise UsageError(f"{' and '.join(stdout_users)} cannot both write to stdout ('-')")
    for w in wanted:
        if w.value is None:
            continue
        if str(w.value) == STDOUT:
            if not w.stdout_ok:
                raise UsageError(f"{w.option} cannot write to stdout ('-')")
            plan[w.option] = Output(w.option, None, w.is_dir)
            continue
        path = Path(w.value)
        resolved = path.resolve()
        _check_not_input(w.option, path, resolved, by_path, by_inode)
        other = seen.get(resolved)
        if other is not None:
            raise UsageError(f"{other} and {w.option} name the same file", file=str(path))
        seen[resolved] = w.option
        _check_kind(w, path)
        plan[w.option] = Output(w.option, path, w.is_dir)
    return plan


def _check_not_input(
    option: str,
    path: Path,
    resolved: Path,
    by_path: dict[Path, Path],
    by_inode: dict[tuple[int, int], Path],
) -> None:
    hit = by_path.get(resolved)
    ident = _identity(path)
    if hit is None and ident is not None:
        hit = by_inode.get(ident)
    if hit is not None:
        raise UsageError(f"{option} would overwrite the input {hit}; choose another path", file=str(path))


def _check_kind(w: Wanted, path: Path) -> None:
    if path.exists():
        if w.is_dir and not path.is_dir():
            raise UsageError(f"{w.option} needs a directory, this is a file", file=str(path))
        if not w.is_dir and path.is_dir():
            raise UsageError(f"{w.option} needs a file, this is a directory", file=str(path))
        target = path if w.is_dir else path.parent
        if not os.access(path if not w.is_dir else target, os.W_OK):
            raise UsageError(f"{w.option}: not writable", file=str(path))
    parent = path.absolute().parent
    if not parent.is_dir():
        raise UsageError(f"{w.option}: the folder {parent} does not exist", file=str(path))
    if not os.access(parent, os.W_OK | os.X_OK) and not (path.exists() and not _regular(path)):
        raise UsageError(f"{w.option}: the folder {parent} is not writable", file=str(path))


def _regular(path: Path) -> bool:
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except OSError:
        return False


def write_output(out: Output, data: bytes) -> None:
    """Write `data` to the output: stdout, directly (device, FIFO) or atomically (regular file)."""
    if out.path is None:
        try:
            sys.stdout.buffer.write(data)
            sys.stdout.buffer.flush()
        except OSError as exc:
            raise OutputError(f"cannot write to stdout: {exc.strerror or exc}", where=out.option) from None
        return
    path = out.path
    if path.exists() and not _regular(path):
        _write_direct(path, data)
    else:
        _write_atomic(path, lambda fh: fh.write(data))


def write_output_stream(out: Output, write: Callable[[BinaryIO], object]) -> None:
    """write_output for a document written piece by piece: write(fh) writes it to a binary file
    object (the cycles table of a long log, never held whole); the same targets and safety."""
    if out.path is None:
        try:
            write(sys.stdout.buffer)
            sys.stdout.buffer.flush()
        except OSError as exc:
            raise OutputError(f"cannot write to stdout: {exc.strerror or exc}", where=out.option) from None
        return
    path = out.path
    if not (path.exists() and not _regular(path)):
        _write_atomic(path, write)
        return
    try:
        with open(path, "wb") as fh:
            write(fh)
    except OSError as exc:
        raise _fail(path, exc) from None


def _fail(path: Path, exc: OSError) -> OutputError:
    return OutputError(f"{exc.strerror or exc}", file=str(path))


def _write_direct(path: Path, data: bytes) -> None:
    try:
        with open(path, "wb", buffering=0) as fh:
            view = memoryview(data)
            while view:
                n = fh.write(view)
                view = view[n or len(view) :]
    except OSError as exc:
        raise _fail(path, exc) from None


def _write_atomic(path: Path, write: Callable[[BinaryIO], object]) -> None:
    parent = path.absolute().parent
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=parent)
    except OSError as exc:
        raise _fail(path, exc) from None
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        if path.exists():  # keep the permissions of the file replaced
            os.chmod(tmp, stat.S_IMODE(os.stat(path).st_mode))
        else:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except OSError as exc:
        _remove(tmp)
        raise _fail(path, exc) from None
    except BaseException:
        _remove(tmp)
        raise


def _remove(tmp: str) -> None:
    try:
        os.unlink(tmp)
    except OSError:
        pass
