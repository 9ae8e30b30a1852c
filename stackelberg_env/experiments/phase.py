"""Phase diagrams of a sweep: heatmaps of one outcome over two axes, one panel per value of a third.

A request reads ``X,Y[,FACET]:OUTCOME`` (``X:OUTCOME`` gives one row). A cell
shows the mean of the outcome over the valid runs that fall in it (the axes
not plotted are averaged over); booleans show the fraction true, and
``first_change_dir`` maps left/none/right to -1/0/+1. Sampled axes are binned
(8 equal bins over their range; integer axes with at most 12 values keep one
column per value). Grey cells: only invalid or failed runs; "-": no value
(for first_change_t and x_end_last_change: "none", no lane change).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .sweep_spec import Axis, SweepSpec

__all__ = ["PLOT_OUTCOMES", "PhaseTable", "check_plot_requests", "default_plot_request", "phase_table", "plot_phase", "write_phase_plots"]

PLOT_OUTCOMES = {
    "n_lane_changes": "number of host lane changes",
    "first_change_t": "start of the first lane change [s]",
    "first_change_dir": "first lane change (-1 left, 0 none, +1 right)",
    "x_end_last_change": "X at the end of the last lane change [m]",
    "final_lane": "host's final lane (1 = leftmost)",
    "collision": "collision rate",
    "off_road": "road departure rate",
    "min_gap_m": "min bumper gap in the host's path [m]",
    "min_ttc_s": "smallest time to collision [s]",
    "host_cost": "host's summed cost",
}
_FIELD_LABELS = {
    "x": "initial X [m]",
    "speed": "initial speed [m/s]",
    "desired_speed": "desired speed [m/s]",
    "lane": "initial lane",
    "style": "style",
    "reactive": "reactive",
    "length": "length [m]",
    "width": "width [m]",
}
_SCENARIO_LABELS = {
    "speed_limit": "speed limit [m/s]",
    "duration_s": "duration [s]",
    "dt": "sampling time [s]",
    "lane_width": "lane width [m]",
    "min_headway": "min headway [m]",
    "n_lanes": "number of lanes",
}
N_BINS = 8
MAX_WIDTH_IN = 13.0
_INTEGER_OUTCOMES = ("n_lane_changes", "final_lane")
# outcomes that are empty when the host never changed lane
_NO_CHANGE_EMPTY = ("first_change_t", "x_end_last_change")

Request = tuple[str, "str | None", "str | None", str]


def axis_label(axis: Axis) -> str:
    """Readable label of an axis, e.g. "V1.x" -> "V1 initial X [m]"."""
    t = axis.target
    if t[0] == "vehicle":
        return f"{t[1]} {_FIELD_LABELS[t[2]]}"
    if t[0] == "scenario":
        return _SCENARIO_LABELS.get(t[1], t[1])
    return axis.key


def default_plot_request(spec: SweepSpec) -> Request | None:
    """Two numeric varying axes as X and Y (else whatever varies), the next categorical one as facet."""
    varying = [a for a in spec.axes if a.sampled and a.low != a.high or not a.sampled and len(a.values) > 1]
    if not varying:
        return None
    numeric = [a for a in varying if a.kind in (int, float)]
    order = numeric + [a for a in varying if a not in numeric]
    x, y = order[0], order[1] if len(order) > 1 else None
    rest = [a for a in varying if a is not x and a is not y]
    rest.sort(key=lambda a: a.kind in (int, float))  # categorical first
    return (x.key, y.key if y else None, rest[0].key if rest else None, "n_lane_changes")


def check_plot_requests(spec: SweepSpec, requests: Sequence[str] | None) -> list[Request]:
    """Parse and check plot requests against the spec's axes (None = the default one)."""
    if requests is None:
        default = default_plot_request(spec)
        return [default] if default else []
    keys = [a.key for a in spec.axes]
    out = []
    for text in requests:
        if not isinstance(text, str) or text.count(":") != 1:
            raise ValueError(f"plot {text!r}: expected X,Y[,FACET]:OUTCOME, e.g. {','.join(keys[:3])}:n_lane_changes")
        where, outcome = (s.strip() for s in text.split(":"))
        names = [s.strip() for s in where.split(",")]
        if not 1 <= len(names) <= 3 or len(set(names)) != len(names):
            raise ValueError(f"plot {text!r}: give 1 to 3 distinct axes before the colon")
        for n in names:
            if n not in keys:
                raise ValueError(f"plot {text!r}: {n!r} is not an axis of this sweep; axes: {', '.join(keys)}")
        if outcome not in PLOT_OUTCOMES:
            raise ValueError(f"plot {text!r}: unknown outcome {outcome!r}; allowed: {', '.join(PLOT_OUTCOMES)}")
        names += [None] * (3 - len(names))
        out.append((names[0], names[1], names[2], outcome))
    return out


