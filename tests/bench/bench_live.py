"""The live session's speed (`make bench`): pacing, stepping at "max", and how soon a change applies.

    pace      at speed 1, sim time reached over wall time, for 30 s of sim time, writing every file
    max       at "max", steps per second against `urvel run` writing the same files (same process)
    latency   wall time from `submit` (another thread, as the page's callbacks) to the step where the
              change applies, median and worst of 40 changes at speed 1
    readout   how often the session publishes a new readout at speed 1 (the page refreshes from it)

Run: .venv/bin/python tests/bench/bench_live.py [--pace-s 30]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import tempfile
import threading
import time
from pathlib import Path

from urvel.live import record, session_for
from urvel.plan import build_plan
from urvel.runs.runner import Outputs, run_plans
from urvel.scenario import load

ROOT = Path(__file__).resolve().parents[2]
EXERCISE = ROOT / "configs" / "exercise_5_4.yaml"


def _session(speed, duration_s):
    scenario, _ = load(EXERCISE)
    return session_for(scenario, str(EXERCISE), EXERCISE.parent, speed, duration_s)


def pace(tmp: Path, duration_s: float) -> float:
    s = _session(1.0, duration_s)
    record(s, tmp / "pace")
    return duration_s / s.wall_s


def max_rate(tmp: Path, duration_s: float = 40.0) -> tuple[float, float]:
    """(live steps/s at "max", urvel run steps/s), both writing summary, series, MCAP and .rrd."""
    s = _session(None, duration_s)
    t0 = time.perf_counter()
    record(s, tmp / "max")
    live = s.loop.steps_done / (time.perf_counter() - t0)
    scenario, _ = load(EXERCISE, [f"simulation.duration={duration_s}", "schedule=[]"])
    plan = build_plan(scenario, str(EXERCISE), EXERCISE.parent)
    t0 = time.perf_counter()
    run_plans([plan], [tmp / "run"], Outputs())
    return live, plan.n_steps / (time.perf_counter() - t0)


def latency_and_rate(tmp: Path, changes: int = 40) -> tuple[list[float], float]:
    s = _session(1.0, None)
    delays, readouts = [], 0

    def drive():
        nonlocal readouts
        last = s.readout
        for i in range(changes):
            time.sleep(0.05)
            n = len(s.log)
            t0 = time.perf_counter()
            s.submit("lambda", 0.01 + 0.001 * i)
            while len(s.log) == n:
                time.sleep(0.0002)
            delays.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < 1.0:
            if s.readout is not last:
                readouts, last = readouts + 1, s.readout
            time.sleep(0.001)
        s.submit("stop", True)

    driver = threading.Thread(target=drive)
    driver.start()
    record(s, tmp / "latency", Outputs(mcap=False, rrd=False))
    driver.join()
    return delays, readouts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pace-s", type=float, default=30.0, help="sim time of the pacing run [s]")
    args = parser.parse_args()
    print(f"live session bench on {platform.node()} ({platform.processor() or platform.machine()})")
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        factor = pace(tmp, args.pace_s)
        ok = abs(factor - 1.0) <= 0.02
        print(
            f"  pace     speed 1 over {args.pace_s:g} s: achieved {factor:.4f}×: {'met' if ok else 'NOT met'} (within 2 %)"
        )
        live, batch = max_rate(tmp)
        ratio = live / batch
        print(
            f"  max      {live:,.0f} steps/s against urvel run {batch:,.0f}: {ratio:.2f}×: "
            f"{'met' if ratio >= 0.5 else 'NOT met'} (≥ 0.5)"
        )
        delays, readouts = latency_and_rate(tmp)
        worst, median = max(delays) * 1e3, statistics.median(delays) * 1e3
        print(
            f"  latency  change → step: median {median:.1f} ms, worst {worst:.1f} ms: {'met' if worst <= 50 else 'NOT met'} (≤ 50 ms)"
        )
        print(f"  readout  {readouts} per second: {'met' if readouts >= 20 else 'NOT met'} (≥ 20 Hz)")


if __name__ == "__main__":
    main()
