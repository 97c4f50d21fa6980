"""Run plans to completion: the simulation feeds each run's recorders chunk by chunk.

This is the only place where the simulation meets files. Each run folder is built whole in a hidden
sibling and swapped in once complete, under a lock (urvel.runs.folders): it holds the old run or the new
one, never a mix, and never a partial file. A stop signal (SIGINT, SIGTERM, SIGHUP; urvel.signals)
stops at the next chunk boundary: every file is still finished and valid, and summary.json says
``"complete": false`` with the steps recorded (or true, if every step had run by then).

A user's law (``law``, urvel.control.user) that fails at step k ends its batch in the same way, with
steps 0 … k−1 recorded, and then raises RunError ``FILE.py:FUNCTION: step k: what was wrong``.

Python's GIL switch interval is left at its default (5 ms). A run used to set 1 ms, which helped while
the writers were a thread of this process; with the child writer it made a recorded run 5–8 % slower
(interleaved medians of 6 and 8), and the unrecorded run and a 32-run sweep no faster.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path

from urvel import signals
from urvel.control.user import LawFailed, UserLaw
from urvel.errors import RunError
from urvel.plan import Plan
from urvel.runs.folders import RunFolder, claimed
from urvel.runs.sinks import Outputs, Sinks, write_scenario
from urvel.simulate import Simulator, group
from urvel.streams import Final

__all__ = ["Outputs", "RunError", "RunResult", "run_plans", "write_scenario"]


@dataclass
class RunResult:
    plan: Plan
    out_dir: Path
    summary: dict
    interrupted: bool
    failure: LawFailed | None = None  # the user law's, where it ended the run


def run_plans(
    plans: list[Plan],
    out_dirs: list[Path],
    outputs: Outputs = Outputs(),
    on_chunk: Callable[[int], None] | None = None,
    stop: signals.Stop | None = None,
    law: UserLaw | None = None,
) -> list[RunResult]:
    """Run every plan, stepping compatible ones together; each writes its own folder.

    After a stop signal the batch being run finishes its chunk and is written; later batches are not
    run (and their folders are left as they were). A signal before any batch ran raises
    signals.Interrupted, with nothing written. ``stop``: a Stop to obey instead of the signals (a Dask
    worker's thread, where no signal handler can be installed; urvel.sweeps.batches). ``law``: a user's
    law in place of the built-in one (loaded here: ScenarioError if it cannot be).
    """
    function = None if law is None else law.load()
    results: list[RunResult | None] = [None] * len(plans)
    scope = signals.deferred() if stop is None else nullcontext(stop)
    with scope as stop:
        for idx in group(plans):
            if stop.hit:
                break
            with claimed([out_dirs[i] for i in idx]) as runs:
                batch = _run_batch([plans[i] for i in idx], runs, outputs, stop, on_chunk, function)
                if law is not None:
                    _raise_failure(law, runs, batch)
            for i, r in zip(idx, batch, strict=True):
                results[i] = r
        if stop.signum is not None and all(r is None for r in results):
            raise signals.Interrupted(stop.signum)
    return [r for r in results if r is not None]


def _raise_failure(law: UserLaw, runs: list[RunFolder], batch: list[RunResult]) -> None:
    """After a batch whose user law failed (its folders written, incomplete): the RunError."""
    failure = batch[0].failure if batch else None
    if failure is not None:
        where = f" (run {runs[failure.run].shown})" if len(runs) > 1 else ""
        raise RunError(failure.line(law) + where)


def _run_batch(
    plans: list[Plan], runs: list[RunFolder], outputs: Outputs, stop: signals.Stop, on_chunk, law=None
) -> list[RunResult]:
    sim = Simulator(plans, law=law)  # first: a Simulator that fails leaves no child writer behind
    sinks = Sinks(plans, runs, outputs)
    steps = iter(sim)
    start = time.perf_counter()
    try:
        for chunks in steps:
            sinks.write(chunks)
            if on_chunk is not None:
                on_chunk(len(chunks[0]))
            if stop.hit:
                break
        if stop.hit and sim.steps_done == plans[0].n_steps:
            for _ in steps:  # every step ran: let the loop end, so that the runs are complete
                pass
        finals: Sequence[Final | None] = sim.final or [None] * len(plans)
        summaries = sinks.close(plans, finals, time.perf_counter() - start)
    except BaseException:
        sinks.abort()
        raise
    for r in runs:
        r.commit()
    return [
        RunResult(p, r.shown, s, final is None, sim.failure)
        for p, r, s, final in zip(plans, runs, summaries, finals, strict=True)
    ]
