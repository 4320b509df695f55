"""Derivatives of LWPR's prediction: Jacobians, Hessians, the confidence's Jacobian, the largest activation.

As the C library computes them (``lwpr_predict_J``, ``lwpr_predict_JcJ``,
``lwpr_predict_JH`` and ``lwpr_predict``'s ``max_w``).  The prediction
``y = sum_k w_k y_k / sum_k w_k`` over the trusted fields activated above
the cutoff has a field's affine model ``y_k = beta0 + slope . (x - mean)``
and activation ``w_k(q)``, ``q = (x - c)' D (x - c)``, so

    dy/dx   = (sum_k (y_k dw_k + w_k slope_k) - y sum_k dw_k) / W,   dw_k = 2 w'(q) D (x - c)
    d2y/dx2 = (sum_k (y_k d2w_k + slope_k dw_k' + dw_k slope_k') - y sum_k d2w_k) / W - (dy a' + a dy'),

with ``a = sum_k dw_k / W`` and ``d2w_k = 4 w''(q) D(x-c) (D(x-c))' + 2 w'(q) D``.  The
confidence ``sqrt(R) / W``, ``R = sum_k w_k (sigma2_k + y_k^2) - W y^2``, is
differentiated the same way, ``sigma2_k = Gamma_k (1 + w_k sum_j s_j^2 / SSs2_j)``
with the field's PLS projections ``s``.  Each row is computed in normalised
units and scaled back as the C library does.

Deviation, stated: where the confidence is exactly 0 (R = 0, at the edge of a
field's data) the C library's Jacobian of it is NaN (it differentiates a
square root at 0); here it is 0, the one-sided limit of a minimum.
"""

from __future__ import annotations

import numpy as np

from . import _arithmetic as arithmetic
from . import _layout as L
from . import _prediction as prediction

inline, jit = arithmetic.inline, arithmetic.jit

#: none: a user calls the methods of LWPR that are built on it (predict_jacobian, predict_hessian, max_activation)
__all__ = []


def field_maps(store, gathered: tuple, n_in: int) -> tuple:
    """The trusted fields' arrays the kernels read: centre, metric, the field table (beta0, slope, mean: see
    :mod:`._arithmetic`), and for the bounds the projections' linear maps, SSs2, Gamma and counts.

    ``gathered`` is the store's ``gather_trusted`` tuple, which predict already caches (``store.cache``).
    """
    keep, centre, metric, *_, table = gathered
    T = keep.size
    maps = np.zeros((T, n_in, n_in))  # row j: ds_j/dx
    ss2 = np.ones((T, n_in))
    gamma = np.zeros(T)
    n_used = np.zeros(T, dtype=np.int64)
    for t, k in enumerate(keep):
        nu = int(store.nreg[k])
        if store.proj[k, L.N_DATA, nu - 1] <= 2.0 * n_in:  # as predict: the newest only once trusted
            nu -= 1
        n_used[t] = nu
        residual = np.eye(n_in)  # x's residual after j projections, as a linear map of x
        for j in range(nu):
            maps[t, j] = store.pvec[k, L.U, j] @ residual
            residual = residual - np.outer(store.pvec[k, L.P, j], maps[t, j])
        ss2[t, :nu] = store.proj[k, L.SS2, :nu]
        gamma[t] = store.proj[k, L.SUM_ECV2, nu - 1] / (store.proj[k, L.SUM_W, nu - 1] - store.scal[k, L.SSP])
    return centre, metric, table, maps, ss2, gamma, n_used


