"""The small environment interface that Fitted-Q and the criteria use."""

from __future__ import annotations

import numpy as np

from ..utils.validation import as_float_array, as_generator, check_number

__all__ = ["Environment"]


class Environment:
    """An episodic problem with a continuous state and discrete actions.

    Subclasses define ``state_dim``, ``n_actions``, ``action_values``,
    ``observation_low``/``observation_high``, :meth:`sample_starts` and the
    vectorised dynamics :meth:`step_batch`.  The single-episode API mirrors
    gymnasium: ``reset(seed=None, options=None) -> (obs, info)`` and
    ``step(action) -> (obs, reward, terminated, truncated, info)``.

    Parameters
    ----------
    max_episode_steps : int or None, default=None
        ``step`` reports ``truncated`` once an episode reaches this length.

    Examples
    --------
    A new problem is a subclass with its sizes, its starts and its vectorised
    dynamics; the single-episode API comes with it.  A point on a line, pushed
    left or right, that ends its episode past 1:

    >>> import numpy as np
    >>> from lwprfq.envs import Environment
    >>> class Line(Environment):
    ...     state_dim, n_actions = 1, 2
    ...     action_values = np.array([-0.1, 0.1])
    ...     observation_low, observation_high = np.array([-1.0]), np.array([1.0])
    ...     def sample_starts(self, n, rng):
    ...         return rng.uniform(-0.5, 0.5, (n, 1))
    ...     def step_batch(self, states, actions, rng):
    ...         nxt = states + self.action_values[actions][:, None]
    ...         done = nxt[:, 0] > 1.0
    ...         return nxt, np.where(done, 1.0, 0.0), done
    >>> env = Line(max_episode_steps=50)
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, env.step(1)[2:4]     # (terminated, truncated) after one step
    ((1,), (False, False))
    """

    state_dim: int
    n_actions: int
    action_values: np.ndarray
    observation_low: np.ndarray
    observation_high: np.ndarray

    def __init__(self, max_episode_steps: int | None = None):
        if max_episode_steps is not None:
            max_episode_steps = check_number(max_episode_steps, "max_episode_steps", low=1, integer=True)
        self.max_episode_steps = max_episode_steps
        self.np_random: np.random.Generator | None = None
        self.state: np.ndarray | None = None
        self._elapsed = 0

    # --- to be provided by each problem ---------------------------------

    def sample_starts(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` start states from the problem's start distribution."""
        raise NotImplementedError

    def step_batch(self, states, actions, rng: np.random.Generator):
        """One step from many states at once.

        Parameters
        ----------
        states : array of shape (n, state_dim)
        actions : int array of shape (n,), action indices
        rng : numpy.random.Generator
            The only source of randomness.

        Returns
        -------
        next_states (n, state_dim), rewards (n,), terminated (n,) bool
        """
        raise NotImplementedError

    # --- gymnasium-style single episode -----------------------------------

    def reset(self, seed=None, options: dict | None = None):
        """Start an episode; ``options={"state": s}`` starts from ``s``."""
        if seed is not None or self.np_random is None:
            self.np_random = as_generator(seed)
        if options and "state" in options:
            state = as_float_array(options["state"], 'options["state"]', 1)
            if state.shape != (self.state_dim,):
                raise ValueError(f'options["state"] must have {self.state_dim} entries, got shape {state.shape}')
        else:
            state = self.sample_starts(1, self.np_random)[0]
        self.state = state.copy()
        self._elapsed = 0
        return self.state.copy(), {}

    def step(self, action):
        """Apply one action index; returns (obs, reward, terminated, truncated, info)."""
        if self.state is None:
            raise RuntimeError("call reset() before step()")
        action = self.check_actions(np.asarray([action]))
        nxt, reward, term = self.step_batch(self.state[None, :], action, self.np_random)
        self.state = nxt[0].copy()
        self._elapsed += 1
        truncated = self.max_episode_steps is not None and self._elapsed >= self.max_episode_steps
        return self.state.copy(), float(reward[0]), bool(term[0]), bool(truncated and not term[0]), {}

    # --- shared checks ------------------------------------------------------

    def check_actions(self, actions) -> np.ndarray:
        """Action indices as an int64 array, each in ``range(n_actions)``."""
        a = np.asarray(actions)
        if a.dtype.kind not in "iu":
            if a.dtype.kind == "f" and np.all(np.isfinite(a)) and np.all(a == np.round(a)):
                a = a.astype(np.int64)
            else:
                raise ValueError(f"actions must be integer indices in [0, {self.n_actions}), got {actions!r}")
        a = a.astype(np.int64, copy=False)
        if a.size and (a.min() < 0 or a.max() >= self.n_actions):
            bad = a[(a < 0) | (a >= self.n_actions)][0]
            raise ValueError(f"action index {bad} out of range [0, {self.n_actions})")
        return a

    @staticmethod
    def check_count(n) -> int:
        """A number of states to draw: an integer >= 0 (``ValueError`` naming ``n`` otherwise)."""
        return check_number(n, "n", low=0, integer=True)

    def check_states(self, states) -> np.ndarray:
        s = np.asarray(states, dtype=np.float64)
        if s.ndim != 2 or s.shape[1] != self.state_dim:
            raise ValueError(f"states must have shape (n, {self.state_dim}), got {s.shape}")
        return s

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"
