"""Whole episodes: ``episode`` (run_episode), ``recorder`` (Trajectory from the world), ``metrics``
(lane changes, gaps, TTC, summaries)."""
