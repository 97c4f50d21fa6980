"""Items beside bench.py's: a 6000-event schedule, the CLI sweep end to end, `urvel --help`.

events      the exercise with 6000 schedule events (its own 6, then no-op λ events every 10 ms) against
            the exercise itself, validate + plan + run, recorded (MCAP and .rrd) and not
cli sweep   `urvel sweep lambda --values <32> --jobs 1 --no-record`, a subprocess: simulation, sweep.csv,
            figures and report.md, wall time per run-step
help        `urvel --help` and `urvel run --help` against `python -c pass` (wall time, subprocesses)
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import yaml

from urvel.plan import build_plan
from urvel.runs.runner import Outputs, run_plans
from urvel.scenario import validate

ROOT = Path(__file__).resolve().parents[2]
EXERCISE = ROOT / "configs" / "exercise_5_4.yaml"
URVEL = Path(sys.executable).with_name("urvel")
N_EVENTS = 6000


def exercise_data(n_events: int | None = None) -> dict:
    """The exercise as a mapping; with ``n_events``, its schedule padded by events that set λ to the
    value it already has (the same run, step for step). A YAML file may hold no more than 20 000
    values (urvel.scenario.yaml_loader), so the long schedule is given as a mapping, as the API allows."""
    data = yaml.safe_load(EXERCISE.read_text())
    if n_events is not None:
        lam = data["controller"]["lambda"]
        pad = [
            {"at": round(0.005 + 0.01 * k, 6), "lambda": lam} for k in range(n_events - len(data["schedule"]))
        ]
        data["schedule"] = sorted(data["schedule"] + pad, key=lambda e: e["at"])
    return data


def _writer_cpu_s() -> float:
    """CPU seconds the idle child writer (urvel.recorders.process) has used so far: Linux's
    /proc/PID/schedstat, in ns; 0 where there is none."""
    from urvel.recorders import process

    try:
        with open(f"/proc/{process._idle[0].proc.pid}/schedstat") as f:
            return int(f.read().split()[0]) / 1e9
    except (IndexError, OSError):
        return 0.0


def _load_and_run(data: dict, out: Path, outputs: Outputs) -> tuple[float, float]:
    """Wall seconds, and CPU seconds of this process and the child writer, of validate + plan + run."""
    t0, c0, w0 = time.perf_counter(), time.process_time(), _writer_cpu_s()
    scenario = validate(data, str(EXERCISE))
    run_plans([build_plan(scenario, str(EXERCISE), EXERCISE.parent)], [out], outputs)
    return time.perf_counter() - t0, time.process_time() - c0 + _writer_cpu_s() - w0


def bench_events(tmp: Path, repeats: int = 5) -> dict:
    """Seconds of validate + plan + run with the exercise's 6 events and with N_EVENTS, interleaved
    (the median of 5 each: the extra is ~0.1 s of a second's run, on a shared machine); wall time, and
    CPU time of both processes (steadier when the machine is busy)."""
    few, many = exercise_data(), exercise_data(N_EVENTS)
    out: dict = {}
    for name, outputs in (("unrecorded", Outputs(mcap=False, rrd=False)), ("recorded", Outputs())):
        base, padded = [], []
        for _ in range(repeats):
            base.append(_load_and_run(few, tmp / "ev_base", outputs))
            padded.append(_load_and_run(many, tmp / "ev_many", outputs))
        b, p = (statistics.median(r[0] for r in rows) for rows in (base, padded))
        cb, cp = (statistics.median(r[1] for r in rows) for rows in (base, padded))
        out[name] = {"base_s": b, "events_s": p, "ratio": p / b, "cpu_base_s": cb, "cpu_events_s": cp}
    return out


def _wall(args: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
    return time.perf_counter() - t0


def bench_help(repeats: int = 5) -> dict:
    """Median wall seconds of `urvel --help`, `urvel run --help` and a bare `python -c pass`."""
    rows = {"bare_s": [], "help_s": [], "run_help_s": []}
    for _ in range(repeats):  # interleaved, so that a busy moment hits all three alike
        rows["bare_s"].append(_wall([sys.executable, "-c", "pass"]))
        rows["help_s"].append(_wall([str(URVEL), "--help"]))
        rows["run_help_s"].append(_wall([str(URVEL), "run", "--help"]))
    out = {k: statistics.median(v) for k, v in rows.items()}
    out["help_over_bare_s"] = out["help_s"] - out["bare_s"]
    out["run_help_over_bare_s"] = out["run_help_s"] - out["bare_s"]
    return out


def bench_cli_sweep(tmp: Path, values: list[float], beside: Callable, repeats: int = 2) -> dict:
    """Wall seconds of the 32-variant sweep from the CLI, figures and report included, each run beside
    a floor measurement (``beside``: bench.Floor.beside); and of `urvel report` alone on its folder (the
    figures' and report's share). Also their CPU seconds, the figures' children included (``*_cpu_s``):
    steadier than wall time on a shared machine."""
    folder = tmp / "cli-sweep"
    sweep = [str(URVEL), "sweep", "lambda", str(EXERCISE), "--values", ",".join(map(str, values))]
    sweep += ["--jobs", "1", "--no-record", "-q", "--out", str(folder)]
    runs, cpu = [], []  # (wall s, CPU s, floor µs/step); CPU s
    for _ in range(repeats):
        wall, floor_us = beside(lambda: cpu.append(_wall_cpu(sweep)[1]))
        runs.append((wall, cpu[-1], floor_us))
    reports = [_wall_cpu([str(URVEL), "report", str(folder), "-q"]) for _ in range(repeats)]
    return {
        "total_s": statistics.median(w for w, _, _ in runs),
        "report_s": statistics.median(w for w, _ in reports),
        "total_cpu_s": statistics.median(c for _, c, _ in runs),
        "report_cpu_s": statistics.median(c for _, c in reports),
        "runs": runs,
    }


def _wall_cpu(args: list[str]) -> tuple[float, float]:
    """(wall seconds, CPU seconds of the process and of the children it waited for) of one command."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise subprocess.CalledProcessError(proc.returncode, args)
    return wall, usage.ru_utime + usage.ru_stime
