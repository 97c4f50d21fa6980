"""Many long-lived objects made at once (a long schedule's Event models, its Switches), with Python's
cyclic garbage collector paused meanwhile.

Each 700 new container objects that survive trigger a young collection, every tenth of those a middle
one, and the middle ones in turn a full collection of every object of the process (~120 000 once
pydantic, numba and Pinocchio are loaded: 40–80 ms). A schedule of 6000 events made ~50 young
collections and, one run in two, a full one. Paused, the new objects are looked at once, when the
collector resumes. They hold no reference cycles (validated data, tuples), so nothing is held longer.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def gc_paused() -> Iterator[None]:
    """The cyclic collector off within, as it was after (left off if it was off)."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()
