"""A run or sweep folder, read back: each run's summary.json, scenario.yaml and series.npz.

The folder names hold the swept values (``lambda=0.05``, ``lambda=0.05,weights=1:0.5``); runs are
ordered by them: numbers by value, names in the order the sweep gave them. Nothing here reads the clock, so whatever is built from a Study is the same every time.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import yaml

from urvel.analysis.metrics import segment_label
from urvel.recorders.series import load_series
from urvel.scenario import ScenarioError
from urvel.sweeps.axes import SAMPLE
from urvel.sweeps.run import MANIFEST

# libyaml's parser with PyYAML's safe constructor: the same objects as yaml.safe_load, ~8× faster (a
# sweep's report reads every variant's scenario.yaml)
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


@dataclass(frozen=True)
class RunData:
    """One run folder, read back."""

    folder: Path
    label: str  # the folder name
    axes: dict[str, str]  # axis name -> value label, from the folder name ({} for a single run)
    summary: dict
    scenario: dict
    series: dict | None  # series.npz arrays, or None if the folder has none

    @property
    def segments(self) -> list[dict]:
        return self.summary.get("segments", [])


@dataclass(frozen=True)
class Study:
    """A folder's runs, ordered by their swept values; ``axes`` is empty for a single run."""

    folder: Path
    axes: tuple[str, ...]
    runs: tuple[RunData, ...]

    @property
    def is_sweep(self) -> bool:
        return bool(self.axes)

    @property
    def is_random(self) -> bool:
        """A Monte-Carlo sweep: its variants are samples (``sample=0017,…``), summarised statistically."""
        return SAMPLE in self.axes


def parse_label(label: str) -> dict[str, str]:
    """``lambda=0.05,weights=1:0.5`` → {"lambda": "0.05", "weights": "1:0.5"}."""
    out = {}
    for part in label.split(","):
        name, sep, value = part.partition("=")
        if not sep:
            raise ValueError(part)
        out[name] = value
    return out


def _read_run(folder: Path, axes: dict[str, str]) -> RunData:
    try:
        summary = json.loads((folder / "summary.json").read_text())
        scenario = (
            yaml.load((folder / "scenario.yaml").read_text(), Loader=_LOADER)
            if (folder / "scenario.yaml").is_file()
            else {}
        )
    except (OSError, ValueError, yaml.YAMLError) as exc:
        raise ScenarioError(str(folder), "", f"cannot read the run folder: {exc}") from None
    series_path = folder / "series.npz"
    series = load_series(series_path) if series_path.is_file() else None
    return RunData(folder, folder.name, axes, summary, scenario or {}, series)


def _number(value: str) -> tuple[float, ...] | None:
    """A numeric label (``0.05``, ``1:0.5``) as numbers; None for a name."""
    try:
        return tuple(float(v) for v in value.split(":"))
    except ValueError:
        return None


def _given_order(folder: Path) -> list[str]:
    """The variant folders in the order the sweep listed them (its manifest), or [] without one."""
    try:
        names = json.loads((folder / MANIFEST).read_text())["variants"]
        return [str(n) for n in names]
    except (OSError, ValueError, KeyError, TypeError):
        return []


def _order(folder: Path, axes: tuple[str, ...], runs: list[RunData]) -> Callable[[RunData], tuple]:
    """The sort key of a run: per axis, numbers by value; names (``ur5``, ``clip``) in the order the
    sweep gave them, which its manifest keeps; without a manifest, by their text."""
    listed = [parse_label(n) for n in _given_order(folder) if "=" in n]
    rank: dict[str, dict[str, int]] = {}
    for a in axes:
        if any(_number(r.axes[a]) is None for r in runs):
            seen = dict.fromkeys(x[a] for x in listed if a in x)
            rank[a] = {v: i for i, v in enumerate(seen)}

    def key(run: RunData) -> tuple:
        out: list[tuple] = []
        for a in axes:
            v = run.axes[a]
            if a in rank:
                out.append((rank[a].get(v, len(rank[a])), v))
            else:
                out.append((_number(v), v))
        return tuple(out)

    return key


def load_study(folder: Path) -> Study:
    """Read a run folder (summary.json inside) or a sweep folder (variant folders inside)."""
    if (folder / "summary.json").is_file():
        return Study(folder, (), (_read_run(folder, {}),))
    if not folder.is_dir():
        raise ScenarioError(str(folder), "", "no such folder")
    runs = []
    for d in sorted(p for p in folder.iterdir() if p.is_dir() and "=" in p.name):
        if (d / "summary.json").is_file():
            try:
                runs.append(_read_run(d, parse_label(d.name)))
            except ValueError:
                continue
    if not runs:
        raise ScenarioError(
            str(folder), "", "not a run or sweep folder (no summary.json in it or its sub-folders)"
        )
    axes = tuple(runs[0].axes)
    odd = [r.label for r in runs if tuple(r.axes) != axes]
    if odd:
        raise ScenarioError(
            str(folder), "", f"variant folders of different sweeps: {runs[0].label} and {odd[0]}"
        )
    runs.sort(key=_order(folder, axes, runs))
    return Study(folder, axes, tuple(runs))


def segment_columns(study: Study, resets: bool = False) -> list[tuple[int, str]]:
    """(segment number from 1, its label: the target, or ``reset``) for every segment any run has, in
    order; reset phases only with ``resets`` (they have no target to reach)."""
    cols: list[tuple[int, str]] = []
    for run in study.runs:
        for key, seg in segments_by_column(run).items():
            if key not in cols and (resets or not seg.get("reset")):
                cols.append(key)
    return sorted(cols)


def segments_by_column(run: RunData) -> dict[tuple[int, str], dict]:
    """(segment number, label) → the run's segment."""
    return {(k, segment_label(s)): s for k, s in enumerate(run.segments, start=1)}


def reach_times(run: RunData) -> dict[tuple[int, str], float | None]:
    """(segment number, target) → its time to reach [s], None if it was not reached (reset phases left out)."""
    return {c: s.get("time_to_reach_s") for c, s in segments_by_column(run).items() if not s.get("reset")}
