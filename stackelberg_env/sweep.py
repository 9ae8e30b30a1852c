"""The sweep tool's short public path, kept because it is the documented one (docs/experiments.md):
``from stackelberg_env.sweep import run_sweep, load_results``.

It defines nothing: it re-exports the public functions of :mod:`stackelberg_env.experiments.sweep`,
where the engine lives with its documentation (the spec, the output files, the local and Ray
backends). Code inside the package imports that module, not this one.
"""

from stackelberg_env.experiments.sweep import OUTCOME_COLUMNS, cmd_sweep, load_results, register, run_point, run_sweep  # noqa: F401

__all__ = ["run_sweep", "load_results", "run_point", "register", "cmd_sweep", "OUTCOME_COLUMNS"]
