"""Sweeps: axes expanded into validated variants (``variants``), cut into batches (``batches``), run in
this process or on a Dask cluster (``execute``, ``cluster``) into one sweep folder (``run``, ``manifest``).
"""
