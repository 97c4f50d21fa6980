"""Many long-lived objects made at once (a long schedule's Event models, its Switches), with Python's
cyclic garbage collector paused meanwhile, and then moved straight to its oldest generation.

Each 700 new container objects that survive trigger a young collection, every tenth of those a middle
one, and the middle ones in turn a full collection of every object of the process (~120 000 once
pydantic, numba and Pinocchio are loaded: 40–80 ms). A schedule of 6000 events made ~50 young
collections and, one run in two, a full one. Paused, the new objects would still be walked by the next
young collection and again by a middle one (8–10 ms of the 40 ms that validating and planning 6000
events took, measured in one process, interleaved); ``gc.freeze()`` then
``gc.unfreeze()`` puts every tracked object in the oldest generation at once (two list splices), which
only a full collection walks, and does not bring the next full one closer (it counts the objects the
middle collections move there). They hold no reference cycles (validated data, tuples), so nothing is
held longer; a cycle that is garbage meanwhile waits for the next full collection. A process that froze
its objects itself (the writer process, urvel.recorders.child) keeps them frozen: there the new objects
are only paused for.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def gc_paused() -> Iterator[None]:
    """The cyclic collector off within, as it was after (left off if it was off); what was made within
    is then in the oldest generation (unless objects are frozen: gc.freeze)."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            if not gc.get_freeze_count():
                gc.freeze()
                gc.unfreeze()  # back, into the oldest generation
            gc.enable()
