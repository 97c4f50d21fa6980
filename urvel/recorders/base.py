"""The recorder contract and the temp-name-then-rename rule shared by every writer."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Protocol

from urvel.streams import Chunk, Final


class Recorder(Protocol):
    """Built as ``Recorder(plan, path)``; then ``write`` per chunk, then ``close`` once (or ``abort``)."""

    def write(self, chunk: Chunk) -> None: ...

    def close(self, final: Final | None) -> None:
        """Finish the file and move it to its final name. ``final`` is None for an interrupted run."""

    def abort(self) -> None:
        """Drop the partial file (a run that failed)."""


def temp_path(path: Path) -> Path:
    """Where a file is written before it is complete: beside its final name, hidden."""
    return path.with_name(f".{path.name}.partial")


def commit(tmp: Path, path: Path) -> None:
    os.replace(tmp, path)


def discard(tmp: Path) -> None:
    tmp.unlink(missing_ok=True)
