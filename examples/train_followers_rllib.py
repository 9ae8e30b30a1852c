"""Train all followers together with multi-agent PPO on Ray RLlib, then evaluate on held-out scenes.

    pip install torch==2.13.0 && pip install -e ".[rllib]"
    python examples/train_followers_rllib.py --out out/followers_rllib
    stackelberg-sim run random --follower V2=rllib:out/followers_rllib/checkpoint@aggressive

The same script runs on a laptop or on a Ray cluster (``--address auto``, ``--env-runners N``).

Training: one policy shared by every follower (parameter sharing), on random scenes of 2-4 lanes
and 3-10 vehicles drawn anew every episode; each follower's input carries its own style's Table II
weights and its reward is its own style-weighted eq. (20) cost (see
:mod:`stackelberg_env.integrations.rllib` for why one conditioned policy and not one per style).
The host is the built-in Stackelberg planner. The reward is the env's, with its default crash cost
(``collision_cost="bound"``: a crash costs at least what the rest of the episode could have cost,
docs/training.md), scaled; the example adds no penalty of its own (``make_rllib_env``'s
``collision_penalty``, -2000 by default, which this example added until issue 28, is set to
``--collision-penalty``, default 0). Checkpoints go to ``OUT/checkpoint`` (RLlib's
format plus ``stackelberg_policy.json``), the learning curve to ``OUT/progress.csv`` (rewritten
after every iteration) and ``OUT/learning_curve.png``, and TensorBoard events to ``OUT/tb``
(``tensorboard --logdir OUT/tb``; written with tensorboardX, part of the ``rllib`` extra).
Small runs work: ``--env-steps 200 --train-batch 200`` is one iteration of 200 steps; the SGD
minibatch is derived from the batch (:func:`stackelberg_env.integrations.rllib.minibatch_size`)
unless ``--minibatch`` says otherwise.

Evaluation: ``--eval-seeds`` held-out scenes (seeds from 2**31 - 1 upwards, which the training
scenes' generator never draws: it draws seeds below 2**31 - 1), each run twice with
:func:`stackelberg_env.run_episode`: every follower played by the learned policy (as its own
style; the host anticipates it through the policy, as it would any plugged-in follower), and
every follower played by the built-in style model. Reported for each: the collision rate (share
of episodes with any collision), the followers' own return (the env's reward, summed over an
episode and averaged over followers; the env's default crash cost included, no training penalty), and the host's lane-change success
rate (share of the episodes in which the host announced a change that end with a settled change
and no collision). ``OUT/eval.json`` holds the numbers (deterministic; no timings).
"""

from __future__ import annotations

import argparse
import csv
import logging
import sys
import time
from pathlib import Path

import numpy as np

from stackelberg_env.strict_json import write_json

from stackelberg_env.rollout.episode import run_episode

sys.path.insert(0, str(Path(__file__).resolve().parent))
from heldout_common import HELD_OUT_BASE, LANES, VEHICLES, change_success, episode_row, held_out_scene, plot_learning_curve, summarize  # noqa: E402


def evaluate(policy, n_seeds: int, progress: bool = True) -> dict:
    """Learned vs built-in followers on ``n_seeds`` held-out random scenes (:mod:`heldout_common`)."""
    rows = {"learned": [], "built-in": []}
    for k in range(n_seeds):
        scene, seed = held_out_scene(k)
        plugged = {v.name: policy.with_style(v.style) for v in scene.vehicles[1:]}
        rows["learned"].append(episode_row(run_episode(scene, follower_policies=plugged, seed=seed)))
        rows["built-in"].append(episode_row(run_episode(scene, seed=seed)))
        if progress and (k + 1) % 10 == 0:
            print(f"  evaluated {k + 1}/{n_seeds} scenes", flush=True)
    return {name: summarize(r) for name, r in rows.items()} | {"per_episode": rows}


def print_table(result: dict) -> None:
    head = f"{'followers':10} {'episodes':>8} {'collision rate':>14} {'return mean':>12} {'return median':>13} {'host change ok':>14}"
    print(head)
    print("-" * len(head))
    for name in ("learned", "built-in"):
        r = result[name]
        print(f"{name:10} {r['episodes']:8d} {r['collision_rate']:14.2f} {r['return_mean']:12.1f} {r['return_median']:13.1f} {change_success(r):>14}")


