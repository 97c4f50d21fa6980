"""The console entry (`urvel`, `python -m urvel`): stop signals are handled from the first line on.

Only the standard library is imported before the handlers are set, so a Ctrl-C during start-up (the
imports take about a second) prints one line, ``interrupted``, and exits 130 instead of a traceback.

Once a command has returned, the process leaves without tearing the interpreter down: the threads it
started are joined, the atexit handlers run and stdout and stderr are flushed, as at any exit, but the
modules and objects are not freed one by one (numba, Pinocchio and matplotlib loaded: ~0.5 s of a
sweep's time, for memory the system reclaims at once).
"""

import sys


def main() -> int:
    from urvel.signals import Interrupted, exit_code, raise_on_stop

    raise_on_stop()
    try:
        from urvel.cli import app

        try:
            code = app()
        except SystemExit as exc:
            code = exc.code
        return _leave(code)
    except Interrupted as exc:
        sys.stderr.write("interrupted\n")
        return exit_code(exc.signum)


def _leave(code):
    """Exit with ``code`` without the interpreter's teardown (see above); a code that is not a number,
    or output that cannot be flushed, takes the usual way out."""
    import atexit
    import os
    import threading

    if code is not None and not isinstance(code, int):
        raise SystemExit(code)
    threading._shutdown()  # as the interpreter does: thread pools told to stop, then threads joined
    atexit._run_exitfuncs()
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except (OSError, ValueError):  # a closed pipe: Python reports it as it exits
        return code or 0
    os._exit(code or 0)


if __name__ == "__main__":
    sys.exit(main())
