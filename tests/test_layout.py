"""The code's floors: every module's imports point down (or sideways, without a cycle), and at the top.

Floors, lowest first: ``controllers`` (no MuJoCo), ``sysid`` (may import ``controllers``), the twin's core
(``twin``), controller design (``twin.design``), the studies (``twin.studies``), the scenario scripts. A
module may import its own floor or a lower one; imports of project modules sit at the top of the module
(only a script's ``if __name__ == "__main__":`` block may hold one), and inside functions only the heavy
optional libraries are imported lazily.
"""
import ast
import functools
from pathlib import Path

import pytest

from conftest import ROOT

FLOORS = ("controllers", "sysid", "twin", "twin.design", "twin.studies", "scenarios")
PROJECT = ("controllers", "sysid", "twin", "scenarios")
#: imported inside functions on purpose: slow to import and only needed to draw, show progress or distribute
LAZY_ALLOWED = ("matplotlib", "tqdm", "dask", "distributed")
#: what the packages below the twin must never import
FORBIDDEN_BELOW_TWIN = ("mujoco", "dm_control", "twin")


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in ("controllers", "sysid", "twin", "scenarios"):
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            out[name] = path
    return out


MODULES = _modules()


def _floor(module: str) -> int:
    return max(i for i, f in enumerate(FLOORS) if module == f or module.startswith(f + "."))


def _is_main_guard(node: ast.AST) -> bool:
    return (isinstance(node, ast.If) and isinstance(node.test, ast.Compare)
            and isinstance(node.test.left, ast.Name) and node.test.left.id == "__name__")


def _imported(node: ast.AST, module: str) -> list[str]:
    """Module names an import statement brings in (``from a import b`` counts ``a.b`` if that is a module of
    the project, else ``a``); the project imports absolutely, so a relative import fails here."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    assert not node.level, f"{module}:{node.lineno}: relative import"
    return sorted({f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in MODULES else node.module
                   for a in node.names})


def _imports(module: str) -> tuple[list[tuple[int, str]], list[tuple[int, str]]]:
    """(top-level imports, imports anywhere else) of ``module``, as (line, module name)."""
    tree = ast.parse(MODULES[module].read_text())
    top_nodes = set()
    for node in tree.body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            top_nodes.add(node)
        elif isinstance(node, ast.Try):  # a guarded top-level import is still a top-level import
            top_nodes.update(n for n in ast.walk(node) if isinstance(n, (ast.Import, ast.ImportFrom)))
    main_guard = {n for node in tree.body if _is_main_guard(node) for n in ast.walk(node)}
    top, inner = [], []
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)) and node not in main_guard:
            (top if node in top_nodes else inner).extend((node.lineno, m) for m in _imported(node, module))
    return top, inner


def _project(name: str) -> bool:
    return name.split(".")[0] in PROJECT


@functools.cache  # one parse of every module serves every test of the walk
def _edges() -> dict[str, set[str]]:
    return {m: {name for _, name in _imports(m)[0] if _project(name) and name in MODULES and name != m}
            for m in MODULES}


def test_the_walk_sees_the_floors():
    """The walk finds modules on every floor and the known edges (a test that can fail if the walk is blind)."""
    floors = {_floor(m) for m in MODULES}
    assert floors == set(range(len(FLOORS)))
    edges = _edges()
    assert "twin.closed_loop" in edges["twin.studies.foup_dobc"]
    assert "controllers.dobc" in edges["twin.closed_loop"]


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_point_down_and_sit_at_the_top(module):
    top, inner = _imports(module)
    up = [(line, name) for line, name in top if _project(name) and _floor(name) > _floor(module)]
    assert not up, f"{module} imports a higher floor: {up}"
    local = [(line, name) for line, name in inner if name.split(".")[0] not in LAZY_ALLOWED]
    assert not local, f"{module} imports inside a function (move to the top): {local}"
    if _floor(module) <= FLOORS.index("sysid"):
        bad = [(line, name) for line, name in top + inner if name.split(".")[0] in FORBIDDEN_BELOW_TWIN]
        assert not bad, f"{module} (below the twin) imports {bad}"


def test_no_import_cycle():
    edges = _edges()
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for n in sorted(edges[m]):
            if state.get(n) == 1:
                cycle = stack[stack.index(n):] + [n]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if n not in state:
                visit(n)
        stack.pop()
        state[m] = 2

    for m in sorted(edges):
        if m not in state:
            visit(m)


@pytest.mark.slow
def test_every_scenario_has_its_study():
    """``scenarios/NAME.py`` -> ``twin/studies/NAME.py``, and the script imports that study."""
    for path in sorted((ROOT / "scenarios").glob("*.py")):
        study = f"twin.studies.{path.stem}"
        assert study in MODULES, f"{path.name} has no study module {study}"
        assert study in _edges()[f"scenarios.{path.stem}"], f"{path.name} does not import {study}"
