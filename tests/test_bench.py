"""The learning-D benchmark: what it measures is what it says."""

import numpy as np

from lwprfq import bench


def test_learning_d_benchmark_counts_and_times():
    r = bench.learning_d_benchmark(n_trajectories=20, iterations=1, repeats=1)
    assert r["n_samples"] > 0 and r["n_rfs"] > 0
    assert 0.0 < r["active_per_sample"] <= r["n_rfs"]
    assert r["fit_s"] > 0.0
    assert np.isclose(r["us_per_sample"], 1e6 * r["fit_s"] / r["n_samples"])
    assert np.isclose(r["ns_per_field_update"], 1e9 * r["fit_s"] / (r["n_samples"] * r["active_per_sample"]))
    text = bench.format_learning_d(r)
    assert f"{r['n_samples']} samples" in text and f"{r['n_rfs']} fields" in text
