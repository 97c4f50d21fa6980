"""Run plans to completion: the simulation feeds each run's recorders chunk by chunk.

This is the only place where the simulation meets files. Every file is written under a temp name and
renamed when complete. Ctrl-C stops at the next chunk boundary: every file is still finished and valid,
and summary.json says ``"complete": false`` with the steps recorded.
"""

from __future__ import annotations

import signal
import sys
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from urvel.plan import Plan
from urvel.recorders.base import commit, temp_path
from urvel.recorders.summary import SummaryRecorder
from urvel.scenario import dump
from urvel.simulate import Simulator, group
from urvel.streams import Chunk

SWITCH_INTERVAL_S = 0.001  # see _switch_interval


class RunError(RuntimeError):
    """A run that could not finish: I/O (a folder that cannot be written) or divergence. Exit code 1."""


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


def prepare_dir(out_dir: Path) -> None:
    """Create the run folder, or fail with a one-line RunError naming it."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        probe = temp_path(out_dir / "write-test")
        probe.write_text("")
        probe.unlink()
    except FileExistsError:
        raise RunError(f"{out_dir}: a file is in the way of the run folder") from None
    except NotADirectoryError:
        raise RunError(f"{out_dir}: a file is in the way of the run folder") from None
    except PermissionError:
        raise RunError(f"{out_dir}: permission denied") from None
    except OSError as exc:
        raise RunError(f"{out_dir}: {exc.strerror or exc}") from None


def _recorders(plan: Plan, out_dir: Path, outputs: Outputs) -> list:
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


@contextmanager
def _interruptible():
    """Turn SIGINT into a flag that the loop reads between chunks (so files are never cut mid-write)."""
    flag = {"hit": False}

    def handler(signum, frame):
        flag["hit"] = True

    try:
        previous = signal.signal(signal.SIGINT, handler)
    except ValueError:  # not the main thread: no handler, Ctrl-C behaves as usual
        yield flag
        return
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, previous)


def run_plans(
    plans: list[Plan],
    out_dirs: list[Path],
    outputs: Outputs = Outputs(),
    on_chunk: Callable[[int], None] | None = None,
) -> list[RunResult]:
    """Run every plan, stepping compatible ones together; each writes its own folder."""
    for d in out_dirs:
        prepare_dir(d)
    results: list[RunResult | None] = [None] * len(plans)
    with _interruptible() as flag, _switch_interval(SWITCH_INTERVAL_S):
        for idx in group(plans):
            batch = [plans[i] for i in idx]
            for i, r in zip(
                idx, _run_batch(batch, [out_dirs[i] for i in idx], outputs, flag, on_chunk), strict=True
            ):
                results[i] = r
            if flag["hit"]:
                break
    return [r for r in results if r is not None]


def _run_batch(plans, out_dirs, outputs, flag, on_chunk) -> list[RunResult]:
    summaries = [SummaryRecorder(p, d / "summary.json") for p, d in zip(plans, out_dirs, strict=True)]
    sinks = []
    try:
        for p, d, s in zip(plans, out_dirs, summaries, strict=True):
            sinks.append([s, *_recorders(p, d, outputs)])
    except OSError as exc:
        _abort(sinks)
        raise RunError(f"{out_dirs[len(sinks)]}: cannot write: {exc.strerror or exc}") from None
    sim = Simulator(plans)
    start = time.perf_counter()
    try:
        # The writers take a chunk on a second thread while the simulation steps the next one; at most
        # one chunk is being written at a time, so memory stays flat and errors surface a chunk later.
        with ThreadPoolExecutor(max_workers=1, thread_name_prefix="urvel-write") as writer:
            writing: Future | None = None
            for chunks in sim:
                if writing is not None:
                    writing.result()
                writing = writer.submit(_write, sinks, chunks)
                if on_chunk is not None:
                    on_chunk(len(chunks[0]))
                if flag["hit"]:
                    break
            if writing is not None:
                writing.result()
    except OSError as exc:
        _abort(sinks)
        raise RunError(f"{out_dirs[0]}: write failed: {exc.strerror or exc}") from None
    except BaseException:
        _abort(sinks)
        raise
    wall = time.perf_counter() - start
    finals = sim.final or [None] * len(plans)
    results = []
    for p, d, run_sinks, s, final in zip(plans, out_dirs, sinks, summaries, finals, strict=True):
        s.wall_time_s = wall / len(plans)
        for sink in run_sinks[1:]:
            sink.close(final)
        write_scenario(p, d / "scenario.yaml")
        s.close(final)
        results.append(RunResult(p, d, s.result(final), final is None))
    return results


def _write(sinks: list[list], chunks: list[Chunk]) -> None:
    for run_sinks, chunk in zip(sinks, chunks, strict=True):
        for sink in run_sinks:
            sink.write(chunk)


def _abort(sinks: list[list]) -> None:
    for run_sinks in sinks:
        for sink in run_sinks:
            sink.abort()


def write_scenario(plan: Plan, path: Path) -> None:
    tmp = temp_path(path)
    tmp.write_text(dump(plan.scenario))
    commit(tmp, path)
