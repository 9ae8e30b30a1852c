"""Behaviour cloning of the built-in style followers into one small policy per style (the shipped
``stackelberg_env/integrations/pretrained/<style>.pt``).

    pip install torch==2.13.0 && pip install -e .
    python examples/train_pretrained.py --seed 0 --scenes 120 --dagger 4 --dagger-scenes 40 --epochs 30 --styles aggressive
    python examples/train_pretrained.py --seed 0 --scenes 120 --dagger 2 --dagger-scenes 40 --epochs 30 --styles normal cautious

(the shipped weights: see ``training.json`` next to them and docs/training.md for why the rounds differ).

Data: random scenes of 2-4 lanes and 3-10 vehicles with training seeds 0 .. scenes-1 (the held-out
evaluation of ``examples/evaluate_pretrained.py`` uses seeds from 2**31 - 1 upwards). V1 has the
style being cloned, the others their drawn styles; every follower of that style is recorded each
cycle: its observation (the default 38 floats) and the acceleration the built-in style model
applies. DAgger rounds (``--dagger``): V1 is then driven by the current learned policy, the other
followers and the host as usual, and the states it visits are labelled with the built-in action, so
the policy also learns to recover from its own mistakes.

Network: observation / typical ranges (:func:`stackelberg_env.integrations.rllib.default_layout_scale`),
clipped to [-1, 1], then 2 hidden layers of 64 tanh units and a tanh output mapped onto
[follower_accel_min, follower_accel_max]; mean squared error on the acceleration, Adam, CPU.
Written: ``<style>.pt`` (a state dict of tensors, read back with ``torch.load(weights_only=True)``)
and ``training.json`` (command, seed, data sizes, time, hardware) of this run.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from stackelberg_env.envs.aec import raw_env
from stackelberg_env.envs.driving import FollowerDriver
from stackelberg_env.envs.host_wrapper import StackelbergWrapper
from stackelberg_env.integrations.pretrained import HIDDEN, OUT_DIR, STYLES, PretrainedFollower, network_state
from stackelberg_env.strict_json import write_json

LANES, VEHICLES = (2, 4), (3, 10)


def collect(style: str, seeds: "range | list[int]", learned: "PretrainedFollower | None" = None) -> tuple[np.ndarray, np.ndarray]:
    """(observations (n, 38), built-in accelerations (n,)) of every follower of ``style`` on the
    scenes of ``seeds``; with ``learned``, V1 is driven by it (DAgger) and still labelled."""
    xs, ys = [], []
    for seed in seeds:
        raw = raw_env("random", random_lanes=LANES, random_vehicles=VEHICLES, styles={"V1": style})
        env = StackelbergWrapper(raw)
        env.reset(seed=int(seed))
        driver = FollowerDriver(raw)
        names = [v.name for v in raw.scenario.vehicles]
        while env.agents:
            agent = env.agent_selection
            if env.terminations[agent] or env.truncations[agent]:
                env.step(None)
                continue
            action = driver.action(agent)
            j = raw.possible_agents.index(agent)
            if raw.scenario.vehicles[j].driving_style.name == style:
                obs = raw.observe(agent)
                xs.append(obs)
                ys.append(float(np.asarray(action).reshape(-1)[0]))
                if learned is not None and names[j] == "V1":
                    action = learned(obs)
            env.step(action)
    return np.asarray(xs, dtype=np.float32), np.asarray(ys, dtype=np.float32)


def fit(x: np.ndarray, y: np.ndarray, seed: int, epochs: int, init: "dict | None" = None) -> dict:
    """Train the network on (x, y); returns its state dict (tensors)."""
    import torch

    torch.manual_seed(seed)
    net = PretrainedFollower.torch_network()
    if init is not None:
        net.load_state_dict(init)
    feats = torch.from_numpy(PretrainedFollower.features(x))
    target = torch.from_numpy(PretrainedFollower.unit_action(y)).reshape(-1, 1)
    opt = torch.optim.Adam(net.parameters(), lr=2e-3)
    gen = torch.Generator().manual_seed(seed)
    for epoch in range(epochs):
        order = torch.randperm(len(feats), generator=gen)
        for k in range(0, len(order), 256):
            idx = order[k : k + 256]
            loss = torch.mean((torch.tanh(net(feats[idx])) - target[idx]) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
    with torch.no_grad():
        mse = float(torch.mean((torch.tanh(net(feats)) - target) ** 2))
    print(f"  fit on {len(x)} samples: unit-action MSE {mse:.5f}", flush=True)
    return {k: v.detach().clone() for k, v in net.state_dict().items()}


def train_style(style: str, a: argparse.Namespace) -> dict:
    t0 = time.perf_counter()
    x, y = collect(style, range(a.scenes))
    print(f"{style}: {len(x)} samples from {a.scenes} scenes ({time.perf_counter() - t0:.0f} s)", flush=True)
    state = fit(x, y, a.seed, a.epochs)
    for r in range(a.dagger):
        policy = PretrainedFollower.from_state(style, network_state(state))
        seeds = range(a.scenes + r * a.dagger_scenes, a.scenes + (r + 1) * a.dagger_scenes)
        dx, dy = collect(style, seeds, learned=policy)
        x, y = np.concatenate([x, dx]), np.concatenate([y, dy])
        print(f"{style}: DAgger round {r + 1}: +{len(dx)} samples ({time.perf_counter() - t0:.0f} s)", flush=True)
        state = fit(x, y, a.seed + r + 1, a.epochs, init=state)
    import torch

    torch.save(state, Path(a.out) / f"{style}.pt")
    return {"samples": int(len(x)), "seconds": round(time.perf_counter() - t0, 1)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--scenes", type=int, default=120, help="training scenes (seeds 0 .. scenes-1)")
    p.add_argument("--dagger", type=int, default=4, help="DAgger rounds")
    p.add_argument("--dagger-scenes", type=int, default=40, help="scenes per DAgger round (seeds after the training ones)")
    p.add_argument("--epochs", type=int, default=30)
    p.add_argument("--styles", nargs="+", default=list(STYLES), choices=list(STYLES))
    p.add_argument("--out", default=str(OUT_DIR))
    a = p.parse_args()
    for name in ("scenes", "epochs"):
        if getattr(a, name) < 1:
            p.error(f"--{name} must be an integer >= 1, got {getattr(a, name)}")
    if a.dagger < 0 or a.dagger_scenes < 1:
        p.error("--dagger must be >= 0 and --dagger-scenes >= 1")
    import torch

    torch.set_num_threads(1)
    Path(a.out).mkdir(parents=True, exist_ok=True)
    runs = {style: train_style(style, a) for style in a.styles}
    meta = {
        "command": "python examples/train_pretrained.py " + " ".join(sys.argv[1:]),
        "seed": a.seed, "training_scene_seeds": [0, a.scenes + a.dagger * a.dagger_scenes - 1],
        "scenes": {"random_lanes": list(LANES), "random_vehicles": list(VEHICLES)}, "network": {"hidden": list(HIDDEN), "activation": "tanh"},
        "runs": runs, "hardware": {"machine": platform.machine(), "processor": platform.processor() or platform.machine(), "cpus": os.cpu_count(), "torch_threads": 1},
        "torch": torch.__version__,
    }
    write_json(Path(a.out) / "training.json", meta, producer="examples/train_pretrained.py")
    print(f"wrote {', '.join(f'{s}.pt' for s in a.styles)} and training.json to {a.out}")


if __name__ == "__main__":
    main()
