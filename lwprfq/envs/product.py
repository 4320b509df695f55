"""The noise problem and the Cartesian product of problems (section V.A)."""

from __future__ import annotations

import numpy as np

from .base import Environment


class NoiseProblem(Environment):
    """One irrelevant state dimension: redrawn uniformly after every step.

    A single action, reward 0, never terminal; states uniform in
    [LOW, HIGH] (the distribution is the protocol's choice: inputs are
    normalised before learning, so its scale does not matter).
    """

    LOW = -1.0
    HIGH = 1.0

    state_dim = 1
    n_actions = 1
    action_values = np.array([0.0])
    observation_low = np.array([LOW])
    observation_high = np.array([HIGH])

    def sample_starts(self, n, rng):
        return rng.uniform(self.LOW, self.HIGH, (n, 1))

    def step_batch(self, states, actions, rng):
        states = self.check_states(states)
        self.check_actions(actions)
        n = states.shape[0]
        return rng.uniform(self.LOW, self.HIGH, (n, 1)), np.zeros(n), np.zeros(n, dtype=bool)


class Product(Environment):
    """The Cartesian product of problems.

    State: the concatenation of the components' states; actions: the
    Cartesian product of their action sets (index = ``numpy.ravel_multi_index``
    of the component indices, the first component varying slowest); reward:
    the sum; terminal when any component is.  Each component draws from the
    generator in turn, in the order given.

    ``Product(InvertedPendulum(), NoiseProblem(), NoiseProblem())`` is the
    pendulum with two noise problems: 4 state dimensions, 3 actions.
    """

    def __init__(self, *problems: Environment, max_episode_steps=None):
        if not problems:
            raise ValueError("Product needs at least one problem")
        super().__init__(max_episode_steps)
        self.problems = tuple(problems)
        self.state_dim = sum(p.state_dim for p in problems)
        self._shape = tuple(p.n_actions for p in problems)
        self.n_actions = int(np.prod(self._shape))
        self._cuts = np.cumsum([p.state_dim for p in problems])[:-1]
        self.observation_low = np.concatenate([p.observation_low for p in problems])
        self.observation_high = np.concatenate([p.observation_high for p in problems])
        combos = np.array(np.unravel_index(np.arange(self.n_actions), self._shape)).T
        self.action_values = np.array([[p.action_values[i] for p, i in zip(problems, row)] for row in combos])

    def sample_starts(self, n, rng):
        return np.concatenate([p.sample_starts(n, rng) for p in self.problems], axis=1)

    def step_batch(self, states, actions, rng):
        states = self.check_states(states)
        parts = np.split(states, self._cuts, axis=1)
        component_actions = np.unravel_index(self.check_actions(actions), self._shape)
        nxt, reward, term = [], np.zeros(states.shape[0]), np.zeros(states.shape[0], dtype=bool)
        for problem, s, a in zip(self.problems, parts, component_actions):
            s2, r, t = problem.step_batch(s, a, rng)
            nxt.append(s2)
            reward += r
            term |= t
        return np.concatenate(nxt, axis=1), reward, term

    def __repr__(self) -> str:
        return f"Product({', '.join(repr(p) for p in self.problems)})"
