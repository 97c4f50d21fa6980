"""The child writer (urvel.recorders.process) fed by the loop: its requests queue on a thread of their
own, which waits on the child's pipe while the loop steps on.

Up to ``IN_FLIGHT_BYTES`` of chunks may wait in that queue. The child's work is uneven (the .rrd goes
in batches of 10 000 steps: urvel.recorders.rerun), and with one chunk in flight the loop waited
through each batch: a recorded exercise run took 1.56× the unrecorded one against 1.51× with 16 MiB
(medians of 10, interleaved). The bound keeps memory flat however long the run.

A request that failed is raised, as RunError (one line), at the loop's next chunk after the thread met
it. A child that takes no request for ``STALL_S`` (hung, or stopped) is killed, and that is such an
error too: a run never waits for good.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from concurrent.futures import wait as wait_futures
from pathlib import Path

from urvel.errors import RunError
from urvel.recorders import process
from urvel.runs.folders import describe
from urvel.streams import Chunk

IN_FLIGHT_BYTES = 16 << 20
STALL_S = 120.0  # the longest a request may wait: a chunk of a 64-run batch, or its close, takes seconds


class Feed:
    """A child writer, for the batch whose first run folder is shown as ``shown``."""

    def __init__(self, shown: Path, in_flight_bytes: int = IN_FLIGHT_BYTES, stall_s: float = STALL_S):
        self.shown, self.in_flight_bytes, self.stall_s = shown, in_flight_bytes, stall_s
        self.child: process.WriterProcess | None = process.acquire()
        self._thread = ThreadPoolExecutor(max_workers=1, thread_name_prefix="urvel-write")
        self._pending: deque[Future] = deque()

    def send(self, *request: object) -> None:
        """Queue ``request``; if it fails, a later ``wait`` raises its RunError."""
        self._pending.append(self._thread.submit(self._call, request))

    def write(self, chunks: Sequence[Chunk]) -> None:
        """Queue one chunk per run; wait while more than IN_FLIGHT_BYTES of them are queued."""
        self.send("write", list(chunks))
        self.wait(max(1, self.in_flight_bytes // _nbytes(chunks)))

    def wait(self, queued: int = 0) -> None:
        """Wait until at most ``queued`` requests are left; raise the error of one that failed (as soon
        as it has: those already done are looked at first)."""
        while self._pending and (len(self._pending) > queued or self._pending[0].done()):
            head = self._pending[0]
            if not wait_futures([head], timeout=self.stall_s).done:
                self._kill_child()
                raise RunError(
                    f"{self.shown}: the writer process took no request for {self.stall_s:g} s and was killed"
                )
            self._pending.popleft().result()

    def finish(self, *request: object) -> None:
        """Send the last request, wait for its reply, and keep the child for the next batch."""
        self.send(*request)
        self.wait()
        self._thread.shutdown()
        assert self.child is not None
        process.release(self.child)
        self.child = None

    def abort(self) -> None:
        """Have the child drop its files, then end it. What is still queued is not sent; a child that
        takes no request for ``stall_s`` is killed (its requests then fail at once)."""
        self._thread.shutdown(wait=False, cancel_futures=True)
        pending, self._pending = self._pending, deque()
        for future in pending:  # at most one runs: the rest are cancelled (wait() never counts those done)
            if not future.cancelled() and not wait_futures([future], timeout=self.stall_s).done:
                self._kill_child()
                wait_futures([future], timeout=self.stall_s)
        if self.child is not None:
            process.abort(self.child, min(self.stall_s, process.ABORT_TIMEOUT_S))
            self.child = None

    def _kill_child(self) -> None:
        assert self.child is not None
        self.child.healthy = False
        self.child.proc.kill()  # its pipes close: the thread's request fails, and abort() ends it

    def _call(self, request: tuple) -> None:
        assert self.child is not None
        try:
            self.child.call(*request)
        except process.WriterDied as exc:
            raise RunError(f"{self.shown}: the writer process {exc}") from None
        except OSError as exc:
            raise RunError(f"{self.shown}: write failed: {describe(exc)}") from None
        except RuntimeError as exc:  # not an OSError: named by the child (urvel.recorders.child)
            raise RunError(f"{self.shown}: write failed: {exc}") from None


def _nbytes(chunks: Sequence[Chunk]) -> int:
    return sum(getattr(c, name).nbytes for c in chunks for name in Chunk.__dataclass_fields__)
