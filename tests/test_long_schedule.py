"""A schedule of thousands of events: validated with the same errors, planned in order, run as the
events say (no-op events change nothing), and the quick finiteness check agrees with the full walk."""

from __future__ import annotations

import gc
import json
import math
import pickle
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from urvel.plan import build_plan
from urvel.runs.runner import Outputs, run_plans
from urvel.scenario import ScenarioError, validate
from urvel.scenario.badinput import first_nonfinite, nonfinite
from urvel.scenario.bulk import gc_paused

REPO = Path(__file__).resolve().parents[1]
EXERCISE = REPO / "configs" / "exercise_5_4.yaml"
sys.path.insert(0, str(REPO / "tests" / "bench"))
from bench_extra import exercise_data  # noqa: E402  (the benchmark's padded exercise)

N = 6000
EMPTY = "an event needs at least one of target, lambda, weights, reset, velocity_limit"


def _error(data: dict) -> str:
    with pytest.raises(ScenarioError) as info:
        validate(data, "s.yaml")
    return str(info.value)


@pytest.mark.parametrize("index", [0, 2500, N - 1])
def test_long_schedule_errors_name_the_event(index: int) -> None:
    """In a 6000-event schedule, a bad event anywhere is named by its index, with the usual message."""
    base = exercise_data(N)
    cases = {
        "empty": ({"at": 1.0}, f"schedule.{index}: {EMPTY}"),
        "unknown target": ({"at": 1.0, "target": "t9"}, f"schedule.{index}.target: unknown target 't9'"),
        "late": ({"at": 99.0, "lambda": 0.1}, f"schedule.{index}.at: 99.0 s is beyond the duration 62.0 s"),
        "bad field": (
            {"at": -1.0, "lambda": 0.1},
            f"schedule.{index}.at: Input should be greater than or equal",
        ),
        "nan": (
            {"at": 1.0, "lambda": math.nan},
            f"schedule.{index}.lambda: must be a finite number, got nan",
        ),
    }
    for event, expected in cases.values():
        data = {**base, "schedule": [*base["schedule"][:index], event, *base["schedule"][index + 1 :]]}
        assert _error(data).startswith(f"s.yaml: {expected}")


def test_first_bad_event_is_reported() -> None:
    """An empty event before an event with a bad field is the error reported, as for a short schedule."""
    base = exercise_data(N)
    events = list(base["schedule"])
    events[10], events[20] = {"at": 1.0}, {"at": 1.0, "reset": "yes"}
    assert _error({**base, "schedule": events}) == f"s.yaml: schedule.10: {EMPTY}"
    events[10], events[20] = {"at": 1.0, "reset": "yes"}, {"at": 1.0}
    assert _error({**base, "schedule": events}).startswith("s.yaml: schedule.10.reset: ")


def test_long_schedule_plans_every_event_in_order() -> None:
    """Every event becomes a switch at step round(at/dt), in step order and file order within a step."""
    scenario = validate(exercise_data(N), str(EXERCISE))
    plan = build_plan(scenario, str(EXERCISE), EXERCISE.parent)
    assert len(plan.events) == N
    steps = [sw.step for sw in plan.events]
    assert steps == sorted(steps)
    expected = sorted(
        ((round(ev.at / plan.dt_s), i) for i, ev in enumerate(scenario.schedule)), key=lambda s: s[0]
    )
    assert [(sw.step, sw.lam) for sw in plan.events] == [
        (s, scenario.schedule[i].lambda_) for s, i in expected
    ]


def _short(n_events: int | None) -> dict:
    """The exercise cut to 3 s (its first events), padded with no-op λ events every 10 ms if asked."""
    data = exercise_data(n_events)
    data["simulation"]["duration"] = 3.0
    data["schedule"] = [ev for ev in data["schedule"] if ev["at"] < 3.0]
    return data


def test_no_op_events_change_nothing(tmp_path: Path) -> None:
    """λ events that keep λ as it is leave summary.json (segments included) and series.npz as they were."""
    outs = []
    for name, data in (("base", _short(None)), ("padded", _short(N))):
        scenario = validate(data, str(EXERCISE))
        assert name == "base" or len(scenario.schedule) > 250
        run_plans(
            [build_plan(scenario, str(EXERCISE), EXERCISE.parent)], [tmp_path / name], Outputs(False, False)
        )
        outs.append(tmp_path / name)
    summaries = [json.loads((d / "summary.json").read_text()) for d in outs]
    for s in summaries:
        s.pop("wall_time_s")
    assert summaries[0] == summaries[1]
    series = [np.load(d / "series.npz") for d in outs]
    assert series[0].files == series[1].files
    for key in series[0].files:
        np.testing.assert_array_equal(series[0][key], series[1][key])


