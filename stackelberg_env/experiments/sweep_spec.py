"""Sweep specifications: read, check and expand a parameter sweep into points.

A spec (TOML, or the same structure as a dict) names a base scenario and the
axes to vary::

    base = "case1"              # a scenario name (case1..case3, merge, lane_drop) or a TOML path (relative to the spec file)
    duration_s = 15.0           # optional override of the base's duration [s]
    plot = ["V1.x,V2.x,V2.style:n_lane_changes"]   # optional default phase plots
    [grid]                      # full factorial; every value list is an axis
    "V1.x" = [40, 45, 50]
    "V2.style" = ["aggressive", "normal", "cautious"]
    [sample]                    # optional: n seeded uniform draws over [lo, hi] ranges
    n = 20
    seed = 0
    "V2.speed" = [10.0, 14.0]

With both tables, every grid point is combined with every sampled draw
(n_grid * n points). Axis keys:

- ``<vehicle>.<field>``: a vehicle of the base (``V2.x``), fields x [m], speed [m/s],
  lane (1 = leftmost), style, desired_speed [m/s], reactive, length [m], width [m];
- scenario fields: n_lanes, duration_s [s], dt [s], lane_width [m], speed_limit [m/s],
  min_headway [m];
- ``game.<field>`` (:class:`planners.params.GameConfig`), including the nested
  ``game.cost.<field>`` (CostParams) and ``game.host_weights.<safety|comfort|efficiency>``;
- ``mpc.<field>`` (:class:`planners.mpc.MPCConfig`);
- ``seed``: the episode's reset seed (default: derived from a hash of the point's values).

Checked before any run: every key, every value's type, finiteness, style names,
each vehicle value on its own (VehicleSpec's checks), and each game/mpc value
against the defaults when it is the only axis of that config. What depends on
a combination (vehicles overlapping, a speed above the speed limit, n_c >= n_p,
a scenario ``dt`` the planner's ``mpc.dt`` does not sample at) is checked per
point by :func:`build_point` and reported in that point's row as ``invalid:``.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import tomllib
import typing
from dataclasses import dataclass, fields, is_dataclass, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from planners.mpc import MPCConfig
from planners.params import GameConfig
from stackelberg_env.strict_json import dumps

__all__ = ["Axis", "SweepSpec", "load_spec", "parse_spec", "build_point", "point_seed", "config_overrides", "VEHICLE_FIELDS", "SCENARIO_FIELDS", "MAX_POINTS"]

VEHICLE_FIELDS = ("x", "speed", "lane", "style", "desired_speed", "reactive", "length", "width")
SCENARIO_FIELDS = ("n_lanes", "duration_s", "dt", "lane_width", "speed_limit", "min_headway")
TOP_LEVEL_KEYS = ("base", "duration_s", "grid", "sample", "plot")
MAX_POINTS = 1_000_000
SPEC_FORMAT = 1


def _kind_of_hint(hint: Any) -> type:
    """bool, int, float or str: what a field accepts from a spec (``float | None`` -> float)."""
    options = typing.get_args(hint) or (hint,)
    for kind in (bool, int, float, str):
        if kind in options:
            return kind
    raise TypeError(f"unsupported field type {hint!r}")


def _leaf_fields(cls: type, prefix: str) -> dict[str, tuple[tuple[str, ...], type]]:
    """Dotted key -> (attribute path, kind) for every scalar field of a (nested) dataclass."""
    hints = typing.get_type_hints(cls)
    out: dict[str, tuple[tuple[str, ...], type]] = {}
    for f in fields(cls):
        hint = hints[f.name]
        if isinstance(hint, type) and is_dataclass(hint):
            for key, (path, kind) in _leaf_fields(hint, f"{prefix}.{f.name}").items():
                out[key] = ((f.name,) + path, kind)
        else:
            out[f"{prefix}.{f.name}"] = ((f.name,), _kind_of_hint(hint))
    return out


def _vehicle_kinds() -> dict[str, type]:
    from stackelberg_env.scenarios import VehicleSpec

    hints = typing.get_type_hints(VehicleSpec)
    return {name: _kind_of_hint(hints[name]) for name in VEHICLE_FIELDS}


def _scenario_kinds() -> dict[str, type]:
    from stackelberg_env.scenarios import Scenario

    hints = typing.get_type_hints(Scenario)
    return {name: _kind_of_hint(hints[name]) for name in SCENARIO_FIELDS}


CONFIG_FIELDS = {"game": _leaf_fields(GameConfig, "game"), "mpc": _leaf_fields(MPCConfig, "mpc")}


@dataclass(frozen=True)
class Axis:
    """One swept key.

    key : as written in the spec, e.g. "V2.x"; also the results.csv column name
    kind : bool, int, float or str
    target : ("vehicle", name, field) | ("scenario", field) | ("game" | "mpc", attribute path) | ("seed",)
    values : the grid values (None for a sampled axis)
    low, high : the sampled range (None for a grid axis)
    """

    key: str
    kind: type
    target: tuple
    values: tuple | None = None
    low: float | None = None
    high: float | None = None

    @property
    def sampled(self) -> bool:
        return self.values is None


@dataclass(frozen=True)
class SweepSpec:
    """A checked sweep: base scenario, axes (grid first, then sampled), sample size and seed, plot requests."""

    base_label: str
    base: Any  # stackelberg_env.Scenario
    axes: tuple[Axis, ...]
    n_sample: int = 0
    sample_seed: int = 0
    plots: tuple[str, ...] = ()

    @property
    def grid_axes(self) -> tuple[Axis, ...]:
        return tuple(a for a in self.axes if not a.sampled)

    @property
    def sample_axes(self) -> tuple[Axis, ...]:
        return tuple(a for a in self.axes if a.sampled)

    @property
    def n_points(self) -> int:
        n = math.prod(len(a.values) for a in self.grid_axes)
        return n * (self.n_sample if self.sample_axes else 1)

    def normalized(self) -> dict:
        """The spec as plain JSON data; what the fingerprint hashes (plot requests excluded)."""
        return {
            "format": SPEC_FORMAT,
            "base": self.base_label,
            "base_scenario": repr(self.base),
            "grid": [[a.key, list(a.values)] for a in self.grid_axes],
            "sample": {"n": self.n_sample, "seed": self.sample_seed, "ranges": [[a.key, a.low, a.high] for a in self.sample_axes]}
            if self.sample_axes
            else None,
        }

    def fingerprint(self) -> str:
        """sha256 of the normalized spec: two specs with the same fingerprint have the same points."""
        text = dumps(self.normalized(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def points(self) -> list[dict[str, Any]]:
        """Every point as {axis key: value}, grid in spec order (first axis slowest), then the draws.

        Sampled floats are rounded to 6 decimals so that the value in the row reproduces the run exactly.
        """
        grid = self.grid_axes
        combos = list(itertools.product(*(a.values for a in grid)))
        draws: list[tuple] = [()]
        if self.sample_axes:
            rng = np.random.default_rng(self.sample_seed)
            draws = []
            for _ in range(self.n_sample):
                draw = []
                for a in self.sample_axes:
                    if a.kind is int:
                        draw.append(int(rng.integers(int(a.low), int(a.high) + 1)))
                    else:
                        draw.append(round(float(rng.uniform(a.low, a.high)), 6))
                draws.append(tuple(draw))
        keys = [a.key for a in grid] + [a.key for a in self.sample_axes]
        return [dict(zip(keys, c + d)) for c in combos for d in draws]


def _target(key: str, vehicle_names: list[str]) -> tuple[tuple, type]:
    """Parse an axis key into its target and kind; a bad key names itself and lists what is allowed."""
    if not isinstance(key, str):
        raise ValueError(f"axis key must be a string, got {key!r}")
    if key == "seed":
        return ("seed",), int
    head, _, rest = key.partition(".")
    if head in CONFIG_FIELDS and rest:
        table = CONFIG_FIELDS[head]
        if key not in table:
            raise ValueError(f"unknown axis {key!r}; {head} keys are: {', '.join(table)}")
        path, kind = table[key]
        return (head, path), kind
    if head in vehicle_names and rest:
        kinds = _vehicle_kinds()
        if rest not in kinds:
            raise ValueError(f"unknown axis {key!r}; vehicle fields are: {', '.join(VEHICLE_FIELDS)} (e.g. {head}.x)")
        return ("vehicle", head, rest), kinds[rest]
    kinds = _scenario_kinds()
    if key in kinds:
        return ("scenario", key), kinds[key]
    raise ValueError(
        f"unknown axis {key!r}; allowed: <vehicle>.<field> with vehicles {', '.join(vehicle_names)} and fields "
        f"{', '.join(VEHICLE_FIELDS)}; scenario fields {', '.join(SCENARIO_FIELDS)}; game.<field> "
        f"({', '.join(k[5:] for k in CONFIG_FIELDS['game'])}); mpc.<field> ({', '.join(k[4:] for k in CONFIG_FIELDS['mpc'])}); seed"
    )


def _checked_value(key: str, kind: type, value: Any) -> Any:
    """The value in its column's type (ints widen to float for float fields), or ValueError."""
    if kind is bool:
        ok = isinstance(value, bool)
    elif kind is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif kind is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    else:
        ok = isinstance(value, str) and value != ""
    if not ok:
        raise ValueError(f"{key!r}: value {value!r} is not a {'finite number' if kind is float else kind.__name__}")
    return float(value) if kind is float else value


