"""A live session computes what its logged scenario computes, whatever the clock did."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from urvel.live import record, session_for
from urvel.live.changes import ChangeRefused
from urvel.plan import build_plan
from urvel.recorders.series import load_series
from urvel.runs.runner import Outputs, run_plans
from urvel.scenario import load, validate
from urvel.simulate import run_arrays

EXERCISE = Path(__file__).resolve().parents[1] / "configs" / "exercise_5_4.yaml"
NO_FILES = Outputs(mcap=False, rrd=False)


def _exercise(**simulation):
    scenario, _ = load(EXERCISE)
    data = scenario.model_dump(by_alias=True, exclude_none=True)
    data["simulation"].update(simulation)
    if simulation:
        data["schedule"] = []
    return validate(data, str(EXERCISE))


def _replay(folder: Path, out: Path) -> tuple[dict, dict]:
    """summary.json and series.npz of a batch run of the session's scenario.yaml."""
    scenario, _ = load(folder / "scenario.yaml")
    (result,) = run_plans([build_plan(scenario, str(folder), folder)], [out], NO_FILES)
    return result.summary, load_series(out / "series.npz")


def _same_run(live: Path, replay: Path) -> None:
    a = json.loads((live / "summary.json").read_text())
    b, series = _replay(live, replay)
    b = json.loads((replay / "summary.json").read_text())
    a.pop("wall_time_s"), b.pop("wall_time_s")
    assert a == b
    live_series = load_series(live / "series.npz")
    assert live_series.keys() == series.keys()
    for k in series:
        assert np.array_equal(live_series[k], series[k]), k


CHANGES = st.one_of(
    st.tuples(st.just("lambda"), st.sampled_from([0.0, 0.001, 0.01, 0.05, 0.3])),
    st.tuples(
        st.just("target"), st.sampled_from(["target_1", "target_2", "target_3", "singular_1", "singular_2"])
    ),
    st.tuples(st.just("K_position"), st.sampled_from([0.0, 0.5, 2.0])),
    st.tuples(st.just("K_orientation"), st.sampled_from([0.25, 1.0, 3.0])),
    st.tuples(st.just("velocity_limit"), st.sampled_from(["clip", "scale"])),
    st.tuples(st.just("reset"), st.booleans()),
    st.tuples(st.just("speed"), st.sampled_from([5.0, 20.0, "max"])),
)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.tuples(st.floats(0.0, 0.03), CHANGES), max_size=8))
def test_a_scripted_session_replays_bit_for_bit(tmp_path_factory, script):
    """Changes sent at wall-clock moments are logged in step order, and the logged scenario, run as a
    batch, gives the same summary.json and series.npz."""
    tmp = tmp_path_factory.mktemp("live")
    session = session_for(_exercise(), str(EXERCISE), EXERCISE.parent, 10.0, 1.5)

    def drive():
        for pause_s, (control, value) in script:
            time.sleep(pause_s)
            try:
                session.submit(control, value)
            except ChangeRefused:
                pass  # both gains at zero: refused, and the session goes on

    driver = threading.Thread(target=drive)
    driver.start()
    summary = record(session, tmp / "live", NO_FILES)
    driver.join()
    steps = [entry.step for entry in session.log]
    assert steps == sorted(steps)
    assert summary is not None and summary["steps"] == round(1.5 / session.plan.dt_s)
    _same_run(tmp / "live", tmp / "replay")


def test_the_session_scenario_holds_each_change_at_its_step(tmp_path):
    """scenario.yaml: the session's duration, and every applied change as an event at its step's time."""
    session = session_for(_exercise(), str(EXERCISE), EXERCISE.parent, None, 0.5)
    session.submit("lambda", 0.2)
    session.submit("velocity_limit", "scale")
    record(session, tmp_path / "live", NO_FILES)
    scenario, _ = load(tmp_path / "live" / "scenario.yaml")
    assert scenario.simulation.duration == 0.5
    assert [(e.at, e.lambda_, e.velocity_limit) for e in scenario.schedule] == [
        (0.0, 0.2, None),
        (0.0, None, "scale"),
    ]


@pytest.mark.parametrize(
    ("control", "value"),
    [
        ("lambda", -0.1),
        ("lambda", float("nan")),
        ("lambda", "0.1"),
        ("K_position", float("inf")),
        ("K_orientation", -1.0),
        ("target", "nowhere"),
        ("velocity_limit", "soft"),
        ("reset", 1),
        ("speed", 0.0),
        ("speed", 1000.0),
        ("warp", 1.0),
    ],
)
def test_a_refused_change_changes_nothing(tmp_path, control, value):
    """An invalid value is refused with a one-line reason, and the run is the scenario's own."""
    scenario = _exercise(duration=0.3)
    session = session_for(scenario, str(EXERCISE), EXERCISE.parent, None, 0.3)
    with pytest.raises(ChangeRefused) as refused:
        session.submit(control, value)
    assert "\n" not in str(refused.value) and str(refused.value).startswith(control)
    record(session, tmp_path / "live", NO_FILES)
    assert session.log == []
    (c,), _ = run_arrays([build_plan(scenario.model_copy(update={"schedule": []}))])
    series = load_series(tmp_path / "live" / "series.npz")
    assert series["position_error_m"].max() == c.position_error_m.max()


def test_both_gains_zero_is_refused_as_in_a_scenario():
    """K_orientation = 0 is allowed (position-only control); then K_position = 0 as well is refused."""
    session = session_for(_exercise(), str(EXERCISE), EXERCISE.parent, None, 0.1)
    session.submit("K_orientation", 0.0)
    session._apply_queue()
    with pytest.raises(ChangeRefused, match="both zero"):
        session.submit("K_position", 0.0)


def test_a_session_stopped_before_its_first_step_writes_nothing(tmp_path):
    """Stop before any step: no folder."""
    session = session_for(_exercise(), str(EXERCISE), EXERCISE.parent, 1.0, None)
    session.submit("stop", True)
    assert record(session, tmp_path / "live", NO_FILES) is None
    assert not (tmp_path / "live").exists()


def test_pause_holds_the_simulation():
    """While paused, no step is taken; after resuming the session goes on to its duration."""
    session = session_for(_exercise(), str(EXERCISE), EXERCISE.parent, None, 0.2)
    session.submit("pause", True)
    chunks = []
    thread = threading.Thread(target=session.run, args=(chunks.append,))
    thread.start()
    time.sleep(0.3)
    assert session.loop.steps_done == 0 and session.readout.paused
    session.submit("pause", False)
    thread.join(10)
    assert sum(map(len, chunks)) == round(0.2 / session.plan.dt_s) and not session.readout.running


def test_velocity_limit_event_switches_clip_to_scale():
    """Before a `velocity_limit: scale` event a saturated command is clipped per joint; after it, scaled
    as a whole (qd ∥ u)."""
    data = {
        "targets": {"far": {"joints": [1.5, -1.0, 1.0, -2.0, -1.0, 1.0]}},
        "robot": {"joint_velocity_limit": 0.3},
        "simulation": {"duration": 0.4, "dt": 0.001},
        "schedule": [{"at": 0.2, "velocity_limit": "scale"}],
    }
    (c,), _ = run_arrays([build_plan(validate(data, "t.yaml"))])
    before, after = c.saturated & (c.step < 200), c.saturated & (c.step >= 200)
    assert before.any() and after.any()
    ratio = c.qd[after] / c.u[after]
    assert np.allclose(ratio, ratio[:, :1], rtol=1e-12)
    clipped = c.qd[before] / c.u[before]
    assert not np.allclose(clipped, clipped[:, :1])
