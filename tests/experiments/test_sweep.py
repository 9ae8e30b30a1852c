"""Sweeps: spec checks, expansion, per-point rows, durability (resume, kill -9), backends, phase plots."""

from __future__ import annotations

import csv
import dataclasses
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import stackelberg_env as se
from planners.mpc import MPCConfig
from planners.params import GameConfig
from stackelberg_env.experiments import sweep as engine
from stackelberg_env.experiments.phase import check_plot_requests
from stackelberg_env.experiments.sweep_spec import build_point, parse_spec, point_seed
from stackelberg_env.experiments.sweep_store import lock_dir
from stackelberg_env.rollout import episode
from stackelberg_env.sweep import load_results, run_sweep

# 2 x 2 x 2 points of 2 s each; V2 in the host's lane at X = -2 overlaps the host: 2 invalid points.
TINY = {
    "base": "case1",
    "duration_s": 2.0,
    "grid": {"V1.x": [40, 50], "V2.x": [-2, -30], "V2.lane": [1, 2]},
}
OUTCOMES = [
    "n_lane_changes", "first_change_t", "first_change_dir", "x_end_last_change", "final_lane", "collision",
    "off_road", "min_gap_m", "min_ttc_s", "host_cost", "status",
]  # fmt: skip


def _lines(path: Path) -> list[str]:
    return path.read_text().splitlines()


def _timed_points(out: Path) -> list[int]:
    with open(out / "timings.csv", newline="") as fh:
        return [int(r["point"]) for r in csv.DictReader(fh)]


@pytest.fixture(scope="module")
def tiny_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sweep") / "tiny"
    run_sweep(TINY, out, workers=2, progress=False)
    return out


@pytest.fixture
def tiny_copy(tiny_dir, tmp_path) -> Path:
    dst = tmp_path / "copy"
    shutil.copytree(tiny_dir, dst, ignore=shutil.ignore_patterns(".lock"))
    return dst


# ---- spec checks -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "grid, must_name",
    [
        ({"V9.x": [1.0]}, ["'V9.x'", "HV, V1, V2", "speed_limit", "mpc.<field>", "seed"]),
        ({"V2.colour": [1]}, ["'V2.colour'", "x, speed, lane, style"]),
        ({"game.horizon": [2.0]}, ["'game.horizon'", "game.horizon_s", "game.cost.l_v", "game.host_weights.safety"]),
        ({"mpc.np": [10]}, ["'mpc.np'", "mpc.n_p", "mpc.r_rate"]),
    ],
)
def test_bad_key_names_itself_and_lists_the_allowed(grid, must_name):
    with pytest.raises(ValueError) as info:
        parse_spec({"base": "case1", "grid": grid})
    for text in must_name:
        assert text in str(info.value)


def test_unknown_top_level_key_is_refused():
    with pytest.raises(ValueError, match="'grdi'.*allowed: base, duration_s, grid, sample, plot"):
        parse_spec({"base": "case1", "grdi": {"V1.x": [1.0]}})


@pytest.mark.parametrize(
    "raw, match",
    [
        ({"base": "case9", "grid": {"V1.x": [1]}}, "base"),
        ({"base": "case1", "duration_s": -1, "grid": {"V1.x": [1]}}, "duration_s"),
        ({"base": "case1"}, r"\[grid\]"),
        ({"base": "case1", "grid": {"V2.speed": [10, -1]}}, "'V2.speed' value -1.*speed must be >= 0"),
        ({"base": "case1", "grid": {"V2.style": ["normal", "reckless"]}}, "'V2.style' value 'reckless'"),
        ({"base": "case1", "grid": {"V2.x": ["far"]}}, "'V2.x': value 'far' is not a finite number"),
        ({"base": "case1", "grid": {"V2.x": [float("nan")]}}, "not a finite number"),
        ({"base": "case1", "grid": {"mpc.n_p": [10.5]}}, "'mpc.n_p': value 10.5 is not a int"),
        ({"base": "case1", "grid": {"V2.reactive": [1]}}, "is not a bool"),
        ({"base": "case1", "grid": {"game.horizon_s": [0.0]}}, "game.horizon_s' value 0.0.*horizon_s must be > 0"),
        ({"base": "case1", "grid": {"V1.x": []}}, "non-empty list"),
        ({"base": "case1", "grid": {"V1.x": [40, 40.0]}}, "distinct"),
        ({"base": "case1", "grid": {"seed": [-1]}}, "seed must be >= 0"),
        ({"base": "case1", "sample": {"n": 3, "V2.speed": [14.0, 10.0]}}, "low must be <= high"),
        ({"base": "case1", "sample": {"n": 3, "V2.style": ["a", "b"]}}, "only numeric fields"),
        ({"base": "case1", "sample": {"n": 0, "V2.speed": [10.0, 14.0]}}, "n must be an integer"),
        ({"base": "case1", "sample": {"n": 3}}, "at least one key"),
        ({"base": "case1", "grid": {"V2.x": [-2]}, "sample": {"n": 2, "V2.x": [-4, 0]}}, "already a \\[grid\\] axis"),
    ],
)
def test_bad_values_are_refused_before_any_run(raw, match):
    with pytest.raises(ValueError, match=match):
        parse_spec(raw)


