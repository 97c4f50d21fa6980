"""report.md of a Monte-Carlo sweep: per group of the other axes, the share of samples that reached each
target, the distribution of the times to reach it, and of peak joint speed and the other metrics."""

from __future__ import annotations

from urvel.analysis import metrics
from urvel.analysis.labels import axis_title, md_table
from urvel.analysis.stats import Group, groups, quantiles, wilson
from urvel.analysis.study import Study, segment_columns
from urvel.sweeps.axes import SAMPLE


def share_cell(k: int, n: int) -> str:
    """``83.4 % (417/500; 80.0–86.5 %)``: the share, the counts, the 95 % Wilson interval."""
    lo, hi = wilson(k, n)
    share = 100 * k / n if n else 0.0
    return f"{share:.1f} % ({k}/{n}; {100 * lo:.1f}–{100 * hi:.1f} %)"


def spread_cell(q: tuple[float, ...] | None, spec: str) -> str:
    """``3.41 (2.10–5.33)``: the median, then the 10th–90th percentiles; ``–`` for none."""
    if q is None:
        return "–"
    p10, p50, p90 = q
    return f"{p50:{spec}} ({p10:{spec}}–{p90:{spec}})"


def _all_reached(g: Group, segs: list[tuple[int, str]]) -> int:
    return sum(all(g.reached_by(r, s) for s in segs) for r in g.runs)


def sections(study: Study) -> list[str]:
    """Title, intro and the three tables of a Monte-Carlo sweep's report.md."""
    s = study.runs[0].summary
    sim = study.runs[0].scenario.get("simulation", {})
    gs = groups(study)
    segs = segment_columns(study)
    others = [axis_title(a) for a in study.axes if a != SAMPLE]
    n_samples = len({r.axes[SAMPLE] for r in study.runs})
    per = f", each run with every {' × '.join(others)}" if others else ""
    out = [
        f"# {s.get('name', study.folder.name)}: {n_samples} random samples"
        + (f" × {', '.join(others)}" if others else ""),
        "",
        f"{len(study.runs)} variants of `{s.get('name')}` on {s.get('robot')}, "
        f"{sim.get('duration', s.get('duration_s'))} s at dt = {s.get('dt_s')} s: {n_samples} samples drawn "
        f"at random (the scenario's sweep: section){per}. Each variant's folder (`sample=…`) holds its "
        "scenario.yaml with the drawn values; sweep.csv has a row per variant. Below, the samples are "
        "grouped by the values of the other axes. `urvel report` on this folder rebuilds this file, "
        "sweep.csv and the figures without re-running.",
        "",
        "## Share that reached each target",
        "",
        "Per group: the share of its samples that reached each target, the counts, and the 95 % Wilson "
        "interval of the share.",
        "",
    ]
    header = ["group", "samples", *(f"{k}. {t}" for k, t in segs), "all targets"]
    body = [
        [g.title(), str(len(g.runs)), *(share_cell(g.reached(c), len(g.runs)) for c in segs),
         share_cell(_all_reached(g, segs), len(g.runs))]
        for g in gs
    ]  # fmt: skip
    out += [md_table(header, body), ""]
    out += [
        "## Time to reach each target [s]",
        "",
        "Over the samples that reached it, from the start of its segment: median (10th–90th percentile).",
        "",
        md_table(
            ["group", *(f"{k}. {t}" for k, t in segs)],
            [[g.title(), *(spread_cell(quantiles(g.times(c)), ".2f") for c in segs)] for g in gs],
        ),
        "",
    ]
    shown = [m for m in metrics.table() if m.plot is not None]
    out += [
        "## Peak joint speed and the other metrics",
        "",
        "Over all the samples of each group: median (10th–90th percentile). " + metrics.notes(),
        "",
        md_table(
            ["group", *(str(m.header) for m in shown)],
            [
                [g.title(), *(spread_cell(quantiles(g.metric(m.key)), _spec(m.fmt)) for m in shown)]
                for g in gs
            ],
        ),
        "",
    ]
    return out


def _spec(fmt: str) -> str:
    """A metric's cell format for a percentile, which need not be whole: ``d`` becomes ``g``."""
    return "g" if fmt in ("", "d") else fmt
