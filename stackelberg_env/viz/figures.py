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
from stackelberg_env.viz.formats import FIGURE_FORMATS, figure_suffix, stable_metadata  # noqa: E402

__all__ = ["FIGURE_FORMATS", "figure_suffix", "stable_metadata", "save_figure", "safe_file_name", "MAX_FILE_NAME", "plot_paths", "plot_time_series", "plot_space_time", "plot_fields", "paths_figure", "space_time_figure", "leader_gap", "lane_of", "path_offsets", "time_series_figure", "style_fields_figure", "colour_of", "STYLE_LINESTYLES", "RUN_LINESTYLES"]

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


def save_figure(fig: plt.Figure, path: "str | Path", dpi: float, **kwargs) -> None:
    """``fig.savefig(path, dpi=dpi, **kwargs)`` in the format of ``path``'s suffix, with the same
    bytes whenever the same figure is saved: no creation date in a PDF or SVG
    (:func:`~stackelberg_env.viz.formats.stable_metadata`) and SVG ids from a fixed salt."""
    with matplotlib.rc_context({"svg.hashsalt": "stackelberg-highway"}):
        fig.savefig(path, dpi=dpi, metadata=stable_metadata(path), **kwargs)


def _save(fig: plt.Figure, path: Path) -> Path:
    """Write ``fig`` to ``path`` as ``savefig(path, dpi=_DPI, bbox_inches="tight")`` does, byte for
    byte, and close it.

    ``bbox_inches="tight"`` draws the whole figure once (without rasterising) only to find its
    bounding box, then again for the picture. Here the layout engine runs once and the box is
    measured directly at the saving dpi, so the figure is drawn once. 3-D axes place their tick
    labels at draw time, so figures with them take matplotlib's own route.
    """
    box = _tight_box(fig)
    save_figure(fig, path, _DPI, bbox_inches="tight" if box is None else box)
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


PATH_OFFSET_M = 0.2  # lateral offset [m] between the drawn paths of consecutive vehicles (paths_figure)
_LABEL_BOX = {"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85}  # labels stay readable over paths


def path_offsets(n: int, step: float = PATH_OFFSET_M) -> np.ndarray:
    """The lateral offsets [m] the path figure draws the ``n`` vehicles' paths with, centred on 0
    ((j - (n - 1) / 2) * step for vehicle j), so that vehicles of one lane do not hide each other."""
    return (np.arange(n) - 0.5 * (n - 1)) * step


def _draw_path(ax: plt.Axes, tr: Trajectory, j: int, every: int, offset: float) -> None:
    """Vehicle ``j``'s path (drawn ``offset`` m off its Y), its time dots, start square and name."""
    name, style = tr.names[j], tr.styles[j]
    colour = colour_of(name, j)
    x, y = tr.x[:, j], tr.y[:, j] + offset
    ok = np.flatnonzero(np.isfinite(x))
    if not ok.size:
        return
    label = f"{name} (host)" if j == 0 else f"{name} {style}"
    ax.plot(x, y, color=colour, lw=2.2 if j == 0 else 1.7, ls=STYLE_LINESTYLES.get(style, "-."), label=label, zorder=3 if j == 0 else 2, gid=f"path:{name}")
    marks = ok[ok % every == 0]
    ax.plot(x[marks], y[marks], "o", color=colour, ms=3.2, zorder=4)
    ax.plot(x[ok[0]], y[ok[0]], "s", color=colour, ms=4, zorder=4, gid=f"start:{name}")
    ax.annotate(name, (x[ok[-1]], y[ok[-1]]), xytext=(5, 0), textcoords="offset points", fontsize=8, color=colour, va="center",
                fontweight="bold", bbox=_LABEL_BOX, zorder=6, gid=f"name:{name}")
    if j == 0:  # the host's dots carry the time, below its path (the host is drawn lowest in its lane), over every line
        for k in marks[1:]:
            ax.annotate(f"{tr.t[k]:.0f} s", (x[k], y[k]), xytext=(0, -5), textcoords="offset points", fontsize=7.5, color=colour,
                        ha="center", va="top", bbox=_LABEL_BOX, zorder=6, gid="time")


def _path_legend(ax: plt.Axes, mark_every_s: float) -> None:
    handles, labels = ax.get_legend_handles_labels()
    handles += [Line2D([], [], color="0.3", marker="o", ls="", ms=3.2), Line2D([], [], color="0.3", marker="s", ls="", ms=4)]
    labels += [f"dot every {mark_every_s:g} s", "start (t = 0)"]
    ax.legend(handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.045, 1.02), frameon=False)


