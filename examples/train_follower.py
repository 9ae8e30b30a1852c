"""Train a follower with PPO (Stable-Baselines3) against the Stackelberg host, then compare.

    pip install torch==2.13.0 && pip install -e ".[rl]"
    python examples/train_follower.py --style aggressive --steps 30000 --out out/follower

The follower (V2 of Case 1, also used on random scenes) is rewarded with the negative of
its eq. (20) cost under the chosen style's Table II weights. After training, the model is
saved (``OUT.zip``) and evaluated: the host's decisions and outcomes against the learned
follower vs against the built-in style follower of the same style, on Case 1 and on
random scenarios, printed as a table.  Load it later with
``stackelberg-sim run case1 --follower V2=OUT.zip``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from stackelberg_env.rollout.episode import run_episode
from stackelberg_env.envs.gym_follower import FollowerEnv
from stackelberg_env.rollout.metrics import lane_changes, min_gap_and_ttc
from stackelberg_env.integrations.sb3 import SB3Policy
from stackelberg_env.scenarios import case1, random_scenario, with_styles


def make_progress_callback(total: int):
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm import tqdm

    class Progress(BaseCallback):
        def _on_training_start(self) -> None:
            self.bar = tqdm(total=total, desc="training PPO", unit="step")

        def _on_step(self) -> bool:
            self.bar.update(1)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    return Progress()


def scenes(style: str, n_random: int):
    out = [("case1", with_styles(case1(), {"V2": style}))]
    for seed in range(n_random):
        sc = random_scenario(1000 + seed, n_lanes=2, n_vehicles=3, duration_s=15.0)
        out.append((f"random_{1000 + seed}", with_styles(sc, {"V2": style})))
    return out


def evaluate(policy, style: str, n_random: int) -> list[dict]:
    rows = []
    for name, sc in scenes(style, n_random):
        for label, followers in (("built-in", None), ("learned", {"V2": policy})):
            tr = run_episode(sc, follower_policies=followers)
            j = tr.names.index("V2")
            ch = lane_changes(tr)
            gap, _ = min_gap_and_ttc(tr)
            announce = [k for k, it in enumerate(tr.intention) if it]
            a_when_announced = float(np.nanmean(tr.a_x[announce, j])) if announce else float("nan")
            rows.append(
                {
                    "scene": name, "V2": label, "host_changes": len(ch), "first_change_s": ch[0].t_start if ch else float("nan"),
                    "final_lane": int(tr.host_lane[-1]), "collision": tr.collision, "min_gap_m": gap,
                    "V2_return": float(np.nansum(tr.rewards[:, j])), "V2_a_when_announced": a_when_announced,
                }
            )
    return rows


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--style", default="aggressive", choices=["aggressive", "normal", "cautious"])
    p.add_argument("--steps", type=int, default=30000)
    p.add_argument("--out", default="out/follower_aggressive")
    p.add_argument("--random-scenes", type=int, default=4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--eval-only", metavar="MODEL_ZIP", help="skip training, evaluate a saved model")
    a = p.parse_args()
    if a.eval_only:
        report(SB3Policy(a.eval_only), a.style, a.random_scenes)
        return

    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    env = make_vec_env(lambda: FollowerEnv("case1", "V2", reward_style=a.style, normalize_actions=True, reward_scale=0.01), n_envs=1, seed=a.seed)
    model = PPO("MlpPolicy", env, n_steps=1024, batch_size=128, learning_rate=3e-4, gamma=0.98, seed=a.seed, verbose=0, device="cpu")
    t0 = time.perf_counter()
    total = -(-a.steps // 1024) * 1024  # PPO collects whole rollouts of n_steps
    model.learn(total_timesteps=a.steps, callback=make_progress_callback(total))
    print(f"trained {a.steps} steps in {time.perf_counter() - t0:.0f} s")
    model.save(a.out)
    print(f"saved {a.out}.zip")

    report(SB3Policy(f"{a.out}.zip"), a.style, a.random_scenes)


def report(policy, style: str, n_random: int) -> None:
    rows = evaluate(policy, style, n_random)
    head = f"{'scene':12} {'V2':9} {'host chg':>8} {'first s':>7} {'final':>5} {'coll':>5} {'gap m':>6} {'V2 return':>10} {'V2 a|announce':>13}"
    print(head)
    print("-" * len(head))
    for r in rows:
        print(
            f"{r['scene']:12} {r['V2']:9} {r['host_changes']:8d} {r['first_change_s']:7.1f} {r['final_lane']:5d} {str(r['collision']):>5} {r['min_gap_m']:6.1f} {r['V2_return']:10.1f} {r['V2_a_when_announced']:13.2f}"
        )


if __name__ == "__main__":
    main()
