"""Every shipped scenario loads, validates and resolves against its robot."""

from pathlib import Path

import pytest

from urvel.plan import build_plan
from urvel.scenario import load

REPO = Path(__file__).resolve().parents[1]
SHIPPED = sorted(
    [*REPO.glob("configs/*.yaml"), *REPO.glob("experiments/*.yaml"), *REPO.glob("urvel/data/*.yaml")]
)


def test_there_are_shipped_scenarios():
    """The exercise scenario is among the shipped files."""
    assert any(p.name == "exercise_5_4.yaml" for p in SHIPPED)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(REPO)))
def test_shipped_scenario_loads(path):
    """The file validates (no string-typed floats, no unknown keys) and every goal resolves."""
    scenario, raw = load(path)
    plan = build_plan(scenario, str(path), path.parent)
    assert plan.n_steps > 0 and len(plan.goal_names) == len(scenario.targets) + len(scenario.singular)
