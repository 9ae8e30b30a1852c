"""Scripted follower policies for stress tests and examples (``--follower V2=stackelberg_env.agents.followers.scripted:always_brake``).

Each takes an observation or a batch of them (n, d), with d the env's observation size, and returns accelerations of shape
(1,) or (n, 1) in m/s^2, i.e. actions of the continuous follower space.
"""

from __future__ import annotations

import numpy as np

__all__ = ["always_brake", "always_accelerate", "keep_speed", "constant"]


def constant(accel: float):
    """A policy that always applies ``accel``."""

    def policy(obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs)
        n = obs.shape[0] if obs.ndim == 2 else None
        out = np.full((n, 1) if n is not None else (1,), accel, dtype=np.float32)
        return out

    policy.__name__ = f"constant({accel:g})"
    return policy


always_brake = constant(-2.0)
always_accelerate = constant(3.0)
keep_speed = constant(0.0)
