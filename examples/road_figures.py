"""The figures of docs/roads.md: the merge for each mainline style of V1, the lane drop, and
Case 1 on a bend of radius 200 m (tighter than the 500 m of the outcome check, so the bend shows).

    python examples/road_figures.py --out examples/figures
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt

from stackelberg_env.rollout.episode import run_episode
from stackelberg_env.viz.figures import save_figure
from stackelberg_env.viz.road_figures import plot_merge_figures, road_paths_figure


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="examples/figures", help="output folder (default examples/figures)")
    args = parser.parse_args()
    out = Path(args.out)
    for path in plot_merge_figures(out):
        print("wrote", path)
    runs = [(f"V2 {s}", run_episode("lane_drop", styles={"V2": s})) for s in ("aggressive", "cautious")]
    fig = road_paths_figure("lane_drop", runs)
    save_figure(fig, out / "lane_drop.png", 120)
    plt.close(fig)
    print("wrote", out / "lane_drop.png")
    runs = [(f"V2 {s}, radius 200 m", run_episode("case1", styles={"V2": s}, road={"curvature": 1 / 200})) for s in ("normal", "aggressive")]
    fig = road_paths_figure("case1 on a bend", runs)
    save_figure(fig, out / "case1_bend.png", 120)
    plt.close(fig)
    print("wrote", out / "case1_bend.png")


if __name__ == "__main__":
    main()
