"""Behaviour cloning of the built-in style followers into one small policy per style (the shipped
``stackelberg_env/integrations/pretrained/<style>.pt``).

    pip install torch==2.13.0 && pip install -e .
    python examples/train_pretrained.py --seed 0            # the shipped weights: see training.json

Data: random scenes of 2-4 lanes and 3-10 vehicles with training seeds 0 .. scenes-1 (the held-out
evaluation of ``examples/evaluate_pretrained.py`` uses seeds from 2**31 - 1 upwards). V1 has the
style being cloned, the others their drawn styles; every follower of that style is recorded each
cycle: its observation (the default 38 floats), the built-in style model's best response eq. (22)
(a value of the grid Phi^2, before the safety rule) and the acceleration it applied (after the
rule). DAgger rounds (``--dagger``): V1 is then driven by the current learned policy, the other
followers and the host as usual, and the states it visits are labelled with the built-in's
response, so the policy also learns to recover from its own mistakes.

Network: observation / typical ranges (:func:`stackelberg_env.integrations.rllib.default_layout_scale`),
clipped to [-1, 1], hidden tanh layers (``--hidden``), then

* ``--head grid`` (default): one logit per grid acceleration, cross-entropy on the index of the
  built-in's best response (the built-in picks from that grid, so the classifier can match it
  exactly); with ``--shield`` (default) the policy then applies the safety rule on what the
  observation shows (:func:`stackelberg_env.integrations.pretrained.observed_safety_cap`), as the
  built-in applies it on the world.
* ``--head regression``: a tanh output mapped onto [follower_accel_min, follower_accel_max], mean
  squared error on the applied acceleration (the first shipped policies).

Adam, CPU, one torch thread. Written: ``<style>.pt`` (a state dict of tensors, read back with
``torch.load(weights_only=True)``) and ``training.json`` (command, seed, data sizes, time,
hardware) of this run.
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
from stackelberg_env.integrations.pretrained import OUT_DIR, STYLES, PretrainedFollower, network_state
from stackelberg_env.strict_json import write_json
from planners.params import GameConfig

LANES, VEHICLES = (2, 4), (3, 10)


class ResponseLabels:
    """The built-in style model's best response (before the safety cap) of a follower, computed once
    per cycle for every follower (the model's ``responses``) and read for each."""

    def __init__(self, driver: FollowerDriver) -> None:
        self.driver, self._key, self._values = driver, None, {}

    def __call__(self, agent: str) -> float:
        env = self.driver.env
        key = (env.world, env.committed)
        if self._key is None or self._key[0] is not key[0] or self._key[1] != key[1]:
            self._key, self._values = key, self.driver.builtin(agent).responses(env.world, env.committed)
        return float(self._values[env.index_of(agent)])


def collect(style: str, seeds: "range | list[int]", learned: "PretrainedFollower | None" = None, max_steps: "int | None" = None) -> dict[str, np.ndarray]:
    """{"obs" (n, 38), "response" (n,), "applied" (n,)} of every follower of ``style`` on the scenes
    of ``seeds``: observation, built-in best response, built-in applied acceleration; with
    ``learned``, V1 is driven by it (DAgger) and still labelled; ``max_steps``: cycles per scene
    (None: the scene's duration)."""
    xs, rs, ys = [], [], []
    for seed in seeds:
        raw = raw_env("random", random_lanes=LANES, random_vehicles=VEHICLES, styles={"V1": style}, max_steps=max_steps)
        env = StackelbergWrapper(raw)
        env.reset(seed=int(seed))
        driver = FollowerDriver(raw)
        labels = ResponseLabels(driver)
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
                rs.append(labels(agent))
                ys.append(float(np.asarray(action).reshape(-1)[0]))
                if learned is not None and names[j] == "V1":
                    action = learned(obs)
            env.step(action)
    return {"obs": np.asarray(xs, dtype=np.float32), "response": np.asarray(rs, dtype=np.float64), "applied": np.asarray(ys, dtype=np.float32)}


def grid_index(values: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Index of the grid value nearest to each value (the responses are grid values)."""
    return np.abs(np.asarray(values).reshape(-1, 1) - grid.reshape(1, -1)).argmin(axis=1)


def fit(data: dict, a: argparse.Namespace, seed: int, init: "dict | None" = None) -> dict:
    """Train the network on ``data``; returns its state dict (tensors, with ``grid`` / ``shield``)."""
    import torch

    torch.manual_seed(seed)
    grid = GameConfig().follower_grid() if a.head == "grid" else None
    net = PretrainedFollower.torch_network(tuple(a.hidden), 1 if grid is None else len(grid))
    if init is not None:
        net.load_state_dict({k: v for k, v in init.items() if k not in ("grid", "shield")})
    feats = torch.from_numpy(PretrainedFollower.features(data["obs"]))
    if grid is None:
        target = torch.from_numpy(PretrainedFollower.unit_action(data["applied"])).reshape(-1, 1)
        loss_of = lambda out, t: torch.mean((torch.tanh(out) - t) ** 2)  # noqa: E731
    else:
        target = torch.from_numpy(grid_index(data["response"], grid))
        loss_of = torch.nn.functional.cross_entropy
    # samples in which the host engages the follower (observation entry 34) weigh engaged_weight times more
    weight = torch.from_numpy(np.where(data["obs"][:, 34] > 0.5, a.engaged_weight, 1.0).astype(np.float32))
    opt = torch.optim.Adam(net.parameters(), lr=a.lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=a.epochs) if a.lr_schedule == "cosine" else None
    gen = torch.Generator().manual_seed(seed)
    for _ in range(a.epochs):
        order = torch.randperm(len(feats), generator=gen)
        for k in range(0, len(order), 256):
            idx = order[k : k + 256]
            out = net(feats[idx])
            loss = loss_of(out, target[idx]) if a.engaged_weight == 1.0 else _weighted(loss_of, out, target[idx], weight[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
        if sched is not None:
            sched.step()
    with torch.no_grad():
        out = net(feats)
        score = float(loss_of(out, target)) if grid is None else float((out.argmax(dim=1) == target).float().mean())
    print(f"  fit on {len(feats)} samples: {'unit-action MSE' if grid is None else 'grid accuracy'} {score:.5f}", flush=True)
    state = {k: v.detach().clone() for k, v in net.state_dict().items()}
    if grid is not None:
        state["grid"] = torch.tensor(grid, dtype=torch.float64)
    state["shield"] = torch.tensor([1.0 if a.shield else 0.0])
    return state


def _weighted(loss_of, out, target, weight):
    """The weighted mean of the per-sample losses: cross-entropy over the grid, or the squared error
    of the tanh output (regression)."""
    import torch

    if loss_of is torch.nn.functional.cross_entropy:
        per = loss_of(out, target, reduction="none")
    else:
        per = ((torch.tanh(out) - target) ** 2).reshape(-1)
    return torch.sum(per * weight) / torch.sum(weight)


def merged(a: dict, b: dict) -> dict:
    return {k: np.concatenate([a[k], b[k]]) for k in a}


def train_style(style: str, a: argparse.Namespace) -> dict:
    t0 = time.perf_counter()
    data = collect(style, range(a.scenes), max_steps=a.max_steps)
    print(f"{style}: {len(data['obs'])} samples from {a.scenes} scenes ({time.perf_counter() - t0:.0f} s)", flush=True)
    state = fit(data, a, a.seed)
    for r in range(a.dagger):
        policy = PretrainedFollower.from_state(style, network_state(state))
        seeds = range(a.scenes + r * a.dagger_scenes, a.scenes + (r + 1) * a.dagger_scenes)
        more = collect(style, seeds, learned=policy, max_steps=a.max_steps)
        data = merged(data, more)
        print(f"{style}: DAgger round {r + 1}: +{len(more['obs'])} samples ({time.perf_counter() - t0:.0f} s)", flush=True)
        state = fit(data, a, a.seed + r + 1, init=state)
    import torch

    torch.save(state, Path(a.out) / f"{style}.pt")
    return {"samples": int(len(data["obs"])), "seconds": round(time.perf_counter() - t0, 1)}


def parse(argv: "list[str] | None" = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--scenes", type=int, default=120, help="training scenes (seeds 0 .. scenes-1)")
    p.add_argument("--dagger", type=int, default=2, help="DAgger rounds")
    p.add_argument("--dagger-scenes", type=int, default=40, help="scenes per DAgger round (seeds after the training ones)")
    p.add_argument("--epochs", type=int, default=30)
    p.add_argument("--lr", type=float, default=2e-3, help="Adam's learning rate")
    p.add_argument("--lr-schedule", choices=["cosine", "constant"], default="cosine", help="cosine decay of the learning rate over the epochs, or constant")
    p.add_argument("--hidden", type=int, nargs="+", default=[128, 128], help="hidden layer sizes")
    p.add_argument("--head", choices=["grid", "regression"], default="grid")
    p.add_argument("--engaged-weight", type=float, default=1.0, help="loss weight of the samples in which the host engages the follower (default 1)")
    p.add_argument("--shield", action=argparse.BooleanOptionalAction, default=True, help="apply the safety rule on the observation (default on)")
    p.add_argument("--styles", nargs="+", default=list(STYLES), choices=list(STYLES))
    p.add_argument("--max-steps", type=int, default=None, help="cycles per scene (default: the scene's duration; small values for quick tests)")
    p.add_argument("--out", default=str(OUT_DIR))
    a = p.parse_args(argv)
    if a.max_steps is not None and a.max_steps < 1:
        p.error(f"--max-steps must be an integer >= 1, got {a.max_steps}")
    for name in ("scenes", "epochs"):
        if getattr(a, name) < 1:
            p.error(f"--{name} must be an integer >= 1, got {getattr(a, name)}")
    if a.dagger < 0 or a.dagger_scenes < 1:
        p.error(f"--dagger must be >= 0 and --dagger-scenes >= 1, got {a.dagger} and {a.dagger_scenes}")
    if not a.engaged_weight > 0:
        p.error(f"--engaged-weight must be > 0, got {a.engaged_weight}")
    if not a.lr > 0 or any(h < 1 for h in a.hidden):
        p.error(f"--lr must be > 0 and every --hidden size >= 1, got {a.lr} and {a.hidden}")
    return a


def main(argv: "list[str] | None" = None) -> None:
    a = parse(argv)
    import torch

    torch.set_num_threads(1)
    Path(a.out).mkdir(parents=True, exist_ok=True)
    runs = {style: train_style(style, a) for style in a.styles}
    meta = {
        "command": "python examples/train_pretrained.py " + " ".join(sys.argv[1:] if argv is None else argv),
        "seed": a.seed, "training_scene_seeds": [0, a.scenes + a.dagger * a.dagger_scenes - 1],
        "scenes": {"random_lanes": list(LANES), "random_vehicles": list(VEHICLES)},
        "network": {"hidden": list(a.hidden), "activation": "tanh", "head": a.head, "shield": a.shield, "engaged_weight": a.engaged_weight, "epochs": a.epochs, "lr": a.lr, "lr_schedule": a.lr_schedule},
        "runs": runs, "hardware": {"machine": platform.machine(), "processor": platform.processor() or platform.machine(), "cpus": os.cpu_count(), "torch_threads": 1},
        "torch": torch.__version__,
    }
    from stackelberg_env.provenance import provenance

    prov = provenance(scenario=meta["scenes"], seeds={"torch_seed": a.seed, "training_scene_seeds": meta["training_scene_seeds"]})
    write_json(Path(a.out) / "training.json", meta, producer="examples/train_pretrained.py", provenance=prov)
    print(f"wrote {', '.join(f'{s}.pt' for s in a.styles)} and training.json to {a.out}")


if __name__ == "__main__":
    main()
