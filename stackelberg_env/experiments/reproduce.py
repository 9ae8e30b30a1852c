"""Reproduction of the paper's Section VI: Cases 1-3 under every style setting.

:func:`reproduce` runs the nine episodes, writes ``summary.json`` and the figures, and returns the
summary; ``stackelberg-sim reproduce --out DIR`` calls it.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

__all__ = ["REPRODUCTION_RUNS", "OBSTACLE_OF_CASE", "format_table", "reproduce"]

# (case, scenario name, styles) of Section VI
REPRODUCTION_RUNS: tuple[tuple[str, dict[str, str]], ...] = (
    ("case1", {"V2": "aggressive"}),
    ("case1", {"V2": "normal"}),
    ("case1", {"V2": "cautious"}),
    ("case2", {"V1": "aggressive"}),
    ("case2", {"V1": "normal"}),
    ("case2", {"V1": "cautious"}),
    ("case3", {"V2": "aggressive", "V4": "aggressive"}),
    ("case3", {"V2": "aggressive", "V4": "normal"}),
    ("case3", {"V2": "normal", "V4": "normal"}),
)

OBSTACLE_OF_CASE = {"case1": "V2", "case2": "V1", "case3": "V4"}



def format_table(runs: list[dict]) -> str:
    head = f"{'case':6} {'styles':28} {'lane changes (t_start-t_end s, X_end m, from->to)':52} {'final':5} {'gap m':>6} {'TTC s':>6} {'coll':>4} {'ms':>5}  (ms: median host planner time per step)"
    lines = [head, "-" * len(head)]
    for r in runs:
        styles = ", ".join(f"{k}={v}" for k, v in r["styles"].items())
        ch = "; ".join(f"{c['t_start']:.1f}-{c['t_end']:.1f}, {c['x_end']:.0f}, {c['from_lane']}->{c['to_lane']}" for c in r["lane_changes"]) or "none"
        lines.append(
            f"{r['case']:6} {styles:28} {ch:52} {r['final_lane']:5d} {r['min_gap_m']:6.1f} {r['min_ttc_s']:6.1f} {'yes' if r['collision'] else 'no':>4} {r['planner_ms_median']:5.1f}"
        )
    return "\n".join(lines)



def reproduce(out: Path, quiet: bool = False) -> dict:
    """Run the nine Section VI episodes; write ``out/summary.json`` and the PNG figures; return the summary."""
    from tqdm import tqdm

    from stackelberg_env.rollout import episode
    from stackelberg_env.rollout.metrics import summarize
    from stackelberg_env.viz.figures import plot_fields, plot_paths, plot_time_series

    start = time.perf_counter()
    runs, by_case = [], {}
    for case, styles in tqdm(REPRODUCTION_RUNS, desc="reproducing Section VI", unit="run", disable=quiet or None):
        tr = episode.run_episode(case, styles)
        runs.append(summarize(tr, case, styles))
        by_case.setdefault(case, []).append((styles, tr))
    elapsed = time.perf_counter() - start
    figures = []
    for case, items in by_case.items():
        figures.append(plot_paths(case, items, out / f"{case}_paths.png"))
        figures.append(plot_time_series(case, items, OBSTACLE_OF_CASE[case], out / f"{case}_time_series.png"))
    figures.extend(plot_fields(out))
    summary = {"runs": runs, "elapsed_s": round(elapsed, 2), "figures": [p.name for p in figures]}
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    return summary
