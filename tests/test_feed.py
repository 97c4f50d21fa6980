"""The child writer's feed (urvel.runs.feed): the loop runs ahead of the child by a bounded amount."""

from __future__ import annotations

import os
import signal
import threading
import time
from itertools import islice
from pathlib import Path

import pytest
from mcap.reader import make_reader

from urvel.errors import RunError
from urvel.plan import build_plan
from urvel.runs.feed import Feed, _nbytes
from urvel.scenario import load
from urvel.simulate import Simulator

EXERCISE = Path(__file__).resolve().parents[1] / "configs" / "exercise_5_4.yaml"


def test_a_stalled_child_holds_the_loop_at_the_in_flight_bound_and_loses_nothing(tmp_path):
    """With the child stopped (SIGSTOP), write() returns for about in_flight_bytes of chunks (plus what
    the pipe holds), then blocks; once the child goes on, every chunk is written, in order."""
    plan = build_plan(load(EXERCISE)[0], str(EXERCISE), EXERCISE.parent)
    chunks = list(islice(Simulator([plan]), 12))  # 12 chunks of 1000 steps, 650 kB each
    bound = 4 * _nbytes(chunks[0])
    feed = Feed(tmp_path, in_flight_bytes=bound)
    feed.send("open", [plan], [tmp_path], True, False, None)
    feed.wait()
    assert feed.child is not None
    pid = feed.child.proc.pid
    os.kill(pid, signal.SIGSTOP)
    written = []

    def loop():
        for c in chunks:
            feed.write(c)
            written.append(len(written))

    try:
        stepper = threading.Thread(target=loop)
        stepper.start()
        time.sleep(2.0)
        held = len(written)
        pipe_chunks = (1 << 20) // _nbytes(chunks[0]) + 2  # what the 1 MiB pipe and the frame being read take
        assert 4 <= held <= 4 + pipe_chunks < len(chunks), held
    finally:
        os.kill(pid, signal.SIGCONT)
    stepper.join(timeout=60)
    assert len(written) == len(chunks)
    feed.finish("close", [None], [None])  # an interrupted run: the steps written so far
    with open(tmp_path / "run.mcap", "rb") as f:
        times = [m.log_time for _, _, m in make_reader(f).iter_messages(topics=["/joint_states"])]
    assert len(times) == 12_000 and times == sorted(set(times))


def test_a_hung_child_is_killed_and_is_one_error_not_a_hung_run(tmp_path):
    """A child that takes nothing (SIGSTOP) for stall_s: write() raises RunError, one line naming the
    writer, within a few seconds; abort() then returns and the child is gone."""
    plan = build_plan(load(EXERCISE)[0], str(EXERCISE), EXERCISE.parent)
    chunks = list(islice(Simulator([plan]), 12))
    feed = Feed(tmp_path, in_flight_bytes=2 * _nbytes(chunks[0]))
    feed.send("open", [plan], [tmp_path], True, True, None)
    feed.wait()  # a new child imports Rerun first: the short stall is for what follows
    feed.stall_s = 1.0
    assert feed.child is not None
    child = feed.child.proc
    os.kill(child.pid, signal.SIGSTOP)
    t0 = time.monotonic()
    with pytest.raises(RunError) as caught:
        for c in chunks:
            feed.write(c)
    assert time.monotonic() - t0 < 10.0
    message = str(caught.value)
    assert "\n" not in message and "writer process took no request for 1 s and was killed" in message
    feed.abort()
    assert child.poll() is not None and time.monotonic() - t0 < 30.0


def test_an_abort_while_the_child_is_hung_ends_it_within_the_stall(tmp_path):
    """The loop fails for a reason of its own while the child takes nothing (SIGSTOP): abort() sends
    nothing more, kills the child after stall_s, and returns."""
    plan = build_plan(load(EXERCISE)[0], str(EXERCISE), EXERCISE.parent)
    chunks = list(islice(Simulator([plan]), 6))
    feed = Feed(tmp_path, in_flight_bytes=64 << 20)
    feed.send("open", [plan], [tmp_path], True, True, None)
    feed.wait()
    feed.stall_s = 1.0
    assert feed.child is not None
    child = feed.child.proc
    os.kill(child.pid, signal.SIGSTOP)
    for c in chunks:  # all queued: more than the pipe holds, less than the bound
        feed.write(c)
    t0 = time.monotonic()
    feed.abort()
    assert time.monotonic() - t0 < 10.0 and child.poll() is not None
