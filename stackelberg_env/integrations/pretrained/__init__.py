"""Shipped follower policies: one small network per built-in style, cloned from the style model.

``stackelberg_env.integrations.pretrained.follower("aggressive")`` is a callable
``observation -> action`` for a follower of that style (the env's default 38-float observation,
Box(1,) a_x in m/s^2; a batch (n, 38) gives (n, 1)); on the command line
``--follower V2=pretrained:aggressive``. How they were made (behaviour cloning with DAgger from
the built-in style followers, command, seed, data, time, hardware): ``training.json`` here and
``examples/train_pretrained.py``; how good they are: ``examples/evaluate_pretrained.py``.

Network: observation / typical ranges (:func:`stackelberg_env.integrations.rllib.default_layout_scale`)
clipped to [-1, 1], two hidden layers of 64 tanh units, a tanh output mapped linearly onto
[follower_accel_min, follower_accel_max] of the default :class:`planners.params.GameConfig`.
Inference is numpy (no torch at run time beyond loading).

Security: the weights are read with ``torch.load(..., weights_only=True)``, which unpickles only
tensors and plain containers, never arbitrary objects; a file that holds anything else is refused.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from planners.params import GameConfig

__all__ = ["STYLES", "HIDDEN", "OUT_DIR", "PretrainedFollower", "follower", "network_state"]

STYLES = ("aggressive", "normal", "cautious")
HIDDEN = (64, 64)
OUT_DIR = Path(__file__).resolve().parent
_LAYERS = ("0", "2", "4")  # the Linear layers of torch_network's Sequential


def _bounds() -> tuple[float, float]:
    g = GameConfig()
    return float(g.follower_accel_min), float(g.follower_accel_max)


def _scale() -> np.ndarray:
    from stackelberg_env.integrations.rllib import default_layout_scale

    return default_layout_scale()


def network_state(state: "dict[str, Any]") -> list[tuple[np.ndarray, np.ndarray]]:
    """[(weight, bias)] float64 arrays of each Linear layer of a torch state dict of :meth:`PretrainedFollower.torch_network`."""
    expected = {f"{k}.{p}" for k in _LAYERS for p in ("weight", "bias")}
    if set(state) != expected:
        raise ValueError(f"a pretrained follower state must hold exactly {sorted(expected)}, got {sorted(state)}")
    return [(np.asarray(state[f"{k}.weight"], dtype=np.float64), np.asarray(state[f"{k}.bias"], dtype=np.float64)) for k in _LAYERS]


class PretrainedFollower:
    """A cloned follower policy: ``policy(obs) -> action`` (see the module docstring).

    style : the style it was cloned from (the vehicle it drives should have it: its weights are not
        an input); layers : [(weight, bias)] of the three Linear layers
    """

    def __init__(self, style: str, layers: list[tuple[np.ndarray, np.ndarray]]) -> None:
        self.style = style
        self.layers = layers
        self.scale = _scale()
        self.low, self.high = _bounds()
        if layers[0][0].shape[1] != self.scale.shape[0]:
            raise ValueError(f"pretrained follower {style!r}: the network takes {layers[0][0].shape[1]} inputs, the observation has {self.scale.shape[0]}")

    @classmethod
    def from_state(cls, style: str, layers: list[tuple[np.ndarray, np.ndarray]]) -> "PretrainedFollower":
        return cls(style, layers)

    @staticmethod
    def torch_network() -> Any:
        """The torch module trained by ``examples/train_pretrained.py`` (before the output tanh)."""
        import torch

        d = _scale().shape[0]
        return torch.nn.Sequential(torch.nn.Linear(d, HIDDEN[0]), torch.nn.Tanh(), torch.nn.Linear(HIDDEN[0], HIDDEN[1]), torch.nn.Tanh(), torch.nn.Linear(HIDDEN[1], 1))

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

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        x = np.asarray(obs, dtype=np.float64)
        single = x.ndim == 1
        if x.shape[-1] != self.scale.shape[0]:
            raise ValueError(f"pretrained follower {self.style!r} takes the default {self.scale.shape[0]}-float observation, got shape {x.shape}")
        h = np.clip((x.reshape(1, -1) if single else x) / self.scale, -1.0, 1.0)
        (w1, b1), (w2, b2), (w3, b3) = self.layers
        u = np.tanh(np.tanh(np.tanh(h @ w1.T + b1) @ w2.T + b2) @ w3.T + b3)
        a = np.clip((self.low + 0.5 * (u + 1.0) * (self.high - self.low)).astype(np.float32), np.float32(self.low), np.float32(self.high))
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
    if not isinstance(state, dict):
        raise ValueError(f"{file}: must hold a state dict, got {type(state).__name__}")
    return PretrainedFollower(style, network_state({k: v.numpy() for k, v in state.items()}))