def test_combination_dependent_values_are_left_to_the_point():
    # n_c = 25 >= n_p = 20 is invalid, but n_c = 25 with n_p = 30 is fine: not a spec error.
    spec = parse_spec({"base": "case1", "grid": {"mpc.n_p": [20, 30], "mpc.n_c": [25]}})
    points = spec.points()
    with pytest.raises(ValueError, match="n_c must be < n_p"):
        build_point(spec.base, points[0])
    assert build_point(spec.base, points[1])[2] == MPCConfig(n_p=30, n_c=25)


# ---- expansion ---------------------------------------------------------------------------------


def test_grid_is_full_factorial_first_axis_slowest():
    spec = parse_spec({"base": "case1", "grid": {"V1.x": [40, 45, 50, 55, 60], "V2.x": [-4, -2, 0], "V2.style": ["aggressive", "normal", "cautious"]}})
    points = spec.points()
    assert spec.n_points == len(points) == 5 * 3 * 3
    assert points[0] == {"V1.x": 40.0, "V2.x": -4.0, "V2.style": "aggressive"}
    assert points[1] == {"V1.x": 40.0, "V2.x": -4.0, "V2.style": "normal"}
    assert points[-1] == {"V1.x": 60.0, "V2.x": 0.0, "V2.style": "cautious"}
    assert len({tuple(p.values()) for p in points}) == 45


def test_sample_is_seeded_within_range_and_crossed_with_the_grid():
    raw = {"base": "case1", "grid": {"V2.style": ["aggressive", "cautious"]}, "sample": {"n": 6, "seed": 3, "V2.speed": [10.0, 14.0], "V1.lane": [1, 2]}}
    a, b = parse_spec(raw).points(), parse_spec(raw).points()
    assert a == b and len(a) == 12
    assert all(10.0 <= p["V2.speed"] <= 14.0 and p["V1.lane"] in (1, 2) and isinstance(p["V1.lane"], int) for p in a)
    # the same draws for every grid value
    assert [p["V2.speed"] for p in a[:6]] == [p["V2.speed"] for p in a[6:]]
    other = parse_spec({**raw, "sample": {**raw["sample"], "seed": 4}}).points()
    assert [p["V2.speed"] for p in other] != [p["V2.speed"] for p in a]
    assert len({p["V2.speed"] for p in a[:6]}) == 6


def test_build_point_applies_every_kind_of_key():
    spec = parse_spec({"base": "case1", "grid": {"V2.x": [-4], "speed_limit": [25.0], "game.cost.l_v": [4.0], "game.horizon_s": [2.0], "mpc.n_p": [25], "seed": [7]}})
    scenario, game, mpc, seed = build_point(spec.base, spec.points()[0])
    assert scenario.vehicle("V2").x == -4.0 and scenario.speed_limit == 25.0 and scenario.vehicle("V1").x == 50.0
    assert game == dataclasses.replace(GameConfig(), horizon_s=2.0, cost=dataclasses.replace(GameConfig().cost, l_v=4.0))
    assert mpc == MPCConfig(n_p=25) and seed == 7


def test_point_seed_depends_on_values_only():
    assert point_seed({"a": 1.0, "b": "x"}) == point_seed({"b": "x", "a": 1.0})
    assert point_seed({"a": 1.0}) != point_seed({"a": 2.0})


# ---- rows --------------------------------------------------------------------------------------