def _check_alone(spec_axes: list[Axis], base: Any) -> None:
    """Values that fail on their own, whatever the other axes are, are spec errors (not per-point ones)."""
    from styles import resolve_style

    roots: dict[str, int] = {}
    for a in spec_axes:
        if a.target[0] in CONFIG_FIELDS:
            roots[a.target[0]] = roots.get(a.target[0], 0) + 1
    for a in spec_axes:
        values = a.values if a.values is not None else (a.low, a.high)
        for v in values:
            where = f"{'grid' if a.values is not None else 'sample'} {a.key!r} value {v!r}"
            try:
                if a.target[0] == "vehicle":
                    if a.target[2] == "style":
                        resolve_style(v)
                    replace(base.vehicle(a.target[1]), **{a.target[2]: v})
                elif a.target[0] in CONFIG_FIELDS and roots[a.target[0]] == 1:
                    default = GameConfig() if a.target[0] == "game" else MPCConfig()
                    _with_path(default, {a.target[1]: v})
                elif a.target == ("seed",) and v < 0:
                    raise ValueError("seed must be >= 0")
            except ValueError as exc:
                raise ValueError(f"{where}: {exc}") from None


def _parse_base(raw: Mapping[str, Any], root: Path | None) -> tuple[str, Any]:
    """(label, base Scenario) of a spec, with its duration override applied."""
    from stackelberg_env.scenarios import get_scenario

    label = raw.get("base")
    if not isinstance(label, str) or not label:
        raise ValueError("spec: base must be a scenario name (case1, case2, case3, merge, lane_drop) or a scenario .toml path")
    where: Any = label
    if label.endswith(".toml"):
        where = Path(label) if root is None or Path(label).is_absolute() else root / label
        if not where.is_file():
            raise ValueError(f"spec: base scenario file {str(where)!r} does not exist")
    try:
        base = get_scenario(where)
    except (ValueError, OSError, tomllib.TOMLDecodeError) as exc:
        raise ValueError(f"spec: base: {exc}") from None
    if "duration_s" in raw:
        d = raw["duration_s"]
        if isinstance(d, bool) or not isinstance(d, (int, float)) or not math.isfinite(d) or d <= 0:
            raise ValueError(f"spec: duration_s must be a finite number > 0 [s], got {d!r}")
        base = replace(base, duration_s=float(d))
    return label, base


