"""run.mcap and run.rrd written by a child process, so that their Python does not share the loop's GIL.

Measured (make bench): on the writer thread, the loop and the writers' Python took turns on the GIL and
a recorded run cost 2.7–3.1× the unrecorded one; in a child process they run side by side. The child is
a plain ``python -m urvel.recorders.child`` (no fork: it inherits none of the loop's threads), started
early (``prestart``, at the CLI's launch) so that its imports (rerun: ~0.8 s) overlap the plan build,
and kept for the next batch of the same process.

Protocol, over two pipes: frames of a pickle and its arrays (urvel.recorders.frames). Each request but
``write`` gets one reply, ``(error, value)``; a ``write`` gets one only if it failed (the child then
writes no more). ``error`` is the child's OSError (errno and text kept) or a RuntimeError naming any
other exception. A child that dies (killed, crashed) closes its pipe: the parent reads end-of-file
and raises ``WriterDied``, never waits for good.
"""

from __future__ import annotations

import atexit
import os
import select
import subprocess
import sys
import tempfile
import threading
from pathlib import Path
from typing import Any

from urvel.recorders.frames import recv, send
from urvel.signals import signal_name

_F_SETPIPE_SZ = 1031  # Linux: a 1 MiB pipe, so that a chunk's frame rarely waits for the child to read
_PIPE_BYTES = 1 << 20
ABORT_TIMEOUT_S = 30.0  # an abort waits this long for the child to drop its files, then kills it


class WriterDied(Exception):
    """The child writer exited without replying; ``str`` says how (a signal, an exit code)."""


# The child's command line. Not the working folder first on its sys.path, as `python -m` would put it:
# run from the root of another urvel checkout, that checkout's package would be imported instead of
# this one (PYTHONPATH names this one). -P (Python ≥ 3.11) leaves it out; 3.10 drops it by hand.
_CHILD_MAIN = (
    ["-P", "-m", "urvel.recorders.child"]
    if sys.version_info >= (3, 11)
    else [
        "-c",
        "import runpy, sys; del sys.path[0]; runpy.run_module('urvel.recorders.child', "
        "run_name='__main__', alter_sys=True)",
    ]
)


class WriterProcess:
    """One child writer and its two pipes. ``call`` sends a request and returns the child's reply."""

    def __init__(self) -> None:
        to_child_r, self._to_child = os.pipe()
        self._from_child, from_child_w = os.pipe()
        for fd in (self._to_child, from_child_w):
            try:
                import fcntl

                fcntl.fcntl(fd, _F_SETPIPE_SZ, _PIPE_BYTES)
            except (ImportError, OSError):
                pass
        package_root = str(Path(__file__).resolve().parents[2])
        env = dict(os.environ, RUST_LOG=os.environ.get("RUST_LOG", "off"))
        env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH")) if p)
        # Its errors come back through the pipe; stderr holds only what it could not send (an import
        # that fails before it runs, an interpreter crash), kept for the one line of WriterDied.
        self._stderr = tempfile.TemporaryFile()
        try:
            self.proc = subprocess.Popen(
                [sys.executable, *_CHILD_MAIN, str(to_child_r), str(from_child_w)],
                pass_fds=(to_child_r, from_child_w),
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=self._stderr,
                env=env,
            )
        finally:
            os.close(to_child_r)
            os.close(from_child_w)
        self.healthy = True

    def call(self, *request: object, timeout_s: float | None = None) -> Any:
        """Send ``request``; return the child's value, or raise its error (OSError, RuntimeError).

        A ``write`` is not answered: this returns once it is sent, and the error of a write that failed
        is raised by a later call. So the child works through a chunk while the loop steps the next
        ones; the caller (urvel.runs.feed's thread) waits here only when the pipe is full.
        """
        try:
            if request[0] == "write":
                if select.select([self._from_child], [], [], 0)[0]:  # a write failed (or the child died)
                    self._raise(*recv(self._from_child))
                send(self._to_child, request)
                return None
            send(self._to_child, request)
            error, value = recv(self._from_child, timeout_s)
        except (BrokenPipeError, EOFError, TimeoutError):
            self.healthy = False
            raise WriterDied(self._how_it_ended()) from None
        return self._raise(error, value)

    def _raise(self, error: BaseException | None, value: Any) -> Any:
        if error is not None:
            self.healthy = False  # the child's files are in an unknown state: a new child next time
            raise error
        return value

    def _how_it_ended(self) -> str:
        try:
            code = self.proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:  # it did not answer in time: end it (it is ours)
            self.proc.kill()
            return "did not answer and was stopped"
        if code < 0:
            return f"was killed by {signal_name(-code)}"
        return f"exited with code {code}" + self._last_stderr_line()

    def _last_stderr_line(self) -> str:
        """``: <its last line on stderr>`` (a traceback's last line names the error), else nothing."""
        self._stderr.seek(0)
        lines = [
            line for line in self._stderr.read()[-4096:].decode(errors="replace").splitlines() if line.strip()
        ]
        return f": {lines[-1].strip()}" if lines else ""

    def close(self) -> None:
        """End the child: it exits on end-of-file (an idle child is killed at once: it holds no file)."""
        for fd in (self._to_child, self._from_child):
            try:
                os.close(fd)
            except OSError:
                pass
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        self._stderr.close()


_idle: list[WriterProcess] = []
_lock = threading.Lock()


def prestart() -> None:
    """Start a child writer now, unless one is idle, so that its imports overlap what comes next."""
    with _lock:
        if not _idle:
            _idle.append(WriterProcess())


def acquire() -> WriterProcess:
    """An idle child writer, or a new one."""
    with _lock:
        return _idle.pop() if _idle else WriterProcess()


def release(writer: WriterProcess) -> None:
    """Keep a healthy child for the next batch; end one that failed or died."""
    if writer.healthy and writer.proc.poll() is None:
        with _lock:
            _idle.append(writer)
    else:
        writer.close()


def abort(writer: WriterProcess, timeout_s: float = ABORT_TIMEOUT_S) -> None:
    """Have the child drop its files (waiting at most ``timeout_s``), then end it."""
    if writer.healthy:
        try:
            writer.call("abort", timeout_s=timeout_s)
        except Exception:  # noqa: BLE001 - a second error must not hide the first
            pass
    writer.healthy = False
    writer.close()


@atexit.register
def _end_idle() -> None:
    with _lock:
        while _idle:
            _idle.pop().close()
