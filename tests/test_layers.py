"""The import layers hold: read from the source with ``ast`` (no module is imported).

* no two units of ``stackelberg_env`` import each other, also not lazily inside a function (a unit
  is a subpackage such as ``envs`` or a top-level module such as ``cli``), and no longer cycle of
  units either;
* no cycle of module imports in ``stackelberg_env``, ``planners`` and ``styles``;
* no module of ``stackelberg_env`` imports the lazy top-level facade ``stackelberg_env/__init__.py``
  (they import the modules that define the names);
* ``planners`` and ``styles`` never import ``stackelberg_env``.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("stackelberg_env", "planners", "styles")
FACADE = "stackelberg_env"


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def source_modules(root: Path = ROOT) -> dict[str, Path]:
    """{dotted module name: file} of every module of :data:`PACKAGES` under ``root``."""
    return {module_name(p, root): p for pkg in PACKAGES for p in sorted((root / pkg).rglob("*.py"))}


def imported_names(name: str, path: Path) -> list[tuple[str, int]]:
    """(imported dotted name, line) of every import statement of a module, anywhere in it
    (function bodies and ``if TYPE_CHECKING`` blocks included); ``from m import x`` also yields
    ``m.x`` (which counts when ``m.x`` is a module), and ``importlib.import_module("m")`` /
    ``__import__("m")`` with a literal name yields ``m``."""
    here = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            out += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = here[: len(here) - node.level + 1] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            out.append((module, node.lineno))
            out += [(f"{module}.{alias.name}", node.lineno) for alias in node.names]
        elif isinstance(node, ast.Call) and _is_dynamic_import(node.func) and node.args:
            first = node.args[0]
            if isinstance(first, ast.Constant) and isinstance(first.value, str):
                out.append((first.value, node.lineno))
    return out


def _is_dynamic_import(func: ast.expr) -> bool:
    """``import_module`` (bare or as ``importlib.import_module``) or ``__import__``."""
    name = func.attr if isinstance(func, ast.Attribute) else func.id if isinstance(func, ast.Name) else ""
    return name in ("import_module", "__import__")


def import_edges(modules: dict[str, Path]) -> dict[str, dict[str, int]]:
    """{module: {imported module of ``modules``: line}}."""
    edges: dict[str, dict[str, int]] = defaultdict(dict)
    for name, path in modules.items():
        for target, line in imported_names(name, path):
            if target in modules and target != name:
                edges[name].setdefault(target, line)
    return edges


def unit(module: str, modules: dict[str, Path]) -> str | None:
    """The unit of a ``stackelberg_env`` module: ``envs`` for stackelberg_env.envs.aec, ``cli`` for
    stackelberg_env.cli, the facade for stackelberg_env itself; None outside stackelberg_env."""
    parts = module.split(".")
    if parts[0] != FACADE:
        return None
    return parts[1] if len(parts) > 1 else FACADE


def mutual_units(edges: dict[str, dict[str, int]], modules: dict[str, Path]) -> list[str]:
    """Every pair of units importing each other, with one import line each way."""
    seen: dict[tuple[str, str], str] = {}
    for src, targets in edges.items():
        for dst, line in targets.items():
            a, b = unit(src, modules), unit(dst, modules)
            if a and b and a != b:
                seen.setdefault((a, b), f"{src} -> {dst} (line {line})")
    return sorted(f"{a} <-> {b}: {seen[a, b]}; {seen[b, a]}" for a, b in seen if a < b and (b, a) in seen)


def unit_edges(edges: dict[str, dict[str, int]], modules: dict[str, Path]) -> dict[str, dict[str, int]]:
    """{unit: {other unit it imports: a line}} of ``stackelberg_env`` (the facade left out: it
    names every unit lazily and no unit may import it, which :func:`upward_imports` checks)."""
    out: dict[str, dict[str, int]] = defaultdict(dict)
    for src, targets in edges.items():
        for dst, line in targets.items():
            a, b = unit(src, modules), unit(dst, modules)
            if a and b and a != b and FACADE not in (a, b):
                out[a].setdefault(b, line)
    return out


def cycles(edges: dict[str, dict[str, int]]) -> list[list[str]]:
    """The module import cycles: strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in edges.get(v, {}):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def upward_imports(edges: dict[str, dict[str, int]]) -> list[str]:
    """Imports that break the fixed rules: planners/styles -> stackelberg_env, anything -> the facade."""
    out = []
    for src, targets in sorted(edges.items()):
        for dst, line in targets.items():
            if src.split(".")[0] in ("planners", "styles") and dst.split(".")[0] == FACADE:
                out.append(f"{src} imports {dst} (line {line}): planners and styles never import stackelberg_env")
            elif dst == FACADE and src != FACADE:
                out.append(f"{src} imports the facade {FACADE} (line {line}): import the defining module")
    return out


