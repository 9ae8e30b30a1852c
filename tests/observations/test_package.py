"""The observations live in one package, stackelberg_env.observations: a registry and factory in
its ``__init__``, one module per observation type, and no import from ``sim`` back into it."""

import ast
import dataclasses
import importlib.util
from pathlib import Path

import pytest

import stackelberg_env.observations as observations
from stackelberg_env.observations import OBSERVATION_TYPES, KinematicsObservation, make_observer, observation_spec

ROOT = Path(__file__).resolve().parents[2]
OLD_MODULES = ["observation", "observations", "observers", "kinematics", "occupancy"]


@pytest.mark.parametrize("name", OLD_MODULES)
def test_the_old_sim_modules_are_gone(name):
    assert importlib.util.find_spec(f"stackelberg_env.sim.{name}") is None


def _imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            found.add(node.module)
    return found


def test_sim_never_imports_the_observations():
    files = sorted((ROOT / "stackelberg_env" / "sim").glob("*.py"))
    assert files
    upward = {f.name: sorted(m for m in _imported_modules(f) if m.startswith("stackelberg_env.observations")) for f in files}
    assert not any(upward.values()), upward


def test_the_observations_import_only_sim_and_planners_of_the_project():
    for path in sorted((ROOT / "stackelberg_env" / "observations").glob("*.py")):
        project = {m for m in _imported_modules(path) if m.split(".")[0] in ("stackelberg_env", "planners", "styles")}
        outside = sorted(m for m in project if not m.startswith(("stackelberg_env.observations", "stackelberg_env.sim", "planners", "styles")))
        assert not outside, f"{path.name} imports {outside}"


def test_every_type_has_its_own_module_in_the_package():
    modules = []
    for name, (spec_cls, observer_cls) in OBSERVATION_TYPES.items():
        assert spec_cls.__module__ == observer_cls.__module__, name
        assert spec_cls.__module__.startswith("stackelberg_env.observations."), name
        assert dataclasses.is_dataclass(spec_cls) and observer_cls.type_name == name
        modules.append(spec_cls.__module__)
    assert len(set(modules)) == len(modules) == len(OBSERVATION_TYPES)


@pytest.mark.parametrize("name", list(OBSERVATION_TYPES))
def test_the_factory_builds_each_registered_type(name):
    spec_cls, observer_cls = OBSERVATION_TYPES[name]
    for spec in (name, {"type": name}, spec_cls()):
        observer = make_observer(spec)
        assert type(observer) is observer_cls and observer.spec == spec_cls()
        assert observations.is_builtin(observer)


def test_a_spec_subclass_gets_its_base_types_observer():
    @dataclasses.dataclass(frozen=True)
    class Wider(KinematicsObservation):
        pass

    spec = Wider(vehicles_count=3)
    assert observation_spec(spec) is spec
    observer = make_observer(spec)
    assert type(observer) is OBSERVATION_TYPES["kinematics"][1] and observer.rows == 3


def test_an_unknown_type_names_the_registered_ones():
    with pytest.raises(ValueError, match=r"observation\['type'\] must be one of \['kinematics', 'occupancy_grid'\]"):
        make_observer({"type": "lidar"})
