"""Run plans to completion: the simulation feeds each run's recorders chunk by chunk.

This is the only place where the simulation meets files. Each run folder is built whole in a hidden
sibling and swapped in once complete, under a lock (urvel.runs.folders): it holds the old run or the new
one, never a mix, and never a partial file. A stop signal (SIGINT, SIGTERM, SIGHUP; urvel.signals)
stops at the next chunk boundary: every file is still finished and valid, and summary.json says
``"complete": false`` with the steps recorded (or true, if every step had run by then).
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import contextmanager, nullcontext, suppress
from dataclasses import dataclass
from pathlib import Path

from urvel import signals
from urvel.atomic import write_text_atomic
from urvel.errors import RunError
from urvel.plan import Plan
from urvel.recorders.summary import SummaryRecorder
from urvel.runs.folders import RunFolder, claimed, describe
from urvel.scenario import dump
from urvel.simulate import Simulator, group
from urvel.streams import Chunk, Final

__all__ = ["Outputs", "RunError", "RunResult", "run_plans", "write_scenario"]

SWITCH_INTERVAL_S = 0.001  # see _switch_interval


@dataclass(frozen=True)
class Outputs:
    """Which files a run writes."""

    mcap: bool = True
    rrd: bool = True


@dataclass
class RunResult:
    plan: Plan
    out_dir: Path
    summary: dict
    interrupted: bool


def _recorders(plan: Plan, out_dir: Path, outputs: Outputs) -> list:
    # The Rerun SDK logs to stderr by itself (dozens of lines for one failed write): off, unless asked
    # for. Read once, when rerun is first imported.
    os.environ.setdefault("RUST_LOG", "off")
    from urvel.recorders.series import SeriesRecorder  # series.npz: the decimated curves for figures

    recs: list = [SeriesRecorder(plan, out_dir / "series.npz")]
    if outputs.mcap:
        from urvel.recorders.mcap import McapRecorder

        recs.append(McapRecorder(plan, out_dir / "run.mcap"))
    if outputs.rrd:
        from urvel.recorders.rerun import RerunRecorder

        recs.append(RerunRecorder(plan, out_dir / "run.rrd"))
    return recs


@contextmanager
def _switch_interval(seconds: float):
    """Python's GIL hand-over interval, for the duration of a run.

    Three threads share the GIL here (stepping, monitoring, writing), and each holds it only in short
    stretches. With the default 5 ms, a thread that wants it back can wait a whole interval while the
    others run Python code; at 1 ms a recorded run took 15 % less time (measured, make bench).
    """
    old = sys.getswitchinterval()
    sys.setswitchinterval(seconds)
    try:
        yield
    finally:
        sys.setswitchinterval(old)


def run_plans(
    plans: list[Plan],
    out_dirs: list[Path],
    outputs: Outputs = Outputs(),
    on_chunk: Callable[[int], None] | None = None,
    stop: signals.Stop | None = None,
) -> list[RunResult]:
    """Run every plan, stepping compatible ones together; each writes its own folder.

    After a stop signal the batch being run finishes its chunk and is written; later batches are not
    run (and their folders are left as they were). A signal before any batch ran raises
    signals.Interrupted, with nothing written. ``stop``: a Stop to obey instead of the signals (a Dask
    worker's thread, where no signal handler can be installed; urvel.sweeps.batches).
    """
    results: list[RunResult | None] = [None] * len(plans)
    scope = signals.deferred() if stop is None else nullcontext(stop)
    with scope as stop, _switch_interval(SWITCH_INTERVAL_S):
        for idx in group(plans):
            if stop.hit:
                break
            with claimed([out_dirs[i] for i in idx]) as runs:
                batch = _run_batch([plans[i] for i in idx], runs, outputs, stop, on_chunk)
            for i, r in zip(idx, batch, strict=True):
                results[i] = r
        if stop.signum is not None and all(r is None for r in results):
            raise signals.Interrupted(stop.signum)
    return [r for r in results if r is not None]


def _run_batch(
    plans: list[Plan], runs: list[RunFolder], outputs: Outputs, stop: signals.Stop, on_chunk
) -> list[RunResult]:
    summaries = [SummaryRecorder(p, r.tmp / "summary.json") for p, r in zip(plans, runs, strict=True)]
    sinks: list[list] = []
    try:
        for p, r, s in zip(plans, runs, summaries, strict=True):
            sinks.append([s, *_recorders(p, r.tmp, outputs)])
    except OSError as exc:
        _abort(sinks)
        raise RunError(f"{runs[len(sinks)].shown}: cannot write: {describe(exc)}") from None
    sim = Simulator(plans)
    steps = iter(sim)
    start = time.perf_counter()
    try:
        # The writers take a chunk on a second thread while the simulation steps the next one; at most
        # one chunk is being written at a time, so memory stays flat and errors surface a chunk later.
        with ThreadPoolExecutor(max_workers=1, thread_name_prefix="urvel-write") as writer:
            writing: Future | None = None
            for chunks in steps:
                if writing is not None:
                    writing.result()
                writing = writer.submit(_write, sinks, chunks)
                if on_chunk is not None:
                    on_chunk(len(chunks[0]))
                if stop.hit:
                    break
            if stop.hit and sim.steps_done == plans[0].n_steps:
                for _ in steps:  # every step ran: let the loop end, so that the runs are complete
                    pass
            if writing is not None:
                writing.result()
        wall = time.perf_counter() - start
        finals: Sequence[Final | None] = sim.final or [None] * len(plans)
        results = []
        for p, r, run_sinks, s, final in zip(plans, runs, sinks, summaries, finals, strict=True):
            s.wall_time_s = wall / len(plans)
            for sink in run_sinks[1:]:
                sink.close(final)
            write_scenario(p, r.tmp / "scenario.yaml")
            s.close(final)
            results.append(RunResult(p, r.shown, s.result(final), final is None))
    except OSError as exc:
        _abort(sinks)
        raise RunError(f"{runs[0].shown}: write failed: {describe(exc)}") from None
    except BaseException:
        _abort(sinks)
        raise
    for r in runs:
        r.commit()
    return results


def _write(sinks: list[list], chunks: list[Chunk]) -> None:
    for run_sinks, chunk in zip(sinks, chunks, strict=True):
        for sink in run_sinks:
            sink.write(chunk)


def _abort(sinks: list[list]) -> None:
    """Close every writer's file; their temp folder is removed after (urvel.runs.folders)."""
    for run_sinks in sinks:
        for sink in run_sinks:
            with suppress(Exception):  # a second error (the same full disk) must not hide the first
                sink.abort()


def write_scenario(plan: Plan, path: Path) -> None:
    write_text_atomic(path, dump(plan.scenario))
