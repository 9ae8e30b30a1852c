"""Figures of the reproduction (matplotlib, Agg): paths (Figs. 9, 11, 13), time series
(Figs. 10, 12, 14) and potential-field maps (Figs. 3-6).

Conventions shared by every figure:

* **Colour is identity.** Each vehicle keeps one colour in every figure and in the rendered frames
  (:func:`stackelberg_env.viz.render.vehicle_colour`: HV blue, V1 orange, V2 green, V3 red, V4
  purple, ...). A vehicle's driving style is in the legend text and in the line style of the path
  figures (:data:`STYLE_LINESTYLES`: aggressive solid, normal dashed, cautious dotted).
* Lane 1 is the leftmost lane, at the top (+Y points to the left of the direction of travel).
* In the time series, the runs of one case differ by line style (:data:`RUN_LINESTYLES`), the
  host's lane-change intervals are shaded and the decision instants (the first cycle of each
  stretch with alpha != 0) are marked.
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch, Rectangle  # noqa: E402
from matplotlib.transforms import Bbox, blended_transform_factory  # noqa: E402

from planners.potential_field import RoadField, VehicleFieldSource, combined_potential, road_potential, vehicle_potential  # noqa: E402
from styles import get_style  # noqa: E402

from stackelberg_env.rollout.metrics import lane_changes  # noqa: E402
from stackelberg_env.rollout.recorder import Trajectory  # noqa: E402
from stackelberg_env.envs.render import vehicle_colour  # noqa: E402

__all__ = ["safe_file_name", "MAX_FILE_NAME", "plot_paths", "plot_time_series", "plot_fields", "paths_figure", "time_series_figure", "style_fields_figure", "colour_of", "STYLE_LINESTYLES", "RUN_LINESTYLES"]

STYLE_LINESTYLES = {"host": "-", "aggressive": "-", "normal": "--", "cautious": ":"}
RUN_LINESTYLES = ("-", "--", ":", "-.")
_DPI = 120
MAX_FILE_NAME = 120  # characters of a figure's file name, suffix included (file systems allow 255 bytes)


def safe_file_name(stem: str, suffix: str = ".png", max_len: int = MAX_FILE_NAME) -> str:
    """A file name made of ``stem`` and ``suffix`` that every file system can save.

    Characters other than ASCII letters, digits, ``_``, ``.`` and ``-`` become ``-``. A name longer
    than ``max_len`` keeps its readable start, cut so that ``-`` and the first 8 hex digits of the
    sha256 of the whole ``stem`` fit: two long stems that differ anywhere get different names.
    """
    clean = re.sub(r"[^A-Za-z0-9_.-]", "-", stem)
    if len(clean) + len(suffix) <= max_len:
        return clean + suffix
    digest = hashlib.sha256(stem.encode("utf-8")).hexdigest()[:8]
    keep = max(1, max_len - len(suffix) - len(digest) - 1)
    return f"{clean[:keep]}-{digest}{suffix}"


def colour_of(name: str, index: int) -> tuple[float, float, float]:
    """Matplotlib colour (RGB in [0, 1]) of the vehicle ``name`` at scenario position ``index``."""
    return tuple(c / 255.0 for c in vehicle_colour(name, index))


def _label(styles: dict[str, str]) -> str:
    return ", ".join(f"{k} {v}" for k, v in styles.items()) or "default styles"


def _lane_lines(ax: plt.Axes, n_lanes: int, lane_width: float, colour_edge: str = "k", colour_mark: str = "0.6") -> None:
    for k in range(n_lanes + 1):
        edge = k in (0, n_lanes)
        ax.axhline(k * lane_width, color=colour_edge if edge else colour_mark, ls="-" if edge else "--", lw=0.9 if edge else 0.7, zorder=1)


def _lane_labels(ax: plt.Axes, n_lanes: int, lane_width: float, colour: str = "0.25") -> None:
    """'lane 1' ... just right of the axes, at each lane's centre (lane 1 = leftmost = top)."""
    trans = blended_transform_factory(ax.transAxes, ax.transData)
    for lane in range(1, n_lanes + 1):
        y = (n_lanes - lane + 0.5) * lane_width
        ax.text(1.005, y, f"lane {lane}", transform=trans, fontsize=7, va="center", ha="left", color=colour)