@inline
def field_terms(n_in, x, t, centre, metric, table, q_cut, cutoff, kernel, Dx):
    """Field t at x: (w, dw/dq, d2w/dq2, y_t), with D (x - c) left in ``Dx``; w = 0 where it is not active.

    The distance, activation, cutoff and affine prediction of
    :mod:`._arithmetic`, as prediction computes them, so a derivative's
    y is predict's to the bit.
    """
    q = 0.0
    for i in range(n_in):
        row = arithmetic.metric_row(n_in, x, centre, t, metric, t, i)
        Dx[i] = row
        q += (x[i] - centre[t, i]) * row
    if q >= q_cut:  # beyond it no field passes the cutoff: the exp is skipped
        return 0.0, 0.0, 0.0, 0.0
    w, dwdq, ddw = arithmetic.activation(q, kernel)
    if not w > cutoff:
        return 0.0, 0.0, 0.0, 0.0
    return w, dwdq, ddw, arithmetic.affine_prediction(n_in, x, t, table)


@inline
def add_gradient(n_in, t, w, dwdq, yk, Dx, table, dW, dN):
    """Field t's terms of the gradients of W = sum w and N = sum w y_t: dw = 2 w'(q) D (x - c)."""
    for i in range(n_in):
        dW[i] += 2.0 * dwdq * Dx[i]
        dN[i] += yk * 2.0 * dwdq * Dx[i] + w * arithmetic.table_slope(table, t, i)


@jit
def derivative_rows(Xn, cutoff, kernel, centre, metric, table, maps, ss2, gamma, n_used,  # noqa: C901 - a compiled kernel
                    want_conf, want_hess, y, J, conf, Jconf, H):  # pragma: no cover - compiled
    """y, J (and conf, Jconf; H) of one output at every normalised row of ``Xn``, in normalised units."""
    n, n_in = Xn.shape
    T = centre.shape[0]
    q_cut = arithmetic.q_limit(cutoff, kernel)
    Dx = np.empty(n_in)
    dW = np.empty(n_in)
    dN = np.empty(n_in)
    dR = np.empty(n_in)
    s = np.empty(n_in)
    d2W = np.empty((n_in, n_in))
    d2N = np.empty((n_in, n_in))
    for r in range(n):
        x = Xn[r]
        W = 0.0
        Nsum = 0.0
        R = 0.0
        dW[:] = 0.0
        dN[:] = 0.0
        dR[:] = 0.0
        d2W[:, :] = 0.0
        d2N[:, :] = 0.0
        for t in range(T):
            w, dwdq, ddw, yk = field_terms(n_in, x, t, centre, metric, table, q_cut, cutoff, kernel, Dx)
            if w == 0.0:
                continue
            W += w
            Nsum += w * yk
            add_gradient(n_in, t, w, dwdq, yk, Dx, table, dW, dN)
            if want_conf:
                nu = n_used[t]
                s_s2 = 0.0
                for j in range(nu):
                    sj = 0.0
                    for i in range(n_in):
                        sj += maps[t, j, i] * (x[i] - arithmetic.table_mean(table, t, i))
                    s[j] = sj
                    s_s2 += sj * sj / ss2[t, j]
                sigma2 = gamma[t] * (1.0 + w * s_s2)
                R += w * (sigma2 + yk * yk)
                for i in range(n_in):
                    slope = arithmetic.table_slope(table, t, i)
                    acc = (sigma2 + yk * yk + w * gamma[t] * s_s2) * 2.0 * dwdq * Dx[i] + 2.0 * w * yk * slope
                    for j in range(nu):
                        acc += w * gamma[t] * w * 2.0 * s[j] / ss2[t, j] * maps[t, j, i]
                    dR[i] += acc
            if want_hess:
                for i in range(n_in):
                    for j in range(n_in):
                        d2w = 4.0 * ddw * Dx[i] * Dx[j] + 2.0 * dwdq * metric[t, i, j]
                        d2W[i, j] += d2w
                        d2N[i, j] += yk * d2w + 2.0 * dwdq * (arithmetic.table_slope(table, t, i) * Dx[j]
                                                              + Dx[i] * arithmetic.table_slope(table, t, j))
        if W > 0.0:
            yr = Nsum / W
            y[r] = yr
            for i in range(n_in):
                J[r, i] = (dN[i] - yr * dW[i]) / W
            if want_conf:
                R -= W * yr * yr
                root = np.sqrt(abs(R))
                conf[r] = root / W
                for i in range(n_in):
                    dRi = dR[i] - yr * yr * dW[i] - 2.0 * W * yr * J[r, i]
                    Jconf[r, i] = 0.5 / (W * root) * dRi - conf[r] / W * dW[i] if R > 0.0 else 0.0
            if want_hess:
                for i in range(n_in):
                    for j in range(n_in):
                        H[r, i, j] = ((d2N[i, j] - yr * d2W[i, j]) / W
                                      - (J[r, i] * dW[j] + dW[i] * J[r, j]) / W)
        else:
            y[r] = 0.0
            J[r, :] = 0.0
            if want_conf:
                conf[r] = 1e20
                Jconf[r, :] = 0.0
            if want_hess:
                H[r, :, :] = 0.0


