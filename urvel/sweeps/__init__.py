"""Sweeps: axes expanded into validated variants (``variants``), run batch by batch into one sweep
folder (``run``), across worker processes (``pool``).
"""