@pytest.fixture(scope="module")
def graph():
    modules = source_modules()
    return modules, import_edges(modules)


def test_no_two_units_import_each_other(graph):
    modules, edges = graph
    assert mutual_units(edges, modules) == []


def test_no_module_import_cycle(graph):
    assert cycles(graph[1]) == []


def test_no_cycle_of_units(graph):
    modules, edges = graph
    assert cycles(unit_edges(edges, modules)) == []


def test_no_upward_import(graph):
    assert upward_imports(graph[1]) == []


def test_the_scan_sees_what_it_must(tmp_path):
    """The checks catch a lazy mutual import, a relative-import cycle and a planner importing the
    facade in a small fake tree (so that the tests above cannot pass by seeing nothing)."""
    files = {
        "stackelberg_env/__init__.py": "",
        "stackelberg_env/envs/__init__.py": "",
        "stackelberg_env/envs/aec.py": "from stackelberg_env.viz.render import draw\n",
        "stackelberg_env/viz/__init__.py": "",
        "stackelberg_env/viz/render.py": "def draw():\n    from ..envs import aec\n",
        "planners/__init__.py": "",
        "planners/a.py": "from . import b\n",
        "planners/b.py": "def f():\n    from .a import g\n    import stackelberg_env as se\n",
        "styles/__init__.py": "",
        # a cycle of three units, one edge of it a literal importlib.import_module
        "stackelberg_env/sim/__init__.py": "from stackelberg_env.agents import x\n",
        "stackelberg_env/agents/__init__.py": "from stackelberg_env.rollout import y\n",
        "stackelberg_env/rollout/__init__.py": "import importlib\n\ndef f():\n    importlib.import_module('stackelberg_env.sim')\n",
    }
    for rel, text in files.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text)
    modules = source_modules(tmp_path)
    edges = import_edges(modules)
    assert [m.split(":")[0] for m in mutual_units(edges, modules)] == ["envs <-> viz"]
    assert cycles(edges) == [
        ["planners.a", "planners.b"],
        ["stackelberg_env.agents", "stackelberg_env.rollout", "stackelberg_env.sim"],
        ["stackelberg_env.envs.aec", "stackelberg_env.viz.render"],
    ]
    assert sorted(map(sorted, cycles(unit_edges(edges, modules)))) == [["agents", "rollout", "sim"], ["envs", "viz"]]
    assert upward_imports(edges) == [
        "planners.b imports stackelberg_env (line 3): planners and styles never import stackelberg_env"
    ]


def test_the_moved_names_keep_their_old_paths():
    from stackelberg_env.envs import host_info as info_module
    from stackelberg_env.envs import render
    from stackelberg_env.experiments import pool, sweep
    from stackelberg_env.rollout import recorder
    from stackelberg_env.viz import render as old_render
    from stackelberg_env.viz.render import RenderOptions

    assert old_render is render and RenderOptions is render.RenderOptions
    assert recorder.host_info is info_module.host_info
    assert sweep.process_pool is pool.process_pool and sweep.WorkerDied is pool.WorkerDied


def test_old_decision_names_still_import_and_read_the_extras():
    from planners.game import HostDecision
    from planners.games import decision_fields
    from planners.idm import MobilDecision
    from planners.inference import BeliefDecision
    from planners.level_k import LevelKDecision
    from planners.nash import NashDecision
    from planners.stackelberg import StackelbergDecision

    assert NashDecision is LevelKDecision is BeliefDecision is MobilDecision is StackelbergDecision is HostDecision
    assert callable(decision_fields)
    d = HostDecision(0, 0.0, 0, (), 1.0, {0: 1.0}, {}, model="nash", details={"solution": "security", "n_equilibria": 0})
    assert (d.solution, d.n_equilibria) == ("security", 0)
    with pytest.raises(AttributeError, match="no attribute 'k'.*n_equilibria"):
        d.k
