"""Running a sweep into its folder: a folder belongs to one sweep, and only that sweep's variants change.

The sweep folder holds ``.urvel-sweep.json`` (urvel.sweeps.manifest): the axes of the sweep that owns
it, the variant folders it wrote, and those it finished. A sweep of other axes into it is refused (one
line, exit 1; the folder stays as it was, and ``urvel report`` still reads it). A sweep of the same axes
replaces the variants it runs and, once it has completed, removes the ones it no longer has; an
interrupted or failed sweep removes none. ``resume`` runs only the variants it has not finished.
Nothing else in the folder is touched, and a folder holding anything but a sweep's files is refused.
Each variant folder is written as a whole, under its own lock (urvel.runs.folders).

Where the batches run (urvel.sweeps.cluster): in this process for one job, else on a Dask cluster, of
this machine or at a scheduler's address. With recording, the workers write the run folders into the
sweep folder themselves, which must then be on a file system they share.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Callable
from contextlib import nullcontext, suppress
from pathlib import Path
from typing import TYPE_CHECKING, Any

from urvel import signals
from urvel.errors import RunError
from urvel.runs.folders import (
    FolderLock,
    check_replaceable,
    clean_folder,
    describe,
    hidden,
    make_parents,
    remove_empty,
)
from urvel.runs.runner import Outputs
from urvel.sweeps.batches import Outcome, batches
from urvel.sweeps.cluster import local_client, remote_client, scheduler_address, worker_threads
from urvel.sweeps.execute import run_here, run_on
from urvel.sweeps.manifest import (
    MANIFEST,
    SWEEP_FILES,
    fingerprint,
    finished,
    is_run_folder,
    read_owner,
    write_manifest,
)

if TYPE_CHECKING:
    from urvel.sweeps.variants import Sweep, Variant

__all__ = ["MANIFEST", "SWEEP_FILES", "remove_stale", "run_sweep"]

OnRows = Callable[[list[tuple["Variant", dict]]], None]


def remove_stale(folder: Path, labels: list[str]) -> tuple[list[str], list[str]]:
    """Remove these variant folders of this sweep, each under its lock; returns (removed, kept)."""
    removed, kept = [], []
    for label in labels:
        path = folder / label
        if not os.path.lexists(path):
            removed.append(label)
            continue
        lock = FolderLock(path)
        try:
            if not is_run_folder(path) or not lock.try_acquire():
                kept.append(label)  # no longer a urvel run folder, or in use
                continue
            aside = hidden(path, f"tmp-{os.getpid()}")  # a kill mid-way leaves a leftover, not half a run
            os.rename(path, aside)
            shutil.rmtree(aside, ignore_errors=True)
            removed.append(label)
        except OSError:
            kept.append(label)
        finally:
            lock.release()
    return removed, kept


def local_workers(jobs: int | None) -> int:
    """The local Dask workers that ``--jobs`` asks for (default: the cores); 1 runs the variants here."""
    return max(1, jobs or os.cpu_count() or 1)


def run_sweep(
    sweep: Sweep,
    out_dir: Path,
    outputs: Outputs = Outputs(mcap=False, rrd=False),
    jobs: int | None = None,
    progress: bool = True,
    scheduler: str | None = None,
    resume: bool = False,
    on_rows: OnRows | None = None,
) -> bool:
    """Run every variant into ``out_dir/<label>/``; returns True if interrupted (a stop signal).

    ``on_rows`` gets every finished variant with its summary each time a batch ends (sweep.csv).
    """
    from rich.console import Console

    shown, folder = Path(out_dir), Path(os.path.realpath(out_dir))
    labels = [v.label for v in sweep.variants]
    axes = [a.name for a in sweep.axes]
    print_ = fingerprint(sweep, outputs)
    address = scheduler_address(scheduler)
    # connect first: a scheduler that cannot be reached, or whose workers differ, leaves nothing written
    remote = remote_client(address) if address is not None else nullcontext(None)
    with remote as client, signals.deferred():
        made = make_parents(folder, shown)
        lock = FolderLock(folder, shown)
        try:
            lock.acquire()
            skipped = finished(folder, shown, sweep, print_) if resume else []
            owner = read_owner(folder, shown)
            if owner is not None and owner[0] != axes:
                raise RunError(
                    f"{shown}: holds a sweep of {','.join(owner[0])}: a sweep of {','.join(axes)} "
                    "needs another --out"
                )
            for label in labels:
                check_replaceable(folder / label, shown / label)
            clean_folder(folder)
            owned = list(dict.fromkeys([*(owner[1] if owner else []), *labels]))
            write_manifest(folder, sweep, owned, print_, skipped)
        except BaseException as exc:
            lock.release()
            remove_empty(made)
            if isinstance(exc, OSError):
                raise RunError(f"{shown}: cannot write: {describe(exc)}") from None
            raise
        try:
            if resume:
                Console(stderr=True).print(
                    f"resuming {shown}: skipped {len(skipped)} finished variant(s), "
                    f"running {len(labels) - len(skipped)}",
                    highlight=False,
                )
            progress_ = _Progress(sweep, folder, owned, print_, skipped, on_rows)
            interrupted = _run(
                sweep, [shown / label for label in labels], outputs, jobs, client, progress_, progress
            )
            if not interrupted:
                removed, kept = remove_stale(folder, [v for v in owned if v not in labels])
                with suppress(OSError):
                    write_manifest(folder, sweep, [*labels, *kept], print_, progress_.done)
                if removed and progress:
                    Console(stderr=True).print(
                        f"removed {len(removed)} variant folder(s) of an earlier sweep: {', '.join(removed)}"
                    )
        finally:
            lock.release()
    return interrupted


class _Progress:
    """What the finished batches have given: the manifest's done list, and the rows for sweep.csv."""

    def __init__(
        self, sweep: Sweep, folder: Path, owned: list[str], print_: str, skipped: list[str], on_rows
    ):
        self.sweep, self.folder, self.owned, self.print_, self.on_rows = sweep, folder, owned, print_, on_rows
        self.done = list(skipped)
        index = {v.label: i for i, v in enumerate(sweep.variants)}
        self.skipped = {index[label] for label in skipped}
        self.summaries = {
            i: json.loads((folder / label / "summary.json").read_text())
            for label, i in ((label, index[label]) for label in skipped)
        }
        self.advance: Callable[[int], None] = lambda n: None

    def on_batch(self, batch: list[int], outcomes: list[Outcome]) -> None:
        for o in outcomes:
            self.summaries[o.index] = o.summary
            if o.complete:
                self.done.append(self.sweep.variants[o.index].label)
        try:
            write_manifest(self.folder, self.sweep, self.owned, self.print_, self.done)
        except OSError as exc:
            raise RunError(f"{self.folder / MANIFEST}: cannot write: {describe(exc)}") from None
        if self.on_rows is not None:
            self.on_rows([(self.sweep.variants[i], self.summaries[i]) for i in sorted(self.summaries)])
        self.advance(len(outcomes))


