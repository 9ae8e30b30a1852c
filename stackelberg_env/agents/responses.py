"""How the host (leader) anticipates its followers: response models of the decision game.

The host's game (eq. 21-25) needs each follower's reaction to every candidate host
acceleration. :class:`StyleResponseModel` attributes the follower its own style and lets the game
compute the eq. (22) best response; :class:`PolicyResponseModel` asks a plugged-in policy on the
counterfactual observation each candidate decision would produce.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from planners.params import GameConfig
from styles import Weights

from stackelberg_env.observations import make_observer
from stackelberg_env.sim.world import World

__all__ = ["ResponseModel", "StyleResponseModel", "PolicyResponseModel"]


class ResponseModel(Protocol):
    """How the host (leader) anticipates a follower in its game.

    ``weights_of`` gives the Table II weights it attributes to the follower (used by the
    style best response of eq. 22); ``predict_responses`` may instead return the follower's
    acceleration for every candidate host acceleration (None: use the style best response).
    """

    def weights_of(self, world: World, index: int) -> Weights: ...

    def predict_responses(
        self, world: World, index: int, side: int, host_accels: np.ndarray, a_y: float, game: GameConfig
    ) -> np.ndarray | None: ...


class StyleResponseModel:
    """Default response model: each follower best-responds with its own style's weights."""

    def weights_of(self, world: World, index: int) -> Weights:
        return world.styles[index].weights

    def predict_responses(self, world: World, index: int, side: int, host_accels: np.ndarray, a_y: float, game: GameConfig) -> None:
        return None


class PolicyResponseModel:
    """Anticipate plugged-in followers by asking their own policies (issue: learned followers).

    For every candidate host acceleration of a lane-change option, the model builds the
    observation the follower *would* see if the host committed that decision (the
    counterfactual observation, including the announced lane change) and queries the
    follower's policy. Policies that accept a batch (an (n, obs_dim) array giving n actions)
    are called once per option; others once per candidate (detected on first use).

    policies : vehicle name ("V2") -> callable ``observation -> action`` or object with ``act``
    discrete : the policies output indices into Phi^2 instead of accelerations
    lane_choices : lane commands per grid point of a discrete layout (3 for ``"discrete_lane"``:
        index k * 3 + c is grid point k); a continuous layout's a_x is its first entry
    fallback : response model for the other followers (default: their styles)
    observer : builds the counterfactual observations; give the environment's (``env.observer``)
        so a policy trained on, say, occupancy grids is queried with grids. Default: the
        default "kinematics" layout (:mod:`stackelberg_env.observations`)
    """

    def __init__(
        self, policies: "dict[str, object]", discrete: bool = False, fallback: "ResponseModel | None" = None, observer: object = None,
        lane_choices: int = 1,
    ) -> None:
        self.policies = {name: (p.act if hasattr(p, "act") and callable(p.act) else p) for name, p in policies.items()}
        for name, p in self.policies.items():
            if not callable(p):
                raise ValueError(f"policy for {name!r} must be callable or have an act(observation) method")
        self.discrete, self.lane_choices = discrete, int(lane_choices)
        self.fallback = fallback or StyleResponseModel()
        self.observer = make_observer("kinematics" if observer is None else observer)
        self._batched: dict[str, bool] = {}
        self.calls = 0

    def weights_of(self, world: World, index: int) -> Weights:
        return self.fallback.weights_of(world, index)

    def _decode(self, actions, n: int, game: GameConfig, name: str = "") -> np.ndarray:
        a = np.asarray(actions)
        if a.dtype.kind not in "iuf" or not np.all(np.isfinite(a)):
            raise ValueError(f"the policy of {name} returned {a.tolist()!r} on counterfactual observations; it must return finite actions")
        if self.discrete:
            grid = game.follower_grid()
            return grid[np.clip(a.reshape(n).astype(int) // self.lane_choices, 0, grid.size - 1)]
        return np.clip(a.astype(float).reshape(n, -1)[:, 0], game.follower_accel_min, game.follower_accel_max)

    def predict_responses(self, world: World, index: int, side: int, host_accels: np.ndarray, a_y: float, game: GameConfig) -> np.ndarray | None:
        name = world.names[index]
        policy = self.policies.get(name)
        if policy is None:
            return self.fallback.predict_responses(world, index, side, host_accels, a_y, game)
        obs = np.stack([self.observer.build(world, index, (side,), float(a), a_y, game) for a in host_accels])
        n = len(host_accels)
        if self._batched.get(name, True):
            try:
                out = np.asarray(policy(obs))
                self.calls += 1
                if out.shape[0] == n and out.size in (n, n * (out.size // n)):
                    self._batched[name] = True
                    return self._decode(out, n, game, name)
            except Exception:  # a policy that only takes single observations
                pass
            self._batched[name] = False
        self.calls += n
        return self._decode(np.array([np.asarray(policy(o)).reshape(-1)[0] for o in obs]), n, game, name)

