"""Bounded reading of the small input files (configuration, URDF): regular files of <= 64 MiB.

A device (`/dev/zero`), a FIFO or a directory would otherwise be read without end or block;
a file larger than any real configuration or URDF is refused before it is read.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from ..errors import SsmcheckError

#: Largest configuration or URDF file accepted [bytes] (CONTRACT §2).
MAX_INPUT_FILE_BYTES = 64 * 1024 * 1024


def read_input_file(path: Path, what: str, error: type[SsmcheckError]) -> bytes:
    """The bytes of `path`; `error` naming the file unless it is a regular file of <= 64 MiB."""
    try:
        info = os.stat(path)
    except OSError as exc:
        raise error(f"cannot read {what}: {exc.strerror or exc}", file=str(path)) from None
    if not stat.S_ISREG(info.st_mode):
        raise error(f"{what} is not a regular file (a device, pipe or directory)", file=str(path))
    if info.st_size > MAX_INPUT_FILE_BYTES:
        raise error(
            f"{what} is {info.st_size} bytes, above the limit of {MAX_INPUT_FILE_BYTES} (64 MiB)",
            file=str(path),
        )
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_INPUT_FILE_BYTES + 1)  # the file may grow after the stat
    except OSError as exc:
        raise error(f"cannot read {what}: {exc.strerror or exc}", file=str(path)) from None
    if len(data) > MAX_INPUT_FILE_BYTES:
        raise error(f"{what} is larger than the limit of 64 MiB", file=str(path))
    return data