def _grid_axes(grid: Mapping[str, Any], names: list[str]) -> list[Axis]:
    axes: list[Axis] = []
    for key, values in grid.items():
        target, kind = _target(key, names)
        if not isinstance(values, list) or not values:
            raise ValueError(f"grid {key!r}: must be a non-empty list of values, got {values!r}")
        checked = tuple(_checked_value(key, kind, v) for v in values)
        if len(set(checked)) != len(checked):
            raise ValueError(f"grid {key!r}: values must be distinct, got {list(values)}")
        axes.append(Axis(key, kind, target, values=checked))
    return axes


def _sample_axes(sample: Any, grid: Mapping[str, Any], names: list[str]) -> tuple[list[Axis], int, int]:
    """(sampled axes, n, seed) of a [sample] table."""
    if not isinstance(sample, Mapping):
        raise ValueError("spec: [sample] must be a table with n, seed and key = [low, high] ranges")
    n_sample, sample_seed = sample.get("n"), sample.get("seed", 0)
    if isinstance(n_sample, bool) or not isinstance(n_sample, int) or not 1 <= n_sample <= MAX_POINTS:
        raise ValueError(f"sample: n must be an integer in [1, {MAX_POINTS}], got {n_sample!r}")
    if isinstance(sample_seed, bool) or not isinstance(sample_seed, int) or sample_seed < 0:
        raise ValueError(f"sample: seed must be an integer >= 0, got {sample_seed!r}")
    ranges = {k: v for k, v in sample.items() if k not in ("n", "seed")}
    if not ranges:
        raise ValueError("sample: needs at least one key = [low, high] range besides n and seed")
    axes: list[Axis] = []
    for key, rng in ranges.items():
        target, kind = _target(key, names)
        if key in grid:
            raise ValueError(f"sample {key!r}: is already a [grid] axis; use one or the other")
        if kind not in (int, float):
            raise ValueError(f"sample {key!r}: only numeric fields can be sampled; put it in [grid] instead")
        if not isinstance(rng, list) or len(rng) != 2:
            raise ValueError(f"sample {key!r}: must be a [low, high] range, got {rng!r}")
        lo, hi = (_checked_value(key, kind, v) for v in rng)
        if lo > hi:
            raise ValueError(f"sample {key!r}: low must be <= high, got [{lo!r}, {hi!r}]")
        axes.append(Axis(key, kind, target, low=lo, high=hi))
    return axes, n_sample, sample_seed


