"""What the paper leaves open, measured (notebook 05).

Four questions, each at the paper's scale (same data sizes, runs and
iterations as the experiment it probes), on the same data as that
experiment's runs (their seeds are shared), so that every comparison is
paired run by run:

- ``table1_d``: Table I against the initial metric d (and, for learning D,
  the penalty P), and against the number of evaluation starts of the
  success test;
- ``convergence``: each variant on the pendulum for all 200 iterations,
  never stopping at a success, with the mean balance length every few
  iterations ("converges really fast, then diverges");
- ``bellman_readings``: eq. 11 along the iterations on mountain car, on the
  protocol's independent pairs and on the training tuples with the sample
  Bellman operator (figure 3's "around 1e-6");
- ``table2_sensitivity``: Table II with one and four noise problems against
  d and the number of trajectories (why one noise problem does worst).

The defaults are the full grids of issue 10 (d = 50, the penalty at every d
and size, the success test and the curves at every size, the d sweep with
one and with four noise problems).  CI does not recompute them: the
notebook reads the committed records, and ``reproduce --check --quick``
recomputes one record of each group at its cheapest setting.
"""

from __future__ import annotations

import numpy as np

from ..fitted_q.evaluation import average_length, bellman_residual, sample_bellman_residual
from . import paper
from .runner import Group, experiment

D_VALUES = (1.0, 2.5, 10.0, 25.0, 50.0)  # [issue 10] besides Table I's own d = 5
PENALTIES = (1e-6, 1e-2)  # [issue 10] learning D, besides Table I's 1e-4
PENALTY_SIZES = paper.TABLE1_SIZES  # [issue 10] the penalty at every size
PENALTY_D = (paper.TABLE1_D,) + D_VALUES  # [issue 10] and at every d
EVAL_STARTS = (1, 10)  # [issue 10] besides Table I's 100
STARTS_SIZES = paper.TABLE1_SIZES  # [issue 10] the success test at every size
#: [choice] the iterations after which the balance length is measured: densely over the first ten
#: (Table I's runs succeed by the fifth), then ever more sparsely to the 200th
CURVE_AT = (1, 2, 3, 4, 5, 6, 8, 10, 15, 20, 30, 50, 100, 200)
CURVE_SIZES = paper.TABLE1_SIZES  # [issue 10] the curves at every size
BR_EVERY = 10  # [choice]
BR_SIZE = 100  # [choice] a size of figure 1 where E[n] has settled
BR_PENALTY = 1e-4  # [choice] learning D: figure 2's middle penalty
TABLE2_NOISE = (1, 4)  # [issue 10]
TABLE2_D = (2.5, 10.0)  # [issue 10] besides Table II's d = 5
TABLE2_D_NOISE = (1, 4)  # [issue 10] d swept with one and with four noise problems
TABLE2_SIZES = (1000,)  # [issue 10] besides Table II's 5000 trajectories



def table1_seed(setting):
    """The Table I run whose seed, hence data, a sweep's run shares."""
    return "table1", {"variant": setting["variant"], "n_trajectories": setting["n_trajectories"]}


@experiment
def table1_d(d_values=D_VALUES, penalties=PENALTIES, eval_starts=EVAL_STARTS, sizes=paper.TABLE1_SIZES,
             starts_sizes=STARTS_SIZES, penalty_d=PENALTY_D, penalty_sizes=PENALTY_SIZES,
             variants=paper.TABLE1_VARIANTS):
    """Table I at other d (every variant), other P (learning D) and other numbers of evaluation starts."""
    by_d = [{"variant": v, "n_trajectories": n, "d": d} for v in variants for n in sizes for d in d_values]
    by_p = [{"variant": "learning_D", "n_trajectories": n, "d": d, "penalty": p} for n in penalty_sizes
            for d in penalty_d for p in penalties if "learning_D" in variants]
    by_starts = [{"variant": v, "n_trajectories": n, "eval_starts": k} for v in variants for n in starts_sizes
                 for k in eval_starts]
    protocol = paper.table1_protocol()
    return [Group("sensitivity_table1_d", paper.run_table1, tuple(by_d + by_p), paper.TABLE1_RUNS, table1_seed,
                  protocol),
            Group("sensitivity_table1_starts", paper.run_table1, tuple(by_starts), paper.TABLE1_RUNS, table1_seed,
                  protocol)]


