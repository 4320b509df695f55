"""Small regression data sets: the "cross" function of Vijayakumar et al. (2005).

The benchmark (``python -m lwprfq bench``), the tests and notebook 00 learn
the same function; it lives here so that none of them takes data from
another's module.
"""

from __future__ import annotations

import numpy as np

__all__ = ["cross2d", "cross_data"]


def cross2d(X: np.ndarray) -> np.ndarray:
    """The "cross" function of the first two inputs (any further inputs are irrelevant to it).

    ``max(exp(-10 x1^2), exp(-50 x2^2), 1.25 exp(-5 (x1^2 + x2^2)))``, of
    Vijayakumar, D'Souza & Schaal (2005), section 4.1.

    Examples
    --------
    >>> import numpy as np
    >>> float(cross2d(np.zeros((1, 2)))[0])
    1.25
    """
    X = np.asarray(X, dtype=np.float64)
    x1, x2 = X[:, 0], X[:, 1]
    return np.maximum.reduce([np.exp(-10 * x1**2), np.exp(-50 * x2**2), 1.25 * np.exp(-5 * (x1**2 + x2**2))])


def cross_data(n: int = 500, n_in: int = 2, noise: float = 0.1, seed=0) -> tuple[np.ndarray, np.ndarray]:
    """``n`` inputs uniform on [-1, 1]^n_in and the cross function of them plus Gaussian noise.

    Parameters
    ----------
    n : int, default=500
        Number of samples.
    n_in : int, default=2
        Number of inputs (at least 2; those past the second are irrelevant).
    noise : float, default=0.1
        Standard deviation of the noise added to the targets.
    seed : int or numpy.random.Generator, default=0
        The draws' seed.

    Returns
    -------
    X : ndarray of shape (n, n_in)
    y : ndarray of shape (n,)

    Examples
    --------
    >>> from lwprfq.lwpr.datasets import cross_data
    >>> X, y = cross_data(200, n_in=3, seed=1)
    >>> X.shape, y.shape
    ((200, 3), (200,))
    """
    if n_in < 2:
        raise ValueError(f"n_in must be at least 2 (the cross function has two inputs), got {n_in!r}")
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (n, n_in))
    return X, cross2d(X) + noise * rng.standard_normal(n)
