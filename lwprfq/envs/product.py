"""The noise problem and the Cartesian product of problems (section V.A)."""

from __future__ import annotations

import numpy as np

from .base import Environment

__all__ = ["NoiseProblem", "Product"]


class NoiseProblem(Environment):
    """One irrelevant state dimension: redrawn uniformly after every step.

    A single action, reward 0, never terminal; states uniform in
    [LOW, HIGH] (the distribution is the protocol's choice: inputs are
    normalised before learning, so its scale does not matter).

    ==================  ========================================================
    Observation space   one number in [-1, 1]
    Action space        ``Discrete(1)``
    Reward              0
    Episode end         never terminated; truncated after ``max_episode_steps``
    ==================  ========================================================

    Examples
    --------
    >>> import numpy as np
    >>> nxt, reward, done = NoiseProblem().step_batch(np.zeros((3, 1)), np.zeros(3, int), np.random.default_rng(0))
    >>> nxt.shape, bool(np.all(np.abs(nxt) <= 1)), reward.tolist(), done.tolist()
    ((3, 1), True, [0.0, 0.0, 0.0], [False, False, False])
    """

    LOW = -1.0
    HIGH = 1.0

    state_dim = 1
    n_actions = 1
    action_values = np.array([0.0])
    observation_low = np.array([LOW])
    observation_high = np.array([HIGH])

    def sample_starts(self, n, rng):
        n = self.check_count(n)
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

    ==================  ========================================================
    Observation space   the components' observations, concatenated
    Action space        ``Discrete(prod of the components' action counts)``
    Reward              the sum of the components' rewards
    Episode end         terminated when any component is; truncated after
                        ``max_episode_steps`` steps if given
    ==================  ========================================================

    Parameters
    ----------
    *problems : Environment
        The components, at least one.
    max_episode_steps : int or None, default=None
        ``step`` reports ``truncated`` once an episode reaches this length.

    Examples
    --------
    >>> from lwprfq import InvertedPendulum
    >>> env = Product(InvertedPendulum(), NoiseProblem(), NoiseProblem())    # Table II with k = 2
    >>> env.state_dim, env.n_actions
    (4, 3)
    >>> obs, info = env.reset(seed=0)
    >>> obs, reward, terminated, truncated, info = env.step(2)
    >>> obs.shape, reward, terminated
    ((4,), 0.0, False)
    """

    def __init__(self, *problems: Environment, max_episode_steps=None):
        if not problems:
            raise ValueError("Product needs at least one problem")
        for i, problem in enumerate(problems):
            if not isinstance(problem, Environment):
                raise ValueError(f"Product's problems must be environments; problem {i} is "
                                 f"{type(problem).__name__} {problem!r}")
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
        n = self.check_count(n)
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
