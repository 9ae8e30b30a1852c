"""Compatibility path: the env's frame drawing lives in :mod:`stackelberg_env.envs.render` (the env
renders itself, so its drawing sits in the env's layer, below ``viz``, which draws finished
episodes). ``from stackelberg_env.viz.render import render_frame, RenderOptions, ...`` keeps working."""

from stackelberg_env.envs.render import *  # noqa: F401,F403
from stackelberg_env.envs.render import IDENTITY_COLOURS, __all__  # noqa: F401
