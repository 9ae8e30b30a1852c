"""Figures of the reproduction (matplotlib, Agg): paths (Figs. 9, 11, 13), time series
(Figs. 10, 12, 14) and potential-field maps (Figs. 3-6)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from planners.potential_field import RoadField, VehicleFieldSource, combined_potential, road_potential, vehicle_potential  # noqa: E402
from styles import get_style  # noqa: E402

from stackelberg_env.rollout.recorder import Trajectory  # noqa: E402
from stackelberg_env.viz.render import STYLE_COLOURS  # noqa: E402

__all__ = ["plot_paths", "plot_time_series", "plot_fields"]


def _label(styles: dict[str, str]) -> str:
    return ", ".join(f"{k} {v}" for k, v in styles.items())


def plot_paths(case: str, runs: list[tuple[dict, Trajectory]], path: Path) -> Path:
    fig, axes = plt.subplots(len(runs), 1, figsize=(11, 2.1 * len(runs)), sharex=True, squeeze=False)
    for ax, (styles, tr) in zip(axes[:, 0], runs):
        road_w = tr.scenario.n_lanes * tr.scenario.lane_width
        for k in range(tr.scenario.n_lanes + 1):
            ax.axhline(k * tr.scenario.lane_width, color="k" if k in (0, tr.scenario.n_lanes) else "0.6", ls="-" if k in (0, tr.scenario.n_lanes) else "--", lw=0.8)
        for j, name in enumerate(tr.names):
            colour = np.array((40, 110, 230) if j == 0 else STYLE_COLOURS.get(tr.styles[j], (120, 120, 120))) / 255
            ax.plot(tr.x[:, j], tr.y[:, j], color=colour, lw=2 if j == 0 else 1.2, label=name)
            ax.plot(tr.x[-1, j], tr.y[-1, j], "o", color=colour, ms=4)
        ax.set_ylim(-0.5, road_w + 0.5)
        ax.set_ylabel("Y [m]")
        ax.set_title(f"{case}: {_label(styles)}", fontsize=9)
        ax.legend(fontsize=7, ncol=len(tr.names), loc="upper left")
    axes[-1, 0].set_xlabel("X [m]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_time_series(case: str, runs: list[tuple[dict, Trajectory]], obstacle: str, path: Path) -> Path:
    fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharex=True)
    panels = [
        ("host speed [m/s]", lambda tr: tr.v[:, 0]),
        ("host a_x [m/s²]", lambda tr: tr.a_x[:, 0]),
        ("host a_y [m/s²]", lambda tr: tr.host_a_y),
        ("host Y [m]", lambda tr: tr.y[:, 0]),
        (f"{obstacle} speed [m/s]", lambda tr: tr.v[:, tr.names.index(obstacle)]),
        (f"{obstacle} a_x [m/s²]", lambda tr: tr.a_x[:, tr.names.index(obstacle)]),
    ]
    for ax, (title, fn) in zip(axes.ravel(), panels):
        for styles, tr in runs:
            ax.plot(tr.t, fn(tr), label=_label(styles))
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(case, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_fields(out: Path) -> list[Path]:
    paths = []
    normal = get_style("normal").field
    xs, ys = np.meshgrid(np.linspace(-30, 30, 241), np.linspace(-5, 5, 101))
    fig = plt.figure(figsize=(8, 5))
    ax = fig.add_subplot(projection="3d")
    ax.plot_surface(xs, ys, vehicle_potential(xs, ys, 0.0, 0.0, 15.0, normal), cmap="viridis", linewidth=0)
    ax.set_xlabel("X [m]"), ax.set_ylabel("Y [m]"), ax.set_title("Fig. 3: obstacle vehicle field (normal, 15 m/s)")
    paths.append(out / "fig3_vehicle_field.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    road = RoadField(3)
    x = np.linspace(0, 60, 121)
    y = np.linspace(-0.3, road.width + 0.3, 151)
    X, Y = np.meshgrid(x, y)
    fig = plt.figure(figsize=(8, 5))
    ax = fig.add_subplot(projection="3d")
    ax.plot_surface(X, Y, road_potential(Y, road), cmap="viridis", linewidth=0)
    ax.set_xlabel("X [m]"), ax.set_ylabel("Y [m]"), ax.set_title("Fig. 4: road field, three lanes")
    paths.append(out / "fig4_road_field.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    src = VehicleFieldSource(
        np.array([15.0, 35.0, 50.0]),
        np.array([road.lane_center(1), road.lane_center(2), road.lane_center(3)]),
        np.array([15.0, 12.0, 18.0]),
        (get_style("aggressive").field, normal, get_style("cautious").field),
    )
    fig, ax = plt.subplots(figsize=(10, 3.2))
    c = ax.contourf(X, Y, combined_potential(X, Y, src, road), levels=30, cmap="viridis")
    fig.colorbar(c, ax=ax)
    ax.set_xlabel("X [m]"), ax.set_ylabel("Y [m]"), ax.set_title("Fig. 5: three vehicles on a three-lane road (aggressive, normal, cautious)")
    paths.append(out / "fig5_combined_field.png")
    fig.tight_layout()
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.2), sharey=True)
    for ax, name in zip(axes, ("aggressive", "normal", "cautious")):
        c = ax.contourf(xs, ys, vehicle_potential(xs, ys, 0.0, 0.0, 15.0, get_style(name).field), levels=np.linspace(0, 1.05, 22), cmap="viridis")
        ax.set_title(f"Fig. 6: {name}", fontsize=9)
        ax.set_xlabel("X [m]")
    axes[0].set_ylabel("Y [m]")
    fig.colorbar(c, ax=axes)
    paths.append(out / "fig6_styles.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths
