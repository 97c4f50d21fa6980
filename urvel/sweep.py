"""Sweeps (SPEC §5): expand axes into fully validated variant scenarios, then run them batched.

An axis is a named list of values applied to the raw scenario mapping: ``lambda`` (controller.lambda),
``weights`` (``a:b`` sets K_position = a·I and K_orientation = b·I), or any dotted path. Every variant is
rebuilt from a deep copy of that mapping and validated like a scenario file, so a bad value is reported
as ``error: <file>: <key>: <what>`` before anything runs.

Variants that share a robot and a step count step together as one batch (urvel.simulate); with
``jobs > 1`` the batches are split across processes, one batch per worker. Either way a variant gives the
same bits as the same scenario run alone.
"""

from __future__ import annotations

import copy
import itertools
import multiprocessing as mp
import os
import queue as queue_lib
import shutil
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from urvel.badinput import nonfinite
from urvel.plan import Plan, build_plan
from urvel.runner import Outputs, RunError, run_plans
from urvel.scenario import ScenarioError, apply_overrides, parse_value, read_yaml, set_path, validate
from urvel.simulate import group

DEFAULT_LAMBDAS = (0.0, 0.01, 0.05, 0.1, 0.2)
DEFAULT_WEIGHTS = ("1:0.1", "1:0.5", "1:1", "1:2")
ALIASES = {"controller.lambda": "lambda", "lambda": "lambda", "weights": "weights"}
_BAD_LABEL_CHARS = set("/\\,=\n\t ")


@dataclass(frozen=True)
class Axis:
    """One swept setting: ``name`` labels folders and CSV columns; ``labels[i]`` names ``values[i]``."""

    name: str  # "lambda", "weights" or a dotted path
    values: tuple[Any, ...]
    labels: tuple[str, ...]

    def apply(self, data: dict, value: Any) -> None:
        """Set this axis to ``value`` inside a raw scenario mapping."""
        if self.name == "weights":
            a, b = value
            set_path(data, "controller.weights.position", [a, a, a])
            set_path(data, "controller.weights.orientation", [b, b, b])
        elif self.name == "lambda":
            set_path(data, "controller.lambda", value)
        else:
            set_path(data, self.name, value)


@dataclass(frozen=True)
class Variant:
    """One point of the sweep: its folder name, its axis labels, its raw mapping and its plan."""

    label: str  # e.g. "lambda=0.05" or "lambda=0.05,weights=1:0.5"
    values: dict[str, str]  # axis name -> value label
    data: dict  # the raw scenario mapping, validated
    plan: Plan


@dataclass(frozen=True)
class Sweep:
    file: str
    base_dir: Path
    kind: str  # "lambda", "weights", "grid" or the swept path: names the default output folder
    axes: tuple[Axis, ...]
    variants: tuple[Variant, ...]

    @property
    def name(self) -> str:
        return self.variants[0].plan.scenario.name

    @property
    def default_out(self) -> Path:
        return Path("recordings") / f"{self.name}-sweep-{self.kind}"

    @property
    def run_steps(self) -> int:
        return sum(v.plan.n_steps for v in self.variants)


# --- values and labels --------------------------------------------------------------------------------


