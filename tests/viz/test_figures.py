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
        assert len(texts) == len(tr.names) + 2  # the vehicles, the time-dot entry and the start marker
        assert "start (t = 0)" in texts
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


@pytest.mark.slow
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


MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "pdf": b"%PDF", "svg": b"<svg"}


def _is_type(path, fmt):
    head = path.read_bytes()[:600]
    return head.startswith(MAGIC[fmt]) if fmt != "svg" else (MAGIC["svg"] in head and head.lstrip().startswith(b"<?xml"))


@pytest.mark.parametrize("fmt", ["png", "pdf", "svg"])
def test_each_format_writes_a_file_of_that_type(tmp_path, case3_runs, fmt):
    from stackelberg_env.viz.figures import plot_space_time

    for plot in (lambda p: plot_paths("case3", case3_runs, p), lambda p: plot_space_time("case3", case3_runs, p),
                 lambda p: plot_time_series("case3", case3_runs, "V4", p)):
        path = plot(tmp_path / f"f.{fmt}")
        assert _is_type(path, fmt), (fmt, path.read_bytes()[:40])
    assert not plt.get_fignums()


def test_pdf_and_svg_are_the_same_bytes_when_drawn_again(tmp_path, case3_runs):
    """No creation date in the files: the same figure gives the same bytes (as PNGs always did)."""
    for fmt in ("pdf", "svg"):
        a = plot_paths("case3", case3_runs[:1], tmp_path / f"a.{fmt}").read_bytes()
        b = plot_paths("case3", case3_runs[:1], tmp_path / f"b.{fmt}").read_bytes()
        assert a == b, fmt


def test_fields_take_the_format_and_a_bad_one_is_refused(tmp_path):
    from stackelberg_env.viz.figures import figure_suffix

    with pytest.raises(ValueError, match="--format must be one of png, pdf, svg"):
        figure_suffix("jpg")
    with pytest.raises(ValueError, match="png, pdf, svg"):
        plot_fields(tmp_path, fmt="gif")
    assert not plt.get_fignums()


def test_vehicles_of_one_lane_do_not_hide_each_other(case3_runs):
    """Each path is drawn path_offsets apart from the others (was: the host drawn over V4 in lane 3)."""
    from stackelberg_env.viz.figures import PATH_OFFSET_M, path_offsets

    fig = paths_figure("case3", case3_runs)
    for ax, (_, tr) in zip(fig.axes, case3_runs):
        drawn = {ln.get_gid().split(":")[1]: np.asarray(ln.get_ydata(), float) for ln in ax.get_lines() if (ln.get_gid() or "").startswith("path:")}
        offsets = path_offsets(len(tr.names))
        for j, name in enumerate(tr.names):
            np.testing.assert_allclose(drawn[name], tr.y[:, j] + offsets[j])
        lanes = figures.lane_of(tr)
        for a in range(len(tr.names)):
            for b in range(a + 1, len(tr.names)):
                same = (lanes[:, a] == lanes[:, b]) & (lanes[:, a] > 0)
                ya, yb = tr.y[same, a] + offsets[a], tr.y[same, b] + offsets[b]
                # two vehicles in one lane at the same Y are drawn at least one offset apart
                both_centred = np.abs(tr.y[same, a] - tr.y[same, b]) < 1e-6
                assert np.all(np.abs(ya - yb)[both_centred] >= PATH_OFFSET_M - 1e-9)
    plt.close(fig)


def _extents(fig, texts):
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    return [t.get_window_extent(renderer) for t in texts]


def test_path_labels_sit_above_every_line_and_do_not_overlap(case3_runs):
    fig = paths_figure("case3", case3_runs)
    for ax in fig.axes:
        labels = [t for t in ax.texts if (t.get_gid() or "") == "time" or (t.get_gid() or "").startswith("name:")]
        assert len([t for t in labels if t.get_gid() == "time"]) >= 3
        top_line = max(ln.get_zorder() for ln in ax.get_lines())
        for t in labels:
            assert t.get_zorder() > top_line and t.get_bbox_patch() is not None, t.get_text()  # drawn over the paths, on a box
            assert t.get_fontsize() >= 7.5
        boxes = _extents(fig, [t for t in labels if t.get_gid() == "time"])
        for i in range(len(boxes)):
            for k in range(i + 1, len(boxes)):
                assert not boxes[i].overlaps(boxes[k])
    plt.close(fig)


