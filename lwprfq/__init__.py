"""lwprfq: Fitted-Q iteration with Locally Weighted Projection Regression.

A reference implementation of "A Non-Parametric Approach to Approximate
Dynamic Programming": LWPR, the benchmark environments, Fitted-Q in its
three variants, the paper's evaluation criteria and its experiments.

Importing the package has no side effects and loads nothing heavy: the
names below are imported on first use.  (The OpenBLAS kernels that LSPI's
records need are pinned by the command line and by the experiments'
runner for the workers it starts, not here: see ``lwprfq.utils.openblas``.)
"""

from importlib import import_module

from ._version import __version__

#: public name -> the module that defines it
_EXPORTS = {
    "InvertedPendulum": "envs", "MountainCar": "envs", "NoiseProblem": "envs", "Product": "envs",
    "pendulum_with_noise": "envs",
    "average_length": "fitted_q.evaluation", "bellman_residual": "fitted_q.evaluation",
    "random_policy": "fitted_q.evaluation", "steps_to_goal": "fitted_q.evaluation",
    "NotFittedError": "utils.exceptions",
    "FittedQ": "fitted_q", "OnlineFittedQ": "fitted_q",
    "LWPR": "lwpr", "ReceptiveFields": "lwpr",
    "LWPRRegressor": "fitted_q", "Tabular": "fitted_q",
    "Transitions": "fitted_q", "load_transitions": "fitted_q", "random_trajectories": "fitted_q",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'lwprfq' has no attribute {name!r}")
    value = getattr(import_module(f".{module}", __name__), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
