"""The files of runs being stepped: each run's recorders, fed chunk by chunk.

summary.json and series.npz fold each chunk in the loop's own thread, between two chunks: it costs
3.4 µs a step of wall time. On a second thread they cost 8.3 µs, the loop and the writer taking
turns on the GIL (measured against the bare loop). run.mcap and run.rrd are written by a child
process (urvel.recorders.process), fed by a thread of its own (urvel.runs.feed) while the loop steps
on: the loop does not wait on the child's uneven work, and shares the GIL only with that thread's
pickling. ``close`` finishes every file of every run; after any failure ``abort`` drops them all, and
the run folder's temp sibling is removed (urvel.runs.folders).
"""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import suppress
from dataclasses import dataclass
from pathlib import Path

from urvel.atomic import write_text_atomic
from urvel.errors import RunError
from urvel.plan import Plan
from urvel.recorders.summary import SummaryRecorder
from urvel.runs.feed import Feed
from urvel.runs.folders import RunFolder, describe
from urvel.streams import Chunk, Final


@dataclass(frozen=True)
class Outputs:
    """Which files a run writes (summary.json, scenario.yaml and series.npz always)."""

    mcap: bool = True
    rrd: bool = True
    rerun_viewer: str | None = None  # also stream run.rrd to the Rerun viewer at this URL


class Sinks:
    """Every file of the runs ``plans``, written into their folders' temp siblings ``runs[i].tmp``."""

    def __init__(self, plans: Sequence[Plan], runs: Sequence[RunFolder], outputs: Outputs, open_ended=False):
        self.runs = runs
        self.opened = list(plans)
        self.summaries = [
            SummaryRecorder(p, r.tmp / "summary.json") for p, r in zip(plans, runs, strict=True)
        ]
        self.sinks: list[list] = []
        self.feed: Feed | None = None  # the child writer of run.mcap and run.rrd
        from urvel.recorders.series import SeriesRecorder  # series.npz: the decimated curves for figures

        try:
            for p, r, s in zip(plans, runs, self.summaries, strict=True):
                self.sinks.append([s, SeriesRecorder(p, r.tmp / "series.npz", open_ended=open_ended)])
            if outputs.mcap or outputs.rrd:
                self.feed = Feed(runs[0].shown)
                request = ("open", list(plans), [r.tmp for r in runs], outputs.mcap, outputs.rrd)
                # Taken once the child has its imports (started at launch: urvel.recorders.process),
                # while the loop steps the first chunks; the plans are pickled on the feed's thread.
                self.feed.send(*request, outputs.rerun_viewer)
        except OSError as exc:
            self.abort()
            shown = runs[min(len(self.sinks), len(runs) - 1)].shown
            raise RunError(f"{shown}: cannot write: {describe(exc)}") from None
        except BaseException:
            self.abort()
            raise

    def write(self, chunks: Sequence[Chunk]) -> None:
        """Fold one chunk per run into its summary and series; queue them for the child writer."""
        try:
            for run_sinks, chunk in zip(self.sinks, chunks, strict=True):
                for sink in run_sinks:
                    sink.write(chunk)
        except OSError as exc:  # a live session's series spool
            raise RunError(f"{self.runs[0].shown}: write failed: {describe(exc)}") from None
        if self.feed is not None:
            self.feed.write(chunks)

    def close(self, plans: Sequence[Plan], finals: Sequence[Final | None], wall_time_s: float) -> list[dict]:
        """Finish every file; ``plans``: the runs as they happened (a live session's schedule, its
        length). Returns each run's summary."""
        results = []  # the child works through its queue meanwhile: it is waited for last
        try:
            for p, r, run_sinks, s, final in zip(
                plans, self.runs, self.sinks, self.summaries, finals, strict=True
            ):
                s.wall_time_s = wall_time_s / len(plans)
                for sink in run_sinks:
                    sink.plan = p
                for sink in run_sinks[1:]:
                    sink.close(final)
                write_scenario(p, r.tmp / "scenario.yaml")
                s.close(final)
                results.append(s.result(final))
            if self.feed is not None:
                # Only a plan that changed since open (a live session's) is sent again: unpickling a
                # long schedule twice cost a child 50 ms.
                changed = [p if p is not q else None for p, q in zip(plans, self.opened, strict=True)]
                self.feed.finish("close", changed, list(finals))
                self.feed = None
        except OSError as exc:
            raise RunError(f"{self.runs[0].shown}: write failed: {describe(exc)}") from None
        return results

    def abort(self) -> None:
        """Close every writer's file; their temp folder is removed after (urvel.runs.folders)."""
        if self.feed is not None:
            self.feed.abort()
            self.feed = None
        for run_sinks in self.sinks:
            for sink in run_sinks:
                with suppress(Exception):  # a second error (the same full disk) must not hide the first
                    sink.abort()


def write_scenario(plan: Plan, path: Path) -> None:
    write_text_atomic(path, plan.scenario_yaml)
