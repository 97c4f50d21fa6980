"""The page's controls: each one, when changed, asks the session for the change (``LiveSession.submit``).

A change the session refuses (ChangeRefused: a gain that is not finite or not positive, an unknown
target …) is shown on the page, in the ``message`` line and as a notification to the page that sent it,
and the control is set back to the value in force: the simulation goes on unchanged. The labels are the
controls' names in the scenario and the session: ``target``, ``lambda``, ``K_position``,
``K_orientation``, ``velocity_limit``, ``reset``, ``speed``, ``pause``, ``stop``.
"""

from __future__ import annotations

import html
import threading
from collections.abc import Callable
from typing import Any

import viser

from urvel.live.changes import ChangeRefused
from urvel.live.readout import Readout
from urvel.live.session import LiveSession

SPEEDS = ("0.1", "0.2", "0.5", "1", "2", "5", "10", "20", "50", "100", "max")  # the speed menu (×)
LAMBDA_MAX = 0.5  # the λ slider's top, unless the scenario's λ is larger


def speed_label(speed: float | None) -> str:
    return "max" if speed is None else f"{speed:g}"


class Controls:
    """The controls in the current GUI container, wired to ``session``."""

    def __init__(self, gui: viser.GuiApi, session: LiveSession):
        self.session = session
        plan, r = session.plan, session.readout
        # Set while this thread sets a control itself (a refusal set back, a value followed): viser runs a
        # control's callbacks in the thread that sets it, so a user's change, which arrives on another
        # thread meanwhile, is never mistaken for ours.
        self._local = threading.local()
        self._last: dict[str, Any] = {}  # the session's values at the last refresh (follow)
        kinds = ["singular" if s else "target" for s in plan.goal_is_singular]
        self.target = gui.add_dropdown(
            "target", list(plan.goal_names), initial_value=r.target,
            hint="the goal: " + ", ".join(f"{n} ({k})" for n, k in zip(plan.goal_names, kinds, strict=True)),
        )  # fmt: skip
        top = max(LAMBDA_MAX, 2.0 * plan.lam)
        self.lam = gui.add_slider("lambda", min=0.0, max=top, step=0.001, initial_value=float(plan.lam))
        self.K_position = gui.add_number("K_position", float(r.K_position), step=0.1)
        self.K_orientation = gui.add_number("K_orientation", float(r.K_orientation), step=0.1)
        self.velocity_limit = gui.add_dropdown(
            "velocity_limit", ["clip", "scale"], initial_value=r.velocity_limit
        )
        self.reset = gui.add_checkbox("reset", r.reset, hint="drive every joint back to its reset position")
        speeds = list(SPEEDS)
        if speed_label(r.speed) not in speeds:
            speeds.insert(-1, speed_label(r.speed))
        self.speed = gui.add_dropdown("speed", speeds, initial_value=speed_label(r.speed))
        self.pause = gui.add_checkbox("pause", r.paused)
        self.stop = gui.add_button("stop", color="red", hint="end the session and write its run folder")
        self.message = gui.add_html("")

        def wire(handle: Any, control: str, value: Callable[[Any], Any], back: Callable[[], Any]) -> None:
            def on_update(event: viser.GuiEvent) -> None:
                if not getattr(self._local, "quiet", False):
                    self.ask(control, value(handle.value), event.client, lambda: self._set(handle, back()))

            handle.on_update(on_update)

        now = lambda: self.session.readout  # noqa: E731
        wire(self.target, "target", str, lambda: now().target)
        wire(self.lam, "lambda", float, lambda: now().lam)
        wire(self.K_position, "K_position", float, lambda: now().K_position)
        wire(self.K_orientation, "K_orientation", float, lambda: now().K_orientation)
        wire(self.velocity_limit, "velocity_limit", str, lambda: now().velocity_limit)
        wire(self.reset, "reset", bool, lambda: now().reset)
        wire(self.speed, "speed", lambda v: v if v == "max" else float(v), lambda: speed_label(now().speed))
        wire(self.pause, "pause", bool, lambda: now().paused)
        self.stop.on_click(lambda event: self.ask("stop", True, event.client, lambda: None))

    def ask(
        self, control: str, value: Any, client: viser.ClientHandle | None, restore: Callable[[], None]
    ) -> None:
        """Submit one change; show a refusal and set the control back."""
        try:
            self.session.submit(control, value)
        except ChangeRefused as exc:
            self.show(str(exc))
            if client is not None:
                client.add_notification("change refused", str(exc), color="red", auto_close_seconds=8.0)
            restore()
        else:
            self.show("")

    def show(self, message: str) -> None:
        """The message line: a refusal in red, or nothing."""
        self.message.content = (
            f'<div data-readout="message" style="color:#c92a2a;font-size:0.85em">⚠ {html.escape(message)}</div>'
            if message
            else '<div data-readout="message"></div>'
        )

    def _set(self, handle: Any, value: Any) -> None:
        self._local.quiet = True
        try:
            handle.value = value
        finally:
            self._local.quiet = False

    def follow(self, r: Readout) -> None:
        """Show what the session changed itself, or another page did: a control whose value in the session
        moved since the last refresh is set to it (one the user has just moved, not yet applied, is left).
        And a refusal found when the session applied a change (another change came first)."""
        now = {
            "target": r.target, "K_position": r.K_position, "K_orientation": r.K_orientation,
            "velocity_limit": r.velocity_limit, "reset": r.reset, "speed": speed_label(r.speed), "pause": r.paused,
        }  # fmt: skip
        for name, value in now.items():
            if self._last.get(name, value) != value:
                self._set(getattr(self, name), value)
        self._last = now
        if r.message:
            self.show(r.message)
