"""Atomic file output: a file appears whole under its name, or not at all."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

__all__ = ["atomic_write", "atomic_write_bytes", "atomic_write_text", "output_folder"]


def output_folder(path: str | Path, *subfolders: str) -> Path:
    """Create the output folder ``path`` (and ``subfolders`` inside it) and check it is
    writable; a ScenarioError naming ``--out`` otherwise (exit 2 on the command line)."""
    from pushpose.errors import ScenarioError

    out = Path(path)
    try:
        for sub in ("", *subfolders):
            (out / sub).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ScenarioError(
            f"cannot create the output folder: {exc.strerror}", file=str(out), key="--out"
        ) from None
    if not os.access(out, os.W_OK):
        raise ScenarioError("output folder is not writable", file=str(out), key="--out")
    return out


def _fsync(path: Path, directory: bool = False) -> None:
    fd = os.open(path, os.O_RDONLY | (os.O_DIRECTORY if directory else 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    """Call ``write(tmp)`` on a temporary file beside ``path``, fsync it, then rename it into
    place and fsync the folder, so after a crash or power loss ``path`` is either the old
    file or the whole new one.

    On any failure the temporary file is removed and ``path`` is left as it was.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        write(tmp_path)
        os.chmod(tmp_path, 0o644)
        _fsync(tmp_path)
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    with contextlib.suppress(OSError):  # a file system that cannot fsync a folder
        _fsync(path.parent, directory=True)


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write(path, lambda p: p.write_text(text, encoding="utf-8"))


def atomic_write_bytes(path: Path, data: bytes) -> None:
    atomic_write(path, lambda p: p.write_bytes(data))
