"""Figures rendered in forked children (urvel.analysis.figures.parallel): the same bytes, errors raised here."""

import errno
import os
import resource
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from urvel.analysis.figures import base
from urvel.analysis.figures.parallel import parallel, submit
from urvel.atomic import temp_path
from urvel.errors import RunError


def draw(name: str, seed: int):
    fig, (ax,) = base.figure(name, 1)
    ax.plot(np.random.default_rng(seed).standard_normal(500).cumsum(), lw=1.0)
    ax.set_title(f"seed {seed}")
    return fig


@parallel
def draw_all(out, names):
    for i, name in enumerate(names):
        base.save(draw(name, i), out / name)


def test_figures_rendered_in_children_are_the_bytes_rendered_in_place(tmp_path):
    """Inside the parallel scope every PNG exists on return and equals, byte for byte, the one drawn in place."""
    names = ["errors.png", "joint_speed.png", "sigma_min.png", "damping.png"]
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    draw_all(tmp_path / "a", names)
    for i, name in enumerate(names):
        base.save(draw(name, i), tmp_path / "b" / name)  # outside the scope: rendered here
    assert sorted(os.listdir(tmp_path / "a")) == sorted(names)
    for name in names:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


@pytest.mark.skipif(not hasattr(os, "fork"), reason="fork only")
def test_a_child_that_cannot_write_raises_its_oserror_here_and_leaves_no_temp_file(tmp_path):
    """A write that fails in a child (file size limit, as a full disk) is an OSError with its errno in the
    parent, and the figures folder holds no partial file."""
    code = textwrap.dedent(
        f"""
        import sys
        sys.path.insert(0, {os.path.dirname(__file__)!r})
        from pathlib import Path
        from test_figures_parallel import draw_all
        try:
            draw_all(Path({str(tmp_path)!r}), ["errors.png", "metrics.png"])
        except OSError as exc:
            print("errno", exc.errno)
        """
    )

    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (4000, 4000))

    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, preexec_fn=limit, timeout=120
    )
    assert done.stdout.split() == ["errno", str(errno.EFBIG)], done.stderr
    assert [p for p in os.listdir(tmp_path) if p.endswith(".partial")] == []


@pytest.mark.skipif(
    not hasattr(os, "sched_setaffinity") or len(os.sched_getaffinity(0)) < 2, reason="2 cores, Linux"
)
def test_a_full_set_of_children_waits_for_whichever_ends_first(tmp_path):
    """With both slots taken (2 cores), the next figure starts once any child ends, not the oldest: here
    the oldest child waits for the third, which would never start if the oldest had to end first."""
    code = textwrap.dedent(
        f"""
        import os, time
        from pathlib import Path
        from urvel.analysis.figures.parallel import parallel, submit

        os.sched_setaffinity(0, sorted(os.sched_getaffinity(0))[:2])  # two slots
        d = Path({str(tmp_path)!r})

        def oldest():
            deadline = time.monotonic() + 30
            while not (d / "third").exists():
                if time.monotonic() > deadline:
                    raise TimeoutError("the third child never started")
                time.sleep(0.01)
            (d / "oldest").write_text("done")

        @parallel
        def go():
            submit(oldest, d / "oldest")
            submit(lambda: (d / "quick").write_text("done"), d / "quick")
            submit(lambda: (d / "third").write_text("done"), d / "third")

        go()
        """
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert sorted(os.listdir(tmp_path)) == ["oldest", "quick", "third"]


@pytest.mark.skipif(not hasattr(os, "fork"), reason="fork only")
def test_a_child_that_fails_or_dies_is_one_runerror_line_naming_its_figure(tmp_path):
    """Any other error of a figure's child (a bug, a bad number) is a RunError, which the CLI prints as one
    ``error:`` line, naming the figure and the error; a child killed by a signal names the signal. No
    partial file is left."""

    def bad_data():
        temp_path(tmp_path / "metrics.png").write_bytes(b"half a PNG")  # as a render cut short would
        raise ValueError("the curve has\nno finite point")

    @parallel
    def fails(render):
        submit(render, tmp_path / "metrics.png")

    with pytest.raises(RunError) as raised:
        fails(bad_data)
    assert str(raised.value) == (
        f"{tmp_path / 'metrics.png'}: the figure could not be drawn: ValueError: the curve has no finite point"
    )
    with pytest.raises(RunError, match=r"metrics\.png: the figure could not be drawn: .* killed by SIGKILL$"):
        fails(lambda: os.kill(os.getpid(), signal.SIGKILL))
    rt = signal.SIGRTMIN + 6  # a real-time signal: it ends a process, and has no name
    with pytest.raises(
        RunError, match=rf"metrics\.png: the figure could not be drawn: .* killed by signal {rt}$"
    ):
        fails(lambda: os.kill(os.getpid(), rt))
    assert os.listdir(tmp_path) == []