def parse_spec(raw: Mapping[str, Any], root: Path | None = None) -> SweepSpec:
    """Check a spec dict (the parsed TOML) and return the :class:`SweepSpec`; ValueError names what is wrong.

    root : folder that a relative ``base`` TOML path is read from (the spec file's folder)
    """
    if not isinstance(raw, Mapping):
        raise ValueError(f"a sweep spec must be a table, got {type(raw).__name__}")
    unknown = [k for k in raw if k not in TOP_LEVEL_KEYS]
    if unknown:
        raise ValueError(f"unknown spec keys {unknown}; allowed: {', '.join(TOP_LEVEL_KEYS)}")
    label, base = _parse_base(raw, root)
    names = [v.name for v in base.vehicles]
    grid = raw.get("grid", {})
    sample = raw.get("sample")
    if not isinstance(grid, Mapping):
        raise ValueError("spec: [grid] must be a table of key = [values]")
    if not grid and not sample:
        raise ValueError("spec: needs a [grid] table, a [sample] table or both")
    axes = _grid_axes(grid, names)
    n_sample, sample_seed = 0, 0
    if sample is not None:
        sampled, n_sample, sample_seed = _sample_axes(sample, grid, names)
        axes.extend(sampled)
    _check_alone(axes, base)
    plots = raw.get("plot", [])
    if isinstance(plots, str):
        plots = [plots]
    if not isinstance(plots, list) or not all(isinstance(p, str) for p in plots):
        raise ValueError("spec: plot must be a list of \"X,Y[,FACET]:OUTCOME\" strings")
    spec = SweepSpec(label, base, tuple(axes), n_sample, sample_seed, tuple(plots))
    if spec.n_points > MAX_POINTS:
        raise ValueError(f"spec: {spec.n_points} points exceed the limit of {MAX_POINTS}")
    return spec


