"""Per-segment numbers at full resolution, for the written analyses in README.md.

The sweep's report works from summary.json and the decimated series.npz. A few statements in the
analyses need every sample (how often a joint velocity flips sign, where the pinv fallback happens), so
this script re-simulates a study's variants in memory, writes nothing, and prints one line per variant
and schedule segment.

    .venv/bin/python experiments/phase_stats.py lambda experiments/lambda_singularity.yaml
    .venv/bin/python experiments/phase_stats.py grid experiments/damping_strategies.yaml
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from urvel.simulate import run_arrays
from urvel.sweeps.variants import plan_sweep


def main(kind: str, scenario: str, values: str | None = None) -> None:
    sweep = plan_sweep(kind, Path(scenario), values)
    streams, _ = run_arrays([v.plan for v in sweep.variants])
    print(
        "variant | segment | saturated | max|u| [rad/s] | min σ | qd sign flips/s (max joint) | fallbacks | min |q3| (elbow) | q5 range (wrist) | e_pos, θ at the end"
    )
    for v, s in zip(sweep.variants, streams, strict=True):
        t = s.t_ns / 1e9
        starts = [e.step for e in v.plan.events if e.goal is not None] + [v.plan.n_steps]
        for a, b in zip(starts[:-1], starts[1:], strict=True):
            seg = slice(a, b)
            flips = (np.diff(np.sign(s.qd[seg]), axis=0) != 0).sum(axis=0) / ((b - a) * v.plan.dt_s)
            goal = v.plan.goal_names[int(s.goal[a])]
            print(
                f"{v.label} | {goal} ({t[a]:g}-{b * v.plan.dt_s:g} s) | {s.saturated[seg].mean():.1%} | "
                f"{np.abs(s.u[seg]).max():.3g} | {s.sigma[seg, -1].min():.2e} | {flips.max():.0f} | "
                f"{int(s.fallback[seg].sum())} | {np.abs(s.q[seg, 2]).min():.3f} | "
                f"{s.q[seg, 4].min():+.3f} .. {s.q[seg, 4].max():+.3f} | "
                f"{s.position_error_m[b - 1]:.2e} m, {s.orientation_error_rad[b - 1]:.2e} rad"
            )


if __name__ == "__main__":
    main(*sys.argv[1:])
