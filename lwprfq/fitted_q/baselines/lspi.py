"""Least-squares policy iteration (Lagoudakis & Parr 2003, reference [5]).

LSPI evaluates the current greedy policy with LSTDQ on a fixed set of
transitions -- the linear system ``A w = b`` with

    A = sum_i phi(s_i, a_i) (phi(s_i, a_i) - gamma phi(s'_i, pi(s'_i)))^T,
    b = sum_i phi(s_i, a_i) r_i,

the second term dropped on terminal transitions -- and makes the policy
greedy in ``Q(s, a) = phi(s, a)^T w``, until the weights stop changing.
The features are Gaussian radial basis functions, one block per action
(:class:`GaussianRBF`); :func:`pendulum_features` are those of their
inverted-pendulum experiment.

Choices of ours, where the paper of LSPI does not fix one: the first
policy evaluated is the uniformly random one, in expectation (``phi(s',
pi)`` is the mean over actions), so no tie-break decides it; the system is
solved exactly, falling back to least squares (the minimum-norm solution)
when ``A`` is singular, as with features that the data never excite.

For speed, the discounted term of ``A`` is computed in full for the first
greedy policy only; after that it is updated with the transitions whose
greedy next action changed, which after the first few iterations are a few
per cent (the result differs from a full recomputation only in rounding).
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

from ..iteration import QLearner

__all__ = ["LSPI", "GaussianRBF", "box_features", "pendulum_features"]


class GaussianRBF:
    """Gaussian RBF features of (state, action): a constant and one bump per centre, per action.

    ``basis(S)`` is ``[1, exp(-sum_j ((s_j - mu_ij) / sigma_j)^2 / 2) for each centre mu_i]``;
    the feature vector of (s, a) holds it in the block of action ``a`` and
    zeros elsewhere, so ``Q(s, a) = basis(s) @ W[a]``.

    Parameters
    ----------
    centres : array (n_centres, state_dim)
    sigma : float or array (state_dim,), default=1.0
        The width, per state dimension if an array.

    Centres on a grid (:meth:`grid`) are evaluated as products of
    per-dimension Gaussians, ``exp(-z_1^2 / 2) * exp(-z_2^2 / 2) * ...``:
    the same function, with ``state_dim * len(axis)`` exponentials per state
    instead of one per centre (730 Gaussians in 6-D: 18 instead of 729).

    Examples
    --------
    >>> import numpy as np
    >>> from lwprfq.fitted_q.baselines import GaussianRBF
    >>> features = GaussianRBF.grid([(-1.0, 0.0, 1.0), (-1.0, 1.0)], sigma=1.0)
    >>> features, features.n_basis
    (GaussianRBF(6 centres in 2-D), 7)
    >>> features.basis(np.array([[0.0, 1.0]])).round(3)    # the constant, then the centre at (0, 1) is 1
    array([[1.   , 0.082, 0.607, 0.135, 1.   , 0.082, 0.607]])
    """

    def __init__(self, centres, sigma=1.0):
        self.centres = np.atleast_2d(np.asarray(centres, dtype=np.float64))
        self.sigma = np.broadcast_to(np.asarray(sigma, dtype=np.float64), self.centres.shape[1:]).copy()
        if not (self.sigma > 0).all():
            raise ValueError(f"sigma must be positive, got {sigma!r}")
        self.axes = None  # set by grid(): the centres are their Cartesian product

    @classmethod
    def grid(cls, axes, sigma=1.0) -> "GaussianRBF":
        """Centres on the Cartesian product of the 1-D ``axes`` (the first varying slowest)."""
        axes = [np.asarray(a, dtype=np.float64).ravel() for a in axes]
        mesh = np.meshgrid(*axes, indexing="ij")
        features = cls(np.column_stack([m.ravel() for m in mesh]), sigma)
        features.axes = axes
        return features

    @property
    def state_dim(self) -> int:
        return self.centres.shape[1]

    @property
    def n_basis(self) -> int:
        return self.centres.shape[0] + 1

    def basis(self, S) -> np.ndarray:
        """(n, n_basis): the per-action block of features of each state."""
        S = np.ascontiguousarray(S, dtype=np.float64)
        if S.ndim != 2 or S.shape[1] != self.state_dim:
            raise ValueError(f"states must have shape (n, {self.state_dim}), got {S.shape}")
        out = np.empty((S.shape[0], self.n_basis))
        out[:, 0] = 1.0
        if self.axes is None:
            out[:, 1:] = _gaussians(_scaled_sq_distances(S, self.centres, self.sigma))
            return out
        # the grid's Gaussians factorise: outer products of per-dimension factors, first axis slowest
        factors = _gaussians(np.hstack([((S[:, j:j + 1] - axis[None, :]) / self.sigma[j]) ** 2
                                        for j, axis in enumerate(self.axes)]))
        _grid_products(factors, np.array([len(a) for a in self.axes], dtype=np.int64), out)
        return out

    def __repr__(self) -> str:
        return f"GaussianRBF({self.centres.shape[0]} centres in {self.state_dim}-D)"


def pendulum_features(n_noise: int = 0) -> GaussianRBF:
    """LSPI's pendulum features: a 3 x 3 grid over angle {-pi/4, 0, pi/4} and speed {-1, 0, 1}, sigma = 1.

    With ``n_noise`` irrelevant dimensions (Table II's problems, uniform in
    [-1, 1]) the grid is extended to them by 3 centres {-1/2, 0, 1/2} each
    -- a feature designer who does not know which inputs matter treats all
    alike -- so the block grows to ``1 + 3^(2 + n_noise)`` features.

    Examples
    --------
    >>> from lwprfq.fitted_q.baselines import pendulum_features
    >>> pendulum_features().n_basis, pendulum_features(n_noise=2).n_basis
    (10, 82)
    """
    axes = [(-np.pi / 4, 0.0, np.pi / 4), (-1.0, 0.0, 1.0)] + [(-0.5, 0.0, 0.5)] * n_noise
    return GaussianRBF.grid(axes, 1.0)


def box_features(low, high, n_per_dim: int) -> GaussianRBF:
    """The same recipe on a bounded state box: ``n_per_dim`` evenly spaced centres per dimension, sigma = spacing.

    Examples
    --------
    >>> from lwprfq import MountainCar
    >>> from lwprfq.fitted_q.baselines import box_features
    >>> car = MountainCar()
    >>> box_features(car.observation_low, car.observation_high, 5)
    GaussianRBF(25 centres in 2-D)
    """
    low, high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
    axes = [np.linspace(lo, hi, n_per_dim) for lo, hi in zip(low, high)]
    return GaussianRBF.grid(axes, (high - low) / (n_per_dim - 1))


class LSPI(QLearner):
    """Least-squares policy iteration with LSTDQ on fixed transitions.

    Parameters
    ----------
    features : GaussianRBF (or anything with ``basis(S)`` and ``n_basis``)
    gamma : float in [0, 1), default=0.95
    max_iterations : int, default=20
        Policy iterations at most.
    tol : float or None, default=1e-5
        Stop when the largest change of a weight falls below it; None runs
        all ``max_iterations``.

    Attributes
    ----------
    weights_ : array (n_actions, n_basis)
    history_, n_iterations_, stopped_by_ : as for :class:`~lwprfq.FittedQ`,
        an iteration being one policy evaluation and improvement.

    Examples
    --------
    LSPI's own pendulum experiment in small: its features, random episodes, and
    the greedy policy's balancing time from 20 starts (3000 steps at most):

    >>> import numpy as np
    >>> from lwprfq import InvertedPendulum, average_length, random_trajectories
    >>> from lwprfq.fitted_q.baselines import LSPI, pendulum_features
    >>> pendulum = InvertedPendulum()
    >>> data = random_trajectories(pendulum, 300, 100, rng=np.random.default_rng(0))
    >>> lspi = LSPI(pendulum_features()).fit(data)
    >>> lspi.weights_.shape, lspi.stopped_by_
    ((3, 10), 'tol')
    >>> res = average_length(pendulum, lspi.greedy_action, np.zeros((20, 2)), 3000, rng=np.random.default_rng(1))
    >>> print(f"balanced {res.mean_length:.0f} steps on average")
    balanced ... steps on average
    """

    _fitted_attribute = "weights_"
    normalize = False  # the features are defined in the problem's own units

    def __init__(self, features, *, gamma=0.95, max_iterations=20, tol=1e-5):
        self.features = features
        self.gamma = gamma
        self.max_iterations = max_iterations
        self.tol = tol

    def fit(self, transitions, callback=None) -> "LSPI":
        """Run LSPI; ``callback(iteration, lspi)`` as for :meth:`FittedQ.fit <lwprfq.FittedQ.fit>`."""
        T = self._check(transitions)
        if T.state_dim != self.features.state_dim:
            raise ValueError(f"features are for {self.features.state_dim}-D states, transitions have {T.state_dim}")
        self._set_normalisation(T)
        F, F2 = self.features.basis(T.states), self.features.basis(T.next_states)
        m, k = T.n_actions, self.features.n_basis
        A_fixed, b = _fixed_part(F, T.actions, T.rewards, m)
        G = F2 * (self.gamma * (~T.terminal))[:, None]  # gamma phi(s'), zero after a terminal step
        discounted = _uniform_part(F, G, T.actions, m)  # the uniformly random policy first
        greedy = None
        W = np.zeros((m, k))
        self._start_history(T)
        for it in range(1, self.max_iterations + 1):
            t0 = time.perf_counter()
            W_new = _solve(A_fixed - discounted, b).reshape(m, k)
            delta, W = float(np.abs(W_new - W).max()), W_new
            self.weights_ = W
            previous, greedy = greedy, np.argmax(F2 @ W.T, axis=1)
            if previous is None:
                discounted = _greedy_part(F, G, T.actions, greedy, m)
            else:
                _update_greedy_part(discounted, F, G, T.actions, previous, greedy, m)
            if self._after_iteration(it, delta, time.perf_counter() - t0, callback, F @ W.T):
                break
        return self

    def _q_normalised(self, S) -> np.ndarray:
        return self.features.basis(S) @ self.weights_.T


def _fixed_part(F, actions, rewards, m):
    """The policy-independent terms: block-diagonal sum phi phi^T and b."""
    k = F.shape[1]
    A = np.zeros((m * k, m * k))
    b = np.zeros(m * k)
    for a in range(m):
        Fa = F[actions == a]
        A[a * k:(a + 1) * k, a * k:(a + 1) * k] = Fa.T @ Fa
        b[a * k:(a + 1) * k] = Fa.T @ rewards[actions == a]
    return A, b


def _uniform_part(F, G, actions, m):
    """sum_i phi(s_i, a_i) gamma phi(s'_i, pi)^T for the uniformly random pi: every next block gets 1/m."""
    k = F.shape[1]
    out = np.zeros((m * k, m * k))
    for a in range(m):
        rows = actions == a
        block = (F[rows].T @ G[rows]) / m
        for a2 in range(m):
            out[a * k:(a + 1) * k, a2 * k:(a2 + 1) * k] = block
    return out


def _greedy_part(F, G, actions, greedy, m):
    """sum_i phi(s_i, a_i) gamma phi(s'_i, greedy_i)^T: each sample adds to the one block (a_i, greedy_i)."""
    k = F.shape[1]
    out = np.zeros((m * k, m * k))
    for a in range(m):
        for a2 in range(m):
            rows = (actions == a) & (greedy == a2)
            out[a * k:(a + 1) * k, a2 * k:(a2 + 1) * k] = F[rows].T @ G[rows]
    return out


def _update_greedy_part(out, F, G, actions, previous, greedy, m):
    """Move the samples whose greedy next action changed from their old block of ``out`` to their new one.

    The samples that move alike (same action, same old and new next
    action) share one product, added to the new block and taken from the old.
    """
    k = F.shape[1]
    changed = np.flatnonzero(previous != greedy)
    move = (actions[changed] * m + previous[changed]) * m + greedy[changed]
    for code in np.unique(move):
        rows = changed[move == code]
        a, old, new = code // (m * m), (code // m) % m, code % m
        product = F[rows].T @ G[rows]
        out[a * k:(a + 1) * k, new * k:(new + 1) * k] += product
        out[a * k:(a + 1) * k, old * k:(old + 1) * k] -= product


@njit(cache=True, nogil=True)
def _scaled_sq_distances(S, centres, sigma):
    """|(s - mu_i) / sigma|^2 for every row and centre, summed over the dimensions in order."""
    n, d = S.shape
    out = np.empty((n, centres.shape[0]))
    for r in range(n):
        for c in range(centres.shape[0]):
            acc = 0.0
            for j in range(d):
                z = (S[r, j] - centres[c, j]) / sigma[j]
                acc += z * z
            out[r, c] = acc
    return out


@njit(cache=True, nogil=True)
def _gaussians(sq):
    """``exp(-sq / 2)`` elementwise, by the C library's ``exp``.

    Not numpy's: on CPUs with AVX-512 numpy evaluates float64 ``exp`` with
    its own vector code (``numpy.lib.introspect.opt_func_info("exp")`` lists
    it as X86_V4), which need not round as the C library does, and LSPI's
    solves turn a last-bit difference of a feature into another policy.
    Elsewhere numpy's ``exp`` gives the same bits as this.
    """
    out = np.empty_like(sq)
    flat, into = sq.reshape(-1), out.reshape(-1)
    for i in range(flat.shape[0]):
        into[i] = math.exp(-0.5 * flat[i])
    return out


@njit(cache=True, nogil=True)
def _grid_products(factors, lengths, out):
    """``out[r, 1:]``: the products of one factor per dimension, the last dimension varying fastest.

    The product is built one dimension at a time, ``((1 * f_0) * f_1) * ...``,
    the order of the outer products it replaces; no (n, n_basis)
    intermediates are written.
    """
    n = factors.shape[0]
    size = out.shape[1] - 1
    prod = np.empty(size)
    grown = np.empty(size)
    for r in range(n):
        prod[0] = 1.0
        have = 1
        col = 0
        for j in range(lengths.shape[0]):
            length = lengths[j]
            for c in range(have):
                for i in range(length):
                    grown[c * length + i] = prod[c] * factors[r, col + i]
            have *= length
            col += length
            prod, grown = grown, prod
        for c in range(size):
            out[r, 1 + c] = prod[c]


def _solve(A, b):
    try:
        w = np.linalg.solve(A, b)
        if np.isfinite(w).all():
            return w
    except np.linalg.LinAlgError:
        pass
    return np.linalg.lstsq(A, b, rcond=None)[0]