def _levels(axis: Axis | None) -> tuple[list[str], Any]:
    """Tick labels and a function value -> level index for one plotted axis."""
    if axis is None:
        return [""], lambda v: 0
    if not axis.sampled:
        values = sorted(axis.values) if axis.kind in (int, float) else list(axis.values)
        index = {v: i for i, v in enumerate(values)}
        return [_fmt_level(v) for v in values], lambda v: index.get(v)
    lo, hi = axis.low, axis.high
    if axis.kind is int and hi - lo < 12:
        return [str(v) for v in range(int(lo), int(hi) + 1)], lambda v: int(v) - int(lo)
    edges = np.linspace(lo, hi, N_BINS + 1)
    labels = [f"{0.5 * (a + b):.3g}" for a, b in zip(edges[:-1], edges[1:])]
    return labels, lambda v: min(int((v - lo) / (hi - lo) * N_BINS), N_BINS - 1) if hi > lo else 0


def _fmt_level(v: Any) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def _numeric(outcome: str, value: Any) -> float:
    if value is None:
        return math.nan
    if outcome == "first_change_dir":
        return {"left": -1.0, "none": 0.0, "right": 1.0}[value]
    return float(value)


@dataclass(frozen=True)
class PhaseTable:
    """What a phase diagram shows, arrays of shape (facets, y levels, x levels).

    mean : mean outcome over the valid runs of a cell (NaN: no valid run or no value)
    runs : number of runs in the cell; valid : whether one of them has status "ok"
    """

    x_labels: list[str]
    y_labels: list[str]
    f_labels: list[str]
    mean: np.ndarray
    runs: np.ndarray
    valid: np.ndarray


def phase_table(spec: SweepSpec, rows: list[dict], request: Request) -> PhaseTable:
    """Bin ``rows`` (from :func:`load_results`) by the request's axes and average its outcome per cell."""
    x_key, y_key, f_key, outcome = request
    by_key = {a.key: a for a in spec.axes}
    x_ax, y_ax, f_ax = (by_key.get(k) if k else None for k in (x_key, y_key, f_key))
    x_labels, x_of = _levels(x_ax)
    y_labels, y_of = _levels(y_ax)
    f_labels, f_of = _levels(f_ax)
    shape = (len(f_labels), len(y_labels), len(x_labels))
    total, count, runs = np.zeros(shape), np.zeros(shape), np.zeros(shape, dtype=int)
    valid = np.zeros(shape, dtype=bool)
    for r in rows:
        idx = (f_of(r[f_key]) if f_key else 0, y_of(r[y_key]) if y_key else 0, x_of(r[x_key]))
        if None in idx:
            continue
        runs[idx] += 1
        if r["status"] != "ok":
            continue
        valid[idx] = True
        v = _numeric(outcome, r[outcome])
        if math.isfinite(v):
            total[idx] += v
            count[idx] += 1
    mean = np.full(shape, np.nan)
    np.divide(total, count, out=mean, where=count > 0)
    return PhaseTable(x_labels, y_labels, f_labels, mean, runs, valid)


def _colour_scale(outcome: str, mean: np.ndarray) -> tuple[float, float, str]:
    """(vmin, vmax, colormap) of an outcome's heatmap."""
    finite = mean[np.isfinite(mean)]
    if outcome == "first_change_dir":
        return -1.0, 1.0, "coolwarm"
    if outcome in ("collision", "off_road"):
        return 0.0, 1.0, "Reds"
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    if vmax - vmin < 1e-12:
        vmin, vmax = vmin - 0.5, vmax + 0.5
    return vmin, vmax, "viridis"


