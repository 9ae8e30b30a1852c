"""Figure of a scene with two hosts: ``examples/figures/platoon_merge.png`` (docs/traffic.md).

The built-in ``platoon_merge`` scene (:mod:`stackelberg_env.scenarios.platoon`): the hosts HV and
HV2 behind a slow car in lane 2 both want the one gap of lane 1. Top: every vehicle's path (Y over
X), the hosts thick, a triangle where a host's turn signal goes on. Bottom: each host's decision
alpha over time (-1: change to the left) read from its own record (``Trajectory.host_decisions``)
and its lane (of its centre) from the world state. HV commits first (front to back), claims the
gap and goes first; HV2 sees HV's committed change and waits until HV is in lane 1.
Usage: ``python examples/platoon_figure.py [OUT.png]``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from stackelberg_env.rollout.episode import run_episode  # noqa: E402
from stackelberg_env.viz.figures import colour_of, save_figure  # noqa: E402

OUT = Path(__file__).resolve().parent / "figures" / "platoon_merge.png"


def figure() -> plt.Figure:
    tr = run_episode("platoon_merge")
    sc = tr.scenario
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(10, 5.5), gridspec_kw={"height_ratios": [2, 1.2]})
    for k in range(sc.n_lanes + 1):
        top.axhline(k * sc.lane_width, color="k" if k in (0, sc.n_lanes) else "0.6", ls="-" if k in (0, sc.n_lanes) else "--", lw=0.8)
    for j, name in enumerate(tr.names):
        host = name in tr.hosts
        colour = ("tab:blue", "tab:purple")[j] if host else colour_of(name, j)
        top.plot(tr.x[:, j], tr.y[:, j], color=colour, lw=2.4 if host else 1.0, label=f"{name} ({tr.styles[j]})")
        if host:
            s = tr.signals[:, j]
            on = np.flatnonzero((s != 0) & (np.concatenate(([0], s[:-1])) == 0))  # a signal on at t = 0 counts
            top.plot(tr.x[on, j], tr.y[on, j], "v", color=colour, ms=7)
            rec = tr.host_decisions[name]
            bottom.step(tr.t, rec["alpha"], where="post", color=colour, lw=1.8, label=f"{name}: alpha")
            bottom.step(tr.t, tr.lanes[:, j] - 2, where="post", color=colour, lw=1.0, ls=":", label=f"{name}: lane - 2")
    top.set(xlabel="X [m]", ylabel="Y [m]", title="platoon_merge: two hosts, one gap (triangle: a host's turn signal on)")
    top.legend(fontsize=7, ncol=5, loc="lower right")
    bottom.set(xlabel="t [s]", ylabel="alpha / lane - 2", yticks=(-1, 0))
    bottom.legend(fontsize=7, ncol=4)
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
