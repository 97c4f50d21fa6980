"""The console entry's way out (urvel.__main__._leave): no interpreter teardown, nothing lost."""

import subprocess
import sys
import textwrap

CODE = textwrap.dedent(
    """
    import atexit, sys, threading, time
    from concurrent.futures import ThreadPoolExecutor
    from urvel.__main__ import _leave

    pool = ThreadPoolExecutor(1)  # left open: its idle worker must be told to stop, not waited for
    pool.submit(time.sleep, 0.01).result()

    atexit.register(lambda: sys.stdout.write("atexit ran\\n"))

    def late():
        time.sleep(0.3)
        sys.stdout.write("thread done\\n")

    threading.Thread(target=late).start()
    sys.stdout.write("x" * 100000 + "\\n")  # buffered: a pipe
    sys.stderr.write("on stderr\\n")
    _leave({code})
    """
)


def test_leaving_joins_threads_runs_atexit_and_flushes_with_the_exit_code():
    """A non-daemon thread finishes, an open thread pool stops, atexit handlers run and buffered
    stdout/stderr reach the pipe, and the process exits with the command's code."""
    for code in (0, 3):
        done = subprocess.run(
            [sys.executable, "-c", CODE.format(code=code)], capture_output=True, text=True, timeout=60
        )
        assert done.returncode == code, done.stderr
        assert done.stdout.split("\n") == ["x" * 100000, "thread done", "atexit ran", ""]
        assert done.stderr == "on stderr\n"


def test_a_message_as_exit_code_takes_the_usual_way_out():
    """SystemExit with a message (not a number) is printed on stderr and exits 1, as Python does."""
    code = "from urvel.__main__ import _leave\n_leave('bye')"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert (done.returncode, done.stderr) == (1, "bye\n")
