"""SIGINT, SIGTERM and SIGHUP: a run stops at the next chunk boundary, with every file finished.

Inside a ``deferred`` scope a stop signal only sets a flag that the loops read between chunks, so files
are never cut mid-write; outside one (start-up, printing) the CLI raises ``Interrupted`` and prints one
line. Either way the exit code is 128 + the signal: 130 (SIGINT), 143 (SIGTERM), 129 (SIGHUP).
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager

STOP_SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n))


class Interrupted(BaseException):
    """A stop signal outside a run. Not a KeyboardInterrupt: click turns that into "Aborted!", exit 1."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def exit_code(signum: int | None) -> int:
    return 128 + (signum or signal.SIGINT)


def signal_name(signum: int) -> str:
    """``SIGKILL``; ``signal 40`` for one that has no name (the real-time signals)."""
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def raise_on_stop() -> None:
    """Make every stop signal raise Interrupted: the CLI's default, set first thing at start-up."""

    def handler(signum: int, frame: object) -> None:
        raise Interrupted(signum)

    for s in STOP_SIGNALS:
        signal.signal(s, handler)


class Stop:
    """The first stop signal of a ``deferred`` scope, and the callbacks that pass it on (to workers)."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self.forward: list[Callable[[int], None]] = []

    @property
    def hit(self) -> bool:
        return self.signum is not None

    def note(self, signum: int) -> None:
        if self.signum is None:
            self.signum = signum
        for forward in self.forward:
            forward(signum)


_active: Stop | None = None


@contextmanager
def deferred() -> Iterator[Stop]:
    """Turn stop signals into ``Stop.signum`` for the scope. A nested scope shares the outer one's Stop."""
    global _active
    if _active is not None:
        yield _active
        return
    stop = Stop()
    if threading.current_thread() is not threading.main_thread():  # no handlers off the main thread
        yield stop
        return
    previous = {s: signal.signal(s, lambda signum, frame: stop.note(signum)) for s in STOP_SIGNALS}
    _active = stop
    try:
        yield stop
    finally:
        _active = None
        for s, handler in previous.items():
            signal.signal(s, signal.SIG_DFL if handler is None else handler)


@contextmanager
def blocked() -> Iterator[None]:
    """Hold stop signals back while child processes start. The children inherit the mask, so a signal
    that comes during their start-up (imports) waits until they can handle it (``unblock``)."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def unblock() -> None:
    """Let the stop signals held back by ``blocked`` in (a child, once its handlers are installed)."""
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)
