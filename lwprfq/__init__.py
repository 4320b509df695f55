"""lwprfq: Fitted-Q iteration with Locally Weighted Projection Regression.

A reference implementation of "A Non-Parametric Approach to Approximate
Dynamic Programming": LWPR, the benchmark environments, Fitted-Q in its
three variants, the paper's evaluation criteria and its experiments.
"""

# Before anything loads numpy: the OpenBLAS kernels the records were made with (see _openblas).
from ._openblas import pin_kernels

pin_kernels()

from ._version import __version__
from .envs import InvertedPendulum, MountainCar, NoiseProblem, Product, pendulum_with_noise
from .evaluation import average_length, bellman_residual, random_policy, steps_to_goal
from .exceptions import NotFittedError
from .fitted_q import FittedQ, OnlineFittedQ
from .lwpr import LWPR, ReceptiveFields
from .regressors import LWPRRegressor, Tabular
from .transitions import Transitions, load_transitions, random_trajectories

__all__ = [
    "FittedQ",
    "InvertedPendulum",
    "LWPR",
    "LWPRRegressor",
    "MountainCar",
    "NoiseProblem",
    "NotFittedError",
    "OnlineFittedQ",
    "Product",
    "ReceptiveFields",
    "Tabular",
    "Transitions",
    "__version__",
    "average_length",
    "bellman_residual",
    "load_transitions",
    "pendulum_with_noise",
    "random_policy",
    "random_trajectories",
    "steps_to_goal",
]
