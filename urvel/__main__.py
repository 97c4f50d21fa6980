"""The console entry (`urvel`, `python -m urvel`): stop signals are handled from the first line on.

Only the standard library is imported before the handlers are set, so a Ctrl-C during start-up (the
imports take about a second) prints one line, ``interrupted``, and exits 130 instead of a traceback.
"""

import sys


def main() -> int:
    from urvel.signals import Interrupted, exit_code, raise_on_stop

    raise_on_stop()
    try:
        from urvel.cli import app

        return app()
    except Interrupted as exc:
        sys.stderr.write("interrupted\n")
        return exit_code(exc.signum)


if __name__ == "__main__":
    sys.exit(main())
