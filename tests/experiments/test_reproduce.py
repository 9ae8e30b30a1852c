"""Section VI outcomes on the real closed loop with the shared default parameters."""

import numpy as np
import pytest

from planners.params import GameConfig
from stackelberg_env.cli import REPRODUCTION_RUNS
from stackelberg_env.rollout.episode import run_episode
from stackelberg_env.rollout.metrics import lane_changes, summarize


@pytest.fixture(scope="module")
def runs():
    out = {}
    for case, styles in REPRODUCTION_RUNS:
        tr = run_episode(case, styles)
        out[(case, tuple(sorted(styles.items())))] = (tr, summarize(tr, case, styles))
    return out


def get(runs, case, **styles):
    return runs[(case, tuple(sorted(styles.items())))]


def test_case1_aggressive_v2_host_stays_and_slows_behind_v1(runs):
    tr, s = get(runs, "case1", V2="aggressive")
    assert s["lane_changes"] == [] and s["final_lane"] == 2
    assert tr.v[-1, 0] < 16.0  # slowed to V1's 15 m/s
    gap_v1 = tr.x[:, 1] - tr.x[:, 0] - 4.8
    assert gap_v1.min() > 5.0


def test_case1_normal_changes_left_and_cautious_earlier(runs):
    _, normal = get(runs, "case1", V2="normal")
    _, cautious = get(runs, "case1", V2="cautious")
    for s in (normal, cautious):
        assert [(c["from_lane"], c["to_lane"]) for c in s["lane_changes"]] == [(2, 1)]
        assert s["final_lane"] == 1
    assert cautious["lane_changes"][0]["t_start"] < normal["lane_changes"][0]["t_start"]


def test_case2_aggressive_v1_no_return_and_slows_behind_v3(runs):
    tr, s = get(runs, "case2", V1="aggressive")
    assert [(c["from_lane"], c["to_lane"]) for c in s["lane_changes"]] == [(2, 1)]
    assert s["final_lane"] == 1
    assert tr.v[-1, 0] < 16.0  # behind V3 at 15 m/s


def test_case2_normal_double_change_and_cautious_completes_sooner(runs):
    _, normal = get(runs, "case2", V1="normal")
    _, cautious = get(runs, "case2", V1="cautious")
    for s in (normal, cautious):
        assert [(c["from_lane"], c["to_lane"]) for c in s["lane_changes"]] == [(2, 1), (1, 2)]
        assert s["final_lane"] == 2
    assert cautious["lane_changes"][1]["x_end"] < normal["lane_changes"][1]["x_end"]


def test_case2_normal_returns_near_the_papers_320_m(runs):
    """Section VI.B reports the return lane change ending at about X = 320 m; we ask for 15 %."""
    _, normal = get(runs, "case2", V1="normal")
    assert 272.0 <= normal["lane_changes"][1]["x_end"] <= 368.0, normal["lane_changes"]


def test_case3_outcomes(runs):
    _, aa = get(runs, "case3", V2="aggressive", V4="aggressive")
    _, an = get(runs, "case3", V2="aggressive", V4="normal")
    _, nn = get(runs, "case3", V2="normal", V4="normal")
    assert aa["lane_changes"] == [] and aa["final_lane"] == 2
    assert [(c["from_lane"], c["to_lane"]) for c in an["lane_changes"]] == [(2, 3)]
    assert [(c["from_lane"], c["to_lane"]) for c in nn["lane_changes"]] == [(2, 1)]


def test_all_runs_safe_on_road_and_within_bounds(runs):
    cfg = GameConfig()
    for (case, _), (tr, s) in runs.items():
        assert not s["collision"] and not s["off_road"], case
        assert np.all(tr.y[:, 0] > 0.9) and np.all(tr.y[:, 0] < tr.scenario.n_lanes * tr.scenario.lane_width - 0.9)
        ax = tr.a_x[np.isfinite(tr.a_x)]
        assert ax.min() >= min(cfg.host_accel_min, cfg.follower_accel_min) - 1e-9
        assert ax.max() <= max(cfg.host_accel_max, cfg.follower_accel_max) + 1e-9
        assert np.max(np.abs(tr.host_a_y)) <= 2.0 + 1e-9
        for lc in lane_changes(tr):
            assert lc.settled


def _reaction(runs, case, name, **styles):
    """Mean acceleration of obstacle vehicle ``name`` over the first second, while the host announces its lane change."""
    tr, _ = get(runs, case, **styles)
    j = tr.names.index(name)
    first = tr.t < 1.0
    assert all(len(tr.intention[k]) > 0 for k in np.flatnonzero(first))  # the host is announcing throughout
    return float(np.mean(tr.a_x[first, j]))


def test_obstacle_reaction_to_the_announcement_ordered_by_style(runs):
    """Aggressive reacts to the host's lane-change intention by accelerating, cautious by yielding most (Figs. 10, 14).

    Note: the *peak* acceleration over a whole run is not ordered this way in our closed loop (a normal
    V2 later speeds up to follow the host after it has merged); see the README.
    """
    r = {st: _reaction(runs, "case1", "V2", V2=st) for st in ("aggressive", "normal", "cautious")}
    assert r["aggressive"] > 0.0 > r["normal"] >= r["cautious"], r
    assert _reaction(runs, "case3", "V2", V2="aggressive", V4="aggressive") > _reaction(runs, "case3", "V2", V2="normal", V4="normal")
    assert _reaction(runs, "case3", "V4", V2="aggressive", V4="aggressive") > _reaction(runs, "case3", "V4", V2="aggressive", V4="normal")
