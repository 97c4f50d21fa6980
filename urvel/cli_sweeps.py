"""``urvel sweep`` and ``urvel report``: many variants of a scenario, and the comparison of their folders.

Registered on the app by urvel.cli; like every command, each imports what it needs inside its body.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from urvel.cli_options import (
    LawOpt,
    ScenarioArg,
    SetOpt,
    default_scenario,
    folder_option,
    guarded,
    load_law,
)


@guarded
def sweep(
    axis: Annotated[
        str,
        typer.Argument(
            metavar="AXIS",
            help="lambda | weights | grid (the sweep: section, random draws too) | a dotted path (simulation.dt …).",
        ),
    ],
    scenario: ScenarioArg = None,
    values: Annotated[
        str | None,
        typer.Option(
            metavar="LIST", help="Comma-separated: 0,0.01,0.05 (λ), 1:0.1,1:1 (weights), ur5,ur10 …"
        ),
    ] = None,
    jobs: Annotated[
        int | None,
        typer.Option(
            min=1,
            metavar="N",
            help="Local Dask worker processes; default: the cores; 1 runs in this process.",
        ),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            metavar="ADDRESS",
            help="Run on a running Dask cluster, tcp://HOST:PORT of its `dask scheduler` (default: "
            "$DASK_SCHEDULER_ADDRESS). Its workers need the same urvel and numpy; with --record they "
            "write the run folders themselves, so the sweep folder must be on a file system they share.",
        ),
    ] = None,
    resume: Annotated[
        bool,
        typer.Option(
            "--resume", help="Run only the variants an interrupted sweep into --out has not finished."
        ),
    ] = False,
    record: Annotated[
        bool,
        typer.Option(
            "--record/--no-record",
            help="Write each variant's MCAP and .rrd (on a cluster: into a folder its workers share).",
        ),
    ] = True,
    out: Annotated[
        Path | None,
        typer.Option(
            parser=folder_option, metavar="DIR", help="Sweep folder; default recordings/<name>-sweep-<axis>/."
        ),
    ] = None,
    set_: SetOpt = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar, no table.")] = False,
    law: LawOpt = None,
) -> None:
    """Run every variant of a sweep, then write sweep.csv, figures/*.png and report.md."""
    from dataclasses import replace

    if record and jobs == 1 and scheduler is None:  # in this process: its child writer starts first
        from urvel.recorders.process import prestart

        prestart()
    from urvel import signals
    from urvel.analysis.report import build
    from urvel.analysis.study import RunData, Study
    from urvel.analysis.table import csv_text
    from urvel.atomic import write_text_atomic
    from urvel.control.user import check_damping
    from urvel.errors import RunError
    from urvel.runs.folders import describe
    from urvel.runs.runner import Outputs
    from urvel.sweeps.variants import plan_sweep, run_sweep

    user_law = load_law(law)
    plan = replace(plan_sweep(axis, scenario or default_scenario(), values, set_), law=user_law)
    check_damping(user_law, [v.plan for v in plan.variants], plan.file)
    out_dir = out or plan.default_out
    axes = tuple(a.name for a in plan.axes)
    warned = False

    def warn() -> None:  # a swept value that the schedule sets again; once the folder has been accepted,
        nonlocal warned  # so that bad input (a refused --resume) stays one line
        if not warned:
            warned = True
            for line in plan.warnings:
                typer.echo(line, err=True)

    def rows(done: list) -> None:  # sweep.csv as the batches finish; `build` rewrites it from the folders
        warn()
        runs = tuple(RunData(out_dir / v.label, v.label, dict(v.values), s, {}, None) for v, s in done)
        try:
            write_text_atomic(out_dir / "sweep.csv", csv_text(Study(out_dir, axes, runs)))
        except OSError as exc:
            raise RunError(f"{out_dir / 'sweep.csv'}: cannot write: {describe(exc)}") from None

    from urvel.analysis.figures.base import warm_up
    from urvel.sweeps.cluster import scheduler_address
    from urvel.sweeps.run import local_workers

    if scheduler_address(scheduler) is None and local_workers(jobs) > 1:
        warm_up()  # the report's set-up overlaps the local workers' simulation (see warm_up)
    with signals.deferred() as stop:
        interrupted = run_sweep(
            plan, out_dir, Outputs(mcap=record, rrd=record), jobs, not quiet, scheduler, resume, rows
        )
    warn()
    if interrupted:
        typer.echo(
            "interrupted: the finished variants are kept; finish with the same command and --resume", err=True
        )
        raise typer.Exit(signals.exit_code(stop.signum))
    build(out_dir, table=not quiet)
    if not quiet:
        typer.echo(f"written to {out_dir}/ (sweep.csv, report.md, figures/)")


@guarded
def report(
    folder: Annotated[Path, typer.Argument(metavar="FOLDER", help="A run or sweep folder.")],
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No table.")] = False,
) -> None:
    """Rebuild the table, sweep.csv, figures and report.md of a run or sweep folder, without re-running."""
    from urvel.analysis.report import build

    build(folder, table=not quiet)
