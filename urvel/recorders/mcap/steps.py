"""The message records of a chunk's steps, laid out in one reused buffer: the per-step template tiled
once, then per chunk only its slots written, through typed strided views.

The buffer holds ``rows`` steps of ``len(template)`` bytes; every byte outside a slot is the template's
and never changes, and every slot of the steps being written is overwritten, so the buffer is filled
with the template once (not per chunk: that copy and its page faults were 1–3 µs a step). A slot is an
unaligned ``<f8``, ``<i4``/``<u4`` or ``<u4``/``<u8`` view of the buffer (stride: one step), so its
values are written as numbers, without an intermediate byte array.
"""

from __future__ import annotations

import numpy as np

# A Message record's variable part (its sequence, log time, publish time) and builtin_interfaces/Time,
# as (name, offset, dtype) fields.
RECORD_FIELDS = (("seq", 0, "<u4"), ("log", 4, "<u8"), ("pub", 12, "<u8"))
STAMP_FIELDS = (("sec", 0, "<i4"), ("nanosec", 4, "<u4"))
RECORD_BYTES, STAMP_BYTES = 20, 8


class StepBuffer:
    """``rows`` steps of ``template``; ``views(n)`` gives per slot and offset the typed view of n steps."""

    def __init__(self, template: np.ndarray, rows: int):
        self.step_bytes = len(template)
        self.buf = np.empty((rows, self.step_bytes), dtype=np.uint8)
        self.buf[:] = template

    def doubles(self, offset: int, width: int, n: int) -> np.ndarray:
        """The (n, width/8) float64 view at ``offset`` of every step."""
        return self._view(offset, np.dtype("<f8"), (n, width // 8), (self.step_bytes, 8))

    def fields(self, offset: int, fields: tuple, n: int) -> dict[str, np.ndarray]:
        """The (n,) views of a record's or stamp's fields at ``offset``."""
        return {
            name: self._view(offset + at, np.dtype(kind), (n,), (self.step_bytes,))
            for name, at, kind in fields
        }

    def _view(self, offset: int, dtype: np.dtype, shape: tuple, strides: tuple) -> np.ndarray:
        return np.ndarray(shape, dtype=dtype, buffer=self.buf, offset=offset, strides=strides)

    def records(self, n: int) -> memoryview:
        """The first n steps' bytes, as written."""
        return memoryview(self.buf[:n].reshape(-1).data)
