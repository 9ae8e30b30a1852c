"""Shared test settings.

Hypothesis profiles: ``ci`` (default, a short run) and ``long`` (a deeper search, run it with
``HYPOTHESIS_PROFILE=long python -m pytest tests/envs/test_properties.py``).
"""

import os

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile("ci", max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("long", max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(autouse=True)
def _model_registries_restored():
    """A test that registers a model (a user factory from the CLI or compare) leaves the host and
    follower model registries as it found them, so that no other test sees its names."""
    from stackelberg_env.agents.followers import FOLLOWER_MODELS
    from stackelberg_env.agents.host import HOST_MODELS

    hosts, followers = dict(HOST_MODELS), dict(FOLLOWER_MODELS)
    yield
    for registry, saved in ((HOST_MODELS, hosts), (FOLLOWER_MODELS, followers)):
        registry.clear()
        registry.update(saved)
