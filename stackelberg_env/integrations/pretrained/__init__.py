"""Shipped follower policies: one small network per built-in style, cloned from the style model.

``stackelberg_env.integrations.pretrained.follower("aggressive")`` is a callable
``observation -> action`` for a follower of that style (the env's default 38-float observation,
Box(1,) a_x in m/s^2; a batch (n, 38) gives (n, 1)); on the command line
``--follower V2=pretrained:aggressive``. How they were made (behaviour cloning with DAgger from
the built-in style followers, command, seed, data, time, hardware): ``training.json`` here and
``examples/train_pretrained.py``; how good they are: ``examples/evaluate_pretrained.py``.

Network: observation / typical ranges (:func:`stackelberg_env.integrations.rllib.default_layout_scale`)
clipped to [-1, 1], hidden layers of tanh units, then one of two heads, told apart by the weights
file:

* ``grid`` (the shipped policies): one logit per acceleration of the follower grid Phi^2
  (:meth:`planners.params.GameConfig.follower_grid`, the grid the built-in best response eq. (22)
  picks from); the action is the grid value of the largest logit, or with the tensor ``expected``
  = 1 in the file the mean grid value under the softmax of the logits (between two neighbouring
  values where the network cannot tell them apart, instead of one of them). The file holds the
  grid as the tensor ``grid``.
* regression (the first shipped policies): one tanh output mapped linearly onto
  [follower_accel_min, follower_accel_max].

With the tensor ``shield`` = 1 in the file, the chosen acceleration is then capped by
:func:`observed_safety_cap`: the built-in follower's safety rule (:mod:`planners.safety`, not in
the paper) evaluated on what the observation shows. So the network learns the style's best
response and the rule is applied as the built-in applies it. Inference is numpy (no torch at run
time beyond loading).

Security: the weights are read with ``torch.load(..., weights_only=True)``, which unpickles only
tensors and plain containers, never arbitrary objects; a file that holds anything else is refused.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from planners.params import GameConfig
from planners.safety import SafetyRule, max_safe_accel

__all__ = ["STYLES", "HIDDEN", "OUT_DIR", "PretrainedFollower", "follower", "network_state", "observed_safety_cap", "VEHICLE_LENGTH", "VEHICLE_WIDTH"]

STYLES = ("aggressive", "normal", "cautious")
HIDDEN = (64, 64)  # the regression policies' hidden layers (the default of torch_network)
OUT_DIR = Path(__file__).resolve().parent
# footprint of every vehicle of the built-in scenes (scenarios.spec.VehicleSpec's defaults) [m]:
# the observation carries no sizes, so the cap assumes these
VEHICLE_LENGTH, VEHICLE_WIDTH = 4.8, 1.8
_OWN_AHEAD, _HOST = 6, 35  # Obs.NEIGHBOURS (slot 0: own lane ahead) and Obs.HOST_DX


def _bounds() -> tuple[float, float]:
    g = GameConfig()
    return float(g.follower_accel_min), float(g.follower_accel_max)


def _scale() -> np.ndarray:
    from stackelberg_env.integrations.rllib import default_layout_scale

    return default_layout_scale()


def network_state(state: "dict[str, Any]") -> dict:
    """The arrays of a torch state dict of :meth:`PretrainedFollower.torch_network`:
    ``{"layers": [(weight, bias)] float64 of each Linear layer, "grid": accelerations or None,
    "shield": bool, "expected": bool}``. A state of any other form: a ValueError naming what it holds."""
    extra = {"grid", "shield", "expected"}
    linear = sorted({k.split(".")[0] for k in state if k not in extra}, key=lambda k: int(k) if k.isdigit() else -1)
    expected = {f"{k}.{p}" for k in linear for p in ("weight", "bias")}
    if len(linear) < 2 or not all(k.isdigit() for k in linear) or set(state) - extra != expected:
        raise ValueError(f"a pretrained follower state must hold the weight and bias of each Linear layer (and optionally 'grid', 'shield', 'expected'), got {sorted(state)}")
    layers = [(np.asarray(state[f"{k}.weight"], dtype=np.float64), np.asarray(state[f"{k}.bias"], dtype=np.float64)) for k in linear]
    grid = None if "grid" not in state else np.asarray(state["grid"], dtype=np.float64).reshape(-1)
    out_size = layers[-1][0].shape[0]
    if (grid is None and out_size != 1) or (grid is not None and out_size != grid.size):
        raise ValueError(f"a pretrained follower's last layer has {out_size} outputs; it must have 1 (regression) or one per 'grid' value")
    flag = lambda key: key in state and bool(np.asarray(state[key]).reshape(-1)[0])  # noqa: E731
    return {"layers": layers, "grid": grid, "shield": flag("shield"), "expected": flag("expected")}


def observed_safety_cap(obs: np.ndarray, rule: SafetyRule | None = None) -> np.ndarray:
    """The largest acceleration [m/s^2] the safety rule allows, per row of ``obs`` (n, 38): the
    minimum of :func:`planners.safety.max_safe_accel` over the vehicles the observation shows in the
    follower's path, ``inf`` without any. In the path: the own-lane vehicle ahead (slot 0) and the
    host when it is ahead with a lateral offset below one vehicle width plus
    ``rule.lateral_margin`` (moving into the lane). Bumper gap dX - VEHICLE_LENGTH, front speed
    v + dv. Departures from the built-in's rule (:func:`stackelberg_env.agents.safety.safe_accel_limit`),
    which reads the world: footprints are taken straight (heading 0) and of the default size, and
    speeds are speeds, not their X components; dX is clipped at 200 m (far beyond any cap)."""
    rule = rule or GameConfig().safety
    x = np.atleast_2d(np.asarray(obs, dtype=np.float64))
    out = np.full(len(x), math.inf)
    if not rule.enabled:
        return out
    for n, row in enumerate(x.tolist()):
        v = row[0]
        fronts = []
        if row[_OWN_AHEAD] > 0.5:
            fronts.append((row[_OWN_AHEAD + 1], row[_OWN_AHEAD + 3]))
        if row[_HOST] > 0.0 and abs(row[_HOST + 1]) < VEHICLE_WIDTH + rule.lateral_margin:
            fronts.append((row[_HOST], row[_HOST + 2]))
        for dx, dv in fronts:
            out[n] = min(out[n], max_safe_accel(dx - VEHICLE_LENGTH, v, max(v + dv, 0.0), rule.dt, rule))
    return out


class PretrainedFollower:
    """A cloned follower policy: ``policy(obs) -> action`` (see the module docstring).

    style : the style it was cloned from (the vehicle it drives should have it: its weights are not
        an input); state : :func:`network_state` of its weights (layers, grid head or None, shield)
    """

    def __init__(self, style: str, state: dict) -> None:
        self.style = style
        self.layers = state["layers"]
        self.grid = state["grid"]
        self.shield = bool(state["shield"])
        self.expected = bool(state.get("expected", False))
        self.scale = _scale()
        self.low, self.high = _bounds()
        if self.layers[0][0].shape[1] != self.scale.shape[0]:
            raise ValueError(f"pretrained follower {style!r}: the network takes {self.layers[0][0].shape[1]} inputs, the observation has {self.scale.shape[0]}")

    @classmethod
    def from_state(cls, style: str, state: dict) -> "PretrainedFollower":
        return cls(style, state)

    @staticmethod
    def torch_network(hidden: "tuple[int, ...]" = HIDDEN, outputs: int = 1) -> Any:
        """The torch module trained by ``examples/train_pretrained.py``: Linear and tanh layers, the
        last Linear without activation (regression: tanh applied outside; grid: the logits)."""
        import torch

        sizes = [int(_scale().shape[0]), *[int(h) for h in hidden]]
        mods: list = []
        for a, b in zip(sizes[:-1], sizes[1:]):
            mods += [torch.nn.Linear(a, b), torch.nn.Tanh()]
        return torch.nn.Sequential(*mods, torch.nn.Linear(sizes[-1], int(outputs)))

    @staticmethod
    def features(obs: np.ndarray) -> np.ndarray:
        """The network's input: observation / typical ranges, clipped to [-1, 1], float32."""
        x = np.asarray(obs, dtype=np.float32)
        return np.clip(x / _scale(), -1.0, 1.0).astype(np.float32)

    @staticmethod
    def unit_action(a_x: np.ndarray) -> np.ndarray:
        """Accelerations [m/s^2] mapped onto [-1, 1] (the tanh output's range), float32."""
        lo, hi = _bounds()
        return (2.0 * (np.asarray(a_x, dtype=np.float64) - lo) / (hi - lo) - 1.0).astype(np.float32)

    def raw_action(self, x: np.ndarray) -> np.ndarray:
        """The network's acceleration [m/s^2] for a batch of observations (n, 38), before the cap."""
        h = np.clip(x / self.scale, -1.0, 1.0)
        for w, b in self.layers[:-1]:
            h = np.tanh(h @ w.T + b)
        w, b = self.layers[-1]
        out = h @ w.T + b
        if self.grid is not None and self.expected:
            z = np.exp(out - out.max(axis=1, keepdims=True))
            return (z @ self.grid) / z.sum(axis=1)
        if self.grid is not None:
            return self.grid[np.argmax(out, axis=1)]
        return self.low + 0.5 * (np.tanh(out[:, 0]) + 1.0) * (self.high - self.low)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        x = np.asarray(obs, dtype=np.float64)
        single = x.ndim == 1
        if x.shape[-1] != self.scale.shape[0]:
            raise ValueError(f"pretrained follower {self.style!r} takes the default {self.scale.shape[0]}-float observation, got shape {x.shape}")
        x = x.reshape(1, -1) if single else x
        a = self.raw_action(x)
        if self.shield:
            a = np.maximum(np.minimum(a, observed_safety_cap(x)), self.low)
        a = np.clip(a.astype(np.float32), np.float32(self.low), np.float32(self.high)).reshape(-1, 1)
        return a[0] if single else a

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self(obs)


