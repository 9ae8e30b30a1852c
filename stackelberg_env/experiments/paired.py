"""Paired, per-scene differences against a baseline host model, with seeded bootstrap intervals.

Every host model of a comparison drives the same scenes with the same follower model, so its
outcomes pair scene by scene with the baseline's (default ``stackelberg``). For a host model M, a
follower model F and an outcome column c:

    d_s = c(M, F, s) - c(baseline, F, s)       for every scene s where both runs finished (status
                                               ok) and both values are known

``mean_diff`` is the mean of the d_s over the ``n_pairs`` such scenes; ``[ci_low, ci_high]`` is
its percentile bootstrap interval: ``n_boot`` (default 2000) resamples of the n_pairs scenes with
replacement, drawn by ``numpy.random.default_rng(seed)`` (default seed 0), the mean of each
resample, and the ``(1 - level) / 2`` and ``(1 + level) / 2`` quantiles (default level 0.95) of
those means (``numpy.quantile``, linear interpolation). The generator is re-created for each
(model, follower, column), so the interval does not depend on which other models or columns are
in the comparison, and columns with the same pairs are resampled with the same scenes.

Columns (:data:`OUTCOMES`): booleans count as 0/1 (a mean difference of 0.2 in ``host_collision``
= 20 percentage points more runs with a host collision); ``min_ttc_s`` is capped at
:data:`TTC_CAP_S` (15 s) before differencing, because 999 s stands for "never closing" and would
swamp the mean; ``change_time_s`` pairs only scenes where both models completed a change.
A difference of exactly 0 in every scene gives the interval [0, 0]: the models did not differ there.
"""

from __future__ import annotations

from typing import Any, Iterable, Mapping, Sequence

import numpy as np

__all__ = ["OUTCOMES", "PAIRED_COLUMNS", "TTC_CAP_S", "bootstrap_ci", "paired_differences", "format_paired_markdown"]

TTC_CAP_S = 15.0
N_BOOT = 2000
LEVEL = 0.95

# outcome column -> what it is (shown under the table)
OUTCOMES: dict[str, str] = {
    "n_lane_changes": "lane changes started (count)",
    "faster_changes": "settled changes into a faster lane (count)",
    "n_settled_changes": "settled lane changes (count)",
    "change_time_s": "mean duration of a settled change [s] (scenes where both changed)",
    "host_collision": "host collided (0/1)",
    "collision": "any collision (0/1)",
    "off_road": "host left the road (0/1)",
    "min_gap_m": "minimum gap to a vehicle overlapping the host laterally [m]",
    "min_ttc_s": f"minimum TTC [s], capped at {TTC_CAP_S:.0f} s",
    "host_mean_speed": "host's mean speed [m/s]",
    "host_cost": "host's cost, -sum of its rewards",
    "followers_cost": "followers' summed cost, -sum of their rewards",
}

PAIRED_COLUMNS: tuple[str, ...] = (
    "host_model", "follower_model", "baseline", "outcome", "n_pairs", "mean_model", "mean_baseline", "mean_diff", "ci_low", "ci_high",
    "n_differ", "level", "n_boot", "seed",
)