def run_convergence(setting: dict, rng: np.random.Generator) -> dict:
    """Table I's run without its stopping rule: the mean balance length along the iterations."""
    env, data, starts, eval_seed = paper.balance_setup(setting, rng)
    learner = paper.make_learner(setting["variant"], paper.TABLE1_D, paper.TABLE1_PENALTY, paper.TABLE1_MAX_ITERATIONS)

    def measure(iteration, q):
        if iteration not in CURVE_AT:
            return None
        res = average_length(env, q.greedy_action, starts, paper.TABLE1_MAX_STEPS,
                             rng=np.random.default_rng([eval_seed, iteration]))
        return {"length": res.mean_length}

    learner.fit(data, callback=measure)
    curve = [(h.iteration, h.measured["length"]) for h in learner.history_ if h.measured]
    return {"iterations": [i for i, _ in curve], "length": [v for _, v in curve], "n_transitions": len(data),
            "n_rfs": paper.n_rfs(learner)}


@experiment
def convergence(sizes=CURVE_SIZES, variants=paper.TABLE1_VARIANTS):
    """The balance length along all 200 iterations, per variant (Table I's data)."""
    settings = tuple({"variant": v, "n_trajectories": n} for v in variants for n in sizes)
    protocol = {**paper.table1_protocol(), "curve_at": CURVE_AT}
    return [Group("sensitivity_convergence", run_convergence, settings, paper.TABLE1_RUNS, table1_seed, protocol)]


def run_bellman_readings(setting: dict, rng: np.random.Generator) -> dict:
    """Figure 3's run, with eq. 11 measured both ways every BR_EVERY iterations."""
    env, data, _, (br_states, br_actions) = paper.goal_setup(setting, rng)
    learner = paper.make_learner(setting["variant"], paper.MC_LEARNING_D, BR_PENALTY, paper.MC_MAX_ITERATIONS)

    def measure(iteration, q):
        if iteration % BR_EVERY and iteration != 1:
            return None
        return {"independent": bellman_residual(env, q, br_states, br_actions, paper.GAMMA),
                "training": sample_bellman_residual(q, data, paper.GAMMA)}

    learner.fit(data, callback=measure)
    zero = lambda s: np.zeros((len(s), env.n_actions))  # noqa: E731
    hist = [h for h in learner.history_ if h.measured]
    return {"iterations": [h.iteration for h in hist],
            "independent": [h.measured["independent"] for h in hist],
            "training": [h.measured["training"] for h in hist],
            "independent_zero_q": bellman_residual(env, zero, br_states, br_actions, paper.GAMMA),
            "training_zero_q": sample_bellman_residual(zero, data, paper.GAMMA),
            "n_transitions": len(data)}


def mountain_car_seed(setting):
    """Figure 1's d = 25 run of the same size: the same data, pairs and evaluation draws."""
    return "mountain_car_constant_D", {"d": paper.MC_LEARNING_D, "n_trajectories": setting["n_trajectories"]}


@experiment
def bellman_readings(size=BR_SIZE):
    """Eq. 11 two ways along the iterations, constant and learnt D, on figure 1's data."""
    settings = tuple({"variant": v, "n_trajectories": size} for v in ("constant_D", "learning_D"))
    protocol = {**paper.mountain_car_protocol(), "every": BR_EVERY}
    return [Group("sensitivity_bellman", run_bellman_readings, settings[:1], paper.MC_RUNS_CONSTANT,
                  mountain_car_seed, protocol),
            Group("sensitivity_bellman", run_bellman_readings, settings[1:], paper.MC_RUNS_LEARNING,
                  mountain_car_seed, protocol)]


def run_table2_sensitivity(setting: dict, rng: np.random.Generator) -> dict:
    """A Table II run at another d or number of trajectories (constant D, 300 iterations)."""
    d = setting.get("d", paper.TABLE2_D)
    result, learner = paper.noise_run(setting, rng, lambda data: paper.make_learner(
        "constant_D", d, 0.0, paper.TABLE2_ITERATIONS))
    result["n_rfs"] = paper.n_rfs(learner)
    return result


@experiment
def table2_sensitivity(noise=TABLE2_NOISE, d_values=TABLE2_D, d_noise=TABLE2_D_NOISE, sizes=TABLE2_SIZES):
    """Table II against d (with ``d_noise`` noise problems) and the number of trajectories, on Table II's seeds."""
    settings = [{"n_noise": k, "d": d} for k in d_noise for d in d_values]
    settings += [{"n_noise": k, "n_trajectories": n} for k in noise for n in sizes]
    return [Group("sensitivity_table2", run_table2_sensitivity, tuple(settings), paper.TABLE2_RUNS,
                  paper.table2_seed, paper.table2_protocol())]


__all__ = ["bellman_readings", "convergence", "table1_d", "table2_sensitivity"]
