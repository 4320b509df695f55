"""Beyond the paper: Fitted-Q with LWPR on gymnasium's own problems (notebook 06).

- ``acrobot``: gymnasium's ``Acrobot-v1`` (6 inputs, 3 actions, reward -1
  per step until the tip swings above the bar, 500 steps at most) from
  random episodes, for LWPR with constant and learnt D beside the
  tree-based Fitted-Q and LSPI, all on the same data.
- ``mountain_car_versions``: the paper's mountain car and gymnasium's
  ``MountainCar-v0`` learnt the same way, to show what the problems'
  differences (starts, reward, time limit) do to learning from random data.

Every setting here is ours ([choice]); the paper never ran these problems.
Both experiments need gymnasium (a dependency of lwprfq).
"""

from __future__ import annotations

import numpy as np

from ..fitted_q.iteration import FittedQ
from ..fitted_q.regressors import LWPRRegressor
from .runner import Group, experiment

ACROBOT = "Acrobot-v1"
ACROBOT_METHODS = ("constant_D", "learning_D", "trees", "lspi")
ACROBOT_GAMMA = 0.99  # [choice] the goal lies ~100 steps away; 0.95 would see it barely
ACROBOT_ITERATIONS = 100  # [choice] the horizon 1 / (1 - gamma)
ACROBOT_D = 5.0  # [choice] wider fields than the paper's d = 25: six inputs spread the data thinner; not swept
ACROBOT_PENALTY = 1e-4  # [choice] the mountain car's middle penalty
ACROBOT_SIZES = (20, 50)  # [choice] random episodes (up to 500 steps each)
ACROBOT_COSTLY = ("learning_D", "trees", "lspi")  # 2 to 20 times the cost of constant D: at 20 episodes only
ACROBOT_RUNS = 10  # [choice] enough runs for intervals (about 2,000 task-seconds, mostly the trees and LSPI)
#: a larger grid, every method at every size: about ten hours of task time, extrapolated linearly in the
#: episodes from the committed records' times (trees and LSPI grow with the data); not computed. The call:
#: ``python -c "from lwprfq.experiments import beyond; beyond.acrobot(**beyond.ACROBOT_FULL)"``
ACROBOT_FULL = {"sizes": (20, 50, 100, 200), "costly_sizes": (20, 50, 100, 200), "n_runs": 10}
ACROBOT_EPISODES = 100  # [choice] evaluation episodes of the greedy policy
LSPI_CENTRES = 3  # [choice] per input, over the observation box (3^6 = 729 features per action)

MC_VERSIONS = {"paper": "lwprfq/MountainCar-v0", "gymnasium": "MountainCar-v0"}
MC_TRAJECTORIES = 100  # [choice] as figure 1's largest common size
MC_TRAIN_STEPS = 200  # [paper] random episodes of at most 200 steps (gymnasium's own limit too)
MC_D = 25.0  # [choice] figure 1's middle d
MC_ITERATIONS = 150  # [paper's protocol] figure 1's iterations
MC_GAMMA = 0.95
MC_EPISODES = 100
MC_RUNS = 2


def acrobot_protocol() -> dict:
    return {"env": ACROBOT, "gamma": ACROBOT_GAMMA, "iterations": ACROBOT_ITERATIONS, "d": ACROBOT_D,
            "penalty": ACROBOT_PENALTY, "episodes": ACROBOT_EPISODES, "lspi_centres": LSPI_CENTRES}


def mountain_car_versions_protocol() -> dict:
    return {"envs": MC_VERSIONS, "trajectories": MC_TRAJECTORIES, "train_steps": MC_TRAIN_STEPS, "d": MC_D,
            "iterations": MC_ITERATIONS, "gamma": MC_GAMMA, "episodes": MC_EPISODES}


