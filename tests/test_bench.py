"""The learning-D benchmark: what it measures is what it says."""

import itertools

import numpy as np
import pytest

from lwprfq import MountainCar, random_trajectories
from lwprfq.experiments import bench

TICK = 1.5  #: seconds the patched clock moves at each reading


@pytest.fixture
def clock(monkeypatch):
    """``time.perf_counter`` moving TICK seconds at each reading: every interval timed between two readings is TICK."""
    readings = itertools.count(0.0, TICK)
    monkeypatch.setattr(bench.time, "perf_counter", lambda: next(readings))


def test_learning_d_benchmark_counts_what_it_times(clock):
    r = bench.learning_d_benchmark(n_trajectories=20, iterations=1, repeats=2)
    # the samples: action 0's transitions of the same data, drawn here again
    data = random_trajectories(MountainCar(), 20, 200, rng=np.random.default_rng(0))
    n = int(np.sum(data.actions == 0))
    assert r["n_samples"] == n
    assert r["n_rfs"] > 0 and 1.0 <= r["active_per_sample"] <= r["n_rfs"]  # each sample updates its own field at least
    # one fit is the clock's one tick: the figures are that tick divided by the samples, and by their field updates
    assert r["fit_s"] == TICK
    assert r["us_per_sample"] == pytest.approx(1e6 * TICK / n, rel=1e-12)
    assert r["ns_per_field_update"] == pytest.approx(1e9 * TICK / (n * r["active_per_sample"]), rel=1e-12)
    text = bench.format_learning_d(r)
    assert f"{r['n_samples']} samples" in text and f"{r['n_rfs']} fields" in text
