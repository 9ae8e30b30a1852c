"""Planned paths next to an obstacle vehicle of each driving style (the field shapes the MPC's path).

    python examples/field_clearance.py [--out examples/figures/field_clearance.png]

The instance of ``stackelberg_env.experiments.field_clearance``: host in the middle lane of three at 20 m/s, an
obstacle vehicle 8 m behind in the left lane, drifted 0.7 m toward the host. Prints the planned
clearance per style (deterministic) and draws each style's field with the planned path.
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from stackelberg_env.experiments.field_clearance import clearance_problem, planned_clearance  # noqa: E402
from planners.mpc import MPCConfig  # noqa: E402
from planners.potential_field import combined_potential  # noqa: E402

STYLES = ("aggressive", "normal", "cautious")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="examples/figures/field_clearance.png")
    a = p.parse_args()
    cfg = MPCConfig()
    free, free_plan = planned_clearance(None, cfg)
    print(f"no obstacle: mean lateral distance to the obstacle's line {free:.3f} m")
    fig, axes = plt.subplots(len(STYLES) + 1, 1, figsize=(8, 9), sharex=True)
    colours = {"aggressive": "tab:red", "normal": "tab:orange", "cautious": "tab:green"}
    shift_ax = axes[-1]
    shift_ax.plot(free_plan.states[:, 2], 100.0 * (free_plan.states[:, 3] - free_plan.states[0, 3]), "k--", lw=1, label="no obstacle")
    for ax, style in zip(axes, STYLES):
        clearance, plan = planned_clearance(style, cfg)
        print(f"{style:10}: planned clearance {clearance:.3f} m (+{clearance - free:.3f} m), cost {plan.cost:.3f}, {plan.source}")
        problem, y_obstacle = clearance_problem(style, cfg)
        xs, ys = np.meshgrid(np.linspace(-20.0, 65.0, 240), np.linspace(0.0, problem.road.width, 140))
        src = problem.obstacles
        first = type(src)(src.x[:, 0], src.y[:, 0], src.v[:, 0], src.shapes)  # the obstacle at t = dt
        c = ax.contourf(xs, ys, combined_potential(xs, ys, first, problem.road), levels=np.linspace(0.0, 1.2, 25), cmap="viridis", extend="max")
        ax.plot(plan.states[:, 2], plan.states[:, 3], "r-", lw=2, label=f"planned path, clearance {clearance:.3f} m")
        ax.plot([src.x[0, 0]], [y_obstacle], "ks", label=f"{style} obstacle at t = dt")
        ax.set_ylabel("Y [m]")
        ax.legend(loc="upper right", fontsize=7)
        shift_ax.plot(plan.states[:, 2], 100.0 * (plan.states[:, 3] - plan.states[0, 3]), color=colours.get(style), lw=2, label=f"{style} (+{100 * (clearance - free):.1f} cm mean)")
    shift_ax.set_ylabel("Y - Y_0 [cm]")
    shift_ax.legend(fontsize=7)
    axes[-1].set_xlabel("X [m]")
    fig.suptitle("MPC plan next to an obstacle vehicle 8 m behind (shown at t = dt), by its style's field (eq. 26-31, 40)", fontsize=10)
    fig.colorbar(c, ax=list(axes), label="P^c (top three)", shrink=0.6)
    fig.savefig(a.out, dpi=110)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
