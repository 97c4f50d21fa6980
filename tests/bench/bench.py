"""urvel's speed and memory benchmark (`make bench`): every figure beside the Pinocchio floor of the same run.

The machine is shared and noisy, so each figure is the median of several repeats and is shown as a ratio
to the floor measured in this process, in this run: ratios are stable where absolute times are not. The
floor is measured just before and after every timed run of the loop (single, the sweeps: Floor.beside)
and the ratios use the median of all those samples. On the 2-core VM the floor is bimodal (about 3 or
about 5 µs a step, switching within seconds); ratios to the floor beside each run were no steadier
(the CLI sweep's ranged 4.3–5.9× over five runs, against 3.7–4.3× to the median), so each run's own
floor is only written to bench.json.

    floor       computeJointJacobians + updateFramePlacements + getFrameJacobian(LOCAL_WORLD_ALIGNED) on
                the exercise run's own configurations, in µs/step
    single      the exercise scenario, one run, no MCAP/.rrd (summary.json and series.npz are written)
    recorded    the same with MCAP and .rrd (written by the child writer process, started first as the CLI does)
    sweep       32 λ variants of the exercise, no recording, stepped as one batch: µs per run-step
    cli sweep   the same from the CLI, `--jobs 1 --no-record`, sweep.csv, figures and report.md included
    events      a 6000-event schedule against the exercise's own 6 events (tests/bench/bench_extra.py)
    help        `urvel --help` over a bare `python -c pass`
    dask        256 variants, --jobs 2 against one core; Dask's overhead per variant (tests/bench/bench_dask.py)
    peers       the same task in roboticstoolbox-python, pink and a naive numpy loop (tests/bench/peers.py)
    memory      peak RSS of a recorded run of 10 000 steps against 1 000 000 steps (subprocesses)
    start-up    `urvel run --help` and a 1-step run, wall time (subprocesses)

Run: make bench   (or .venv/bin/python tests/bench/bench.py [--out bench.json] [--skip-peers])
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import bench_dask
import bench_extra
import numpy as np
import pinocchio as pin

from urvel.plan import build_plan
from urvel.recorders import process
from urvel.runs.runner import Outputs, run_plans
from urvel.scenario import load
from urvel.simulate import run_arrays
from urvel.sweeps.variants import plan_sweep, run_sweep

ROOT = Path(__file__).resolve().parents[2]
EXERCISE = ROOT / "configs" / "exercise_5_4.yaml"
URVEL = Path(sys.executable).with_name("urvel")
SWEEP_LAMBDAS = [0.0, *np.geomspace(1e-3, 0.2, 31).round(6).tolist()]  # 32 values, 0 (the fallback) first
TARGETS = {  # name: (what is compared, bound, "max" or "min")
    "single": ("single / floor", 4.0, "max"),
    "recorded": ("recorded / single", 1.5, "max"),
    "sweep": ("sweep per run-step / floor", 3.0, "max"),
    "cli_sweep": ("CLI sweep per run-step, figures and report included / floor", 4.0, "max"),
    "events": ("6000 events / 6 events, unrecorded", 1.2, "max"),
    "events_recorded": ("6000 events / 6 events, recorded", 1.2, "max"),
    "help": ("`urvel --help` - bare interpreter [s]", 0.3, "max"),
    "memory": ("RSS 1M steps / RSS 10k steps", 2.0, "max"),
    "peers": ("each peer / urvel single", 5.0, "min"),
}


def exercise_plan(overrides: list[str] = ()):
    scenario, _ = load(EXERCISE, list(overrides))
    return build_plan(scenario, str(EXERCISE), EXERCISE.parent)


class Floor:
    """The bare Pinocchio loop on fixed configurations; measured again between the other items."""

    def __init__(self, plan, q: np.ndarray):
        self.model = plan.robot.model
        self.data = self.model.createData()
        self.tool = plan.robot.tool_frame_id
        self.q = [np.ascontiguousarray(x) for x in q]
        self.samples: list[float] = []

    def measure(self, repeats: int = 3) -> float:
        """µs/step: the median of ``repeats`` passes over the configurations."""
        us = statistics.median(self._passes(repeats))
        self.samples.append(us)
        return us

    def beside(self, fn, passes: int = 5) -> tuple[float, float]:
        """Wall seconds of ``fn()``, and the floor [µs/step] of its moment: the median of ``passes``
        passes just before it and as many just after. On this shared machine the floor moves by 2×
        within a run, in bursts shorter than a pass or two: the median of ten leaves those out."""
        before = self._passes(passes)
        t0 = time.perf_counter()
        fn()
        seconds = time.perf_counter() - t0
        us = statistics.median(before + self._passes(passes))
        self.samples.append(us)
        return seconds, us

    def _passes(self, n: int) -> list[float]:
        model, data, tool, rf = self.model, self.data, self.tool, pin.LOCAL_WORLD_ALIGNED
        out = []
        for _ in range(n):
            t0 = time.perf_counter()
            for q in self.q:
                pin.computeJointJacobians(model, data, q)
                pin.updateFramePlacements(model, data)
                pin.getFrameJacobian(model, data, tool, rf)
            out.append((time.perf_counter() - t0) / len(self.q) * 1e6)
        return out

    @property
    def us_per_step(self) -> float:
        return statistics.median(self.samples)


def bench_runs(plan, tmp: Path, floor: Floor, repeats: int) -> dict:
    """µs/step of the exercise, as `urvel run` does it, without and with the recorders; interleaved, so
    that a busy moment of the shared machine hits both alike, and each unrecorded run beside a floor
    measurement (its ratio to that floor is kept for bench.json). The child writer is warm, as a CLI run's is once its plan is built (it is started
    first: urvel.recorders.process)."""
    times: dict[str, list[float]] = {"single": [], "recorded": [], "floor": []}
    for _ in range(repeats):
        seconds, floor_us = floor.beside(
            lambda: run_plans([plan], [tmp / "single"], Outputs(mcap=False, rrd=False))
        )
        times["single"].append(seconds / plan.n_steps * 1e6)
        times["floor"].append(floor_us)
        t0 = time.perf_counter()
        run_plans([plan], [tmp / "recorded"], Outputs())
        times["recorded"].append((time.perf_counter() - t0) / plan.n_steps * 1e6)
    return {
        "single": statistics.median(times["single"]),
        "recorded": statistics.median(times["recorded"]),
        "single_over_floor": _median_ratio(times["single"], times["floor"]),
        "recorded_over_single": _median_ratio(times["recorded"], times["single"]),
        "samples_us": times,
    }


def _median_ratio(values: list[float], references: list[float]) -> float:
    """The median of the paired ratios value / reference (each pair measured at the same moment)."""
    return statistics.median(v / r for v, r in zip(values, references, strict=True))


def _per_run_step_over_floor(pairs: list[tuple[float, float]], run_steps: int) -> float:
    """The median, over (seconds, floor µs/step) pairs, of the µs per run-step over its floor."""
    return statistics.median(seconds / run_steps * 1e6 / floor_us for seconds, floor_us in pairs)


def bench_sweep(tmp: Path, floor: Floor, jobs: int, repeats: int) -> dict:
    """Wall seconds of a 32-variant λ sweep of the exercise, no recording, each beside the floor."""
    values = ",".join(str(v) for v in SWEEP_LAMBDAS)
    sweep = plan_sweep("lambda", EXERCISE, values)
    pairs = [
        floor.beside(lambda: run_sweep(sweep, tmp / f"sweep{jobs}", jobs=jobs, progress=False))
        for _ in range(repeats)
    ]
    return {"seconds": statistics.median(s for s, _ in pairs), "pairs": pairs}


def peak_rss_mb(args: list[str]) -> tuple[float, float]:
    """Run `urvel ARGS` in a subprocess; return its peak RSS [MB] with its child writer's, and its wall time [s].

    The peak is each process's VmHWM, polled from /proc while it runs: getrusage's ru_maxrss would report
    at least this (large) process's RSS, which a forked child inherits across exec.
    """
    t0 = time.perf_counter()
    proc = subprocess.Popen([str(URVEL), *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    peaks: dict[int, int] = {}
    while proc.poll() is None:
        for pid in (proc.pid, *_children(proc.pid)):
            try:
                for line in Path(f"/proc/{pid}/status").read_text().splitlines():
                    if line.startswith("VmHWM:"):
                        peaks[pid] = max(peaks.get(pid, 0), int(line.split()[1]))
            except (OSError, ValueError):  # it exited between poll() and the read
                pass
        time.sleep(0.01)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"bench: urvel {' '.join(args)} failed: {proc.stderr.read().decode()}")
    return sum(peaks.values()) / 1024, wall


def _children(pid: int) -> list[int]:
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                if int(Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    out.append(int(entry))
            except (OSError, IndexError, ValueError):
                pass
    return out


def bench_memory(tmp: Path) -> dict:
    out = {}
    for steps in (10_000, 1_000_000):
        folder = tmp / f"mem{steps}"
        overrides = ["--set", f"simulation.duration={steps * 0.002}", "--set", "schedule=[]"]
        rss, wall = peak_rss_mb(["run", str(EXERCISE), "--out", str(folder), *overrides])
        sizes = {p.name: p.stat().st_size for p in folder.iterdir()}
        out[steps] = {"peak_rss_mb": rss, "wall_s": wall, "bytes": sizes}
        for p in folder.iterdir():  # a million recorded steps is about 0.7 GB
            p.unlink()
    return out


def bench_startup(tmp: Path) -> dict:
    one_step = ["run", str(EXERCISE), "--out", str(tmp / "one"), "--set", "simulation.duration=0.002"]
    one_step += ["--set", "schedule=[]"]
    return {
        "help_s": statistics.median(peak_rss_mb(["run", "--help"])[1] for _ in range(3)),
        "one_step_run_s": statistics.median(peak_rss_mb(one_step)[1] for _ in range(3)),
    }


def bench_peers() -> list[dict]:
    sys.path.insert(0, str(Path(__file__).parent))
    import peers

    return peers.run_all()


def verdict(key: str, value: float) -> str:
    _, bound, kind = TARGETS[key]
    ok = value <= bound if kind == "max" else value >= bound
    return f"{'met' if ok else 'NOT met'} ({'≤' if kind == 'max' else '≥'} {bound:g})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("bench.json"))
    parser.add_argument("--skip-peers", action="store_true", help="leave out the peer libraries")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--quick",
        action="store_true",
        help="only the loop, recording, sweep, events and start-up: no Dask, memory or peers",
    )
    args = parser.parse_args()

    from rich.console import Console
    from rich.table import Table

    console = Console(width=max(110, Console().width))
    process.prestart()  # its imports overlap the floor's measurement, as a CLI run's overlap the plan build
    load_start = os.getloadavg()
    plan = exercise_plan()
    (chunk,), _ = run_arrays([plan])
    floor = Floor(plan, chunk.q)
    floor.measure(args.repeats)
    result: dict = {
        "machine": {
            "cpu": _cpu_name(),
            "cores": os.cpu_count(),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "pinocchio": pin.__version__,
        },
        "steps": plan.n_steps,
    }
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        console.print("[dim]single and recorded runs …[/]")
        runs = bench_runs(plan, tmp, floor, args.repeats)
        console.print("[dim]32-variant λ sweep …[/]")
        sweep_1 = bench_sweep(tmp, floor, 1, 3)
        console.print("[dim]the same sweep from the CLI, figures and report included …[/]")
        cli_sweep = bench_extra.bench_cli_sweep(tmp, SWEEP_LAMBDAS, floor.beside)
        console.print("[dim]6000 schedule events …[/]")
        events = bench_extra.bench_events(tmp)
        help_s = bench_extra.bench_help()
        floor.measure()
        dask, memory = None, None
        if not args.quick:
            console.print("[dim]Dask: 256 variants on 2 workers and on one core; overhead per variant …[/]")
            dask = bench_dask.measure()
            floor.measure()
            console.print("[dim]memory: 10 000 and 1 000 000 recorded steps …[/]")
            memory = bench_memory(tmp)
        startup = bench_startup(tmp)
        floor.measure()
    skip_peers = args.skip_peers or args.quick
    peer_rows = [] if skip_peers else (console.print("[dim]peers …[/]"), bench_peers())[1]

    f = floor.us_per_step
    run_steps = len(SWEEP_LAMBDAS) * plan.n_steps
    sweep_us = sweep_1["seconds"] / run_steps * 1e6
    cli_sweep_us = cli_sweep["total_s"] / run_steps * 1e6
    ratios = {  # against the median floor (see the module docstring); each run's own floor: paired_ratios
        "single": runs["single"] / f,
        "recorded": runs["recorded_over_single"],
        "sweep": sweep_us / f,
        "cli_sweep": cli_sweep_us / f,
        "events": events["unrecorded"]["ratio"],
        "events_recorded": events["recorded"]["ratio"],
        "help": help_s["help_over_bare_s"],
    }
    if memory is not None:
        ratios["memory"] = memory[1_000_000]["peak_rss_mb"] / memory[10_000]["peak_rss_mb"]
    ok_peers = [p for p in peer_rows if p.get("status") == "ok"]
    if ok_peers:
        ratios["peers"] = min(p["us_per_step"] for p in ok_peers) / runs["single"]
    result.update(
        floor_us_per_step=f,
        floor_samples_us=floor.samples,
        single_us_per_step=runs["single"],
        recorded_us_per_step=runs["recorded"],
        sweep_variants=len(SWEEP_LAMBDAS),
        sweep_us_per_run_step=sweep_us,
        sweep_jobs1_s=sweep_1,
        cli_sweep=cli_sweep,
        events=events,
        help=help_s,
        load_average={"start": load_start, "end": os.getloadavg()},
        dask=dask,
        memory=memory,
        startup=startup,
        peers=peer_rows,
        ratios=ratios,
        paired_ratios={
            "single": runs["single_over_floor"],
            "sweep": _per_run_step_over_floor(sweep_1["pairs"], run_steps),
            "cli_sweep": _per_run_step_over_floor([(w, fl) for w, _, fl in cli_sweep["runs"]], run_steps),
        },
        targets={k: verdict(k, v) for k, v in ratios.items()},
    )
    args.out.write_text(json.dumps(result, indent=2, default=str) + "\n")

    table = Table(title=f"urvel bench: exercise scenario, {plan.n_steps} steps; {result['machine']['cpu']}")
    for col in ("item", "measured", "× floor", "target"):
        table.add_column(col, justify="left" if col in ("item", "target") else "right")
    table.add_row("floor (Pinocchio), median", f"{f:.2f} µs/step", "1.0", "")
    table.add_row(
        "single run",
        f"{runs['single']:.2f} µs/step",
        f"{ratios['single']:.1f}",
        verdict("single", ratios["single"]),
    )
    table.add_row(
        "single run recorded",
        f"{runs['recorded']:.2f} µs/step",
        f"{runs['recorded'] / f:.1f}",
        f"{ratios['recorded']:.2f}× single: {verdict('recorded', ratios['recorded'])}",
    )
    table.add_row(
        "sweep, 32 λ, --jobs 1",
        f"{sweep_us:.2f} µs/run-step",
        f"{ratios['sweep']:.1f}",
        verdict("sweep", ratios["sweep"]),
    )
    table.add_row(
        "sweep, 32 λ, CLI end to end",
        f"{cli_sweep_us:.2f} µs/run-step ({cli_sweep['total_s']:.1f} s; report {cli_sweep['report_s']:.1f} s)",
        f"{ratios['cli_sweep']:.1f}",
        verdict("cli_sweep", ratios["cli_sweep"]),
    )
    for key, name in (("events", "unrecorded"), ("events_recorded", "recorded")):
        e = events[name]
        table.add_row(
            f"6000 events, {name}",
            f"{e['events_s']:.2f} s against {e['base_s']:.2f} s",
            "",
            f"{e['ratio']:.2f}×: {verdict(key, e['ratio'])}",
        )
    table.add_row(
        "`urvel --help`",
        f"{help_s['help_s']:.2f} s (bare {help_s['bare_s']:.2f} s; run --help {help_s['run_help_s']:.2f} s)",
        "",
        f"+{help_s['help_over_bare_s']:.2f} s: {verdict('help', help_s['help_over_bare_s'])}",
    )
    for item, measured, target in bench_dask.rows(dask) if dask is not None else ():
        table.add_row(item, measured, "", target)
    for p in peer_rows:
        if p.get("status") == "ok":
            us = p["us_per_step"]
            table.add_row(
                f"peer: {p['name']}",
                f"{us:.1f} µs/step",
                f"{us / f:.1f}",
                f"urvel {us / runs['single']:.1f}× faster: {'met' if us / runs['single'] >= 5 else 'NOT met'} (≥ 5)",
            )
        else:
            table.add_row(f"peer: {p['name']}", "unavailable", "", p.get("reason", "")[:60])
    if memory is not None:
        m10k, m1m = memory[10_000], memory[1_000_000]
        table.add_row(
            "memory, recorded",
            f"{m10k['peak_rss_mb']:.0f} MB → {m1m['peak_rss_mb']:.0f} MB",
            "",
            f"10k → 1M steps {ratios['memory']:.2f}×: {verdict('memory', ratios['memory'])}",
        )
    table.add_row(
        "start-up", f"--help {startup['help_s']:.2f} s, 1 step {startup['one_step_run_s']:.2f} s", "", ""
    )
    console.print(table)
    la, lb = result["load_average"]["start"], result["load_average"]["end"]
    console.print(
        f"machine: {result['machine']['cpu']}, {result['machine']['cores']} cores; 1-min load {la[0]:.1f} → {lb[0]:.1f}"
    )
    console.print(f"written {args.out}")


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


if __name__ == "__main__":  # the sweep's worker processes import this file: keep the entry point guarded
    main()
