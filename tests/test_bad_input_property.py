"""Random mutations of a good scenario never crash urvel: exit 0 or 2, one error line, nothing left after 2."""

from __future__ import annotations

import copy
import tempfile
from pathlib import Path
from typing import Any

import yaml
from helpers import invoke
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from urvel.scenario import ScenarioError, validate
from urvel.scenario.yaml_loader import parse

REPO = Path(__file__).resolve().parents[1]
DURATION_S = 0.2


def _base() -> dict:
    """configs/exercise_5_4.yaml, shortened to 0.2 s with its schedule scaled to fit."""
    data = parse((REPO / "configs" / "exercise_5_4.yaml").read_text())
    scale = DURATION_S / data["simulation"]["duration"]
    data["simulation"]["duration"] = DURATION_S
    for event in data["schedule"]:
        event["at"] = round(event["at"] * scale, 3)
    return data


BASE = _base()


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    return out


def _get(node: Any, path: tuple) -> Any:
    for part in path:
        node = node[part]
    return node


PATHS = _paths(BASE)[1:]  # every key and list item, at any depth
DICT_PATHS = [p for p in [(), *PATHS] if isinstance(_get(BASE, p), dict)]

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.just(10**400),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([float("nan"), float("inf"), float("-inf"), 1e308, -1e308, 0.0, -0.0, 1e-300]),
    st.text(st.characters(blacklist_categories=("Cs",)), max_size=12),
    st.sampled_from(["..", ".", "", "pi/0", "1e400", "nan", "x" * 300, "target_1", "singular_2", "adaptive"]),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=8,
)
mutation = st.one_of(
    st.tuples(st.just("replace"), st.sampled_from(PATHS), values),
    st.tuples(st.just("delete"), st.sampled_from(PATHS), st.none()),
    st.tuples(
        st.just("add"),
        st.sampled_from(DICT_PATHS),
        st.tuples(st.sampled_from(["zzz", "lamda", "<joints>", "1"]), values),
    ),
)


def _mutate(data: dict, kind: str, path: tuple, value: Any) -> None:
    try:
        if kind == "add":
            _get(data, path)[value[0]] = value[1]
            return
        parent = _get(data, path[:-1])
        if kind == "delete":
            del parent[path[-1]]
        else:
            parent[path[-1]] = value
    except (KeyError, IndexError, TypeError):
        pass  # an earlier mutation removed or replaced this path


def _flow(value: Any) -> str:
    return yaml.safe_dump(value, default_flow_style=True, width=10**6).removesuffix("\n...\n").strip()


def _short_enough(data: dict) -> bool:
    try:
        return validate(data, "s.yaml").n_steps <= 1000
    except ScenarioError:
        return True  # it will be refused before anything runs


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    mutations=st.lists(mutation, min_size=1, max_size=3),
    command=st.sampled_from(["check", "check", "check", "run"]),
    via_set=st.booleans(),
)
def test_mutated_scenarios_never_crash(mutations, command, via_set):
    """Any mutation of a good scenario (types, NaN/inf, 1e308, deleted or unknown keys, in the file or by --set):
    no traceback, exit 0 or 2, one `error:` line on exit 2, and nothing written on exit 2."""
    data, effective = copy.deepcopy(BASE), copy.deepcopy(BASE)
    overrides: list[str] = []
    for kind, path, value in mutations:
        if via_set and kind == "replace" and "sweep" not in path:
            overrides += ["--set", f"{'.'.join(map(str, path))}={_flow(value)}"]
        else:
            _mutate(data, kind, path, copy.deepcopy(value))
        _mutate(effective, kind, path, copy.deepcopy(value))
    if command == "run" and not _short_enough(effective):
        command = "check"  # a valid but long run would only make the test slow
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        (root / "s.yaml").write_text(yaml.safe_dump(data, allow_unicode=True))
        extra = ["--no-mcap", "--no-rrd", "--quiet", "--out", "out"] if command == "run" else []
        result = invoke(command, "s.yaml", *overrides, *extra, cwd=root)
        assert result.exception is None or isinstance(result.exception, SystemExit), repr(result.exception)
        assert result.exit_code in (0, 2), result.output
        assert "Traceback" not in result.output
        if result.exit_code == 2:
            assert result.stderr.startswith("error: s.yaml") and result.stderr.count("\n") == 1, result.stderr
            assert sorted(p.name for p in root.iterdir()) == ["s.yaml"]
        elif command == "run":
            assert (root / "out" / "summary.json").is_file()
