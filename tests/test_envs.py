"""The environments against values worked out by hand from the protocol."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lwprfq.envs import InvertedPendulum, MountainCar, NoiseProblem, Product, pendulum_with_noise


def step1(env, state, action, seed=0):
    nxt, r, t = env.step_batch(np.array([state], dtype=float), np.array([action]), np.random.default_rng(seed))
    return nxt[0], r[0], t[0]


def test_mountain_car_step_by_hand():
    env = MountainCar()
    nxt, r, t = step1(env, (-0.5, 0.0), 2)  # forward
    speed = 0.0 + 0.001 - 0.0025 * math.cos(3 * -0.5)
    assert nxt == pytest.approx([-0.5 + speed, speed], abs=1e-15)
    assert (r, t) == (0.0, False)
    nxt, _, _ = step1(env, (0.2, 0.01), 1)  # nothing
    speed = 0.01 - 0.0025 * math.cos(0.6)
    assert nxt == pytest.approx([0.2 + speed, speed], abs=1e-15)


def test_mountain_car_bounds():
    env = MountainCar()
    nxt, _, _ = step1(env, (-1.19, -0.05), 0)  # hits the left wall: stops
    assert nxt[0] == -1.2 and nxt[1] == 0.0
    nxt, _, _ = step1(env, (-0.7, 0.0699), 2)  # speed capped (gravity helps here)
    assert nxt[1] == 0.07
    nxt, _, _ = step1(env, (0.0, -0.0699), 0)
    assert nxt[1] == -0.07


def test_mountain_car_goal_is_terminal_and_rewarded():
    env = MountainCar()
    nxt, r, t = step1(env, (0.49, 0.02), 2)
    assert nxt[0] == 0.5 and r == 1.0 and t
    _, r, t = step1(env, (0.3, 0.01), 2)
    assert r == 0.0 and not t


def test_pendulum_acceleration_by_hand():
    env = InvertedPendulum()
    th, om, u = 0.1, 0.2, 50.0
    alpha = 1 / 10.0
    num = 9.8 * math.sin(th) - alpha * 2.0 * 0.5 * om**2 * math.sin(2 * th) / 2 - alpha * math.cos(th) * u
    den = 4 * 0.5 / 3 - alpha * 2.0 * 0.5 * math.cos(th) ** 2
    assert env.angular_acceleration(th, om, u) == pytest.approx(num / den, rel=1e-14)


def test_pendulum_rk4_step_without_noise():
    env = InvertedPendulum()
    env.NOISE = 0.0
    state, u, h = np.array([0.05, -0.1]), -50.0, 0.1
    f = lambda s: np.array([s[1], env.angular_acceleration(s[0], s[1], u)])  # noqa: E731
    k1 = f(state)
    k2 = f(state + h / 2 * k1)
    k3 = f(state + h / 2 * k2)
    k4 = f(state + h * k3)
    expected = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    nxt, r, t = step1(env, state, 0)
    assert nxt == pytest.approx(expected, rel=1e-13)
    assert (r, t) == (0.0, False)


def test_pendulum_noise_bounds_the_next_state():
    env = InvertedPendulum()
    quiet = InvertedPendulum()
    state = np.array([0.2, 0.3])
    lo, hi = [], []
    for delta in (-10.0, 10.0):  # the extremes of the force noise
        quiet.NOISE = 0.0
        quiet.action_values = np.array([-50.0 + delta, 0.0, 50.0])
        (lo if delta < 0 else hi).append(step1(quiet, state, 0)[0][1])
    speeds = [step1(env, state, 0, seed=s)[0][1] for s in range(50)]
    # more force to the right (u larger) accelerates theta to the left
    assert min(speeds) >= hi[0] - 1e-12 and max(speeds) <= lo[0] + 1e-12
    assert np.std(speeds) > 0


def test_pendulum_fall_is_terminal_and_punished():
    env = InvertedPendulum()
    nxt, r, t = step1(env, (1.5, 2.0), 1)
    assert abs(nxt[0]) > math.pi / 2 and r == -1.0 and t
    _, r, t = step1(env, (0.0, 0.0), 1)
    assert r == 0.0 and not t


def test_random_pendulum_episodes_are_short():
    env = InvertedPendulum()
    rng = np.random.default_rng(0)
    from lwprfq.fitted_q.transitions import random_trajectories

    T = random_trajectories(env, 300, 3000, rng=rng)
    assert 7.5 < len(T) / 300 < 10.5  # the protocol's "about 9 steps"


def test_noise_problem_draws_uniform_noise_whatever_the_state():
    from scipy import stats

    env = NoiseProblem()
    n = 4000
    nxt, r, t = env.step_batch(np.zeros((n, 1)), np.zeros(n, dtype=int), np.random.default_rng(0))
    assert nxt.shape == (n, 1) and nxt.min() >= -1 and nxt.max() <= 1
    # uniform on [-1, 1]: neither zeros nor the input; its spread (sd 1/sqrt(3)) and its law
    assert np.std(nxt) == pytest.approx(1 / np.sqrt(3), rel=0.05)
    assert stats.kstest(nxt[:, 0], stats.uniform(-1, 2).cdf).pvalue > 0.01
    assert np.all(r == 0) and not t.any()
    elsewhere = env.step_batch(np.full((n, 1), 0.9), np.zeros(n, dtype=int), np.random.default_rng(0))[0]
    assert np.array_equal(elsewhere, nxt)  # the same draws from any state: the state is ignored
    with pytest.raises(ValueError, match="out of range"):
        env.step_batch(np.zeros((1, 1)), np.array([1]), np.random.default_rng(0))


def test_product_combines_components():
    env = Product(MountainCar(), NoiseProblem(), NoiseProblem())
    assert env.state_dim == 4 and env.n_actions == 3
    assert env.action_values.shape == (3, 3)
    rng = np.random.default_rng(3)
    states = np.array([[0.49, 0.02, 0.1, 0.2], [-0.5, 0.0, 0.3, 0.4]])
    nxt, r, t = env.step_batch(states, np.array([2, 0]), rng)
    car, car_r, car_t = MountainCar().step_batch(states[:, :2], np.array([2, 0]), None)
    # the components draw in turn from one generator: the first noise column, then the second
    draws = np.random.default_rng(3).uniform(-1.0, 1.0, (2, 2, 1))
    assert np.array_equal(nxt, np.hstack([car, draws[0], draws[1]]))
    assert np.array_equal(r, car_r) and np.array_equal(t, car_t)


def test_product_of_two_controlled_problems_has_all_action_pairs():
    env = Product(MountainCar(), InvertedPendulum())
    assert env.n_actions == 9
    assert env.action_values[5].tolist() == [0.0, 50.0]  # index 5 = (1, 2)
    states = np.array([[0.49, 0.02, 1.5, 2.0]])
    _, r, t = env.step_batch(states, np.array([8]), np.random.default_rng(0))
    assert r[0] == 1.0 - 1.0 and t[0]  # goal and fall at once: rewards add


@pytest.mark.parametrize("make", [MountainCar, InvertedPendulum, lambda: pendulum_with_noise(3)])
def test_single_steps_equal_the_batch(make):
    env = make()
    obs, info = env.reset(seed=7)
    rng = np.random.default_rng(7)
    state = env.sample_starts(1, rng)[0]
    assert np.array_equal(obs, state) and info == {}
    for action in [0, 2, 1, 2, 0, 1][: env.n_actions * 2]:
        action = action % env.n_actions
        obs, r, term, trunc, _ = env.step(action)
        nxt, rb, tb = env.step_batch(state[None, :], np.array([action]), rng)
        assert np.array_equal(obs, nxt[0]) and r == rb[0] and term == tb[0] and not trunc
        state = nxt[0]
        if term:
            break


def test_reset_options_and_truncation():
    env = MountainCar(max_episode_steps=2)
    obs, _ = env.reset(seed=0, options={"state": [-0.5, 0.0]})
    assert obs.tolist() == [-0.5, 0.0]
    assert env.step(1)[3] is False
    assert env.step(1)[3] is True
    with pytest.raises(RuntimeError):
        MountainCar().step(0)


def test_bad_actions_and_states_are_rejected():
    env = MountainCar()
    with pytest.raises(ValueError, match="out of range"):
        env.step_batch(np.zeros((1, 2)), np.array([3]), None)
    with pytest.raises(ValueError, match="integer"):
        env.step_batch(np.zeros((1, 2)), np.array([0.5]), None)
    with pytest.raises(ValueError, match="shape"):
        env.step_batch(np.zeros((1, 3)), np.array([0]), None)


@pytest.mark.parametrize("make, names", [
    (lambda: MountainCar(max_episode_steps=0), "max_episode_steps"),
    (lambda: InvertedPendulum(max_episode_steps=-5), "max_episode_steps"),
    (lambda: NoiseProblem(max_episode_steps=2.5), "max_episode_steps"),
    (lambda: Product(MountainCar(), max_episode_steps="10"), "max_episode_steps"),
    (lambda: Product(), "at least one problem"),
    (lambda: Product(MountainCar(), "noise"), "problem 1 is str"),
    (lambda: pendulum_with_noise(-1), "k must lie in [0, inf]"),
    (lambda: pendulum_with_noise(1.5), "k must be an integer"),
    (lambda: MountainCar().sample_starts(-3, np.random.default_rng(0)), "n must lie in [0, inf]"),
    (lambda: InvertedPendulum().sample_starts(2.0, np.random.default_rng(0)), "n must be an integer"),
    (lambda: NoiseProblem().sample_starts(None, np.random.default_rng(0)), "n must be an integer"),
    (lambda: pendulum_with_noise(2).sample_starts(-1, np.random.default_rng(0)), "n must lie in"),
    (lambda: MountainCar().reset(options={"state": [0.1, 0.0, 0.0]}), 'options["state"] must have 2 entries'),
    (lambda: InvertedPendulum().reset(options={"state": [np.nan, 0.0]}), 'options["state"] contains NaN'),
    (lambda: MountainCar().step_batch(np.zeros((2, 3)), np.zeros(2, int), None), "states must have shape (n, 2)"),
    (lambda: InvertedPendulum().step_batch(np.zeros((1, 2)), np.array([3]), np.random.default_rng(0)),
     "out of range"),
])
def test_every_public_constructor_and_function_refuses_nonsense_by_name(make, names):
    with pytest.raises(ValueError) as err:
        make()
    assert names in str(err.value)


def test_an_episode_limit_truncates_after_that_many_steps():
    env = NoiseProblem(max_episode_steps=3)
    env.reset(seed=0)
    assert [env.step(0)[3] for _ in range(3)] == [False, False, True]
