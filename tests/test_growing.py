"""The growing batch and the episodes of a given policy."""

from __future__ import annotations

import numpy as np
import pytest

from lwprfq import FittedQ, LWPRRegressor
from lwprfq.fitted_q.growing import GrowingBatch, growing_batch
from lwprfq.fitted_q.rollouts import evaluate_policy, policy_transitions, random_transitions


def _lean(obs):
    return (obs[:, 2] > 0).astype(int)  # push towards the side the pole leans to


def test_without_exploration_the_episodes_follow_the_policy():
    T = policy_transitions("CartPole-v1", _lean, 3, seed=0)
    np.testing.assert_array_equal(T.actions, _lean(T.states))
    assert int(T.terminal.sum()) == 3 and T.metadata["policy"] == "given, epsilon=0.0"


def test_exploration_takes_random_actions_at_its_rate():
    T = policy_transitions("CartPole-v1", lambda obs: np.zeros(len(obs), int), 40, epsilon=0.5, seed=1)
    # a random action is the policy's 0 half of the time: a quarter of all actions are 1
    share = T.actions.mean()
    assert 0.18 < share < 0.32
    assert np.array_equal(random_transitions("CartPole-v1", 3, seed=2).actions,
                          policy_transitions("CartPole-v1", None, 3, seed=2).actions)


def test_policy_transitions_refuses_bad_policies_and_settings():
    with pytest.raises(ValueError, match="outside 0..1"):
        policy_transitions("CartPole-v1", lambda obs: np.full(len(obs), 2), 1, seed=0)
    with pytest.raises(ValueError, match="epsilon"):
        policy_transitions("CartPole-v1", _lean, 1, epsilon=1.5)


def _run(seed, **kwargs):
    kw = {"initial_episodes": 4, "episodes_per_round": 3, "max_rounds": 3, "eval_episodes": 3, "seed": seed,
          "success": "survived"}
    kw.update(kwargs)
    return growing_batch("CartPole-v1", lambda data: FittedQ(LWPRRegressor(d=1.0), max_iterations=5), **kw)


def test_growing_batch_appends_the_policys_episodes_and_refits():
    run = _run(0, measure=lambda learner, data, visited: {"n_models": len(learner.models_), "seen": len(visited)})
    assert isinstance(run, GrowingBatch) and [r["round"] for r in run.rounds] == [0, 1, 2]
    sizes = [r["n_transitions"] for r in run.rounds]
    assert sizes == sorted(sizes) and sizes[0] < sizes[1] < sizes[2] == len(run.data)
    assert [r["n_episodes"] for r in run.rounds] == [4, 7, 10] and int(run.data.terminal.sum()) <= 10
    assert all(r["n_models"] == 2 and len(r["lengths"]) == 3 for r in run.rounds)
    assert all(r["seen"] == sum(r["lengths"]) for r in run.rounds)  # every state the evaluation saw
    # the first round's data are random episodes from the seed's first stream
    base = int(np.random.default_rng(0).integers(2**63))
    first = random_transitions("CartPole-v1", 4, seed=np.random.default_rng([base, 0, 0]))
    assert run.data[:len(first)] == first
    assert run.data.metadata["n_trajectories"] == 10 and "growing batch" in run.data.metadata["policy"]


def test_each_round_gathers_with_the_previous_rounds_greedy_policy_and_fits_on_everything_so_far():
    fits = []  # (the transitions a fit was given, the fitted learner), round by round

    class Recording(FittedQ):
        def fit(self, transitions, callback=None, q_init=None):
            fits.append((transitions, self))
            return super().fit(transitions, callback, q_init)

    run = growing_batch("CartPole-v1", lambda data: Recording(LWPRRegressor(d=1.0), max_iterations=5),
                        initial_episodes=4, episodes_per_round=3, max_rounds=3, eval_episodes=2, epsilon=0.0, seed=0)
    assert len(fits) == len(run.rounds) == 3
    sizes = [r["n_transitions"] for r in run.rounds]
    for (data, _), n in zip(fits, sizes):  # every fit is on all the data gathered so far, in order
        assert len(data) == n and data == run.data[:n]
    for (_, previous), start, stop in zip(fits, sizes, sizes[1:]):
        new = run.data[start:stop]  # a round's episodes: the previous round's greedy actions (no exploration here)
        np.testing.assert_array_equal(new.actions, previous.greedy_action(new.states))
    first = run.data[:sizes[0]]  # and the random episodes are not what the first learner would do
    assert not np.array_equal(first.actions, fits[0][1].greedy_action(first.states))


