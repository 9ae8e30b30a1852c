"""Public path of the sweep tool: ``stackelberg_env.sweep.run_sweep`` (engine in :mod:`stackelberg_env.experiments.sweep`)."""

from stackelberg_env.experiments.sweep import OUTCOME_COLUMNS, cmd_sweep, load_results, register, run_point, run_sweep  # noqa: F401

__all__ = ["run_sweep", "load_results", "run_point", "register", "cmd_sweep", "OUTCOME_COLUMNS"]
