"""`urvel schema`: every shipped scenario passes an independent JSON Schema validator, and every property
tells an editor what it is, with its unit."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from helpers import invoke

from urvel.scenario.yaml_loader import parse, read_text

jsonschema = pytest.importorskip("jsonschema")  # the dev extra installs it

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted([*ROOT.glob("configs/*.yaml"), *ROOT.glob("experiments/*.yaml")])
UNIT = re.compile(r"\[[^\]]+\]")  # [m], [rad], [rad/s], [1/s], [s], [-] (a pure number)


@pytest.fixture(scope="module")
def schema(tmp_path_factory):
    result = invoke("schema", cwd=tmp_path_factory.mktemp("schema"))
    assert result.exit_code == 0
    return json.loads(result.output)


def _objects(schema: dict) -> list[tuple[str, dict]]:
    return [("Scenario", schema), *schema.get("$defs", {}).items()]


def _has_number(node: object) -> bool:
    """Whether a property's own schema (not the models it refers to) holds a number anywhere."""
    if isinstance(node, dict):
        return node.get("type") in ("number", "integer") or any(_has_number(v) for v in node.values())
    if isinstance(node, list):
        return any(_has_number(v) for v in node)
    return False


def test_schema_is_a_valid_json_schema(schema):
    """The printed schema is itself valid under the draft it declares."""
    jsonschema.validators.validator_for(schema).check_schema(schema)


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_shipped_scenario_validates(schema, path):
    """Each scenario in configs/ and experiments/ (angles as pi/2 and 90deg included) passes the schema."""
    assert SCENARIOS, "no scenarios found"
    validator = jsonschema.validators.validator_for(schema)(schema)
    errors = [f"{list(e.path)}: {e.message}" for e in validator.iter_errors(parse(read_text(path)))]
    assert errors == []


@pytest.mark.parametrize("angle", ["pi/2", "-pi/3", "2*pi/3", "90deg", "1.5e-1", 0.5])
def test_schema_accepts_angle_expressions(schema, angle):
    """An angle field takes a number or any expression the parser accepts."""
    scenario = {"targets": {"t": {"position": [0.3, 0.1, 0.3], "rotation": {"rpy": [angle, 0, angle]}}}}
    jsonschema.validate(scenario, schema)


@pytest.mark.parametrize("angle", ["import os", "pi/2; x", True])
def test_schema_refuses_what_is_not_an_angle(schema, angle):
    """A string that is no arithmetic expression, or a bool, is not an angle to the schema either."""
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"targets": {"t": {"joints": [angle, 0, 0, 0, 0, 0]}}}, schema)


def test_every_property_has_a_description_with_its_unit(schema):
    """Each property of each model has a description, and a numeric one names its unit in brackets."""
    missing, unitless = [], []
    for name, obj in _objects(schema):
        for prop, sub in obj.get("properties", {}).items():
            text = sub.get("description", "")
            if not text:
                missing.append(f"{name}.{prop}")
            elif _has_number(sub) and not UNIT.search(text):
                unitless.append(f"{name}.{prop}: {text}")
    assert missing == [] and unitless == []


def test_rpy_and_sequence_conventions_are_described(schema):
    """The rpy and sequence descriptions give the order, the composition and the MATLAB equivalent."""
    rotation = schema["$defs"]["Rotation"]["properties"]
    assert "Rz(yaw)·Ry(pitch)·Rx(roll)" in rotation["rpy"]["description"]
    assert "eul2rotm([yaw pitch roll], 'ZYX')" in rotation["rpy"]["description"]
    assert "trotz(a)*trotx(b)" in rotation["sequence"]["description"]
