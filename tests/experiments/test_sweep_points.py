"""Sweep points: grid values recorded exactly, rows that are not the spec's refused, dt mismatch is invalid input."""

from __future__ import annotations

import pytest

from stackelberg_env.experiments import sweep as engine
from stackelberg_env.experiments.sweep_spec import parse_spec
from stackelberg_env.sweep import load_results, run_sweep

# V2 in the host's lane 2 m behind it: every point is invalid (bumpers overlap), no episode runs
CLOSE = {"base": "case1", "duration_s": 1.0, "grid": {"V2.x": [-2.0000001, -2.0000002], "V2.lane": [2]}}


def test_grid_values_past_6_decimals_are_recorded_exactly(tmp_path):
    run_sweep(CLOSE, tmp_path, workers=1, progress=False, plots=[])
    rows = load_results(tmp_path)
    assert [r["V2.x"] for r in rows] == [-2.0000001, -2.0000002]
    assert [line.split(",")[0] for line in (tmp_path / "results.csv").read_text().splitlines()[1:]] == ["-2.0000001", "-2.0000002"]


@pytest.fixture
def done(tmp_path):
    run_sweep(CLOSE, tmp_path, workers=1, progress=False, plots=[])
    return tmp_path


def test_a_row_of_a_point_outside_the_spec_is_refused(done):
    lines = (done / "results.csv").read_text().splitlines(keepends=True)
    stray = lines[1].rsplit(",", 1)[0] + ",7\n"  # point 7 of a 2-point sweep
    (done / "results.csv").write_text("".join(lines) + stray)
    with pytest.raises(ValueError, match=r"results\.csv: line 4: point 7 is not in this sweep \(points 0\.\.1\)"):
        run_sweep(CLOSE, done, workers=1, progress=False, plots=[])


def test_a_row_whose_values_are_not_its_points_is_refused(done):
    lines = (done / "results.csv").read_text().splitlines(keepends=True)
    lines[2] = lines[2].replace("-2.0000002", "-9.5", 1)  # point 1 with another V2.x
    (done / "results.csv").write_text("".join(lines))
    with pytest.raises(ValueError, match=r"results\.csv: line 3: point 1 has V2\.x = -9\.5, the spec's point 1 has -2\.0000002"):
        run_sweep(CLOSE, done, workers=1, progress=False, plots=[])


def test_dt_that_the_planner_does_not_use_is_an_invalid_point():
    spec = parse_spec({"base": "case1", "duration_s": 1.0, "grid": {"dt": [0.05]}})
    row = engine.run_point({"point": 0, "base": spec.base, "values": spec.points()[0], "seed": 0})
    assert row["status"].startswith("invalid: ") and "dt 0.05" in row["status"] and "mpc.dt 0.1" in row["status"]
    assert row["n_lane_changes"] is None


def test_dt_swept_with_mpc_dt_runs():
    spec = parse_spec({"base": "case1", "duration_s": 0.2, "grid": {"dt": [0.05], "mpc.dt": [0.05]}})
    row = engine.run_point({"point": 0, "base": spec.base, "values": spec.points()[0], "seed": 0})
    assert row["status"] == "ok"
