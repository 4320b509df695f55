"""Minari datasets in and out: made on the spot, read back into Transitions, learnt from."""

import h5py  # noqa: F401  (Minari's HDF5 backend: a test dependency, so a missing one fails here)
import minari
import numpy as np
import pytest

from lwprfq import FittedQ, LWPRRegressor
from lwprfq.fitted_q.offline import episodes_of, load_minari, save_minari
from lwprfq.fitted_q.rollouts import evaluate_policy, random_transitions

LEVELS = (-3.0, 0.0, 3.0)


def same_rows(a, b):
    return all(np.array_equal(getattr(a, f), getattr(b, f)) for f in
               ("states", "actions", "rewards", "next_states", "terminal")) and a.n_actions == b.n_actions


def test_transitions_round_trip_through_a_minari_dataset_others_can_load(tmp_path, monkeypatch):
    data = random_transitions("CartPole-v1", 6, max_steps=12, seed=0)  # some episodes cut at 12 steps: truncated
    folder = save_minari(data, "lwprfq/cartpole-random-v0", root=tmp_path, env="CartPole-v1")
    back = load_minari(folder)
    assert same_rows(back, data) and back.metadata["n_episodes"] == 6
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    theirs = minari.load_dataset("lwprfq/cartpole-random-v0")  # as any Minari user loads it
    episodes = list(theirs.iterate_episodes())
    assert theirs.total_steps == len(data) and len(episodes) == len(episodes_of(data)) == 6
    for ep, rows in zip(episodes, episodes_of(data)):
        assert bool(ep.terminations[-1]) == bool(data.terminal[rows][-1]) != bool(ep.truncations[-1])
        # the contents as Minari's own reader gives them, not through ours
        np.testing.assert_array_equal(ep.observations[:-1], data.states[rows])
        np.testing.assert_array_equal(ep.observations[1:], data.next_states[rows])
        np.testing.assert_array_equal(ep.actions, data.actions[rows])
        np.testing.assert_array_equal(ep.rewards, data.rewards[rows])
    assert same_rows(load_minari("lwprfq/cartpole-random-v0"), data)  # by id, from minari's folder


def test_a_robots_continuous_actions_come_back_through_the_levels(tmp_path):
    from lwprfq.envs.wrappers import make_robot

    data = random_transitions(lambda: make_robot("InvertedPendulum-v5", LEVELS), 8, seed=1)
    folder = save_minari(data, "lwprfq/pendulum-random-v0", root=tmp_path, levels=LEVELS)
    assert same_rows(load_minari(folder, levels=LEVELS), data)
    with pytest.raises(ValueError, match=r"continuous .*levels="):
        load_minari(folder)
    with pytest.raises(ValueError, match=r"lie on none of the levels \[-2.0, 0.0, 2.0\].*snap=True"):
        load_minari(folder, levels=(-2.0, 0.0, 2.0))
    with pytest.warns(UserWarning, match=r"moved to the nearest of the levels \[-2.0, 0.0, 2.0\], by at most 1"):
        snapped = load_minari(folder, levels=(-2.0, 0.0, 2.0), snap=True)
    np.testing.assert_array_equal(snapped.actions, data.actions)


def test_fitted_q_learns_from_a_minari_dataset(tmp_path):
    data = random_transitions("CartPole-v1", 40, seed=2)
    logged = load_minari(save_minari(data, "lwprfq/cartpole-40-v0", root=tmp_path, env="CartPole-v1"))
    ours, direct = (FittedQ(LWPRRegressor(d=2.0), max_iterations=20).fit(T) for T in (logged, data))
    np.testing.assert_array_equal(ours.q_values(data.states), direct.q_values(data.states))
    # and it learns: its greedy policy balances the pole more than twice as long as the random policy that logged it
    learnt = evaluate_policy("CartPole-v1", ours.greedy_action, 20, seed=1, success="survived").mean_length
    rng = np.random.default_rng(0)
    chance = evaluate_policy("CartPole-v1", lambda obs: rng.integers(0, 2, len(obs)), 20, seed=1).mean_length
    assert learnt > 2 * chance


def test_a_dataset_minari_made_from_buffers_built_by_hand_reads_row_for_row(tmp_path, monkeypatch):
    import gymnasium
    from minari.data_collector import EpisodeBuffer

    rng = np.random.default_rng(5)
    lengths, ends = (4, 6), ("terminated", "truncated")
    buffers = []
    for k, (n, end) in enumerate(zip(lengths, ends)):  # Minari's own episode buffer, filled by hand
        buffers.append(EpisodeBuffer(id=k, observations=rng.normal(size=(n + 1, 3)).astype(np.float32),
                                     actions=rng.integers(0, 2, n), rewards=list(rng.normal(size=n)),
                                     terminations=list(np.arange(n) == n - 1) if end == "terminated" else [False] * n,
                                     truncations=list(np.arange(n) == n - 1) if end == "truncated" else [False] * n))
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    minari.create_dataset_from_buffers(
        "test/by-hand-v0", buffers, observation_space=gymnasium.spaces.Box(-np.inf, np.inf, (3,), np.float32),
        action_space=gymnasium.spaces.Discrete(2), algorithm_name="by hand", author="lwprfq",
        author_email="none@example.org", code_permalink="none", description="made in a test")
    T = load_minari("test/by-hand-v0")
    obs = [b.observations.astype(np.float64) for b in buffers]  # float32 read exactly into float64
    np.testing.assert_array_equal(T.states, np.vstack([o[:-1] for o in obs]))
    np.testing.assert_array_equal(T.next_states, np.vstack([o[1:] for o in obs]))
    np.testing.assert_array_equal(T.actions, np.concatenate([b.actions for b in buffers]))
    np.testing.assert_array_equal(T.rewards, np.concatenate([b.rewards for b in buffers]))
    # a terminated episode ends in a terminal transition; a truncated one does not (its value is bootstrapped)
    np.testing.assert_array_equal(T.terminal, np.concatenate([b.terminations for b in buffers]))
    assert T.n_actions == 2 and len(T) == sum(lengths) and [s.stop - s.start for s in episodes_of(T)] == [4, 6]


def test_episodes_are_cut_at_terminal_steps_and_at_jumps():
    data = random_transitions("CartPole-v1", 4, max_steps=5, seed=3)
    cuts = episodes_of(data)
    assert len(cuts) == 4 and sum(s.stop - s.start for s in cuts) == len(data)
    assert all(np.array_equal(data.next_states[s][:-1], data.states[s][1:]) for s in cuts)
