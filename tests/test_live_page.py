"""The dashboard's server side, without a browser: a control set through viser's handle API (as a page's
update does) reaches the running session; a refused value shows its message and changes nothing."""

from __future__ import annotations

import socket
import threading
import time
import urllib.request
from pathlib import Path

import pytest

from urvel import scenario as sc
from urvel.live import session_for
from urvel.live.page import Dashboard

ROOT = Path(__file__).resolve().parents[1]


def until(condition, timeout_s: float = 20.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


@pytest.fixture
def live():
    """A session of the exercise at speed 5, stepping in a thread, with its dashboard on a free port."""
    path = ROOT / "configs/exercise_5_4.yaml"
    model, _ = sc.load(path, [])
    session = session_for(model, str(path), path.parent, 5.0, None)
    dashboard = Dashboard(session, "127.0.0.1", 0)
    loop = threading.Thread(target=session.run, args=(lambda chunk: None,), daemon=True)
    loop.start()
    yield session, dashboard
    session.submit("stop", True)
    loop.join(timeout=20)
    dashboard.close()


def test_controls_reach_the_session(live):
    """λ, the target, reset, a gain and the speed set on the page's handles are applied at steps and
    shown by the readout; stop ends the loop."""
    session, dashboard = live
    c = dashboard.controls
    until(lambda: session.readout.steps > 0)
    c.lam.value = 0.2
    c.target.value = "singular_2"
    c.reset.value = True
    c.K_position.value = 2.5
    c.speed.value = "max"
    until(lambda: len(session.log) == 4)
    until(lambda: session.readout.speed is None and session.readout.K_position == 2.5)
    r = session.readout
    assert (r.lam, r.target, r.reset) == (pytest.approx(0.2), "singular_2", True)
    events = [ev.event.model_dump(by_alias=True, exclude_none=True) for ev in session.log]
    assert [sorted(set(e) - {"at"}) for e in events] == [["lambda"], ["target"], ["reset"], ["weights"]]
    steps = [ev.step for ev in session.log]
    assert steps == sorted(steps) and steps[0] > 0
    c.stop.value = True  # a click
    until(lambda: not session.readout.running)


def test_refused_value_is_shown_and_changes_nothing(live):
    """A gain that is not positive is refused: the message line says why, the control goes back to the
    value in force, the session's log and gains stay as they were."""
    session, dashboard = live
    c = dashboard.controls
    c.K_orientation.value = -1.0
    assert "K_orientation" in c.message.content and "refused" in c.message.content
    assert c.K_orientation.value == pytest.approx(0.5)
    time.sleep(0.2)
    assert session.log == [] and session.readout.K_orientation == pytest.approx(0.5)
    c.K_orientation.value = 0.8  # a valid change clears the message
    assert "refused" not in c.message.content
    until(lambda: session.readout.K_orientation == pytest.approx(0.8))


def test_page_is_served_and_readouts_refresh(live):
    """The URL serves the page, and the readouts follow the session's sim time."""
    session, dashboard = live
    with urllib.request.urlopen(dashboard.url, timeout=10) as response:
        assert response.status == 200 and b"<html" in response.read().lower()

    def shown_s() -> float:
        return float(dashboard.readouts.status.content.split('data-readout="t_s">')[1].split(" s")[0])

    until(lambda: shown_s() > 1.0)
    assert shown_s() <= session.readout.t_s + 0.005  # shown to 2 decimals, never ahead of the session


def test_port_in_use_is_refused():
    """A port that is taken is an OSError naming it, not a quiet move to another port."""
    path = ROOT / "configs/exercise_5_4.yaml"
    model, _ = sc.load(path, [])
    session = session_for(model, str(path), path.parent, 1.0, None)
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(OSError, match=f"127.0.0.1:{port}"):
            Dashboard(session, "127.0.0.1", port)


def test_controls_follow_changes_made_elsewhere(live):
    """A change submitted to the session by someone else (another page, a script) shows in the controls."""
    session, dashboard = live
    session.submit("target", "target_3")
    session.submit("velocity_limit", "scale")
    until(lambda: dashboard.controls.target.value == "target_3")
    until(lambda: dashboard.controls.velocity_limit.value == "scale")
    assert [ev.event.target for ev in session.log if ev.event.target] == ["target_3"]  # set back quietly