numbers = st.one_of(
    st.floats(),
    st.integers(),
    st.just(10**400),
    st.just(-(10**400)),
    st.just(int(sys.float_info.max) + 1),  # beyond the float range, yet it converts to float max
    st.just(sys.float_info.max),  # finite, but two of them sum to more
    st.booleans(),
    st.builds(np.float64, st.floats()),
)
raw = st.recursive(
    st.one_of(numbers, st.text(max_size=3), st.none()),
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.tuples(inner, inner)
        | st.dictionaries(st.text(max_size=3), inner, max_size=4)
    ),
    max_leaves=30,
)


@settings(max_examples=400, derandomize=True, deadline=None)
@given(raw)
def test_quick_finiteness_check_agrees(data: Any) -> None:
    """nonfinite (a quick walk first) gives the full walk's answer: the same first key path and message."""
    assert nonfinite(data) == first_nonfinite(data)


def test_deep_nesting_is_still_walked() -> None:
    """A mapping nested far deeper than the recursion limit still has its NaN found, by key path."""
    data: Any = math.nan
    for _ in range(sys.getrecursionlimit() * 3):
        data = [data]
    path, what = nonfinite({"sweep": data})
    assert path == "sweep" + ".0" * (sys.getrecursionlimit() * 3)
    assert what == "must be a finite number, got nan"


def test_pickled_plan_is_the_same_plan() -> None:
    """A plan with a long schedule pickled (as to the writer process) comes back equal: the scenario's
    events with their values and fields set, its YAML, the switches (still Switches), the gains."""
    data = exercise_data(N)
    data["schedule"][7] = {"at": 0.07, "weights": {"position": [2.0, 2.0, 2.0]}, "velocity_limit": "scale"}
    data["schedule"][9] = {"at": 0.09, "target": "target_2", "reset": None}
    scenario = validate(data, str(EXERCISE))
    plan = build_plan(scenario, str(EXERCISE), EXERCISE.parent)
    back = pickle.loads(pickle.dumps(plan, protocol=5))
    assert back.scenario == scenario
    assert [e.model_fields_set for e in back.scenario.schedule] == [
        e.model_fields_set for e in scenario.schedule
    ]
    assert back.scenario.model_dump() == scenario.model_dump()
    assert back.scenario_yaml == plan.scenario_yaml
    assert [type(sw) for sw in back.events] == [type(sw) for sw in plan.events]
    for a, b in zip(back.events, plan.events, strict=True):
        assert a.step == b.step and a.goal == b.goal and a.lam == b.lam and a.reset == b.reset
        assert a.scale_limit == b.scale_limit
        np.testing.assert_array_equal(
            a.K_position if a.K_position is not None else [], b.K_position if b.K_position is not None else []
        )
    np.testing.assert_array_equal(back.gains.steps, plan.gains.steps)
    np.testing.assert_array_equal(back.gains.K_position, plan.gains.K_position)


def test_gc_paused_restores_the_collector() -> None:
    """gc_paused turns the cyclic collector off within and back to what it was after, error or not."""
    assert gc.isenabled()
    with gc_paused():
        assert not gc.isenabled()
    assert gc.isenabled()
    with pytest.raises(KeyError), gc_paused():
        raise KeyError("x")
    assert gc.isenabled()
    gc.disable()
    try:
        with gc_paused():
            pass
        assert not gc.isenabled()  # it was off: it stays off
    finally:
        gc.enable()


class _Node:
    """A container the collector tracks, that can hold itself (a reference cycle)."""

    def __init__(self) -> None:
        self.me: _Node | None = None


def test_gc_paused_moves_what_it_made_to_the_oldest_generation() -> None:
    """What is made within gc_paused is afterwards in the oldest generation, not walked by young
    collections; a garbage cycle made there is still collected; frozen objects stay frozen."""
    gc.collect()
    with gc_paused():
        kept = [_Node() for _ in range(2000)]
        cycle = _Node()
        cycle.me = cycle
    ids = {id(n) for n in kept}
    assert ids <= {id(o) for o in gc.get_objects(generation=2)}
    assert not ids & {id(o) for o in (*gc.get_objects(generation=0), *gc.get_objects(generation=1))}
    del cycle
    assert gc.collect() >= 1  # the cycle (and its __dict__) found and freed
    gc.freeze()
    try:
        frozen = gc.get_freeze_count()
        with gc_paused():
            made = _Node()
        assert gc.get_freeze_count() == frozen and made is not None  # the freeze was left as it was
    finally:
        gc.unfreeze()


def test_validating_a_long_schedule_collects_rarely() -> None:
    """Validating and planning 6000 events runs no full collection and few young ones (each 700
    surviving objects would start one: urvel.scenario.bulk)."""
    data = exercise_data(N)
    counts = [0, 0, 0]

    def count(phase: str, info: dict) -> None:
        if phase == "start":
            counts[info["generation"]] += 1

    gc.collect()
    gc.callbacks.append(count)
    try:
        build_plan(validate(data, str(EXERCISE)), str(EXERCISE), EXERCISE.parent)
    finally:
        gc.callbacks.remove(count)
    assert counts[2] == 0 and counts[0] + counts[1] <= 3, counts
