"""--format png|pdf|svg: reproduce, sweep and compare write their figures as files of that type."""

import sys

import pytest

from stackelberg_env.cli import main as cli_main

MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "pdf": b"%PDF"}


def _is_type(path, fmt):
    head = path.read_bytes()[:600]
    if fmt == "svg":
        return head.startswith(b"<?xml") and b"<svg" in head
    return head.startswith(MAGIC[fmt])


@pytest.mark.parametrize("fmt", ["pdf", "svg"])
def test_compare_writes_its_figure_in_the_format(tmp_path, monkeypatch, fmt):
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parents[1] / "experiments"))
    try:
        from test_compare_outputs import SCENES, fake_row
    finally:
        sys.path.pop(0)
    from stackelberg_env.experiments import compare as cmp

    monkeypatch.setattr(cmp, "run_compare_point", fake_row)
    cmp.run_compare(["stackelberg", "nash"], "style", SCENES, tmp_path, workers=1, progress=False, n_boot=50, decisions=False, fmt=fmt)
    assert _is_type(tmp_path / f"compare.{fmt}", fmt)
    assert not (tmp_path / "compare.png").exists()


def test_reproduce_figure_tasks_write_the_format(tmp_path):
    from stackelberg_env import run_episode
    from stackelberg_env.experiments.reproduce import _render

    runs = [({"V2": "normal"}, run_episode("case1", {"V2": "normal"}, max_steps=20))]
    kind, case, paths = _render(("paths", "case1", runs, tmp_path, "svg"))
    assert [p.name for p in paths] == ["case1_paths.svg", "case1_space_time.svg"]
    assert all(_is_type(p, "svg") for p in paths)
    _, _, paths = _render(("time_series", "case1", runs, tmp_path, "pdf"))
    assert [p.name for p in paths] == ["case1_time_series.pdf"] and _is_type(paths[0], "pdf")


def test_sweep_phase_plots_take_the_format(tmp_path):
    from stackelberg_env.experiments.phase import plot_file_name

    assert plot_file_name(("V1.x", None, None, "final_lane"), "pdf") == "phase_final_lane__V1.x.pdf"
    with pytest.raises(ValueError, match="png, pdf, svg"):
        plot_file_name(("V1.x", None, None, "final_lane"), "jpg")


@pytest.mark.slow
def test_sweep_command_writes_svg_phase_plots(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text('base = "case1"\nduration_s = 0.5\n[grid]\n"V1.x" = [40, 50]\n')
    assert cli_main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--workers", "1", "--format", "svg", "--quiet"]) == 0
    plots = sorted((tmp_path / "o").glob("phase_*"))
    assert plots and all(p.suffix == ".svg" and _is_type(p, "svg") for p in plots)


@pytest.mark.slow
def test_reproduce_command_writes_pdf_figures(tmp_path, capsys, monkeypatch):
    from stackelberg_env.experiments import reproduce as rep

    monkeypatch.setattr(rep, "REPRODUCTION_RUNS", (("case1", {"V2": "normal"}),))
    assert cli_main(["reproduce", "--out", str(tmp_path), "--workers", "1", "--format", "pdf", "--quiet"]) == 0
    figures = sorted(tmp_path.glob("*.pdf"))
    assert {p.name for p in figures} >= {"case1_paths.pdf", "case1_space_time.pdf", "case1_time_series.pdf", "fig6_styles.pdf"}
    assert all(_is_type(p, "pdf") for p in figures) and not list(tmp_path.glob("*.png"))