def load_spec(path: str | Path) -> SweepSpec:
    """Read and check a spec TOML file; a relative ``base`` path is read from the spec's folder."""
    from stackelberg_env.scenarios.loading import read_toml

    p = Path(path)
    raw = read_toml(p, "spec file")
    try:
        return parse_spec(raw, root=p.parent)
    except ValueError as exc:
        raise ValueError(f"{p}: {exc}") from None


def point_seed(values: Mapping[str, Any]) -> int:
    """Reset seed of a point without a ``seed`` axis: a hash of its values, in [0, 2**31)."""
    text = dumps({k: values[k] for k in sorted(values)}, sort_keys=True)
    return int(hashlib.sha256(text.encode()).hexdigest()[:8], 16) & 0x7FFFFFFF


def _with_path(obj: Any, assignments: Mapping[tuple[str, ...], Any]) -> Any:
    """``dataclasses.replace`` along attribute paths, e.g. {("cost", "l_v"): 4.0}; validation is the dataclasses'."""
    top: dict[str, Any] = {}
    nested: dict[str, dict[tuple[str, ...], Any]] = {}
    for path, value in assignments.items():
        if len(path) == 1:
            top[path[0]] = value
        else:
            nested.setdefault(path[0], {})[path[1:]] = value
    for name, sub in nested.items():
        top[name] = _with_path(getattr(obj, name), sub)
    return replace(obj, **top)


def build_point(base: Any, values: Mapping[str, Any]) -> tuple[Any, GameConfig, MPCConfig, int | None]:
    """(scenario, game config, MPC config, seed or None) of one point; ValueError for an invalid combination."""
    names = [v.name for v in base.vehicles]
    per_vehicle: dict[str, dict[str, Any]] = {}
    scenario: dict[str, Any] = {}
    config: dict[str, dict[tuple[str, ...], Any]] = {"game": {}, "mpc": {}}
    seed = None
    for key, value in values.items():
        target, _ = _target(key, names)
        if target[0] == "vehicle":
            per_vehicle.setdefault(target[1], {})[target[2]] = value
        elif target[0] == "scenario":
            scenario[target[1]] = value
        elif target[0] in config:
            config[target[0]][target[1]] = value
        else:
            seed = int(value)
    vehicles = tuple(replace(v, **per_vehicle[v.name]) if v.name in per_vehicle else v for v in base.vehicles)
    built = replace(base, vehicles=vehicles, **scenario)
    game = _with_path(GameConfig(), config["game"])
    mpc = _with_path(MPCConfig(), config["mpc"])
    if built.dt != mpc.dt:  # the episode would refuse it: an input error of this point, not a failure
        raise ValueError(f"the scenario's dt {built.dt:g} s differs from the planner's mpc.dt {mpc.dt:g} s; sweep mpc.dt with dt (same values)")
    return built, game, mpc, seed


def config_overrides(values: Mapping[str, Any]) -> tuple[GameConfig, MPCConfig]:
    """(GameConfig, MPCConfig): the defaults with ``values`` ({"game.X" or "mpc.X": value}, the
    sweep's config keys) set, each key and value checked as a sweep axis is (the CLI's ``--set``)."""
    config: dict[str, dict[tuple[str, ...], Any]] = {"game": {}, "mpc": {}}
    for key, value in values.items():
        head, _, rest = key.partition(".") if isinstance(key, str) else (None, "", "")
        if head not in config or not rest:
            raise ValueError(f"unknown key {key!r}; allowed: game.<field> ({', '.join(k[5:] for k in CONFIG_FIELDS['game'])}) or mpc.<field> ({', '.join(k[4:] for k in CONFIG_FIELDS['mpc'])})")
        target, kind = _target(key, [])
        config[head][target[1]] = _checked_value(key, kind, value)
    return _with_path(GameConfig(), config["game"]), _with_path(MPCConfig(), config["mpc"])
