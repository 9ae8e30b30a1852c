"""Experiments over many episodes: parameter sweeps (:mod:`.sweep`) and, later, the reproduction of Section VI."""
