"""The gymnasium bridge: registered environments, the data adapter, the evaluation."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from lwprfq import FittedQ, LWPRRegressor, MountainCar
from lwprfq.envs import InvertedPendulum
from lwprfq.envs.gym import check_spaces
from lwprfq.fitted_q.rollouts import evaluate_policy, random_transitions

IDS = [("lwprfq/MountainCar-v0", {}), ("lwprfq/InvertedPendulum-v0", {}),
       ("lwprfq/NoisyPendulum-v0", {"k": 0}), ("lwprfq/NoisyPendulum-v0", {"k": 3})]


@pytest.mark.parametrize("env_id, kwargs", IDS)
def test_registered_environments_pass_check_env(env_id, kwargs):
    env = gymnasium.make(env_id, **kwargs)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.spec.max_episode_steps in (2000, 3000)


def test_make_with_module_prefix_registers():
    env = gymnasium.make("lwprfq.envs.gym:lwprfq/MountainCar-v0")
    assert env.observation_space.shape == (2,)


def test_dynamics_are_the_papers():
    env = gymnasium.make("lwprfq/MountainCar-v0")
    obs, _ = env.reset(seed=3, options={"state": [-0.5, 0.01]})
    nxt, r, term, trunc, _ = env.step(2)
    want, want_r, want_t = MountainCar().step_batch(np.array([[-0.5, 0.01]]), np.array([2]), None)
    np.testing.assert_array_equal(nxt, want[0])
    assert (r, term, trunc) == (want_r[0], want_t[0], False)


def test_pendulum_reward_is_positive_zero():
    _, r, _ = InvertedPendulum().step_batch(np.zeros((1, 2)), np.array([1]), np.random.default_rng(0))
    assert r[0] == 0.0 and not np.signbit(r[0])


def test_noisy_pendulum_has_k_noise_inputs_and_time_limit():
    env = gymnasium.make("lwprfq/NoisyPendulum-v0", k=2)
    assert env.observation_space.shape == (4,)
    with pytest.raises(ValueError, match="k must"):
        gymnasium.make("lwprfq/NoisyPendulum-v0", k=-1)


def test_bad_action_raises():
    env = gymnasium.make("lwprfq/MountainCar-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not in Discrete"):
        env.step(3)


def test_random_transitions_keep_terminated_and_truncated_apart():
    make = lambda: gymnasium.make("lwprfq/MountainCar-v0", max_episode_steps=30)  # noqa: E731
    data = random_transitions(make(), 20, seed=1)
    # an episode ends where the next state is not the next row's state
    ends = np.flatnonzero(np.any(data.next_states[:-1] != data.states[1:], axis=1)).tolist() + [len(data) - 1]
    assert len(ends) == 20
    lengths = np.diff([-1] + ends)
    truncated = ~data.terminal[ends]
    assert truncated.any() and not truncated.all()
    np.testing.assert_array_equal(lengths[truncated], 30)  # cut by the time limit: bootstrapped
    assert (lengths[~truncated] < 30).all() and data.terminal.sum() == (~truncated).sum()
    assert data == random_transitions(make(), 20, seed=1)
    assert len(random_transitions("lwprfq/InvertedPendulum-v0", 5, max_steps=2, seed=1)) == 10


def test_terminated_transitions_are_terminal():
    data = random_transitions("lwprfq/InvertedPendulum-v0", 10, seed=0)
    ends = np.flatnonzero(data.terminal)
    assert ends.size == 10  # every random episode falls
    np.testing.assert_array_equal(data.rewards[ends], -1.0)
    assert (np.abs(data.next_states[ends, 0]) > np.pi / 2).all()


def test_spaces_we_cannot_handle_are_named():
    with pytest.raises(ValueError, match="not Discrete"):
        check_spaces(gymnasium.make("Pendulum-v1"))


    with pytest.raises(ValueError, match="expected a gymnasium environment"):
        random_transitions(42, 1)


def test_vectorised_and_sequential_evaluation_agree():
    policy = lambda s: (s[:, 1] > 0).astype(int) * 2  # push in the direction of motion  # noqa: E731
    vec = evaluate_policy("lwprfq/MountainCar-v0", policy, n_episodes=6, seed=4)
    env = MountainCarEnvWithoutSpec()
    seq = evaluate_policy(env, policy, n_episodes=6, seed=4)
    np.testing.assert_array_equal(vec.lengths, seq.lengths)
    np.testing.assert_array_equal(vec.returns, seq.returns)
    assert vec.success_fraction == 1.0 and vec.mean_length < 200


def MountainCarEnvWithoutSpec():
    from gymnasium.wrappers import TimeLimit

    from lwprfq.envs.gym import MountainCarEnv

    return TimeLimit(MountainCarEnv(), 2000)


def test_success_follows_the_environment():
    stay = lambda s: np.ones(len(s), int)  # noqa: E731
    pend = evaluate_policy("lwprfq/InvertedPendulum-v0", stay, n_episodes=3, seed=0)
    assert pend.success_fraction == 0.0 and pend.mean_length < 50
    acro = evaluate_policy("Acrobot-v1", stay, n_episodes=2, seed=0, success="terminated", max_steps=50)
    assert acro.success_fraction == 0.0 and acro.mean_return == -50.0
    with pytest.raises(ValueError, match="success must be"):
        evaluate_policy("Acrobot-v1", stay, success="won")


def test_fitted_q_learns_on_a_gymnasium_environment_end_to_end():
    """Mountain car through the adapter: 200 random episodes of 200 steps, constant D.

    The greedy policy must reach the goal from every start, and much sooner
    than the random policy does (70 against 760 steps when written).
    """
    env = gymnasium.make("lwprfq/MountainCar-v0", max_episode_steps=200)
    data = random_transitions(env, 200, seed=0)
    fq = FittedQ(LWPRRegressor(d=25.0), max_iterations=40).fit(data)
    random = evaluate_policy("lwprfq/MountainCar-v0", lambda s: np.random.default_rng(1).integers(0, 3, len(s)),
                             n_episodes=50, seed=2)
    greedy = evaluate_policy("lwprfq/MountainCar-v0", fq.greedy_action, n_episodes=50, seed=2)
    assert greedy.success_fraction == 1.0 and greedy.mean_length < 150 < random.mean_length / 2
