"""The learning-D benchmark: what it measures is what it says."""

import numpy as np

from lwprfq import MountainCar, bench, random_trajectories


def test_learning_d_benchmark_counts_what_it_times():
    r = bench.learning_d_benchmark(n_trajectories=20, iterations=1, repeats=1)
    # the samples: action 0's transitions of the same data, drawn here again
    data = random_trajectories(MountainCar(), 20, 200, rng=np.random.default_rng(0))
    assert r["n_samples"] == int(np.sum(data.actions == 0))
    assert r["n_rfs"] > 0 and 1.0 <= r["active_per_sample"] <= r["n_rfs"]  # each sample updates its own field at least
    assert r["fit_s"] > 0.0
    # the per-sample and per-field figures are the same time divided two ways
    assert np.isclose(r["us_per_sample"] * 1e3, r["ns_per_field_update"] * r["active_per_sample"])
    text = bench.format_learning_d(r)
    assert f"{r['n_samples']} samples" in text and f"{r['n_rfs']} fields" in text
