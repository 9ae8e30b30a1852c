"""Plugged-in policies that fail: :class:`GuardedPolicy` turns an exception (or no action) of a
user's policy into one :class:`PolicyFailure` naming the vehicle, the policy and the moment.

The command line wraps every ``--follower`` policy in a :class:`GuardedPolicy`; when it fails,
:func:`~stackelberg_env.rollout.episode.play_episode` attaches the trajectory recorded up to the
failing cycle (``PolicyFailure.partial_trajectory``: the completed cycles only), so a run can be
reported up to where it stopped.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

__all__ = ["PolicyFailure", "GuardedPolicy"]


class PolicyFailure(RuntimeError):
    """A plugged-in policy raised, or returned no usable action.

    vehicle, spec : the vehicle it drives and how it was given (``./mypol.py:policy``)
    cycle, t : the cycle index (0 = the first) and the simulated time [s] of the call
    cause : the exception the policy raised (or a ValueError describing its bad action)
    partial_trajectory : set by ``play_episode``: the Trajectory of the cycles completed before
    """

    def __init__(self, vehicle: str, spec: str, cycle: int, t: float, cause: BaseException) -> None:
        self.vehicle, self.spec, self.cycle, self.t, self.cause = vehicle, spec, int(cycle), float(t), cause
        self.partial_trajectory: Any = None
        text = str(cause).strip().splitlines()
        super().__init__(
            f"the policy of {vehicle} ({spec}) failed at cycle {self.cycle} (t = {self.t:.2f} s): "
            f"{type(cause).__name__}: {text[0] if text else '(no message)'}"
        )

    def as_dict(self) -> dict:
        """Plain data for a run file's ``"stopped"`` field."""
        return {
            "reason": "policy_failed", "vehicle": self.vehicle, "policy": self.spec, "cycle": self.cycle, "t": round(self.t, 6),
            "exception": type(self.cause).__name__, "message": str(self.cause), "text": str(self),
        }


class GuardedPolicy:
    """``policy(observation)`` that raises :class:`PolicyFailure` instead of the policy's own error.

    policy : a callable or an object with ``act(observation)``
    vehicle, spec : named in the failure
    clock : ``() -> (cycle, t)``, the moment of a call (e.g. read from the environment)

    An action that is None, not numeric or not finite is a failure too (a ValueError cause).
    """

    def __init__(self, policy: Any, vehicle: str, spec: str, clock: Callable[[], "tuple[int, float]"]) -> None:
        self.fn = policy.act if callable(getattr(policy, "act", None)) else policy
        self.policy, self.vehicle, self.spec, self.clock = policy, vehicle, spec, clock

    def _fail(self, cause: BaseException) -> PolicyFailure:
        cycle, t = self.clock()
        return PolicyFailure(self.vehicle, self.spec, cycle, t, cause)

    def __call__(self, obs: np.ndarray) -> Any:
        try:
            action = self.fn(obs)
        except PolicyFailure:
            raise
        except Exception as exc:
            raise self._fail(exc) from exc
        problem = _action_problem(action)
        if problem:
            raise self._fail(ValueError(problem))
        return action


def _action_problem(action: Any) -> str:
    """Why ``action`` is not an action ("" when it is one: finite numbers)."""
    if action is None:
        return "returned None instead of an action"
    try:
        a = np.asarray(action)
    except Exception:  # an object numpy cannot take
        return f"returned a {type(action).__name__}, not numbers"
    if a.dtype.kind not in "biuf" or a.size == 0:
        return f"returned {action!r}, not numbers"
    if not np.all(np.isfinite(a)):
        return f"returned {a.tolist()!r}: an action must be finite"
    return ""
