"""The inverted pendulum on a cart of Lagoudakis & Parr (2003, LSPI)."""

from __future__ import annotations

import numpy as np

from .base import Environment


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
    while |theta| <= pi/2; the step that leaves that range gives -1 and is
    terminal.  Starts are uniform in [-1e-3, 1e-3]^2 (the paper).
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
        theta, omega = states[:, 0], states[:, 1]
        h = self.DT
        f = self.angular_acceleration
        k1t, k1w = omega, f(theta, omega, u)
        k2t, k2w = omega + h / 2 * k1w, f(theta + h / 2 * k1t, omega + h / 2 * k1w, u)
        k3t, k3w = omega + h / 2 * k2w, f(theta + h / 2 * k2t, omega + h / 2 * k2w, u)
        k4t, k4w = omega + h * k3w, f(theta + h * k3t, omega + h * k3w, u)
        theta2 = theta + h / 6 * (k1t + 2 * k2t + 2 * k3t + k4t)
        omega2 = omega + h / 6 * (k1w + 2 * k2w + 2 * k3w + k4w)
        fell = np.abs(theta2) > self.FALL_ANGLE
        return np.column_stack([theta2, omega2]), np.where(fell, -1.0, 0.0), fell
