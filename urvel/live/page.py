"""The dashboard: a viser server with the session's controls, readouts and 3D view, refreshed at 20 Hz.

``Dashboard(session, host, port)`` binds host:port (port 0: a free one; ``.url`` says which) and serves
the page; a thread reads ``session.readout`` (swapped in whole by the loop, so never half-updated) every
``REFRESH_S`` and pushes what changed to every open page, in one message batch (``server.atomic``).
A port in use is an OSError: viser itself would quietly move to the next free port, which the command
line must not (it prints the URL it was asked for, or fails).
"""

from __future__ import annotations

import contextlib
import os
import socket
import threading

import viser

from urvel.live.controls import Controls
from urvel.live.gauges import Readouts
from urvel.live.scene3d import RobotScene
from urvel.live.session import LiveSession

REFRESH_S = 0.05  # the page's refresh period [s] (20 Hz)


def check_port_free(host: str, port: int) -> None:
    """OSError (one line) if host:port cannot be bound now; port 0 is always free."""
    if port == 0:
        return
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the server binds it
        try:
            s.bind((host, port))
        except OSError as exc:
            raise OSError(f"{host}:{port}: cannot listen there ({exc.strerror or exc})") from None


@contextlib.contextmanager
def _quiet_stdout():
    """viser prints a banner (and "Server stopped") to stdout; the command's stdout is its one URL line."""
    with open(os.devnull, "w") as null, contextlib.redirect_stdout(null):
        yield


class Dashboard:
    """The page of one live session, served until ``close()``."""

    def __init__(self, session: LiveSession, host: str = "127.0.0.1", port: int = 8080):
        check_port_free(host, port)
        with _quiet_stdout():
            self.server = viser.ViserServer(
                host=host, port=port, label=f"urvel live · {session.plan.scenario.name}", verbose=False
            )
        if port != 0 and self.server.get_port() != port:  # taken between the check and the bind
            self.close()
            raise OSError(f"{host}:{port}: cannot listen there (in use)")
        self.session = session
        self.host, self.port = host, self.server.get_port()
        gui = self.server.gui
        gui.configure_theme(control_width="large", show_logo=False, show_share_button=False)
        with gui.add_folder("controls"):
            self.controls = Controls(gui, session)
        with gui.add_folder("readouts"):
            self.readouts = Readouts(gui, session.plan)
        self.scene = RobotScene(self.server, session.plan)
        self._stop = threading.Event()
        self._shown: object = None
        self.refresh()
        self._thread = threading.Thread(target=self._refresh_loop, name="urvel-live-page", daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}"

    def refresh(self) -> None:
        """Show the session's current readout (if it is a new one)."""
        r = self.session.readout
        if r is self._shown:
            return
        self._shown = r
        with self.server.atomic():
            self.readouts.update(r)
            self.scene.update(r.q_rad)
            self.controls.follow(r)
        self.server.flush()

    def _refresh_loop(self) -> None:
        while not self._stop.wait(REFRESH_S):
            self.refresh()

    def close(self) -> None:
        """Stop refreshing and serving (a final refresh first, so that an open page shows the end)."""
        stop = getattr(self, "_stop", None)
        if stop is not None:
            stop.set()
            self._thread.join(timeout=2.0)
            self.refresh()
        with _quiet_stdout():
            self.server.stop()
