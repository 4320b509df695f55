"""The compiled pass of on-line Fitted-Q over LWPR models (one per action).

The interface on-line Fitted-Q uses (``lwprfq.fitted_q``):
:func:`compiled_pass_applies` and :func:`lwpr_pass`; the rest drives the
package's private kernels.

For every transition in order: the target ``r + gamma max_a Q(s', a)`` from
the current models (``r`` alone when s' is terminal), then one LWPR update of
the model of the action taken.  All per-action stores go to the kernel as
tuples, so that a whole pass runs without returning to Python except to
grow a store that is full.
"""

from __future__ import annotations

import numpy as np

# these kernels inline helpers of _arithmetic, _learning and _prediction, and numba's disk cache checks only
# this file: after changing those, clear the caches (README, LWPR in a few lines)
from . import _arithmetic as arithmetic
from . import _layout as L
from . import _learning as learning
from . import _prediction as prediction
from .model import fitted_arguments, is_plain, start_afresh

CUTOFF = 0.001  # LWPR.predict's default

__all__ = ["compiled_pass_applies", "lwpr_pass"]


def compiled_pass_applies(models) -> bool:
    """True for LWPR models of one output, one parameter set, unit normalisation.

    Examples
    --------
    >>> from lwprfq import LWPR
    >>> from lwprfq.lwpr.online import compiled_pass_applies
    >>> compiled_pass_applies([LWPR(init_D=4.0), LWPR(init_D=4.0)])
    True
    >>> compiled_pass_applies([LWPR(init_D=4.0), LWPR(init_D=9.0)])    # two parameter sets: the Python pass
    False
    """
    if not models or not all(is_plain(m) for m in models):
        return False
    first = models[0].get_params()
    return all(
        all(np.array_equal(np.asarray(v), np.asarray(first[k])) for k, v in m.get_params().items())
        for m in models
    )


def lwpr_pass(models, S, A, R, S2, terminal, gamma) -> None:
    """One on-line pass over the transitions, updating ``models`` in place.

    Parameters
    ----------
    models : list of LWPR
        One model per action, fitted or new (:func:`compiled_pass_applies` must hold).
    S, S2 : ndarray of shape (n, d)
        States and next states, as the models see them (normalised).
    A : ndarray of shape (n,) of int
        Actions taken, indices into ``models``.
    R : ndarray of shape (n,)
        Rewards.
    terminal : ndarray of shape (n,) of bool
        Whether ``S2`` ends its episode (then the target is ``R`` alone).
    gamma : float
        Discount factor.

    Examples
    --------
    Two actions on a chain where action 1 is rewarded: after some passes, Q(s, 1) > Q(s, 0).

    >>> import numpy as np
    >>> from lwprfq import LWPR
    >>> from lwprfq.lwpr.online import lwpr_pass
    >>> rng = np.random.default_rng(0)
    >>> S = rng.uniform(-1, 1, (400, 1)); A = rng.integers(0, 2, 400)
    >>> R = A.astype(float); S2 = np.clip(S + 0.1, -1, 1); terminal = np.zeros(400, bool)
    >>> models = [LWPR(init_D=4.0), LWPR(init_D=4.0)]
    >>> for _ in range(20):
    ...     lwpr_pass(models, S, A, R, S2, terminal, 0.5)
    >>> q0, q1 = (m.predict(np.zeros((1, 1)))[0] for m in models)
    >>> bool(q1 > q0 > 0)
    True
    """
    n_in = S.shape[1]
    for m in models:
        if not hasattr(m, "n_in_"):
            start_afresh(m, n_in)
    checked = fitted_arguments(models[0])
    stores = [m.stores_[0] for m in models]
    counts_before = [int(np.sum(A == a)) for a in range(len(models))]
    scratch = learning.new_scratch(n_in)
    one_row = learning.new_row(n_in)
    row = 0
    while row < S.shape[0]:
        fields = tuple(tuple(getattr(st, f) for st in stores) for f in L.RFStore.FIELDS)
        row, full = _pass(checked["dims"], S, A, R, S2, terminal, gamma, CUTOFF, *fields, checked["par"],
                          checked["init"], row, *scratch,
                          np.zeros((0, n_in)), *one_row)
        if full >= 0:
            stores[full].reserve(1)
    for m, n in zip(models, counts_before):
        m.n_data_ += n


@arithmetic.jit_no_refcount
def _pass(dims, S, A, R, S2, T, gamma, cutoff, mats, pvecs, projs, vecs, scals, nregs, counts, par, init, start,
          ws_mats, ws_vecs, ws_xres,
          no_rows, x_row, y_row, yp_row):
    # each update goes through update_rows as a one-row batch: the per-sample
    # step is compiled once per dimension for every caller (13 s each)
    n = S.shape[0]
    n_in = len(dims)
    n_act = len(mats)
    # predict_one's work arrays: rows of update_rows' scratch, free between its calls
    dx, s, xu = ws_vecs[7], ws_vecs[5], ws_vecs[6]
    for row in range(start, n):
        target = R[row]
        if not T[row]:
            best = -np.inf
            for b in range(n_act):
                qb = prediction.predict_one(n_in, S2[row], cutoff, mats[b], pvecs[b], projs[b], vecs[b], scals[b],
                                            nregs[b], counts[b], par, dx, s, xu)
                best = max(best, qb)
            target += gamma * best
        a = A[row]
        if counts[a][L.N_RFS] >= nregs[a].shape[0]:
            return row, a
        for i in range(n_in):
            x_row[0, i] = S[row, i]
        y_row[0] = target
        learning.update_rows(dims, x_row, y_row, np.int64(0), mats[a], pvecs[a], projs[a], vecs[a], scals[a], nregs[a],
                      counts[a], par, init, yp_row, ws_mats, ws_vecs, ws_xres, no_rows)
    return n, -1
