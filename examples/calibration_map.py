"""How many of the nine Section VI outcomes hold as the calibrated parameters move.

    python examples/calibration_map.py [--json map.json] [--workers 2]
    python examples/calibration_map.py --joint [--samples 24] [--seed 0]   # joint moves

``--joint`` maps joint moves instead: every corner of the +-20% box of the four parameters whose
pairs lost outcomes (lane_speed_weight, target_gap_time, ahead_range, lane_exit_time; 16
corners), then ``--samples`` seeded uniform draws inside the +-20% box of all eight calibrated
parameters (those four plus target_gap_min, desire_margin, interaction_range and mpc.q_field).

For each parameter setting (one axis at a time, or the ahead_range x lane_exit_time grid) it runs
the nine episodes of ``stackelberg-sim reproduce`` and checks each run's qualitative outcome as
``tests/experiments/test_reproduce.py`` does: the lane changes (from -> to) and the final lane, the
order relations (Case 1: cautious starts its change before normal; Case 2: cautious ends its
return before normal), the slow-down behind the slow leader where the host stays or does not
return, and no collision or road departure. It also reports Case 2 normal's return X_end (the
paper: ~320 m). Deterministic: no timings in the output. ``--json FILE`` writes strict JSON:
``{"produced_by": ..., "rows": [one object per setting]}``.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

from planners.mpc import MPCConfig
from planners.params import GameConfig
from stackelberg_env.strict_json import write_json

RUNS = (
    ("case1", {"V2": "aggressive"}, [], 2),
    ("case1", {"V2": "normal"}, [(2, 1)], 1),
    ("case1", {"V2": "cautious"}, [(2, 1)], 1),
    ("case2", {"V1": "aggressive"}, [(2, 1)], 1),
    ("case2", {"V1": "normal"}, [(2, 1), (1, 2)], 2),
    ("case2", {"V1": "cautious"}, [(2, 1), (1, 2)], 2),
    ("case3", {"V2": "aggressive", "V4": "aggressive"}, [], 2),
    ("case3", {"V2": "aggressive", "V4": "normal"}, [(2, 3)], 3),
    ("case3", {"V2": "normal", "V4": "normal"}, [(2, 1)], 1),
)


def _run(args: tuple) -> dict:
    from stackelberg_env.rollout.episode import run_episode
    from stackelberg_env.rollout.metrics import summarize

    index, game_kw, mpc_kw = args
    case, styles, _, _ = RUNS[index]
    tr = run_episode(case, styles, game_config=replace(GameConfig(), **game_kw), mpc_config=replace(MPCConfig(), **mpc_kw))
    s = summarize(tr, case, styles)
    s["v_end_host"] = float(tr.v[-1, 0])
    return s


def outcomes(summaries: list[dict]) -> list[bool]:
    """Per run (RUNS order): does its Section VI outcome hold?"""
    ok = []
    for (case, _, changes, final), s in zip(RUNS, summaries):
        good = [(c["from_lane"], c["to_lane"]) for c in s["lane_changes"]] == changes and s["final_lane"] == final
        good = good and not s["collision"] and not s["off_road"] and all(c["settled"] for c in s["lane_changes"])
        ok.append(bool(good))
    # slowing behind the slow leader where the host stays (Case 1 aggressive) or does not return (Case 2 aggressive)
    ok[0] = ok[0] and summaries[0]["v_end_host"] < 16.0
    ok[3] = ok[3] and summaries[3]["v_end_host"] < 16.0
    if ok[1] and ok[2]:
        ok[2] = summaries[2]["lane_changes"][0]["t_start"] < summaries[1]["lane_changes"][0]["t_start"]
    if ok[4] and ok[5]:
        ok[5] = summaries[5]["lane_changes"][1]["x_end"] < summaries[4]["lane_changes"][1]["x_end"]
    return ok


def settings() -> list[tuple[str, dict, dict]]:
    """The defaults; ahead_range x lane_exit_time at 0.8, 1 and 1.2 times their defaults; every other
    calibrated parameter at 0.8 and 1.2 times its default; lane_speed_weight 0, 0.25, 1; eq. (10) exactly."""
    g, m = GameConfig(), MPCConfig()
    out = [("defaults", {}, {})]
    for fa in (0.8, 1.0, 1.2):
        for fe in (0.8, 1.0, 1.2):
            if fa == fe == 1.0:
                continue
            kw = {"ahead_range": round(fa * g.ahead_range, 6), "lane_exit_time": round(fe * g.lane_exit_time, 6)}
            out.append((f"ahead_range={kw['ahead_range']:g}, lane_exit_time={kw['lane_exit_time']:g}", kw, {}))
    for name in ("lane_speed_weight", "target_gap_time", "target_gap_min", "desire_margin", "interaction_range"):
        for f in (0.8, 1.2):
            v = round(f * getattr(g, name), 6)
            out.append((f"{name}={v:g}", {name: v}, {}))
    for f in (0.8, 1.2):
        out.append((f"mpc.q_field={f * m.q_field:g}", {}, {"q_field": f * m.q_field}))
    for w in (0.0, 0.25, 1.0):
        out.append((f"lane_speed_weight={w:g}", {"lane_speed_weight": w}, {}))
    out.append(("target_gap_time=inf (eq. 10 exactly)", {"target_gap_time": float("inf")}, {}))
    return out


CORNER_PARAMS = ("lane_speed_weight", "target_gap_time", "ahead_range", "lane_exit_time")
BOX_PARAMS = CORNER_PARAMS + ("target_gap_min", "desire_margin", "interaction_range", "q_field")


def _split(values: dict) -> tuple[str, dict, dict]:
    """A setting label and its GameConfig / MPCConfig keywords from {parameter: value}."""
    game_kw = {k: v for k, v in values.items() if k != "q_field"}
    mpc_kw = {"q_field": values["q_field"]} if "q_field" in values else {}
    label = ", ".join(f"{k}={v:g}" for k, v in values.items())
    return label, game_kw, mpc_kw


def joint_settings(n_samples: int, seed: int) -> list[tuple[str, dict, dict]]:
    """The 16 corners of the +-20% box of :data:`CORNER_PARAMS`, then ``n_samples`` seeded uniform
    draws in the +-20% box of all of :data:`BOX_PARAMS` (deterministic for a seed)."""
    import itertools

    import numpy as np

    g, m = GameConfig(), MPCConfig()
    default = {k: (m.q_field if k == "q_field" else getattr(g, k)) for k in BOX_PARAMS}
    out = []
    for signs in itertools.product((0.8, 1.2), repeat=len(CORNER_PARAMS)):
        out.append(_split({k: round(f * default[k], 6) for k, f in zip(CORNER_PARAMS, signs)}))
    rng = np.random.default_rng(seed)
    for _ in range(n_samples):
        f = rng.uniform(0.8, 1.2, size=len(BOX_PARAMS))
        out.append(_split({k: round(float(fk) * default[k], 6) for k, fk in zip(BOX_PARAMS, f)}))
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--joint", action="store_true", help="corners and seeded draws of the joint +-20%% box")
    p.add_argument("--samples", type=int, default=24, help="with --joint: draws inside the box (default 24)")
    p.add_argument("--seed", type=int, default=0, help="with --joint: seed of the draws (default 0)")
    a = p.parse_args()
    if a.workers < 1 or a.samples < 0:
        p.error("--workers must be >= 1 and --samples >= 0")
    rows = []
    chosen = joint_settings(a.samples, a.seed) if a.joint else settings()
    with ProcessPoolExecutor(a.workers) as pool:
        for label, game_kw, mpc_kw in chosen:
            summaries = list(pool.map(_run, [(i, game_kw, mpc_kw) for i in range(len(RUNS))]))
            ok = outcomes(summaries)
            x_end = summaries[4]["lane_changes"][1]["x_end"] if len(summaries[4]["lane_changes"]) > 1 else None
            row = {"setting": label, "holds": sum(ok), "per_run": ok, "case2_normal_return_x_end": x_end}
            rows.append(row)
            xs = "-" if x_end is None else f"{x_end:.0f}"
            print(f"{label:42} {sum(ok)}/9  {''.join('x' if o else '.' for o in ok)}  case2 normal return X_end {xs} m", flush=True)
    if a.json:
        write_json(a.json, {"rows": rows}, producer="examples/calibration_map.py")


if __name__ == "__main__":
    main()
