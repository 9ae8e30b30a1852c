"""Train one follower with PPO (Stable-Baselines3) against the Stackelberg host, then compare.

    pip install torch==2.13.0 && pip install -e ".[rl]"
    python examples/train_follower.py --style aggressive --steps 30000 --out out/follower_aggressive
    stackelberg-sim run case1 --style V2=aggressive --follower V2=out/follower_aggressive.zip

Training (default): follower V1 of random scenes of 2-4 lanes and 3-10 vehicles, a new scene every
episode (V1 exists in every scene), rewarded with the negative of its eq. (20) cost under the
chosen style's Table II weights (V1 has that style in every scene: one policy per style, since
FollowerEnv's observation does not carry the style), with the env's default crash cost
(``collision_cost="bound"``: a crash costs at least what the rest of the episode could have cost,
docs/training.md) and no penalty of its own: ``--collision-penalty X`` (<= 0) adds X on a crash on
top of that cost (``FollowerEnv(collision_penalty=...)``; until issue 28 this example added -2000).
``--scene case1`` trains V2 of Case 1 instead.

Outputs: the model ``OUT.zip``; SB3's CSV log ``OUT_log/progress.csv`` (and TensorBoard events in
``OUT_log`` when the ``tensorboard`` package is installed) and the learning curve
``OUT_log/learning_curve.png`` (mean episode return, as trained: scaled).
Small runs work: ``--steps 200 --n-steps 200`` trains one rollout of 200 steps (the minibatch is
derived from the rollout, :func:`stackelberg_env.integrations.sb3.ppo_batch_size`).

Evaluation, learned vs the built-in follower of the same style, with the env's own reward (its
default crash cost included, no training penalty): Case 1 with the policy as V2 (one row), and ``--eval-seeds`` held-out random scenes with
the policy as V1 (seeds from 2**31 - 1 upwards, which the training scenes' generator never draws).
For those: the collision rate, V1's mean return, and the host's lane-change success rate (share of
the episodes in which the host announced a change that end with a settled change and no collision).
Collisions are printed "yes"/"no" as in ``stackelberg-sim reproduce``; "-" marks a quantity that
does not exist in that run (no lane change, or the host never announced one).
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np

from stackelberg_env.strict_json import write_json

from stackelberg_env.envs.gym_follower import FollowerEnv
from stackelberg_env.integrations.sb3 import SB3Policy, ppo_batch_size, sb3_log_formats
from stackelberg_env.rollout.episode import run_episode
from stackelberg_env.rollout.metrics import lane_changes, min_gap_and_ttc
from stackelberg_env.scenarios import case1, with_styles

sys.path.insert(0, str(Path(__file__).resolve().parent))
from heldout_common import LANES, VEHICLES, change_success, episode_row, held_out_scene, plot_learning_curve, summarize  # noqa: E402

REWARD_SCALE = 0.01


def make_progress_callback(total: int):
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm import tqdm

    class Progress(BaseCallback):
        """A tqdm bar over the steps PPO really takes (whole rollouts); silent when not a terminal."""

        def _on_training_start(self) -> None:
            self.bar = tqdm(total=total, desc="training PPO", unit="step", disable=None)

        def _on_step(self) -> bool:
            self.bar.update(self.training_env.num_envs)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    return Progress()


def yes_no(flag: bool) -> str:
    return "yes" if flag else "no"


def fmt(value: float, spec: str, width: int) -> str:
    return f"{'-':>{width}}" if not np.isfinite(value) else f"{value:{width}{spec}}"


def case1_rows(policy, style: str) -> list[dict]:
    sc = with_styles(case1(), {"V2": style})
    rows = []
    for label, followers in (("built-in", None), ("learned", {"V2": policy})):
        tr = run_episode(sc, follower_policies=followers)
        j = tr.names.index("V2")
        ch = lane_changes(tr)
        gap, _ = min_gap_and_ttc(tr)
        announce = [k for k, it in enumerate(tr.intention) if it]
        rows.append(
            {
                "follower": label, "host_changes": len(ch), "first_change_s": ch[0].t_start if ch else float("nan"),
                "final_lane": int(tr.host_lane[-1]), "collision": bool(tr.collision), "min_gap_m": float(gap),
                "return": float(np.nansum(tr.rewards[:, j])),
                "a_when_announced": float(np.nanmean(tr.a_x[announce, j])) if announce else float("nan"),
            }
        )
    return rows


def held_out(policy, style: str, n_seeds: int) -> dict:
    """Learned vs built-in V1 (of ``style``) on held-out random scenes (:mod:`heldout_common`)."""
    rows = {"built-in": [], "learned": []}
    for k in range(n_seeds):
        sc, seed = held_out_scene(k, {"V1": style})
        for label, followers in (("built-in", None), ("learned", {"V1": policy})):
            rows[label].append(episode_row(run_episode(sc, follower_policies=followers, seed=seed), columns=[1]))
    return {label: summarize(rs) for label, rs in rows.items()}


def report(policy, style: str, n_seeds: int, out_json: Path | None = None) -> dict:
    rows = case1_rows(policy, style)
    head = f"{'scene':8} {'V2':9} {'host chg':>8} {'first s':>7} {'final':>5} {'coll':>4} {'gap m':>6} {'V2 return':>10} {'V2 a|announce':>13}"
    print(head)
    print("-" * len(head))
    for r in rows:
        print(
            f"{'case1':8} {r['follower']:9} {r['host_changes']:8d} {fmt(r['first_change_s'], '.1f', 7)} {r['final_lane']:5d} {yes_no(r['collision']):>4} "
            f"{fmt(r['min_gap_m'], '.1f', 6)} {r['return']:10.1f} {fmt(r['a_when_announced'], '.2f', 13)}"
        )
    print()
    summary = held_out(policy, style, n_seeds) if n_seeds else {}
    if summary:
        head = f"{'held-out random scenes':24} {'episodes':>8} {'collision rate':>14} {'V1 return mean':>14} {'median':>8} {'host change ok':>14}"
        print(head)
        print("-" * len(head))
        for label in ("built-in", "learned"):
            s = summary[label]
            print(f"{'V1 ' + label:24} {s['episodes']:8d} {s['collision_rate']:14.2f} {s['return_mean']:14.1f} {s['return_median']:8.1f} {change_success(s):>14}")
        learned, builtin = summary["learned"], summary["built-in"]
        reached = learned["collision_rate"] <= builtin["collision_rate"] and learned["return_mean"] >= builtin["return_mean"]
        print(f"generalization target (no more collisions, at least the built-in follower's return): {'reached' if reached else 'not reached'}")
    result = {"case1": rows, "held_out": summary}
    if out_json is not None:
        write_json(out_json, result, producer="examples/train_follower.py")
    return result


def plot_curve(log_dir: Path) -> Path | None:
    """learning_curve.png from SB3's progress.csv (rollout/ep_rew_mean over time/total_timesteps)."""
    with open(log_dir / "progress.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    pts = [(float(r["time/total_timesteps"]), float(r["rollout/ep_rew_mean"])) for r in rows if r.get("rollout/ep_rew_mean")]
    if not pts:
        return None
    return plot_learning_curve(*zip(*pts), "env steps", "mean episode return\n(scaled reward)", "PPO follower (Stable-Baselines3)", log_dir / "learning_curve.png")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--style", default="aggressive", choices=["aggressive", "normal", "cautious"])
    p.add_argument("--steps", type=int, default=30000, help="training budget; PPO rounds it up to whole rollouts of --n-steps")
    p.add_argument("--n-steps", type=int, default=1024, help="env steps per PPO rollout (>= 2)")
    p.add_argument("--batch-size", type=int, default=None, help="PPO minibatch, in [2, n-steps] (default: the largest divisor of n-steps <= 128)")
    p.add_argument("--out", default="out/follower_aggressive")
    p.add_argument("--scene", default="random", choices=["random", "case1"], help="train on mixed random scenes (V1) or on Case 1 (V2)")
    p.add_argument("--eval-seeds", type=int, default=50)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--eval-only", metavar="MODEL_ZIP", help="skip training, evaluate a saved model")
    p.add_argument("--collision-penalty", type=float, default=0.0, help="extra reward (<= 0) on a crash, ON TOP of the env's default crash cost (default 0: none)")
    a = p.parse_args()
    try:
        batch_size = ppo_batch_size(a.n_steps, a.batch_size)
    except ValueError as exc:
        p.error(str(exc))
    if a.steps < 1:
        p.error(f"--steps must be an integer >= 1, got {a.steps}")
    if not (np.isfinite(a.collision_penalty) and a.collision_penalty <= 0):
        p.error(f"--collision-penalty must be a finite number <= 0, got {a.collision_penalty}")
    if a.eval_only:
        report(SB3Policy(a.eval_only), a.style, a.eval_seeds)
        return

    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.logger import configure

    if a.scene == "random":
        make = lambda: FollowerEnv("random", "V1", reward_style=a.style, normalize_actions=True, reward_scale=REWARD_SCALE,
                                   collision_penalty=a.collision_penalty, random_lanes=LANES, random_vehicles=VEHICLES)  # noqa: E731
    else:
        make = lambda: FollowerEnv("case1", "V2", reward_style=a.style, normalize_actions=True, reward_scale=REWARD_SCALE,
                                   collision_penalty=a.collision_penalty)  # noqa: E731
    env = make_vec_env(make, n_envs=1, seed=a.seed)
    model = PPO("MlpPolicy", env, n_steps=a.n_steps, batch_size=batch_size, learning_rate=3e-4, gamma=0.98, seed=a.seed, verbose=0, device="cpu")
    log_dir = Path(f"{a.out}_log")
    model.set_logger(configure(str(log_dir), sb3_log_formats()))
    t0 = time.perf_counter()
    total = -(-a.steps // a.n_steps) * a.n_steps  # PPO collects whole rollouts of n_steps
    model.learn(total_timesteps=a.steps, callback=make_progress_callback(total))
    print(f"trained {model.num_timesteps} env steps (asked {a.steps}; PPO takes whole rollouts of {a.n_steps}) in {time.perf_counter() - t0:.0f} s", flush=True)
    model.save(a.out)
    model.logger.close()  # flushes and closes progress.csv (and the TensorBoard writer)
    curve = plot_curve(log_dir)
    print(f"saved {a.out}.zip; log {log_dir / 'progress.csv'}" + (f", curve {curve}" if curve else ""), flush=True)
    report(SB3Policy(f"{a.out}.zip"), a.style, a.eval_seeds, out_json=Path(f"{a.out}_eval.json"))


if __name__ == "__main__":
    main()