def test_growing_batch_is_reproducible_and_stops_at_its_budget():
    a, b = _run(3), _run(3)
    assert a.rounds == b.rounds and a.data == b.data
    assert _run(4).rounds != a.rounds
    small = _run(3, max_rounds=None, max_transitions=150)
    assert small.rounds[-1]["n_transitions"] >= 150 > small.rounds[-2]["n_transitions"]
    with pytest.raises(ValueError, match="episodes_per_round"):
        _run(0, episodes_per_round=0)


def test_a_warm_refit_starts_each_round_from_the_previous_q():
    fits = []  # (q_init, the learner it was given to), round by round

    class Recording(FittedQ):
        def fit(self, transitions, callback=None, q_init=None):
            fits.append((q_init, self))
            return super().fit(transitions, callback, q_init)

    run = growing_batch("CartPole-v1", lambda data: Recording(LWPRRegressor(d=1.0), max_iterations=3),
                        initial_episodes=4, episodes_per_round=3, max_rounds=3, eval_episodes=2, refit="warm", seed=0)
    assert len(fits) == len(run.rounds) == 3 and fits[0][0] is None
    for (q_init, _), (_, previous) in zip(fits[1:], fits[:-1]):
        assert q_init == previous.q_values  # the bound method of the round before's learner
    assert "from the previous Q" in run.data.metadata["policy"]
    cold = growing_batch("CartPole-v1", lambda data: FittedQ(LWPRRegressor(d=1.0), max_iterations=3),
                         initial_episodes=4, episodes_per_round=3, max_rounds=3, eval_episodes=2, seed=0)
    lengths = [[r["lengths"] for r in g.rounds] for g in (run, cold)]
    assert lengths[0][0] == lengths[1][0] and lengths[0][1:] != lengths[1][1:]  # the same until a warm start


def test_a_warm_refit_needs_a_learner_that_takes_a_starting_q():
    from lwprfq import OnlineFittedQ

    with pytest.raises(TypeError, match="q_init"):
        growing_batch("CartPole-v1", lambda data: OnlineFittedQ(LWPRRegressor(d=1.0), max_iterations=1),
                      initial_episodes=2, max_rounds=1, eval_episodes=1, refit="warm", seed=0)
    with pytest.raises(ValueError, match="refit"):
        _run(0, refit="hot")


def test_first_success_reads_the_rounds():
    run = GrowingBatch(data=None, learner=None, rounds=[
        {"n_transitions": 100, "success": 0.0}, {"n_transitions": 250, "success": 0.9},
        {"n_transitions": 400, "success": 1.0}])
    assert run.first_success() == 400 and run.first_success(0.5) == 250
    assert GrowingBatch(None, None, run.rounds[:1]).first_success() is None


def test_a_round_gathers_at_least_its_share_of_the_data():
    run = _run(5, min_growth=2.0, max_rounds=4)
    sizes = [r["n_transitions"] for r in run.rounds]
    assert all(b >= 3.0 * a for a, b in zip(sizes, sizes[1:]))  # without the rule: 76, 117, 233, 446
    episodes = [r["n_episodes"] for r in run.rounds]
    assert all((b - a) % 3 == 0 and b > a for a, b in zip(episodes, episodes[1:]))
    assert int(run.data.terminal.sum()) <= episodes[-1]
    with pytest.raises(ValueError, match="min_growth"):
        _run(0, min_growth=-1.0)


def test_the_run_keeps_its_best_rounds_learner_and_scores_both_policies():
    run = _run(0, max_rounds=4, score_episodes=5)
    ranks = [(r["success"], r["mean_length"]) for r in run.rounds]
    assert run.best_round == ranks.index(max(ranks))  # the best evaluation, the earliest of equals
    assert run.best_learner is not None and (run.best_learner is run.learner) == (run.best_round == 3)
    assert set(run.scores) == {"last", "best"}
    for name, learner in (("last", run.learner), ("best", run.best_learner)):
        score = run.scores[name]
        assert len(score["lengths"]) == 5 and score["mean_return"] == np.mean(score["lengths"])  # CartPole pays 1
        again = evaluate_policy("CartPole-v1", learner.greedy_action, 5, success="survived",
                                seed=np.random.default_rng([int(np.random.default_rng(0).integers(2**63)), 1, 2]))
        assert again.lengths.tolist() == score["lengths"]  # fresh episodes of that learner's greedy policy
    assert _run(0, max_rounds=4).scores == {} and _run(0, max_rounds=4).rounds == run.rounds  # scoring draws aside
    with pytest.raises(ValueError, match="score_episodes"):
        _run(0, score_episodes=0)
