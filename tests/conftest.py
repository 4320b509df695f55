"""Shared test fixtures: a small deterministic chain MDP with known optimal Q."""

from __future__ import annotations

import numpy as np
import pytest

from lwprfq.envs import Environment
from lwprfq.fitted_q.transitions import Transitions


class Chain(Environment):
    """States 0..N-1 on a line; action 0 steps left, 1 steps right.

    Stepping right from N-2 into N-1 is terminal with reward 1; every other
    reward is 0.  Deterministic.
    """

    state_dim = 1
    n_actions = 2
    action_values = np.array([-1.0, 1.0])

    def __init__(self, n_states=6):
        super().__init__()
        self.n_states = n_states
        self.observation_low = np.array([0.0])
        self.observation_high = np.array([n_states - 1.0])

    def sample_starts(self, n, rng):
        return rng.integers(0, self.n_states - 1, (n, 1)).astype(float)

    def step_batch(self, states, actions, rng):
        s = self.check_states(states)[:, 0]
        a = self.check_actions(actions)
        nxt = np.clip(s + np.where(a == 1, 1.0, -1.0), 0, self.n_states - 1)
        goal = nxt == self.n_states - 1
        return nxt[:, None], goal.astype(float), goal

    def all_transitions(self) -> Transitions:
        S = np.repeat(np.arange(self.n_states - 1.0), 2)[:, None]
        A = np.tile([0, 1], self.n_states - 1)
        nxt, r, t = self.step_batch(S, A, None)
        return Transitions(S, A, r, nxt, t, n_actions=2)

    def optimal_q(self, gamma: float) -> np.ndarray:
        """Q* on the non-terminal states by value iteration, (N-1, 2)."""
        q = np.zeros((self.n_states, 2))
        S = np.arange(self.n_states - 1.0)[:, None]
        for _ in range(10 * self.n_states):
            new = np.zeros_like(q)
            for a in (0, 1):
                nxt, r, t = self.step_batch(S, np.full(len(S), a), None)
                new[:-1, a] = r + gamma * np.where(t, 0.0, q[nxt[:, 0].astype(int)].max(axis=1))
            q = new
        return q[:-1]


@pytest.fixture
def chain():
    return Chain()