def make_acrobot_learner(method: str, observation_space, rng: np.random.Generator):
    """One of the four methods, with the protocol's settings."""
    if method == "constant_D":
        return FittedQ(LWPRRegressor(d=ACROBOT_D), gamma=ACROBOT_GAMMA, max_iterations=ACROBOT_ITERATIONS)
    if method == "learning_D":
        return FittedQ(LWPRRegressor(d=ACROBOT_D, update_D=True, penalty=ACROBOT_PENALTY), gamma=ACROBOT_GAMMA,
                       max_iterations=ACROBOT_ITERATIONS)
    from ..fitted_q.baselines import LSPI, ExtraTrees, box_features, require_sklearn

    if method == "trees":
        require_sklearn()
        return FittedQ(ExtraTrees(random_state=rng), gamma=ACROBOT_GAMMA, max_iterations=ACROBOT_ITERATIONS,
                       action_input=True)
    if method == "lspi":
        features = box_features(observation_space.low, observation_space.high, LSPI_CENTRES)
        return LSPI(features, gamma=ACROBOT_GAMMA)
    raise ValueError(f"unknown method {method!r}; choose from {ACROBOT_METHODS}")


def run_acrobot(setting: dict, rng: np.random.Generator) -> dict:
    """One run: random episodes, a method, its greedy policy on 100 new episodes."""
    import gymnasium

    from ..fitted_q.rollouts import evaluate_policy, random_transitions

    data = random_transitions(ACROBOT, setting["n_trajectories"], seed=rng)
    eval_seed = int(rng.integers(2**31))
    learner = make_acrobot_learner(setting["method"], gymnasium.make(ACROBOT).observation_space, rng)
    learner.fit(data)
    res = evaluate_policy(ACROBOT, learner.greedy_action, ACROBOT_EPISODES, seed=eval_seed, success="terminated")
    v = learner.q_values(data.states).max(axis=1)  # rewards in [-1, 0]: a sound V lies in [-1 / (1 - gamma), 0]
    return {"mean_return": res.mean_return, "mean_length": res.mean_length, "success": res.success_fraction,
            "n_transitions": len(data), "goals_in_data": int(data.terminal.sum()),
            "v_min": float(v.min()), "v_max": float(v.max()),
            "iterations": learner.n_iterations_, "n_rfs": [int(n) for n in learner.history_[-1].n_rfs]}


def run_mountain_car_version(setting: dict, rng: np.random.Generator) -> dict:
    """Constant-D Fitted-Q on random episodes of one version of the mountain car."""
    import gymnasium

    from ..fitted_q.rollouts import evaluate_policy, random_transitions

    env_id = MC_VERSIONS[setting["version"]]
    data = random_transitions(gymnasium.make(env_id, max_episode_steps=MC_TRAIN_STEPS), MC_TRAJECTORIES, seed=rng)
    eval_seed = int(rng.integers(2**31))
    learner = FittedQ(LWPRRegressor(d=MC_D), gamma=MC_GAMMA, max_iterations=MC_ITERATIONS).fit(data)
    res = evaluate_policy(env_id, learner.greedy_action, MC_EPISODES, seed=eval_seed, success="terminated")
    return {"mean_return": res.mean_return, "mean_length": res.mean_length, "success": res.success_fraction,
            "n_transitions": len(data), "goals_in_data": int(data.terminal.sum()),
            "time_limit": gymnasium.make(env_id).spec.max_episode_steps,
            "n_rfs": [int(n) for n in learner.history_[-1].n_rfs]}


def _runnable(methods) -> tuple:
    from ..fitted_q.baselines import trees_available

    return tuple(m for m in methods if m != "trees" or trees_available())


def _acrobot_seed(setting):
    """Every method learns from the constant-D run's data."""
    return "acrobot", {"method": "constant_D", "n_trajectories": setting["n_trajectories"]}


@experiment
def acrobot(methods=ACROBOT_METHODS, sizes=ACROBOT_SIZES, costly_sizes=ACROBOT_SIZES[:1], n_runs=ACROBOT_RUNS):
    """Acrobot-v1 from random episodes: the four methods on the same data (the costly ones at ``costly_sizes``)."""
    settings = tuple({"method": m, "n_trajectories": n} for m in _runnable(methods)
                     for n in (costly_sizes if m in ACROBOT_COSTLY else sizes))
    return [Group("acrobot", run_acrobot, settings, n_runs, _acrobot_seed, acrobot_protocol())]


@experiment
def mountain_car_versions(versions=tuple(MC_VERSIONS), n_runs=MC_RUNS):
    """The paper's mountain car beside gymnasium's MountainCar-v0, constant D."""
    settings = tuple({"version": v} for v in versions)
    return [Group("mountain_car_versions", run_mountain_car_version, settings, n_runs,
                  protocol=mountain_car_versions_protocol())]
