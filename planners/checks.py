"""The planners' input checks, in one place: every ``ValueError`` names the field and what it allows.

* :func:`finite` : a real number (not a bool), finite unless ``allow_inf`` lets +inf through, with an
  optional lower bound (``>=``, or ``>`` with ``strict``); numpy scalars are accepted when
  ``numpy_ok`` says so. The message names ``owner.name``.
* :func:`nonneg_int` : an integer >= 0 (numpy integers accepted, bools refused).
* :func:`tolerance` : a tie tolerance, a finite number >= 0.
* :func:`flag` : a yes/no value, True or False (numpy bools too); 0, 1 or "no" are refused rather
  than read by their truth value.

The environment's checks (:mod:`stackelberg_env.envs.config`, :mod:`stackelberg_env.observations`)
use these too.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["finite", "nonneg_int", "tolerance", "flag"]


def finite(
    owner: str,
    name: str,
    value: object,
    low: float | None = None,
    strict: bool = False,
    *,
    allow_inf: bool = False,
    numpy_ok: bool = False,
) -> float:
    """``value`` as a float after the check (see the module docstring); ``owner`` may be empty."""
    if numpy_ok and isinstance(value, (np.floating, np.integer)):
        value = float(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
        raise ValueError(f"{_label(owner, name)} must be a finite number, got {value!r}")
    if math.isinf(value) and not (allow_inf and value > 0):
        raise ValueError(f"{_label(owner, name)} must be a finite number{' or +inf' if allow_inf else ''}, got {value!r}")
    if low is not None and (value <= low if strict else value < low):
        raise ValueError(f"{_label(owner, name)} must be {'>' if strict else '>='} {low}, got {value!r}")
    return float(value)


def _label(owner: str, name: str) -> str:
    return f"{owner}.{name}" if owner else name


def nonneg_int(name: str, value: object) -> int:
    """``value`` as an int, refusing bools, non-integers and negatives."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ValueError(f"{name} must be an integer >= 0, got {value!r}")
    return int(value)


def tolerance(value: object, name: str = "tolerance") -> float:
    """A tie tolerance: a finite number >= 0 (bools refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value < math.inf:
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return float(value)


def flag(owner: str, name: str, value: object) -> bool:
    """``value`` as a bool: True or False (numpy bools too), else ValueError naming ``owner.name``."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{_label(owner, name)} must be True or False, got {value!r}")
    return bool(value)
