"""A first try on a user's own problem: the errors it meets, the heuristic d, Q's range, equality, a readable repr."""

import warnings

import gymnasium
import numpy as np
import pytest

from lwprfq import (
    LWPR,
    FittedQ,
    InvertedPendulum,
    LWPRRegressor,
    OnlineFittedQ,
    Transitions,
    random_trajectories,
)
from lwprfq.envs.gym import check_spaces
from lwprfq.fitted_q.heuristics import SectionVI, global_init_D
from lwprfq.fitted_q.iteration import q_bounds
from lwprfq.fitted_q.rollouts import evaluate_policy
from lwprfq.utils.exceptions import QRangeWarning


@pytest.fixture(scope="module")
def pendulum_data():
    return random_trajectories(InvertedPendulum(), 60, 3000, rng=np.random.default_rng(0))


# --- what Fitted-Q is given ---------------------------------------------------------------------------------


@pytest.mark.parametrize("regressor, says", [
    (LWPRRegressor, "not the class LWPRRegressor: pass LWPRRegressor()"),
    (LWPR(2), "got a regressor of type LWPR"),
    (42, "got an object of type int"),
    (lambda n_in: object(), "returned object, which has no fit or predict"),
])
def test_fitted_q_says_it_takes_a_factory_and_how_to_write_one(regressor, says, pendulum_data):
    with pytest.raises(TypeError, match="factory") as err:
        FittedQ(regressor, max_iterations=1).fit(pendulum_data)
    assert says in str(err.value) and "lambda n_in:" in str(err.value)


def test_online_fitted_q_says_its_regressors_must_update(pendulum_data):
    from sklearn.linear_model import LinearRegression

    with pytest.raises(TypeError, match="has no update"):
        OnlineFittedQ(lambda n_in: LinearRegression(), max_iterations=1).fit(pendulum_data)


def test_options_may_not_set_what_the_regressors_arguments_set():
    with pytest.raises(ValueError, match=r"init_D is set by d.*LWPRRegressor\(d=\.\.\."):
        LWPRRegressor(options={"init_D": 2})
    with pytest.raises(ValueError, match=r"\['init_d'\] are not LWPR parameters"):
        LWPRRegressor(options={"init_d": 2})
    assert LWPRRegressor(options={"init_alpha": 10.0})(3).init_alpha == 10.0  # the others pass through


# --- section VI's heuristic, by one word ------------------------------------------------------------------


def test_the_heuristic_d_is_section_vis_rule_on_the_training_transitions(pendulum_data):
    T = pendulum_data
    ours = FittedQ(LWPRRegressor(d="heuristic"), max_iterations=5).fit(T)
    scale = np.where(T.states.std(axis=0) > 0, T.states.std(axis=0), 1.0)
    metric = global_init_D(T, T.states.mean(axis=0), scale)
    by_hand = FittedQ(LWPRRegressor(d=metric), max_iterations=5, init_D_rows=SectionVI(T)).fit(T)
    np.testing.assert_array_equal(ours.q_values(T.states), by_hand.q_values(T.states))
    plain = FittedQ(LWPRRegressor(d=25.0), max_iterations=5).fit(T)
    assert ours.history_[-1].n_rfs != plain.history_[-1].n_rfs  # the fields are sized otherwise
    online = OnlineFittedQ(LWPRRegressor(d="heuristic"), max_iterations=2).fit(T)
    np.testing.assert_array_equal(online.models_[0].init_D, metric)  # on-line: the global metric


def test_the_heuristic_d_refuses_what_it_cannot_do(pendulum_data):
    with pytest.raises(ValueError, match="training transitions"):
        LWPRRegressor(d="heuristic")(2)
    with pytest.raises(ValueError, match="both set"):
        FittedQ(LWPRRegressor(d="heuristic"), init_D_rows=SectionVI(pendulum_data)).fit(pendulum_data)
    with pytest.raises(ValueError, match="a number or 'heuristic'"):
        LWPRRegressor(d="auto")


# --- Q against the range its rewards allow ------------------------------------------------------------------


class _Amplifier:
    """A regressor that predicts three times its targets' mean: Fitted-Q on it diverges."""

    def __call__(self, n_in):
        return _Amplifier()

    def fit(self, X, y):
        self.value = 3.0 * float(np.mean(y)) - 1.0
        return self

    def predict(self, X):
        return np.full(len(X), self.value)


