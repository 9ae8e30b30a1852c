"""The host's step as plain data: :func:`host_info` (what the Stackelberg wrapper puts under
``infos[agent]["host"]`` and what the recorder keeps of the predicted responses)."""

from __future__ import annotations

from stackelberg_env.agents.host.stackelberg import HostStep

__all__ = ["host_info"]


def host_info(step: HostStep, names: tuple[str, ...]) -> dict:
    """Plain-data summary of a host step (deterministic: no timings); responses keyed by vehicle name."""
    d = step.decision
    responses = {}
    for side, accel in d.responses.items():
        j = step.follower_of_side.get(side)
        if j is not None:
            responses[names[j]] = float(accel)
    return {
        "alpha": int(d.alpha),
        "a_x": float(d.accel),
        "intention": list(d.intention),
        "turn_signal": int(d.turn_signal),
        "leader_cost": float(d.leader_cost),
        "option_costs": {int(k): float(v) for k, v in d.option_costs.items()},
        "predicted_responses": responses,
        "plan_source": step.plan.source,
        "plan_status": step.plan.status,
        "scp_iterations": int(step.plan.iterations),
        "fig7_iterations": int(step.fig7_iterations),
        **_style_map_info(step),
        **_model_info(d),
    }


def _model_info(decision) -> dict:
    """``"solution"`` of a Nash host's decision ("pure_nash" | "security", the fallback) and ``"k"`` of a level-k host's, where present."""
    details = getattr(decision, "details", None) or {}  # a decision's per-model extras, where it keeps them there
    solution, k = details.get("solution", getattr(decision, "solution", None)), details.get("k", getattr(decision, "k", None))
    out = {}
    if isinstance(solution, str):
        out["solution"] = solution
    if isinstance(k, int):
        out["k"] = int(k)
    return out


def _style_map_info(step: HostStep) -> dict:
    """``{"style_map": {vehicle name: [MAP style, probability]}}`` for an inferring host's step
    (the belief it decided with, :class:`~stackelberg_env.agents.host.belief.BeliefHostStep`), else {}."""
    style_map = getattr(step, "style_map", None)
    if style_map is None:
        return {}
    return {"style_map": {name: [str(style), float(p)] for name, (style, p) in style_map.items()}}
