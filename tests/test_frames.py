"""Frames between urvel and its child writer (urvel.recorders.frames): what is sent is what is read."""

from __future__ import annotations

import os
import threading

import numpy as np
import pytest

from urvel.recorders.frames import recv, send
from urvel.simulate import run_arrays
from urvel.streams import Chunk, rows


def _through_a_pipe(message: object) -> object:
    """``message`` sent on a thread into a real pipe (64 kB, far smaller than the frame) and read back."""
    r, w = os.pipe()
    try:
        sender = threading.Thread(target=send, args=(w, message))
        sender.start()
        got = recv(r, timeout_s=30)
        sender.join()
        return got
    finally:
        os.close(r)
        os.close(w)


def test_a_chunk_comes_back_bit_for_bit():
    """A simulated chunk (arrays of every kind of layout the loop gives) and a slice of it come back with
    every field equal to the bit, in its dtype and shape, and writable."""
    from test_mcap import _plan

    (run,), _ = run_arrays([_plan()])
    part = rows(run, 10, 60)
    kind, (whole, sliced) = _through_a_pipe(("write", [run, part]))
    assert kind == "write"
    for sent, got in ((run, whole), (part, sliced)):
        for name in Chunk.__dataclass_fields__:
            a, b = getattr(sent, name), getattr(got, name)
            assert a.dtype == b.dtype and a.shape == b.shape, name
            assert a.tobytes() == b.tobytes(), name
        assert got.q.flags.writeable


@pytest.mark.parametrize(
    "array",
    [
        np.zeros(0),
        np.arange(12.0).reshape(3, 4).T,
        np.arange(24.0).reshape(2, 3, 4)[:, ::2],
        np.ones(300_000),
    ],
    ids=["empty", "fortran", "strided", "2.4 MB"],
)
def test_arrays_of_any_layout_come_back_equal(array):
    """Empty, Fortran-ordered, strided and larger-than-the-pipe arrays come back equal, beside plain values."""
    got = _through_a_pipe({"a": array, "n": 3, "s": "x"})
    assert got["n"] == 3 and got["s"] == "x"
    np.testing.assert_array_equal(got["a"], array)


def test_a_closed_pipe_is_end_of_file():
    """Reading a pipe whose writer closed before a whole frame arrived raises EOFError, never waits."""
    r, w = os.pipe()
    os.write(w, b"\x05\x00")
    os.close(w)
    with pytest.raises(EOFError):
        recv(r, timeout_s=5)
    os.close(r)