def value_label(value: Any) -> str:
    """The shortest text that names a value in a folder name: 0.05, 0, 1e-05, ur5, adaptive-0.1-0.05."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return str(int(value)) if value.is_integer() and abs(value) < 1e15 else repr(value)
    if isinstance(value, dict):
        return "-".join(_flatten_label(value))
    return str(value)


def _flatten_label(value: Any) -> list[str]:
    """{adaptive: {lambda_max: 0.1, sigma_threshold: 0.05}} → adaptive, 0.1, 0.05: the form, then its numbers."""
    if isinstance(value, dict):
        return [part for k, v in value.items() for part in (str(k), *_leaves(v))]
    return [value_label(value)]


def _leaves(value: Any) -> list[str]:
    if isinstance(value, dict):
        return [part for v in value.values() for part in _leaves(v)]
    return [value_label(value)]


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def split_values(text: str) -> list[str]:
    """``--values`` items: comma-separated, blanks ignored."""
    return [item.strip() for item in text.split(",") if item.strip()]


def parse_weights(item: Any, file: str, key: str) -> tuple[float, float]:
    """``a:b`` (or ``[a, b]`` in a sweep: section) → (a, b), both finite and ≥ 0, not both zero."""
    form = "position:orientation weights such as 1:0.5"
    if isinstance(item, str):
        parts = item.split(":")
        try:
            if len(parts) != 2:
                raise ValueError
            a, b = float(parts[0]), float(parts[1])
        except ValueError:
            raise ScenarioError(file, key, f"expected {form}, got {item!r}") from None
    elif isinstance(item, list | tuple) and len(item) == 2 and all(_is_number(v) for v in item):
        a, b = float(item[0]), float(item[1])
    else:
        hint = " (quote it: YAML reads an unquoted 1:30 as a base-60 number)" if _is_number(item) else ""
        raise ScenarioError(file, key, f"expected {form}, got {item!r}{hint}")
    if not (np.isfinite(a) and np.isfinite(b)) or a < 0 or b < 0 or a == b == 0:
        raise ScenarioError(file, key, f"weights must be finite, ≥ 0 and not both zero, got {item!r}")
    return a, b


def make_axis(name: str, raw_values: list[Any], file: str, key: str, from_text: bool) -> Axis:
    """Check and label an axis's values. ``from_text``: the values are ``--values`` strings."""
    name = ALIASES.get(name, name)
    if not raw_values:
        raise ScenarioError(file, key, "no values to sweep")
    if name == "weights":
        values: list[Any] = [parse_weights(v, file, key) for v in raw_values]
        labels = [f"{value_label(a)}:{value_label(b)}" for a, b in values]
    else:
        if name.split(".")[0] == "sweep":
            raise ScenarioError(file, key, "the sweep: section itself cannot be swept")
        values = []
        for item in raw_values:
            if from_text:
                try:
                    item = parse_value(item)
                except yaml.YAMLError:
                    raise ScenarioError(file, key, f"cannot read value {item!r}") from None
            if nonfinite(item) is not None:
                raise ScenarioError(file, key, f"sweep values must be finite, got {item!r}")
            if name == "lambda" and not _is_number(item):
                raise ScenarioError(file, key, f"expected numbers for lambda, got {item!r}")
            if isinstance(item, list) or item is None:
                raise ScenarioError(file, key, f"sweep values must be scalars or names, got {item!r}")
            values.append(item)
        labels = [value_label(v) for v in values]
    for label in labels:
        if _BAD_LABEL_CHARS & set(label) or label.startswith("."):
            raise ScenarioError(file, key, f"value {label!r} cannot name a folder (no / , = or spaces)")
    seen = [x for i, x in enumerate(labels) if x in labels[:i]]
    if seen:
        raise ScenarioError(file, key, f"value {seen[0]} is given twice")
    return Axis(name, tuple(values), tuple(labels))


def _section_values(section: dict, name: str) -> tuple[str, list[Any]] | None:
    for key, values in section.items():
        if ALIASES.get(key, key) == ALIASES.get(name, name):
            return key, values
    return None


# --- expanding -----------------------------------------------------------------------------------------


