"""A long, varied schedule made column by column gives what each event says: the .rrd's text log (a
line per switch, at its step, naming what it sets), and the plan's switches."""

from __future__ import annotations

import pickle
import random
from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from urvel.plan import Plan, build_plan
from urvel.recorders.rerun.scene import log_events
from urvel.scenario import ScenarioError, validate

SCENARIO = {
    "name": "columns",
    "simulation": {"duration": 10.0},
    "targets": {"t1": {"joints": [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}, "t2": {"joints": [0, -1, 1, -1, -1, 0]}},
    "singular": {"elbow": [0, "-pi/2", 0, "-pi/2", 0, 0]},
}
LAMBDAS = [0.0, -0.0, 0.05, 1e-05, 0.123456789, 10.0, 2.5e-07]


def _event(r: random.Random) -> dict:
    """An event at a random time that sets a random non-empty subset of what an event can set."""
    event: dict = {"at": round(r.uniform(0, 9.9), r.randint(1, 5))}
    while len(event) == 1:
        if r.random() < 0.4:
            event["target"] = r.choice(["t1", "t2", "elbow"])
        if r.random() < 0.5:
            event["lambda"] = r.choice(LAMBDAS)
        if r.random() < 0.1:
            event["weights"] = {"position": [r.uniform(0, 2)] * 3}
        if r.random() < 0.2:
            event["reset"] = r.random() < 0.5
        if r.random() < 0.2:
            event["velocity_limit"] = r.choice(["clip", "scale"])
    return event


def varied_plan(n: int, seed: int = 0) -> Plan:
    r = random.Random(seed)
    return build_plan(validate({**SCENARIO, "schedule": [_event(r) for _ in range(n)]}, "columns.yaml"))


def test_event_log_names_what_each_switch_sets(tmp_path: Path) -> None:
    """Read back from the .rrd, the schedule's log has a line per switch at its step, in the plan's order,
    naming (in this order) its target, its λ as %g, a weights change, reset on/off, the velocity limit."""
    plan = varied_plan(2000)
    rec = rr.RecordingStream("urvel-test")
    rec.save(tmp_path / "events.rrd")
    log_events(rec, plan)
    rec.flush()
    rec.disconnect()
    steps, texts = [], []
    for chunk in rr.chunk.RrdReader(tmp_path / "events.rrd").stream():
        if chunk.entity_path == "/events":
            batch = chunk.to_record_batch()
            steps += batch.column("step").to_pylist()
            texts += [t[0] for t in batch.column("TextLog:text").to_pylist()]
    assert steps == [sw.step for sw in plan.events]
    assert len(texts) == len(plan.events)
    for sw, text in zip(plan.events, texts, strict=True):
        said = text.split(", ")
        expected = []
        if sw.goal is not None:
            expected.append(f"target → {plan.goal_names[sw.goal]}")
        if sw.lam is not None:
            expected.append(f"λ = {sw.lam:g}")
        if sw.K_position is not None:
            expected.append("weights changed")
        if sw.reset is not None:
            expected.append("reset on" if sw.reset else "reset off")
        if sw.scale_limit is not None:
            expected.append(f"velocity limit: {'scale' if sw.scale_limit else 'clip'}")
        assert said == expected
    assert any(t.startswith("λ = -0") for t in texts) and any(t == "λ = 1e-05" for t in texts)


def test_no_events_log_nothing(tmp_path: Path) -> None:
    """A plan without a schedule logs no text line."""
    plan = build_plan(validate(SCENARIO, "columns.yaml"))
    rec = rr.RecordingStream("urvel-test")
    rec.save(tmp_path / "none.rrd")
    log_events(rec, plan)
    rec.flush()
    rec.disconnect()
    assert not [c for c in rr.chunk.RrdReader(tmp_path / "none.rrd").stream() if c.entity_path == "/events"]
    assert np.size(plan.events) == 0


def test_switches_are_what_each_event_says() -> None:
    """Each switch, made column by column, is its event: step round(at / dt), the goal's index, λ, the
    weights' gains, reset, scale for velocity_limit; in step order, file order within a step."""
    plan = varied_plan(3000, seed=1)
    schedule, dt = plan.scenario.schedule, plan.dt_s
    order = sorted(range(len(schedule)), key=lambda i: round(schedule[i].at / dt))  # stable
    assert len(plan.events) == len(schedule)
    for i, sw in zip(order, plan.events, strict=True):
        ev = schedule[i]
        assert sw.step == round(ev.at / dt) and type(sw.step) is int
        assert sw.goal == (None if ev.target is None else plan.goal_names.index(ev.target))
        assert sw.lam == ev.lambda_ and sw.reset == ev.reset
        assert sw.scale_limit == (None if ev.velocity_limit is None else ev.velocity_limit == "scale")
        if ev.weights is None:
            assert sw.K_position is None and sw.K_orientation is None
        else:
            np.testing.assert_array_equal(sw.K_position, ev.weights.K_position)
            np.testing.assert_array_equal(sw.K_orientation, ev.weights.K_orientation)
    assert len({sw.step for sw in plan.events}) < len(plan.events)  # some steps hold several events


def test_writer_copy_of_a_plan_leaves_its_scenario_pickled() -> None:
    """A plan pickled (as to the writer process) comes back with its name, scenario.yaml text and
    switches; its scenario is unpickled only when read, equal to the original, also after a second
    pickling of the copy."""
    plan = varied_plan(500, seed=2)
    back = pickle.loads(pickle.dumps(plan, protocol=5))
    assert back.name == plan.scenario.name and back.scenario_yaml == plan.scenario_yaml
    assert [(s.step, s.goal, s.lam, s.reset) for s in back.events] == [
        (s.step, s.goal, s.lam, s.reset) for s in plan.events
    ]
    assert "scenario" not in vars(back)  # nothing above read it
    again = pickle.loads(pickle.dumps(back, protocol=5))  # pickled again, still unread
    assert back.scenario == plan.scenario and "scenario" in vars(back)
    assert again.scenario == plan.scenario
    assert [e.model_fields_set for e in again.scenario.schedule] == [
        e.model_fields_set for e in plan.scenario.schedule
    ]
    with pytest.raises(AttributeError, match="no attribute 'missing'"):
        _ = back.missing


def test_an_attributeerror_inside_a_plan_property_is_its_own() -> None:
    """A property whose body raises AttributeError shows that error, not "'Plan' object has no
    attribute" (the lazy scenario's __getattr__ would otherwise mask it)."""
    plan = pickle.loads(pickle.dumps(varied_plan(5, seed=1), protocol=5))
    object.__setattr__(plan, "_scenario_pickle", pickle.dumps(object()))  # a scenario without a name
    vars(plan).pop("name")
    with pytest.raises(AttributeError, match="'object' object has no attribute 'name'"):
        _ = plan.name


def test_first_misfit_event_is_reported() -> None:
    """Of events that aim at an unknown goal or fall beyond the last step, the first by index is the
    error (its target before its time); the same wherever they sit in a long schedule."""
    r = random.Random(3)
    for _ in range(40):
        events = [_event(r) for _ in range(300)]
        bad = sorted(r.sample(range(300), r.randint(1, 3)))
        for i in bad:
            kind = r.choice(["target", "at", "both"])
            if kind in ("target", "both"):
                events[i]["target"] = "nowhere"
            if kind in ("at", "both"):
                events[i]["at"] = r.choice([10.0, 9.9995, 12.5])  # 9.9995 s is step 5000 of 5000
        first = events[bad[0]]
        key = "target" if first.get("target") == "nowhere" else "at"
        with pytest.raises(ScenarioError) as info:
            validate({**SCENARIO, "schedule": events}, "columns.yaml")
        assert info.value.key == f"schedule.{bad[0]}.{key}", info.value
