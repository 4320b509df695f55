"""The cited methods on the paper's experiments: same data, seeds and criteria.

Each baseline run shares the seed -- hence the transitions, the start
states and the evaluation draws made before learning -- of one LWPR run:
Table I's constant-D run of the same size, figure 1's d = 25 run of the
same size, Table II's run with the same noise problems.  The methods:

- ``"trees"``: tree-based Fitted-Q (Ernst et al. 2005), extremely
  randomised trees (50 trees, K = all inputs, n_min = 2), the action an
  input; needs scikit-learn.
- ``"lspi"``: LSPI (Lagoudakis & Parr 2003) with Gaussian RBF features:
  theirs on the pendulum (extended to the noise inputs), the same 3 x 3
  recipe spread over the state box on mountain car.

The settings marked [choice] are ours; the notebooks say why.
"""

from __future__ import annotations

import numpy as np

from ..envs import MountainCar
from ..fitted_q.baselines import LSPI, ExtraTrees, box_features, pendulum_features, require_sklearn
from ..fitted_q.iteration import FittedQ
from . import paper
from .runner import Group, experiment

METHODS = ("trees", "lspi")
TREES_TABLE1_ITERATIONS = paper.TABLE1_MAX_ITERATIONS  # as LWPR: stops at the first balancing policy
TREES_MC_ITERATIONS = 50  # [choice] the horizon Ernst et al. use on the car on the hill
TREES_TABLE2_ITERATIONS = 20  # [choice] measured as good as 50 (python -m lwprfq bench trees_iterations)
TREES_MC_SIZES = (10, 20, 50, 100)  # [choice] a forest on 200+ trajectories costs minutes per run
TREES_MC_RUNS = 2  # [choice]
TREES_TABLE2_RUNS = 1  # [choice]
LSPI_ITERATIONS = 20  # [choice] policy iterations at most
LSPI_TOL = 1e-5  # [choice] on the largest weight change
LSPI_MC_CENTRES = 3  # [choice] per dimension, as the pendulum's 3 x 3 grid


def _protocol(base: dict, trees_iterations: int) -> dict:
    """The constants of a baseline run: its problem's, and the methods'."""
    return {**base, "trees_iterations": trees_iterations, "trees": _trees_settings(),
            "lspi_iterations": LSPI_ITERATIONS, "lspi_tol": LSPI_TOL, "lspi_mc_centres": LSPI_MC_CENTRES}


def _trees_settings() -> dict:
    """The forest's settings (ExtraTrees' defaults, Ernst et al.'s), without needing scikit-learn."""
    trees = ExtraTrees()
    return {"n_estimators": trees.n_estimators, "min_samples_split": trees.min_samples_split,
            "max_features": trees.max_features}


def make_baseline(method: str, features, max_iterations: int, rng: np.random.Generator):
    """A tree-based FittedQ or an LSPI learner, seeded from ``rng``."""
    if method == "trees":
        require_sklearn()
        return FittedQ(ExtraTrees(random_state=rng), gamma=paper.GAMMA, max_iterations=max_iterations,
                       action_input=True)
    if method == "lspi":
        return LSPI(features, gamma=paper.GAMMA, max_iterations=LSPI_ITERATIONS, tol=LSPI_TOL)
    raise ValueError(f"unknown baseline {method!r}; choose from {METHODS}")


def run_table1(setting: dict, rng: np.random.Generator) -> dict:
    return paper.balance_run(setting, rng, lambda data: make_baseline(
        setting["method"], pendulum_features(), TREES_TABLE1_ITERATIONS, rng))


def run_mountain_car(setting: dict, rng: np.random.Generator, trees_iterations: int = TREES_MC_ITERATIONS) -> dict:
    env = MountainCar()
    features = box_features(env.observation_low, env.observation_high, LSPI_MC_CENTRES)
    return paper.goal_run(setting, rng, lambda data: make_baseline(setting["method"], features, trees_iterations, rng))


def run_table2(setting: dict, rng: np.random.Generator, trees_iterations: int = TREES_TABLE2_ITERATIONS,
               steps: int | None = None) -> dict:
    """One Table II run of a baseline; the trees' record keeps each iteration's trace
    (:func:`~lwprfq.experiments.paper.iteration_trace`), by whose first ``steps`` iterations the quick tier checks
    it."""
    features = pendulum_features(setting["n_noise"])
    result, learner = paper.noise_run(setting, rng, lambda data: make_baseline(
        setting["method"], features, trees_iterations, rng), steps)
    if steps is None and setting["method"] == "trees":
        result["per_iteration"] = paper.iteration_trace(learner)
    return result


def _runnable(methods) -> tuple:
    """The methods that can run here: the trees only with scikit-learn installed."""
    from ..fitted_q.baselines import trees_available

    return tuple(m for m in methods if m != "trees" or trees_available())


def _table1_seed(setting):
    return "table1", {"variant": "constant_D", "n_trajectories": setting["n_trajectories"]}


def _mountain_car_seed(setting):
    return "mountain_car_constant_D", {"d": 25.0, "n_trajectories": setting["n_trajectories"]}


@experiment
def table1(methods=METHODS, sizes=paper.TABLE1_SIZES, n_runs=paper.TABLE1_RUNS):
    """Table I for the baselines (methods that cannot run here are left out)."""
    settings = tuple({"method": m, "n_trajectories": n} for m in _runnable(methods) for n in sizes)
    protocol = _protocol(paper.table1_protocol(), TREES_TABLE1_ITERATIONS)
    return [Group("table1_baselines", run_table1, settings, n_runs, _table1_seed, protocol)]


@experiment
def mountain_car(methods=METHODS, sizes=paper.MC_SIZES, trees_sizes=TREES_MC_SIZES, n_runs_lspi=paper.MC_RUNS_CONSTANT,
                 n_runs_trees=TREES_MC_RUNS):
    """Figures 1 and 3's criteria for the baselines, on figure 1's d = 25 data."""
    groups = []
    for method in _runnable(methods):
        grid, runs = (trees_sizes, n_runs_trees) if method == "trees" else (sizes, n_runs_lspi)
        settings = tuple({"method": method, "n_trajectories": n} for n in grid)
        protocol = _protocol(paper.mountain_car_protocol(), TREES_MC_ITERATIONS)
        groups.append(Group("mountain_car_baselines", run_mountain_car, settings, runs, _mountain_car_seed, protocol))
    return groups


@experiment
def table2(methods=METHODS, noise=paper.TABLE2_NOISE, n_runs_lspi=paper.TABLE2_RUNS, n_runs_trees=TREES_TABLE2_RUNS):
    """Table II for the baselines, on Table II's data."""
    groups = []
    for method in _runnable(methods):
        runs = n_runs_trees if method == "trees" else n_runs_lspi
        settings = tuple({"method": method, "n_noise": k} for k in noise)
        protocol = _protocol(paper.table2_protocol(), TREES_TABLE2_ITERATIONS)
        prefix = paper.ITERATIONS_PREFIX if method == "trees" else None  # LSPI's runs take seconds
        groups.append(Group("table2_baselines", run_table2, settings, runs, paper.table2_seed, protocol,
                            prefix=prefix))
    return groups
