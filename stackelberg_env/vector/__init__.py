"""Batched simulation: K scenes of the Stackelberg highway per call (``stackelberg_env.vector_env``).

=================  ==================================================================
Import             ``from stackelberg_env import vector_env`` (``FollowerVectorEnv``: the Gymnasium view)
Scenes             K = ``num_envs`` scenes in lockstep, each its own episode; ``scenario`` as for
                   ``env()`` ("random": scene k of ``reset(seed=s)`` is the single env's scene of
                   seed s + k) or a list of K scenarios
Agents             N = the largest scene's vehicles: column 0 the host (played by its model), then
                   ``vehicle_1`` ...; ``agent_mask`` (K, N) marks the columns holding a vehicle
Observations       (K, N, D) float32, row (k, i) the single env's ``observe(agent i)`` of scene k
Actions            ``step(actions)``: (K, N, 1) float (continuous) or (K, N) int (discrete) for the
                   ``learned`` followers; None when every follower is built-in;
                   ``follower_policies={name: policy}``: one batched call per step, (K, D) -> (K, 1)
Rewards            (K, N): the AEC env's rewards of the cycle (eq. 11 host, eq. 20 followers, crash cost)
Done               terminated, truncated (K, N) as the AEC env's; a scene whose episode ended is
                   reset in the same step (autoreset mode SAME_STEP, as gymnasium 1.x's
                   ``AutoresetMode.SAME_STEP``): its final observation is in
                   ``infos["final_observation"]`` (rows ``infos["final_scenes"]``)
State              struct of arrays (:class:`~stackelberg_env.vector.fleet.Fleet`): x, y, v, ... (K, N)
=================  ==================================================================

One ``step`` is one cycle of every scene, in the AEC env's order: the host has committed its
command (it decided right after the previous step, so the observations returned hold it); every
follower acts on that world (built-in "style" followers: the eq. (22) best responses of all
scenes' followers in one call, :func:`planners.game.followers.best_responses_after_scenes`,
capped by the safety rule; learned followers: the actions); lane changes
(``follower_lane_changes=True``); physics (eq. 35); collisions, rewards, terminations; a
follower that crashed leaves its scene (its column is masked from the next cycle on, as the AEC
env removes its vehicle); the host sees the cycle and decides the next one.

Host: ``host_model="scripted"`` (a fixed command, ``host_options`` {"a_x", "a_y", "left",
"right"}, default hold) or any registered model ("stackelberg", "mobil", ...), one policy per
scene on that scene's World: its decision game and its MPC (one Clarabel solve per plan) run scene
by scene (:mod:`.hosts`; not batched across scenes).

Equality: scene k equals the single-scene env (``raw_env`` with the same keywords, the host
played as ``StackelbergWrapper`` / ``run_episode`` play it, built-in followers as
``FollowerDriver`` drives them) on the same scene, bit for bit: the same world states, rewards,
terminations and observations every cycle, with either kernel backend (tests/vector). The
batched arithmetic is :mod:`.batched` (every function the twin of a single-scene one, same IEEE
operations in the same order); scenes with a lane change under way, an announcement, a crash or
the host near the road's edge run those parts through the single-scene functions on their World.

Not supported (a ValueError says so): follower models other than "style", the lane action
layouts (``follower_actions`` "discrete_lane" / "continuous_lane"), rendering, and any scenario,
vehicle or World field beyond today's straight one-host road (:func:`.fleet.check_supported`):
a road geometry or several hosts are refused, naming the field.
"""

from __future__ import annotations

from stackelberg_env.vector.env import AUTORESET_MODE, VectorStackelbergEnv, vector_env
from stackelberg_env.vector.fleet import Fleet, check_supported
from stackelberg_env.vector.hosts import ScriptedHost

__all__ = ["vector_env", "VectorStackelbergEnv", "Fleet", "check_supported", "ScriptedHost", "AUTORESET_MODE"]
