"""The evaluation criteria."""

from __future__ import annotations

import numpy as np
import pytest

from lwprfq import InvertedPendulum, MountainCar, average_length, bellman_residual, steps_to_goal


def pump(states):
    """Push in the direction of motion: solves mountain car from everywhere."""
    return np.where(states[:, 1] >= 0, 2, 0)


def test_steps_to_goal_matches_step_by_step_simulation():
    env = MountainCar()
    starts = env.sample_starts(40, np.random.default_rng(0))
    res = steps_to_goal(env, pump, starts, 500)
    assert res.success_fraction == 1.0 and res.steps.min() >= 1
    for i in (0, 7, 33):
        env.reset(options={"state": starts[i]})
        n, done = 0, False
        while not done:
            _, _, done, _, _ = env.step(int(pump(env.state[None, :])[0]))
            n += 1
        assert res.steps[i] == n
    assert res.mean_steps == pytest.approx(res.steps.mean())


def test_failures_are_excluded_from_e_n_and_counted():
    env = MountainCar()
    starts = np.array([[0.45, 0.06], [-0.5, 0.0]])
    res = steps_to_goal(env, lambda s: np.ones(len(s), dtype=int), starts, 100)  # do nothing
    assert res.steps.tolist() == [1, -1] and res.mean_steps == 1.0 and res.success_fraction == 0.5


def test_average_length_with_and_without_early_stop():
    env = InvertedPendulum()
    starts = env.sample_starts(20, np.random.default_rng(0))
    nothing = lambda s: np.ones(len(s), dtype=int)  # noqa: E731
    full = average_length(env, nothing, starts, 300, rng=np.random.default_rng(1))
    assert full.complete and not full.all_survived and 1 < full.mean_length < 300
    early = average_length(env, nothing, starts, 300, stop_at_first_fall=True, rng=np.random.default_rng(1))
    assert not early.complete and early.mean_length <= full.mean_length
    assert early.lengths.min() == full.lengths.min()


def test_bellman_residual_is_zero_for_the_exact_q_and_positive_otherwise(chain):
    q_star = chain.optimal_q(0.9)

    def q(states, table=q_star):
        full = np.vstack([table, np.zeros((1, 2))])  # the terminal state's row is never used
        return full[states[:, 0].astype(int)]

    S = np.repeat(np.arange(chain.n_states - 1.0), 2)[:, None]
    A = np.tile([0, 1], chain.n_states - 1)
    assert bellman_residual(chain, q, S, A, 0.9) == 0.0
    perturbed = q_star.copy()
    perturbed[2, 1] += 0.1
    br = bellman_residual(chain, lambda s: q(s, perturbed), S, A, 0.9)
    assert br > 0
    # the perturbed entry, and the two pairs whose successor is state 2
    # (1, right) and (3, left), whose backups rise by gamma * 0.1
    assert br == pytest.approx((0.1**2 + 2 * (0.9 * 0.1) ** 2) / len(S))


def test_bellman_residual_of_zero_q_on_mountain_car_is_the_goal_rate():
    env = MountainCar()
    rng = np.random.default_rng(0)
    S = env.sample_starts(5000, rng)
    A = rng.integers(0, 3, 5000)
    br = bellman_residual(env, lambda s: np.zeros((len(s), 3)), S, A, 0.95)
    _, r, _ = env.step_batch(S, A, None)
    assert br == pytest.approx(np.mean(r))
