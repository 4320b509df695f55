"""Which inputs LWPR uses when it learns its metrics, on Table II's problems.

Table II's runs use a constant D = 5 I, whose shares are uniform by
construction: only their PLS directions can select inputs (their relevance
is recorded with them, see :func:`lwprfq.experiments.paper.run_table2`).
This experiment learns D instead (Table I's penalty), on Table II's data
(the same seeds), to see whether the metrics select inputs too.
"""

from __future__ import annotations

import numpy as np

from . import paper
from .runner import Group, experiment

#: [choice] Fitted-Q fits fresh models at every iteration, so each model
#: learns its metrics in one pass whatever the iteration; a few iterations
#: give Q its shape, and the cost stays that of a small experiment.
ITERATIONS = 20
RUNS = 1  # [choice]


def run_learning_D(setting: dict, rng: np.random.Generator) -> dict:
    """Learning-D Fitted-Q on Table II's data; the relevance of each input to the final models."""
    result, learner = paper.noise_run(setting, rng, lambda data: paper.make_learner(
        "learning_D", paper.TABLE2_D, paper.TABLE1_PENALTY, ITERATIONS))
    result["n_rfs"] = paper.n_rfs(learner)
    result["relevance"] = [paper.relevance_record(m) for m in learner.models_]
    return result


@experiment
def relevance_learning_D(noise=paper.TABLE2_NOISE, n_runs=RUNS):
    """Learning-D Fitted-Q on Table II's data, one run per number of noise problems."""
    protocol = {**paper.table2_protocol(), "iterations": ITERATIONS, "penalty": paper.TABLE1_PENALTY}
    settings = tuple({"n_noise": k} for k in noise)
    return [Group("relevance_learning_D", run_learning_D, settings, n_runs, paper.table2_seed, protocol)]
