"""The controller that knows the model: its linearisation, its gains, its levels, and what it refuses."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from lwprfq.envs.lqr import LQRPolicy, run_episodes
from lwprfq.envs.wrappers import make_robot

DOUBLE = "InvertedDoublePendulum-v5"


@pytest.fixture(scope="module")
def lqr():
    return LQRPolicy(DOUBLE)


def test_the_linear_model_predicts_one_step_of_mujoco_near_the_upright(lqr):
    import gymnasium

    env = gymnasium.make(DOUBLE).unwrapped
    rng = np.random.default_rng(0)
    for _ in range(5):
        x, u = 1e-3 * rng.standard_normal(6), 1e-3 * rng.standard_normal(1)
        mujoco.mj_resetData(env.model, env.data)
        env.data.qpos[:], env.data.qvel[:], env.data.ctrl[:] = x[:3], x[3:], u
        for _ in range(env.frame_skip):
            mujoco.mj_step(env.model, env.data)
        after = np.concatenate([env.data.qpos, env.data.qvel])
        linear = lqr.A_ @ x + lqr.B_ @ u
        assert np.linalg.norm(after - linear) < 1e-3 * np.linalg.norm(after)  # second order in the state's size


def test_the_gains_stabilise_the_linear_model(lqr):
    assert lqr.K_.shape == (1, 6) and lqr.ctrl_range_ == (-1.0, 1.0)
    assert max(abs(np.linalg.eigvals(lqr.A_ - lqr.B_ @ lqr.K_))) < 1
    assert max(abs(np.linalg.eigvals(lqr.A_))) > 1  # the upright is unstable without them


def test_the_state_is_read_off_the_observation():
    import gymnasium

    env = gymnasium.make(DOUBLE)
    obs, _ = env.reset(seed=3)
    for _ in range(5):
        obs, *_ = env.step(np.array([0.3], np.float32))
    data = env.unwrapped.data
    expected = np.concatenate([data.qpos, data.qvel])
    np.testing.assert_allclose(LQRPolicy(DOUBLE).state(obs)[0], expected, atol=1e-12)
    np.testing.assert_allclose(LQRPolicy(DOUBLE).state(np.append(obs, [0.5, -0.5]))[0], expected, atol=1e-12)


def test_levels_pick_the_nearest_and_apply_it_as_the_discrete_robot_does():
    levels = (-1.0, -0.5, 0.0, 0.5, 1.0)
    policy, free = LQRPolicy(DOUBLE, levels), LQRPolicy(DOUBLE)
    obs = np.random.default_rng(1).normal(0, 0.05, (50, 9))
    u = free.force(obs)
    index = policy(obs)
    assert np.array_equal(index, np.argmin(np.abs(u[:, None] - np.array(levels)), axis=1))
    assert np.array_equal(policy.applied(obs), np.array(levels)[index])
    robot = make_robot(DOUBLE, levels)  # the same episode through DiscreteActions: the same length
    obs, _ = robot.reset(seed=7)
    length, done = 0, False
    while not done:
        obs, _, terminated, truncated, _ = robot.step(int(policy(obs[None, :])[0]))
        length, done = length + 1, terminated or truncated
    assert run_episodes(policy, [7])[0].tolist() == [length]


def test_continuous_force_balances_and_three_levels_do_not(lqr):
    lengths, returns = run_episodes(lqr, range(3))
    assert lengths.tolist() == [1000] * 3 and returns.min() > 9000
    three, _ = run_episodes(LQRPolicy(DOUBLE, (-1.0, 0.0, 1.0)), range(3))
    assert three.max() < 1000
    assert run_episodes(lqr, [0], max_steps=10)[0].tolist() == [10]


@pytest.mark.parametrize("kwargs, says", [
    ({"env_id": "CartPole-v1"}, "knows how to read the state"),
    ({"env_id": DOUBLE, "action_cost": 0.0}, "action_cost"),
    ({"env_id": DOUBLE, "state_cost": -1.0}, "state_cost"),
    ({"env_id": DOUBLE, "state_cost": [1.0, 2.0]}, "state_cost"),
    ({"env_id": DOUBLE, "levels": (0.5,)}, "levels"),
    ({"env_id": DOUBLE, "levels": (-2.0, 0.0, 1.0)}, "levels"),
])
def test_bad_arguments_are_refused_by_name(kwargs, says):
    with pytest.raises(ValueError, match=says):
        LQRPolicy(**kwargs)
