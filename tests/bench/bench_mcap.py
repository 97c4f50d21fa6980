"""Time the MCAP recorder alone: µs per step to write a 10 000-step run (the simulation is done first).

Run: .venv/bin/python tests/bench/bench_mcap.py [model]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from urvel.plan import build_plan
from urvel.recorders.mcap import McapRecorder
from urvel.scenario import validate
from urvel.simulate import Simulation

STEPS = 10_000


def main(model: str = "ur3e") -> None:
    scenario = {
        "robot": {"model": model},
        "simulation": {"dt": 0.002, "duration": STEPS * 0.002},
        "targets": {"t1": {"joints": [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}},
        "singular": {"singular_1": [0, "-pi/2", 0, "-pi/2", 0, 0]},
    }
    plan = build_plan(validate(scenario, "bench.yaml"))
    sim = Simulation([plan])
    chunks = [c[0] for c in sim]
    final = sim.final[0]
    assert sum(len(c) for c in chunks) == STEPS
    best = float("inf")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.mcap"
        for _ in range(3):
            t0 = time.perf_counter()
            rec = McapRecorder(plan, path)
            for chunk in chunks:
                rec.write(chunk)
            rec.close(final)
            best = min(best, time.perf_counter() - t0)
        size = path.stat().st_size
    print(f"{model}: {STEPS} steps, {best / STEPS * 1e6:.2f} µs/step (best of 3), {size / 1e6:.2f} MB")


if __name__ == "__main__":
    main(*sys.argv[1:])
