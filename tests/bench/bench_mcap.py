"""Time the MCAP recorder alone: µs per step to write a 10 000-step run (the simulation is done first).

Run: .venv/bin/python tests/bench/bench_mcap.py [model]
"""

from __future__ import annotations

import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

from urvel.plan import build_plan
from urvel.recorders.mcap import McapRecorder
from urvel.scenario import validate
from urvel.simulate import Simulator

STEPS = 10_000


def main(model: str = "ur3e") -> None:
    scenario = {
        "robot": {"model": model},
        "simulation": {"dt": 0.002, "duration": STEPS * 0.002},
        "targets": {"t1": {"joints": [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}},
        "singular": {"singular_1": [0, "-pi/2", 0, "-pi/2", 0, 0]},
    }
    plan = build_plan(validate(scenario, "bench.yaml"))
    sim = Simulator([plan])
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
        # Memory: what the recorder keeps grows only by one chunk index per MCAP chunk (about 1.3 kB).
        tracemalloc.start()
        rec = McapRecorder(plan, path)
        held = []
        for _ in range(5):
            for chunk in chunks:
                rec.write(chunk)
            held.append(tracemalloc.get_traced_memory()[0])
        rec.close(None)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    print(f"{model}: {STEPS} steps, {best / STEPS * 1e6:.2f} µs/step (best of 3), {size / 1e6:.2f} MB")
    growth = (held[-1] - held[0]) / (4 * STEPS) * 1e6
    print(
        f"memory held after each {STEPS} steps: {[f'{b / 1e3:.0f} kB' for b in held]}; {growth / 1e3:.0f} kB per million steps"
    )
    print(f"peak traced {peak / 1e6:.1f} MB (one chunk being encoded)")


if __name__ == "__main__":
    main(*sys.argv[1:])
