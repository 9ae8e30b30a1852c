"""The simulation core: world state and kinematics, perception, the host's command, observations,
rewards. Pure numpy on top of ``planners``; no gymnasium or pettingzoo here."""