def paths_figure(case: str, runs: list[tuple[dict, Trajectory]], mark_every_s: float = 2.0) -> plt.Figure:
    """One panel per run: every vehicle's path X-Y [m], with a dot every ``mark_every_s`` seconds
    (labelled with the time on the host's path; the n-th dot of every path is the same instant),
    a square at the start and the vehicle's name at its end. The paths are drawn
    :func:`path_offsets` apart (0.2 m per vehicle, said under the figure), so that vehicles of one
    lane do not hide each other; the lane lines are where they are. Labels sit in white boxes above
    every line. :func:`space_time_figure` shows the same runs lane by lane over time."""
    fig, axes = plt.subplots(len(runs), 1, figsize=(12, 2.3 * len(runs) + 0.4), sharex=True, squeeze=False)
    for ax, (styles, tr) in zip(axes[:, 0], runs):
        sc = tr.scenario
        _lane_lines(ax, sc.n_lanes, sc.lane_width)
        dt = float(tr.t[1] - tr.t[0]) if len(tr.t) > 1 else sc.dt
        every = max(1, int(round(mark_every_s / dt)))
        for j, offset in enumerate(path_offsets(len(tr.names))):
            _draw_path(ax, tr, j, every, float(offset))
        ax.set_ylim(-0.4, sc.n_lanes * sc.lane_width + 0.4)
        ax.set_ylabel("Y [m]")
        ax.set_title(f"{case}: {_label(styles)}", fontsize=9, loc="left")
        _lane_labels(ax, sc.n_lanes, sc.lane_width)
        _path_legend(ax, mark_every_s)
    axes[-1, 0].set_xlabel(f"X [m]   (host's dots labelled with t; lane 1 = leftmost; paths drawn {PATH_OFFSET_M:g} m apart per vehicle so that one lane's vehicles stay visible)")
    fig.tight_layout()
    return fig


def lane_of(tr: Trajectory) -> np.ndarray:
    """(T, n) lane (1 = leftmost) of every vehicle's centre at each cycle, 0 once it has left."""
    sc = tr.scenario
    with np.errstate(invalid="ignore"):
        lane = sc.n_lanes - np.floor(tr.y / sc.lane_width)
    return np.where(np.isfinite(lane), np.clip(lane, 1, sc.n_lanes), 0).astype(int)


def leader_gap(tr: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """(gap [m], leader index) per cycle: the bumper-to-bumper gap from the host to the nearest
    vehicle ahead whose footprint overlaps the host's laterally (the rule of
    :func:`stackelberg_env.rollout.metrics.min_gap_and_ttc`); NaN and -1 when there is none."""
    veh = tr.scenario.vehicles
    gaps = np.full((len(tr.t), len(veh)), np.inf)
    for j in range(1, len(veh)):
        dx = tr.x[:, j] - tr.x[:, 0]
        with np.errstate(invalid="ignore"):
            ahead = (np.abs(tr.y[:, j] - tr.y[:, 0]) < 0.5 * (veh[0].width + veh[j].width)) & (dx > 0)
        gaps[ahead, j] = dx[ahead] - 0.5 * (veh[0].length + veh[j].length)
    leader = np.argmin(gaps, axis=1)
    gap = gaps[np.arange(len(tr.t)), leader]
    none = ~np.isfinite(gap)
    return np.where(none, np.nan, gap), np.where(none, -1, leader)


def _space_time_panel(ax: plt.Axes, tr: Trajectory, lane: int, lanes: np.ndarray) -> None:
    """X [m] over t [s] of every vehicle while its centre is in ``lane``."""
    for j, name in enumerate(tr.names):
        x = np.where(lanes[:, j] == lane, tr.x[:, j], np.nan)
        if np.isfinite(x).any():
            ls = STYLE_LINESTYLES.get(tr.styles[j], "-.")
            ax.plot(tr.t, x, color=colour_of(name, j), lw=2.2 if j == 0 else 1.6, ls=ls, zorder=3 if j == 0 else 2, gid=f"st:{name}:{lane}")
    ax.set_title(f"lane {lane}", fontsize=9)
    ax.grid(alpha=0.3)


def _gap_panel(ax: plt.Axes, tr: Trajectory) -> None:
    """The host's gap to its leader over time, coloured by which vehicle leads."""
    gap, leader = leader_gap(tr)
    for j in sorted(set(leader[leader > 0].tolist())):
        ax.plot(tr.t, np.where(leader == j, gap, np.nan), color=colour_of(tr.names[j], j), lw=1.8, gid=f"gap:{tr.names[j]}", label=f"behind {tr.names[j]}")
    for ch in lane_changes(tr):
        ax.axvspan(ch.t_start, ch.t_end, color="0.5", alpha=0.12, lw=0)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_title("host's gap to its leader (shaded: lane change)", fontsize=9)
    ax.set_ylabel("gap [m] (no line: no leader)")
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="best")


