"""Figures on roads beyond a straight segment (issue 26): the paths on the real road.

:func:`road_paths_figure` draws, for each run, the road as it is in the plane (bends, the
acceleration lane with its ramp and its end, a dropped lane) and every vehicle's path on it, with a
dot every ``mark_every_s`` seconds; :func:`plot_merge_figures` writes one such figure per mainline
style of the ``merge`` scenario. Colours and line styles are those of :mod:`stackelberg_env.viz.figures`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from planners.road import RoadGeometry  # noqa: E402

from stackelberg_env.rollout.recorder import Trajectory  # noqa: E402
from stackelberg_env.viz.figures import PATH_OFFSET_M, STYLE_LINESTYLES, colour_of, path_offsets, save_figure  # noqa: E402
from stackelberg_env.viz.formats import figure_suffix  # noqa: E402

__all__ = ["road_paths_figure", "plot_merge_figures", "draw_road_lines"]


def _geometry(tr: Trajectory) -> RoadGeometry:
    sc = tr.scenario
    return sc.road if sc.road is not None else RoadGeometry(sc.n_lanes, sc.lane_width)


def draw_road_lines(ax: plt.Axes, geometry: RoadGeometry, s_lo: float, s_hi: float) -> None:
    """The road between s = ``s_lo`` and ``s_hi`` [m] in the plane: the surface, the edges (the right
    one following the lanes that exist), dashed lane marks, a red bar at each lane end and the ramp
    of each lane that begins (80 m, joining from the right)."""
    s = np.linspace(s_lo, s_hi, max(2, int((s_hi - s_lo) / 2.0)))
    right, left = geometry.right_edge(s), np.full(s.shape, geometry.width)
    xl, yl = geometry.to_xy(s, left)
    xr, yr = geometry.to_xy(s, right)
    ax.fill(np.concatenate([xl, xr[::-1]]), np.concatenate([yl, yr[::-1]]), color="0.93", zorder=0, lw=0)
    ax.plot(xl, yl, color="k", lw=1.2, zorder=1)
    ax.plot(xr, yr, color="k", lw=1.2, zorder=1)
    count = geometry.lanes_at(s)
    for k in range(1, geometry.n_lanes):
        d = np.where(count >= k + 1, (geometry.n_lanes - k) * geometry.lane_width, np.nan)
        x, y = geometry.to_xy(s, np.nan_to_num(d, nan=0.0))
        ax.plot(np.where(np.isnan(d), np.nan, x), np.where(np.isnan(d), np.nan, y), color="0.6", lw=0.8, ls=(0, (6, 6)), zorder=1)
    for lane, end in geometry.lane_ends():
        if s_lo <= end <= s_hi:
            top = (geometry.n_lanes - lane + 1) * geometry.lane_width
            x, y = geometry.to_xy(np.array([end, end]), np.array([float(geometry.right_edge(end - 1e-6)), top]))
            ax.plot(x, y, color="tab:red", lw=3, zorder=2, solid_capstyle="butt")
            ax.annotate(f"lane {lane} ends", (x[0], y[0]), xytext=(4, -2), textcoords="offset points", fontsize=7, color="tab:red", va="top")
    for span in geometry.spans:
        if np.isfinite(span.begin) and s_lo < span.begin < s_hi:
            w, top = geometry.lane_width, (geometry.n_lanes - span.lane + 1) * geometry.lane_width
            sr = np.linspace(span.begin - 80.0, span.begin, 21)
            drop = np.linspace(1.5 * w, 0.0, sr.size)
            x, y = geometry.to_xy(sr, top - w - drop)
            ax.plot(x, y, color="k", lw=1.2, zorder=1)


def _draw_paths(ax: plt.Axes, tr: Trajectory, geometry: RoadGeometry, every: int) -> None:
    """Every vehicle's path, drawn :func:`~stackelberg_env.viz.figures.path_offsets` apart across the
    road (0.2 m per vehicle) so that vehicles of one lane do not hide each other."""
    for j, (name, offset) in enumerate(zip(tr.names, path_offsets(len(tr.names)))):
        ok = np.flatnonzero(np.isfinite(tr.x[:, j]))
        if not ok.size:
            continue
        x, y = geometry.to_xy(tr.x[ok, j], tr.y[ok, j] + float(offset))
        colour, style = colour_of(name, j), tr.styles[j]
        label = f"{name} (host)" if j == 0 else f"{name} {style}"
        ax.plot(x, y, color=colour, lw=2.2 if j == 0 else 1.6, ls=STYLE_LINESTYLES.get(style, "-."), label=label, zorder=3 if j == 0 else 2)
        marks = np.flatnonzero(ok % every == 0)
        ax.plot(x[marks], y[marks], "o", color=colour, ms=3, zorder=4)
        ax.plot(x[0], y[0], "s", color=colour, ms=4, zorder=4)
        if j == 0:
            for k in marks[1:]:
                ax.annotate(f"{tr.t[ok[k]]:.0f} s", (x[k], y[k]), xytext=(0, -5), textcoords="offset points", fontsize=7, color=colour, ha="center", va="top")


def road_paths_figure(title: str, runs: Sequence[tuple[str, Trajectory]], mark_every_s: float = 2.0) -> plt.Figure:
    """One panel per (label, trajectory): the road in the plane and every vehicle's path on it
    (X, Y in metres; on a straight road X = s, Y = d; a bend at equal scales), a dot every ``mark_every_s`` s (the host's
    labelled with the time) and a square at the start. Lane 1 is the leftmost, at the top."""
    fig, axes = plt.subplots(len(runs), 1, figsize=(12, 2.4 * len(runs) + 0.5), squeeze=False)
    for ax, (label, tr) in zip(axes[:, 0], runs):
        geometry = _geometry(tr)
        s_lo, s_hi = float(np.nanmin(tr.x)) - 10.0, float(np.nanmax(tr.x)) + 10.0
        draw_road_lines(ax, geometry, s_lo, s_hi)
        dt = float(tr.t[1] - tr.t[0]) if len(tr.t) > 1 else tr.scenario.dt
        _draw_paths(ax, tr, geometry, max(1, int(round(mark_every_s / dt))))
        events = ", ".join(f"{e['kind']} {'/'.join(e['vehicles'])} at {e['t']:.1f} s" for e in tr.events) or "no collision, nobody at a lane end"
        ax.set_title(f"{title}: {label}  ({events})", fontsize=9, loc="left")
        ax.set_ylabel("Y [m]")
        if geometry.curved:  # the true shape of the bend
            ax.set_aspect("equal", adjustable="datalim")
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    axes[-1, 0].set_xlabel(f"X [m]   (dots every {mark_every_s:g} s, the host's labelled with t; squares: start; lane 1 = leftmost; paths {PATH_OFFSET_M:g} m apart per vehicle)")
    fig.tight_layout()
    return fig


def plot_merge_figures(out: "str | Path", styles: Sequence[str] = ("aggressive", "normal", "cautious"), fmt: str = "png") -> list[Path]:
    """Run the ``merge`` scenario once per mainline style of V1 and write ``merge_<style>.<fmt>`` (one
    :func:`road_paths_figure` each) to ``out``; returns the paths."""
    from stackelberg_env.rollout.episode import run_episode

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for style in styles:
        tr = run_episode("merge", styles={"V1": style})
        fig = road_paths_figure("merge", [(f"V1 {style}", tr)])
        path = out / f"merge_{style}{figure_suffix(fmt)}"
        save_figure(fig, path, 120)
        plt.close(fig)
        written.append(path)
    return written
