"""The FIFO that the Rerun SDK writes run.rrd through (urvel.recorders.pipe): every byte reaches the file,
by splice(2) or, where a file system refuses it, by read and write."""

import errno
import os
import threading

import pytest

from urvel.recorders import pipe


def _write_through(tmp_path, payload: bytes) -> bytes:
    """Write ``payload`` into a PipedFile's FIFO from another thread, as the SDK does; return the file."""
    piped = pipe.PipedFile(tmp_path / "run.rrd")

    def sdk():
        with open(piped.fifo, "wb") as f:
            for i in range(0, len(payload), 70_001):  # uneven writes, more than a pipe's worth in all
                f.write(payload[i : i + 70_001])

    writer = threading.Thread(target=sdk)
    writer.start()
    writer.join()
    piped.close()
    assert not piped.fifo.exists()
    return (tmp_path / "run.rrd").read_bytes()


PAYLOAD = os.urandom(3 << 20)


def test_every_byte_written_into_the_fifo_is_in_the_file(tmp_path, monkeypatch):
    """What the SDK writes into the FIFO is the file, byte for byte; on Linux, moved by splice(2)."""
    moved = []
    if hasattr(os, "splice"):
        splice = os.splice
        monkeypatch.setattr(pipe.os, "splice", lambda *a, **k: moved.append(splice(*a, **k)) or moved[-1])
    assert _write_through(tmp_path, PAYLOAD) == PAYLOAD
    assert sum(moved) == (len(PAYLOAD) if hasattr(os, "splice") else 0)


@pytest.mark.skipif(not hasattr(os, "splice"), reason="splice(2): Linux")
def test_a_file_system_without_splice_gets_the_same_bytes_by_read_and_write(tmp_path, monkeypatch):
    """Where splice(2) is refused (EINVAL: a file system without it), the bytes are copied instead."""
    calls = []

    def refused(*args, **kwargs):
        calls.append(args)
        raise OSError(errno.EINVAL, "Invalid argument")

    monkeypatch.setattr(pipe.os, "splice", refused)
    assert _write_through(tmp_path, PAYLOAD) == PAYLOAD
    assert len(calls) == 1  # refused once, then copied
