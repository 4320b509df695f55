"""The D-initialisation heuristic of section VI."""

from __future__ import annotations

import numpy as np
import pytest

from lwprfq import LWPR, MountainCar, random_trajectories
from lwprfq.fitted_q import heuristics as H


@pytest.fixture(scope="module")
def car():
    T = random_trajectories(MountainCar(), 30, 200, rng=np.random.default_rng(0))
    return T, T.states.mean(axis=0), T.states.std(axis=0)


def test_a_field_covers_factor_times_the_step_at_w_gen():
    D = H.metric_for_step(np.array([0.1, 0.02]), factor=1.5, w_gen=0.2)
    for j, step in enumerate((0.1, 0.02)):
        assert np.exp(-0.5 * D[j] * (1.5 * step) ** 2) == pytest.approx(0.2)
    with pytest.raises(ValueError):
        H.metric_for_step([0.1], factor=0.0)


def test_global_metric_uses_the_mean_normalised_step(car):
    T, mean, scale = car
    steps = np.abs((T.next_states - T.states) / scale)[~T.terminal]
    np.testing.assert_allclose(H.global_init_D(T, mean, scale, 2.0), H.metric_for_step(steps.mean(0), 2.0))


def test_local_metrics_follow_the_local_step(car):
    T, mean, scale = car
    rows = H.local_init_D(T, mean, scale, k=5)
    assert rows.shape == T.states.shape and np.all(rows > 0)
    # the car moves fastest near the valley floor: smaller fields there along position
    speed = np.abs(T.states[:, 1])
    fast, slow = speed > np.quantile(speed, 0.8), speed < np.quantile(speed, 0.2)
    assert np.median(rows[fast, 0]) < np.median(rows[slow, 0])


def test_nearest_field_metric_searches_and_scales_in_the_normalised_space():
    rng = np.random.default_rng(1)
    norm_in = np.array([4.0, 0.25])  # powers of two: the unit changes below are exact
    X = rng.uniform(-1, 1, (400, 2)) * norm_in
    rows = np.where(X[:, :1] > 0, 40.0, 10.0) * np.ones((1, 2))  # per-field metrics, in normalised units
    model = LWPR(2, init_D=20.0, update_D=False, norm_in=norm_in).fit(X, X[:, 0], init_D_rows=rows)
    centres = model.receptive_fields().center  # a field's centre is the sample that created it
    metric = np.where(centres[:, 0] > 0, 40.0, 10.0)  # hence its metric
    queries = rng.uniform(-1, 1, (300, 2)) * norm_in  # between the centres, not on them
    gap = queries[:, None, :] - centres[None]
    nearest = ((gap / norm_in) ** 2).sum(axis=2).argmin(axis=1)
    assert np.any(nearest != (gap**2).sum(axis=2).argmin(axis=1))  # input units would pick other fields
    assert len(set(metric[nearest])) == 2
    got = H.nearest_field_init_D(model, queries)
    np.testing.assert_array_equal(got, np.repeat(metric[nearest][:, None], 2, axis=1))


def test_section_vi_plugs_into_fitted_q(car):
    from lwprfq import FittedQ, LWPRRegressor

    T = car[0]
    init = H.SectionVI(T, "local", factor=6.0)
    fast = FittedQ(LWPRRegressor(d=25.0), max_iterations=4, init_D_rows=init).fit(T)
    slow = FittedQ(LWPRRegressor(d=25.0), max_iterations=4, init_D_rows=init, cache_structure=False).fit(T)
    assert all(a == b for a, b in zip(fast.models_, slow.models_))
    D = np.diagonal(fast.models_[0].receptive_fields().D, axis1=1, axis2=2)
    assert not np.allclose(D, 25.0)  # the fields took the heuristic's metrics
    asked = []

    def spy(iteration, action, X, previous):
        asked.append((iteration, previous is None))
        return H.SectionVI(T, "global", nearest_after_first=True, factor=6.0)(iteration, action, X, previous)

    FittedQ(LWPRRegressor(d=25.0, update_D=True), max_iterations=3, init_D_rows=spy).fit(T)
    assert asked[:3] == [(1, True)] * 3 and asked[3:] == [(2, False)] * 3 + [(3, False)] * 3
