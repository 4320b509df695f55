"""The paper's evaluation criteria (section V.C.1 and V.D), vectorised.

A *policy* is any callable mapping an (n, state_dim) array of states to n
action indices, e.g. ``FittedQ.greedy_action``; a *Q function* maps states
to an (n, n_actions) array of values, e.g. a fitted ``FittedQ`` itself.
All episodes of a criterion are simulated together with ``step_batch``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..utils.validation import as_generator

__all__ = ["EpisodeLengths", "StepsToGoal", "average_length", "bellman_residual", "random_policy",
           "sample_bellman_residual", "steps_to_goal"]


@dataclass(frozen=True)
class StepsToGoal:
    """E[n]: the mean steps to the goal over the starts that reach it (what :func:`steps_to_goal` returns).

    Examples
    --------
    >>> import numpy as np
    >>> from lwprfq import MountainCar, steps_to_goal
    >>> car = MountainCar()
    >>> push = lambda s: np.where(s[:, 1] < 0, 0, 2)    # push along the velocity: a good policy by hand
    >>> res = steps_to_goal(car, push, car.sample_starts(50, np.random.default_rng(0)), 500)
    >>> res.success_fraction, res.steps.shape
    (1.0, (50,))
    """

    mean_steps: float  #: E[n] over successful starts (NaN if none succeeds)
    success_fraction: float  #: fraction of starts reaching the goal in time
    steps: np.ndarray  #: steps of each start, -1 where it failed


@dataclass(frozen=True)
class EpisodeLengths:
    """Mean episode length before termination, capped at ``max_steps`` (what :func:`average_length` returns).

    Examples
    --------
    >>> import numpy as np
    >>> from lwprfq import InvertedPendulum, average_length
    >>> pendulum = InvertedPendulum()
    >>> res = average_length(pendulum, lambda s: np.ones(len(s), int), np.zeros((20, 2)), 3000,
    ...                      rng=np.random.default_rng(0))    # no force at all: the pole falls
    >>> bool(res.mean_length < 100), res.lengths.shape
    (True, (20,))
    """

    mean_length: float  #: exact when ``complete``, else a lower bound
    lengths: np.ndarray  #: per start; a lower bound for unfinished ones if not complete
    complete: bool  #: False when stopped at the first fall
    all_survived: bool  #: no episode terminated within ``max_steps``


def _starts(starts) -> np.ndarray:
    S = np.asarray(starts, dtype=np.float64)
    if S.ndim != 2 or S.shape[0] == 0:
        raise ValueError(f"starts must be a non-empty (n, state_dim) array, got shape {S.shape}")
    return S


def _rollout(env, policy, starts, max_steps, rng, stop_at_first_end=False):
    """Run every start until it terminates or ``max_steps``; (end step or -1, stopped early)."""
    states = _starts(starts)
    rng = as_generator(rng)
    ended = np.full(states.shape[0], -1, dtype=np.int64)
    alive = np.arange(states.shape[0])
    for t in range(1, max_steps + 1):
        actions = np.asarray(policy(states), dtype=np.int64)
        states, _, term = env.step_batch(states, actions, rng)
        if term.any():
            ended[alive[term]] = t
            if stop_at_first_end:
                return ended, t
            alive, states = alive[~term], states[~term]
            if alive.size == 0:
                break
    return ended, None


def steps_to_goal(env, policy, starts, max_steps: int, rng=None) -> StepsToGoal:
    """E[n] of the paper: steps to reach the goal (a terminal transition).

    Failures -- starts still running after ``max_steps`` -- are excluded
    from the mean, as in the paper; their share is ``1 - success_fraction``.

    Examples
    --------
    Pushing the car in the direction it moves reaches the goal from every start:

    >>> import numpy as np
    >>> from lwprfq import MountainCar, steps_to_goal
    >>> car = MountainCar()
    >>> push = lambda S: np.where(S[:, 1] >= 0, 2, 0)    # forward while it rolls forward, else backward
    >>> res = steps_to_goal(car, push, car.sample_starts(100, np.random.default_rng(0)), 2000)
    >>> print(f"E[n] = {res.mean_steps:.1f}, success {res.success_fraction:.2f}")
    E[n] = ..., success 1.00
    """
    steps, _ = _rollout(env, policy, starts, max_steps, rng)
    ok = steps >= 0
    mean = float(steps[ok].mean()) if ok.any() else float("nan")
    return StepsToGoal(mean, float(ok.mean()), steps)


def average_length(env, policy, starts, max_steps: int, stop_at_first_fall: bool = False, rng=None) -> EpisodeLengths:
    """Mean number of steps before termination (the pendulum's fall), capped.

    With ``stop_at_first_fall`` the simulation ends as soon as one episode
    terminates: enough to know the policy does not keep every start up
    (Table I's test), and cheap for bad policies.  The mean is then a lower
    bound, and ``complete`` is False.

    Examples
    --------
    >>> import numpy as np
    >>> from lwprfq import InvertedPendulum, average_length, random_policy
    >>> env = InvertedPendulum()
    >>> starts = env.sample_starts(100, np.random.default_rng(0))
    >>> res = average_length(env, random_policy(3, rng=np.random.default_rng(1)), starts, 3000,
    ...                      rng=np.random.default_rng(2))
    >>> res.mean_length < 20, res.complete, res.all_survived    # a random policy lets the pole fall at once
    (True, True, False)
    """
    ended, stopped_at = _rollout(env, policy, starts, max_steps, rng, stop_at_first_fall)
    lengths = np.where(ended >= 0, ended, max_steps if stopped_at is None else stopped_at)
    return EpisodeLengths(float(lengths.mean()), lengths, stopped_at is None, bool((ended < 0).all()))


def bellman_residual(env, q, states, actions, gamma: float, n_samples: int = 1, rng=None) -> float:
    """Eq. (11): mean of (Q(s, a) - (HQ)(s, a))^2 over the given pairs.

    ``(HQ)(s, a) = E[r + gamma max_a' Q(s', a')]`` (``r`` alone when the
    transition is terminal) is computed with the simulator, as the mean of
    ``n_samples`` draws of s' (1 suffices for deterministic dynamics).

    Examples
    --------
    Q = 0 on mountain car: the residual is the mean squared reward, here the
    share of the pairs whose step reaches the goal.

    >>> import numpy as np
    >>> from lwprfq import MountainCar, bellman_residual
    >>> car = MountainCar()
    >>> zero = lambda S: np.zeros((len(S), 3))
    >>> S = np.array([[0.45, 0.06], [-0.5, 0.0]])
    >>> bellman_residual(car, zero, S, actions=[2, 1], gamma=0.95)
    0.5
    """
    S = _starts(states)
    A = np.asarray(actions, dtype=np.int64)
    if A.shape != (S.shape[0],):
        raise ValueError(f"actions must have shape ({S.shape[0]},), got {A.shape}")
    if n_samples < 1:
        raise ValueError(f"n_samples must be at least 1, got {n_samples}")
    rng = as_generator(rng)
    q_sa = np.asarray(q(S))[np.arange(S.shape[0]), A]
    S_rep = np.tile(S, (n_samples, 1))
    nxt, r, term = env.step_batch(S_rep, np.tile(A, n_samples), rng)
    backup = r + gamma * np.where(term, 0.0, np.asarray(q(nxt)).max(axis=1))
    hq = backup.reshape(n_samples, S.shape[0]).mean(axis=0)
    return float(np.mean((q_sa - hq) ** 2))


def sample_bellman_residual(q, transitions, gamma: float) -> float:
    """Eq. (11) on the training tuples, with the sample Bellman operator.

    ``mean((Q(s, a) - r - gamma max_a' Q(s', a'))^2)`` over the transitions
    (``r`` alone after a terminal step): the residual Fitted-Q itself sees,
    one drawn s' per pair instead of the expectation, so that it includes
    the variance of the dynamics.  Q = 0 scores ``mean(r^2)``.

    Examples
    --------
    >>> import numpy as np
    >>> from lwprfq import Transitions
    >>> from lwprfq.fitted_q.evaluation import sample_bellman_residual
    >>> T = Transitions([[0.0], [1.0]], [0, 1], [0.0, 2.0], [[1.0], [2.0]], [False, True])
    >>> sample_bellman_residual(lambda s: np.zeros((len(s), 2)), T, 0.9)    # Q = 0: mean(r^2)
    2.0
    """
    T = transitions
    q_sa = np.asarray(q(T.states))[np.arange(len(T)), T.actions]
    backup = T.rewards + gamma * np.where(T.terminal, 0.0, np.asarray(q(T.next_states)).max(axis=1))
    return float(np.mean((q_sa - backup) ** 2))


def random_policy(n_actions: int, rng=None):
    """The uniform random policy over ``n_actions`` actions.

    Examples
    --------
    >>> import numpy as np
    >>> from lwprfq import random_policy
    >>> random_policy(3, rng=np.random.default_rng(0))(np.zeros((5, 2)))
    array([2, 1, 1, 0, 0])
    """
    rng = as_generator(rng)
    return lambda states: rng.integers(0, n_actions, np.asarray(states).shape[0])
