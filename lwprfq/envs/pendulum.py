"""The inverted pendulum on a cart of Lagoudakis & Parr (2003, LSPI)."""

from __future__ import annotations

import math

import numba
import numpy as np

from .base import Environment

__all__ = ["InvertedPendulum"]


class InvertedPendulum(Environment):
    """Balance a pendulum hinged on a cart by pushing the cart.

    State (theta, theta_dot): angle from upright (rad) and angular speed.
    Actions: a force u in {-50, 0, +50} N (indices 0, 1, 2), to which uniform
    noise in [-NOISE, NOISE] N is added at every step.  Dynamics (LSPI,
    section 7.1)::

        theta_ddot = (g sin(theta) - alpha m l theta_dot^2 sin(2 theta) / 2 - alpha cos(theta) u)
                     / (4 l / 3 - alpha m l cos^2(theta)),   alpha = 1 / (m + M)

    integrated with classical fourth-order Runge-Kutta over DT with u held
    (the protocol's choice: LSPI does not state its integrator).  Reward 0
    while ``|theta| <= pi/2``; the step that leaves that range gives -1 and is
    terminal.  Starts are uniform in [-1e-3, 1e-3]^2 (the paper).

    ==================  ========================================================
    Observation space   ``(theta, theta_dot)``: [-pi/2, pi/2] x R
    Action space        ``Discrete(3)``: force -50, 0, +50 N, plus uniform noise
                        in [-10, 10] N
    Reward              -1 on the step that falls (``|theta| > pi/2``), else 0
    Starts              uniform in [-1e-3, 1e-3]^2
    Episode end         terminated when it falls; truncated after
                        ``max_episode_steps`` steps if given (the paper
                        balances for 3000)
    ==================  ========================================================

    Parameters
    ----------
    max_episode_steps : int or None, default=None
        ``step`` reports ``truncated`` once an episode reaches this length.

    Examples
    --------
    >>> env = InvertedPendulum(max_episode_steps=3000)
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, bool(abs(obs[0]) <= 1e-3)
    ((2,), True)
    >>> steps, terminated = 0, False
    >>> while not terminated:                  # doing nothing: it falls within a few seconds
    ...     obs, reward, terminated, truncated, info = env.step(1)
    ...     steps += 1
    >>> reward, bool(steps < 100)
    (-1.0, True)
    """

    GRAVITY = 9.8
    PENDULUM_MASS = 2.0
    CART_MASS = 8.0
    LENGTH = 0.5
    DT = 0.1
    NOISE = 10.0
    FALL_ANGLE = np.pi / 2
    START_RANGE = 1e-3

    state_dim = 2
    n_actions = 3
    action_values = np.array([-50.0, 0.0, 50.0])
    observation_low = np.array([-np.pi / 2, -np.inf])
    observation_high = np.array([np.pi / 2, np.inf])

    def sample_starts(self, n, rng):
        n = self.check_count(n)
        return rng.uniform(-self.START_RANGE, self.START_RANGE, (n, 2))

    def angular_acceleration(self, theta, theta_dot, u):
        """Right-hand side of the pendulum's equation of motion."""
        m, l = self.PENDULUM_MASS, self.LENGTH
        alpha = 1.0 / (self.PENDULUM_MASS + self.CART_MASS)
        cos = np.cos(theta)
        num = self.GRAVITY * np.sin(theta) - alpha * m * l * theta_dot**2 * np.sin(2 * theta) / 2 - alpha * cos * u
        return num / (4 * l / 3 - alpha * m * l * cos**2)

    def step_batch(self, states, actions, rng):
        states = self.check_states(states)
        u = self.action_values[self.check_actions(actions)] + rng.uniform(-self.NOISE, self.NOISE, states.shape[0])
        nxt = np.empty((states.shape[0], 2))
        _rk4(np.ascontiguousarray(states), u, self.DT, self.GRAVITY, self.PENDULUM_MASS, self.LENGTH,
             1.0 / (self.PENDULUM_MASS + self.CART_MASS), nxt)
        fell = np.abs(nxt[:, 0]) > self.FALL_ANGLE
        return nxt, np.where(fell, -1.0, 0.0), fell


@numba.njit(cache=True)
def _acceleration(theta, theta_dot, u, g, m, l, alpha):  # pragma: no cover - compiled
    """:meth:`InvertedPendulum.angular_acceleration` on numbers, its operations in the same order."""
    cos = math.cos(theta)
    num = g * math.sin(theta) - alpha * m * l * (theta_dot * theta_dot) * math.sin(2 * theta) / 2 - alpha * cos * u
    return num / (4 * l / 3 - alpha * m * l * (cos * cos))


@numba.njit(cache=True)
def _rk4(states, u, h, g, m, l, alpha, out):  # pragma: no cover - compiled
    """One classical Runge-Kutta step of every row, u held.

    Compiled because a rollout steps a hundred states thousands of times and
    numpy's per-call cost dominated; the arithmetic is numpy's, operation by
    operation (no fused multiply-adds), so the results are the same bits.
    """
    for i in range(states.shape[0]):
        theta, omega, ui = states[i, 0], states[i, 1], u[i]
        k1t, k1w = omega, _acceleration(theta, omega, ui, g, m, l, alpha)
        k2t = omega + h / 2 * k1w
        k2w = _acceleration(theta + h / 2 * k1t, omega + h / 2 * k1w, ui, g, m, l, alpha)
        k3t = omega + h / 2 * k2w
        k3w = _acceleration(theta + h / 2 * k2t, omega + h / 2 * k2w, ui, g, m, l, alpha)
        k4t = omega + h * k3w
        k4w = _acceleration(theta + h * k3t, omega + h * k3w, ui, g, m, l, alpha)
        out[i, 0] = theta + h / 6 * (k1t + 2 * k2t + 2 * k3t + k4t)
        out[i, 1] = omega + h / 6 * (k1w + 2 * k2w + 2 * k3w + k4w)
