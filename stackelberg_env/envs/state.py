"""The global state of the game for centralized critics (MAPPO, QMIX style): ``env.state()``.

One float32 vector of fixed length ``7 * N + 5``, N = ``len(possible_agents)`` (host included; with
random scenes of varying size, the agents of the largest scene). Slot k is agent
``possible_agents[k]`` (slot 0 the host); its seven floats, read from the world:

====  =================  ============================================================
k*7   present            1.0 while the agent has a vehicle on the road, else 0.0 and the
                         slot's other six floats are 0.0
+1    x - x_host [m]     longitudinal position relative to the host's
+2    y [m]              lateral position (road frame)
+3    v_x [m/s]          speed
+4    w_safety           Table II weights of the vehicle's driving style (the host: the
+5    w_comfort          game's ``host_weights``), each in [0, 1]
+6    w_efficiency
====  =================  ============================================================

(with several hosts, every host's slot has ``host_weights`` and x is relative to ``host_0``'s),
then the host's committed decision of the current cycle (``host_0``'s), [a_x [m/s^2], a_y [m/s^2], left, right]
(left/right 1.0 when announced, else 0.0), and the elapsed fraction of the episode,
``steps / max_steps`` in [0, 1]. Positions and speeds are not normalized; their bounds in
``state_space`` are infinite (positions) and [0, inf) (speeds), so every state lies in the space.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

__all__ = ["SLOT_FEATURES", "state_box", "GlobalStateMixin"]

SLOT_FEATURES = ("present", "x_rel", "y", "v_x", "w_safety", "w_comfort", "w_efficiency")


def state_box(n_slots: int, host_box: spaces.Box) -> spaces.Box:
    """The Box of :func:`GlobalStateMixin.state` for ``n_slots`` agents; the commitment's bounds are
    those of the host's action space ``host_box``."""
    slot_low = [0.0, -np.inf, -np.inf, 0.0, 0.0, 0.0, 0.0]
    slot_high = [1.0, np.inf, np.inf, np.inf, 1.0, 1.0, 1.0]
    low = np.array(slot_low * n_slots + list(host_box.low) + [0.0], dtype=np.float32)
    high = np.array(slot_high * n_slots + list(host_box.high) + [1.0], dtype=np.float32)
    return spaces.Box(low, high, dtype=np.float32)


class GlobalStateMixin:
    """``state()`` and ``state_space`` of :class:`~stackelberg_env.envs.aec.raw_env` (see the module
    docstring for the layout)."""

    @property
    def state_space(self) -> spaces.Box:
        box = getattr(self, "_state_box", None)
        if box is None:
            box = self._state_box = state_box(len(self.possible_agents), self._host_space)
        return box

    def state(self) -> np.ndarray:
        """The global state of the current world (module docstring), float32 of ``state_space``'s shape."""
        if self.world is None:
            raise RuntimeError("call reset() before state()")
        w, n = self.world, len(self.possible_agents)
        out = np.zeros(len(SLOT_FEATURES) * n + 5, dtype=np.float64)
        hx = float(w.x[0])
        for agent, i in self._index.items():
            k = self.possible_agents.index(agent) * len(SLOT_FEATURES)
            q = self.game.host_weights if i < self.scenario.n_hosts else w.styles[i].weights  # the hosts are rows 0..k-1
            out[k : k + 7] = (1.0, w.x[i] - hx, w.y[i], w.v[i], q.safety, q.comfort, q.efficiency)
        c = self._command
        out[7 * n : 7 * n + 5] = (c.a_x, c.a_y, float(c.left), float(c.right), min(self.steps / self.max_steps, 1.0))
        return out.astype(np.float32)
