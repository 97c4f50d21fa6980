"""A Monte-Carlo sweep summarised: its samples grouped by the other axes' values (λ = 0.01 …).

For each group, and each target segment (k, target): the share of the group's samples that reached it,
with its 95 % Wilson interval; the times to reach it, over the samples that did; and the distribution of
each summary metric (peak joint speed …) over all the group's samples. A distribution is given by its
10th, 50th and 90th percentiles (numpy's linear interpolation) and its extremes.

Wilson interval for k successes in n trials, z = 1.96:
(p + z²/2n ± z·√(p(1 − p)/n + z²/4n²)) / (1 + z²/n), p = k/n.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from urvel.analysis.labels import axis_title
from urvel.analysis.study import RunData, Study, reach_times, segment_columns
from urvel.sweeps.axes import SAMPLE

Z_95 = 1.96
QUANTILES = (10, 50, 90)  # [%]


@dataclass(frozen=True)
class Group:
    """The samples that share the values of the other axes."""

    values: dict[str, str]  # axis -> value label, the sample axis left out
    runs: tuple[RunData, ...]

    def title(self) -> str:
        """``λ=0.01, around=singular_1``; ``all samples`` when nothing else is swept."""
        return ", ".join(f"{axis_title(a)}={v}" for a, v in self.values.items()) or "all samples"

    def reached(self, segment: tuple[int, str]) -> int:
        """How many of the group's samples reached ``segment``."""
        return sum(self.reached_by(r, segment) for r in self.runs)

    @staticmethod
    def reached_by(run: RunData, segment: tuple[int, str]) -> bool:
        return reach_times(run).get(segment) is not None

    def times(self, segment: tuple[int, str]) -> np.ndarray:
        """[s] the times to reach ``segment`` of the samples that reached it."""
        t = (reach_times(r).get(segment) for r in self.runs)
        return np.array([v for v in t if v is not None], dtype=float)

    def metric(self, key: str) -> np.ndarray:
        """A summary metric over the group's samples (NaN where it is null, as an infinite κ)."""
        return np.array([np.nan if r.summary.get(key) is None else float(r.summary[key]) for r in self.runs])


def groups(study: Study) -> list[Group]:
    """The groups, in the study's order of the other axes (the runs are sorted sample first, so each
    sample lists every group in that order)."""
    others = [a for a in study.axes if a != SAMPLE]
    out: dict[tuple[str, ...], list[RunData]] = {}
    for run in study.runs:
        out.setdefault(tuple(run.axes[a] for a in others), []).append(run)
    return [Group(dict(zip(others, k, strict=True)), tuple(v)) for k, v in out.items()]


def wilson(k: int, n: int) -> tuple[float, float]:
    """The 95 % Wilson score interval of a share k/n (see the module's docstring)."""
    if n == 0:
        return 0.0, 1.0
    p, z2 = k / n, Z_95**2
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = Z_95 * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def quantiles(x: np.ndarray) -> tuple[float, ...] | None:
    """(p10, p50, p90) of the finite values, or None if there are none."""
    x = x[np.isfinite(x)]
    if not x.size:
        return None
    return tuple(float(v) for v in np.percentile(x, QUANTILES))


__all__ = ["Group", "groups", "quantiles", "segment_columns", "wilson"]
