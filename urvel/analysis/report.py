"""``build``: the whole analysis of a run or sweep folder, rebuilt from the folders alone.

It writes sweep.csv (sweeps only), figures/*.png and report.md, and prints the study's table. Every
file is written under a temp name and renamed; none depends on the clock, so a rebuild gives the same
bytes. A write that fails (a full disk) is RunError, one line: each file is then the old one or the new.
"""

from __future__ import annotations

from pathlib import Path

from urvel.analysis.study import Study, load_study
from urvel.atomic import write_text_atomic
from urvel.errors import RunError
from urvel.runs.folders import describe


def build(folder: Path, table: bool = True) -> Study:
    """(Re)build sweep.csv (sweeps only), figures/*.png and report.md in ``folder``; print the table."""
    from urvel.analysis.figures import drop_stale
    from urvel.analysis.figures.parallel import parallel
    from urvel.analysis.table import csv_text, print_table

    study = load_study(folder)
    try:
        if study.is_sweep:
            write_text_atomic(folder / "sweep.csv", csv_text(study))
        # report.md's text is made while the children draw the figures (the scope waits for them)
        figures, text = parallel(_figures_and_text)(study, folder / "figures")
        drop_stale(folder / "figures", figures)
        write_text_atomic(folder / "report.md", text)
    except OSError as exc:  # a full disk, a read-only folder: one line (each file is whole or absent)
        raise RunError(f"{exc.filename or folder}: cannot write: {describe(exc)}") from None
    if table:
        print_table(study)
    return study


def _figures_and_text(study: Study, out: Path) -> tuple[list[tuple[str, str, str]], str]:
    from urvel.analysis.figures import make_figures
    from urvel.analysis.markdown import markdown

    figures = make_figures(study, out)
    return figures, markdown(study, figures)
