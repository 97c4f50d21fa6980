"""The child process that writes run.mcap and run.rrd: its death, the terminal's Ctrl-C, its lifetime."""

import os
import signal
from pathlib import Path

import pytest
from helpers import invoke, urvel
from processes import TINY_RUN, alive, children, hidden_entries, wait_for
from test_faults import LONG, QUICK, start_long, valid_run


@pytest.fixture
def tiny(tmp_path) -> Path:
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY_RUN)
    return path


def writer_of(pid: int) -> int:
    """The pid of urvel's child writer (python -m urvel.recorders.child)."""

    def find():
        for child in children(pid):
            try:
                if b"urvel.recorders.child" in Path(f"/proc/{child}/cmdline").read_bytes():
                    return child
            except OSError:
                pass
        return None

    return wait_for(find, what="the child writer")  # type: ignore[return-value]


@pytest.mark.parametrize("signum", [signal.SIGKILL, signal.SIGSEGV], ids=["SIGKILL", "SIGSEGV"])
def test_a_writer_that_dies_is_one_line_exit_1_and_leaves_the_old_run(tiny, tmp_path, signum):
    """The child writer killed mid-run: urvel exits 1 with one line naming the signal, without hanging;
    the old run stays whole and urvel leaves no temp folder or lock."""
    out = tmp_path / "run"
    assert invoke("run", str(tiny), "--out", str(out), *QUICK, cwd=tmp_path).exit_code == 0
    old = (out / "summary.json").read_bytes()
    proc = start_long(tiny, out)
    os.kill(writer_of(proc.pid), signum)
    assert proc.wait(timeout=60) == 1
    err = proc.stderr.read()
    assert err.count("\n") == 1 and err.startswith("error: ") and signal.Signals(signum).name in err, err
    assert "Traceback" not in err
    assert (out / "summary.json").read_bytes() == old
    assert hidden_entries(tmp_path) == []  # urvel removed its temp folder and lock itself


def test_ctrl_c_at_the_terminal_reaches_the_writer_too_and_the_run_still_ends_valid(tiny, tmp_path):
    """SIGINT to the whole process group (a terminal's Ctrl-C) stops the run with 130; the writer
    ignores it and finishes its files: every file is valid and summary.json counts the steps written."""
    out = tmp_path / "run"
    proc = urvel("run", str(tiny), "--out", str(out), *LONG, "-q", cwd=tmp_path, start_new_session=True)
    partial = tmp_path / f".run.urvel-tmp-{proc.pid}" / ".run.mcap.partial"
    wait_for(lambda: partial.exists() or proc.poll() is not None, what="the run to start")
    writer = writer_of(proc.pid)
    os.killpg(proc.pid, signal.SIGINT)
    assert proc.wait(timeout=120) == 130, proc.stderr.read()
    summary = valid_run(out, tmp_path)
    assert summary["complete"] is False and summary["steps"] > 0
    wait_for(lambda: not alive(writer), timeout_s=30, what="the writer to exit with urvel")


def test_a_writer_that_fails_before_it_runs_says_why_in_the_one_line(tiny, tmp_path):
    """A child writer that exits before it can answer (here: its start-up prints an error and exits 1, as a
    broken install would) is exit 1 with one line that ends with the child's last line on stderr."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(
        "import os, sys\n"
        "if any('urvel.recorders.child' in a for a in sys.orig_argv):\n"
        "    sys.stderr.write('Traceback (most recent call last):\\nImportError: no rerun here\\n')\n"
        "    sys.stderr.flush()\n"
        "    os._exit(1)\n"
    )
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(site), os.environ.get("PYTHONPATH")]))
    )
    proc = urvel("run", str(tiny), "--out", str(tmp_path / "run"), cwd=tmp_path, env=env)
    assert proc.wait(timeout=120) == 1
    err = proc.stderr.read()
    assert err.count("\n") == 1 and err.startswith("error: "), err
    assert err.endswith("exited with code 1: ImportError: no rerun here\n"), err
    assert not (tmp_path / "run").exists() and hidden_entries(tmp_path) == []


def test_a_folder_named_urvel_in_the_working_folder_is_not_the_writer_s_urvel(tiny, tmp_path):
    """Run from a folder that holds another ``urvel`` package (the root of another checkout), the child
    writer still imports this urvel, not that one, and the recorded run is whole."""
    (tmp_path / "urvel").mkdir()
    (tmp_path / "urvel" / "__init__.py").write_text("raise ImportError('the other urvel was imported')\n")
    proc = urvel("run", str(tiny), "--out", str(tmp_path / "run"), "-q", cwd=tmp_path)
    assert proc.wait(timeout=120) == 0, proc.stderr.read()
    valid_run(tmp_path / "run", tmp_path)
