"""tradeoff.png: a λ sweep's trade-off near a singular configuration, one point per λ.

For the segment that drives into a singular configuration (each of the scenario's ``singular`` entries
that is a target, at its first activation: one curve each), the tracking error that λ leaves (the
segment's ``final_position_error_m``) against the joint speed it asks for (its ``max_command_rad_s``,
the peak abs(u_i) before the velocity limit: after the limit every λ stays under it). Both come from
summary.json's per-segment metrics. The smallest λ whose command stays within the limit on every joint
(max_i abs(u_i) ≤ min_i v_i) is ringed: less damping than that, and the limit has to cut the command.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from urvel.analysis.figures.base import colors, figure, save

if TYPE_CHECKING:
    from urvel.analysis.study import RunData, Study

LAMBDA_AXES = ("lambda", "controller.lambda")
KEYS = ("final_position_error_m", "max_command_rad_s")


def _into(run: RunData, target: str) -> dict | None:
    """The first segment of ``run`` that drives to ``target`` (outside reset)."""
    return next((s for s in run.segments if s["target"] == target and not s.get("reset")), None)


def curves(study: Study) -> dict[str, list[tuple[float, float, float]]]:
    """singular target → [(λ, final position error [m], peak command [rad/s])], by λ; empty if the
    study is not a λ sweep or its summaries have no per-segment metrics."""
    if len(study.axes) != 1 or study.axes[0] not in LAMBDA_AXES or study.is_random:
        return {}
    out: dict[str, list[tuple[float, float, float]]] = {}
    singular = list(study.runs[0].scenario.get("singular", {}) or {})
    for target in singular:
        points = []
        for run in study.runs:
            seg = _into(run, target)
            if seg is None or any(seg.get(k) is None for k in KEYS):
                continue
            points.append((float(run.axes[study.axes[0]]), float(seg[KEYS[0]]), float(seg[KEYS[1]])))
        if points:
            out[target] = sorted(points)
    return out


def smallest_within(points: list[tuple[float, float, float]], limit_rad_s: float) -> int | None:
    """The index of the smallest λ whose peak command is within ``limit_rad_s``, or None."""
    return next((i for i, (_, _, u) in enumerate(points) if u <= limit_rad_s), None)


LABEL_GAP = (0.12, 0.035)  # a label's width and height as shares of a log axis' span (at 8 pt on 9 × 6 in)


def labelled(u: np.ndarray, err: np.ndarray, keep: tuple[int | None, ...] = ()) -> list[int]:
    """The points that get a λ label, in order: those in ``keep``, then every other point whose label
    would not sit on one already placed (within LABEL_GAP of the log axes' spans in both directions), so
    that 30 λ crowded against the limit stay readable. On log-log axes: a zero counts as 1e-300."""
    x, y = np.log10(np.maximum(u, 1e-300)), np.log10(np.maximum(err, 1e-300))
    gap_x = LABEL_GAP[0] * max(float(np.ptp(x)), 1.0)
    gap_y = LABEL_GAP[1] * max(float(np.ptp(y)), 1.0)
    placed: list[int] = []
    for i in [*dict.fromkeys(k for k in keep if k is not None), *range(len(x))]:
        if i in placed:
            continue
        if i in keep or all(abs(x[i] - x[j]) >= gap_x or abs(y[i] - y[j]) >= gap_y for j in placed):
            placed.append(i)
    return sorted(placed)


TRADEOFF = ("tradeoff.png", "Trade-off over λ near the singular configuration",
            "One point per λ (labelled where the label covers no other), for the segment into each singular "
            "configuration: the position error left "
            "at its end against the peak command max_i |u_i| it asked for (before the limit; log-log). "
            "Ringed: the smallest λ whose command stays under the limit (dashed) on every joint.")  # fmt: skip


def tradeoff_figure(study: Study, found: dict[str, list[tuple[float, float, float]]], out: Path) -> None:
    """Draw tradeoff.png: one curve per singular target driven into (``found``: ``curves(study)``, not
    empty); its entry for report.md is ``TRADEOFF``."""
    s = next((r.series for r in study.runs if r.series is not None), None)
    limit = float(np.min(s["v_max_rad_s"])) if s is not None else float("nan")
    fig, (ax,) = figure("tradeoff.png", 1)
    notes = []
    for (target, points), color in zip(found.items(), colors(len(found)), strict=True):
        lam, err, u = (np.array(v) for v in zip(*points, strict=True))
        ax.plot(u, err, "o-", color=color, lw=1.2, ms=5, label=f"into {target}")
        best = smallest_within(points, limit)
        for i in labelled(u, err, keep=(0, len(lam) - 1, best)):
            ax.annotate(
                f"λ={lam[i]:g}", (u[i], err[i]), xytext=(4, 4), textcoords="offset points", fontsize=8
            )
        if best is not None:
            ax.plot(u[best], err[best], "o", ms=13, mfc="none", mec="k", mew=1.5)
            notes.append(f"{target}: λ = {lam[best]:g}")
    ax.axvline(limit, color="k", lw=0.8, ls="--")
    ax.annotate(f"limit {limit:g} rad/s", (limit, 0.0), xycoords=("data", "axes fraction"), xytext=(3, 3),
                textcoords="offset points", va="bottom", fontsize=8)  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("peak command max_i |u_i| before the limit, in the segment [rad/s]")
    ax.set_ylabel("position error at the segment's end [m]")
    ax.set_title(
        "ringed: the smallest λ that keeps every joint under the limit"
        + (" (" + "; ".join(notes) + ")" if notes else ": none")
    )
    if len(found) > 1:
        ax.legend(fontsize=8)
    save(fig, out / "tradeoff.png")
