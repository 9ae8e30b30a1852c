"""Figure of lane-changing traffic: ``examples/figures/traffic_overtaking.png`` (docs/traffic.md).

One random scene (``random_scenario(SEED, 3, 12)``) with ``follower_lane_changes=True``, the paper's
Stackelberg host and the built-in "style" followers. Top: every vehicle's path (Y over X; a
follower that changes lanes is drawn thick, a triangle where its turn signal goes on). Bottom: the
lane of each changing follower over time. Usage: ``python examples/traffic_figure.py [OUT.png]``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from stackelberg_env.rollout.episode import run_episode  # noqa: E402
from stackelberg_env.rollout.metrics import lane_changes  # noqa: E402
from stackelberg_env.scenarios import random_scenario  # noqa: E402
from stackelberg_env.viz.figures import colour_of, save_figure  # noqa: E402

SEED = 0
OUT = Path(__file__).resolve().parent / "figures" / "traffic_overtaking.png"


def figure(seed: int = SEED) -> plt.Figure:
    tr = run_episode(random_scenario(seed, 3, 12), follower_lane_changes=True)
    sc = tr.scenario
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(10, 5.5), gridspec_kw={"height_ratios": [2, 1]})
    for k in range(sc.n_lanes + 1):
        top.axhline(k * sc.lane_width, color="k" if k in (0, sc.n_lanes) else "0.6", ls="-" if k in (0, sc.n_lanes) else "--", lw=0.8)
    for j, name in enumerate(tr.names):
        changes = lane_changes(tr, vehicle=name)
        colour = colour_of(name, j)
        thick = bool(changes) or j == 0
        top.plot(tr.x[:, j], tr.y[:, j], color=colour, lw=2.2 if thick else 0.8, alpha=1.0 if thick else 0.6, label=f"{name} ({tr.styles[j]})" if thick else None)
        on = np.flatnonzero((tr.signals[1:, j] != 0) & (tr.signals[:-1, j] == 0)) + 1
        top.plot(tr.x[on, j], tr.y[on, j], "v", color=colour, ms=6)
        if changes and j > 0:
            bottom.step(tr.t, np.where(tr.lanes[:, j] > 0, tr.lanes[:, j], np.nan), where="post", color=colour, lw=1.6, label=name)
    top.set(xlabel="X [m]", ylabel="Y [m]", title=f"random_scenario({seed}, 3, 12), follower_lane_changes=True: paths (triangle: turn signal on)")
    top.legend(fontsize=7, ncol=4, loc="upper left")
    bottom.set(xlabel="t [s]", ylabel="lane (1 = leftmost)", yticks=range(1, sc.n_lanes + 1))
    bottom.invert_yaxis()
    bottom.legend(fontsize=7, ncol=6)
    fig.tight_layout()
    return fig


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    out = Path(args[0]) if args else OUT
    fig = figure()
    save_figure(fig, out, 120)
    plt.close(fig)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
