"""Messages over a pipe between urvel and its child writer: a pickle whose arrays travel beside it.

A frame is a header (the pickle's length, the number of buffers, each buffer's length, little-endian
uint64 but the count, uint32), the pickle (protocol 5), then each out-of-band buffer's bytes. A chunk's
arrays (650 kB a chunk of 1000 steps) are thus never copied into the pickle: they go from the loop's
arrays to the pipe in one ``writev`` and are read into the buffers the child's arrays then use. In-band
pickling cost 1.4 µs a step on the sending side and as much again to unpickle (make bench).
"""

from __future__ import annotations

import os
import pickle
import select
import struct
from typing import Any

_HEAD = struct.Struct("<QI")
_IOV_MAX = 512  # parts per writev (Linux allows 1024)


def send(fd: int, message: object) -> None:
    """Write ``message`` as one frame (blocks while the pipe is full)."""
    buffers: list[pickle.PickleBuffer] = []
    data = pickle.dumps(message, protocol=5, buffer_callback=buffers.append)
    raws = [b.raw() for b in buffers]
    head = _HEAD.pack(len(data), len(raws)) + struct.pack(f"<{len(raws)}Q", *(r.nbytes for r in raws))
    parts = [v for v in (memoryview(head), memoryview(data), *raws) if v.nbytes]
    while parts:
        n = os.writev(fd, parts[:_IOV_MAX])
        while parts and n >= parts[0].nbytes:  # drop what was written whole, keep a part's rest
            n -= parts.pop(0).nbytes
        if n:
            parts[0] = parts[0][n:]


def recv(fd: int, timeout_s: float | None = None) -> Any:
    """Read one frame; EOFError when the other end is closed, TimeoutError after ``timeout_s`` idle."""
    n, count = _HEAD.unpack(_read_exact(fd, _HEAD.size, timeout_s))
    sizes = struct.unpack(f"<{count}Q", _read_exact(fd, 8 * count, timeout_s))
    data = _read_exact(fd, n, timeout_s)
    return pickle.loads(data, buffers=[_read_exact(fd, k, timeout_s) for k in sizes])


def _read_exact(fd: int, n: int, timeout_s: float | None) -> bytearray:
    buf = bytearray(n)
    view, got = memoryview(buf), 0
    while got < n:
        if timeout_s is not None and not select.select([fd], [], [], timeout_s)[0]:
            raise TimeoutError
        k = os.readv(fd, [view[got:]])
        if k == 0:
            raise EOFError
        got += k
    return buf
