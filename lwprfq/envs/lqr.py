"""A controller that knows the model: the ceiling a learner on a MuJoCo balancing robot is measured against.

:class:`LQRPolicy` linearises a robot's MuJoCo model about the upright by
central finite differences of ``mj_step`` (over one environment step, the
``frame_skip`` physics steps that gymnasium's ``step`` takes), solves the
discrete-time Riccati equation (``scipy.linalg.solve_discrete_are``) and
applies the law ``u = -K x`` to the state it reads off each observation,
clipped to the actuator's range -- or, given ``levels``, the level nearest
to it: the index a :class:`~lwprfq.envs.wrappers.DiscreteActions` robot
takes.  The nearest level is also the greedy action of the model's own
value function: the one-step cost ``x'^T P x' + R u^2`` is a convex
quadratic in ``u`` whose minimum is the law's force, so over a set of
levels it is least at the nearest one -- what Fitted-Q would choose, were
its Q the model's.  Before blaming a learner for failing to balance with a
set of force levels, this measures whether those levels allow it: where the
controller balances, the levels do; where it falls, a cleverer use of the
same levels (one that plans over several steps) might still balance, so a
failure here bounds what the levels allow only for one-step greedy control.

The observation carries the whole state on both robots:
``InvertedPendulum-v5`` shows ``(x, theta, x', theta')``;
``InvertedDoublePendulum-v5`` shows ``x``, the sines and cosines of the two
angles (recovered with ``arctan2``), the three velocities (clipped to
[-10, 10], far from the upright only) and one constraint force, unused.
Inputs appended after those (:class:`~lwprfq.envs.wrappers.NoiseInputs`)
are ignored.
"""

from __future__ import annotations

import numpy as np

from ..utils.validation import check_number

__all__ = ["LQRPolicy", "ROBOT_STATES", "run_episodes"]

#: per supported robot, how its observation gives MuJoCo's state (qpos, qvel)
ROBOT_STATES = ("InvertedPendulum-v5", "InvertedDoublePendulum-v5")


