"""Compatibility path: the env's frame drawing lives in :mod:`stackelberg_env.envs.render` (the env
renders itself, so its drawing sits in the env's layer, below ``viz``, which draws finished
episodes). ``stackelberg_env.viz.render`` *is* that module (the same module object, so every name,
and a monkeypatch, reaches the one module)."""

import sys

from stackelberg_env.envs import render as _render

sys.modules[__name__] = _render