def plan_sweep(
    kind: str,
    scenario: Path,
    values: str | None = None,
    overrides: list[str] | None = None,
) -> Sweep:
    """Read a scenario, build the axes of ``kind`` and every variant; raise ScenarioError on bad input.

    kind: ``lambda``, ``weights``, ``grid`` or a dotted path. Values come from ``values`` (the
    ``--values`` text), else from the scenario's ``sweep:`` section, else (λ and weights) a built-in list.
    """
    file = str(scenario)
    data = read_yaml(scenario)
    if not isinstance(data, dict):
        raise ScenarioError(file, "", "a scenario must be a YAML mapping")
    data = apply_overrides(data, list(overrides or []), file)
    base = validate(data, file)  # the scenario itself must be valid before its variants are
    section = base.sweep
    axes: list[Axis]
    if kind == "grid":
        if values is not None:
            raise ScenarioError(file, "--values", "grid takes its axes from the scenario's sweep: section")
        if not section:
            raise ScenarioError(file, "sweep", "no axes to sweep: add a sweep: section (path: [values])")
        axes = [make_axis(k, list(v), file, f"sweep.{k}", from_text=False) for k, v in section.items()]
        names = [a.name for a in axes]
        if len(set(names)) != len(names):
            raise ScenarioError(file, "sweep", f"an axis is given twice: {names}")
    elif values is not None:
        axes = [make_axis(kind, split_values(values), file, "--values", from_text=True)]
    elif (found := _section_values(section, kind)) is not None:
        axes = [make_axis(kind, list(found[1]), file, f"sweep.{found[0]}", from_text=False)]
    elif ALIASES.get(kind) == "lambda":
        axes = [make_axis(kind, list(DEFAULT_LAMBDAS), file, "--values", from_text=False)]
    elif kind == "weights":
        axes = [make_axis(kind, list(DEFAULT_WEIGHTS), file, "--values", from_text=False)]
    else:
        raise ScenarioError(file, "--values", f"give values to sweep {kind} (or list them under sweep:)")
    kind_name = "grid" if kind == "grid" else axes[0].name
    variants = expand(data, axes, file, scenario.parent)
    return Sweep(file, scenario.parent, kind_name, tuple(axes), tuple(variants))


def expand(data: dict, axes: list[Axis], file: str, base_dir: Path) -> list[Variant]:
    """The Cartesian product of the axes, each point rebuilt from ``data`` and validated."""
    out = []
    for combo in itertools.product(*(range(len(a.values)) for a in axes)):
        variant = copy.deepcopy(data)
        variant.pop("sweep", None)  # a variant is a single run
        labels = {}
        for axis, i in zip(axes, combo, strict=True):
            try:
                axis.apply(variant, copy.deepcopy(axis.values[i]))
            except KeyError as exc:
                raise ScenarioError(file, str(exc.args[0]), "no such key to sweep") from None
            labels[axis.name] = axis.labels[i]
        label = ",".join(f"{k}={v}" for k, v in labels.items())
        try:
            scenario = validate(variant, file)
            plan = build_plan(scenario, file, base_dir)
        except ScenarioError as exc:
            raise ScenarioError(exc.file, exc.key, f"{exc.what} (sweep variant {label})") from None
        out.append(Variant(label, labels, variant, plan))
    return out


# --- running -------------------------------------------------------------------------------------------


def remove_stale(out_dir: Path, keep: set[str]) -> list[str]:
    """Delete variant folders (``axis=value`` with a summary.json) left by an earlier sweep into out_dir."""
    removed = []
    if out_dir.is_dir():
        for d in sorted(out_dir.iterdir()):
            if d.is_dir() and "=" in d.name and d.name not in keep and (d / "summary.json").is_file():
                shutil.rmtree(d)
                removed.append(d.name)
    return removed


def shares(plans: list[Plan], jobs: int) -> list[list[int]]:
    """Split the plans across ``jobs`` workers: each compatible group is cut into near-equal slices."""
    out: list[list[int]] = [[] for _ in range(jobs)]
    for idx in group(plans):
        for w, part in enumerate(np.array_split(np.asarray(idx), min(jobs, len(idx)))):
            out[w].extend(int(i) for i in part)
    return [s for s in out if s]


