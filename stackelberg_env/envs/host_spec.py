"""Which host model plays the leader: :class:`HostSpec`.

The environment (:class:`~stackelberg_env.envs.aec.raw_env`) has the host as an agent like any
other and does not choose how it is played. The layers that play it do: the
:class:`~stackelberg_env.envs.host_wrapper.StackelbergWrapper` (and through it ``parallel_env`` and
``FollowerEnv``) and :func:`~stackelberg_env.rollout.episode.run_episode` /
``play_episode``. They take the same four keywords, ``host_model``, ``host_options``,
``infer_styles`` and ``inference``, gathered here.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Mapping

from planners.mpc import MPCConfig
from planners.params import GameConfig

from stackelberg_env.agents.host import make_host
from stackelberg_env.envs.config import check_flag

__all__ = ["HostSpec", "HOST_KEYWORDS"]

# keyword -> HostSpec field
HOST_KEYWORDS = {"host_model": "model", "host_options": "options", "infer_styles": "infer_styles", "inference": "inference"}


@dataclass(frozen=True)
class HostSpec:
    """The host model and its options (the keywords ``host_model``, ``host_options``,
    ``infer_styles``, ``inference`` of the entry points that play the host).

    model : a registered host model name (:mod:`stackelberg_env.agents.host`: "stackelberg"
        (default), "nash", "level-k", "mobil", ...) or a ready host policy object
    options : keyword options of the model, e.g. ``{"k": 3}`` for level-k
    infer_styles : the host is told nothing about the followers' styles and infers them online
    inference : the :class:`planners.inference.InferenceConfig` of an inferring host (None: defaults)
    """

    model: Any = "stackelberg"
    options: Mapping[str, Any] = field(default_factory=dict)
    infer_styles: bool = False
    inference: Any = None

    def __post_init__(self) -> None:
        options = {} if self.options is None else self.options
        if not isinstance(options, Mapping):
            raise ValueError(f"host_options must be a mapping of the host model's options or None, got {type(options).__name__}")
        object.__setattr__(self, "options", dict(options))
        object.__setattr__(self, "infer_styles", check_flag("infer_styles", self.infer_styles))

    @classmethod
    def from_keywords(cls, base: "HostSpec | None" = None, **keywords: Any) -> "HostSpec":
        """``base`` (default: the defaults) with the given keywords (``host_model=`` ...) replaced."""
        unknown = sorted(set(keywords) - set(HOST_KEYWORDS))
        if unknown:
            raise TypeError(f"unknown host keyword(s) {unknown}; the host keywords are {list(HOST_KEYWORDS)}")
        return dataclasses.replace(base or cls(), **{HOST_KEYWORDS[k]: v for k, v in keywords.items()})

    @classmethod
    def split(cls, kwargs: Mapping[str, Any]) -> "tuple[HostSpec, dict[str, Any]]":
        """(the HostSpec of the host keywords in ``kwargs``, the other keywords)."""
        host = {k: v for k, v in kwargs.items() if k in HOST_KEYWORDS}
        return cls.from_keywords(**host), {k: v for k, v in kwargs.items() if k not in HOST_KEYWORDS}

    def make(self, game: GameConfig, mpc: MPCConfig, response_model: Any = None) -> Any:
        """The host policy (``reset`` / ``act`` / ``after_cycle``), see :func:`stackelberg_env.agents.host.make_host`."""
        return make_host(self.model, game, mpc, response_model=response_model, infer_styles=self.infer_styles, inference=self.inference, **self.options)
