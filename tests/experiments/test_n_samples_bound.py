"""GameConfig.n_samples has an upper bound (a run with 100000 prediction instants would not end)."""

import pytest

from planners.params import MAX_N_SAMPLES, GameConfig
from stackelberg_env.experiments.sweep_spec import parse_spec


def test_n_samples_above_the_bound_is_refused_naming_field_and_range():
    with pytest.raises(ValueError, match=rf"GameConfig\.n_samples must be an integer in \[1, {MAX_N_SAMPLES}\], got 100000"):
        GameConfig(n_samples=100000)
    assert GameConfig(n_samples=MAX_N_SAMPLES).n_samples == MAX_N_SAMPLES and GameConfig().n_samples == 6
    with pytest.raises(ValueError, match=r"GameConfig\.n_samples must be an integer in \[1, "):
        GameConfig(n_samples=0)


def test_sweep_spec_refuses_it_before_any_run():
    with pytest.raises(ValueError, match=r"grid 'game\.n_samples' value 100000: GameConfig\.n_samples must be an integer in \[1, "):
        parse_spec({"base": "case1", "grid": {"game.n_samples": [6, 100000]}})
    assert parse_spec({"base": "case1", "grid": {"game.n_samples": [3, 6, 12]}}).n_points == 3
