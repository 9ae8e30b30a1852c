"""Scenarios from TOML files and from names: :func:`load_scenario`, :func:`get_scenario`."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Mapping

from styles import DrivingStyle

from stackelberg_env.scenarios.cases import CASES
from stackelberg_env.scenarios.random import random_scenario
from stackelberg_env.scenarios.roads import ROAD_SCENES
from stackelberg_env.scenarios.spec import Scenario, with_road, with_styles

__all__ = ["load_scenario", "get_scenario", "read_toml"]


def read_toml(path: Path, what: str) -> dict:
    """The table of a TOML file; a missing or unreadable file, text that is not UTF-8 or a syntax
    error is a ValueError naming the file (and the line, for a syntax error).

    The file is parsed as data only (:mod:`tomllib`): nothing in it is executed or imported.
    """
    if path.is_dir():
        raise ValueError(f"{what} {path} is a folder, not a TOML file")
    if not path.is_file():
        raise ValueError(f"{what} {path} does not exist")
    try:
        text = path.read_bytes().decode("utf-8")
    except OSError as exc:
        raise ValueError(f"{what} {path} cannot be read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        line = path.read_bytes()[: exc.start].count(b"\n") + 1
        raise ValueError(f"{what} {path}: not UTF-8 text (byte {exc.object[exc.start]:#04x} on line {line}); TOML files must be UTF-8") from None
    try:
        return tomllib.loads(text)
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


def get_scenario(scenario: "str | Scenario | Path", styles: Mapping[str, str | DrivingStyle] | None = None, road: object = None) -> Scenario:
    """A Scenario from a case name ("case1".."case3", "merge", "lane_drop", "random" =
    ``random_scenario(0)``), a TOML path or a Scenario, with styles applied and, when ``road`` is
    given, its road replaced (:func:`~stackelberg_env.scenarios.spec.with_road`)."""
    if isinstance(scenario, Scenario):
        base = scenario
    elif isinstance(scenario, Path) or (isinstance(scenario, str) and scenario.endswith(".toml")):
        base = load_scenario(scenario)
    elif isinstance(scenario, str) and scenario in CASES:
        base = CASES[scenario]()
    elif isinstance(scenario, str) and scenario in ROAD_SCENES:
        base = ROAD_SCENES[scenario]()
    elif isinstance(scenario, str) and scenario == "random":
        base = random_scenario(0)
    else:
        raise ValueError(f"scenario must be one of {sorted(CASES) + sorted(ROAD_SCENES) + ['random']}, a .toml path or a Scenario, got {scenario!r}")
    return with_road(with_styles(base, styles), road)