def _decision_instants(tr: Trajectory) -> np.ndarray:
    """Times [s] at which the host's decision alpha turns non-zero (or flips side)."""
    alpha = np.asarray(tr.alpha)
    prev = np.concatenate([[0], alpha[:-1]])
    return np.asarray(tr.t)[(alpha != 0) & (alpha != prev)]


def plot_paths(case: str, runs: list[tuple[dict, Trajectory]], path: Path, mark_every_s: float = 2.0) -> Path:
    """Write :func:`paths_figure` to ``path`` (PNG) and return it."""
    return _save(paths_figure(case, runs, mark_every_s), path)


def _save(fig: plt.Figure, path: Path) -> Path:
    """Write ``fig`` to ``path`` as ``savefig(path, dpi=_DPI, bbox_inches="tight")`` does, byte for
    byte, and close it.

    ``bbox_inches="tight"`` draws the whole figure once (without rasterising) only to find its
    bounding box, then again for the picture. Here the layout engine runs once and the box is
    measured directly at the saving dpi, so the figure is drawn once. 3-D axes place their tick
    labels at draw time, so figures with them take matplotlib's own route.
    """
    box = _tight_box(fig)
    fig.savefig(path, dpi=_DPI, bbox_inches="tight" if box is None else box)
    plt.close(fig)
    return path


def _tight_box(fig: plt.Figure) -> "Bbox | None":
    """The padded tight bounding box [in] that ``savefig(bbox_inches="tight")`` would crop ``fig``
    to at ``_DPI``, with the layout done and the layout engine removed; None where that shortcut
    does not apply (3-D axes, a canvas without an Agg renderer, an rcParams layout default)."""
    get_renderer = getattr(fig.canvas, "get_renderer", None)
    if get_renderer is None or any(ax.name == "3d" for ax in fig.axes):
        return None
    dpi = fig.dpi
    fig.dpi = _DPI  # savefig measures at the saving dpi too
    try:
        engine = fig.get_layout_engine()
        if engine is not None:
            engine.execute(fig)  # constrained layout; a no-op after fig.tight_layout()
        fig.set_layout_engine(None)  # done: savefig must not lay it out (and pre-draw) again
        if fig.get_layout_engine() is not None:
            return None
        box = fig.get_tightbbox(get_renderer())
    finally:
        fig.dpi = dpi
    pad = plt.rcParams["savefig.pad_inches"]
    return box.padded(pad, pad)


