"""The mountain car of the paper (section V.A)."""

from __future__ import annotations

import math

import numba
import numpy as np

from .base import Environment

__all__ = ["MountainCar"]


class MountainCar(Environment):
    """A car with too little power to climb the right hill directly.

    State (p, s): position and speed.  Actions ``a`` in {-1, 0, +1}
    (backward, nothing, forward), indices 0, 1, 2.  Dynamics (paper, section
    V.A; left-bound rule from Sutton & Barto)::

        s' = clip(s + FORCE a - GRAVITY cos(3 p), -MAX_SPEED, MAX_SPEED)
        p' = clip(p + s', MIN_POSITION, MAX_POSITION);  s' = 0 if p' = MIN_POSITION

    The transition with ``p' >= GOAL_POSITION`` is terminal and rewarded +1;
    every other reward is 0 (the protocol's choice, after Ernst et al.'s
    car-on-the-hill).  Starts are uniform over positions [-1.2, 0.5) and
    speeds [-0.07, 0.07].

    ==================  ========================================================
    Observation space   ``(p, s)`` in [-1.2, 0.5] x [-0.07, 0.07]
    Action space        ``Discrete(3)``: push -1, 0, +1 (``action_values``)
    Reward              +1 on reaching ``p >= 0.5``, 0 otherwise
    Starts              uniform over the whole state space (the paper)
    Episode end         terminated at the goal; truncated after
                        ``max_episode_steps`` steps if given (the paper
                        evaluates for 2000)
    ==================  ========================================================

    Parameters
    ----------
    max_episode_steps : int or None, default=None
        ``step`` reports ``truncated`` once an episode reaches this length.

    Examples
    --------
    >>> import numpy as np
    >>> car = MountainCar()
    >>> obs, info = car.reset(seed=0, options={"state": [0.49, 0.02]})
    >>> obs, reward, terminated, truncated, info = car.step(2)    # full throttle, just below the goal
    >>> reward, terminated, truncated
    (1.0, True, False)
    >>> nxt, rewards, done = car.step_batch(np.array([[-0.5, 0.0]]), np.array([1]), None)  # no push at rest
    >>> bool(nxt[0, 1] < 0)    # gravity pulls the car back down the slope
    True
    """

    FORCE = 0.001
    GRAVITY = 0.0025
    MAX_SPEED = 0.07
    MIN_POSITION = -1.2
    MAX_POSITION = 0.5
    GOAL_POSITION = 0.5

    state_dim = 2
    n_actions = 3
    action_values = np.array([-1.0, 0.0, 1.0])
    observation_low = np.array([MIN_POSITION, -MAX_SPEED])
    observation_high = np.array([MAX_POSITION, MAX_SPEED])

    def sample_starts(self, n, rng):
        n = self.check_count(n)
        p = rng.uniform(self.MIN_POSITION, self.MAX_POSITION, n)
        s = rng.uniform(-self.MAX_SPEED, self.MAX_SPEED, n)
        return np.column_stack([p, s])

    def step_batch(self, states, actions, rng):
        states = self.check_states(states)
        a = self.action_values[self.check_actions(actions)]
        nxt = np.empty((states.shape[0], 2))
        _step(np.ascontiguousarray(states), a, self.FORCE, self.GRAVITY, self.MAX_SPEED, self.MIN_POSITION,
              self.MAX_POSITION, nxt)
        goal = nxt[:, 0] >= self.GOAL_POSITION
        return nxt, goal.astype(np.float64), goal


@numba.njit(cache=True)
def _step(states, a, force, gravity, max_speed, min_position, max_position, out):  # pragma: no cover - compiled
    """The dynamics of every row, numpy's operations in the same order (the same bits, less call overhead)."""
    for i in range(states.shape[0]):
        p, s = states[i, 0], states[i, 1]
        s2 = min(max(s + force * a[i] - gravity * math.cos(3.0 * p), -max_speed), max_speed)
        p2 = min(max(p + s2, min_position), max_position)
        out[i, 0] = p2
        out[i, 1] = 0.0 if p2 <= min_position else s2
