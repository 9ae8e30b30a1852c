"""Figure file names stay short enough to save (a 200-character vehicle name), readable and distinct."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from stackelberg_env.experiments.phase import plot_file_name  # noqa: E402
from stackelberg_env.viz.figures import MAX_FILE_NAME, safe_file_name  # noqa: E402

LONG = "V" + "x" * 199


def test_long_vehicle_name_gives_a_name_that_saves(tmp_path):
    name = plot_file_name((f"{LONG}.x", f"{LONG}.speed", f"{LONG}.style", "n_lane_changes"))
    assert len(name.encode()) <= MAX_FILE_NAME and name.startswith("phase_n_lane_changes__Vxxx") and name.endswith(".png")
    fig = plt.figure(figsize=(1, 1))
    fig.savefig(tmp_path / name)
    plt.close(fig)
    assert (tmp_path / name).stat().st_size > 0


def test_truncated_names_stay_distinct_and_short_names_are_kept():
    a = plot_file_name((f"{LONG}a.x", None, None, "n_lane_changes"))
    b = plot_file_name((f"{LONG}b.x", None, None, "n_lane_changes"))
    assert a != b and len(a) == len(b) <= MAX_FILE_NAME
    assert plot_file_name(("V1.x", "V2.x", "V2.style", "n_lane_changes")) == "phase_n_lane_changes__V1.x__V2.x__by_V2.style.png"
    assert safe_file_name("case1 paths/ä", ".png") == "case1-paths--.png"
