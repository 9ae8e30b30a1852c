"""Step the environment yourself: the host is played by the Stackelberg wrapper,
and you drive every follower (here: a follower that always brakes gently)."""

import numpy as np

import stackelberg_env as se

env = se.StackelbergWrapper(se.env(scenario="case1", styles={"V2": "aggressive"}))
env.reset(seed=0)
for agent in env.agent_iter():
    obs, reward, terminated, truncated, info = env.last()
    action = None if terminated or truncated else np.array([-0.5], dtype=np.float32)
    env.step(action)
print("host decision at the end:", info["host"]["alpha"], "plan:", info["host"]["plan_source"])
