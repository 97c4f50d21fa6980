"""Sweep worker processes: the batches split across them, and none outlives the sweep.

Workers are spawned (fresh interpreters, one BLAS thread each) with the stop signals held back until
their handlers are in place (urvel.signals.blocked), so a Ctrl-C during their start-up is not lost and
prints no traceback. The parent passes SIGINT, SIGTERM and SIGHUP on to them and waits while they finish
their chunk and write their folders. If the parent dies (kill -9) the kernel kills them (Linux
PR_SET_PDEATHSIG); elsewhere they stop at their next chunk, once their parent process has changed.
"""

from __future__ import annotations

import ctypes
import multiprocessing as mp
import os
import queue as queue_lib
import signal
import sys
from collections.abc import Callable
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from urvel import signals
from urvel.errors import RunError
from urvel.plan import Plan, build_plan
from urvel.runs.runner import Outputs, run_plans
from urvel.scenario import validate
from urvel.simulate import group

if TYPE_CHECKING:
    from urvel.sweeps.variants import Sweep

_PR_SET_PDEATHSIG = 1


def shares(plans: list[Plan], jobs: int) -> list[list[int]]:
    """Split the plans across ``jobs`` workers: each compatible group is cut into near-equal slices."""
    out: list[list[int]] = [[] for _ in range(jobs)]
    for idx in group(plans):
        for w, part in enumerate(np.array_split(np.asarray(idx), min(jobs, len(idx)))):
            out[w].extend(int(i) for i in part)
    return [s for s in out if s]


def run_share(
    plans: list[Plan], out_dirs: list[Path], outputs: Outputs, advance: Callable[[float], None]
) -> bool:
    """Run plans batch by batch; ``advance`` gets progress in variants. Returns True if interrupted."""
    for idx in group(plans):
        batch = [plans[i] for i in idx]
        n_steps = batch[0].n_steps

        def on_chunk(n: int, size: int = len(batch), n_steps: int = n_steps) -> None:
            advance(n * size / n_steps)

        try:
            results = run_plans(batch, [out_dirs[i] for i in idx], outputs, on_chunk=on_chunk)
        except signals.Interrupted:  # stopped between two batches
            return True
        if len(results) < len(batch) or any(r.interrupted for r in results):
            return True
    return False


def _die_with_parent(parent_pid: int) -> None:
    if sys.platform.startswith("linux"):
        with suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent_pid:  # it died before prctl took effect
        raise SystemExit(1)


def _worker(
    parent_pid: int, file: str, base_dir: Path, items: list[tuple[dict, Path]], outputs: Outputs, q: Any
) -> None:
    """A worker process: rebuild its plans from the validated mappings and run them batch by batch."""
    _die_with_parent(parent_pid)
    with signals.deferred() as stop:
        signals.unblock()  # the signals held back during start-up arrive now, as a Stop

        def advance(x: float) -> None:
            if os.getppid() != parent_pid:  # orphaned, where there is no PR_SET_PDEATHSIG
                stop.note(signal.SIGTERM)
            else:
                q.put(("progress", x))

        try:
            plans = [build_plan(validate(data, file), file, base_dir) for data, _ in items]
            interrupted = run_share(plans, [d for _, d in items], outputs, advance)
            q.put(("done", (interrupted, stop.signum)))
        except RunError as exc:
            q.put(("error", str(exc)))
        except BaseException as exc:  # report it to the parent instead of dying silently
            q.put(("error", f"{type(exc).__name__}: {exc}"))


# One BLAS thread per worker: OpenBLAS's own threads spin while they wait, and two workers with two
# threads each on two cores ran 1.6× slower per step than one worker alone (measured).
_SINGLE_THREADED = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


@contextmanager
def _environment(values: dict[str, str]):
    saved = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _tell(workers: list, signum: int) -> None:
    for w in workers:
        if w.pid is not None and w.exitcode is None:
            with suppress(ProcessLookupError):
                os.kill(w.pid, signum)


def _died(workers: list) -> str:
    killed = [w.exitcode for w in workers if w.exitcode is not None and w.exitcode < 0]
    if killed:
        return f"a sweep worker process was killed (signal {-killed[0]})"
    return (
        "a sweep worker process died (a script that calls run_sweep must guard its entry point with "
        "`if __name__ == '__main__':`)"
    )


def run_parallel(sweep: Sweep, parts: list[list[int]], out_dirs: list[Path], outputs, bar, desc) -> bool:
    """Run each part in its own worker process; returns True if interrupted."""
    # spawn, not fork: a fresh interpreter reads the thread settings above when it loads numpy
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    items = [[(sweep.variants[i].data, out_dirs[i]) for i in part] for part in parts]
    args = (os.getpid(), sweep.file, sweep.base_dir)
    workers = [ctx.Process(target=_worker, args=(*args, it, outputs, q), daemon=True) for it in items]
    errors, interrupted, finished = [], False, 0
    with signals.deferred() as stop:
        forward = lambda signum: _tell(workers, signum)  # noqa: E731
        stop.forward.append(forward)
        try:
            with _environment(_SINGLE_THREADED), signals.blocked():
                for w in workers:
                    w.start()
            with bar:
                task = bar.add_task(desc, total=len(sweep.variants))
                while finished < len(workers):
                    try:
                        kind, payload = q.get(timeout=0.2)
                    except queue_lib.Empty:
                        if not any(w.is_alive() for w in workers) and q.empty():
                            errors.append(_died(workers))
                            break
                        continue
                    if kind == "progress":
                        bar.advance(task, payload)
                        continue
                    finished += 1
                    if kind == "error":
                        errors.append(payload)
                        continue
                    stopped, signum = payload
                    interrupted |= stopped
                    if signum is not None and not stop.hit:  # a worker was told to stop: so is the sweep
                        stop.note(signum)
            while any(w.is_alive() for w in workers):  # keep the queue drained so no worker blocks on exit
                with suppress(queue_lib.Empty):
                    q.get(timeout=0.1)
            for w in workers:
                w.join()
        finally:
            stop.forward.remove(forward)  # their pids may be reused once they are reaped
    if errors:
        raise RunError(errors[0])
    return interrupted
