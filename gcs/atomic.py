"""Atomic file output: a reader never sees a half-written file, and a failed run leaves nothing behind."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

__all__ = ["write_text", "write_bytes", "new_folder", "replace_folder"]


def write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and an atomic rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        # mkstemp makes the file private (0600); give it the mode an ordinary open() would, so QGroundControl
        # or a map viewer running as another user can read what we wrote.
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path, text: str) -> Path:
    return write_bytes(path, text.encode("utf-8"))


def new_folder(out) -> Path:
    """An empty sibling folder of ``out`` (``.NAME.new-XXXX``, the mode an ordinary mkdir gives) to build its
    replacement in; ``replace_folder`` puts it in place."""
    out = Path(out)
    parent = out.absolute().parent
    parent.mkdir(parents=True, exist_ok=True)
    new = Path(tempfile.mkdtemp(prefix=f".{out.name}.new-", dir=parent))
    os.chmod(new, 0o777 & ~_umask())
    return new


def replace_folder(new, out) -> None:
    """Rename the complete folder ``new`` to ``out``; an earlier ``out`` is moved aside first and removed after,
    and put back if the rename fails. A reader sees the old folder or the new one, never a mix."""
    new, out = Path(new), Path(out)
    old = None
    try:
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.absolute().parent))
            os.rmdir(old)
            os.replace(out, old)
        os.replace(new, out)
    except BaseException:
        shutil.rmtree(new, ignore_errors=True)
        if old is not None and old.exists() and not out.exists():
            os.replace(old, out)  # put the earlier folder back
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
