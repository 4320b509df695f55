"""Fitted-Q and on-line Fitted-Q: correctness on exact problems, rules, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from lwprfq import (
    LWPR,
    FittedQ,
    InvertedPendulum,
    LWPRRegressor,
    MountainCar,
    NotFittedError,
    OnlineFittedQ,
    Tabular,
    Transitions,
    random_trajectories,
)


def test_tabular_fitted_q_converges_to_the_optimal_q(chain):
    T = chain.all_transitions()
    fq = FittedQ(Tabular(), gamma=0.9, max_iterations=100, tol=1e-12).fit(T)
    S = np.arange(chain.n_states - 1.0)[:, None]
    np.testing.assert_allclose(fq.q_values(S), chain.optimal_q(0.9), rtol=0, atol=1e-12)
    assert fq.stopped_by_ == "tol" and fq.n_iterations_ <= chain.n_states + 1
    assert fq.greedy_action(S).tolist() == [1] * (chain.n_states - 1)


def test_tabular_online_fitted_q_converges_too(chain):
    T = chain.all_transitions()
    S = np.arange(chain.n_states - 1.0)[:, None]
    errors = []
    for n in (50, 200, 800):
        fq = OnlineFittedQ(Tabular(), gamma=0.9, max_iterations=n).fit(T)
        error = fq.q_values(S) - chain.optimal_q(0.9)
        assert np.all(error <= 1e-12)  # running means of targets that rise from Q = 0 stay below Q*
        errors.append(np.abs(error).max())
        assert fq.greedy_action(S).tolist() == [1] * (chain.n_states - 1)
    # they approach Q* slowly (measured: 0.44, 0.27, 0.14), but they do approach it
    assert errors[0] > errors[1] > errors[2] and errors[2] < 0.2


def test_q_init_continues_the_iterations_from_an_earlier_q(chain):
    # with exact regressors, 3 iterations from the Q of 3 others are 6 iterations from Q_0 = 0
    T = chain.all_transitions()
    S = np.arange(chain.n_states - 1.0)[:, None]
    three = FittedQ(Tabular(), gamma=0.9, max_iterations=3).fit(T)
    more = FittedQ(Tabular(), gamma=0.9, max_iterations=3).fit(T, q_init=three.q_values)
    six = FittedQ(Tabular(), gamma=0.9, max_iterations=6).fit(T)
    np.testing.assert_allclose(more.q_values(S), six.q_values(S), rtol=0, atol=1e-12)
    assert not np.allclose(more.q_values(S), three.q_values(S))


def test_a_bad_q_init_is_refused_and_leaves_the_model_as_it_was(chain):
    T = chain.all_transitions()
    fq = FittedQ(Tabular(), max_iterations=2).fit(T)
    before = fq.q_values(T.states)
    bad = {"shape": lambda s: np.zeros((len(s), T.n_actions + 1)), "non-finite": lambda s: np.full(
        (len(s), T.n_actions), np.nan), "function": np.zeros(3)}
    for what, q_init in bad.items():
        with pytest.raises((ValueError, TypeError), match=what):
            fq.fit(T, q_init=q_init)
        np.testing.assert_array_equal(fq.q_values(T.states), before)


def test_terminal_transitions_never_bootstrap():
    # s=0 --a0--> s=1 (terminal, r=0); s=1 --a0--> s=2 (r=1).  Q(1) = 1, Q(0) must stay 0.
    T = Transitions([[0.0], [1.0]], [0, 0], [0.0, 1.0], [[1.0], [2.0]], [True, False], n_actions=1)
    fq = FittedQ(Tabular(), gamma=0.9, max_iterations=5, normalize=False).fit(T)
    assert fq.q_values([[0.0], [1.0]])[:, 0].tolist() == [0.0, 1.0]
    T2 = Transitions([[0.0], [1.0]], [0, 0], [0.0, 1.0], [[1.0], [2.0]], [False, False], n_actions=1)
    fq = FittedQ(Tabular(), gamma=0.9, max_iterations=5, normalize=False).fit(T2)
    assert fq.q_values([[0.0]])[0, 0] == pytest.approx(0.9)


def test_stopping_rules(chain):
    T = chain.all_transitions()
    fq = FittedQ(Tabular(), max_iterations=3).fit(T)
    assert fq.n_iterations_ == 3 and len(fq.history_) == 3 and fq.stopped_by_ == "max_iterations"
    seen = []

    def stop_at_two(it, q):
        seen.append(q.q_values([[0.0]])[0, 1])
        return it == 2

    fq = FittedQ(Tabular(), max_iterations=50).fit(T, callback=stop_at_two)
    assert fq.n_iterations_ == 2 and fq.stopped_by_ == "callback" and len(seen) == 2
    fq = FittedQ(Tabular(), max_iterations=50).fit(T, callback=lambda it, q: {"it2": it * 2, "stop": it == 4})
    assert [h.measured["it2"] for h in fq.history_] == [2, 4, 6, 8]
    fq = FittedQ(Tabular(), max_iterations=20, tol=0.0).fit(T)  # a change is never below 0: all 20 iterations
    deltas = [h.delta for h in fq.history_]
    # the goal's reward travels one state back per iteration, discounted: Q settles after 6 iterations
    assert deltas == pytest.approx([0.95**k for k in range(6)] + [0.0] * 14, rel=1e-12, abs=0)
    assert fq.stopped_by_ == "max_iterations"
    fq = FittedQ(Tabular(), max_iterations=20, tol=1e-3).fit(T)
    assert fq.stopped_by_ == "tol" and fq.n_iterations_ == 7


def test_untrained_models_raise():
    with pytest.raises(NotFittedError):
        FittedQ().q_values(np.zeros((1, 2)))


@pytest.fixture(scope="module")
def car_data():
    return random_trajectories(MountainCar(), 20, 200, rng=np.random.default_rng(0))


def test_same_data_same_q(car_data):
    grid = MountainCar().sample_starts(200, np.random.default_rng(1))
    a = FittedQ(LWPRRegressor(d=5.0), max_iterations=10).fit(car_data)
    b = FittedQ(LWPRRegressor(d=5.0), max_iterations=10).fit(car_data)
    assert np.array_equal(a.q_values(grid), b.q_values(grid))
    assert a.history_[-1].n_rfs == b.history_[-1].n_rfs and len(a.history_[-1].n_rfs) == 3


def test_constant_metric_keeps_the_same_fields_every_iteration(car_data):
    sizes = []
    FittedQ(LWPRRegressor(d=5.0), max_iterations=6).fit(
        car_data, callback=lambda it, q: sizes.append([m.receptive_fields().center.tolist() for m in q.models_])
    )
    assert all(s == sizes[0] for s in sizes)


@pytest.mark.parametrize(
    "make",
    [
        lambda: FittedQ(LWPRRegressor(d=5.0), max_iterations=8),
        lambda: FittedQ(LWPRRegressor(d=5.0, update_D=True, penalty=1e-4), max_iterations=8),
        lambda: OnlineFittedQ(LWPRRegressor(d=5.0), max_iterations=4),
    ],
)
def test_each_variant_runs_on_both_problems(make, car_data):
    pend = random_trajectories(InvertedPendulum(), 30, 3000, rng=np.random.default_rng(0))
    for T in (car_data, pend):
        fq = make().fit(T)
        q = fq.q_values(T.states[:50])
        assert q.shape == (50, 3) and np.isfinite(q).all() and np.abs(q).max() > 0


def test_compiled_online_pass_equals_the_python_loop(car_data):
    class SlowLWPR(LWPR):  # a subclass takes the generic per-sample path
        pass

    T = car_data[:1500]
    fast = OnlineFittedQ(LWPRRegressor(d=5.0), max_iterations=2).fit(T)
    slow = OnlineFittedQ(lambda n: SlowLWPR(n, 1, init_D=5.0, w_gen=0.2, update_D=False), max_iterations=2).fit(T)
    np.testing.assert_allclose(fast.q_values(T.states), slow.q_values(T.states), rtol=1e-9, atol=1e-12)
    assert [m.n_rfs for m in fast.models_] == [m.n_rfs for m in slow.models_]


def test_parameters_are_checked(chain):
    T = chain.all_transitions()
    for bad in ({"gamma": 1.0}, {"max_iterations": 0}, {"tol": -1.0}):
        with pytest.raises(ValueError, match=list(bad)[0]):
            FittedQ(Tabular(), **bad).fit(T)
    with pytest.raises(ValueError, match="Transitions"):
        FittedQ().fit(np.zeros((3, 3)))


@pytest.mark.parametrize("make_data", [
    lambda: random_trajectories(MountainCar(), 20, 200, rng=np.random.default_rng(3)),
    lambda: random_trajectories(__import__("lwprfq").pendulum_with_noise(2), 300, 3000, rng=np.random.default_rng(3)),
])
def test_cached_structure_gives_identical_fitted_q(make_data):
    T = make_data()
    fast = FittedQ(LWPRRegressor(d=5.0), max_iterations=6).fit(T)
    slow = FittedQ(LWPRRegressor(d=5.0), max_iterations=6, cache_structure=False).fit(T)
    assert all(a == b for a, b in zip(fast.models_, slow.models_))
    assert [h.delta for h in fast.history_] == [h.delta for h in slow.history_]
    assert np.array_equal(fast.q_values(T.next_states), slow.q_values(T.next_states))


def test_cached_structure_handles_templates_and_pruning():
    from lwprfq.lwpr.replay import ConstantDPlan

    rng = np.random.default_rng(4)
    X = rng.standard_normal((2000, 3))
    y = np.sin(X[:, 0]) + 0.1 * rng.standard_normal(2000)
    factory = LWPRRegressor(d=2.0, w_gen=0.4, options={"w_prune": 0.5})
    plan = ConstantDPlan(factory, X)
    for target in (y, -2.0 * y + X[:, 1]):
        model, fresh = plan.fit(target), factory(3).fit(X, target)
        assert model == fresh and model.n_pruned > 0 and (plan.template >= 0).any()
        assert np.array_equal(plan.prediction_cache(X[:300]).predict(model), fresh.predict(X[:300]))
    with pytest.raises(ValueError, match="update_D=False"):
        ConstantDPlan(LWPRRegressor(update_D=True), X)


def test_cached_structure_replays_fields_with_different_projection_counts():
    # the replay updates four fields at once in vector lanes (lwprfq.lwpr._lanes);
    # here fields add PLS projections at different times, so lanes hold fields
    # with 2 and 3 projections side by side and take the masked stores
    from lwprfq.lwpr.replay import ConstantDPlan

    rng = np.random.default_rng(4)
    X = rng.standard_normal((6000, 3)) * np.array([1.0, 0.3, 0.1])
    y = X @ np.array([1.0, 5.0, 20.0]) + np.sin(X[:, 0]) + 0.01 * rng.standard_normal(6000)
    factory = LWPRRegressor(d=1.0, w_gen=0.2, options={"w_prune": 0.7})
    plan = ConstantDPlan(factory, X)
    model, fresh = plan.fit(y), factory(3).fit(X, y)
    store = model.stores_[0]
    assert set(store.nreg[:store.n_rfs]) == {2, 3} and (plan.template >= 0).any()
    assert model == fresh
    assert np.array_equal(plan.prediction_cache(X[:300]).predict(model), fresh.predict(X[:300]))


def test_cached_structure_with_per_row_metrics():
    from lwprfq.lwpr.replay import ConstantDPlan

    rng = np.random.default_rng(5)
    X = rng.standard_normal((1500, 2))
    y = np.cos(X[:, 0]) + 0.1 * rng.standard_normal(1500)
    rows = np.exp(rng.uniform(0.0, 2.0, (1500, 2)))
    factory = LWPRRegressor(d=2.0, w_gen=0.4, options={"w_prune": 0.6})
    plan = ConstantDPlan(factory, X, init_D_rows=rows)
    model, fresh = plan.fit(y), factory(2).fit(X, y, init_D_rows=rows)
    assert model == fresh and model.n_pruned > 0
    assert np.array_equal(plan.prediction_cache(X[:200]).predict(model), fresh.predict(X[:200]))


@pytest.mark.parametrize("diag_only", [True, False])
def test_cached_structure_when_its_lists_fill_up(diag_only):
    # wide, overlapping fields: more than 16 updates per sample, the lists'
    # first length, so the compiled scans stop and are resumed with longer ones
    from lwprfq.lwpr.replay import ConstantDPlan

    rng = np.random.default_rng(6)
    X = rng.uniform(-1.0, 1.0, (400, 2))
    y = np.sin(3.0 * X[:, 0]) * X[:, 1]
    factory = LWPRRegressor(d=0.3, w_gen=0.99, diag_only=diag_only)
    plan = ConstantDPlan(factory, X)
    assert plan.upd_sample.size > 16 * X.shape[0]
    model, fresh = plan.fit(y), factory(2).fit(X, y)
    assert model == fresh
    cache = plan.prediction_cache(X)
    assert cache.slot.size > 16 * X.shape[0] + 16
    assert np.array_equal(cache.predict(model), fresh.predict(X))