def write_csv(rows: list[dict], out: Path) -> None:
    with open(out / "progress.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def tensorboard_writer(out: Path):
    """A tensorboardX SummaryWriter on ``OUT/tb``, or None (with a note) without tensorboardX."""
    try:
        from tensorboardX import SummaryWriter
    except ImportError:
        print("tensorboardX is not installed: no TensorBoard events (the CSV log is written)", flush=True)
        return None
    return SummaryWriter(str(out / "tb"))


def write_curve(rows: list[dict], out: Path) -> None:
    write_csv(rows, out)
    plot_learning_curve([r["env_steps"] for r in rows], [r["follower_return_mean"] for r in rows], "env steps (cycles)",
                        "mean follower return (scaled)", "multi-agent PPO, shared follower policy", out / "learning_curve.png")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="out/followers_rllib")
    p.add_argument("--env-steps", type=int, default=24000, help="training budget in env steps (cycles; every follower acts each cycle)")
    p.add_argument("--train-batch", type=int, default=2000, help="env steps per PPO iteration")
    p.add_argument("--minibatch", type=int, default=None, help="SGD minibatch, in [1, train-batch] (default: min(256, train-batch // 4))")
    p.add_argument("--eval-seeds", type=int, default=50)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--env-runners", type=int, default=0, help="0: sample in the driver (best on 2 CPUs); N: N Ray workers")
    p.add_argument("--address", default=None, help="Ray cluster address (default: start a local Ray with --cpus)")
    p.add_argument("--cpus", type=int, default=2)
    p.add_argument("--eval-only", metavar="CHECKPOINT_DIR", help="skip training, evaluate a saved checkpoint")
    p.add_argument("--collision-penalty", type=float, default=0.0, help="extra reward (<= 0) on a crash, ON TOP of the env's default crash cost (default 0: none)")
    a = p.parse_args()
    from stackelberg_env.integrations.rllib import minibatch_size

    try:
        minibatch = minibatch_size(a.train_batch, a.minibatch)
    except ValueError as exc:
        p.error(str(exc))
    if a.env_steps < 1:
        p.error(f"--env-steps must be an integer >= 1, got {a.env_steps}")
    if not (np.isfinite(a.collision_penalty) and a.collision_penalty <= 0):
        p.error(f"--collision-penalty must be a finite number <= 0, got {a.collision_penalty}")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)

    from stackelberg_env.integrations.rllib import RLlibFollowerPolicy, make_rllib_env, ppo_config, write_policy_meta

    if a.eval_only:
        checkpoint = Path(a.eval_only)
    else:
        import ray

        logging.getLogger("ray").setLevel(logging.ERROR)
        if a.address:
            ray.init(address=a.address, logging_level=logging.ERROR)
        else:
            ray.init(num_cpus=a.cpus, include_dashboard=False, logging_level=logging.ERROR)
        # the env's default crash cost only: make_rllib_env's collision_penalty (default -2000, on top of it) is off
        env_config = {"random_lanes": LANES, "random_vehicles": VEHICLES, "collision_penalty": a.collision_penalty}
        algo = ppo_config(env_config, seed=a.seed, train_batch=a.train_batch, minibatch=minibatch, env_runners=a.env_runners).build_algo()
        tb = tensorboard_writer(out)
        iterations = max(1, -(-a.env_steps // a.train_batch))
        print(f"training {iterations} PPO iterations of {a.train_batch} env steps", flush=True)
        curve, t0, steps = [], time.perf_counter(), 0
        for i in range(1, iterations + 1):
            result = algo.train()
            er = result.get("env_runners", {})
            steps = int(result.get("num_env_steps_sampled_lifetime", er.get("num_env_steps_sampled_lifetime", 0)))
            per_agent = [float(v) for v in er.get("agent_episode_returns_mean", {}).values()]
            ret = float(np.mean(per_agent)) if per_agent else float("nan")  # mean over agent ids of their mean episode return
            summed = float(er.get("module_episode_returns_mean", {}).get("follower", float("nan")))  # all followers of an episode
            curve.append({"iteration": i, "env_steps": steps, "follower_return_mean": ret, "episode_return_all_followers": summed, "episode_len_mean": float(er.get("episode_len_mean", float("nan")))})
            write_csv(curve, out)
            if tb is not None:
                for key in ("follower_return_mean", "episode_return_all_followers", "episode_len_mean"):
                    tb.add_scalar(f"train/{key}", curve[-1][key], steps)
            print(f"iter {i:3d}/{iterations}  env steps {steps:7d}  return per follower {ret:8.2f}  all followers {summed:8.2f}  elapsed {time.perf_counter() - t0:5.0f} s", flush=True)
        checkpoint = out / "checkpoint"
        algo.save_to_path(str(checkpoint.resolve()))
        probe = make_rllib_env(env_config).par_env
        space = probe.env.action_space(probe.possible_agents[0])
        write_policy_meta(checkpoint, probe.obs_scale, float(space.low[0]), float(space.high[0]), {"env_config": {k: list(v) if isinstance(v, tuple) else v for k, v in env_config.items()}, "env_steps": steps})
        write_curve(curve, out)
        if tb is not None:
            tb.close()
        algo.stop()
        ray.shutdown()
        print(f"trained {steps} env steps in {time.perf_counter() - t0:.0f} s; checkpoint {checkpoint}, curve {out / 'learning_curve.png'}", flush=True)

    policy = RLlibFollowerPolicy(checkpoint)
    print(f"evaluating on {a.eval_seeds} held-out random scenes (seeds {HELD_OUT_BASE}..)", flush=True)
    result = evaluate(policy, a.eval_seeds)
    write_json(out / "eval.json", result, producer="examples/train_followers_rllib.py")
    print_table(result)
    learned, builtin = result["learned"], result["built-in"]
    target = learned["collision_rate"] <= builtin["collision_rate"] and learned["return_mean"] >= builtin["return_mean"]
    print(f"generalization target (no more collisions, at least the return of the built-in followers): {'reached' if target else 'not reached'}")


if __name__ == "__main__":
    main()
