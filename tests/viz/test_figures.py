"""Figures: PNGs are written; one colour per vehicle across every figure; styles in the legend."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.figure  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.colors import to_rgb  # noqa: E402
from PIL import Image  # noqa: E402

from planners.potential_field import vehicle_potential  # noqa: E402
from styles import get_style  # noqa: E402
from stackelberg_env import run_episode  # noqa: E402
from stackelberg_env.rollout.metrics import lane_changes  # noqa: E402
from stackelberg_env.viz import figures  # noqa: E402
from stackelberg_env.viz.figures import (  # noqa: E402
    colour_of, paths_figure, plot_fields, plot_paths, plot_time_series, style_fields_figure, time_series_figure,
)
from stackelberg_env.viz.render import HOST_COLOUR, vehicle_colour  # noqa: E402


@pytest.fixture(scope="module")
def case3_runs():
    settings = ({"V2": "aggressive", "V4": "normal"}, {"V2": "normal", "V4": "normal"})
    return [(s, run_episode("case3", s)) for s in settings]


def _lines(fig, prefix):
    return [(ln.get_gid(), ln) for ax in fig.axes for ln in ax.get_lines() if (ln.get_gid() or "").startswith(prefix)]


def test_identity_colours_are_distinct_and_the_host_is_blue():
    assert vehicle_colour("HV", 0) == HOST_COLOUR
    names = [f"V{k}" for k in range(1, 10)]
    assert len({vehicle_colour(n, k) for k, n in enumerate(names, start=1)}) == 9
    assert HOST_COLOUR not in {vehicle_colour(n, k) for k, n in enumerate(names, start=1)}
    # a vehicle keeps its colour whatever row it is in (e.g. after another one left the world)
    assert vehicle_colour("V3", 1) == vehicle_colour("V3", 3)


def test_every_vehicle_has_one_colour_in_paths_and_time_series(case3_runs):
    fig_p = paths_figure("case3", case3_runs)
    fig_t = time_series_figure("case3", case3_runs, "V4")
    seen = {}
    for gid, ln in _lines(fig_p, "path:") + _lines(fig_t, "series:"):
        name = gid.split(":")[1]
        seen.setdefault(name, set()).add(tuple(np.round(to_rgb(ln.get_color()), 6)))
    plt.close(fig_p), plt.close(fig_t)
    assert set(seen) == {"HV", "V1", "V2", "V4"}
    for name, colours in seen.items():
        assert colours == {tuple(np.round(colour_of(name, case3_runs[0][1].names.index(name)), 6))}, name
    assert len({next(iter(c)) for c in seen.values()}) == 4  # four vehicles, four colours


def test_path_legend_names_each_vehicle_with_its_style_outside_the_road(case3_runs):
    fig = paths_figure("case3", case3_runs)
    assert len(fig.axes) == len(case3_runs)
    for ax, (styles, tr) in zip(fig.axes, case3_runs):
        texts = [t.get_text() for t in ax.get_legend().get_texts()]
        assert len(texts) == len(tr.names) + 1  # the vehicles and the time-dot entry
        for name, style in styles.items():
            assert f"{name} {style}" in texts
        # the legend's box is right of the axes (it does not cover the road)
        fig.canvas.draw()
        assert ax.get_legend().get_window_extent().x0 >= ax.get_window_extent().x1
        lanes = [t.get_text() for t in ax.texts if t.get_text().startswith("lane ")]
        assert lanes == ["lane 1", "lane 2", "lane 3"]
    plt.close(fig)


def test_path_time_dots_are_at_the_same_instants_for_everyone(case3_runs):
    fig = paths_figure("case3", case3_runs[:1], mark_every_s=2.0)
    ax = fig.axes[0]
    _, tr = case3_runs[0]
    dots = [ln for ln in ax.get_lines() if ln.get_marker() == "o" and ln.get_linestyle() == "None"]
    assert len(dots) == len(tr.names)
    for ln, j in zip(dots, range(len(tr.names))):
        k = np.arange(0, len(tr.t), 20)  # dt 0.1 s: every 20th cycle is every 2 s
        np.testing.assert_allclose(ln.get_xdata(), tr.x[k, j])
    plt.close(fig)


def test_time_series_shades_lane_changes_and_marks_decisions(case3_runs):
    fig = time_series_figure("case3", case3_runs, "V4")
    assert len([a for a in fig.axes if a.get_title()]) == 6
    ax = fig.axes[0]
    assert len(ax.patches) == sum(len(lane_changes(tr)) for _, tr in case3_runs)
    markers = [ln for ln in ax.get_lines() if ln.get_marker() == "v"]
    # each run changes lanes once here: one decision instant per run, where alpha turns non-zero
    expected = sorted(float(tr.t[np.flatnonzero(tr.alpha != 0)[0]]) for _, tr in case3_runs)
    assert sorted(float(m.get_xdata()[0]) for m in markers) == pytest.approx(expected)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any("V2 aggressive, V4 normal" in s for s in labels) and any("lane change" in s for s in labels)
    plt.close(fig)


def test_style_field_scale_holds_the_highest_peak_and_has_a_label():
    fig = style_fields_figure()
    xs, ys = np.meshgrid(np.linspace(-30, 30, 241), np.linspace(-5, 5, 101))
    peak = max(vehicle_potential(xs, ys, 0.0, 0.0, 15.0, get_style(s).field).max() for s in ("aggressive", "normal", "cautious"))
    cbar_ax = [a for a in fig.axes if a.get_label() == "<colorbar>"]
    assert len(cbar_ax) == 1
    assert "P^{ov}" in cbar_ax[0].get_ylabel()
    assert cbar_ax[0].get_ylim()[1] >= peak
    titles = [a.get_title() for a in fig.axes if a.get_label() != "<colorbar>"]
    assert [t.split(":")[0] for t in titles] == ["aggressive", "normal", "cautious"]
    plt.close(fig)


def test_plot_functions_write_pngs(tmp_path, case3_runs):
    p = plot_paths("case3", case3_runs, tmp_path / "p.png")
    q = plot_time_series("case3", case3_runs, "V4", tmp_path / "t.png")
    fields = plot_fields(tmp_path)
    assert [f.name for f in fields] == ["fig3_vehicle_field.png", "fig4_road_field.png", "fig5_combined_field.png", "fig6_styles.png"]
    for f in [p, q, *fields]:
        with Image.open(f) as im:
            arr = np.asarray(im.convert("RGB"))
        assert arr.shape[0] > 200 and arr.std() > 10
    assert not plt.get_fignums()  # every figure closed


def _write_all(folder, runs):
    folder.mkdir()
    plot_paths("case3", runs, folder / "p.png")
    plot_time_series("case3", runs, "V4", folder / "t.png")
    plot_fields(folder)
    return {p.name: p.read_bytes() for p in sorted(folder.glob("*.png"))}


def test_saving_writes_what_bbox_tight_writes_byte_for_byte(tmp_path, case3_runs, monkeypatch):
    """_save crops to the tight box without matplotlib's extra measuring draw; the files must not change."""
    shortcut = _write_all(tmp_path / "shortcut", case3_runs)
    monkeypatch.setattr(figures, "_tight_box", lambda fig: None)  # savefig(bbox_inches="tight") itself
    tight = _write_all(tmp_path / "tight", case3_runs)
    assert list(shortcut) == list(tight) and len(tight) == 6
    for name in tight:
        assert shortcut[name] == tight[name], name


def test_saving_a_2d_figure_draws_it_once(tmp_path, case3_runs, monkeypatch):
    draws = []
    original = matplotlib.figure.Figure.draw
    monkeypatch.setattr(matplotlib.figure.Figure, "draw", lambda self, renderer: draws.append(1) or original(self, renderer))
    plot_time_series("case3", case3_runs, "V4", tmp_path / "t.png")
    assert len(draws) == 1
    draws.clear()
    monkeypatch.setattr(figures, "_tight_box", lambda fig: None)
    plot_time_series("case3", case3_runs, "V4", tmp_path / "t2.png")
    assert len(draws) == 2  # what the shortcut saves: bbox_inches="tight" draws once more to measure


def test_3d_figures_take_matplotlibs_route():
    fig = plt.figure()
    fig.add_subplot(projection="3d")
    assert figures._tight_box(fig) is None
    plt.close(fig)