def bootstrap_ci(d: Sequence[float], n_boot: int = N_BOOT, level: float = LEVEL, seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of mean(d): ``n_boot`` resamples with replacement drawn by
    ``default_rng(seed)`` (one ``integers(0, n, size=(n_boot, n))`` call), quantiles (1 -+ level) / 2."""
    if isinstance(n_boot, bool) or not isinstance(n_boot, int) or n_boot < 1:
        raise ValueError(f"--bootstrap (n_boot) must be an integer >= 1, got {n_boot!r}")
    if not (isinstance(level, (int, float)) and 0.0 < level < 1.0):
        raise ValueError(f"--level must be in (0, 1), got {level!r}")
    d = np.asarray(d, dtype=float)
    if d.size == 0:
        raise ValueError("bootstrap_ci: no pairs")
    rng = np.random.default_rng(seed)
    means = d[rng.integers(0, d.size, size=(n_boot, d.size))].mean(axis=1)
    low, high = np.quantile(means, [(1.0 - level) / 2.0, (1.0 + level) / 2.0])
    return float(low), float(high)


def _value(row: Mapping[str, Any], column: str) -> float | None:
    v = row.get(column)
    if v is None or row.get("status") != "ok":
        return None
    v = float(v)
    if not np.isfinite(v):
        return None
    return min(v, TTC_CAP_S) if column == "min_ttc_s" else v


def _cell(model: str, follower: str, baseline: str, column: str, pairs: list[tuple[float, float]], n_boot: int, level: float, seed: int) -> dict:
    out = {"host_model": model, "follower_model": follower, "baseline": baseline, "outcome": column, "n_pairs": len(pairs)}
    boot = {"level": level, "n_boot": n_boot, "seed": seed}
    if not pairs:
        return {**out, **dict.fromkeys(PAIRED_COLUMNS[5:-3]), **boot}
    a = np.array(pairs, dtype=float)
    d = a[:, 0] - a[:, 1]
    low, high = bootstrap_ci(d, n_boot, level, seed)
    return {
        **out, "mean_model": float(a[:, 0].mean()), "mean_baseline": float(a[:, 1].mean()), "mean_diff": float(d.mean()),
        "ci_low": low, "ci_high": high, "n_differ": int(np.count_nonzero(d)), **boot,
    }


def paired_differences(
    rows: Iterable[Mapping[str, Any]], baseline: str = "stackelberg", columns: Sequence[str] = tuple(OUTCOMES),
    n_boot: int = N_BOOT, level: float = LEVEL, seed: int = 0,
) -> list[dict[str, Any]]:
    """One row per (host model != baseline, follower model, outcome column), see the module docstring
    and :data:`PAIRED_COLUMNS`; ``n_differ`` = scenes where d_s != 0. No baseline rows: ValueError."""
    rows = list(rows)
    base = {(r["follower_model"], r["scene"]): r for r in rows if r["host_model"] == baseline}
    if not base:
        raise ValueError(f"--baseline {baseline!r} has no runs in this comparison; it must be one of the --host-models")
    bootstrap_ci([0.0], n_boot, level, seed)  # checks the options before any work
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for r in rows:
        if r["host_model"] != baseline:
            groups.setdefault((r["host_model"], r["follower_model"]), []).append(r)
    out = []
    for (model, follower), group in groups.items():
        for column in columns:
            pairs = []
            for r in group:
                b = base.get((follower, r["scene"]))
                x, y = _value(r, column), (_value(b, column) if b is not None else None)
                if x is not None and y is not None:
                    pairs.append((x, y))
            out.append(_cell(model, follower, baseline, column, pairs, n_boot, level, seed))
    return out


def _num(v: Any) -> str:
    return "-" if v is None else f"{v:+.3g}" if isinstance(v, float) else str(v)


def format_paired_markdown(paired: Sequence[Mapping[str, Any]]) -> str:
    """The paired differences as a markdown table, one row per (model, followers, outcome), with a
    legend (the bootstrap's resamples, level and seed are read from the rows)."""
    lines = [
        "| host | followers | outcome | pairs | mean (host) | mean (baseline) | diff | CI low | CI high | scenes differing |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for p in paired:
        lines.append(
            f"| {p['host_model']} | {p['follower_model']} | {p['outcome']} | {p['n_pairs']} | {_num(p['mean_model'])} | {_num(p['mean_baseline'])} "
            f"| {_num(p['mean_diff'])} | {_num(p['ci_low'])} | {_num(p['ci_high'])} | {_num(p['n_differ'])} |"
        )
    if not paired:
        return "No host model besides the baseline: no paired differences.\n"
    base, level, n_boot, seed = (paired[0][k] for k in ("baseline", "level", "n_boot", "seed"))
    lines += [
        "",
        f"diff = mean over the paired scenes of (host's value - {base}'s value) on the same scene with the same followers; "
        f"CI = {level:.0%} percentile bootstrap interval of that mean ({n_boot} resamples of the scenes, numpy default_rng({seed})); "
        "pairs = scenes where both runs finished with a value; scenes differing = pairs with a non-zero difference.",
        "",
        "Outcomes: " + "; ".join(f"`{k}` = {v}" for k, v in OUTCOMES.items()) + ".",
    ]
    return "\n".join(lines) + "\n"