def space_time_figure(case: str, runs: list[tuple[dict, Trajectory]]) -> plt.Figure:
    """One row per run: a space-time panel per lane (X [m] over t [s] of each vehicle while its
    centre is in that lane, lane 1 = leftmost first) and the host's bumper-to-bumper gap to its
    leader over time (:func:`leader_gap`, coloured by the leading vehicle). Colours as everywhere,
    line styles by driving style."""
    n_lanes = max(tr.scenario.n_lanes for _, tr in runs)
    fig, axes = plt.subplots(len(runs), n_lanes + 1, figsize=(3.6 * (n_lanes + 1), 2.6 * len(runs) + 0.6), squeeze=False, sharex=True)
    for row, (styles, tr) in zip(axes, runs):
        lanes = lane_of(tr)
        for lane in range(1, n_lanes + 1):
            _space_time_panel(row[lane - 1], tr, lane, lanes)
        lows, highs = zip(*(ax.get_ylim() for ax in row[:-1]))
        for ax in row[:-1]:
            ax.set_ylim(min(lows), max(highs))  # one X scale across the lanes of a run
        row[0].set_ylabel(f"{_label(styles)}\nX [m]", fontsize=8)
        _gap_panel(row[-1], tr)
    _, tr0 = runs[0]
    handles = [Line2D([], [], color=colour_of(n, j), ls=STYLE_LINESTYLES.get(st, "-."), lw=1.8) for j, (n, st) in enumerate(zip(tr0.names, tr0.styles))]
    labels = [f"{n} (host)" if j == 0 else n for j, n in enumerate(tr0.names)]
    handles += [Line2D([], [], color="0.3", ls=ls) for ls in ("-", "--", ":")]
    labels += ["aggressive", "normal", "cautious"]
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(f"{case}: space-time by lane and the host's gap to its leader", fontsize=10)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def plot_space_time(case: str, runs: list[tuple[dict, Trajectory]], path: Path) -> Path:
    """Write :func:`space_time_figure` to ``path`` (its suffix: .png, .pdf or .svg) and return it."""
    return _save(space_time_figure(case, runs), path)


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


def plot_fields(out: Path, speed: float = 15.0, names: Sequence[str] = ("aggressive", "normal", "cautious"), fmt: str = "png") -> list[Path]:
    """Figs. 3-6: the obstacle-vehicle field (eq. 26-29), the road field (eq. 30), their sum
    (eq. 31) and the field of each style (Fig. 6), all at ``speed`` [m/s], as ``fmt`` files
    (png, pdf or svg). Returns the paths."""
    ext = figure_suffix(fmt)
    paths = []
    normal = get_style("normal").field
    xs, ys = np.meshgrid(np.linspace(-30, 30, 241), np.linspace(-5, 5, 101))
    fig = plt.figure(figsize=(8, 5.5))
    ax = fig.add_subplot(projection="3d")
    ax.plot_surface(xs, ys, vehicle_potential(xs, ys, 0.0, 0.0, speed, normal), cmap="viridis", linewidth=0)
    ax.set_xlabel("X - X_ov [m]"), ax.set_ylabel("Y - Y_ov [m]"), ax.set_zlabel("$P^{ov}$ [-]")
    ax.set_title(f"Fig. 3: obstacle vehicle field, eq. (26)-(29) (normal style, {speed:g} m/s)", fontsize=10)
    paths.append(_save(fig, out / f"fig3_vehicle_field{ext}"))

    road = RoadField(3)
    x = np.linspace(0, 60, 121)
    y = np.linspace(-0.3, road.width + 0.3, 151)
    X, Y = np.meshgrid(x, y)
    fig = plt.figure(figsize=(8, 5.5))
    ax = fig.add_subplot(projection="3d")
    ax.plot_surface(X, Y, road_potential(Y, road), cmap="viridis", linewidth=0)
    ax.set_xlabel("X [m]"), ax.set_ylabel("Y [m] (lane 1 at the top)"), ax.set_zlabel("$P^{r}$ [-]")
    ax.set_title("Fig. 4: road field, eq. (30), three lanes", fontsize=10)
    paths.append(_save(fig, out / f"fig4_road_field{ext}"))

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
    paths.append(_save(fig, out / f"fig5_combined_field{ext}"))

    paths.append(_save(style_fields_figure(speed, names), out / f"fig6_styles{ext}"))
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
