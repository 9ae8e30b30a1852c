"""Pure computation of the paper: costs, the decision game (:mod:`planners.game`), potential field, MPC.

Nothing here imports gymnasium or pettingzoo; inputs are plain numbers, numpy
arrays and small frozen dataclasses, so every planner can be tested and
benchmarked without an environment.
"""
