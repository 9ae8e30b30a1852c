"""Scenarios from TOML files and from names: :func:`load_scenario`, :func:`get_scenario`."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Mapping

from styles import DrivingStyle

from stackelberg_env.scenarios.cases import CASES
from stackelberg_env.scenarios.random import random_scenario
from stackelberg_env.scenarios.spec import Scenario, with_styles

__all__ = ["load_scenario", "get_scenario", "read_toml"]


def read_toml(path: Path, what: str) -> dict:
    """The table of a TOML file; a missing file or a syntax error is a ValueError naming the file."""
    if not path.is_file():
        raise ValueError(f"{what} {path} does not exist")
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: TOML syntax error: {exc}") from None


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario from TOML: top-level Scenario fields and a ``[[vehicles]]`` array (host first).

    Every problem is a ValueError that names the file: a missing file, a TOML syntax error,
    unknown or missing fields, invalid values.
    """
    p = Path(path)
    raw = read_toml(p, "scenario file")
    if "vehicles" not in raw or not isinstance(raw["vehicles"], list):
        raise ValueError(f"{p}: needs a [[vehicles]] array, host first")
    vehicles = raw.pop("vehicles")
    allowed = set(Scenario.__dataclass_fields__) - {"vehicles"}
    unknown = set(raw) - allowed
    if unknown:
        raise ValueError(f"{p}: unknown scenario fields {sorted(unknown)}; allowed: {sorted(allowed)}")
    if "n_lanes" not in raw:
        raise ValueError(f"{p}: missing required scenario field 'n_lanes' (an integer in [1, 5])")
    raw.setdefault("name", p.stem)
    try:
        return Scenario(vehicles=tuple(vehicles), **raw)
    except ValueError as exc:
        raise ValueError(f"{p}: {exc}") from None


def get_scenario(scenario: "str | Scenario | Path", styles: Mapping[str, str | DrivingStyle] | None = None) -> Scenario:
    """A Scenario from a case name ("case1".."case3", "random" = ``random_scenario(0)``), a TOML path or a
    Scenario, with styles applied."""
    if isinstance(scenario, Scenario):
        base = scenario
    elif isinstance(scenario, Path) or (isinstance(scenario, str) and scenario.endswith(".toml")):
        base = load_scenario(scenario)
    elif isinstance(scenario, str) and scenario in CASES:
        base = CASES[scenario]()
    elif isinstance(scenario, str) and scenario == "random":
        base = random_scenario(0)
    else:
        raise ValueError(f"scenario must be one of {sorted(CASES) + ['random']}, a .toml path or a Scenario, got {scenario!r}")
    return with_styles(base, styles)