class LQRPolicy:
    """The discrete-time LQR law of a MuJoCo balancing robot, linearised about the upright.

    Parameters
    ----------
    env_id : {"InvertedPendulum-v5", "InvertedDoublePendulum-v5"}
        The robot, as gymnasium registers it.
    levels : sequence of float, optional
        Force levels: the policy returns the index of the level nearest to
        the law's force (for a :class:`~lwprfq.envs.wrappers.DiscreteActions`
        robot built on the same levels); default None: the force itself,
        clipped to the actuator's range, as a ``(n, 1)`` action.
    state_cost : float or array of shape (nq + nv,), default=1.0
        The diagonal of the state's cost matrix Q.
    action_cost : float, default=1.0
        The force's cost R.
    eps : float, default=1e-6
        The finite-difference step of the linearisation.

    Attributes
    ----------
    A_, B_ : ndarray
        The linearised one-step dynamics, ``x' = A x + B u``.
    K_ : ndarray of shape (1, nq + nv)
        The gains: ``u = -K x``.
    ctrl_range_ : tuple of float
        The actuator's range.

    Examples
    --------
    >>> from lwprfq.envs.lqr import LQRPolicy, run_episodes
    >>> lengths, returns = run_episodes(LQRPolicy("InvertedDoublePendulum-v5"), seeds=[0, 1, 2])
    >>> lengths.tolist()
    [1000, 1000, 1000]
    >>> run_episodes(LQRPolicy("InvertedDoublePendulum-v5", levels=(-1.0, 0.0, 1.0)), seeds=[0, 1, 2])[0].tolist()
    [424, 606, 73]
    """

    def __init__(self, env_id: str, levels=None, *, state_cost=1.0, action_cost: float = 1.0, eps: float = 1e-6):
        if env_id not in ROBOT_STATES:
            raise ValueError(f"LQRPolicy knows how to read the state of {ROBOT_STATES}, not of {env_id!r}")
        check_number(action_cost, "action_cost", low=0.0, low_open=True)
        check_number(eps, "eps", low=0.0, low_open=True)
        self.env_id = env_id
        self.levels = None if levels is None else np.asarray(levels, dtype=float)
        self.state_cost = state_cost
        self.action_cost = action_cost
        self.eps = eps
        self._linearise()
        self._check_levels()

    def _check_levels(self) -> None:
        if self.levels is None:
            return
        low, high = self.ctrl_range_
        if (self.levels.ndim != 1 or self.levels.size < 2 or not np.all(np.isfinite(self.levels))
                or np.unique(self.levels).size != self.levels.size):
            raise ValueError(f"levels must be at least two distinct finite forces, got {self.levels.tolist()}")
        if self.levels.min() < low or self.levels.max() > high:
            raise ValueError(f"levels must lie in the actuator's range [{low}, {high}], got {self.levels.tolist()}")

    def _linearise(self) -> None:
        import gymnasium
        import scipy.linalg

        env = gymnasium.make(self.env_id).unwrapped
        model, data = env.model, env.data
        self.ctrl_range_ = tuple(float(v) for v in model.actuator_ctrlrange[0])
        n = model.nq + model.nv
        cost = np.asarray(self.state_cost, dtype=float)
        if cost.shape not in ((), (n,)) or not np.all(np.isfinite(cost)) or np.any(cost < 0):
            raise ValueError(f"state_cost must be a non-negative number or {n} of them (the diagonal of Q over "
                             f"qpos and qvel), got {self.state_cost!r}")
        Q = np.diag(np.broadcast_to(cost, (n,)))
        step = _one_step(model, data, env.frame_skip)
        x0, u0 = np.zeros(n), np.zeros(1)
        columns = [(step(x0 + e, u0) - step(x0 - e, u0)) / (2 * self.eps) for e in self.eps * np.eye(n)]
        self.A_ = np.column_stack(columns)
        self.B_ = ((step(x0, u0 + self.eps) - step(x0, u0 - self.eps)) / (2 * self.eps))[:, None]
        R = np.array([[self.action_cost]])
        P = scipy.linalg.solve_discrete_are(self.A_, self.B_, Q, R)
        self.K_ = np.linalg.solve(R + self.B_.T @ P @ self.B_, self.B_.T @ P @ self.A_)
        env.close()

    def state(self, observations) -> np.ndarray:
        """MuJoCo's state ``(qpos, qvel)`` per row of ``observations``."""
        obs = np.atleast_2d(np.asarray(observations, dtype=float))
        if self.env_id == "InvertedPendulum-v5":
            return obs[:, :4]
        angles = np.arctan2(obs[:, 1:3], obs[:, 3:5])
        return np.column_stack([obs[:, :1], angles, obs[:, 5:8]])

    def force(self, observations) -> np.ndarray:
        """The law's force per row, clipped to the actuator's range."""
        return np.clip(-(self.state(observations) @ self.K_.T)[:, 0], *self.ctrl_range_)

    def __call__(self, observations) -> np.ndarray:
        """The action per row: the force as an ``(n, 1)`` array, or with ``levels`` the nearest level's index."""
        u = self.force(observations)
        if self.levels is None:
            return u[:, None]
        return np.argmin(np.abs(u[:, None] - self.levels[None, :]), axis=1)

    def applied(self, observations) -> np.ndarray:
        """The force the robot receives per row: the law's, or with ``levels`` the level chosen (as
        :class:`~lwprfq.envs.wrappers.DiscreteActions` applies it)."""
        return self.force(observations) if self.levels is None else self.levels[self(observations)]


def run_episodes(policy: LQRPolicy, seeds, max_steps: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``policy`` on its robot for one episode per seed (gymnasium's reset with that seed); ``(lengths, returns)``.

    An episode ends where the robot falls (terminated) or at the time limit
    (1000 steps), or after ``max_steps``.

    Examples
    --------
    >>> lengths, returns = run_episodes(LQRPolicy("InvertedPendulum-v5", levels=(-3.0, 0.0, 3.0)), seeds=range(4))
    >>> lengths.tolist(), returns.tolist()
    ([1000, 1000, 810, 1000], [1000.0, 1000.0, 809.0, 1000.0])
    """
    import gymnasium

    env = gymnasium.make(policy.env_id)
    lengths, returns = [], []
    for seed in seeds:
        obs, _ = env.reset(seed=int(seed))
        length, total, done = 0, 0.0, False
        while not done and (max_steps is None or length < max_steps):
            force = np.asarray(policy.applied(obs[None, :]), dtype=np.float32)
            obs, reward, terminated, truncated, _ = env.step(force)
            length, total, done = length + 1, total + float(reward), terminated or truncated
        lengths.append(length)
        returns.append(total)
    env.close()
    return np.array(lengths), np.array(returns)


def _one_step(model, data, frame_skip: int):
    """``(x, u) -> x'``: one environment step of MuJoCo from state ``x`` with force ``u``, from a reset."""
    import mujoco

    def step(x, u):
        mujoco.mj_resetData(model, data)  # no warm start or time carried over between evaluations
        data.qpos[:], data.qvel[:] = x[:model.nq], x[model.nq:]
        data.ctrl[:] = u
        for _ in range(frame_skip):
            mujoco.mj_step(model, data)
        return np.concatenate([data.qpos, data.qvel])

    return step