def _draw_panel(ax, k: int, table, outcome: str, scale: tuple, axes_of: tuple, cell_w: float, annotate: bool):
    """Panel ``k`` (one facet value) of a phase diagram; returns its image for the colorbar."""
    import matplotlib
    import matplotlib.patches

    vmin, vmax, cmap = scale
    x_ax, y_ax, f_ax = axes_of
    x_labels, y_labels, f_labels, mean = table.x_labels, table.y_labels, table.f_labels, table.mean
    seen, valid_runs = table.runs, table.valid
    data = np.ma.masked_invalid(mean[k])
    cm = matplotlib.colormaps[cmap].with_extremes(bad="white")
    image = ax.imshow(data, origin="lower", aspect="auto", cmap=cm, vmin=vmin, vmax=vmax, interpolation="nearest")
    for j in range(len(y_labels)):
        for i in range(len(x_labels)):
            if seen[k, j, i] and not valid_runs[k, j, i]:
                ax.add_patch(matplotlib.patches.Rectangle((i - 0.5, j - 0.5), 1, 1, color="0.75"))
                if annotate:
                    ax.text(i, j, "invalid", ha="center", va="center", fontsize=6, color="0.3")
            elif annotate and seen[k, j, i]:
                v = mean[k, j, i]
                text = f"{v:.3g}" if math.isfinite(v) else ("none" if outcome in _NO_CHANGE_EMPTY else "-")
                dark = math.isfinite(v) and (v - vmin) / (vmax - vmin) < 0.5 and cmap == "viridis"
                ax.text(i, j, text, ha="center", va="center", fontsize=7 if cell_w < 0.45 else 8, color="white" if dark else "black")
    ax.set_xticks(range(len(x_labels)), x_labels, rotation=45 if len(x_labels) * max(map(len, x_labels)) * 0.09 > len(x_labels) * cell_w else 0)
    ax.set_xlabel(axis_label(x_ax))
    if y_ax is not None:
        ax.set_yticks(range(len(y_labels)), y_labels)
        ax.set_ylabel(axis_label(y_ax))
    else:
        ax.set_yticks([])
    if f_ax is not None:
        ax.set_title(f"{axis_label(f_ax)} = {f_labels[k]}")
    return image


def plot_phase(spec: SweepSpec, rows: list[dict], request: Request, path: str | Path) -> Path:
    """Draw one phase diagram of ``rows`` (from :func:`load_results`) to a PNG at ``path``."""
    import matplotlib
    import matplotlib.patches
    import matplotlib.ticker
    from matplotlib.figure import Figure

    x_key, y_key, f_key, outcome = request
    by_key = {a.key: a for a in spec.axes}
    x_ax, y_ax, f_ax = (by_key.get(k) if k else None for k in (x_key, y_key, f_key))
    table = phase_table(spec, rows, request)
    x_labels, y_labels, f_labels, mean = table.x_labels, table.y_labels, table.f_labels, table.mean
    vmin, vmax, cmap = _colour_scale(outcome, mean)
    n_panels = len(f_labels)
    ncols = min(n_panels, 3)
    nrows = math.ceil(n_panels / ncols)
    # cells as large as readable, the whole figure at most MAX_WIDTH_IN wide
    cell_w = max(0.2, min(0.6, (MAX_WIDTH_IN / ncols - 1.4) / len(x_labels)))
    cell_h = max(0.2, min(0.45, 0.8 * cell_w + 0.05))
    fig = Figure(figsize=(ncols * (len(x_labels) * cell_w + 1.4) + 1.2, nrows * (len(y_labels) * cell_h + 1.3) + 0.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()
    annotate = len(x_labels) * len(y_labels) <= 150
    image = None
    for k in range(len(axes)):
        ax = axes[k]
        if k >= n_panels:
            ax.set_visible(False)
            continue
        image = _draw_panel(ax, k, table, outcome, (vmin, vmax, cmap), (x_ax, y_ax, f_ax), cell_w, annotate)
    if image is not None:
        bar = fig.colorbar(image, ax=axes[:n_panels].tolist(), shrink=0.9)
        bar.set_label(PLOT_OUTCOMES[outcome])
        if outcome == "first_change_dir":
            bar.set_ticks([-1, 0, 1], labels=["left", "none", "right"])
        elif outcome in _INTEGER_OUTCOMES:
            bar.locator = matplotlib.ticker.MaxNLocator(integer=True)
            bar.update_ticks()
    note = " (none: the host never changed lane)" if outcome in _NO_CHANGE_EMPTY else ""
    fig.suptitle(f"{spec.base_label}: {PLOT_OUTCOMES[outcome]}{note}")
    from stackelberg_env.viz.figures import save_figure

    out = Path(path)
    save_figure(fig, out, 110)
    return out


def plot_file_name(request: Request, fmt: str = "png") -> str:
    """``phase_<outcome>__<x>[__<y>][__by_<facet>].<fmt>`` (png, pdf or svg), made safe and short by
    :func:`~stackelberg_env.viz.figures.safe_file_name` (a long vehicle name is cut and hashed)."""
    from stackelberg_env.viz.figures import safe_file_name

    x, y, f, outcome = request
    parts = [outcome, x] + ([y] if y else []) + ([f"by_{f}"] if f else [])
    from stackelberg_env.viz.formats import figure_suffix

    return safe_file_name("phase_" + "__".join(parts), figure_suffix(fmt, "fmt"))


def write_phase_plots(out_dir: Path, spec: SweepSpec, requests: list[Request], rows: list[dict], fmt: str = "png") -> list[Path]:
    """Draw every request into ``out_dir`` as ``fmt`` files; returns the written paths."""
    return [plot_phase(spec, rows, r, Path(out_dir) / plot_file_name(r, fmt)) for r in requests] if rows else []
