"""Driving styles of obstacle vehicles, Section V (Table II, Fig. 6).

A :class:`DrivingStyle` bundles what the paper lets a style change:

* the decision-making weights of eq. (20), Table II
  (safety ``varpi_ds``, comfort ``varpi_rc``, efficiency ``varpi_pe``), and
* the shape of the vehicle's potential field, eq. (26)-(29), Fig. 6
  (aggressive reaches farthest along the direction of motion, cautious least).

Presets: ``aggressive``, ``normal``, ``cautious``. Users register their own with
:func:`register_style` or build one directly and pass the object wherever a
style name is accepted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Mapping

__all__ = [
    "Weights",
    "FieldShape",
    "DrivingStyle",
    "PRESETS",
    "get_style",
    "register_style",
    "resolve_style",
    "style_names",
]


def _check_finite(owner: str, name: str, value: float) -> None:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise ValueError(f"{owner}.{name} must be a finite number, got {value!r}")


@dataclass(frozen=True)
class Weights:
    """Weights of safety, comfort and efficiency in eq. (11) / eq. (20).

    Each weight lies in [0, 1] and the three sum to 1 (Table II writes them as
    percentages).
    """

    safety: float
    comfort: float
    efficiency: float

    def __post_init__(self) -> None:
        for name in ("safety", "comfort", "efficiency"):
            value = getattr(self, name)
            _check_finite("Weights", name, value)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"Weights.{name} must lie in [0, 1], got {value!r}")
        total = self.safety + self.comfort + self.efficiency
        if abs(total - 1.0) > 1e-9:
            raise ValueError(
                "Weights.safety + Weights.comfort + Weights.efficiency must sum to 1, "
                f"got {total!r} for {self}"
            )


@dataclass(frozen=True)
class FieldShape:
    """Shape of an obstacle vehicle's potential field, eq. (26)-(29).

    amplitude : a^ov, the field's value at the vehicle's centre [-] (> 0)
    rho_x : convergence coefficient along X [m] (> 0)
    rho_y : convergence coefficient along Y [m] (> 0)
    shape_b : exponent b of eq. (27) [-] (> 0)
    speed_gain : c of eq. (27), stretch per unit speed [s/m] (>= 0)
    """

    amplitude: float
    rho_x: float
    rho_y: float
    shape_b: float = 1.0
    speed_gain: float = 0.03

    def __post_init__(self) -> None:
        for name in ("amplitude", "rho_x", "rho_y", "shape_b"):
            value = getattr(self, name)
            _check_finite("FieldShape", name, value)
            if value <= 0:
                raise ValueError(f"FieldShape.{name} must be > 0, got {value!r}")
        _check_finite("FieldShape", "speed_gain", self.speed_gain)
        if self.speed_gain < 0:
            raise ValueError(f"FieldShape.speed_gain must be >= 0, got {self.speed_gain!r}")


@dataclass(frozen=True)
class DrivingStyle:
    """A driver: name, Table II weights and Fig. 6 field shape."""

    name: str
    weights: Weights
    field: FieldShape = field(default_factory=lambda: FieldShape(1.0, 7.0, 1.2))

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"DrivingStyle.name must be a non-empty string, got {self.name!r}")
        if not isinstance(self.weights, Weights):
            raise ValueError(f"DrivingStyle.weights must be a Weights, got {type(self.weights).__name__}")
        if not isinstance(self.field, FieldShape):
            raise ValueError(f"DrivingStyle.field must be a FieldShape, got {type(self.field).__name__}")

    def with_weights(self, safety: float, comfort: float, efficiency: float) -> "DrivingStyle":
        """Copy with other Table II weights."""
        return replace(self, weights=Weights(safety, comfort, efficiency))


# Table II. The field shapes follow Fig. 6: same amplitude and lateral reach,
# longer reach along X (and a stronger speed stretch) the more aggressive.
PRESETS: Mapping[str, DrivingStyle] = MappingProxyType(
    {
        "aggressive": DrivingStyle(
            "aggressive", Weights(0.10, 0.10, 0.80), FieldShape(1.0, rho_x=9.0, rho_y=1.2, speed_gain=0.04)
        ),
        "normal": DrivingStyle(
            "normal", Weights(0.50, 0.30, 0.20), FieldShape(1.0, rho_x=7.0, rho_y=1.2, speed_gain=0.03)
        ),
        "cautious": DrivingStyle(
            "cautious", Weights(0.70, 0.20, 0.10), FieldShape(1.0, rho_x=5.5, rho_y=1.2, speed_gain=0.02)
        ),
    }
)


class _Registry:
    """User styles, kept per process on an instance rather than a module-level dict."""

    def __init__(self) -> None:
        self._styles: dict[str, DrivingStyle] = dict(PRESETS)

    def get(self, name: str) -> DrivingStyle:
        if not isinstance(name, str):
            raise ValueError(f"style name must be a string, got {name!r}")
        key = name.strip().lower()
        if key not in self._styles:
            raise ValueError(f"style must be one of {sorted(self._styles)}, got {name!r}")
        return self._styles[key]

    def register(self, style: DrivingStyle, overwrite: bool = False) -> None:
        if not isinstance(style, DrivingStyle):
            raise ValueError(f"style must be a DrivingStyle, got {type(style).__name__}")
        key = style.name.strip().lower()
        if key in PRESETS:
            raise ValueError(f"style name {style.name!r} is a preset of Table II and cannot be replaced")
        if key in self._styles and not overwrite:
            raise ValueError(f"style {style.name!r} is already registered (pass overwrite=True)")
        self._styles[key] = style

    def names(self) -> list[str]:
        return sorted(self._styles)


_REGISTRY = _Registry()


def get_style(name: str) -> DrivingStyle:
    """Look a style up by name (case-insensitive): a Table II preset or a registered one."""
    return _REGISTRY.get(name)


def register_style(style: DrivingStyle, overwrite: bool = False) -> None:
    """Make ``style`` available to :func:`get_style` (and so to scenarios and the CLI)."""
    _REGISTRY.register(style, overwrite=overwrite)


def style_names() -> list[str]:
    """Names :func:`get_style` accepts."""
    return _REGISTRY.names()


def resolve_style(style: str | DrivingStyle) -> DrivingStyle:
    """A :class:`DrivingStyle` from either a name or the object itself."""
    if isinstance(style, DrivingStyle):
        return style
    return get_style(style)
