"""How well does the host do when it is not told the followers' styles? (online style inference)

Three measurements, printed as tables and written to ``OUT/inference_study.json`` (deterministic:
no timings) with the figures ``OUT/inference_case1.png`` and ``OUT/inference_confusion.png``:

1. Section VI with ``infer_styles=True``: the nine runs of the reproduction table, outcome (lane
   changes from -> to, final lane, collision) compared with the known-style runs.
2. Recognition on random scenes (``scenario="random"``, seeds 0..N-1): for every follower engaged by
   the host's announcements for at least 2 s (20 cycles), is the MAP style after its 20th engaged
   cycle its true style? A confusion matrix (true x MAP) and the share of scenes where every such
   follower is recognized; the posterior of Case 1's V2 against time, one panel per true style.
3. The price of not knowing: host cost (-sum of the host's rewards, ``tr.rewards[:, 0]``) of the
   inferring host against the oracle (told the styles), a host that assumes ``normal`` for everyone
   and one that assumes ``aggressive`` for everyone (:class:`AssumedStylePlanner`: the assumed style
   enters both the game and the MPC's potential-field shapes; the real followers keep theirs).

    python examples/inference_study.py --out out/inference            # 100 scenes, 2 processes
    python examples/inference_study.py --out out/inference --scenes 20 --figure examples/figures/inference_case1.png

Wall-clock time is printed at the end only (it is not a research output).
"""

from __future__ import annotations

import argparse
import shutil
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

import numpy as np

from stackelberg_env.strict_json import write_json

STYLES = ("aggressive", "normal", "cautious")
HOSTS = ("oracle", "inferring", "assume normal", "assume aggressive")
ENGAGED_CYCLES = 20  # 2 s at dt = 0.1 s


def _host(kind: str):
    from stackelberg_env.agents.host.belief import AssumedStylePlanner, BeliefStackelbergPlanner

    if kind == "oracle":
        return "stackelberg"
    if kind == "inferring":
        return BeliefStackelbergPlanner()
    return AssumedStylePlanner(kind.split()[-1])


def _run(scenario, styles, seed: int, kind: str):
    from stackelberg_env.rollout.episode import run_episode

    host = _host(kind)
    tr = run_episode(scenario, styles, seed=seed, host_model=host)
    return tr, host


def _inference_settings() -> dict:
    from planners.inference import InferenceConfig

    c = InferenceConfig()
    return {"sigma": c.sigma, "floor": c.floor, "prior": "uniform" if c.prior is None else dict(c.prior), "hypotheses": list(c.hypothesis_names()), "mode": c.mode}


def host_cost(tr) -> float:
    """-sum of the host's rewards over the episode [-] (eq. (11) summed over cycles)."""
    return float(-np.nansum(tr.rewards[:, 0]))


def outcome(tr) -> dict:
    from stackelberg_env.rollout.metrics import lane_changes

    return {
        "lane_changes": [[c.from_lane, c.to_lane, round(c.t_start, 2)] for c in lane_changes(tr)],
        "final_lane": int(tr.host_lane[-1]),
        "collision": bool(tr.collision),
    }


def same_outcome(a: dict, b: dict) -> bool:
    """Same lane-change sequence (from -> to), final lane and collision flag (start times may differ)."""
    return [c[:2] for c in a["lane_changes"]] == [c[:2] for c in b["lane_changes"]] and a["final_lane"] == b["final_lane"] and a["collision"] == b["collision"]


def recognition(tr, host) -> list[dict]:
    """Per follower engaged >= ENGAGED_CYCLES cycles: true style, MAP after its 20th engaged cycle."""
    from planners.inference import map_style

    rows = []
    for j, name in enumerate(tr.names[1:], start=1):
        cycles = [k for k, names in enumerate(host.engagement) if name in names]
        if len(cycles) < ENGAGED_CYCLES:
            continue
        k = cycles[ENGAGED_CYCLES - 1]
        style, p = map_style(tr.style_posterior[k][name])
        first_right = next((i + 1 for i, c in enumerate(cycles) if map_style(tr.style_posterior[c][name])[0] == tr.styles[j]), None)
        rows.append({"vehicle": name, "true": tr.styles[j], "map": style, "p": round(p, 4), "engaged_cycles": len(cycles), "engaged_cycles_to_first_right": first_right})
    return rows


