"""The cited baselines: tree-based Fitted-Q and LSPI."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.ensemble import ExtraTreesRegressor

from lwprfq import FittedQ, InvertedPendulum, NotFittedError, OnlineFittedQ, Tabular, random_trajectories
from lwprfq.fitted_q.baselines import LSPI, ExtraTrees, GaussianRBF, box_features, pendulum_features
from lwprfq.fitted_q.baselines.trees import SMALL_BATCH
from lwprfq.fitted_q.evaluation import average_length


@pytest.mark.parametrize("n,n_in,kind", [(300, 3, "smooth"), (1000, 5, "smooth"), (50, 2, "constant"),
                                         (200, 1, "steps")])
def test_packed_forest_predicts_exactly_what_scikit_learn_predicts(n, n_in, kind):
    rng = np.random.default_rng(n)
    X = rng.normal(size=(n, n_in))
    y = {"smooth": np.sin(X[:, 0]) + X[:, -1] ** 2, "constant": np.full(n, 0.25),
         "steps": np.floor(3 * X[:, 0])}[kind]
    forest = ExtraTrees(random_state=7)(n_in).fit(X, y)
    seed = int(np.random.default_rng(7).integers(2**31 - 1))  # the factory's first draw
    reference = ExtraTreesRegressor(50, min_samples_split=2, max_features=None, random_state=seed).fit(X, y)
    X_test = np.vstack([rng.normal(size=(400, n_in)) * 2, X])  # new points and the training points
    np.testing.assert_array_equal(forest.predict(X_test), reference.predict(X_test))
    # a batch under SMALL_BATCH rows takes the other removal schedule
    few = X_test[:3]
    assert len(few) < SMALL_BATCH
    np.testing.assert_array_equal(forest.predict(few), reference.predict(few))


def test_packed_forest_decides_inputs_at_the_thresholds_as_scikit_learn_does():
    # the packed thresholds are float32: inputs next to a float64 threshold
    # must still fall on scikit-learn's side of it
    rng = np.random.default_rng(3)
    X = rng.normal(size=(300, 2))
    y = X[:, 0] - X[:, 1] ** 2
    forest = ExtraTrees(n_estimators=5, random_state=1)(2).fit(X, y)
    seed = int(np.random.default_rng(1).integers(2**31 - 1))
    reference = ExtraTreesRegressor(5, min_samples_split=2, max_features=None, random_state=seed).fit(X, y)
    tree = reference.estimators_[0].tree_
    split = tree.feature >= 0
    t32 = tree.threshold[split].astype(np.float32)
    near = np.concatenate([np.nextafter(t32, -np.inf), t32, np.nextafter(t32, np.inf)])
    for feature in (0, 1):  # each near-threshold value on either input, the other from a training point
        pts = np.repeat(X[:1], near.size, axis=0).astype(np.float32)
        pts[:, feature] = near
        np.testing.assert_array_equal(forest.predict(pts), reference.predict(pts))
    assert forest.nodes_.dtype.itemsize == 8


def test_extra_trees_factory_is_reproducible_and_draws_a_new_seed_per_model():
    rng = np.random.default_rng(0)
    X, y = rng.normal(size=(200, 2)), rng.normal(size=200)
    a, b = ExtraTrees(random_state=3), ExtraTrees(random_state=3)
    X_new = rng.normal(size=(50, 2))  # fully grown trees agree on their training points whatever the seed
    first, again = a(2).fit(X, y).predict(X_new), b(2).fit(X, y).predict(X_new)
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(a(2).fit(X, y).predict(X_new), first)


def test_packed_forest_checks_its_input():
    forest = ExtraTrees(random_state=0)(2)
    with pytest.raises(NotFittedError):
        forest.predict(np.zeros((1, 2)))
    with pytest.raises(ValueError, match="shape"):
        forest.fit(np.zeros((5, 3)), np.zeros(5))
    forest.fit(np.random.default_rng(0).normal(size=(20, 2)), np.arange(20.0))
    with pytest.raises(ValueError, match="columns"):
        forest.predict(np.zeros((1, 3)))
    with pytest.raises(ValueError, match="NaN"):
        forest.predict(np.array([[np.nan, 0.0]]))


def test_fitted_q_with_the_action_as_input_matches_one_model_per_action(chain):
    T = chain.all_transitions()
    joint = FittedQ(Tabular(), gamma=0.9, max_iterations=100, tol=1e-12, action_input=True).fit(T)
    S = np.arange(chain.n_states - 1.0)[:, None]
    np.testing.assert_allclose(joint.q_values(S), chain.optimal_q(0.9), rtol=0, atol=1e-12)
    assert len(joint.models_) == 1
    with pytest.raises(ValueError, match="action_input"):
        OnlineFittedQ(Tabular(), action_input=True).fit(T)
    with pytest.raises(ValueError, match="action_input"):
        FittedQ(Tabular(), action_input=True, init_D_rows=lambda *args: None).fit(T)


def test_tree_based_fitted_q_is_deterministic_given_its_seed(chain):
    T = chain.all_transitions()
    S = np.arange(chain.n_states - 1.0)[:, None]
    runs = [FittedQ(ExtraTrees(random_state=5), gamma=0.9, max_iterations=30, action_input=True).fit(T).q_values(S)
            for _ in range(2)]
    np.testing.assert_array_equal(runs[0], runs[1])
    # one sample per (state, action) and fully grown trees: every training pair is its own leaf
    np.testing.assert_allclose(runs[0], chain.optimal_q(0.9), atol=1e-12)


def test_gaussian_rbf_features():
    f = pendulum_features()
    assert f.n_basis == 10 and f.state_dim == 2
    s = np.array([[0.3, -0.5]])
    mu = f.centres[4]  # (0, 0), the middle of the 3 x 3 grid
    assert mu.tolist() == [0.0, 0.0]
    np.testing.assert_allclose(f.basis(s)[0, 0], 1.0)
    np.testing.assert_allclose(f.basis(s)[0, 5], np.exp(-0.5 * (0.3**2 + 0.5**2)))
    assert pendulum_features(2).n_basis == 1 + 3**4
    box = box_features([0.0, -1.0], [1.0, 1.0], 3)
    np.testing.assert_allclose(box.sigma, [0.5, 1.0])
    with pytest.raises(ValueError, match="sigma"):
        GaussianRBF([[0.0]], sigma=0.0)


def test_lspi_finds_the_optimal_q_with_features_that_represent_it(chain):
    # a constant and 4 bumps on the 5 non-terminal states: any Q is representable,
    # so LSTDQ is exact and policy iteration ends at Q*
    features = GaussianRBF(np.arange(4.0)[:, None] + 0.5, sigma=1.0)
    T = chain.all_transitions()
    lspi = LSPI(features, gamma=0.9, max_iterations=20, tol=1e-10).fit(T)
    S = np.arange(chain.n_states - 1.0)[:, None]
    np.testing.assert_allclose(lspi.q_values(S), chain.optimal_q(0.9), atol=1e-8)
    assert lspi.stopped_by_ == "tol"


def test_lspi_checks_its_input(chain):
    T = chain.all_transitions()
    with pytest.raises(NotFittedError):
        LSPI(pendulum_features()).q_values(np.zeros((1, 2)))
    with pytest.raises(ValueError, match="features are for 2-D states"):
        LSPI(pendulum_features()).fit(T)
    with pytest.raises(ValueError, match="gamma"):
        LSPI(GaussianRBF([[0.0]]), gamma=1.5).fit(T)
    no_tol = LSPI(GaussianRBF([[0.0]]), tol=None, max_iterations=3).fit(T)
    assert no_tol.n_iterations_ == 3 and no_tol.stopped_by_ == "max_iterations"


def test_lspi_balances_the_pendulum_from_200_random_trajectories():
    # Table I's test: does one of LSPI's policies keep every start up for 3000 steps?
    env = InvertedPendulum()
    balanced = 0
    for seed in range(3):
        rng = np.random.default_rng(seed)
        data = random_trajectories(env, 200, 3000, rng=rng)
        starts = env.sample_starts(20, rng)

        def check(iteration, q):
            return average_length(env, q.greedy_action, starts, 3000, stop_at_first_fall=True, rng=rng).all_survived

        balanced += LSPI(pendulum_features()).fit(data, callback=check).stopped_by_ == "callback"
    assert balanced >= 2


def test_without_scikit_learn_the_trees_are_skipped_and_lspi_still_runs(monkeypatch, tmp_path):
    import sys

    from lwprfq.experiments import baselines
    from lwprfq.fitted_q.baselines import trees_available

    monkeypatch.setitem(sys.modules, "sklearn.ensemble", None)  # import fails as if not installed
    assert not trees_available()
    with pytest.raises(ImportError, match="pip install scikit-learn"):
        ExtraTrees()(2)
    records = baselines.table1(sizes=(50,), n_runs=1, n_jobs=1, results_dir=tmp_path, progress=False)
    assert [r["setting"]["method"] for r in records] == ["lspi"]


def test_a_packed_forest_can_be_refitted():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(100, 2))
    forest = ExtraTrees(random_state=2)(2)
    first = forest.fit(X, X[:, 0]).predict(X[:5])
    np.testing.assert_array_equal(forest.fit(X, X[:, 0]).predict(X[:5]), first)  # same seed, same forest
    np.testing.assert_allclose(forest.fit(X, -X[:, 0]).predict(X[:5]), -first)


def test_lstdq_discounted_term_updated_where_the_policy_changed_equals_its_recomputation():
    from lwprfq.fitted_q.baselines import lspi

    rng = np.random.default_rng(3)
    F, G = rng.uniform(size=(300, 7)), rng.uniform(size=(300, 7))
    actions = rng.integers(0, 3, 300)
    old, new = rng.integers(0, 3, 300), rng.integers(0, 3, 300)
    new[:200] = old[:200]  # a third of the samples change their next action
    D = lspi._greedy_part(F, G, actions, old, 3)
    lspi._update_greedy_part(D, F, G, actions, old, new, 3)
    np.testing.assert_allclose(D, lspi._greedy_part(F, G, actions, new, 3), rtol=1e-12, atol=1e-12)
    uniform = lspi._uniform_part(F, G, actions, 3)
    np.testing.assert_allclose(uniform, sum(lspi._greedy_part(F, G, actions, np.full(300, a), 3) for a in range(3)) / 3,
                               rtol=1e-12)


def test_rbf_basis_is_the_gaussian_of_the_scaled_distance():
    f = GaussianRBF(np.array([[0.0, 1.0], [2.0, -1.0]]), sigma=[0.5, 2.0])
    S = np.random.default_rng(0).normal(size=(5, 2))
    z = (S[:, None, :] - f.centres[None]) / f.sigma
    expected = np.column_stack([np.ones(5), np.exp(-0.5 * (z ** 2).sum(axis=2))])
    np.testing.assert_allclose(f.basis(S), expected, rtol=1e-14)
    with pytest.raises(ValueError, match="shape"):
        f.basis(np.zeros((3, 3)))
