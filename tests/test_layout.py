"""The package's shape: small modules, no import cycle, each layer importing only the layers below it."""

from __future__ import annotations

import ast
import statistics
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "urvel"

# The data flow, bottom to top: a module may import its own layer and the layers below it, never above.
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    ("foundation", ("urvel", "urvel.errors", "urvel.atomic", "urvel.rotations", "urvel.signals")),
    ("scenario", ("urvel.scenario", "urvel.robots.registry")),
    ("robots", ("urvel.robots", "urvel.kinematics")),
    ("plan", ("urvel.plan", "urvel.switches", "urvel.streams")),
    ("control", ("urvel.control",)),
    ("loop", ("urvel.simulate",)),
    ("recorders", ("urvel.recorders", "urvel.analysis.metrics")),
    ("runs", ("urvel.runs",)),
    ("live", ("urvel.live",)),
    ("sweeps", ("urvel.sweeps",)),
    ("analysis", ("urvel.analysis",)),
    (
        "commands",
        (
            "urvel.check",
            "urvel.tables",
            "urvel.cli",
            "urvel.cli_options",
            "urvel.cli_sweeps",
            "urvel.cli_compare",
            "urvel.compare",
            "urvel.__main__",
        ),
    ),
]


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def layer_of(name: str) -> int:
    best, best_len = None, -1
    for i, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            if (name == prefix or name.startswith(prefix + ".")) and len(prefix) > best_len:
                best, best_len = i, len(prefix)
    assert best is not None, f"{name} belongs to no layer: add it to LAYERS"
    return best


def imports(name: str, path: Path, top_level_only: bool) -> set[str]:
    """The urvel modules that ``name`` imports (resolved to modules that exist)."""
    tree = ast.parse(path.read_text())
    known = modules()
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    found: set[str] = set()
    for node in nodes:
        if isinstance(node, ast.If) and top_level_only:
            continue  # `if TYPE_CHECKING:` blocks are not run
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                pkg = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
                base = ".".join(pkg[: len(pkg) - node.level + 1] + ([base] if base else []))
            # `from pkg import module` depends on that module (pkg's __init__ is a docstring or lazy)
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names]
        for t in targets:
            while t and t not in known:
                t = t.rpartition(".")[0]
            if t.startswith("urvel") and t != name:
                found.add(t)
    return found


def test_modules_are_small():
    """No module is over 300 lines, and the median is at most 150."""
    sizes = {n: len(p.read_text().splitlines()) for n, p in modules().items()}
    assert max(sizes.values()) <= 300, {n: s for n, s in sizes.items() if s > 300}
    assert statistics.median(sizes.values()) <= 150, statistics.median(sizes.values())


def test_no_module_imports_a_layer_above_it():
    """Every import, lazy ones inside functions included, goes to the same layer or a lower one."""
    wrong = []
    for name, path in modules().items():
        for target in imports(name, path, top_level_only=False):
            if layer_of(target) > layer_of(name):
                wrong.append(
                    f"{name} ({LAYERS[layer_of(name)][0]}) imports {target} ({LAYERS[layer_of(target)][0]})"
                )
    assert not wrong, "\n".join(wrong)


def test_no_import_cycle():
    """The graph of module-level imports has no cycle."""
    graph = {n: imports(n, p, top_level_only=True) for n, p in modules().items()}
    state: dict[str, int] = {}

    def visit(n: str, stack: list[str]) -> None:
        state[n] = 1
        for m in graph.get(n, ()):
            # a package's __init__ importing its own submodules is not a cycle of concepts
            if m.startswith(n + "."):
                continue
            if state.get(m) == 1:
                pytest.fail("import cycle: " + " → ".join([*stack[stack.index(m) :], m]))
            if m not in state:
                visit(m, [*stack, m])
        state[n] = 2

    for n in graph:
        if n not in state:
            visit(n, [n])


# Written in pieces, so that this file does not name them itself.
OUTSIDE = ("SP" + "EC", "FA" + "CTS", "../" + "shared")


def test_the_repository_stands_alone():
    """No file in the repository points at design notes that live outside it."""
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    hits = []
    for rel in files.split():
        path = ROOT / rel
        if path.suffix not in {".py", ".md", ".yaml", ".toml", ".txt", ""} or not path.is_file():
            continue
        for i, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            if any(needle in line for needle in OUTSIDE):
                hits.append(f"{rel}:{i}: {line.strip()[:80]}")
    assert not hits, "\n".join(hits)