def test_space_time_draws_each_vehicle_in_the_lanes_it_drove_and_the_gap(case3_runs):
    from stackelberg_env.viz.figures import leader_gap, space_time_figure

    fig = space_time_figure("case3", case3_runs)
    _, tr = case3_runs[0]
    n_lanes = tr.scenario.n_lanes
    row = fig.axes[: n_lanes + 1]
    lanes = figures.lane_of(tr)
    for j, name in enumerate(tr.names):
        panels = [lane for lane in range(1, n_lanes + 1) if any(ln.get_gid() == f"st:{name}:{lane}" for ln in row[lane - 1].get_lines())]
        assert panels == sorted(set(lanes[:, j][lanes[:, j] > 0].tolist())), name
        points = sum(np.isfinite(ln.get_ydata()).sum() for ax in row for ln in ax.get_lines() if ln.get_gid() and ln.get_gid().startswith(f"st:{name}:"))
        assert points == np.isfinite(tr.x[:, j]).sum()  # every cycle drawn once, in one lane
    assert set(lanes[:, 0]) >= {2, 3}  # the host changed lane in this run: it is in two panels
    gap, leader = leader_gap(tr)
    v1 = tr.names.index("V1")
    expected = tr.x[0, v1] - tr.x[0, 0] - 0.5 * (tr.scenario.vehicles[0].length + tr.scenario.vehicles[v1].length)
    assert leader[0] == v1 and gap[0] == pytest.approx(expected)  # by hand: V1 leads the host at t = 0
    gap_lines = [ln for ln in row[-1].get_lines() if (ln.get_gid() or "").startswith("gap:")]
    assert [ln.get_gid() for ln in gap_lines] == ["gap:V1"]
    np.testing.assert_allclose(np.asarray(gap_lines[0].get_ydata(), float), np.where(leader == v1, gap, np.nan))
    assert tuple(np.round(to_rgb(gap_lines[0].get_color()), 6)) == tuple(np.round(colour_of("V1", v1), 6))
    plt.close(fig)


def test_compare_decision_panel_labels_do_not_overlap_and_a_x_is_labelled_exact():
    from stackelberg_env.experiments import compare as cmp
    from stackelberg_env.experiments.compare import Scene

    scenes = [Scene(f"random[seed={s}]", None, (), s) for s in (0, 1)]
    runs = cmp.compare_runs(["stackelberg", "nash", "level-k", "mobil"], "style,idm", scenes)
    rows = []
    for r in runs:
        row = {k: None for k in cmp.COLUMNS}
        row.update(host_model=r["host_model"], follower_model=r["follower_model"], scene=r["scene"].name, seed=r["scene"].seed, status="ok",
                   steps=10, n_lane_changes=0, faster_changes=0, n_settled_changes=0, host_collision=False, collision=False, off_road=False,
                   min_gap_m=5.0, min_ttc_s=999.0, host_mean_speed=15.0, host_cost=1.0, followers_cost=2.0, outcome="none")
        rows.append(row)
    rows = cmp.mark_differences(rows)
    shares = [{"baseline": "stackelberg", "model": m, "follower_model": f, "scenes": 2, "errors": 0, "steps": 40, "differ": d,
               "alpha_differ": a, "accel_differ": d, "intention_differ": 0.0}
              for m, d, a in (("nash", 0.0, 0.0), ("level-k", 0.1, 0.05), ("mobil", 1.0, 0.27)) for f in ("style", "idm")]
    fig = cmp.compare_figure(cmp.summarize(rows), rows, shares=shares)
    ax = next(a for a in fig.axes if a.get_title().startswith("host steps where the decision differs"))
    labels = [t for t in ax.get_xticklabels() if t.get_text()]
    assert len(labels) == 6
    boxes = _extents(fig, labels)
    for i in range(len(boxes) - 1):
        assert not boxes[i].overlaps(boxes[i + 1]), (labels[i].get_text(), labels[i + 1].get_text())
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend == ["lane (alpha)", "announced sides", "a_x (exact)"]
    assert "exactly" in ax.get_xlabel()
    # MOBIL's bars: lane 27 %, a_x 100 %, and no combined "alpha or a_x" bar that is 100 % whatever the lanes do
    mobil = sorted(round(p.get_height(), 6) for p in ax.patches if abs(p.get_x() + p.get_width() / 2 - 4) < 0.5)
    assert mobil == [0.0, 27.0, 100.0]
    plt.close(fig)


def test_each_vehicle_has_one_path_one_row_of_dots_and_one_start_square(case3_runs):
    fig = paths_figure("case3", case3_runs)
    for ax, (_, tr) in zip(fig.axes, case3_runs):
        lines = ax.get_lines()
        for name in tr.names:
            assert len([ln for ln in lines if ln.get_gid() == f"path:{name}"]) == 1, name
            assert len([ln for ln in lines if ln.get_gid() == f"start:{name}" and ln.get_marker() == "s"]) == 1, name
            assert len([t for t in ax.texts if t.get_gid() == f"name:{name}"]) == 1, name
        dots = [ln for ln in lines if ln.get_marker() == "o" and ln.get_linestyle() == "None"]
        assert len(dots) == len(tr.names)
    plt.close(fig)