def paths_figure(case: str, runs: list[tuple[dict, Trajectory]], mark_every_s: float = 2.0) -> plt.Figure:
    """One panel per run: every vehicle's path X-Y [m], with a dot every ``mark_every_s`` seconds
    (labelled with the time [s] on the host's path; the n-th dot of every path is the same instant),
    a square at the start and the vehicle's name at its end."""
    fig, axes = plt.subplots(len(runs), 1, figsize=(12, 2.3 * len(runs) + 0.4), sharex=True, squeeze=False)
    for ax, (styles, tr) in zip(axes[:, 0], runs):
        sc = tr.scenario
        road_w = sc.n_lanes * sc.lane_width
        _lane_lines(ax, sc.n_lanes, sc.lane_width)
        dt = float(tr.t[1] - tr.t[0]) if len(tr.t) > 1 else sc.dt
        every = max(1, int(round(mark_every_s / dt)))
        for j, name in enumerate(tr.names):
            colour = colour_of(name, j)
            style = tr.styles[j]
            ls = STYLE_LINESTYLES.get(style, "-.")
            label = f"{name} (host)" if j == 0 else f"{name} {style}"
            x, y = tr.x[:, j], tr.y[:, j]
            ok = np.flatnonzero(np.isfinite(x))
            if not ok.size:
                continue
            ax.plot(x, y, color=colour, lw=2.2 if j == 0 else 1.7, ls=ls, label=label, zorder=3 if j == 0 else 2, gid=f"path:{name}")
            marks = ok[ok % every == 0]
            ax.plot(x[marks], y[marks], "o", color=colour, ms=3.2, zorder=4)
            ax.plot(x[ok[0]], y[ok[0]], "s", color=colour, ms=4, zorder=4)
            ax.annotate(name, (x[ok[-1]], y[ok[-1]]), xytext=(4, 0), textcoords="offset points", fontsize=7, color=colour, va="center", fontweight="bold")
            if j == 0:
                for k in marks[1:]:
                    ax.annotate(f"{tr.t[k]:.0f}", (x[k], y[k]), xytext=(0, 4), textcoords="offset points", fontsize=6, color=colour, ha="center")
        ax.set_ylim(-0.4, road_w + 0.4)
        ax.set_ylabel("Y [m]")
        ax.set_title(f"{case}: {_label(styles)}", fontsize=9, loc="left")
        _lane_labels(ax, sc.n_lanes, sc.lane_width)
        handles, labels = ax.get_legend_handles_labels()
        handles.append(Line2D([], [], color="0.3", marker="o", ls="", ms=3.2))
        labels.append(f"dot every {mark_every_s:g} s")
        ax.legend(handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.045, 1.02), frameon=False)
    axes[-1, 0].set_xlabel("X [m]   (host's dots labelled with t [s]; lane 1 = leftmost)")
    fig.tight_layout()
    return fig


def plot_time_series(case: str, runs: list[tuple[dict, Trajectory]], obstacle: str, path: Path) -> Path:
    """Write :func:`time_series_figure` to ``path`` (PNG) and return it."""
    return _save(time_series_figure(case, runs, obstacle), path)