def random_scene(seed: int, vehicles: int | None = None, hosts: tuple[str, ...] = HOSTS) -> dict:
    """Everything measured on random scene ``seed`` (one process-pool task); ``vehicles``: scene size
    (None: ``scenario="random"``'s default), ``hosts``: which hosts to run."""
    from stackelberg_env.scenarios import random_scenario

    scene = "random" if vehicles is None else random_scenario(seed, n_vehicles=vehicles)
    row = {"seed": seed, "cost": {}, "collision": {}, "ms": {}}
    for kind in hosts:
        tr, host = _run(scene, None, seed, kind)
        row["cost"][kind] = round(host_cost(tr), 6)
        row["collision"][kind] = bool(tr.collision or tr.off_road)
        row["ms"][kind] = tr.stats.median_ms()  # printed only, dropped from the JSON
        if kind == "inferring":
            row["recognition"] = recognition(tr, host)
            row["styles"] = dict(zip(tr.names[1:], tr.styles[1:]))
    return row


def section_vi() -> tuple[list[dict], dict]:
    from stackelberg_env.experiments.reproduce import REPRODUCTION_RUNS

    rows, posterior = [], {}
    for case, styles in REPRODUCTION_RUNS:
        row = {"case": case, "styles": styles, "cost": {}}
        for kind in HOSTS:
            tr, host = _run(case, styles, 0, kind)
            row["cost"][kind] = round(host_cost(tr), 6)
            if kind == "oracle":
                row["known"] = outcome(tr)
            if kind == "inferring":
                row["inferred"] = outcome(tr)
                row["final_map"] = {n: [max(b, key=b.get), round(max(b.values()), 4)] for n, b in tr.style_posterior[-1].items()}
                if case == "case1":
                    posterior[styles["V2"]] = (tr, host)
        row["same"] = same_outcome(row["known"], row["inferred"])
        rows.append(row)
    return rows, posterior


def plot_posterior(posterior: dict, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = {"aggressive": "tab:red", "normal": "tab:blue", "cautious": "tab:green"}
    fig, axes = plt.subplots(1, len(STYLES), figsize=(13, 3.8), sharey=True)
    for ax, true in zip(axes, STYLES):
        tr, host = posterior[true]
        dt = tr.scenario.dt
        # the prior at t = 0, then the belief after the update of cycle k at t_k + dt
        times = np.concatenate([[0.0], tr.t + dt])
        prior = {s: 1.0 / 3.0 for s in STYLES}
        markers = {"aggressive": "o", "normal": "s", "cautious": "^"}
        for hyp in STYLES:
            p = [prior[hyp]] + [b["V2"][hyp] for b in tr.style_posterior]
            ax.plot(times, p, color=colors[hyp], lw=2.2 if hyp == true else 1.2, ls="-" if hyp == true else "--", marker=markers[hyp], ms=5, mfc="none", label=f"P({hyp})")
        engaged = [k for k, names in enumerate(host.engagement) if "V2" in names]
        if engaged:
            ax.axvline(tr.t[engaged[0]], color="0.4", ls=":", label="V2 first engaged (cycle start)")
        ax.set_xlim(-0.03, 1.2)
        ax.set_ylim(-0.02, 1.02)
        ax.set_title(f"Case 1, true V2 style: {true}")
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("host's posterior of V2's style")
    axes[-1].legend(loc="center right", fontsize=9)
    end = max(float(tr.t[-1] + tr.scenario.dt) for tr, _ in posterior.values())
    later = [np.array([[b["V2"][h] for h in STYLES] for b, t in zip(tr.style_posterior, tr.t) if t + tr.scenario.dt >= 1.2]) for tr, _ in posterior.values()]
    flat = all(np.ptp(x, axis=0).max() < 1e-6 for x in later if x.size)
    tail = "unchanged (< 1e-6) afterwards" if flat else "it changes later (see the JSON)"
    fig.suptitle(f"Online style inference in Case 1: the host's posterior of V2's style (uniform prior, sigma 0.5 m/s², floor 0.01); first 1.2 s of {end:.0f} s, {tail}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_confusion(matrix: np.ndarray, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.6, 4.0))
    ax.imshow(matrix, cmap="Blues")
    for i in range(len(STYLES)):
        for j in range(len(STYLES)):
            ax.text(j, i, str(int(matrix[i, j])), ha="center", va="center", color="white" if matrix[i, j] > matrix.max() / 2 else "black")
    ax.set_xticks(range(len(STYLES)), STYLES)
    ax.set_yticks(range(len(STYLES)), STYLES)
    ax.set_xlabel("MAP style after 2 s engaged")
    ax.set_ylabel("true style")
    ax.set_title("Followers engaged >= 2 s")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def price_table(rows: list[dict], label: str) -> tuple[dict, str]:
    """Mean host cost per host, and the mean / median excess over the oracle per episode."""
    costs = {k: np.array([r["cost"][k] for r in rows]) for k in HOSTS}
    summary = {}
    lines = [f"{label}: host cost (-sum of host rewards), {len(rows)} episodes", f"  {'host':18} {'mean':>10} {'mean - oracle':>14} {'median - oracle':>16} {'worse than oracle':>18}"]
    for k in HOSTS:
        excess = costs[k] - costs["oracle"]
        worse = int(np.sum(excess > 1e-6 * np.maximum(1.0, np.abs(costs["oracle"]))))
        summary[k] = {"mean": round(float(costs[k].mean()), 4), "mean_excess": round(float(excess.mean()), 4), "median_excess": round(float(np.median(excess)), 4), "episodes_worse": worse}
        lines.append(f"  {k:18} {costs[k].mean():10.2f} {excess.mean():14.2f} {np.median(excess):16.3f} {worse:>14d}/{len(rows)}")
    return summary, "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="out/inference", help="output folder (JSON, PNGs)")
    p.add_argument("--scenes", type=int, default=100, help="random scenes, seeds 0..N-1 (default 100)")
    p.add_argument("--workers", type=int, default=2, help="processes for the random scenes (default 2)")
    p.add_argument("--vehicles", type=int, help="vehicles per random scene, host included (default: scenario 'random', 6 on 3 lanes)")
    p.add_argument("--recognition-only", action="store_true", help="random scenes: run only the inferring host (measurement 2, no price table)")
    p.add_argument("--figure", help="also copy the Case 1 posterior figure here (e.g. examples/figures/inference_case1.png)")
    a = p.parse_args(argv)
    if a.scenes < 0:
        raise SystemExit(f"--scenes must be >= 0, got {a.scenes}")
    if a.workers < 1:
        raise SystemExit(f"--workers must be >= 1, got {a.workers}")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()

    # 1. Section VI
    vi_rows, posterior = section_vi()
    print("1. Section VI runs, known styles vs inferred (lane changes from->to @ t_start s, final lane, collision)")
    for r in vi_rows:
        fmt = lambda o: (" ".join(f"{c[0]}->{c[1]}@{c[2]:.1f}" for c in o["lane_changes"]) or "none") + f" | lane {o['final_lane']} | {'COLL' if o['collision'] else 'ok'}"  # noqa: E731
        styles = ",".join(f"{k}={v}" for k, v in r["styles"].items())
        print(f"  {r['case']} {styles:26} known: {fmt(r['known']):32} inferred: {fmt(r['inferred']):32} {'same' if r['same'] else 'DIFFERENT'}")
    n_same = sum(r["same"] for r in vi_rows)
    print(f"  same outcome: {n_same}/{len(vi_rows)}\n")

    # 2. and 3. random scenes
    seeds = list(range(a.scenes))
    task = partial(random_scene, vehicles=a.vehicles, hosts=("inferring",) if a.recognition_only else HOSTS)
    if a.workers > 1 and len(seeds) > 1:
        with ProcessPoolExecutor(max_workers=a.workers) as pool:
            scene_rows = list(pool.map(task, seeds))
    else:
        scene_rows = [task(s) for s in seeds]
    matrix = np.zeros((len(STYLES), len(STYLES)), dtype=int)
    judged = [r for r in scene_rows if r["recognition"]]
    all_right = 0
    to_first_right = []
    for r in scene_rows:
        for f in r["recognition"]:
            matrix[STYLES.index(f["true"]), STYLES.index(f["map"])] += 1
            if f["engaged_cycles_to_first_right"] is not None:
                to_first_right.append(f["engaged_cycles_to_first_right"])
        if r["recognition"] and all(f["true"] == f["map"] for f in r["recognition"]):
            all_right += 1
    followers = int(matrix.sum())
    correct = int(np.trace(matrix))
    print(f"2. Recognition on {len(seeds)} random scenes: {len(judged)} scenes with a follower engaged >= 2 s, {followers} such followers")
    print(f"  scenes where every such follower's MAP style is its true style: {all_right}/{len(judged)} = {all_right / max(len(judged), 1):.1%}")
    print(f"  followers recognized: {correct}/{followers} = {correct / max(followers, 1):.1%}")
    print("  confusion (rows true, columns MAP after 2 s engaged):")
    print("  " + " " * 12 + "".join(f"{s:>12}" for s in STYLES))
    for i, s in enumerate(STYLES):
        print(f"  {s:12}" + "".join(f"{int(v):12d}" for v in matrix[i]))
    if to_first_right:
        print(f"  engaged cycles until the MAP is first right: median {np.median(to_first_right):.0f}, max {max(to_first_right)}")
    wrong = [(r["seed"], f) for r in scene_rows for f in r["recognition"] if f["true"] != f["map"]]
    for seed, f in wrong[:10]:
        print(f"    seed {seed} {f['vehicle']}: true {f['true']}, MAP {f['map']} ({f['p']:.2f}), engaged {f['engaged_cycles']} cycles")
    print()

    vi_price, vi_text = price_table(vi_rows, "3a. Price of not knowing, Section VI runs")
    rnd_price, rnd_text = price_table(scene_rows, f"3b. Price of not knowing, {len(seeds)} random scenes") if scene_rows and not a.recognition_only else ({}, "")
    print(vi_text)
    for r in vi_rows:
        print(f"    {r['case']} {','.join(f'{k}={v}' for k, v in r['styles'].items()):26} " + "  ".join(f"{k}: {r['cost'][k]:.1f}" for k in HOSTS))
    print(rnd_text)
    crashes = {k: sum(r["collision"][k] for r in scene_rows) for k in scene_rows[0]["collision"]} if scene_rows else {}
    print("  episodes with a collision or road departure: " + ", ".join(f"{k} {v}" for k, v in crashes.items()))
    for k in crashes:
        seeds_hit = [r["seed"] for r in scene_rows if r["collision"][k]]
        if seeds_hit:
            print(f"    {k}: seeds {seeds_hit}")

    figures = [plot_posterior(posterior, out / "inference_case1.png"), plot_confusion(matrix, out / "inference_confusion.png")]
    if a.figure:
        Path(a.figure).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(figures[0], a.figure)
    result = {
        "section_vi": {"runs": vi_rows, "same_outcome": n_same, "of": len(vi_rows)},
        "recognition": {
            "scenes": len(seeds),
            "scenes_judged": len(judged),
            "scenes_all_right": all_right,
            "followers": followers,
            "followers_right": correct,
            "confusion": {"styles": list(STYLES), "rows_true_columns_map": matrix.tolist()},
            "per_scene": [{"seed": r["seed"], "followers": r["recognition"]} for r in scene_rows],
        },
        "price_of_not_knowing": {
            "section_vi": vi_price,
            "random": rnd_price,
            "random_collisions": crashes,
            "random_collision_seeds": {k: [r["seed"] for r in scene_rows if r["collision"][k]] for k in crashes},
            "random_costs": [{"seed": r["seed"], **r["cost"]} for r in scene_rows],
        },
        "random_scenes": {"seeds": f"0..{a.scenes - 1}", "vehicles": a.vehicles or "default of scenario 'random'"},
        "settings": {**_inference_settings(), "engaged_cycles": ENGAGED_CYCLES},
        "figures": [f.name for f in figures],
    }
    write_json(out / "inference_study.json", result, producer="examples/inference_study.py")
    if scene_rows:
        ms = {k: float(np.median([r["ms"][k] for r in scene_rows])) for k in scene_rows[0]["ms"]}
        print("  median host planner time per step on the random scenes [ms]: " + ", ".join(f"{k} {v:.1f}" for k, v in ms.items()))
    print(f"\nwrote {out / 'inference_study.json'} and {', '.join(f.name for f in figures)} in {time.perf_counter() - start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
