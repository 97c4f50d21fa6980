"""Start-up: the commands that only print (help, schema) import none of the simulation's libraries."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("numba", "rerun", "pinocchio", "matplotlib")


def _imports(*args: str) -> tuple[subprocess.CompletedProcess, set[str]]:
    """Run ``python -X importtime -m urvel ARGS`` (the console entry); the top-level packages it imported."""
    done = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "urvel", *args],
        capture_output=True,
        text=True,
        timeout=60,
    )
    names = {
        line.rsplit("|", 1)[1].strip().split(".")[0]
        for line in done.stderr.splitlines()
        if line.startswith("import time:") and "|" in line
    }
    assert "urvel" in names  # the importtime report was read
    return done, names


@pytest.mark.parametrize("args", [("--help",), ("check", "--help"), ("schema",)])
def test_printing_commands_import_no_simulation_library(args):
    """`urvel --help`, `urvel check --help` and `urvel schema` import neither numba, rerun, Pinocchio nor matplotlib."""
    done, names = _imports(*args)
    assert done.returncode == 0, done.stderr[-2000:]
    assert sorted(names & set(HEAVY)) == []


def test_help_exits_0_and_prints_usage():
    """`python -m urvel --help` exits 0 and prints the usage and every command."""
    done = subprocess.run(
        [sys.executable, "-m", "urvel", "--help"], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("Usage: ")
    for command in ("run", "check", "robots", "schema", "view", "sweep", "report"):
        assert f"  {command} " in done.stdout


def test_registry_imports_only_the_standard_library():
    """The robot registry (names, DH tables, limits) and the lazy ``urvel.robots`` load neither numpy nor Pinocchio."""
    code = (
        "import sys; from urvel.robots import REGISTRY, JOINT_NAMES, ur_description_dir; "
        "import urvel.robots.registry; "
        "print(sorted(m for m in ('numpy', 'pinocchio') if m in sys.modules), len(REGISTRY))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["[]", "9"]


def test_schema_prints_the_scenario_json_schema():
    """`urvel schema` prints a JSON Schema (an object with a robot property) on stdout."""
    done, _ = _imports("schema")
    schema = json.loads(done.stdout)
    assert schema["type"] == "object" and "robot" in schema["properties"]