def time_series_figure(case: str, runs: list[tuple[dict, Trajectory]], obstacle: str) -> plt.Figure:
    """Host speed, a_x, a_y, Y and the obstacle vehicle's speed and a_x over time, one line style
    per run; the host's lane-change intervals shaded and its decision instants marked."""
    fig, axes = plt.subplots(3, 2, figsize=(12, 8), sharex=True)
    _, tr0 = runs[0]
    obstacle_idx = tr0.names.index(obstacle)
    host_c, obs_c = colour_of(tr0.names[0], 0), colour_of(obstacle, obstacle_idx)
    host = tr0.names[0]
    panels = [
        ("host speed v [m/s]", host, host_c, lambda tr: tr.v[:, 0]),
        ("host a_x [m/s²]", host, host_c, lambda tr: tr.a_x[:, 0]),
        ("host a_y [m/s²]", host, host_c, lambda tr: tr.host_a_y),
        ("host Y [m] (+ = left)", host, host_c, lambda tr: tr.y[:, 0]),
        (f"{obstacle} speed v [m/s]", obstacle, obs_c, lambda tr: tr.v[:, tr.names.index(obstacle)]),
        (f"{obstacle} a_x [m/s²]", obstacle, obs_c, lambda tr: tr.a_x[:, tr.names.index(obstacle)]),
    ]
    for ax, (title, who, colour, fn) in zip(axes.ravel(), panels):
        for r, (styles, tr) in enumerate(runs):
            ls = RUN_LINESTYLES[r % len(RUN_LINESTYLES)]
            values = fn(tr)
            ax.plot(tr.t, values, color=colour, ls=ls, lw=1.6, gid=f"series:{who}:{r}")
            for ch in lane_changes(tr):
                ax.axvspan(ch.t_start, ch.t_end, color="0.5", alpha=0.10, lw=0)
                # which run the shading belongs to: a bar in that run's line style along the top
                y_bar = 0.97 - 0.045 * r
                ax.plot([ch.t_start, ch.t_end], [y_bar, y_bar], color="0.35", ls=ls, lw=1.4, transform=blended_transform_factory(ax.transData, ax.transAxes))
            for t_dec in _decision_instants(tr):
                k = int(np.argmin(np.abs(tr.t - t_dec)))
                ax.plot(t_dec, values[k], marker="v", color="k", ms=5, ls="", zorder=5)
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi + 0.16 * (hi - lo))  # headroom for the lane-change bars along the top
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3)
        if "Y [m]" in title:
            lw = tr0.scenario.lane_width
            for lane in range(1, tr0.scenario.n_lanes + 1):
                y = (tr0.scenario.n_lanes - lane + 0.5) * lw
                ax.axhline(y, color="0.7", lw=0.6, ls=":")
            lo, hi = ax.get_ylim()
            trans = blended_transform_factory(ax.transAxes, ax.transData)
            for lane in range(1, tr0.scenario.n_lanes + 1):
                y = (tr0.scenario.n_lanes - lane + 0.5) * lw
                if lo <= y <= hi:
                    ax.text(0.995, y, f"lane {lane}", transform=trans, fontsize=7, ha="right", va="bottom", color="0.35")
    handles = [Line2D([], [], color="0.2", ls=RUN_LINESTYLES[r % len(RUN_LINESTYLES)], lw=1.6) for r in range(len(runs))]
    labels = [f"run: {_label(styles)}" for styles, _ in runs]
    handles += [Patch(color="0.5", alpha=0.25), Line2D([], [], marker="v", color="k", ls="", ms=5)]
    labels += ["host lane change (bar at the top: which run)", "host decides to change (alpha ≠ 0)"]
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8, frameon=False, bbox_to_anchor=(0.5, 0.0))
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(f"{case}: host (blue) and {obstacle}, one line style per run", fontsize=10)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return fig


def _outline(ax: plt.Axes, x: float, y: float, length: float = 4.8, width: float = 1.8, colour: str = "white") -> None:
    ax.add_patch(Rectangle((x - 0.5 * length, y - 0.5 * width), length, width, fill=False, ec=colour, lw=1.2, zorder=5))


