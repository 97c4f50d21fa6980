"""Analysis of run and sweep folders: the summary metrics, and everything built from them.

| module | what |
|---|---|
| ``metrics`` | the table of summary metrics: key, unit, meaning, how a run computes it, how each output shows it |
| ``study`` | a run or sweep folder read back: its runs, ordered by their swept values |
| ``labels`` | how axes, variants and values read in tables and figures |
| ``table`` | sweep.csv and the terminal table of a study |
| ``markdown`` | report.md |
| ``stats``, ``stats_markdown`` | a Monte-Carlo sweep: its samples grouped by the other axes; their report.md |
| ``figures`` | the PNG figures: curves against time, the metrics against the swept value, a Monte-Carlo sweep's statistics |
| ``report`` | ``build``: all of the above for one folder (``urvel report``, and the end of a sweep) |

``metrics`` is a leaf (numpy only) that the summary recorder imports; nothing here imports a recorder
but ``load_series`` (series.npz); files are written through ``urvel.atomic``.
"""
