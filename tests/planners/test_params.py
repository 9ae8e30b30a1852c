import numpy as np
import pytest

from planners.params import CostParams, GameConfig


@pytest.mark.parametrize("field, value", [("upsilon", 0.0), ("l_v", -1.0), ("kappa_s_lat", float("nan")), ("kappa_ax", -2.0)])
def test_cost_params_reject_bad_values(field, value):
    with pytest.raises(ValueError, match=f"CostParams.{field}"):
        CostParams(**{field: value})


@pytest.mark.parametrize(
    "field, value",
    [("horizon_s", 0.0), ("n_samples", 0), ("host_accel_min", 1.0), ("follower_accel_step", 0.0), ("interaction_range", -5.0)],
)
def test_game_config_rejects_bad_values(field, value):
    with pytest.raises(ValueError, match=f"GameConfig.{field}"):
        GameConfig(**{field: value})


def test_grids_span_bounds_and_contain_zero():
    cfg = GameConfig(host_accel_min=-3.0, host_accel_max=1.7, host_accel_step=0.6)
    g = cfg.host_grid()
    assert g[0] == -3.0 and g[-1] == pytest.approx(1.7)
    assert np.any(g == 0.0)
    assert np.all(np.diff(g) > 0)
