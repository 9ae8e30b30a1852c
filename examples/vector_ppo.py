"""PPO (Stable-Baselines3) on the batched single-follower view of the vector env (issue 27).

    python examples/vector_ppo.py --envs 64 --timesteps 200000 --out out/vector_ppo

One follower (``--follower``, default V1) of K random scenes learns its acceleration; the other
followers are the built-in style drivers and the host is scripted (holds speed and lane) unless
``--host stackelberg`` (slower: one MPC per scene and cycle). The env is
:class:`stackelberg_env.vector.gym.FollowerVectorEnv` (a ``gymnasium.vector.VectorEnv``, SAME_STEP
autoreset) behind :class:`~stackelberg_env.vector.gym.SB3VecEnv`. Prints the agent-steps per
second of the training and the mean reward per step before and after; ``--out`` saves the model
(``model.zip``) and a strict JSON summary with provenance.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np


def mean_step_reward(env, policy, steps: int, seed: int) -> float:
    """Mean reward per sub-env step of ``policy(obs) -> actions`` over ``steps`` vector steps."""
    obs, _ = env.reset(seed=seed)
    total = 0.0
    for _ in range(steps):
        obs, reward, _, _, _ = env.step(policy(obs))
        total += float(reward.mean())
    return total / steps


def main(argv: "list[str] | None" = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--envs", type=int, default=64, help="scenes stepped together (default 64)")
    p.add_argument("--timesteps", type=int, default=200_000, help="PPO's total agent steps (default 200000)")
    p.add_argument("--n-steps", type=int, default=64, help="PPO rollout length per scene (default 64)")
    p.add_argument("--follower", default="V1")
    p.add_argument("--host", default="scripted", help="host model: scripted (default) or a registered one")
    p.add_argument("--vehicles", type=int, default=8, help="vehicles per random scene (default 8)")
    p.add_argument("--eval-steps", type=int, default=50, help="vector steps of the before / after evaluation")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default=None, help="folder for model.zip and summary.json")
    a = p.parse_args(argv)
    from stable_baselines3 import PPO

    from stackelberg_env.vector.gym import FollowerVectorEnv, SB3VecEnv

    env = FollowerVectorEnv(a.envs, "random", follower=a.follower, host_model=a.host, random_vehicles=a.vehicles, normalize_actions=True, reward_scale=0.01)
    model = PPO("MlpPolicy", SB3VecEnv(env), n_steps=a.n_steps, batch_size=min(256, a.envs * a.n_steps), n_epochs=4, seed=a.seed, verbose=0)
    act = lambda obs: model.predict(obs, deterministic=True)[0]  # noqa: E731
    before = mean_step_reward(env, act, a.eval_steps, a.seed + 10_000)
    start = time.perf_counter()
    model.learn(a.timesteps)
    wall = time.perf_counter() - start
    after = mean_step_reward(env, act, a.eval_steps, a.seed + 10_000)
    summary = {"envs": a.envs, "timesteps": int(model.num_timesteps), "train_agent_steps_per_s": model.num_timesteps / wall,
               "mean_step_reward_before": before, "mean_step_reward_after": after}
    print(f"PPO on {a.envs} scenes: {model.num_timesteps} agent steps in {wall:.1f} s ({summary['train_agent_steps_per_s']:.0f}/s); "
          f"mean reward per step {before:.4f} before, {after:.4f} after")
    if a.out:
        from stackelberg_env.provenance import provenance
        from stackelberg_env.strict_json import write_json

        out = Path(a.out)
        out.mkdir(parents=True, exist_ok=True)
        model.save(out / "model.zip")
        record = {k: v for k, v in summary.items() if k != "train_agent_steps_per_s"}  # research output: no timings
        write_json(out / "summary.json", record, producer="examples/vector_ppo.py", provenance=provenance(scenario="random", seeds={"seed": a.seed}))
    return summary


if __name__ == "__main__":
    np.set_printoptions(precision=4)
    main()
