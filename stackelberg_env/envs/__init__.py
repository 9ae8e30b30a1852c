"""The RL-facing views: ``aec`` (PettingZoo AEC env: raw_env / env), ``host_wrapper`` (the host
played by the built-in planner), ``gym_follower`` (one follower as a Gymnasium env), ``driving``
(one way to drive followers), ``actions`` (action checks)."""
