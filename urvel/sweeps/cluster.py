"""Where a sweep's batches run: a Dask cluster of this machine, or one that is already running.

- ``--jobs N`` (N > 1): a ``distributed.LocalCluster`` of N single-threaded worker processes. Dask's
  nanny gives each one BLAS thread (``distributed.nanny.pre-spawn-environ`` sets OMP, MKL and OpenBLAS
  to 1: their spinning threads made two workers on two cores 1.6× slower per step) and its workers exit
  as soon as their parent's pipe closes, so none outlives a ``kill -9`` of urvel. The workers ignore
  SIGINT and SIGHUP (a Ctrl-C in the terminal reaches the whole process group): urvel stops them
  itself, between chunks (urvel.sweeps.batches.note_stop), so that their folders stay whole.
- ``--scheduler tcp://HOST:PORT`` (or ``DASK_SCHEDULER_ADDRESS``): an existing ``dask scheduler`` and
  its ``dask worker``s. Every worker must run the same urvel and numpy versions as this process, or the
  sweep is refused; each batch checks again, for workers that join later.
"""

from __future__ import annotations

import logging
import os
import signal
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from typing import Any

from urvel import signals
from urvel.errors import RunError
from urvel.sweeps.batches import version_mismatch, versions

PROBE_TIMEOUT_S = 5  # a TCP connect first: a refused or unroutable address fails fast, in one line
CONNECT_TIMEOUT_S = 10
WORKERS_TIMEOUT_S = 30  # a scheduler without any worker


def scheduler_address(option: str | None) -> str | None:
    """``--scheduler``, else ``DASK_SCHEDULER_ADDRESS``, else None (run on this machine)."""
    return option or os.environ.get("DASK_SCHEDULER_ADDRESS") or None


def _ignore_terminal_signals() -> None:
    """Run in each local worker process: its parent, urvel, decides when it stops. The workers were
    started with the stop signals held back (local_client); SIGTERM, which their nanny uses to stop
    them, is let in again here."""
    for s in (signal.SIGINT, getattr(signal, "SIGHUP", None)):
        if s is not None:
            signal.signal(s, signal.SIG_IGN)
    signals.unblock()


def _local_worker_signals() -> Any:
    """A worker plugin that sets ``_ignore_terminal_signals`` on every local worker, restarted ones too."""
    from distributed import WorkerPlugin

    class LocalWorkerSignals(WorkerPlugin):
        name = "urvel-local-worker-signals"

        def setup(self, worker: Any) -> None:
            with suppress(ValueError):  # called in the worker's main thread, which runs its event loop
                _ignore_terminal_signals()

    return LocalWorkerSignals()


def _quiet() -> None:
    # distributed logs worker deaths, reconnections and shutdown to stderr; urvel reports in one line
    logging.getLogger("distributed").setLevel(logging.CRITICAL)


@contextmanager
def local_client(workers: int) -> Iterator[Any]:
    """A LocalCluster of ``workers`` single-threaded processes, and its Client; both closed on exit."""
    from distributed import Client, LocalCluster

    _quiet()
    with signals.blocked():  # a Ctrl-C during start-up waits until the cluster can be closed cleanly
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=logging.CRITICAL,
            memory_limit=None,
        )
    try:
        client = Client(cluster, set_as_default=False)
        try:
            client.register_plugin(_local_worker_signals())
            yield client
        finally:
            with suppress(Exception):
                client.close()
    finally:
        with suppress(Exception):
            cluster.close()


@contextmanager
def remote_client(address: str) -> Iterator[Any]:
    """A Client of the scheduler at ``address``, once its workers are known to match this urvel."""
    from distributed import Client

    _quiet()
    try:
        _probe(address)
        client = Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
    except Exception as exc:  # refused, timed out, not an address, or not a Dask scheduler at all
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise RunError(f"cannot reach the Dask scheduler at {address}: {reason}") from None
    try:
        try:
            client.wait_for_workers(1, timeout=WORKERS_TIMEOUT_S)
        except (OSError, TimeoutError):
            raise RunError(f"the Dask scheduler at {address} has no workers") from None
        check_versions(client.run(versions))
        yield client
    finally:
        with suppress(Exception):
            client.close()


def _probe(address: str) -> None:
    """Open and close a TCP connection to a ``tcp://`` scheduler (Dask itself retries until its timeout)."""
    import socket

    from distributed.comm import parse_address, parse_host_port

    scheme, location = parse_address(address)
    if scheme == "tcp":
        with socket.create_connection(parse_host_port(location), timeout=PROBE_TIMEOUT_S):
            pass


def check_versions(found: dict[str, dict[str, str]]) -> None:
    """Refuse the sweep (RunError) if any worker's ``versions()`` differs from this process's."""
    expected = versions()
    for address, theirs in sorted(found.items()):
        mismatch = version_mismatch(expected, theirs, address)
        if mismatch:
            raise RunError(mismatch)


def worker_threads(client: Any) -> int:
    """How many batches the cluster runs at once."""
    return max(1, sum(client.nthreads().values()))