def test_q_bounds_are_the_returns_the_rewards_allow():
    assert q_bounds([-1.0, 0.0], 0.95) == pytest.approx((-20.0, 0.0))
    assert q_bounds([0.0, 1.0], 0.9) == pytest.approx((0.0, 10.0))
    assert q_bounds([1.0, 2.0], 0.5) == pytest.approx((1.0, 4.0))  # an episode may end after one reward


def test_a_diverging_fit_warns_once_and_its_history_keeps_the_range(pendulum_data):
    with pytest.warns(QRangeWarning, match=r"outside \[-20, 0\]") as caught:
        fq = FittedQ(_Amplifier(), max_iterations=8).fit(pendulum_data)
    assert len([w for w in caught if w.category is QRangeWarning]) == 1
    ranges = [h.q_range for h in fq.history_]
    assert len(ranges) == 8 and ranges[-1][0] < -1e3 and fq.q_bounds_ == pytest.approx((-20.0, 0.0))


def test_a_sound_fit_stays_in_range_without_a_word(pendulum_data):
    with warnings.catch_warnings():
        warnings.simplefilter("error", QRangeWarning)
        fq = FittedQ(LWPRRegressor(d=5.0), max_iterations=20).fit(pendulum_data)
        online = OnlineFittedQ(LWPRRegressor(d=5.0), max_iterations=3).fit(pendulum_data)
    for learner in (fq, online):
        low, high = learner.history_[-1].q_range
        assert -20.0 - 2.0 <= low <= high <= 0.0 + 2.0


# --- evaluating a policy on a gymnasium environment ---------------------------------------------------------


@pytest.mark.parametrize("policy, says", [
    (lambda S: np.full(len(S), 0.5), "returned 0.5"),
    (lambda S: np.full(len(S), 2), "action 2, outside 0..1"),
    (lambda S: np.zeros((len(S), 2), int), "one action index per row"),
])
def test_evaluate_policy_checks_every_action(policy, says):
    with pytest.raises(ValueError, match="policy") as err:
        evaluate_policy("CartPole-v1", policy, 3, seed=0, max_steps=20)
    assert says in str(err.value)


def test_evaluate_policy_says_which_success_rule_it_used():
    whole = evaluate_policy("CartPole-v1", lambda S: np.ones(len(S)), 3, seed=0, max_steps=20)  # floats 1.0: taken
    assert whole.success_rule == "none" and np.isnan(whole.success_fraction)
    survived = evaluate_policy("CartPole-v1", lambda S: (S[:, 2] + S[:, 3] > 0).astype(int), 3, seed=0, max_steps=50,
                               success="survived")
    assert survived.success_rule == "survived" and survived.success_fraction == 1.0


def test_a_discrete_observation_space_is_pointed_at_one_hot_inputs():
    with pytest.raises(ValueError, match="finite set of states.*FlattenObservation turns it into one-hot"):
        check_spaces(gymnasium.make("FrozenLake-v1"))
    with pytest.raises(ValueError, match="Dict/Tuple"):
        check_spaces(gymnasium.make("Blackjack-v1"))


# --- equality and the repr ----------------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".bin", ".xml"])
def test_a_saved_and_loaded_model_equals_the_one_saved(tmp_path, suffix):
    X = np.random.default_rng(0).uniform(-1, 1, (300, 2))
    model = LWPR(init_D=9.0, update_D=True).fit(X, np.sin(3 * X[:, 0]) + X[:, 1])
    model.save(tmp_path / f"m{suffix}")
    loaded = LWPR.load(tmp_path / f"m{suffix}")
    assert loaded == model and loaded.n_out is not None and model.n_out is None  # given apart, computing alike
    loaded.w_gen = 0.3
    assert loaded != model


def test_transitions_show_a_one_line_summary(pendulum_data):
    text = repr(pendulum_data)
    assert "\n" not in text and text.startswith(f"Transitions({len(pendulum_data)} transitions, 2 inputs, 3 actions")
    assert f"{int(pendulum_data.terminal.sum())} terminal" in text and "InvertedPendulum" in text
    bare = Transitions(np.zeros((2, 1)), [0, 1], [0.0, 1.0], np.ones((2, 1)), [False, True])
    assert repr(bare) == "Transitions(2 transitions, 1 inputs, 2 actions, 1 terminal)"
