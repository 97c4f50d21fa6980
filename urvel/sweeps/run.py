"""Running a sweep into its folder: a folder belongs to one sweep, and only that sweep's variants change.

The sweep folder holds ``.urvel-sweep.json``: the axes of the sweep that owns it and the variant folders
it wrote. A sweep of other axes into it is refused (one line, exit 1; the folder stays as it was, and
``urvel report`` still reads it). A sweep of the same axes replaces the variants it runs and, once it
has completed, removes the ones it no longer has; an interrupted or failed sweep removes none. Nothing
else in the folder is touched, and a folder holding anything but a sweep's files is refused. Each
variant folder is written as a whole, under its own lock (urvel.runs.folders).
"""

from __future__ import annotations

import json
import os
import shutil
from contextlib import suppress
from pathlib import Path
from typing import TYPE_CHECKING

from urvel import signals
from urvel.atomic import temp_path, write_text_atomic
from urvel.errors import RunError
from urvel.runs.folders import (
    FolderLock,
    check_replaceable,
    clean_folder,
    describe,
    hidden,
    is_urvel_name,
    make_parents,
    remove_empty,
)
from urvel.runs.runner import Outputs
from urvel.sweeps.pool import run_parallel, run_share, shares

if TYPE_CHECKING:
    from urvel.sweeps.variants import Sweep

MANIFEST = ".urvel-sweep.json"
# the manifest and its temp name (and the one older urvel versions used)
SWEEP_FILES = frozenset(
    {"sweep.csv", "report.md", "figures", MANIFEST, temp_path(Path(MANIFEST)).name, f"{MANIFEST}.tmp"}
)


def _is_run_folder(path: Path) -> bool:
    try:
        check_replaceable(path)
    except RunError:
        return False
    return path.is_dir()


def read_owner(folder: Path, shown: Path) -> tuple[list[str], list[str]] | None:
    """The (axes, variant folders) of the sweep that wrote ``folder``; None if it is absent or empty."""
    if not os.path.lexists(folder):
        return None
    if not folder.is_dir():
        raise RunError(f"{shown}: a file is in the way of the sweep folder")
    names = sorted(n for n in os.listdir(folder) if not is_urvel_name(n))
    if MANIFEST in names:
        try:
            data = json.loads((folder / MANIFEST).read_text())
            return [str(a) for a in data["axes"]], [str(v) for v in data["variants"]]
        except (OSError, ValueError, KeyError, TypeError):
            raise RunError(f"{shown}: {MANIFEST} cannot be read: choose another --out") from None
    if not names:
        return None
    # A sweep folder of urvel 0.1 has no manifest: its variant folders name the axes.
    variants = [n for n in names if "=" in n and _is_run_folder(folder / n)]
    other = [n for n in names if n not in variants and n not in SWEEP_FILES]
    if other or not variants:
        raise RunError(
            f"{shown}: not a urvel sweep folder (it holds {(other or names)[0]}): choose another --out"
        )
    axes = {tuple(part.split("=", 1)[0] for part in v.split(",")) for v in variants}
    if len(axes) > 1:
        raise RunError(f"{shown}: holds the variants of different sweeps: choose another --out")
    return list(axes.pop()), variants


def write_manifest(folder: Path, sweep: Sweep, variants: list[str]) -> None:
    data = {"scenario": sweep.name, "axes": [a.name for a in sweep.axes], "variants": variants}
    write_text_atomic(folder / MANIFEST, json.dumps(data, indent=1) + "\n")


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
            if not _is_run_folder(path) or not lock.try_acquire():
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


def run_sweep(
    sweep: Sweep,
    out_dir: Path,
    outputs: Outputs = Outputs(mcap=False, rrd=False),
    jobs: int | None = None,
    progress: bool = True,
) -> bool:
    """Run every variant into ``out_dir/<label>/``; returns True if interrupted (a stop signal)."""
    from rich.console import Console

    shown, folder = Path(out_dir), Path(os.path.realpath(out_dir))
    labels = [v.label for v in sweep.variants]
    axes = [a.name for a in sweep.axes]
    with signals.deferred():
        made = make_parents(folder, shown)
        lock = FolderLock(folder, shown)
        try:
            lock.acquire()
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
            write_manifest(folder, sweep, owned)
        except BaseException as exc:
            lock.release()
            remove_empty(made)
            if isinstance(exc, OSError):
                raise RunError(f"{shown}: cannot write: {describe(exc)}") from None
            raise
        try:
            interrupted = _run(sweep, [shown / label for label in labels], outputs, jobs, progress)
            if not interrupted:
                removed, kept = remove_stale(folder, [v for v in owned if v not in labels])
                with suppress(OSError):
                    write_manifest(folder, sweep, [*labels, *kept])
                if removed and progress:
                    Console(stderr=True).print(
                        f"removed {len(removed)} variant folder(s) of an earlier sweep: {', '.join(removed)}"
                    )
        finally:
            lock.release()
    return interrupted


def _run(sweep: Sweep, out_dirs: list[Path], outputs: Outputs, jobs: int | None, progress: bool) -> bool:
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    variants = sweep.variants
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(variants)))
    plans = [v.plan for v in variants]
    parts = shares(plans, jobs)
    bar = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.completed:.1f}/{task.total:.0f} variants"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=Console(stderr=True),
        disable=not progress,
    )
    desc = f"sweep {sweep.kind} ({len(parts)} process{'es' if len(parts) > 1 else ''})"
    if len(parts) == 1:
        with bar:
            task = bar.add_task(desc, total=len(variants))
            return run_share(plans, out_dirs, outputs, lambda x: bar.advance(task, x))
    return run_parallel(sweep, parts, out_dirs, outputs, bar, desc)
