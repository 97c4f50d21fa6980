"""The child writer (``python -m urvel.recorders.child IN_FD OUT_FD``): run.mcap and run.rrd of a batch.

Requests (urvel.recorders.process): ``("open", plans, folders, mcap, rrd, viewer_url)``, then
``("write", chunks)`` per chunk (answered only if it fails), then ``("close", plans, finals)`` (a plan
None where it is the one opened) or
``("abort",)``; then the next batch's ``open``. Stop signals are the parent's to handle (it finishes
the files through ``close``), so they are ignored here; end-of-file on IN_FD (the parent is gone) drops any unfinished file and exits.
"""

from __future__ import annotations

import gc
import os
import signal
import sys
from contextlib import suppress
from pathlib import Path

from urvel.recorders.frames import recv, send


def file_recorders(plan, out_dir: Path, mcap: bool, rrd: bool, viewer_url: str | None) -> list:
    """run.mcap and run.rrd as asked, in ``out_dir``."""
    os.environ.setdefault("RUST_LOG", "off")  # the Rerun SDK logs dozens of lines for one failed write
    recs: list = []
    if mcap:
        from urvel.recorders.mcap import McapRecorder

        recs.append(McapRecorder(plan, out_dir / "run.mcap"))
    if rrd:
        from urvel.recorders.rerun import RerunRecorder

        recs.append(RerunRecorder(plan, out_dir / "run.rrd", viewer_url))
    return recs


class Batch:
    """The recorders of the runs being written."""

    def __init__(self) -> None:
        self.recs: list[list] = []

    def open(self, plans, folders, mcap, rrd, viewer_url) -> None:
        """Open the files (each plan comes with its scenario.yaml text: urvel.plan.Plan.__getstate__)."""
        self.abort()
        try:
            for p, d in zip(plans, folders, strict=True):
                self.recs.append(file_recorders(p, Path(d), mcap, rrd, viewer_url))
        except BaseException:
            self.abort()
            raise

    def write(self, chunks) -> None:
        for recs, chunk in zip(self.recs, chunks, strict=True):
            for r in recs:
                r.write(chunk)

    def close(self, plans, finals) -> None:
        recs, self.recs = self.recs, []
        for p, run_recs, final in zip(plans, recs, finals, strict=True):
            for r in run_recs:
                if p is not None:  # None: the plan it was opened with
                    r.plan = p
                r.close(final)

    def abort(self) -> None:
        recs, self.recs = self.recs, []
        for run_recs in recs:
            for r in run_recs:
                with suppress(Exception):  # a second error (the same full disk) must not hide the first
                    r.abort()


def _portable(exc: BaseException) -> BaseException:
    """The error as the parent can unpickle it: an OSError as it is, anything else as a RuntimeError."""
    if isinstance(exc, OSError):
        return OSError(exc.errno, exc.strerror, exc.filename) if exc.errno is not None else OSError(str(exc))
    return RuntimeError(f"{type(exc).__name__}: {exc}")


def main(fd_in: int, fd_out: int) -> None:
    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, signal.SIG_IGN)
    # Imported before the first request, while the parent builds its plans.
    import urvel.recorders.mcap  # noqa: F401
    import urvel.recorders.rerun  # noqa: F401

    # The ~75 000 objects of those imports live as long as the process: frozen, the collector's passes
    # (a few per chunk) no longer walk them, which took a tenth of the writers' time (perf, make bench).
    gc.freeze()

    batch = Batch()
    failed = False  # a write failed: the parent has its error and ends this child
    while True:
        try:
            kind, *args = recv(fd_in)
        except EOFError:
            batch.abort()
            return
        if kind == "write" and failed:
            continue
        failed = False
        reply: tuple[BaseException | None, object]
        try:
            reply = (None, getattr(batch, kind)(*args))
        except BaseException as exc:  # noqa: BLE001 - every error goes back to the parent
            reply, failed = (_portable(exc), None), kind == "write"
        else:
            if kind == "write":
                continue  # a write that succeeded is not answered (urvel.recorders.process)
        try:
            send(fd_out, reply)
        except OSError:  # the parent is gone
            batch.abort()
            return


if __name__ == "__main__":
    main(int(sys.argv[1]), int(sys.argv[2]))
