"""Host (leader) decision models and their registry.

Every model returns the same HostStep (command, decision with alpha / a_x / intention, MPC plan)
to the environment, so models are interchangeable: ``make_host("nash", game, mpc)``.

=============  ================================================================================
name           model
=============  ================================================================================
stackelberg    the paper's Stackelberg leader, eq. (21)-(25), with the MPC in the Fig. 7 loop
nash           simultaneous-move pure Nash equilibrium on the same cost tables
               (:func:`planners.game.decide_nash`), same MPC and Fig. 7 loop
level-k        level-k reasoning on the same costs, ``k`` (default 2) from ``options``
               (:func:`planners.game.decide_level_k`), same MPC and Fig. 7 loop
mobil          no game: IDM longitudinal control and the MOBIL lane-change rule
               (:func:`planners.idm.decide_mobil`, :mod:`.mobil`), same MPC and Fig. 7 loop;
               options ``idm``, ``mobil``, ``settle_tol``
=============  ================================================================================

Adding a model: write its decision function in ``planners/game/`` (the signature of
:class:`planners.game.HostDecisionModel`, returning a :class:`planners.game.HostDecision`) and
register a factory here that builds ``DecisionPlanner(game=..., mpc=..., decision_model=...)``
with one :func:`register_host_model` call (a model that needs its own state between steps, as
MOBIL does, subclasses :class:`DecisionPlanner` and overrides ``_decide``).
"""

from __future__ import annotations

from functools import partial
from typing import Any, Callable

from planners.mpc import MPCConfig
from planners.params import GameConfig

from stackelberg_env.agents.host.stackelberg import DecisionPlanner, HostStep, PlannerStats, StackelbergPlanner
from stackelberg_env.agents.protocols import HostPolicy

__all__ = [
    "HOST_MODELS", "INFERRING", "register_host_model", "make_host", "host_model_names",
    "HostStep", "PlannerStats", "DecisionPlanner", "StackelbergPlanner",
]

HostFactory = Callable[..., HostPolicy]
HOST_MODELS: dict[str, HostFactory] = {}
# host models that can infer the followers' styles online: name -> factory(game, mpc, response_model, inference, **options)
INFERRING: dict[str, HostFactory] = {}


def register_host_model(name: str, factory: HostFactory) -> None:
    """Register ``factory(game, mpc, response_model=None, **options) -> HostPolicy`` under ``name``."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"host model name must be a non-empty string, got {name!r}")
    HOST_MODELS[name] = factory


def host_model_names() -> list[str]:
    return sorted(HOST_MODELS)


def make_host(
    name: "str | HostPolicy", game: GameConfig, mpc: MPCConfig, response_model: Any = None, infer_styles: bool = False, inference: Any = None, **options: Any
) -> HostPolicy:
    """The host model ``name`` (a registered name, or a ready HostPolicy object, returned as is).

    With ``infer_styles`` the model is built by the factory registered under ``INFERRING`` for that
    name (a host told nothing about the followers' styles, see :data:`INFERRING`), with ``inference``.
    """
    if not isinstance(name, str):
        if isinstance(name, HostPolicy):
            return name
        raise ValueError(f"host_model must be one of {host_model_names()} or an object with reset/act/after_cycle, got {name!r}")
    if name not in HOST_MODELS:
        raise ValueError(f"host_model must be one of {host_model_names()}, got {name!r}")
    if infer_styles:
        if name not in INFERRING:
            raise ValueError(f"infer_styles=True is available for host models {sorted(INFERRING)}, not {name!r}")
        return INFERRING[name](game, mpc, response_model=response_model, inference=inference, **options)
    return HOST_MODELS[name](game, mpc, response_model=response_model, **options)


def _stackelberg(game: GameConfig, mpc: MPCConfig, response_model: Any = None) -> DecisionPlanner:
    return DecisionPlanner(game=game, mpc=mpc, response_model=response_model)


def _nash(game: GameConfig, mpc: MPCConfig, response_model: Any = None) -> DecisionPlanner:
    from planners.game import decide_nash

    return DecisionPlanner(game=game, mpc=mpc, response_model=response_model, decision_model=decide_nash)


def _level_k(game: GameConfig, mpc: MPCConfig, response_model: Any = None, k: int = 2) -> DecisionPlanner:
    from planners.game import decide_level_k

    if isinstance(k, bool) or not isinstance(k, int) or k < 1:
        raise ValueError(f"level-k host: k must be an integer >= 1, got {k!r}")
    return DecisionPlanner(game=game, mpc=mpc, response_model=response_model, decision_model=partial(decide_level_k, k=k))


register_host_model("stackelberg", _stackelberg)
register_host_model("nash", _nash)
register_host_model("level-k", _level_k)


def _mobil(game: GameConfig, mpc: MPCConfig, response_model: Any = None, **options: Any) -> HostPolicy:
    from stackelberg_env.agents.host.mobil import MobilHost

    unknown = sorted(set(options) - {"idm", "mobil", "settle_tol"})
    if unknown:
        raise ValueError(f"mobil host: unknown options {unknown}; allowed: idm, mobil, settle_tol")
    return MobilHost(game=game, mpc=mpc, response_model=response_model, **options)


register_host_model("mobil", _mobil)


def _stackelberg_inferring(game: GameConfig, mpc: MPCConfig, response_model: Any = None, inference: Any = None) -> HostPolicy:
    from stackelberg_env.agents.host.belief import BeliefStackelbergPlanner

    return BeliefStackelbergPlanner(game=game, mpc=mpc, response_model=response_model, inference=inference)


INFERRING["stackelberg"] = _stackelberg_inferring
