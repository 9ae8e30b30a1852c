"""``platoon_merge``: two hosts that want the same gap (issue 25 part 2; not in the paper).

Two lanes. The hosts HV (X = 0) and HV2 (X = -14 m) drive at 16 m/s in lane 2 (the right lane)
behind V1, a slow car (10 m/s, constant speed) 30 m ahead of HV. In lane 1 one gap opens between
V2 (X = -40 m, 15 m/s, normal style) and V3 (X = 30 m, 16 m/s, constant speed). Both hosts
want to overtake V1 through that gap. The hosts commit front to back
(:func:`~stackelberg_env.sim.hosts.turn_order`), so HV commits first and claims the gap; HV2 sees
HV's committed change as given and waits until HV is in lane 1 before it follows. Alone (without
HV) HV2 takes the gap at once (``tests/envs/test_hosts.py`` checks both, and
``examples/platoon_figure.py`` draws the run).
"""

from __future__ import annotations

from stackelberg_env.scenarios.spec import Scenario, VehicleSpec

__all__ = ["platoon_merge"]


def platoon_merge(v2: str = "normal") -> Scenario:
    """The two-host scene of the module docstring (``v2``: V2's style)."""
    return Scenario(
        "platoon_merge",
        n_lanes=2,
        vehicles=(
            VehicleSpec("HV", 2, 0.0, 16.0, host=True),
            VehicleSpec("HV2", 2, -14.0, 16.0, host=True),
            VehicleSpec("V1", 2, 30.0, 10.0, reactive=False),
            VehicleSpec("V2", 1, -40.0, 15.0, style=v2),
            VehicleSpec("V3", 1, 30.0, 16.0, reactive=False),
        ),
        duration_s=15.0,
    )