def follower(style: str = "normal", path: "str | Path | None" = None) -> PretrainedFollower:
    """The shipped policy cloned from ``style`` ("aggressive", "normal", "cautious"), or the weights
    file ``path`` (a state dict saved by ``examples/train_pretrained.py``), read with
    ``torch.load(weights_only=True)``. Unknown style or unreadable file: a ValueError naming it."""
    if style not in STYLES:
        raise ValueError(f"pretrained follower style must be one of {list(STYLES)}, got {style!r}")
    file = Path(path) if path is not None else OUT_DIR / f"{style}.pt"
    if not file.is_file():
        raise ValueError(f"pretrained follower {style!r}: no weights file {file}")
    try:
        import torch
    except ImportError:  # pragma: no cover - torch is installed first (see the README)
        raise ValueError("pretrained followers need torch to read their weights: pip install torch==2.13.0") from None
    try:
        state = torch.load(file, map_location="cpu", weights_only=True)
    except Exception as exc:  # a damaged or foreign file fails in many ways inside torch
        raise ValueError(f"{file}: not a weights file of a pretrained follower ({type(exc).__name__})") from None
    if not isinstance(state, dict) or not all(hasattr(v, "numpy") for v in state.values()):
        raise ValueError(f"{file}: must hold a state dict of tensors, got {type(state).__name__}")
    return PretrainedFollower(style, network_state({k: v.numpy() for k, v in state.items()}))
