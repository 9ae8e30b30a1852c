"""examples/calibration_map.py --joint: the corners and the seeded draws of the joint +-20% box."""

from __future__ import annotations

from planners.mpc import MPCConfig
from planners.params import GameConfig
from tests.example_modules import load_example


def _example():
    return load_example("calibration_map.py")


def _value(game_kw: dict, mpc_kw: dict, name: str) -> float:
    return mpc_kw[name] if name == "q_field" else game_kw[name]


def test_joint_box_corners_and_draws():
    m = _example()
    g, mpc = GameConfig(), MPCConfig()
    default = {k: (mpc.q_field if k == "q_field" else getattr(g, k)) for k in m.BOX_PARAMS}
    settings = m.joint_settings(5, seed=3)
    assert len(settings) == 16 + 5
    corners = {tuple(round(_value(gk, mk, k) / default[k], 6) for k in m.CORNER_PARAMS) for _, gk, mk in settings[:16]}
    assert len(corners) == 16 and {f for c in corners for f in c} == {0.8, 1.2}
    for label, gk, mk in settings[16:]:
        assert set(gk) | set(mk) == set(m.BOX_PARAMS)
        for k in m.BOX_PARAMS:
            assert 0.8 * default[k] - 1e-6 <= _value(gk, mk, k) <= 1.2 * default[k] + 1e-6, (label, k)
    assert m.joint_settings(5, seed=3) == settings and m.joint_settings(5, seed=4)[16:] != settings[16:]
    # every setting builds a valid configuration
    for _, gk, mk in settings:
        GameConfig(**gk), MPCConfig(**mk)
