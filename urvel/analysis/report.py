"""``build``: the whole analysis of a run or sweep folder, rebuilt from the folders alone.

It writes sweep.csv (sweeps only), figures/*.png and report.md, and prints the study's table. Every
file is written under a temp name and renamed; none depends on the clock, so a rebuild gives the same
bytes.
"""

from __future__ import annotations

from pathlib import Path

from urvel.analysis.study import Study, load_study
from urvel.atomic import write_text_atomic


def build(folder: Path, table: bool = True) -> Study:
    """(Re)build sweep.csv (sweeps only), figures/*.png and report.md in ``folder``; print the table."""
    from urvel.analysis.figures import make_figures
    from urvel.analysis.markdown import markdown
    from urvel.analysis.table import csv_text, print_table

    study = load_study(folder)
    if study.is_sweep:
        write_text_atomic(folder / "sweep.csv", csv_text(study))
    figures = make_figures(study, folder / "figures")
    write_text_atomic(folder / "report.md", markdown(study, figures))
    if table:
        print_table(study)
    return study
