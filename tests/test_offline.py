"""Minari datasets in and out: made on the spot, read back into Transitions, learnt from."""

import numpy as np
import pytest

minari = pytest.importorskip("minari")
pytest.importorskip("h5py")

from lwprfq import FittedQ, LWPRRegressor  # noqa: E402
from lwprfq.fitted_q.offline import episodes_of, load_minari, save_minari  # noqa: E402
from lwprfq.fitted_q.rollouts import random_transitions  # noqa: E402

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
    assert same_rows(load_minari("lwprfq/cartpole-random-v0"), data)  # by id, from minari's folder


def test_a_robots_continuous_actions_come_back_through_the_levels(tmp_path):
    from lwprfq.envs.wrappers import make_robot

    pytest.importorskip("mujoco")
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
    ours, direct = (FittedQ(LWPRRegressor(d=2.0), max_iterations=5).fit(T) for T in (logged, data))
    np.testing.assert_array_equal(ours.q_values(data.states), direct.q_values(data.states))
    assert ours.q_values(data.states[:3]).shape == (3, 2)


def test_episodes_are_cut_at_terminal_steps_and_at_jumps():
    data = random_transitions("CartPole-v1", 4, max_steps=5, seed=3)
    cuts = episodes_of(data)
    assert len(cuts) == 4 and sum(s.stop - s.start for s in cuts) == len(data)
    assert all(np.array_equal(data.next_states[s][:-1], data.states[s][1:]) for s in cuts)
