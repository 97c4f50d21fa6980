"""scenario.yaml's text (urvel.scenario.emitter) is PyYAML's yaml.dump of the same data, byte for byte."""

from __future__ import annotations

import random
import re
import sys
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from urvel import __version__
from urvel.scenario import dump, load, validate
from urvel.scenario.emitter import Unsupported, dump_yaml, emit, pyyaml_dump

REPO = Path(__file__).resolve().parents[1]
SHIPPED = sorted([*(REPO / "configs").glob("*.yaml"), *(REPO / "experiments").glob("*.yaml")])
sys.path.insert(0, str(REPO / "tests" / "bench"))
from bench_extra import exercise_data  # noqa: E402  (the 6000-event exercise of the benchmark)

# strings whose YAML needs care: words YAML 1.1 reads as booleans or null, numbers, indicators,
# white space at either end, quotes, escapes, non-ASCII (escaped: allow_unicode is off), long ones
AWKWARD = [
    *("yes", "no", "on", "off", "y", "n", "Y", "true", "False", "null", "~", "NULL", "Null"),
    *("1e3", "1.0", "0x1f", "010", "1_000", "0o7", "+1", "-1", ".5", "5.", "1e+3", "1.0e+3", ".inf", ".nan"),
    *("", " x", "x ", " ", "  ", "a: b", "a:b", ":x", "x:", "#", "a #b", "a# b", "- x", "-", "--", "---"),
    *("...", "?", "? x", "?x", ":", "[x]", "{x}", "a, b", "a,b", "*x", "&x", "!x", "%x", "@x", "`x", "|"),
    *(">", "<<", "=", "'", '"', "it's", 'a"b', "\\", "x\\y", "a\tb", "\t", "2001-12-14", "12:30", "1:30:00"),
    *("é", "日本", "\x85", "\u2028", "\x00", "\x7f", "\ufeff", "a\nb", "a  b", "lambda", "at", "x" * 130),
    *("ab " * 50, "word " * 23 + "end", "k" * 127, "k" * 128),
]


def resolved(path: Path) -> dict:
    """A scenario's resolved mapping, as urvel.scenario.dump writes it."""
    scenario, _ = load(path)
    data = scenario.model_dump(mode="json", by_alias=True, exclude_none=True)
    return {**data, "urvel_version": __version__}


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_shipped_scenarios_are_pyyaml_text(path: Path) -> None:
    """Every shipped scenario's resolved text is PyYAML's, made by the emitter (no fall-back)."""
    data = resolved(path)
    assert emit(data) == pyyaml_dump(data)
    scenario, _ = load(path)
    assert dump(scenario) == pyyaml_dump(data)


def test_long_schedule_is_pyyaml_text() -> None:
    """The benchmark's 6000-event schedule gives PyYAML's text, made by the emitter."""
    scenario = validate(exercise_data(6000), "exercise")
    data = {**scenario.model_dump(mode="json", by_alias=True, exclude_none=True), "urvel_version": "0"}
    text = emit(data)
    assert text == pyyaml_dump(data)
    assert text.count("\n- {at: ") == 6000  # each event a line of its own


def _string(r: random.Random) -> str:
    c = r.random()
    if c < 0.4:
        return r.choice(AWKWARD)
    if c < 0.65:
        return "".join(r.choice("ab :#-,'\"[]{}?!&*\té0.19e+") for _ in range(r.randint(0, 12)))
    if c < 0.75:
        return "".join(r.choice("abc ") for _ in range(r.randint(20, 160)))
    return "".join(r.choice("abcdefghij_") for _ in range(r.randint(1, 40)))


def _scalar(r: random.Random) -> Any:
    c = r.random()
    if c < 0.4:
        return _string(r)
    if c < 0.65:
        floats = [0.0, -0.0, 1e17, 1e-5, 1.5e300, float("inf"), float("-inf"), float("nan"), 0.1, -2.5]
        return r.choice([*floats, r.uniform(-1e3, 1e3), r.random() * 10 ** r.randint(-20, 20)])
    if c < 0.8:
        return r.choice([0, 1, -1, 10**20, r.randint(-(10**9), 10**9)])
    return r.choice([True, False, None])


def _node(r: random.Random, depth: int) -> Any:
    c = r.random()
    if depth > 3 or c < 0.45:
        return _scalar(r)
    n = r.choice([0, 1, 2, 3, 5, 8, 30] if depth == 1 else [0, 1, 2, 3, 5])
    if c < 0.72:
        return [_node(r, depth + 1) for _ in range(n)]
    return {(_string(r) if r.random() < 0.8 else _scalar(r)): _node(r, depth + 1) for _ in range(n)}


def _declined(data: Any, seed: int) -> bool:
    """Whether the emitter declined ``data``; its text, and dump_yaml's, must be PyYAML's."""
    expected = pyyaml_dump(data)
    assert dump_yaml(data) == expected, f"seed {seed}"
    try:
        assert emit(data) == expected, f"seed {seed}"
    except Unsupported:
        return True
    return False


def test_random_documents_are_pyyaml_text() -> None:
    """Seeded random nested documents: the emitter's text is PyYAML's, or it declines and the dump is
    PyYAML's own; it declines only a minority."""
    declined = 0
    for seed in range(800):
        r = random.Random(seed)
        data = {_string(r): _node(r, 1) for _ in range(r.randint(0, 8))}
        declined += _declined(data, seed)
    assert declined < 800 * 0.8  # most documents hold a string it declines; enough are its own


