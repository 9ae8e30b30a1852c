"""Follower (obstacle vehicle) models and their registry.

=========  ===========================================================================
name       model
=========  ===========================================================================
style      the paper's best response to the host's announced decision, eq. (12)-(20), (22)
idm        IDM car following in its own lane; ignores announcements, sees the host only as a
           leader once the host is in its lane (:mod:`.idm`, :func:`planners.idm.follow_leader`)
level-k    the host's side followers best-respond to a level-(k-1) host, k = 2
           (:mod:`.level_k`, :func:`planners.game.level_k_response`); the others: style
mobil      IDM car following plus the MOBIL lane-change rule, highway-env's traffic (:mod:`.mobil`,
           :class:`planners.idm.MobilFollowerParams`); changes lanes with ``follower_lane_changes=True``
=========  ===========================================================================

Lane changes (``follower_lane_changes=True``): a model with ``lane_command(world, index,
command) -> -1 | 0 | +1`` chooses lanes (:mod:`.lanes`: "style", "level-k" and "mobil"); "idm"
keeps its lane.

``scripted`` holds fixed-acceleration stress policies (observation -> action, for plugging in).
Adding a model: one module here (its formulas as pure functions in ``planners/``) and one
:func:`register_follower_model` call.
"""

from __future__ import annotations

from typing import Callable, Mapping, Sequence

from planners.params import GameConfig

from stackelberg_env.agents.followers.idm import IDMFollowerPolicy
from stackelberg_env.agents.followers.level_k import LevelKFollowerPolicy
from stackelberg_env.agents.followers.mobil import MobilFollowerPolicy
from stackelberg_env.agents.followers.style import StyleFollowerPolicy
from stackelberg_env.agents.protocols import FollowerPolicy

__all__ = ["FOLLOWER_MODELS", "register_follower_model", "make_follower", "follower_model_names", "resolve_follower_models", "StyleFollowerPolicy", "MobilFollowerPolicy", "lane_command_of"]

FOLLOWER_MODELS: dict[str, Callable[[GameConfig], FollowerPolicy]] = {}


def register_follower_model(name: str, factory: Callable[[GameConfig], FollowerPolicy]) -> None:
    """Register ``factory(game) -> FollowerPolicy`` under ``name``."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"follower model name must be a non-empty string, got {name!r}")
    FOLLOWER_MODELS[name] = factory


def follower_model_names() -> list[str]:
    return sorted(FOLLOWER_MODELS)


def make_follower(name: str, game: GameConfig) -> FollowerPolicy:
    if name not in FOLLOWER_MODELS:
        raise ValueError(f"follower_model must be one of {follower_model_names()}, got {name!r}")
    return FOLLOWER_MODELS[name](game)


def resolve_follower_models(spec: "str | Mapping[str, str] | None", vehicle_names: Sequence[str]) -> dict[str, str]:
    """{vehicle name: model name} for every follower from one name for all, or a mapping by vehicle
    name (the others get "style"), like ``styles``."""
    followers = list(vehicle_names[1:])
    if spec is None:
        return {name: "style" for name in followers}
    if isinstance(spec, str):
        make_follower_check(spec)
        return {name: spec for name in followers}
    out = {name: "style" for name in followers}
    for key, model in dict(spec).items():
        if key not in followers:
            raise ValueError(f"follower_model: no follower {key!r}; followers are {followers}")
        make_follower_check(model)
        out[key] = model
    return out


def lane_command_of(model: FollowerPolicy, world, index: int, command) -> int:
    """The lane command (-1 / 0 / +1) of a built-in model, 0 for a model without ``lane_command``."""
    choose = getattr(model, "lane_command", None)
    return 0 if choose is None else int(choose(world, index, command))


def make_follower_check(name: object) -> None:
    if not isinstance(name, str) or name not in FOLLOWER_MODELS:
        raise ValueError(f"follower_model must be one of {follower_model_names()}, got {name!r}")


register_follower_model("style", StyleFollowerPolicy)
register_follower_model("idm", IDMFollowerPolicy)
register_follower_model("level-k", LevelKFollowerPolicy)
register_follower_model("mobil", MobilFollowerPolicy)
