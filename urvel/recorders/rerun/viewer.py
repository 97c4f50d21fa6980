"""``urvel view``: the Rerun viewer that rerun-sdk ships, and one clear line when it cannot open.

The viewer exits 0 even when it could not open a window (no display, no X server), so urvel checks for
a display first (Linux and the BSDs need DISPLAY or WAYLAND_DISPLAY) and then watches the viewer's
stderr, passing every line on: a line starting with ``Error:`` is a failure, reported as exit 1.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from urvel.errors import RunError

HINT = (
    "on a machine without a display, run `rerun --web-viewer {path}` and open the address it prints "
    "(or copy the file to a machine with one)"
)


def needs_display() -> bool:
    return sys.platform not in ("darwin", "win32") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") or os.environ.get("WAYLAND_SOCKET")
    )


def viewer_command(path: Path) -> list[str]:
    """The viewer of this environment (rerun-sdk's own ``rerun``) on ``path``."""
    return [sys.executable, "-m", "rerun_cli", str(path)]


def view(path: Path) -> int:
    """Open ``path`` in the viewer and wait for it to close; RunError (exit 1) if it cannot start."""
    if needs_display():
        raise RunError(
            f"cannot open the Rerun viewer: no display (DISPLAY is not set); {HINT.format(path=path)}"
        )
    proc = subprocess.Popen(viewer_command(path), stderr=subprocess.PIPE, text=True, errors="replace")
    failure = None
    assert proc.stderr is not None
    for line in proc.stderr:
        sys.stderr.write(line)
        if line.startswith("Error:") and failure is None:
            failure = line.removeprefix("Error:").strip()
    code = proc.wait()
    if failure is not None or code != 0:
        what = failure or f"it exited with code {code}"
        raise RunError(f"the Rerun viewer could not start: {what[:300]}; {HINT.format(path=path)}")
    return 0


def spawn_viewer(port: int) -> str:
    """Start the viewer of this environment, listening on 127.0.0.1:``port`` for a live stream; returns
    the URL a recording streams to (``urvel live --rerun``)."""
    import rerun as rr

    exe = Path(sys.executable).with_name("rerun")
    rr.spawn(
        port=port,
        connect=False,
        hide_welcome_screen=True,
        executable_path=str(exe) if exe.is_file() else None,
    )
    return f"rerun+http://127.0.0.1:{port}/proxy"