keys = st.one_of(st.sampled_from(AWKWARD), st.text(max_size=20), st.integers(), st.booleans(), st.none())
scalars = st.one_of(keys, st.floats(), st.text(alphabet="ab :,#'\"-", max_size=150))
documents = st.dictionaries(
    keys,
    st.recursive(
        scalars,
        lambda inner: st.lists(inner, max_size=5) | st.dictionaries(keys, inner, max_size=5),
        max_leaves=20,
    ),
    max_size=5,
)


@settings(max_examples=100, derandomize=True, deadline=None)
@given(documents)
def test_any_document_dumps_as_pyyaml(data: dict) -> None:
    """Whatever the plain data, dump_yaml gives PyYAML's text (the emitter's own, or PyYAML's)."""
    expected = pyyaml_dump(data)
    assert dump_yaml(data) == expected
    try:
        assert emit(data) == expected
    except Unsupported:
        pass


shared = [1, 2]
FALLBACKS = {
    "a space past the width": {"a": {"b": ["word " * 30]}},
    "a line break": {"a": "two\nlines"},
    "a complex key": {"k" * 130: 1},
    "a container met twice": {"a": shared, "b": shared},
    "a tuple": {"a": (1, 2)},
    "a str subclass": {"a": type("Name", (str,), {})("x")},
    "a scalar document": "just text",
}


@pytest.mark.parametrize("data", FALLBACKS.values(), ids=FALLBACKS.keys())
def test_fallback_is_pyyaml_itself(data: Any) -> None:
    """What the emitter does not restate makes it decline, and dump_yaml gives PyYAML's text or error."""
    with pytest.raises(Unsupported):
        emit(data)
    try:
        expected: Any = pyyaml_dump(data)
    except Exception as exc:  # PyYAML's SafeDumper refuses it: so does dump_yaml, with the same error
        with pytest.raises(type(exc)):
            dump_yaml(data)
    else:
        assert dump_yaml(data) == expected


def test_flow_lines_break_as_pyyaml() -> None:
    """A flow collection longer than the width breaks where PyYAML breaks it, at every indentation."""

    def row() -> list[float]:
        return [float(i) + 0.123456789 for i in range(40)]

    def level(depth: int) -> Any:
        inner = {"row": row(), "map": dict(zip("abcdefghijklmnopqrstuvwxyz", row(), strict=False))}
        if depth == 0:
            return inner
        return {"k": level(depth - 1), "s": [row()[:3], {"x": level(depth - 1)}, [row()]]}

    for depth in range(5):
        data = level(depth)
        text = emit(data)
        assert text == pyyaml_dump(data)
        assert re.search(r"^ +[0-9a-z]", text, re.MULTILINE)  # a flow line did break past the width


SHORT = [s for s in AWKWARD if len(s) < 20 and "\n" not in s]  # strings the emitter writes in flow style


def _long_list(r: random.Random) -> list:
    """A list long enough to be made column by column: mappings of a few shapes (some repeated, a few
    rare), values of any scalar (a column of one value, of zeros of both signs), now and then a container."""
    shapes = [tuple(r.choice(["at", "lambda", "target", "reset", *SHORT]) for _ in range(r.randint(0, 4)))]
    shapes += [tuple(dict.fromkeys(s)) for s in (("at", "lambda"), ("at", "target"), ("at", "weights"))]
    if r.random() < 0.2:
        shapes.append((1, "at") if r.random() < 0.5 else (True, "at"))  # 1 == True: keys equal, texts not
    constant = r.choice([0.05, -0.0, 0.0, 1e-5, 2.5e17, "a: b", True])
    out: list = []
    for _ in range(r.randint(64, 400)):
        keys = r.choice(shapes[:2]) if r.random() < 0.7 else r.choice(shapes)
        row: dict = {}
        for k in keys:
            c = r.random()
            if c < 0.02:
                row[k] = [1.0, 2.0] if r.random() < 0.5 else {"p": [1.0]}
            elif c < 0.025:
                row[k] = _scalar(r)  # now and then one that the emitter declines
            elif k == "lambda" and c < 0.6:
                row[k] = constant
            elif k == "at" and c < 0.8:
                row[k] = round(r.uniform(0, 30), r.randint(0, 7))
            else:
                row[k] = r.choice([*SHORT, 0.0, -0.0, 1e16, float("nan"), float("-inf"), 7, None, False])
        out.append(row)
    if r.random() < 0.1:
        out.append([1, 2, {"a": 1}] if r.random() < 0.5 else 3.0)  # not only mappings: item by item
    return out


def test_long_lists_of_mappings_are_pyyaml_text() -> None:
    """Long lists of mappings (a schedule's, made column by column), of any shapes and scalars, in a
    mapping, at the top, nested: the emitter's text is PyYAML's, or it declines; mostly its own."""
    declined = 0
    for seed in range(100):
        r = random.Random(seed)
        events = _long_list(r)
        data = r.choice(
            [
                {"schedule": events},
                {"a": {"b": events}},
                {"s": [events, [dict(e) if type(e) is dict else e for e in events[:70]]]},
            ]
        )
        declined += _declined(data, seed)
    assert declined < 100 * 0.6
