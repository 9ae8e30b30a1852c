"""Bridges to RL libraries: ``sb3`` (Stable-Baselines3 models and module:callable specs as follower policies)."""
