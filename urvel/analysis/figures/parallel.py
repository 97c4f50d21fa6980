"""Figures built and rendered in forked children, up to one per core.

Rendering (matplotlib's text layout, Agg, PNG) is nearly all of a figure's cost,
and one process does it one figure at a time: a 32-variant report spent ~12 s of CPU in it, the same as
simulating the sweep (make bench). Inside ``parallel`` (make_figures), ``submit`` forks a child that
renders and writes one PNG, up to one child per core; the figure's pixels are the same, as the child
runs the same code on a copy of the same figure. ``render`` may also build the figure (make_figures
hands whole figures to the children, the costliest first): inside a child, ``submit`` renders in place.
When every slot is taken, ``submit`` waits for whichever child ends first (its error pipe closes). The
scope's end waits for every child; a child's failure is raised here: an OSError keeps its errno, any
other error is a RunError naming the figure (one line from the CLI, not a traceback); on any
exception the children still running are killed and their temp files dropped (urvel.atomic). Outside
the scope, ``submit`` renders in place.
"""

from __future__ import annotations

import functools
import gc
import os
import select
import signal
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from urvel.atomic import discard, temp_path
from urvel.errors import RunError
from urvel.signals import signal_name

F = TypeVar("F", bound=Callable[..., Any])

_children: list[tuple[int, int, Path]] | None = None  # (pid, read end of its error pipe, its file)


def _slots() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def parallel(fn: F) -> F:
    """Run ``fn`` with its figures rendered in children; return once every file is written."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        global _children
        if _children is not None or not hasattr(os, "fork"):  # nested, or no fork: as is
            return fn(*args, **kwargs)
        _children = []
        try:
            result = fn(*args, **kwargs)
            while _children:
                _reap(_children.pop(0))
            return result
        except BaseException:
            for pid, fd, path in _children:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                os.close(fd)
                discard(temp_path(path))
            raise
        finally:
            _children = None

    return wrapper  # type: ignore[return-value]


def submit(render: Callable[[], object], path: Path) -> None:
    """``render()`` writes ``path``: in a child inside the ``parallel`` scope, else here."""
    global _children
    if _children is None:
        render()
        return
    while len(_children) >= _slots():
        _reap(_children.pop(_first_ended(_children)))
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: render, report any error through the pipe, and leave without cleanup
        code, _children = 0, None  # a figure built here is rendered here
        gc.disable()  # short-lived: its garbage goes with it; a full collection would walk (and copy,
        # page by page) every object inherited from the parent: ~0.5 s of metrics.png's child
        try:
            os.close(read_fd)
            render()
        except BaseException as exc:  # noqa: BLE001 - every error goes back to the parent
            code = 1
            discard(temp_path(path))
            os.write(write_fd, _message(exc).encode())
        os._exit(code)
    os.close(write_fd)
    _children.append((pid, read_fd, path))


def _first_ended(children: list[tuple[int, int, Path]]) -> int:
    """The index of a child that has ended or is ending (its pipe is at its end, or holds its error)."""
    ready, _, _ = select.select([fd for _, fd, _ in children], [], [])
    return next(i for i, (_, fd, _) in enumerate(children) if fd in ready)


def _message(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.errno is not None:
        return f"OSError\0{exc.errno}\0{exc.strerror}\0{exc.filename or ''}"
    return f"{type(exc).__name__}\0{exc}"


def _reap(child: tuple[int, int, Path]) -> None:
    pid, fd, path = child
    chunks = []
    while data := os.read(fd, 65536):
        chunks.append(data)
    os.close(fd)
    _, status = os.waitpid(pid, 0)
    if os.waitstatus_to_exitcode(status) == 0:
        return
    kind, *rest = b"".join(chunks).decode(errors="replace").split("\0")
    if kind == "OSError" and len(rest) == 3:
        raise OSError(int(rest[0]), rest[1], rest[2] or str(path))
    discard(temp_path(path))
    if rest:
        what = ": ".join(filter(None, (kind, " ".join(rest[0].split()))))  # one line; `Kind` if no message
    else:
        code = os.waitstatus_to_exitcode(status)
        what = (
            f"its renderer was killed by {signal_name(-code)}"
            if code < 0
            else f"its renderer exited with {code}"
        )
    raise RunError(f"{path}: the figure could not be drawn: {what}")
