"""Which input dimensions a fitted LWPR model uses (section V.D's claim, measured).

The paper says that on the pendulum with noise problems "only relevant
dimensions are selected by LWPR".  Two places in a receptive field can show
it:

- the PLS projection directions ``u_r``: a field that ignores input ``j``
  has directions with no weight on it.  Each direction counts in proportion
  to how strongly the local model follows it, ``|beta_r| * ||u_r||`` (the
  slope along the unit direction, invariant to the scale of ``u_r``); the
  share of input ``j`` in a field is
  ``sum_r |beta_r| ||u_r|| (u_rj / ||u_r||)^2 / sum_r |beta_r| ||u_r||``;
- the distance metric ``D`` when it is learnt: a field narrow along ``j``
  (large ``D_jj``) distinguishes states along ``j``; the share of input
  ``j`` is ``D_jj / trace(D)``.  With a constant D = dI it is uniform.

Shares sum to 1 over the inputs of a field; 1 / n_in is what a field that
treats all inputs alike gives.  They are computed in the model's own
(normalised) input space -- with Fitted-Q, standardised states.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import LWPR

__all__ = ["Relevance", "relevance"]


@dataclass(frozen=True)
class Relevance:
    """Per-field and overall shares of each input dimension (what :func:`relevance` returns).

    Examples
    --------
    >>> import numpy as np
    >>> from lwprfq.lwpr.relevance import Relevance
    >>> r = Relevance(directions=np.array([[0.9, 0.1], [0.5, 0.5]]), metric=np.array([[0.8, 0.2], [0.6, 0.4]]),
    ...               n_data=np.array([30.0, 10.0]))
    >>> r.overall_directions.round(3).tolist()    # weighted by the fields' data, 3 to 1
    [0.8, 0.2]
    """

    directions: np.ndarray  #: (K, n_in) share of each input in the PLS directions of each trusted field
    metric: np.ndarray  #: (K, n_in) share of each input in the diagonal of each trusted field's D
    n_data: np.ndarray  #: (K,) the fields' (forgetting-weighted) numbers of updates

    @property
    def overall_directions(self) -> np.ndarray:
        """(n_in,) the directions' shares averaged over fields, weighted by their data."""
        return _weighted_mean(self.directions, self.n_data)

    @property
    def overall_metric(self) -> np.ndarray:
        """(n_in,) the metric's shares averaged over fields, weighted by their data."""
        return _weighted_mean(self.metric, self.n_data)


def relevance(model: LWPR, output: int = 0) -> Relevance:
    """The relevance of each input dimension to ``model`` (its trusted fields only).

    Examples
    --------
    The cross function of two inputs with a third that it ignores: the learnt
    metrics give the third input the smallest share.

    >>> from lwprfq import LWPR
    >>> from lwprfq.lwpr.datasets import cross_data
    >>> from lwprfq.lwpr.relevance import relevance
    >>> X, y = cross_data(2000, n_in=3, seed=0)
    >>> model = LWPR(init_D=10.0, init_alpha=100.0, meta=True).fit(X, y)
    >>> shares = relevance(model).overall_metric
    >>> shares.shape, bool(shares.argmin() == 2)
    ((3,), True)
    """
    if not isinstance(model, LWPR):
        raise ValueError(f"relevance needs an LWPR model, got {type(model).__name__}")
    rf = model.receptive_fields(output)
    keep = np.flatnonzero(rf.trusted)
    n_in = rf.center.shape[1]
    directions = np.zeros((keep.size, n_in))
    for row, k in enumerate(keep):
        U = rf.U[k, : rf.n_proj[k]]
        length = np.linalg.norm(U, axis=1)
        weight = np.abs(rf.beta[k, : rf.n_proj[k]]) * length
        used = length > 0
        unit2 = (U[used] / length[used, None]) ** 2
        total = weight[used].sum()
        directions[row] = weight[used] @ unit2 / total if total > 0 else unit2.mean(axis=0)
    diag = np.einsum("kii->ki", rf.D[keep]) * rf.norm_in**2  # back to the normalised space
    metric = diag / diag.sum(axis=1, keepdims=True)
    return Relevance(directions, metric, np.asarray(rf.n_data[keep], dtype=np.float64))


def _weighted_mean(shares: np.ndarray, weights: np.ndarray) -> np.ndarray:
    if shares.shape[0] == 0:
        return np.full(shares.shape[1], np.nan)
    return (weights @ shares) / weights.sum()
