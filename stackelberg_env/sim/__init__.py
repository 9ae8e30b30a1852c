"""The simulation core: world state and kinematics, perception, the host's command, rewards.
Pure numpy on top of ``planners``; no gymnasium or pettingzoo here. What the agents see is built
from it by :mod:`stackelberg_env.observations` (which imports ``sim``, never the other way round)."""