def _run(
    sweep: Sweep,
    out_dirs: list[Path],
    outputs: Outputs,
    jobs: int | None,
    client: Any,
    state: _Progress,
    progress: bool,
) -> bool:
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    todo = [i for i in range(len(sweep.variants)) if i not in state.skipped]
    if not todo:
        return False
    plans = [sweep.variants[i].plan for i in todo]
    bar = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.completed:.0f}/{task.total:.0f} variants"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=Console(stderr=True),
        disable=not progress,
    )

    def start(where: str) -> None:
        task = bar.add_task(
            f"sweep {sweep.kind} ({where})", total=len(sweep.variants), completed=len(state.skipped)
        )
        state.advance = lambda n: bar.advance(task, n)

    with bar:
        if client is not None:  # --scheduler: the workers share no file system unless they record
            workers = worker_threads(client)
            parts = [[todo[k] for k in part] for part in batches(plans, outputs, workers)]
            start(f"{workers} Dask worker thread(s) at {client.scheduler.address}")
            ship = not (outputs.mcap or outputs.rrd)
            return run_on(client, sweep, parts, out_dirs, outputs, state.on_batch, ship)
        jobs = local_workers(jobs)
        parts = [[todo[k] for k in part] for part in batches(plans, outputs, jobs)]
        workers = min(jobs, len(parts))
        if workers == 1:
            start("in-process")
            return run_here(sweep, parts, out_dirs, outputs, state.on_batch)
        with local_client(workers) as client:
            start(f"{workers} local Dask worker(s)")
            return run_on(client, sweep, parts, out_dirs, outputs, state.on_batch, ship=False)
