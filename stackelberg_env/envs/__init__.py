"""The RL-facing views and what they share: ``aec`` (PettingZoo AEC env: raw_env / env, and its
card), ``config`` (EnvConfig: the env's options, checked once), ``host_spec`` (HostSpec: which host
model plays the leader), ``cycle`` (the one cycle loop that plays the host), ``host_wrapper`` (the
host played inside a PettingZoo env), ``parallel`` (the followers at once), ``gym_follower`` (one
follower as a Gymnasium env), ``driving`` (one way to drive followers), ``actions`` / ``spaces``
(action checks and spaces), ``render`` (the env's frames), ``host_info`` (a host step as plain data)."""
