"""A FIFO that a writer we cannot get errors from (the Rerun SDK's file sink) writes into, copied to
the real file by a thread of ours.

When a write of its own file fails (a full disk), the Rerun SDK 0.41 logs dozens of lines and then
either raises an opaque RuntimeError on flush or hangs for good in ``save``/``disconnect``. Through the
FIFO it never sees an error: the thread keeps the first OSError (with its errno), drains the rest, and
``check``/``close`` raise it. The bytes are the ones the SDK would have written to the file.
"""

from __future__ import annotations

import errno
import os
import threading
from pathlib import Path

_BLOCK = 1 << 20
_F_SETPIPE_SZ = 1031  # Linux: a 1 MiB pipe, so the SDK's thread rarely waits for ours


class PipedFile:
    """``fifo`` is the name to give the SDK; the bytes it writes end up in ``path``."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.fifo = self.path.with_name(self.path.name + ".fifo")
        self.error: OSError | None = None
        self._out = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        try:
            os.mkfifo(self.fifo, 0o600)
            # Ours are opened first and without blocking; keeping a write end open until close() means
            # the copy sees end-of-file only once the SDK's end is closed too, whenever it opens it.
            self._in = os.open(self.fifo, os.O_RDONLY | os.O_NONBLOCK)
            self._hold = os.open(self.fifo, os.O_WRONLY)
        except OSError:
            os.close(self._out)
            self.fifo.unlink(missing_ok=True)
            raise
        os.set_blocking(self._in, True)
        try:
            import fcntl

            fcntl.fcntl(self._in, _F_SETPIPE_SZ, _BLOCK)
        except (ImportError, OSError):
            pass
        self._thread = threading.Thread(target=self._copy, name="urvel-rrd-copy", daemon=True)
        self._thread.start()

    def _copy(self) -> None:
        """Move the FIFO's bytes into the file until the SDK's end closes: by splice(2) where the kernel
        has it (no copy through this process: a read and a write of each MiB cost the writer process
        ~40 ms of CPU a run, two thirds of it page faults), else by read and write. After a failed write
        the rest is read and dropped: the SDK must never block or fail."""
        splice = getattr(os, "splice", None)  # Linux
        while True:
            if splice is not None and self.error is None:
                try:
                    if not splice(self._in, self._out, _BLOCK):
                        break
                    continue
                except OSError as exc:
                    if exc.errno not in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP):
                        self.error = exc
                        continue
                    splice = None  # this file system takes no splice: nothing was moved, copy instead
            data = os.read(self._in, _BLOCK)
            if not data:
                break
            view = memoryview(data)
            while self.error is None and view:
                try:
                    view = view[os.write(self._out, view) :]
                except OSError as exc:
                    self.error = exc
        os.close(self._in)

    def check(self) -> None:
        """Raise the copy's OSError, if a write has failed."""
        if self.error is not None:
            raise self.error

    def close(self) -> None:
        """Call once the SDK has closed its end: wait for the last bytes, then raise any write error."""
        self._finish()
        self.check()

    def abort(self) -> None:
        self._finish()
        self.path.unlink(missing_ok=True)

    def _finish(self) -> None:
        if self._hold >= 0:
            os.close(self._hold)
            self._hold = -1
            self._thread.join()
            self.fifo.unlink(missing_ok=True)
            try:
                os.close(self._out)
            except OSError as exc:
                self.error = self.error or exc