def plot_fields(out: Path, speed: float = 15.0, names: Sequence[str] = ("aggressive", "normal", "cautious")) -> list[Path]:
    """Figs. 3-6: the obstacle-vehicle field (eq. 26-29), the road field (eq. 30), their sum
    (eq. 31) and the field of each style (Fig. 6), all at ``speed`` [m/s]. Returns the PNG paths."""
    paths = []
    normal = get_style("normal").field
    xs, ys = np.meshgrid(np.linspace(-30, 30, 241), np.linspace(-5, 5, 101))
    fig = plt.figure(figsize=(8, 5.5))
    ax = fig.add_subplot(projection="3d")
    ax.plot_surface(xs, ys, vehicle_potential(xs, ys, 0.0, 0.0, speed, normal), cmap="viridis", linewidth=0)
    ax.set_xlabel("X - X_ov [m]"), ax.set_ylabel("Y - Y_ov [m]"), ax.set_zlabel("$P^{ov}$ [-]")
    ax.set_title(f"Fig. 3: obstacle vehicle field, eq. (26)-(29) (normal style, {speed:g} m/s)", fontsize=10)
    paths.append(_save(fig, out / "fig3_vehicle_field.png"))

    road = RoadField(3)
    x = np.linspace(0, 60, 121)
    y = np.linspace(-0.3, road.width + 0.3, 151)
    X, Y = np.meshgrid(x, y)
    fig = plt.figure(figsize=(8, 5.5))
    ax = fig.add_subplot(projection="3d")
    ax.plot_surface(X, Y, road_potential(Y, road), cmap="viridis", linewidth=0)
    ax.set_xlabel("X [m]"), ax.set_ylabel("Y [m] (lane 1 at the top)"), ax.set_zlabel("$P^{r}$ [-]")
    ax.set_title("Fig. 4: road field, eq. (30), three lanes", fontsize=10)
    paths.append(_save(fig, out / "fig4_road_field.png"))

    cars = ((15.0, 1, 15.0, "aggressive"), (35.0, 2, 12.0, "normal"), (50.0, 3, 18.0, "cautious"))
    src = VehicleFieldSource(
        np.array([c[0] for c in cars]),
        np.array([road.lane_center(c[1]) for c in cars]),
        np.array([c[2] for c in cars]),
        tuple(get_style(c[3]).field for c in cars),
    )
    field = combined_potential(X, Y, src, road)
    fig, ax = plt.subplots(figsize=(11, 3.6))
    c = ax.contourf(X, Y, field, levels=np.linspace(0.0, float(np.ceil(field.max() * 10) / 10), 31), cmap="viridis")
    cb = fig.colorbar(c, ax=ax, pad=0.07)
    cb.set_label("$P^{c}$, eq. (31) [-]")
    _lane_lines(ax, road.n_lanes, road.lane_width, colour_edge="white", colour_mark="0.85")
    _lane_labels(ax, road.n_lanes, road.lane_width)
    for x0, lane, v, style in cars:
        _outline(ax, x0, float(road.lane_center(lane)))
        ax.annotate(f"{style}, {v:g} m/s", (x0, float(road.lane_center(lane))), xytext=(0, 19), textcoords="offset points", ha="center", va="bottom", fontsize=8, color="white", fontweight="bold")
    ax.set_xlabel("X [m]"), ax.set_ylabel("Y [m]")
    ax.set_title("Fig. 5: three vehicles on a three-lane road (outlines: the vehicles)", fontsize=10)
    paths.append(_save(fig, out / "fig5_combined_field.png"))

    paths.append(_save(style_fields_figure(speed, names), out / "fig6_styles.png"))
    return paths


def style_fields_figure(speed: float = 15.0, names: Sequence[str] = ("aggressive", "normal", "cautious")) -> plt.Figure:
    """Fig. 6: the obstacle field of each style at ``speed`` [m/s] on one colour scale that holds
    the highest peak."""
    xs, ys = np.meshgrid(np.linspace(-30, 30, 241), np.linspace(-5, 5, 101))
    fields = {name: vehicle_potential(xs, ys, 0.0, 0.0, speed, get_style(name).field) for name in names}
    top = float(np.ceil(max(f.max() for f in fields.values()) * 20) / 20)  # the scale holds the highest peak
    fig, axes = plt.subplots(1, len(names), figsize=(4.3 * len(names), 3.6), sharey=True, squeeze=False, constrained_layout=True)
    for ax, name in zip(axes[0], names):
        shape = get_style(name).field
        f = fields[name]
        c = ax.contourf(xs, ys, f, levels=np.linspace(0.0, top, 23), cmap="viridis")
        for yl in (-1.75, 1.75):
            ax.axhline(yl, color="0.85", ls="--", lw=0.7)
        _outline(ax, 0.0, 0.0)
        k = np.unravel_index(np.argmax(f), f.shape)
        ax.plot(xs[k], ys[k], "+", color="red", ms=8)
        ax.set_title(f"{name}: rho_X = {shape.rho_x:g} m, c = {shape.speed_gain:g}, peak {f.max():.2f}", fontsize=9)
        ax.set_xlabel("X - X_ov [m]")
    axes[0, 0].set_ylabel("Y - Y_ov [m]")
    cb = fig.colorbar(c, ax=axes[0].tolist(), shrink=0.9)
    cb.set_label("$P^{ov}$ [-]")
    fig.suptitle(f"Fig. 6: obstacle field by driving style at {speed:g} m/s (outline: the vehicle; +: peak; dashed: lane marks)", fontsize=10)
    return fig
