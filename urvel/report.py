"""Analysis of a run or sweep folder: sweep.csv, a rich table, figures and report.md (SPEC §5–§6).

Everything is rebuilt from the folders alone: each variant folder's summary.json, scenario.yaml and
series.npz, and the folder names, which hold the swept values (``lambda=0.05``,
``lambda=0.05,weights=1:0.5``). Rows are ordered by the swept values. Nothing here reads the clock:
sweep.csv and report.md are the same bytes however often they are rebuilt (wall_time_s is left out).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from urvel.recorders.base import commit, temp_path
from urvel.recorders.series import load_series
from urvel.scenario import ScenarioError

# (summary.json key, header in report.md, header in the terminal, format)
METRICS: tuple[tuple[str, str, str, str], ...] = (
    ("final_position_error_m", "final ‖e_pos‖ [m]", "e_pos [m]", ".2e"),
    ("final_orientation_error_rad", "final θ [rad]", "θ [rad]", ".2e"),
    ("max_joint_speed_rad_s", "peak \\|qd\\| [rad/s]", "peak|qd|", ".3f"),
    ("saturated_fraction", "saturated", "sat.", ".1%"),
    ("min_manipulability", "min w", "min w", ".2e"),
    ("min_position_manipulability", "min w_pos", "min w_p", ".2e"),
    ("min_orientation_manipulability", "min w_ori", "min w_o", ".2e"),
    ("min_sigma", "min σ", "min σ", ".2e"),
    ("max_condition_number", "max κ", "max κ", ".2e"),
    ("pinv_fallbacks", "pinv fallbacks", "pinv", "d"),
    ("joint_limit_hits", "joint-limit hits", "q lim", "d"),
    ("targets_reached", "reached", "reached", "d"),
    ("steps", "steps", "steps", "d"),
    ("complete", "complete", "complete", ""),
)
TABLE_METRICS = METRICS[:12]
AXIS_TITLES = {"lambda": "λ", "weights": "K_p:K_o"}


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
        import json

        summary = json.loads((folder / "summary.json").read_text())
        scenario = (
            yaml.safe_load((folder / "scenario.yaml").read_text())
            if (folder / "scenario.yaml").is_file()
            else {}
        )
    except (OSError, ValueError, yaml.YAMLError) as exc:
        raise ScenarioError(str(folder), "", f"cannot read the run folder: {exc}") from None
    series_path = folder / "series.npz"
    series = load_series(series_path) if series_path.is_file() else None
    return RunData(folder, folder.name, axes, summary, scenario or {}, series)


def _sort_key(value: str) -> tuple:
    """Numbers by value, ``a:b`` pairs by (a, b), anything else by its text, numbers first."""
    try:
        return (0, tuple(float(v) for v in value.split(":")), value)
    except ValueError:
        return (1, (), value)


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
    runs.sort(key=lambda r: tuple(_sort_key(r.axes[a]) for a in axes))
    return Study(folder, axes, tuple(runs))


# --- the table of numbers ------------------------------------------------------------------------------


def segment_columns(study: Study) -> list[tuple[int, str]]:
    """(segment number from 1, target) for every segment any run has, in order."""
    cols: list[tuple[int, str]] = []
    for run in study.runs:
        for k, seg in enumerate(run.segments, start=1):
            if (k, seg["target"]) not in cols:
                cols.append((k, seg["target"]))
    return sorted(cols)


def _axis_columns(study: Study) -> list[str]:
    cols = []
    for a in study.axes:
        cols.append(a)
        if a == "weights":
            cols += ["k_position", "k_orientation"]
    return cols


def rows(study: Study) -> tuple[list[str], list[list[Any]]]:
    """The sweep.csv header and rows: variant, axes, every summary metric, time to reach each target."""
    segs = segment_columns(study)
    header = ["variant", *_axis_columns(study), *(k for k, *_ in METRICS)]
    header += [f"time_to_reach_s.{k}.{t}" for k, t in segs]
    out = []
    for run in study.runs:
        row: list[Any] = [run.label]
        for a in study.axes:
            row.append(run.axes[a])
            if a == "weights":
                row += [float(v) for v in run.axes[a].split(":")]
        row += [run.summary.get(k) for k, *_ in METRICS]
        reach = {(k, s["target"]): s.get("time_to_reach_s") for k, s in enumerate(run.segments, start=1)}
        row += [reach.get(c) for c in segs]
        out.append(row)
    return header, out


def _csv_cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def csv_text(study: Study) -> str:
    header, body = rows(study)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    for row in body:
        writer.writerow([_csv_cell(v) for v in row])
    return buf.getvalue()


def fmt(value: Any, spec: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    if isinstance(value, bool) or not spec:
        return str(value).lower()
    return format(value, spec)


def _write(path: Path, text: str) -> None:
    tmp = temp_path(path)
    tmp.write_text(text)
    commit(tmp, path)


NARROW_TABLE = (
    "min_position_manipulability",
    "min_orientation_manipulability",
    "max_condition_number",
    "joint_limit_hits",
)


def print_table(study: Study) -> None:
    """The headline numbers of every variant, in the terminal (a narrow terminal drops four columns)."""
    from rich.console import Console
    from rich.table import Table

    console = Console()
    if not console.is_terminal:  # piped or captured: no terminal width to respect
        console = Console(width=200)
    metrics = [m for m in TABLE_METRICS if console.width >= 150 or m[0] not in NARROW_TABLE]
    t = Table(title=f"{study.folder}: {len(study.runs)} run(s)", title_justify="left")
    for col in ("variant", *(h for _, _, h, _ in metrics)):
        t.add_column(col, justify="left" if col == "variant" else "right")
    for run in study.runs:
        cells = [fmt(run.summary.get(k), f) for k, _, _, f in metrics]
        n_seg = len(run.segments)
        if run.summary.get("targets_reached", 0) < n_seg:
            cells[-1] = f"[yellow]{cells[-1]}/{n_seg}[/]"
        else:
            cells[-1] = f"{cells[-1]}/{n_seg}"
        t.add_row(_short(study, run), *cells)
    console.print(t)


def _short(study: Study, run: RunData) -> str:
    """The variant as a reader names it: ``λ=0.05``; a single run by its folder."""
    if not study.is_sweep:
        return run.label
    return ", ".join(f"{axis_title(a)}={run.axes[a]}" for a in study.axes)


def axis_title(axis: str) -> str:
    """How an axis reads in tables and figures: λ, K_position:K_orientation, or its last key (velocity_limit)."""
    return AXIS_TITLES.get(axis, axis.split(".")[-1])


# --- report.md -----------------------------------------------------------------------------------------


def _md_table(header: list[str], body: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in body]
    return "\n".join(lines)


def markdown(study: Study, figures: list[tuple[str, str, str]]) -> str:
    """report.md: what was run, the metrics table, time to reach each target, then the figures."""
    first = study.runs[0]
    s, sc = first.summary, first.scenario
    sim = sc.get("simulation", {})
    if study.is_sweep:
        over = " × ".join(f"`{a}`" if a not in AXIS_TITLES else AXIS_TITLES[a] for a in study.axes)
        title = f"# {s.get('name', study.folder.name)}: sweep over {over}"
        intro = (
            f"{len(study.runs)} variants of `{s.get('name')}` on {s.get('robot')}, "
            f"{sim.get('duration', s.get('duration_s'))} s at dt = {s.get('dt_s')} s. "
            "Rows are ordered by the swept values. Each variant's folder holds its summary.json, "
            "scenario.yaml (the resolved scenario) and series.npz; `urvel report` on this folder rebuilds "
            "this file, sweep.csv and the figures without re-running."
        )
    else:
        title = f"# {s.get('name', study.folder.name)}"
        intro = (
            f"One run on {s.get('robot')}, {s.get('duration_s')} s at dt = {s.get('dt_s')} s. "
            "`urvel report` on this folder rebuilds this file and the figures."
        )
    parts = [title, "", intro, "", "## Results", ""]
    header = ["variant", *(h for _, h, _, _ in TABLE_METRICS)]
    body = []
    for run in study.runs:
        cells = [fmt(run.summary.get(k), f) for k, _, _, f in TABLE_METRICS]
        cells[-1] = f"{cells[-1]}/{len(run.segments)}"
        body.append([_short(study, run), *cells])
    parts += [_md_table(header, body), ""]
    parts += [
        "final ‖e_pos‖ and θ are measured at q_N, after the last step; peak |qd| is after the velocity "
        "limit; *saturated* is the fraction of steps where the limit changed the command; w, w_pos, w_ori "
        "are √det(J Jᵀ) of the full, linear and angular Jacobian; σ is the smallest singular value of J; "
        "*pinv fallbacks* counts steps where J Jᵀ + 2λ²I was too ill-conditioned and the SVD pseudoinverse "
        "was used.",
        "",
        "## Time to reach each target [s]",
        "",
    ]
    segs = segment_columns(study)
    starts = {}
    for run in study.runs:
        for k, seg in enumerate(run.segments, start=1):
            starts.setdefault((k, seg["target"]), seg["start_s"])
    header = ["variant", *(f"{k}. {t} (from {fmt(starts[(k, t)], 'g')} s)" for k, t in segs)]
    body = []
    for run in study.runs:
        reach = {(k, x["target"]): x.get("time_to_reach_s") for k, x in enumerate(run.segments, start=1)}
        body.append(
            [
                _short(study, run),
                *(
                    "not reached" if c in reach and reach[c] is None else fmt(reach.get(c), ".3f")
                    for c in segs
                ),
            ]
        )
    tol = sc.get("tolerance", {})
    parts += [
        _md_table(header, body),
        "",
        f"A target counts as reached at the first sample with ‖e_pos‖ < {tol.get('position')} m and "
        f"θ < {tol.get('orientation')} rad (outside reset).",
        "",
    ]
    parts += _tolerance_section(study, segs)
    parts += ["## Figures", ""]
    for file, caption, text in figures:
        parts += [f"### {caption}", "", text, "", f"![{caption}](figures/{file})", ""]
    return "\n".join(parts)


def tolerance_times(run: RunData) -> list[tuple[float | None, float | None]]:
    """Per segment: how long ‖e_pos‖ and θ each took to fall below their tolerance [s], or None.

    Read from series.npz, whose points hold each bucket's largest error: a point below the tolerance
    means every sample in it is, so the time is late by less than one point (bucket_steps·dt).
    """
    s = run.series
    if s is None:
        return []
    t = s["t_s"]
    out = []
    segs = run.segments
    for k, seg in enumerate(segs):
        end = segs[k + 1]["start_s"] if k + 1 < len(segs) else math.inf
        times = []
        for key, tol in (
            ("position_error_m", s["tolerance_m"]),
            ("orientation_error_rad", s["tolerance_rad"]),
        ):
            inside = (t >= seg["start_s"]) & (t < end) & (s[key] < tol) & ~s["reset"]
            times.append(float(t[inside][0] - seg["start_s"]) if inside.any() else None)
        out.append((times[0], times[1]))
    return out


def _tolerance_section(study: Study, segs: list[tuple[int, str]]) -> list[str]:
    if not any(r.series is not None for r in study.runs):
        return []
    header = ["variant", *(f"{k}. {t}: e_pos / θ" for k, t in segs)]
    body = []
    for run in study.runs:
        times = dict(
            zip(
                ((k, x["target"]) for k, x in enumerate(run.segments, start=1)),
                tolerance_times(run),
                strict=False,
            )
        )
        cells = []
        for c in segs:
            pos, ori = times.get(c, (None, None))
            cells.append(
                " / ".join("never" if v is None else f"{v:.2f}" for v in (pos, ori)) if c in times else "–"
            )
        body.append([_short(study, run), *cells])
    bucket = next(
        int(r.series["bucket_steps"]) * float(r.series["dt_s"]) for r in study.runs if r.series is not None
    )
    return [
        "## Time for each error to fall below its tolerance [s]",
        "",
        "Position and orientation separately, from the decimated series (late by less than "
        f"{bucket:.3g} s); *never*: not within that target's time.",
        "",
        _md_table(header, body),
        "",
    ]


def build(folder: Path, table: bool = True) -> Study:
    """(Re)build sweep.csv (sweeps only), figures/*.png and report.md in ``folder``; print the table."""
    from urvel.figures import make_figures

    study = load_study(folder)
    if study.is_sweep:
        _write(folder / "sweep.csv", csv_text(study))
    figures = make_figures(study, folder / "figures")
    _write(folder / "report.md", markdown(study, figures))
    if table:
        print_table(study)
    return study
