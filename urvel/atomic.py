"""Atomic file writes: a file is written under a hidden temp name beside its final one, then renamed.

A reader (or a crash) sees the old file or the new one, never a half-written one: ``os.replace`` within
one folder is atomic on POSIX. The temp name is ``.<name>.partial``, in the same folder, so the rename
never crosses file systems. Writers that stream (the recorders) use ``temp_path``, ``commit`` and
``discard``; the rest write a whole text or byte string with ``write_text_atomic``/``write_bytes_atomic``.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["commit", "discard", "temp_path", "write_bytes_atomic", "write_text_atomic"]


def temp_path(path: Path) -> Path:
    """Where a file is written before it is complete: beside its final name, hidden."""
    return path.with_name(f".{path.name}.partial")


def commit(tmp: Path, path: Path) -> None:
    """Move the finished temp file to its final name, replacing any old file there."""
    os.replace(tmp, path)


def discard(tmp: Path) -> None:
    """Drop a temp file that will not be finished (absent is fine)."""
    tmp.unlink(missing_ok=True)


def write_bytes_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through its temp name; on failure no temp file is left."""
    tmp = temp_path(path)
    try:
        tmp.write_bytes(data)
        commit(tmp, path)
    except BaseException:
        discard(tmp)
        raise


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` through its temp name; on failure no temp file is left."""
    write_bytes_atomic(path, text.encode("utf-8"))
