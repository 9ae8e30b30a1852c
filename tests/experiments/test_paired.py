"""Paired per-scene differences against a baseline host model and their seeded bootstrap intervals."""

from __future__ import annotations

import numpy as np
import pytest

from stackelberg_env.experiments.paired import OUTCOMES, TTC_CAP_S, bootstrap_ci, format_paired_markdown, paired_differences


def row(host, scene, status="ok", follower="style", **values):
    r = {"host_model": host, "follower_model": follower, "scene": scene, "status": status}
    r.update({k: None for k in OUTCOMES})
    r.update(values)
    return r


# a tiny table: 3 scenes; nash errors on s3 (no pair), mobil's s2 has no change time
TABLE = [
    row("stackelberg", "s1", host_mean_speed=18.0, host_collision=False, min_ttc_s=999.0, change_time_s=4.0),
    row("stackelberg", "s2", host_mean_speed=16.0, host_collision=False, min_ttc_s=5.0, change_time_s=5.0),
    row("stackelberg", "s3", host_mean_speed=17.0, host_collision=False, min_ttc_s=4.0, change_time_s=None),
    row("nash", "s1", host_mean_speed=19.0, host_collision=True, min_ttc_s=2.0, change_time_s=3.0),
    row("nash", "s2", host_mean_speed=15.0, host_collision=False, min_ttc_s=5.0, change_time_s=None),
    row("nash", "s3", status="error: boom"),
]


def cell(paired, host, outcome):
    return next(p for p in paired if p["host_model"] == host and p["outcome"] == outcome)


def test_paired_differences_by_hand():
    paired = paired_differences(TABLE, n_boot=500, seed=3)
    assert {p["host_model"] for p in paired} == {"nash"}  # no baseline-vs-itself rows
    speed = cell(paired, "nash", "host_mean_speed")
    # pairs s1 (19 - 18 = +1) and s2 (15 - 16 = -1); s3 failed for nash
    assert speed["n_pairs"] == 2 and speed["mean_diff"] == 0.0 and speed["n_differ"] == 2
    assert speed["mean_model"] == 17.0 and speed["mean_baseline"] == 17.0
    col = cell(paired, "nash", "host_collision")
    assert col["mean_diff"] == 0.5 and col["n_pairs"] == 2  # booleans are 0/1: (1 - 0 + 0 - 0) / 2
    ttc = cell(paired, "nash", "min_ttc_s")  # 999 capped at 15: (2 - 15 + 5 - 5) / 2
    assert ttc["mean_diff"] == pytest.approx((2.0 - TTC_CAP_S) / 2) and ttc["mean_baseline"] == pytest.approx((TTC_CAP_S + 5.0) / 2)
    change = cell(paired, "nash", "change_time_s")  # only s1 has both
    assert change["n_pairs"] == 1 and change["mean_diff"] == -1.0 and (change["ci_low"], change["ci_high"]) == (-1.0, -1.0)
    gap = cell(paired, "nash", "min_gap_m")  # never known: no pairs, no numbers
    assert gap["n_pairs"] == 0 and gap["mean_diff"] is None and gap["ci_low"] is None


def test_bootstrap_interval_by_hand():
    # d = (0, 1): a resample's mean is 0 (prob 1/4), 0.5 (1/2) or 1 (1/4), so the 2.5 % and 97.5 % quantiles are 0 and 1
    assert bootstrap_ci([0.0, 1.0], n_boot=4000, level=0.95, seed=0) == (0.0, 1.0)
    # and the 50 % interval is [0.5, 0.5] up to the quantile interpolation (25 % / 75 % quantiles of that distribution)
    low, high = bootstrap_ci([0.0, 1.0], n_boot=4000, level=0.5, seed=0)
    assert low == pytest.approx(0.5) and high == pytest.approx(0.5)
    # a constant difference has a zero-width interval
    assert bootstrap_ci([2.0, 2.0, 2.0], seed=5) == (2.0, 2.0)
    # one resample: both ends are that resample's mean, drawn as documented
    d = np.array([1.0, 4.0, 10.0])
    idx = np.random.default_rng(11).integers(0, 3, size=(1, 3))
    assert bootstrap_ci(d, n_boot=1, seed=11) == (d[idx[0]].mean(), d[idx[0]].mean())


def test_bootstrap_is_seeded_and_independent_of_the_other_models():
    d = [0.3, -1.2, 2.5, 0.0, 1.1, -0.4]
    assert bootstrap_ci(d, seed=1) == bootstrap_ci(d, seed=1)
    assert bootstrap_ci(d, seed=1) != bootstrap_ci(d, seed=2)
    more = TABLE + [row("mobil", "s1", host_mean_speed=10.0), row("mobil", "s2", host_mean_speed=11.0)]
    a = cell(paired_differences(TABLE, seed=4), "nash", "host_mean_speed")
    b = cell(paired_differences(more, seed=4), "nash", "host_mean_speed")
    assert a == b


def test_bad_options_name_the_option():
    with pytest.raises(ValueError, match="--baseline 'level-k' has no runs"):
        paired_differences(TABLE, baseline="level-k")
    with pytest.raises(ValueError, match=r"--bootstrap .* integer >= 1"):
        paired_differences(TABLE, n_boot=0)
    with pytest.raises(ValueError, match=r"--level must be in \(0, 1\)"):
        paired_differences(TABLE, level=1.0)


def test_paired_markdown_is_a_table_with_a_legend():
    text = format_paired_markdown(paired_differences(TABLE, n_boot=100))
    table = [line for line in text.splitlines() if line.startswith("|")]
    assert len({line.count("|") for line in table}) == 1  # every row has the header's cells
    assert "95% percentile bootstrap interval" in text and "100 resamples" in text
    for name in OUTCOMES:
        assert f"`{name}`" in text