@jit
def max_activation_rows(Xn, centre, metric, kernel, out):  # pragma: no cover - compiled
    """The largest activation of any field (trusted or not) at every normalised row of ``Xn``."""
    n, n_in = Xn.shape
    for r in range(n):
        best = 0.0
        for t in range(centre.shape[0]):
            w = arithmetic.activation(arithmetic.full_distance(n_in, Xn[r], centre, t, metric, t), kernel)[0]
            if w > best:
                best = w
        out[r] = best


def all_fields(store, n_in: int) -> tuple:
    """Every field's centre and full metric (trusted or not), for :func:`max_activation_rows`."""
    k = store.n_rfs
    centre = np.ascontiguousarray(store.vec[:k, L.C])
    if store.mat.shape[2] == 1:  # diagonal layout
        metric = np.zeros((k, n_in, n_in))
        idx = np.arange(n_in)
        metric[:, idx, idx] = store.mat[:k, L.D, 0]
    else:
        metric = np.ascontiguousarray(store.mat[:k, L.D])
    return centre, metric


@arithmetic.jit_no_refcount
def jacobian_row(X, cutoff, kernel, centre, metric, table, J, work):  # pragma: no cover - compiled
    """The prediction (returned) and its Jacobian (into ``J[0]``) at the one normalised row of ``X``.

    The one-row path of ``predict_jacobian`` (through :func:`jacobian_one`):
    :func:`derivative_rows`' sums without bounds or Hessian, from the same
    helpers, on the arrays ``predict`` already gathers.  ``work`` (zeros,
    ``3 n_in``) holds dW, dN and D (x - c).  Compiled without reference
    counting, so that the inlined helpers' array arguments cost nothing.
    """
    n_in = X.shape[1]
    q_cut = arithmetic.q_limit(cutoff, kernel)
    W = 0.0
    Nsum = 0.0
    dW, dN, Dx = work[:n_in], work[n_in:2 * n_in], work[2 * n_in:]
    x = X[0]
    for t in range(centre.shape[0]):
        w, dwdq, _, yk = field_terms(n_in, x, t, centre, metric, table, q_cut, cutoff, kernel, Dx)
        if w == 0.0:
            continue
        W += w
        Nsum += w * yk
        add_gradient(n_in, t, w, dwdq, yk, Dx, table, dW, dN)
    if W > 0.0:
        y = Nsum / W
        for i in range(n_in):
            J[0, i] = (dN[i] - y * dW[i]) / W
        return y
    for i in range(n_in):
        J[0, i] = 0.0
    return 0.0


@jit
def jacobian_one(X, cutoff, buf, J):  # pragma: no cover - compiled
    """:func:`jacobian_row` from the buffer of predict's one-row path (``pack_one_row``); NaN if X is not finite.

    Four arguments to unbox instead of seven, and the finiteness check here
    rather than in Python: a controller's call.
    """
    n_in = X.shape[1]
    for i in range(n_in):
        if not np.isfinite(X[0, i]):
            return np.nan
    par, centre, metric, _, _, table = prediction.unpack_one_row(buf, n_in)
    work = np.zeros(3 * n_in)  # one allocation, as the call is a controller's
    return jacobian_row(X, cutoff, int(par[L.KERNEL]), centre, metric, table, J, work)