def _run_share(
    plans: list[Plan], out_dirs: list[Path], outputs: Outputs, advance: Callable[[float], None]
) -> bool:
    """Run plans batch by batch; ``advance`` gets progress in variants. Returns True if interrupted."""
    for idx in group(plans):
        batch = [plans[i] for i in idx]
        n_steps = batch[0].n_steps

        def on_chunk(n: int, size: int = len(batch), n_steps: int = n_steps) -> None:
            advance(n * size / n_steps)

        results = run_plans(batch, [out_dirs[i] for i in idx], outputs, on_chunk=on_chunk)
        if len(results) < len(batch) or any(r.interrupted for r in results):
            return True
    return False


def _worker(file: str, base_dir: Path, items: list[tuple[dict, Path]], outputs: Outputs, q: Any) -> None:
    """A worker process: rebuild its plans from the validated mappings and run them as one batch."""
    try:
        plans = [build_plan(validate(data, file), file, base_dir) for data, _ in items]
        interrupted = _run_share(plans, [d for _, d in items], outputs, lambda x: q.put(("progress", x)))
        q.put(("done", interrupted))
    except RunError as exc:
        q.put(("error", str(exc)))
    except BaseException as exc:  # report it to the parent instead of dying silently
        q.put(("error", f"{type(exc).__name__}: {exc}"))


def run_sweep(
    sweep: Sweep,
    out_dir: Path,
    outputs: Outputs = Outputs(mcap=False, rrd=False),
    jobs: int | None = None,
    progress: bool = True,
) -> bool:
    """Run every variant into ``out_dir/<label>/``; returns True if interrupted (Ctrl-C)."""
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    variants = sweep.variants
    out_dirs = [out_dir / v.label for v in variants]
    removed = remove_stale(out_dir, {v.label for v in variants})
    console = Console(stderr=True)
    if removed and progress:
        console.print(f"removed {len(removed)} variant folder(s) of an earlier sweep: {', '.join(removed)}")
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(variants)))
    plans = [v.plan for v in variants]
    parts = shares(plans, jobs)
    bar = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.completed:.1f}/{task.total:.0f} variants"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
        disable=not progress,
    )
    desc = f"sweep {sweep.kind} ({len(parts)} process{'es' if len(parts) > 1 else ''})"
    if len(parts) == 1:
        with bar:
            task = bar.add_task(desc, total=len(variants))
            return _run_share(plans, out_dirs, outputs, lambda x: bar.advance(task, x))
    return _run_parallel(sweep, parts, out_dirs, outputs, bar, desc)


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


def _run_parallel(sweep: Sweep, parts, out_dirs, outputs, bar, desc) -> bool:
    # spawn, not fork: a fresh interpreter reads the thread settings above when it loads numpy
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    workers = [
        ctx.Process(
            target=_worker,
            args=(
                sweep.file,
                sweep.base_dir,
                [(sweep.variants[i].data, out_dirs[i]) for i in part],
                outputs,
                q,
            ),
            daemon=True,
        )
        for part in parts
    ]
    with _environment(_SINGLE_THREADED):
        for w in workers:
            w.start()
    errors, interrupted, finished = [], False, 0
    try:
        with bar:
            task = bar.add_task(desc, total=len(sweep.variants))
            while finished < len(workers):
                try:
                    kind, payload = q.get(timeout=0.2)
                except queue_lib.Empty:
                    if not any(w.is_alive() for w in workers) and q.empty():
                        errors.append(
                            "a sweep worker process died (a script that calls run_sweep must guard its "
                            "entry point with `if __name__ == '__main__':`)"
                        )
                        break
                    continue
                if kind == "progress":
                    bar.advance(task, payload)
                    continue
                finished += 1
                if kind == "error":
                    errors.append(payload)
                else:
                    interrupted |= payload
    except KeyboardInterrupt:  # the workers got SIGINT too: they finish their chunk and close their files
        interrupted = True
    while any(w.is_alive() for w in workers):  # keep the queue drained so no worker blocks on exit
        try:
            q.get(timeout=0.1)
        except queue_lib.Empty:
            pass
    for w in workers:
        w.join()
    if errors:
        raise RunError(errors[0])
    return interrupted