@pytest.mark.slow
def test_results_csv_columns_and_invalid_points(tiny_dir):
    with open(tiny_dir / "results.csv", newline="") as fh:
        reader = csv.DictReader(fh)
        rows = list(reader)
    assert reader.fieldnames == ["V1.x", "V2.x", "V2.lane", *OUTCOMES, "seed", "point"]
    assert [int(r["point"]) for r in rows] == list(range(8))
    invalid = [r for r in rows if r["status"] != "ok"]
    # V2 in lane 2 at X = -2: 2 m behind the host's centre, bumpers overlap
    assert {(r["V2.x"], r["V2.lane"]) for r in invalid} == {("-2.0", "2")} and len(invalid) == 2
    assert all(r["status"].startswith("invalid: ") and "overlap" in r["status"] for r in invalid)
    assert all(r["n_lane_changes"] == "" and r["host_cost"] == "" for r in invalid)
    for r in rows:
        if r["status"] == "ok":
            assert r["collision"] in ("true", "false") and r["first_change_dir"] in ("left", "right", "none")
            assert int(r["final_lane"]) in (1, 2) and float(r["host_cost"]) > 0


def test_row_matches_a_direct_run(tiny_dir):
    """The point V1.x=40, V2.x=-30, V2.lane=2, rebuilt by hand and run with run_episode."""
    row = next(r for r in load_results(tiny_dir) if (r["V1.x"], r["V2.x"], r["V2.lane"]) == (40.0, -30.0, 2))
    base = dataclasses.replace(se.get_scenario("case1"), duration_s=2.0)
    hv, v1, v2 = base.vehicles
    scenario = dataclasses.replace(base, vehicles=(hv, dataclasses.replace(v1, x=40.0), dataclasses.replace(v2, x=-30.0, lane=2)))
    tr = se.run_episode(scenario, seed=row["seed"])
    gap, ttc = se.min_gap_and_ttc(tr)
    assert row["status"] == "ok" and row["n_lane_changes"] == len(se.lane_changes(tr))
    assert row["min_gap_m"] == pytest.approx(gap, abs=1e-6) and row["min_ttc_s"] == pytest.approx(ttc, abs=1e-6)
    assert row["host_cost"] == pytest.approx(-np.sum(tr.rewards[:, 0]), abs=1e-6)
    assert row["collision"] is bool(tr.collision) and row["final_lane"] == int(tr.host_lane[-1])
    assert row["seed"] == point_seed({"V1.x": 40.0, "V2.x": -30.0, "V2.lane": 2})


def test_a_failing_episode_becomes_an_error_row(monkeypatch):
    def broken(*args, **kwargs):
        raise FloatingPointError("solver\ndiverged")

    monkeypatch.setattr(episode, "run_episode", broken)  # run_point imports it from its module
    spec = parse_spec(TINY)
    row = engine.run_point({"point": 3, "base": spec.base, "values": spec.points()[0], "seed": 5})
    assert row["status"] == "error: FloatingPointError: solver diverged"
    assert row["n_lane_changes"] is None and row["point"] == 3 and row["seed"] == 5


# ---- durability --------------------------------------------------------------------------------


@pytest.mark.slow
def test_resume_computes_only_the_missing_points(tiny_dir, tiny_copy):
    lines = _lines(tiny_copy / "results.csv")
    kept = [lines[0]] + [line for i, line in enumerate(lines[1:]) if i not in (1, 4, 6)]
    (tiny_copy / "results.csv").write_text("\n".join(kept) + "\n")
    before = _timed_points(tiny_copy)
    run_sweep(TINY, tiny_copy, workers=2, progress=False)
    assert sorted(_timed_points(tiny_copy)[len(before) :]) == [1, 4, 6]
    assert (tiny_copy / "results.csv").read_bytes() == (tiny_dir / "results.csv").read_bytes()
    run_sweep(TINY, tiny_copy, workers=2, progress=False)
    assert len(_timed_points(tiny_copy)) == len(before) + 3


