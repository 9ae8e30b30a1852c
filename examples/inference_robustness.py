"""Style inference against followers that are not the host's model (issue 28, part 3).

    python examples/inference_robustness.py                          # 60 scenes, every kind
    python examples/inference_robustness.py --scenes 5 --kinds idm --out out/robust.json

The inferring host (:class:`stackelberg_env.agents.host.belief.BeliefStackelbergPlanner`) predicts
each follower with the three style models and updates its posterior with a Gaussian likelihood of
the applied acceleration (docs/inference.md). Against the built-in style followers the true style's
prediction is the applied acceleration exactly. Here every follower of the scene is instead one of
these kinds, each with a nominal style (the style the scene draws for it):

* ``pretrained``: the shipped learned follower of its nominal style
  (:func:`stackelberg_env.integrations.pretrained.follower`), cloned from the style model;
* ``idm``: IDM car following (``follower_model="idm"``), which has no style at all: its nominal
  style is only what a host told the styles would assume;
* ``noisy``: the built-in style follower plus Gaussian action noise (``--noise``, default
  0.3 m/s^2, about half a step of the grid Phi^2), drawn from a generator seeded by (scene, vehicle,
  cycle) so that every run is the same; the safety rule is applied after the noise.

Two hosts per scene: the ``oracle``, told the nominal styles (it predicts with those style models,
not with the followers' own policies: ``anticipate=False``), and the ``inferring`` host. Reported per
kind, for every follower engaged by the host's announcements for at least 2 s (20 cycles): the MAP
style after its 20th engaged cycle and its probability, whether it is the nominal style, the
engaged cycles until the MAP is the nominal style for the first time, and the engaged cycle after
which the MAP no longer changes (settled); then the price of not knowing, the host's cost (-sum of
its rewards, eq. (11)) of the inferring host minus the oracle's, and the episodes with a collision.

Scenes: random, 2-4 lanes and 3-10 vehicles, the held-out seeds of ``examples/heldout_common.py``
(2**31 - 1 upwards; the pretrained followers never saw them). The printed table and ``--out`` JSON
are deterministic (no timings).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from stackelberg_env.agents.followers import register_follower_model
from stackelberg_env.agents.followers.style import StyleFollowerPolicy, capped
from stackelberg_env.strict_json import write_json

sys.path.insert(0, str(Path(__file__).resolve().parent))
from heldout_common import HELD_OUT_BASE, LANES, VEHICLES, held_out_scene  # noqa: E402

KINDS = ("pretrained", "idm", "noisy")
HOSTS = ("oracle", "inferring")
STYLES = ("aggressive", "normal", "cautious")
ENGAGED_CYCLES = 20  # 2 s at dt = 0.1 s
NOISY_MODEL = "noisy-style"


class NoisyStyleFollower(StyleFollowerPolicy):
    """The built-in style follower with seeded Gaussian noise on its acceleration (module docstring)."""

    def __init__(self, game=None, noise: float = 0.3, seed: int = 0) -> None:
        super().__init__(game)
        self.noise, self.seed = float(noise), int(seed)

    def act(self, world, index, command) -> float:
        if not world.reactive[index]:
            return 0.0
        best = self.responses(world, command)[index]
        cycle = int(round(world.t / self.game.safety.dt))  # the cycle number (dt of the scenes)
        eps = np.random.default_rng([self.seed, int(index), cycle]).normal(0.0, self.noise)
        a = float(np.clip(best + eps, self.game.follower_accel_min, self.game.follower_accel_max))
        return capped(a, world, index, self.game)


def _run(kind: str, host_kind: str, k: int, noise: float):
    from stackelberg_env.agents.host.belief import BeliefStackelbergPlanner
    from stackelberg_env.integrations.pretrained import follower
    from stackelberg_env.rollout.episode import run_episode

    scene, seed = held_out_scene(k)
    host = BeliefStackelbergPlanner() if host_kind == "inferring" else "stackelberg"
    kw: dict = {"seed": seed, "host_model": host, "anticipate": False}
    if kind == "pretrained":
        kw["follower_policies"] = {v.name: follower(v.style) for v in scene.vehicles[1:]}
    elif kind == "idm":
        kw["follower_model"] = "idm"
    else:
        register_follower_model(NOISY_MODEL, lambda game: NoisyStyleFollower(game, noise, seed))
        kw["follower_model"] = NOISY_MODEL
    return run_episode(scene, **kw), host


def recognition(tr, host) -> list[dict]:
    """Per follower engaged >= ENGAGED_CYCLES cycles (see the module docstring)."""
    from planners.inference import map_style

    rows = []
    for j, name in enumerate(tr.names[1:], start=1):
        cycles = [c for c, names in enumerate(host.engagement) if name in names]
        if len(cycles) < ENGAGED_CYCLES:
            continue
        maps = [map_style(tr.style_posterior[c][name]) for c in cycles]
        style, p = maps[ENGAGED_CYCLES - 1]
        nominal = tr.styles[j]
        first = next((i + 1 for i, (s, _) in enumerate(maps) if s == nominal), None)
        settled = next(i + 1 for i in range(len(maps)) if all(m[0] == maps[-1][0] for m in maps[i:]))
        rows.append({
            "vehicle": name, "nominal": nominal, "map": style, "p": round(float(p), 4), "engaged_cycles": len(cycles),
            "cycles_to_first_nominal": first, "final_map": maps[-1][0], "final_p": round(float(maps[-1][1]), 4), "settled_after": settled,
        })
    return rows


def scene_row(kind: str, k: int, noise: float) -> dict:
    row: dict = {"seed": held_out_scene(k)[1], "cost": {}, "collision": {}}
    for host_kind in HOSTS:
        tr, host = _run(kind, host_kind, k, noise)
        row["cost"][host_kind] = round(float(-np.nansum(tr.rewards[:, 0])), 6)
        row["collision"][host_kind] = bool(tr.collision or tr.off_road)
        if host_kind == "inferring":
            row["recognition"] = recognition(tr, host)
    return row


def kind_summary(rows: list[dict]) -> dict:
    followers = [f for r in rows for f in r["recognition"]]
    matrix = np.zeros((len(STYLES), len(STYLES)), dtype=int)
    for f in followers:
        matrix[STYLES.index(f["nominal"]), STYLES.index(f["map"])] += 1
    first = [f["cycles_to_first_nominal"] for f in followers if f["cycles_to_first_nominal"] is not None]
    excess = np.array([r["cost"]["inferring"] - r["cost"]["oracle"] for r in rows])
    oracle = np.array([r["cost"]["oracle"] for r in rows])
    return {
        "scenes": len(rows), "followers_judged": len(followers),
        "map_is_nominal": int(np.trace(matrix)), "confusion_rows_nominal_columns_map": matrix.tolist(),
        "map_p_median": float(np.median([f["p"] for f in followers])) if followers else float("nan"),
        "never_nominal": sum(f["cycles_to_first_nominal"] is None for f in followers),
        "cycles_to_first_nominal_median": float(np.median(first)) if first else float("nan"),
        "settled_after_median": float(np.median([f["settled_after"] for f in followers])) if followers else float("nan"),
        "final_map_counts": {st: sum(f["final_map"] == st for f in followers) for st in STYLES},
        "oracle_cost_mean": float(oracle.mean()) if rows else float("nan"),
        "excess_mean": float(excess.mean()) if rows else float("nan"), "excess_median": float(np.median(excess)) if rows else float("nan"),
        "episodes_worse": int(np.sum(excess > 1e-6 * np.maximum(1.0, np.abs(oracle)))),
        "collisions": {h: int(sum(r["collision"][h] for r in rows)) for h in HOSTS},
    }


def print_tables(summaries: dict) -> None:
    head = f"{'followers':10} {'judged':>6} {'MAP=nominal':>11} {'p median':>8} {'never':>5} {'to nominal':>10} {'settled':>7}"
    print("Recognition (followers engaged >= 2 s; cycles are engaged cycles, medians)")
    print(head)
    print("-" * len(head))
    for kind, s in summaries.items():
        n = s["followers_judged"]
        share = f"{s['map_is_nominal']}/{n}" if n else "-"
        print(f"{kind:10} {n:6d} {share:>11} {s['map_p_median']:8.2f} {s['never_nominal']:5d} {s['cycles_to_first_nominal_median']:10.0f} {s['settled_after_median']:7.0f}")
    print("\nConfusion (rows nominal style, columns MAP after 20 engaged cycles: aggressive normal cautious)")
    for kind, s in summaries.items():
        final = ", ".join(f"{st} {n}" for st, n in s["final_map_counts"].items())
        print(f"  {kind:10} " + "  ".join(f"{st[:4]}: {row}" for st, row in zip(STYLES, s["confusion_rows_nominal_columns_map"])) + f"   MAP at the end of engagement: {final}")
    head = f"{'followers':10} {'scenes':>6} {'oracle cost':>11} {'excess mean':>11} {'median':>8} {'worse':>7} {'collisions oracle/inferring':>28}"
    print("\nPrice of not knowing: host cost (-sum of host rewards) of the inferring host minus the oracle's")
    print(head)
    print("-" * len(head))
    for kind, s in summaries.items():
        c = s["collisions"]
        print(f"{kind:10} {s['scenes']:6d} {s['oracle_cost_mean']:11.1f} {s['excess_mean']:11.2f} {s['excess_median']:8.3f} {s['episodes_worse']:>3d}/{s['scenes']:<3d} {c['oracle']:>14d}/{c['inferring']}")


def main(argv: "list[str] | None" = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenes", type=int, default=60, help="held-out random scenes per kind (default 60)")
    p.add_argument("--kinds", nargs="+", default=list(KINDS), choices=list(KINDS))
    p.add_argument("--noise", type=float, default=0.3, help="standard deviation of the noisy followers' action noise [m/s^2], in [0, 4]")
    p.add_argument("--out", default=None, help="write the numbers to this JSON file")
    a = p.parse_args(argv)
    if a.scenes < 1:
        p.error(f"--scenes must be an integer >= 1, got {a.scenes}")
    if not 0.0 <= a.noise <= 4.0:
        p.error(f"--noise must be in [0, 4] m/s^2, got {a.noise}")
    rows = {kind: [scene_row(kind, k, a.noise) for k in range(a.scenes)] for kind in a.kinds}
    summaries = {kind: kind_summary(r) for kind, r in rows.items()}
    print_tables(summaries)
    result = {"settings": {"scenes": a.scenes, "noise": a.noise, "engaged_cycles": ENGAGED_CYCLES}, "summary": summaries, "per_scene": rows}
    if a.out:
        from stackelberg_env.provenance import provenance

        prov = provenance(scenario={"random_lanes": list(LANES), "random_vehicles": list(VEHICLES)}, seeds={"scene_seeds": [HELD_OUT_BASE, HELD_OUT_BASE + a.scenes - 1]})
        write_json(a.out, result, producer="examples/inference_robustness.py", provenance=prov)
    return result


if __name__ == "__main__":
    main()
