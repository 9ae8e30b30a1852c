"""What the follower-training examples share: the held-out random scenes, one episode's row, the
summary of rows, and the learning-curve figure (``train_follower.py``, ``train_followers_rllib.py``,
``evaluate_pretrained.py`` and ``train_pretrained.py`` import it; not a script of its own).

Held-out scenes: random, 2-4 lanes and 3-10 vehicles, seeds 2**31 - 1 upwards, which training never
sees: the env's generator draws scene seeds in [0, 2**31 - 2] and the training scripts use seeds
from 0 up.

An episode's row: whether any collision happened; the return of the followers asked for (the env's
reward, its default crash cost included, summed over the episode and averaged over those
followers); whether the host announced a change and whether the episode ends with a settled change
and no collision. The host's lane-change success is the share of the announcing episodes that end
so.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from stackelberg_env.envs.aec import random_size
from stackelberg_env.rollout.metrics import lane_changes
from stackelberg_env.scenarios import random_scenario, with_styles

HELD_OUT_BASE = 2**31 - 1  # the env's generator draws scene seeds in [0, 2**31 - 2]
LANES, VEHICLES = (2, 4), (3, 10)


def held_out_scene(k: int, styles: "dict[str, str] | None" = None, first: int = HELD_OUT_BASE):
    """(scenario, seed) of the k-th held-out random scene (seed ``first + k``), ``styles`` applied."""
    seed = int(first) + int(k)
    scene = random_scenario(seed, *random_size((LANES, VEHICLES), seed))
    return (with_styles(scene, styles) if styles else scene), seed


def episode_row(tr, columns: "Sequence[int] | None" = None) -> dict:
    """The row of one episode (module docstring); ``columns``: the followers' columns of
    ``tr.rewards`` (default every follower)."""
    rewards = tr.rewards[:, 1:] if columns is None else tr.rewards[:, list(columns)]
    ret = float(np.mean(np.nansum(rewards, axis=0))) if rewards.shape[1] else 0.0
    return {
        "collision": bool(tr.collision), "return": ret, "announced": bool(any(tr.intention)),
        "changed": bool(any(c.settled for c in lane_changes(tr))) and not tr.collision,
    }


def summarize(rows: list[dict]) -> dict:
    """Episodes, collisions (count and rate), mean and median return, announcing episodes and the
    host's lane-change success among them (NaN without any)."""
    ann = [r for r in rows if r["announced"]]
    returns = [r["return"] for r in rows]
    return {
        "episodes": len(rows), "collisions": int(sum(r["collision"] for r in rows)),
        "collision_rate": float(np.mean([r["collision"] for r in rows])) if rows else float("nan"),
        "return_mean": float(np.mean(returns)) if rows else float("nan"), "return_median": float(np.median(returns)) if rows else float("nan"),
        "episodes_with_announcement": len(ann), "lane_change_success_rate": float(np.mean([r["changed"] for r in ann])) if ann else float("nan"),
    }


def change_success(summary: dict) -> str:
    """The host's lane-change success as printed: "0.86 of 65", or "-" when it never announced."""
    s = summary["lane_change_success_rate"]
    return "-" if not np.isfinite(s) else f"{s:.2f} of {summary['episodes_with_announcement']}"


def plot_learning_curve(steps: Sequence[float], returns: Sequence[float], xlabel: str, ylabel: str, title: str, path: Path) -> Path:
    """A line plot of the mean return against training steps, written to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(list(steps), list(returns), marker="o")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)
