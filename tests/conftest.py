"""Shared test settings.

Hypothesis profiles: ``ci`` (default, a short run) and ``long`` (a deeper search, run it with
``HYPOTHESIS_PROFILE=long python -m pytest tests/envs/test_properties.py``).
"""

import os

from hypothesis import HealthCheck, settings

settings.register_profile("ci", max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("long", max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