@pytest.mark.slow
def test_trailing_partial_line_is_cut_and_recomputed(tiny_dir, tiny_copy):
    lines = _lines(tiny_copy / "results.csv")
    (tiny_copy / "results.csv").write_text("\n".join(lines[:-1]) + "\n" + lines[-1][: len(lines[-1]) // 2])
    before = _timed_points(tiny_copy)
    run_sweep(TINY, tiny_copy, workers=1, progress=False)
    assert _timed_points(tiny_copy)[len(before) :] == [7]
    assert (tiny_copy / "results.csv").read_bytes() == (tiny_dir / "results.csv").read_bytes()


def test_changed_spec_is_refused(tiny_copy):
    before = (tiny_copy / "results.csv").read_bytes()
    changed = {**TINY, "grid": {**TINY["grid"], "V1.x": [40, 55]}}
    with pytest.raises(ValueError, match="different sweep spec"):
        run_sweep(changed, tiny_copy, progress=False)
    with pytest.raises(ValueError, match="different sweep spec"):
        run_sweep({**TINY, "duration_s": 3.0}, tiny_copy, progress=False)
    assert (tiny_copy / "results.csv").read_bytes() == before


def test_second_writer_is_refused(tiny_copy):
    lock = lock_dir(tiny_copy)
    try:
        with pytest.raises(ValueError, match="another sweep or comparison is writing"):
            run_sweep(TINY, tiny_copy, progress=False)
    finally:
        os.close(lock)


@pytest.mark.slow
def test_kill_9_loses_no_finished_run(tiny_dir, tmp_path):
    out = tmp_path / "killed"
    code = (
        "import sys; from stackelberg_env.experiments.sweep import main; "
        f"sys.exit(main([sys.argv[1], '--out', sys.argv[2], '--workers', '1', '--quiet']))"
    )
    spec_file = tmp_path / "tiny.toml"
    spec_file.write_text(
        'base = "case1"\nduration_s = 2.0\n[grid]\n"V1.x" = [40, 50]\n"V2.x" = [-2, -30]\n"V2.lane" = [1, 2]\n'
    )
    proc = subprocess.Popen([sys.executable, "-c", code, str(spec_file), str(out)], start_new_session=True)
    results = out / "results.csv"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if results.exists() and results.read_bytes().count(b"\n") >= 3:  # header + 2 rows
            break
        time.sleep(0.02)
    assert proc.poll() is None, "the sweep ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    raw = results.read_bytes()
    complete = raw[: raw.rfind(b"\n") + 1].decode()
    rows = list(csv.reader(complete.splitlines()))
    assert 3 <= len(rows) < 9 and all(len(r) == len(rows[0]) for r in rows)
    on_disk = {int(r[-1]) for r in rows[1:]}
    run_sweep(spec_file, out, workers=2, progress=False)
    timed = _timed_points(out)
    assert sorted(timed[len(timed) - (8 - len(on_disk)) :]) == sorted(set(range(8)) - on_disk)
    assert results.read_bytes() == (tiny_dir / "results.csv").read_bytes()


# ---- backends ----------------------------------------------------------------------------------


@pytest.mark.slow
def test_ray_gives_the_same_rows_as_local(tiny_dir, tmp_path):
    import ray  # CI installs the [ray] extra: a missing ray is a failure, not a skip

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        run_sweep(TINY, tmp_path / "ray", backend="ray", progress=False, plots=[])
    finally:
        ray.shutdown()
    assert (tmp_path / "ray" / "results.csv").read_bytes() == (tiny_dir / "results.csv").read_bytes()
    with open(tmp_path / "ray" / "timings.csv", newline="") as fh:
        assert {r["backend"] for r in csv.DictReader(fh)} == {"ray"}


def test_bad_backend_and_workers():
    with pytest.raises(ValueError, match="backend must be one of local, ray"):
        run_sweep(TINY, "unused", backend="dask")
    with pytest.raises(ValueError, match="workers must be an integer >= 1"):
        run_sweep(TINY, "unused", workers=0)


# ---- phase plots and CLI -----------------------------------------------------------------------


def test_phase_plot_is_written_and_not_blank(tiny_dir):
    from matplotlib.image import imread

    pngs = sorted(tiny_dir.glob("phase_*.png"))
    assert [p.name for p in pngs] == ["phase_n_lane_changes__V1.x__V2.x__by_V2.lane.png"]
    img = imread(pngs[0])
    assert img.shape[0] > 200 and img.shape[1] > 300 and float(img[..., :3].std()) > 0.05


def test_plot_requests_are_checked(tiny_dir):
    spec = parse_spec(TINY)
    assert check_plot_requests(spec, ["V2.x,V1.x:min_gap_m", "V1.x:collision"]) == [
        ("V2.x", "V1.x", None, "min_gap_m"),
        ("V1.x", None, None, "collision"),
    ]
    with pytest.raises(ValueError, match="'V3.x' is not an axis.*V1.x, V2.x, V2.lane"):
        check_plot_requests(spec, ["V1.x,V3.x:collision"])
    with pytest.raises(ValueError, match="unknown outcome 'speed'.*n_lane_changes"):
        check_plot_requests(spec, ["V1.x,V2.x:speed"])
    with pytest.raises(ValueError, match="expected X,Y"):
        check_plot_requests(spec, ["V1.x,V2.x"])


def test_cli_user_error_is_one_line_exit_2(tmp_path, capsys):
    spec_file = tmp_path / "bad.toml"
    spec_file.write_text('base = "case1"\n[grid]\n"V2.colour" = [1]\n')
    assert engine.main([str(spec_file), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "'V2.colour'" in err and "\n" not in err
    assert not (tmp_path / "o").exists()


def test_every_cli_option_has_help():
    import argparse

    parser = argparse.ArgumentParser()
    p = engine.register(parser.add_subparsers())
    options = [a for a in p._actions if not isinstance(a, argparse._HelpAction)]
    assert {a.dest for a in options} == {"spec", "out", "backend", "workers", "address", "ray_timeout", "plot", "format", "quiet"}
    assert all(a.help for a in options)


def test_phase_table_bins_sampled_axes_and_averages_valid_runs():
    from stackelberg_env.experiments.phase import phase_table

    spec = parse_spec(
        {"base": "case1", "grid": {"V2.style": ["cautious", "aggressive"]}, "sample": {"n": 40, "seed": 1, "V2.speed": [10.0, 14.0], "V1.lane": [1, 2]}}
    )
    rows = []
    for i, p in enumerate(spec.points()):
        bad = p["V2.style"] == "aggressive" and p["V1.lane"] == 2
        rows.append({**p, "point": i, "status": "invalid: test" if bad else "ok", "min_gap_m": None if bad else 2.0 * p["V2.speed"]})
    table = phase_table(spec, rows, ("V2.speed", "V1.lane", "V2.style", "min_gap_m"))
    assert table.f_labels == ["cautious", "aggressive"] and table.y_labels == ["1", "2"] and len(table.x_labels) == 8
    edges = np.linspace(10.0, 14.0, 9)
    for f, style in enumerate(("cautious", "aggressive")):
        for lane in (1, 2):
            speeds = np.array([r["V2.speed"] for r in rows if r["V2.style"] == style and r["V1.lane"] == lane])
            counts, _ = np.histogram(speeds, edges)
            assert table.runs[f, lane - 1].tolist() == counts.tolist()
            if style == "aggressive" and lane == 2:
                assert not table.valid[f, lane - 1].any() and np.isnan(table.mean[f, lane - 1]).all()
                continue
            sums, _ = np.histogram(speeds, edges, weights=2.0 * speeds)
            expected = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
            np.testing.assert_allclose(table.mean[f, lane - 1], expected, equal_nan=True)


def test_phase_table_maps_directions_and_booleans():
    from stackelberg_env.experiments.phase import phase_table

    spec = parse_spec({"base": "case1", "grid": {"V1.x": [40, 50], "seed": [0, 1]}})
    dirs = {(40.0, 0): "left", (40.0, 1): "none", (50.0, 0): "right", (50.0, 1): "right"}
    rows = [{"V1.x": x, "seed": s, "status": "ok", "first_change_dir": d, "collision": d == "right"} for (x, s), d in dirs.items()]
    assert phase_table(spec, rows, ("V1.x", None, None, "first_change_dir")).mean.ravel().tolist() == [-0.5, 1.0]
    assert phase_table(spec, rows, ("V1.x", None, None, "collision")).mean.ravel().tolist() == [0.0, 1.0]


@pytest.mark.parametrize("name, n_points", [("case1_blocking.toml", 7 * 9 * 3), ("case2_return.toml", 5 * 3 * 3)])
def test_shipped_example_specs_are_valid(name, n_points):
    from stackelberg_env.experiments.sweep_spec import load_spec

    spec = load_spec(Path(__file__).parents[2] / "examples" / "sweeps" / name)
    assert spec.n_points == n_points and len(check_plot_requests(spec, list(spec.plots))) == 3
