"""Decision-level comparison: would two host models decide differently in the same state?

Outcomes can agree while the decisions behind them differ (a model that signals or accelerates
differently but ends in the same lane). Here one episode is driven by the baseline host model
(default ``stackelberg``); at each of its host steps, in the world state the baseline acts on, every
compared model is asked for its decision (alpha, a_x, intention) on the same inputs:

* the game models (``stackelberg`` eq. (21)-(25), ``nash``, ``level-k``) get the same
  :class:`~planners.game.Situation` and the same predicted follower responses the baseline
  host built for that step (its response model, its MPC lateral-acceleration feedback of the
  previous steps), and return their decision of the first round of the Fig. 7 loop (before this
  step's MPC feedback; the MPC is not run for them);
* ``mobil`` evaluates its rule afresh in that state (a MOBIL host with no change under way and its
  evaluation timer due; IDM for a_x).

The baseline's own decision is computed the same way (first round, same inputs), so two game models
are compared on exactly the same tables. Per (baseline, model, follower model, scene) row
(:data:`DECISION_COLUMNS`): ``steps`` probed, and the share of them where the model's decision
differs from the baseline's: ``differ`` (alpha or a_x), ``alpha_differ`` (the lane decision),
``accel_differ`` (a_x, exact comparison: the game models choose on one grid; MOBIL's IDM a_x is
continuous, so it almost always differs there), ``intention_differ`` (the announced sides).
"""

from __future__ import annotations

from functools import partial
from typing import Any, Mapping, Sequence

__all__ = ["DECISION_COLUMNS", "DecisionProbe", "decide_all", "decision_shares", "run_decision_point"]

DECISION_COLUMNS: tuple[str, ...] = (
    "baseline", "model", "follower_model", "scene", "status", "steps", "differ", "alpha_differ", "accel_differ", "intention_differ",
)


def _game_deciders(k: int) -> dict[str, Any]:
    from planners.game import decide, decide_level_k, decide_nash

    return {"stackelberg": decide, "nash": decide_nash, "level-k": partial(decide_level_k, k=k)}


def _inputs(world, host) -> tuple[Any, dict]:
    """The Situation (with the host's hysteresis latch) and predicted responses the host builds at
    the start of ``act``: the same code path, :meth:`DecisionPlanner.decision_inputs`."""
    ctx, predicted = host.decision_inputs(world)
    return ctx.situation, predicted


def decide_all(world, host, models: Sequence[str], k: int = 2) -> dict[str, tuple[int, float, tuple]]:
    """{model: (alpha, a_x, intention)} of each model in ``world``, on ``host``'s inputs (module
    docstring); the game models decide on one set of prepared tables, as in the host's step."""
    from planners.game import prepare_tables

    from stackelberg_env.agents.host import make_host

    deciders = _game_deciders(k)
    situation, predicted = _inputs(world, host)
    tables = prepare_tables(situation, host.game, predicted)
    out = {}
    for name in models:
        if name in deciders:
            d = deciders[name](situation, host.game, predicted, tables=tables)
        elif name == "mobil":
            d = make_host("mobil", host.game, host.mpc.config).mobil_decision(world)
        else:
            raise ValueError(f"decision comparison: host model {name!r} has no decision to probe; allowed: {', '.join([*deciders, 'mobil'])}")
        out[name] = (int(d.alpha), float(d.accel), tuple(sorted(d.intention)))
    return out


class DecisionProbe:
    """A host policy that drives like ``host`` and records, before each of its steps, every model's decision."""

    def __init__(self, host, models: Sequence[str], k: int = 2) -> None:
        self.host, self.models, self.k = host, list(models), k
        self.records: list[dict[str, tuple]] = []

    @property
    def stats(self):
        return self.host.stats

    def reset(self) -> None:
        self.records = []
        self.host.reset()

    def act(self, world):
        self.records.append(decide_all(world, self.host, self.models, self.k))
        return self.host.act(world)

    def after_cycle(self, world, command, applied: Mapping[str, float]) -> None:
        self.host.after_cycle(world, command, applied)


def decision_shares(records: Sequence[Mapping[str, tuple]], baseline: str, model: str) -> dict[str, Any]:
    """Steps and the shares of them where ``model``'s decision differs from ``baseline``'s, by part."""
    n = len(records)
    if n == 0:
        return {"steps": 0, "differ": None, "alpha_differ": None, "accel_differ": None, "intention_differ": None}
    pairs = [(r[model], r[baseline]) for r in records]
    alpha = sum(m[0] != b[0] for m, b in pairs)
    accel = sum(m[1] != b[1] for m, b in pairs)
    either = sum(m[0] != b[0] or m[1] != b[1] for m, b in pairs)
    intent = sum(m[2] != b[2] for m, b in pairs)
    return {"steps": n, "differ": either / n, "alpha_differ": alpha / n, "accel_differ": accel / n, "intention_differ": intent / n}


def run_decision_point(run: Mapping[str, Any]) -> list[dict[str, Any]]:
    """One baseline episode on ``run["scene"]`` with ``run["follower_model"]``, probed for ``run["models"]``:
    one row per compared model (not the baseline). A failing episode gives rows with status "error: ..."."""
    from planners.mpc import MPCConfig
    from planners.params import GameConfig
    from stackelberg_env.agents.host import make_host
    from stackelberg_env.rollout.episode import run_episode

    scene, baseline, k = run["scene"], run["baseline"], int(run.get("k", 2))
    models = [m for m in run["models"] if m != baseline]
    base = {"baseline": baseline, "follower_model": run["follower_model"], "scene": scene.name}
    game = GameConfig()
    try:
        host = make_host(baseline, game, MPCConfig(), **({"k": k} if baseline == "level-k" else {}))
        probe = DecisionProbe(host, [baseline, *models], k)
        run_episode(
            scene.scenario(), dict(scene.styles) or None, seed=scene.seed, game_config=game, host_model=probe,
            follower_model=run["follower_model"], follower_lane_changes=bool(run.get("follower_lane_changes", False)),
        )
    except Exception as exc:  # one failing run must not end the comparison
        status = f"error: {type(exc).__name__}: {' '.join(str(exc).split())}"
        return [{**base, "model": m, "status": status, **decision_shares([], baseline, m)} for m in models]
    return [{**base, "model": m, "status": "ok", **decision_shares(probe.records, baseline, m)} for m in models]
