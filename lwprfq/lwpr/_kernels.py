"""Compiled per-sample kernels of LWPR (Vijayakumar, D'Souza & Schaal 2005).

Everything here works in the model's normalised coordinates (inputs divided
by ``norm_in``, outputs by ``norm_out``) on the packed arrays described in
:mod:`lwprfq.lwpr._layout`.  The functions mirror the steps of the algorithm:

* :func:`activation` -- eq. (8) of the paper, Gaussian or bisquare kernel;
* :func:`update_means` -- forgetting running means of x and y in a field;
* :func:`update_regression` -- one step of incremental weighted PLS;
* :func:`update_metric` -- one gradient step on the penalised leave-one-out
  cost (eq. 10) with respect to the Cholesky factor M of D, with IDBD meta
  learning of the learning rates;
* :func:`maybe_add_projection` -- grow PLS by one direction when it helps;
* :func:`init_rf`, :func:`prune` -- structure of the model;
* :func:`update_rows` -- the loop over samples that calls all of the above
  (the per-sample step of the reference library's ``update``);
* :func:`predict_rows` -- eq. (9), optionally with confidence bounds.

Run with ``NUMBA_DISABLE_JIT=1`` the same code executes as plain Python,
which the test-suite uses to check the compiled path.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._layout import (
    ADD_THRESHOLD,
    ALPHA,
    BETA,
    BETA0,
    BISQUARE,
    DIAG_ONLY,
    FINAL_LAMBDA,
    INIT_ALPHA,
    INIT_D,
    INIT_LAMBDA,
    INIT_M,
    INIT_S2,
    KERNEL,
    LAM,
    LOG_ALPHA,
    MEAN_X,
    META,
    META_H,
    META_RATE,
    N_DATA,
    N_MAT,
    N_PROJ,
    N_PRUNED,
    N_PVEC,
    N_RFS,
    N_SCAL,
    N_VEC,
    PENALTY,
    RR,
    SS2,
    SSP,
    SSY,
    SUM_E2,
    SUM_ECV2,
    SUM_W,
    SXX,
    SXY,
    TAU_LAMBDA,
    TRUST,
    UPDATE_D,
    VAR_X,
    W_GEN,
    W_PRUNE,
    C,
    D,
    H,
    M,
    P,
    S,
    U,
    W,
)

# Activation below which a receptive field is not updated by a sample.
W_UPDATE = 0.001

jit = njit(cache=True, nogil=True)
# The update loops run without numba's reference counting (``_nrt=False``):
# numba otherwise wraps every inlined helper call that takes arrays in atomic
# increments and decrements, which measured at two thirds of the update time
# (237k vs 780k updates/s on cross2d).  Such kernels cannot allocate: their
# scratch arrays come from the caller (:func:`new_scratch`).
jit_no_refcount = njit(cache=True, nogil=True, _nrt=False)
# Helpers are inlined into the loops that call them.  They index the packed
# arrays with the field number rather than taking per-field views.
inline = njit(cache=True, nogil=True, inline="always")


def dims(n_in: int) -> tuple:
    """The input dimension as a type: a tuple of ``n_in`` zeros.

    Every kernel that loops over the inputs takes this as its first argument
    and reads ``n_in = len(dims)``.  Numba types a tuple with its length, so
    it compiles (and caches) one specialisation per input dimension in which
    every loop over the inputs has a constant trip count, and the helpers,
    inlined and handed that ``n_in``, have too.  LLVM then unrolls those
    loops and keeps the small per-field vectors in registers: 1.6x on the
    constant-D replay of Table II's 6-D problem.  The floating-point
    operations and their order are unchanged (no fast-math), so the results
    are identical bit for bit.
    """
    return (0,) * int(n_in)


@inline
def diag_row(mat, i):
    """The row of the metric arrays that holds entry (i, i): 0 in the diagonal layout (see ``_layout``)."""
    return i if mat.shape[2] > 1 else 0


@inline
def mahalanobis(n, k, x, mat, vec, diag_only, dx):
    """Q = (x - c)^T D (x - c) of field k; leaves x - c in ``dx``."""
    for i in range(n):
        dx[i] = x[i] - vec[k, C, i]
    q = 0.0
    if diag_only:
        for i in range(n):
            q += mat[k, D, 0, i] * dx[i] * dx[i]
    else:
        for i in range(n):
            row = 0.0
            for j in range(n):
                row += mat[k, D, i, j] * dx[j]
            q += dx[i] * row
    return q


@inline
def q_limit(w_min, kernel):
    """The squared distance beyond which the activation is below ``w_min``.

    Lets the scans skip the exponential for the many far-away fields; the
    activation of every field within the limit is still computed exactly.
    """
    if w_min <= 0.0:
        return np.inf
    if kernel == BISQUARE:
        return 4.0 * (1.0 - math.sqrt(w_min)) * (1.0 + 1e-12) + 1e-12
    return -2.0 * math.log(w_min) * (1.0 + 1e-12) + 1e-12


@inline
def top_two(k, q, i_max, q_max, i_sec, q_sec):
    """Keep the two nearest fields (smallest q: w decreases with q)."""
    if q < q_sec:
        if q < q_max:
            return k, q, i_max, q_max
        return i_max, q_max, k, q
    return i_max, q_max, i_sec, q_sec


@inline
def activation(q, kernel):
    """Return w, dw/dq and d2w/dq2 for the squared distance q (eq. 8)."""
    if kernel == BISQUARE:
        t = 1.0 - 0.25 * q
        if t < 0.0:
            return 0.0, 0.0, 0.0
        return t * t, -0.5 * t, 0.125
    w = math.exp(-0.5 * q)
    return w, -0.5 * w, 0.25 * w


@inline
def update_means(n, k, x, y, w, vec, proj, scal, xmz):
    """Forgetting weighted means of x and y; returns y minus its mean.

    The means forget with the first projection's factor, as in the original.
    """
    swl = proj[k, SUM_W, 0] * proj[k, LAM, 0]
    inv = 1.0 / (swl + w)
    for i in range(n):
        mean = (swl * vec[k, MEAN_X, i] + w * x[i]) * inv
        vec[k, MEAN_X, i] = mean
        xmz[i] = x[i] - mean
        vec[k, VAR_X, i] = (swl * vec[k, VAR_X, i] + w * xmz[i] * xmz[i]) * inv
    scal[k, BETA0] = (swl * scal[k, BETA0] + w * y) * inv
    return y - scal[k, BETA0]


@inline
def project(n, k, x, pvec, nr, s, xu):
    """PLS projections s of x on the first ``nr`` directions of field k."""
    for i in range(n):
        xu[i] = x[i]
    for j in range(nr):
        sj = 0.0
        for i in range(n):
            sj += pvec[k, U, j, i] * xu[i]
        s[j] = sj
        for i in range(n):
            xu[i] -= pvec[k, P, j, i] * sj


@inline
def n_used(k, nreg, proj, n_in):
    """Projections used for prediction: the newest only once it is trusted."""
    nr = nreg[k]
    if proj[k, N_DATA, nr - 1] <= 2.0 * n_in:
        nr -= 1
    return nr


@inline
def update_regression(n, k, xmz, ymz, w, pvec, proj, scal, nreg, xres, e_cv, s, xu):
    """One step of incremental weighted PLS in receptive field k.

    Returns the field's prediction after the update, the cross-validation
    residual of the projections in use, and the residual after the update.
    ``e_cv[j]`` is left holding the residual after projection j computed
    before the update (the leave-one-out estimate).
    """
    nr = nreg[k]
    # residual inputs of every projection, and the projections before the update
    for i in range(n):
        xres[0, i] = xmz[i]
    for j in range(nr):
        sj = 0.0
        for i in range(n):
            sj += pvec[k, U, j, i] * xres[j, i]
        proj[k, S, j] = sj
        if j + 1 < nr:
            for i in range(n):
                xres[j + 1, i] = xres[j, i] - pvec[k, P, j, i] * sj
    yres = 0.0
    for j in range(nr):
        yres += proj[k, BETA, j] * proj[k, S, j]
        e_cv[j] = ymz - yres
        proj[k, SUM_W, j] = proj[k, SUM_W, j] * proj[k, LAM, j] + w
    ws2_ss2 = 0.0
    for j in range(nr):
        lam = proj[k, LAM, j]
        target = ymz if j == 0 else e_cv[j - 1]
        # the projection direction forgets more slowly than the statistics
        lam_slow = 0.9 + 0.1 * lam
        norm2 = 0.0
        for i in range(n):
            sxy = pvec[k, SXY, j, i] * lam_slow + w * target * xres[j, i]
            pvec[k, SXY, j, i] = sxy
            norm2 += sxy * sxy
        if norm2 > 1e-24:
            inv_norm = 1.0 / math.sqrt(norm2)
            for i in range(n):
                pvec[k, U, j, i] = pvec[k, SXY, j, i] * inv_norm
        sj = proj[k, S, j]
        wsj = w * sj
        proj[k, SS2, j] = lam * proj[k, SS2, j] + sj * wsj
        proj[k, SSY, j] = lam * proj[k, SSY, j] + target * wsj
        inv_ss2 = 1.0 / proj[k, SS2, j]
        proj[k, BETA, j] = proj[k, SSY, j] * inv_ss2
        for i in range(n):
            sxx = lam * pvec[k, SXX, j, i] + wsj * xres[j, i]
            pvec[k, SXX, j, i] = sxx
            pvec[k, P, j, i] = sxx * inv_ss2
        ws2_ss2 += wsj * wsj * inv_ss2
    scal[k, SSP] = proj[k, LAM, nr - 1] * scal[k, SSP] + ws2_ss2
    # projections of the sample on the updated directions
    project(n, k, xmz, pvec, nr, s, xu)
    for j in range(nr):
        proj[k, S, j] = s[j]
    nu = n_used(k, nreg, proj, n)
    ypred = 0.0
    for j in range(nu):
        ypred += proj[k, BETA, j] * s[j]
    e_cv_used = e_cv[nu - 1] if nu > 0 else ymz
    e = ymz - ypred
    if proj[k, N_DATA, 0] * (1.0 - proj[k, LAM, 0]) > 0.1:
        scal[k, SUM_E2] = scal[k, SUM_E2] * proj[k, LAM, nr - 1] + w * e * e
        for j in range(nr):
            proj[k, SUM_ECV2, j] = proj[k, SUM_ECV2, j] * proj[k, LAM, j] + w * e_cv[j] * e_cv[j]
    if proj[k, N_DATA, 0] > 2.0 * n:
        scal[k, TRUST] = 1.0
    return ypred + scal[k, BETA0], e_cv_used, e


@inline
def metric_derivatives(n_in, k, mat, dx, w_dq, w_dqdq, penalty, diag_only, meta, dwdM, dJ2dM, ddwdMdM, ddJ2dMdM):
    """Derivatives of w and of the penalty with respect to the entries of M.

    q = |M dx|^2, so dq/dM_rm = 2 (M dx)_r dx_m; the penalty is
    penalty * sum_ij D_ij^2 with D = M^T M.
    """
    two_pen = 2.0 * penalty
    if diag_only:
        for i in range(n_in):
            aux = 2.0 * mat[k, M, 0, i]
            dq = dx[i] * dx[i] * aux
            dwdM[i, i] = dq * w_dq
            dJ2dM[i, i] = two_pen * mat[k, D, 0, i] * aux
            if meta:
                ddwdMdM[i, i] = w_dqdq * dq * dq + 2.0 * w_dq * dx[i] * dx[i]
                ddJ2dMdM[i, i] = two_pen * (2.0 * mat[k, D, 0, i] + aux * aux)
        return
    for r in range(n_in):
        for m in range(r, n_in):
            mdx = 0.0
            dm = 0.0
            curv = 0.0
            for i in range(r, n_in):
                mri = mat[k, M, r, i]
                mdx += dx[i] * mri
                dm += mat[k, D, i, m] * mri
                curv += (2.0 if i == m else 1.0) * mri * mri
            dq = 2.0 * dx[m] * mdx
            dwdM[r, m] = dq * w_dq
            dJ2dM[r, m] = 2.0 * two_pen * dm
            if meta:
                ddwdMdM[r, m] = w_dqdq * dq * dq + 2.0 * w_dq * dx[m] * dx[m]
                ddJ2dMdM[r, m] = 2.0 * two_pen * (mat[k, D, m, m] + curv)


@inline
def metric_step(k, rr, r, m, mat, meta, rate, trans, wW, dJ1dw, ddJ1dwdw, max_m, dwdM, dJdM, ddwdMdM, ddJ2dMdM):
    """The gradient step on entry (r, m) of M, held in row ``rr`` of the metric arrays (see ``update_metric``)."""
    g = wW * dJdM[r, m] + dwdM[r, m] * dJ1dw
    if meta:
        curv = wW * ddJ2dMdM[r, m] + ddwdMdM[r, m] * dJ1dw + dwdM[r, m] ** 2 * ddJ1dwdw
        step_b = min(max(rate * trans * g * mat[k, META_H, rr, m], -0.1), 0.1)
        log_alpha = min(max(mat[k, LOG_ALPHA, rr, m] - step_b, -10.0), 10.0)
        alpha = math.exp(log_alpha)
        mat[k, LOG_ALPHA, rr, m] = log_alpha
        mat[k, ALPHA, rr, m] = alpha
        decay = max(1.0 - alpha * curv * trans, 0.0)
        mat[k, META_H, rr, m] = mat[k, META_H, rr, m] * decay - alpha * trans * g
    delta = mat[k, ALPHA, rr, m] * trans * g
    if delta > 0.1 * max_m:
        mat[k, ALPHA, rr, m] *= 0.5
    else:
        mat[k, M, rr, m] -= delta


@inline
def update_metric(n_in, k, x, w, w_dq, w_dqdq, e_cv, e, mat, vec, proj, scal, nreg, par, dwdM, dJdM, ddwdMdM, ddJ2dMdM,
                  ps, pse, dx):
    """Gradient step on the penalised leave-one-out cost (eq. 10) w.r.t. M.

    Follows Vijayakumar et al. (2005), section 3.2, with the safety measures
    of the reference library: no step before about ``0.1 / (1 - lambda)``
    (a hundred) local updates; the step scaled by ``transMul``, the fourth
    power of the ratio of the field's error to its expected cross-validated
    error, capped at one; an entry whose step would shrink it by more than a
    tenth of the largest entry of M is left alone and its learning rate
    halved.  With ``meta`` the per-entry learning rates follow IDBD
    (Sutton 1992), in log space and clipped to [-10, 10].
    Returns the ``transMul`` used (0 when no step was taken).
    """
    nr = nreg[k]
    lam0 = proj[k, LAM, 0]
    if proj[k, N_DATA, 0] * (1.0 - lam0) <= 0.1:
        return 0.0
    diag_only = par[DIAG_ONLY] != 0.0
    meta = par[META] != 0.0
    penalty = par[PENALTY] / n_in
    h = 0.0
    for j in range(nr):
        # a projection's derivative is only used once it has enough data
        if proj[k, N_DATA, j] * (1.0 - lam0) > 0.1:
            ps[j] = proj[k, S, j] / proj[k, SS2, j]
            h += proj[k, S, j] * ps[j]
        else:
            ps[j] = 0.0
        pse[j] = e * ps[j]
    h *= w
    W_ = proj[k, SUM_W, 0]
    if nr == 1:
        E = proj[k, SUM_ECV2, 0]
    elif proj[k, N_DATA, nr - 1] > 2.0 * n_in:
        E = proj[k, SUM_ECV2, nr - 1]
    else:
        E = proj[k, SUM_ECV2, nr - 2]
    trans = scal[k, SUM_E2] / (E + 1e-10)
    trans = trans * trans
    trans = min(trans * trans, 1.0)
    e_cv2 = e_cv * e_cv
    dJ1dw = -E / W_ + e_cv2
    for j in range(nr):
        dJ1dw -= 2.0 * pse[j] * proj[k, H, j] + 2.0 * ps[j] * ps[j] * proj[k, RR, j]
    dJ1dw /= W_
    wW = w / W_
    for i in range(n_in):
        dx[i] = x[i] - vec[k, C, i]
    metric_derivatives(n_in, k, mat, dx, w_dq, w_dqdq, penalty, diag_only, meta, dwdM, dJdM, ddwdMdM, ddJ2dMdM)
    # the entries of M in use: the diagonal (row 0 of its layout), or the upper
    # triangle; separate loops keep the trip counts constant for the compiler
    max_m = 0.0
    if diag_only:
        for m in range(n_in):
            if abs(mat[k, M, 0, m]) > max_m:
                max_m = abs(mat[k, M, 0, m])
    else:
        for r in range(n_in):
            for m in range(r, n_in):
                if abs(mat[k, M, r, m]) > max_m:
                    max_m = abs(mat[k, M, r, m])
    ddJ1dwdw = 0.0
    if meta:
        spse = 0.0
        for j in range(nr):
            spse += proj[k, S, j] * pse[j]
        ddJ1dwdw = 2.0 * (e * e * h / w - e_cv2 / W_) + E / (W_ * W_)
        for j in range(nr):
            ddJ1dwdw += 4.0 * (pse[j] / W_ + ps[j] * spse) * proj[k, H, j]
        ddJ1dwdw /= W_
    rate = par[META_RATE]
    if diag_only:
        for m in range(n_in):
            metric_step(k, 0, m, m, mat, meta, rate, trans, wW, dJ1dw, ddJ1dwdw, max_m, dwdM, dJdM, ddwdMdM, ddJ2dMdM)
    else:
        for r in range(n_in):
            for m in range(r, n_in):
                metric_step(k, r, r, m, mat, meta, rate, trans, wW, dJ1dw, ddJ1dwdw, max_m, dwdM, dJdM, ddwdMdM,
                            ddJ2dMdM)
    # D = M^T M
    if diag_only:
        for i in range(n_in):
            mat[k, D, 0, i] = mat[k, M, 0, i] * mat[k, M, 0, i]
    else:
        for i in range(n_in):
            for j in range(i, n_in):
                acc = 0.0
                for t in range(i + 1):
                    acc += mat[k, M, t, i] * mat[k, M, t, j]
                mat[k, D, i, j] = acc
                mat[k, D, j, i] = acc
    # running sums that make the gradient of the leave-one-out cost incremental
    for j in range(nr):
        if proj[k, N_DATA, j] * (1.0 - lam0) > 0.1:
            sj = proj[k, S, j]
            lam = proj[k, LAM, j]
            proj[k, H, j] = lam * proj[k, H, j] + (w / (1.0 - h)) * sj * e_cv * trans
            proj[k, RR, j] = lam * proj[k, RR, j] + (w * w * e_cv2 / (1.0 - h)) * sj * sj * trans
    return trans


@inline
def maybe_add_projection(k, pvec, proj, scal, nreg, par, n_in):
    """Add a PLS direction when the last one cut the CV error enough."""
    nr = nreg[k]
    if nr >= n_in:
        return False
    mse_last = proj[k, SUM_ECV2, nr - 1] / proj[k, SUM_W, nr - 1] + 1e-10
    mse_prev = proj[k, SUM_ECV2, nr - 2] / proj[k, SUM_W, nr - 2] + 1e-10
    if (
        mse_last < par[ADD_THRESHOLD] * mse_prev
        and proj[k, N_DATA, nr - 1] > 0.99 * proj[k, N_DATA, 0]
        and proj[k, N_DATA, nr - 1] * (1.0 - proj[k, LAM, nr - 1]) > 0.5
    ):
        for f in range(N_PROJ):
            proj[k, f, nr] = 0.0
        for f in range(N_PVEC):
            for i in range(n_in):
                pvec[k, f, nr, i] = 0.0
        proj[k, SS2, nr] = par[INIT_S2]
        pvec[k, U, nr, nr] = 1.0
        pvec[k, P, nr, nr] = 1.0
        proj[k, SUM_W, nr] = 1e-10
        proj[k, LAM, nr] = par[INIT_LAMBDA]
        nreg[k] = nr + 1
        scal[k, SSP] = 0.0
        return True
    return False


@inline
def clear_rf(n_in, k, mat, pvec, proj, vec, scal):
    """Zero every statistic of field k (element-wise: no temporaries)."""
    for f in range(N_MAT):
        for i in range(mat.shape[2]):
            for j in range(n_in):
                mat[k, f, i, j] = 0.0
    for f in range(N_PVEC):
        for i in range(n_in):
            for j in range(n_in):
                pvec[k, f, i, j] = 0.0
    for f in range(N_PROJ):
        for j in range(n_in):
            proj[k, f, j] = 0.0
    for f in range(N_VEC):
        for j in range(n_in):
            vec[k, f, j] = 0.0
    for f in range(N_SCAL):
        scal[k, f] = 0.0


@inline
def copy_rf(n_in, src, dst, mat, pvec, proj, vec, scal):
    """Copy every statistic of field src over field dst."""
    for f in range(N_MAT):
        for i in range(mat.shape[2]):
            for j in range(n_in):
                mat[dst, f, i, j] = mat[src, f, i, j]
    for f in range(N_PVEC):
        for i in range(n_in):
            for j in range(n_in):
                pvec[dst, f, i, j] = pvec[src, f, i, j]
    for f in range(N_PROJ):
        for j in range(n_in):
            proj[dst, f, j] = proj[src, f, j]
    for f in range(N_VEC):
        for j in range(n_in):
            vec[dst, f, j] = vec[src, f, j]
    for f in range(N_SCAL):
        scal[dst, f] = scal[src, f]


@inline
def init_rf(n_in, k, x, y, template, init, mat, pvec, proj, vec, scal, nreg, par, row_D, row):
    """Create receptive field k centred at x.

    Its metric comes from ``init`` or, when ``template >= 0``, is copied
    (with the number of projections, learning rates and offset) from the
    receptive field ``template``.  When per-sample metrics are given
    (``row_D`` has rows), the diagonal metric ``row_D[row]`` replaces the
    initial or copied one; the rest is as above.
    """
    clear_rf(n_in, k, mat, pvec, proj, vec, scal)
    if template < 0:
        nr = 2 if n_in > 1 else 1
        scal[k, BETA0] = y
        for i in range(mat.shape[2]):
            for j in range(n_in):
                r = i if mat.shape[2] > 1 else j  # init is full: the diagonal layout takes (j, j)
                mat[k, D, i, j] = init[INIT_D, r, j]
                mat[k, M, i, j] = init[INIT_M, r, j]
                mat[k, ALPHA, i, j] = init[INIT_ALPHA, r, j]
    else:
        nr = nreg[template]
        scal[k, BETA0] = scal[template, BETA0]
        for i in range(mat.shape[2]):
            for j in range(n_in):
                mat[k, D, i, j] = mat[template, D, i, j]
                mat[k, M, i, j] = mat[template, M, i, j]
                mat[k, ALPHA, i, j] = mat[template, ALPHA, i, j]
    if row_D.shape[0] > 0:
        for i in range(mat.shape[2]):
            for j in range(n_in):
                mat[k, D, i, j] = 0.0
                mat[k, M, i, j] = 0.0
        for i in range(n_in):
            mat[k, D, diag_row(mat, i), i] = row_D[row, i]
            mat[k, M, diag_row(mat, i), i] = math.sqrt(row_D[row, i])
    for r in range(mat.shape[2]):
        for m in range(r if mat.shape[2] > 1 else 0, n_in):
            mat[k, LOG_ALPHA, r, m] = math.log(mat[k, ALPHA, r, m] + 1e-10)
    for i in range(n_in):
        vec[k, C, i] = x[i]
    nreg[k] = nr
    for j in range(nr):
        proj[k, SS2, j] = par[INIT_S2]
        pvec[k, U, j, j] = 1.0
        pvec[k, P, j, j] = 1.0
        proj[k, SUM_W, j] = 1e-10
        proj[k, N_DATA, j] = 1e-10
        proj[k, LAM, j] = par[INIT_LAMBDA]


@inline
def remove_rf(n_in, k, mat, pvec, proj, vec, scal, nreg, count):
    """Delete receptive field k, moving the last one into its place."""
    last = count[N_RFS] - 1
    if k != last:
        copy_rf(n_in, last, k, mat, pvec, proj, vec, scal)
        nreg[k] = nreg[last]
    count[N_RFS] = last
    count[N_PRUNED] += 1


@inline
def prune(n_in, i_max, i_sec, mat, pvec, proj, vec, scal, nreg, count):
    """Of two fields both activated above w_prune, delete one.

    As in the reference library (Klanke & Vijayakumar), the one whose D has
    the smaller trace, i.e. the wider one, goes.
    """
    tr_max = 0.0
    tr_sec = 0.0
    for i in range(n_in):
        tr_max += mat[i_max, D, diag_row(mat, i), i]
        tr_sec += mat[i_sec, D, diag_row(mat, i), i]
    victim = i_max if tr_max < tr_sec else i_sec
    remove_rf(n_in, victim, mat, pvec, proj, vec, scal, nreg, count)


def new_scratch(n_in: int) -> tuple:
    """Work arrays for the update kernels (which cannot allocate)."""
    return np.zeros((4, n_in, n_in)), np.zeros((8, n_in)), np.zeros((n_in, n_in))


@inline
def scratch_views(mats, vecs, xres):
    """The named work arrays of :func:`update_rows`, as views made once per call."""
    return (mats[0], mats[1], mats[2], mats[3], vecs[0], vecs[1], vecs[2], vecs[3], vecs[4], vecs[5], vecs[6], xres)


@jit_no_refcount
def update_rows(dims, X, y, start, mat, pvec, proj, vec, scal, nreg, count, par, init, yp_out, mats, vecs, xres, row_D):
    """Feed rows ``start, start+1, ...`` of normalised X, y in order.

    Each row is one sample of the reference library's ``update``, for one
    output.  Every field activated above ``W_UPDATE`` updates its means, its
    PLS regression, its metric (``update_D``) and maybe its number of
    projections, and its forgetting factors anneal.  Then a new field is
    made when none is activated above ``w_gen``, or one of the two most
    active is pruned when both exceed ``w_prune``.  A new field takes the
    metric ``row_D[row]`` when ``row_D`` has rows (else it is empty).

    ``yp_out[row]`` receives the weighted prediction of the trusted fields
    made while updating.  Stops early when the store is full (a row may add
    one field) and returns the index of the first row not processed.

    The per-sample step is written out in the loop rather than inlined from
    a function of its own: numba inlines by copying a function's IR, at a
    cost that grows with the square of its size, and the step holds every
    per-field helper.  Written out, this compiles in 8.5 s for 2 inputs
    and 14 s for 6, against 15-16 s and 16-21 s (cold cache).  A step
    compiled apart and called per sample compiled as fast but ran 5 %
    slower.
    """
    n_in = len(dims)
    n = X.shape[0]
    capacity = nreg.shape[0]
    dwdM, dJdM, ddwdMdM, ddJ2dMdM, e_cv, ps, pse, dx, xmz, s, xu, xres = scratch_views(mats, vecs, xres)
    diag_only = par[DIAG_ONLY] != 0.0
    kernel = int(par[KERNEL])
    tau = par[TAU_LAMBDA]
    lam_inf = par[FINAL_LAMBDA] * (1.0 - tau)
    q_upd = q_limit(W_UPDATE, kernel)
    for row in range(start, n):
        if count[N_RFS] >= capacity:
            return row
        x = X[row]
        yr = y[row]
        # the two most active fields, tracked by distance (w decreases with q)
        q_max = np.inf
        q_sec = np.inf
        i_max = -1
        i_sec = -1
        yp = 0.0
        sum_w = 0.0
        for k in range(count[N_RFS]):
            # the distance is computed here rather than by mahalanobis(): numba
            # adds reference counting around each inlined call taking arrays,
            # which doubled the cost of this scan over all fields
            q = 0.0
            if diag_only:
                for i in range(n_in):
                    d = x[i] - vec[k, C, i]
                    q += mat[k, D, 0, i] * d * d
            else:
                for i in range(n_in):
                    acc = 0.0
                    for j in range(n_in):
                        acc += mat[k, D, i, j] * (x[j] - vec[k, C, j])
                    q += (x[i] - vec[k, C, i]) * acc
            i_max, q_max, i_sec, q_sec = top_two(k, q, i_max, q_max, i_sec, q_sec)
            if q >= q_upd:
                scal[k, W] = 0.0
                continue
            w, w_dq, w_dqdq = activation(q, kernel)
            if w <= W_UPDATE:
                scal[k, W] = 0.0
                continue
            scal[k, W] = w
            ymz = update_means(n_in, k, x, yr, w, vec, proj, scal, xmz)
            yk, e_cv_k, e_k = update_regression(n_in, k, xmz, ymz, w, pvec, proj, scal, nreg, xres, e_cv, s, xu)
            if scal[k, TRUST] != 0.0:
                yp += w * yk
                sum_w += w
            if par[UPDATE_D] != 0.0:
                update_metric(n_in, k, x, w, w_dq, w_dqdq, e_cv_k, e_k, mat, vec, proj, scal, nreg, par,
                              dwdM, dJdM, ddwdMdM, ddJ2dMdM, ps, pse, dx)
            maybe_add_projection(k, pvec, proj, scal, nreg, par, n_in)
            for j in range(nreg[k]):
                proj[k, N_DATA, j] = proj[k, N_DATA, j] * proj[k, LAM, j] + 1.0
                proj[k, LAM, j] = tau * proj[k, LAM, j] + lam_inf
        w_max = activation(q_max, kernel)[0] if i_max >= 0 else 0.0
        w_sec = activation(q_sec, kernel)[0] if i_sec >= 0 else 0.0
        if w_max <= par[W_GEN]:
            template = i_max if (w_max > 0.1 * par[W_GEN] and scal[i_max, TRUST] != 0.0) else -1
            k_new = count[N_RFS]
            init_rf(n_in, k_new, x, yr, template, init, mat, pvec, proj, vec, scal, nreg, par, row_D, row)
            count[N_RFS] = k_new + 1
        elif w_sec > par[W_PRUNE]:
            prune(n_in, i_max, i_sec, mat, pvec, proj, vec, scal, nreg, count)
        yp_out[row] = yp / sum_w if sum_w > 0.0 else 0.0
    return n


@jit_no_refcount
def update_single(dims, x, y, norm_in, norm_out, mat, pvec, proj, vec, scal, nreg, count, par, init, work):
    """One raw sample for one output: the fast path of ``LWPR.update``.

    Checks before touching anything; returns (status, prediction) with
    status 0 on success, 1 for a non-finite input, 2 when the store is full.
    The normalised sample goes through :func:`update_rows` as a one-row
    batch, so that the per-sample step is compiled once per dimension, not
    once per caller.  Its work arrays are views into ``work`` (from
    :func:`new_single_work`): numba's dispatcher types and unboxes every
    array argument on each call from Python, and the seven arrays this
    replaces measured at about 0.2 us of a 3.5 us call (2 inputs).
    """
    n_in = len(dims)
    if not math.isfinite(y):
        return 1, 0.0
    for i in range(n_in):
        if not math.isfinite(x[i]):
            return 1, 0.0
    if count[N_RFS] >= nreg.shape[0]:
        return 2, 0.0
    mats, vecs, xres, x_row, y_row, yp_row, no_rows = _single_views(work, n_in)
    for i in range(n_in):
        x_row[0, i] = x[i] / norm_in[i]
    y_row[0] = y / norm_out
    update_rows(dims, x_row, y_row, np.int64(0), mat, pvec, proj, vec, scal, nreg, count, par, init, yp_row,
                mats, vecs, xres, no_rows)
    return 0, yp_row[0] * norm_out


def new_row(n_in: int) -> tuple:
    """A one-row batch for :func:`update_rows`: inputs, target, prediction."""
    return np.zeros((1, n_in)), np.zeros(1), np.zeros(1)


def new_single_work(n_in: int) -> np.ndarray:
    """The buffer of :func:`update_single`: :func:`new_scratch`'s arrays and a one-row batch."""
    return np.zeros(5 * n_in * n_in + 9 * n_in + 2)


@inline
def _single_views(work, n):
    """Views into ``work`` shaped as :func:`new_scratch`'s arrays, the row, its target and prediction."""
    a = 4 * n * n
    b = a + 8 * n
    c = b + n * n
    d = c + n
    return (work[:a].reshape((4, n, n)), work[a:b].reshape((8, n)), work[b:c].reshape((n, n)),
            work[c:d].reshape((1, n)), work[d:d + 1], work[d + 1:d + 2], work[:0].reshape((0, n)))


@jit
def local_slopes(pvec, proj, nreg, count, n_in):
    """Linear map of each field: yk = beta0 + slope . (x - mean_x).

    PLS predicts sum_j beta_j s_j with s_j linear in x, so each field's
    prediction is an affine function; computing the slope once per predict
    call makes every further query O(n_in) per field.
    """
    K = count[N_RFS]
    slopes = np.zeros((K, n_in))
    basis = np.empty(n_in)
    s = np.empty(n_in)
    xu = np.empty(n_in)
    for k in range(K):
        nu = n_used(k, nreg, proj, n_in)
        for i in range(n_in):
            basis[:] = 0.0
            basis[i] = 1.0
            project(n_in, k, basis, pvec, nu, s, xu)
            acc = 0.0
            for j in range(nu):
                acc += proj[k, BETA, j] * s[j]
            slopes[k, i] = acc
    return slopes


@jit
def gather_trusted(mat, pvec, proj, vec, scal, nreg, count):
    """The trusted fields' centres, metrics and affine maps in small arrays.

    Prediction scans every trusted field for every query; gathering what it
    reads into contiguous arrays (field-contiguous ones for the diagonal
    distances, one row per field for the sums: the field table, below) once per
    model state makes that scan fast.
    """
    n_in = vec.shape[2]
    K_all = count[N_RFS]
    slopes_all = local_slopes(pvec, proj, nreg, count, n_in)
    n_keep = 0
    for k in range(K_all):
        if scal[k, TRUST] != 0.0:
            n_keep += 1
    keep = np.empty(n_keep, dtype=np.int64)
    t = 0
    for k in range(K_all):
        if scal[k, TRUST] != 0.0:
            keep[t] = k
            t += 1
    centre = np.empty((n_keep, n_in))
    metric = np.empty((n_keep, n_in, n_in))
    centre_t = np.empty((n_in, n_keep))
    diag_t = np.empty((n_in, n_keep))
    table = np.empty((n_keep, 4 * n_in + 1))  # the field table (see below)
    for t in range(n_keep):
        k = keep[t]
        table[t, 0] = scal[k, BETA0]
        for i in range(n_in):
            centre[t, i] = vec[k, C, i]
            centre_t[i, t] = vec[k, C, i]
            diag_t[i, t] = mat[k, D, diag_row(mat, i), i]
            table[t, 1 + 2 * i] = slopes_all[k, i]
            table[t, 2 + 2 * i] = vec[k, MEAN_X, i]
            table[t, 1 + 2 * n_in + 2 * i] = centre_t[i, t]
            table[t, 2 + 2 * n_in + 2 * i] = diag_t[i, t]
            for j in range(n_in):
                if mat.shape[2] > 1:
                    metric[t, i, j] = mat[k, D, i, j]
                else:
                    metric[t, i, j] = mat[k, D, 0, i] if i == j else 0.0
    centre_t32, diag_t32, screen = screen_arrays(centre_t, diag_t)
    return keep, centre, metric, centre_t, diag_t, centre_t32, diag_t32, screen, table


# The field table of gather_trusted holds each trusted field's numbers in one
# row, in the order a prediction reads them.  Columns: the offset beta0, the
# pairs (slope_i, mean_i) of the affine map yk = beta0 + slope . (x - mean)
# (read by affine_prediction, mean_i by table_mean), then the pairs (c_i, D_ii)
# of the diagonal distance (read by table_distance).  The scans read a field's
# numbers only when it may be active, which on the screen's models is a few
# per cent of the fields in no order: from one row they take two to five cache
# lines, from the five arrays they once came from (the centres and metrics
# field-contiguous, one line per input) up to 2 n_in + 5.  A policy's rollouts
# on Table II's 4-noise models ran 1.2x faster so.


@inline
def affine_prediction(n_in, x, t, table):
    """Field t's affine prediction at x, from its row of the field table (see :func:`local_slopes`)."""
    yk = table[t, 0]
    for i in range(n_in):
        yk += table[t, 1 + 2 * i] * (x[i] - table_mean(table, t, i))
    return yk


@inline
def table_mean(table, t, i):
    """Input i of field t's mean, from the field table."""
    return table[t, 2 + 2 * i]


@inline
def table_distance(n_in, x, t, table):
    """Field t's diagonal distance from its row of the field table (the arithmetic of :func:`diagonal_distance`)."""
    q = 0.0
    for i in range(n_in):
        d = x[i] - table[t, 1 + 2 * n_in + 2 * i]
        q += table[t, 2 + 2 * n_in + 2 * i] * d * d
    return q


@inline
def add_field(n_in, x, t, q, q_cut, cutoff, kernel, table, sum_w, sum_wy):
    """Eq. (9)'s sums with field t added when its activation exceeds ``cutoff``; (sum_w, sum_wy, 1 if added else 0).

    The test is :func:`admit`'s and the sums are :func:`weighted_sums`', in
    the same order, so a scan that adds the fields as it finds them gives the
    bits of one that lists them first.
    """
    if q >= q_cut:
        return sum_w, sum_wy, 0
    w = activation(q, kernel)[0]
    if w <= cutoff:
        return sum_w, sum_wy, 0
    return sum_w + w, sum_wy + w * affine_prediction(n_in, x, t, table), 1


# Unit roundoff of float32, and the range in which the float32 screen's
# error bound holds (no subnormal metric, no overflow of a near distance).
U32 = 2.0 ** -24
SCREEN_MAX = 1e15
SCREEN_MIN_D = 1e-30


@inline
def screen_arrays(centre_t, diag_t):
    """Float32 copies of the fields' centres and diagonal metrics, and the screen's constants.

    ``screen[i]`` is the square root of the largest D_ii, ``screen[n_in]``
    the sum over i of that times the largest |c_i|, ``screen[n_in + 1]``
    the largest D_ii of all, and ``screen[n_in + 2]`` is 1 when the values
    lie where the error bound of :func:`screen_margin` holds, else 0.
    """
    n_in, n_keep = centre_t.shape
    centre_t32 = centre_t.astype(np.float32)
    diag_t32 = diag_t.astype(np.float32)
    screen = np.zeros(n_in + 3)
    ok = n_keep > 0
    d_all = 0.0
    for i in range(n_in):
        c_max = 0.0
        d_max = 0.0
        for t in range(n_keep):
            c_max = max(c_max, abs(centre_t[i, t]))
            d_max = max(d_max, diag_t[i, t])
            ok = ok and diag_t[i, t] >= SCREEN_MIN_D
        ok = ok and c_max <= SCREEN_MAX and d_max <= SCREEN_MAX
        screen[i] = math.sqrt(d_max)
        screen[n_in] += screen[i] * c_max
        d_all = max(d_all, d_max)
    screen[n_in + 1] = d_all
    screen[n_in + 2] = 1.0 if ok else 0.0
    return centre_t32, diag_t32, screen


@inline
def screen_margin(n_in, x, q_cut, screen):
    """A bound on |q32 - q| for every field with q < q_cut, or -1 when none is known.

    With u the float32 unit roundoff and a_i = |x_i| + |c_i|, rounding x, c
    and D to float32 and summing in float32 moves each field's diagonal
    distance by at most u (2 sqrt(q_cut) S + (n_in + 2) q_cut) + 2 u^2 S^2,
    S = sum_i a_i sqrt(max D_ii), to first order.  The margin doubles that,
    with slack for the second-order terms (factors 2.01 and 1.01, and
    n_in + 5 for n_in + 2) and an absolute term for underflow.
    """
    if screen[n_in + 2] == 0.0 or q_cut == np.inf:
        return -1.0
    s_x = screen[n_in]
    for i in range(n_in):
        if not abs(x[i]) <= SCREEN_MAX:
            return -1.0
        s_x += abs(x[i]) * screen[i]
    margin = 2.0 * (U32 * (2.01 * math.sqrt(q_cut) * s_x + 1.01 * (n_in + 5) * q_cut) + 2.01 * U32 * U32 * s_x * s_x)
    margin += n_in * (screen[n_in + 1] + 1.0) * 1e-36
    return margin if margin < 0.01 * q_cut else -1.0


@inline
def field_distances(n_in, x, centre_t, diag_t, qs, zero):
    """Diagonal-metric distances of x to every field, each summed in order of i.

    The loop over fields is the inner one of the compiled code: the
    compiler vectorises it with the sum of each field in a register.  With
    float32 arrays and ``zero`` a float32, it runs twice the lanes per
    instruction (the screen of :func:`screened_sums`).
    """
    for t in range(qs.shape[0]):
        qs[t] = diagonal_distance(n_in, x, t, centre_t, diag_t, zero)


@inline
def diagonal_distance(n_in, x, t, centre_t, diag_t, zero):
    """Field t's diagonal distance, summed from ``zero`` (whose type sets the arithmetic's)."""
    q = zero
    for i in range(n_in):
        d = x[i] - centre_t[i, t]
        q += diag_t[i, t] * d * d
    return q


@inline
def full_distance(n_in, x, t, centre, metric):
    """(x - c)^T D (x - c) of field t with a full metric."""
    q = 0.0
    for i in range(n_in):
        row_sum = 0.0
        for j in range(n_in):
            row_sum += metric[t, i, j] * (x[j] - centre[t, j])
        q += (x[i] - centre[t, i]) * row_sum
    return q


def predict_rows(dims, X, cutoff, keep, centre, metric, centre_t, diag_t, centre_t32, diag_t32, screen, table,
                 pvec, proj, scal, nreg, par, with_conf, out, conf):
    """Eq. (9) for every row of normalised X, with confidence bounds.

    Takes the arrays of :func:`gather_trusted`.  The confidence bound follows
    the reference library: the weighted spread of the local predictions plus
    each field's predictive variance
    sum_e_cv2 / (sum_w - SSp) * (1 + w * sum_j s_j^2 / SS2_j).
    Without bounds a loop of its own runs, free of their branches (1.2x
    faster); both give the same predictions.  That loop first tries the
    float32 screen of :func:`_predict_screened` on large diagonal models.

    The choice between the three loops is made here, in Python, so that a
    loop is compiled (per input dimension) only once it is used: compiled
    together, a cold first prediction paid for the bounds' loop and the
    screen whether or not they ran.
    """
    if with_conf:
        _predict_with_conf(dims, X, cutoff, keep, centre, metric, centre_t, diag_t, table,
                           pvec, proj, scal, nreg, par, out, conf)
        return
    start = 0
    if par[DIAG_ONLY] != 0.0 and table.shape[0] >= SCREEN_MIN_FIELDS:
        start = _predict_screened(dims, X, cutoff, centre_t32, diag_t32, screen, table, par, out)
    predict_mean(dims, X, start, cutoff, centre, metric, centre_t, diag_t, table, par, out)


@inline
def active_fields(n_in, x, q_cut, cutoff, kernel, diag_only, centre, metric, centre_t, diag_t, qs, act, act_w):
    """The fields activated above ``cutoff`` at x, in order, and their weights; returns how many."""
    if diag_only:
        field_distances(n_in, x, centre_t, diag_t, qs, 0.0)
    m = 0
    for t in range(qs.shape[0]):
        q = qs[t] if diag_only else full_distance(n_in, x, t, centre, metric)
        m = admit(t, q, q_cut, cutoff, kernel, act, act_w, m)
    return m


@inline
def below(qs, bound, cand):
    """The indices t where ``qs[t] >= bound`` fails, in increasing order, into ``cand``; returns how many.

    "Fails", not "``qs[t] < bound``": a NaN distance passes, to be judged
    by :func:`admit` as the plain scan judges it.  Without a branch: every
    index is stored, and the count moves past it only when it passes.
    Where a few per cent of the fields pass (the screen's regime, Table
    II's models), a branch per field mispredicts at every one that does;
    this way the screen ran 1.15 to 1.3x faster on those models.  Where
    most fields pass (learnt metrics), the branch predicts well and the
    extra pass cost more than it saved (0.75 to 0.85x on mountain car's
    models), so the plain scan keeps its branch.
    """
    c = 0
    for t in range(qs.shape[0]):
        cand[c] = t
        c += not qs[t] >= bound
    return c


@inline
def admit(t, q, q_cut, cutoff, kernel, act, act_w, m):
    """Append field t to the active list when its activation exceeds ``cutoff``; returns the list's new length."""
    if q >= q_cut:
        return m
    w = activation(q, kernel)[0]
    if w <= cutoff:
        return m
    act[m] = t
    act_w[m] = w
    return m + 1


@inline
def screened_sums(n_in, x, q_screen, q_cut, cutoff, kernel, table, centre_t32, diag_t32, x32, qs32, cand):
    """Eq. (9)'s sums at x for a diagonal metric, through the float32 screen; (sum_w, sum_wy, active fields).

    A field whose float32 distance exceeds the cut by more than the bound on
    its rounding error (:func:`screen_margin`, in ``q_screen``) cannot be
    active; every other field's distance is computed again in float64 with
    the arithmetic of :func:`active_fields`, so the active fields, their
    weights and the sums are the same bit for bit.  The screen runs twice
    the lanes per instruction.
    """
    for i in range(n_in):
        x32[i] = np.float32(x[i])
    field_distances(n_in, x32, centre_t32, diag_t32, qs32, np.float32(0.0))
    sum_w = 0.0
    sum_wy = 0.0
    m = 0
    for j in range(below(qs32, q_screen, cand)):
        t = cand[j]
        sum_w, sum_wy, added = add_field(n_in, x, t, table_distance(n_in, x, t, table), q_cut, cutoff, kernel, table,
                                         sum_w, sum_wy)
        m += added
    return sum_w, sum_wy, m


@inline
def weighted_sums(n_in, x, m, act, act_w, table):
    """Sum of the active fields' weights, and of their weighted predictions."""
    sum_w = 0.0
    sum_wy = 0.0
    for e in range(m):
        sum_w += act_w[e]
        sum_wy += act_w[e] * affine_prediction(n_in, x, act[e], table)
    return sum_w, sum_wy


@inline
def scan_setup(par, cutoff, n_fields):
    """What :func:`active_fields` takes besides the query: the kernel's terms and work arrays."""
    kernel = int(par[KERNEL])
    qs = np.empty(n_fields)
    act = np.empty(n_fields, dtype=np.int64)
    act_w = np.empty(n_fields)
    return par[DIAG_ONLY] != 0.0, kernel, q_limit(cutoff, kernel), qs, act, act_w


# The float32 screen is tried on diagonal models of at least this many
# fields, and kept while at most a quarter of them are active at the queries
# so far: it pays where most fields are far from a query (Table II's models:
# 3.5 % of about 2300), and costs where most are near.
SCREEN_MIN_FIELDS = 64


@jit
def _predict_screened(dims, X, cutoff, centre_t32, diag_t32, screen, table, par, out):
    """:func:`predict_mean` through the float32 screen, for as long as it pays; returns the first row not done.

    Compiled apart from the plain loop, which it would otherwise slow down.
    """
    n_in = len(dims)
    n_fields = table.shape[0]
    kernel = int(par[KERNEL])
    q_cut = q_limit(cutoff, kernel)
    x32 = np.empty(n_in, dtype=np.float32)
    qs32 = np.empty(n_fields, dtype=np.float32)
    cand = np.empty(n_fields, dtype=np.int64)  # the fields the screen passes (see below)
    n_active = 0
    for row in range(X.shape[0]):
        x = X[row]
        margin = screen_margin(n_in, x, q_cut, screen)
        if margin < 0.0 or 4 * n_active > row * n_fields:
            return row
        sum_w, sum_wy, m = screened_sums(n_in, x, q_cut + margin, q_cut, cutoff, kernel, table, centre_t32, diag_t32,
                                         x32, qs32, cand)
        n_active += m
        out[row] = sum_wy / sum_w if sum_w > 0.0 else 0.0
    return X.shape[0]


@jit
def predict_mean(dims, X, start, cutoff, centre, metric, centre_t, diag_t, table, par, out):
    """Eq. (9) for rows ``start, start+1, ...``: every field's distance, each active one added as it is found.

    Adding the fields as the scan finds them, from the rows of ``table``,
    rather than listing them first and then summing from three arrays: 1.5x
    on mountain car's learnt-D models (75 fields per action), same bits.
    """
    n_in = len(dims)
    diag_only, kernel, q_cut, qs, _, _ = scan_setup(par, cutoff, table.shape[0])
    for row in range(start, X.shape[0]):
        x = X[row]
        if diag_only:
            field_distances(n_in, x, centre_t, diag_t, qs, 0.0)
        sum_w = 0.0
        sum_wy = 0.0
        for t in range(table.shape[0]):
            q = qs[t] if diag_only else full_distance(n_in, x, t, centre, metric)
            sum_w, sum_wy, _ = add_field(n_in, x, t, q, q_cut, cutoff, kernel, table, sum_w, sum_wy)
        out[row] = sum_wy / sum_w if sum_w > 0.0 else 0.0


def pack_one_row(par, centre, metric, centre_t, diag_t, table) -> np.ndarray:
    """What :func:`predict_mean` reads for one model state, in one float64 buffer (see :func:`predict_packed_row`).

    A header (the number of fields, the length of ``par``), then the arrays
    flattened in the order of the arguments.
    """
    head = np.array([centre.shape[0], par.shape[0]], dtype=np.float64)
    return np.concatenate([head, par, centre.ravel(), metric.ravel(), centre_t.ravel(), diag_t.ravel(),
                           table.ravel()])


@inline
def unpack_one_row(buf, n_in):
    """The views of ``buf`` that :func:`pack_one_row` packed: par, centre, metric, centre_t, diag_t, table."""
    n = int(buf[0])
    at = 2 + int(buf[1])
    par = buf[2:at]
    centre = buf[at:at + n * n_in].reshape((n, n_in))
    at += n * n_in
    metric = buf[at:at + n * n_in * n_in].reshape((n, n_in, n_in))
    at += n * n_in * n_in
    centre_t = buf[at:at + n_in * n].reshape((n_in, n))
    at += n_in * n
    diag_t = buf[at:at + n_in * n].reshape((n_in, n))
    at += n_in * n
    table = buf[at:at + n * (4 * n_in + 1)].reshape((n, 4 * n_in + 1))
    return par, centre, metric, centre_t, diag_t, table


@jit
def predict_packed_row(dims, X, cutoff, buf, out):
    """:func:`predict_mean` on the one row of ``X`` from a packed buffer; False (nothing written) if it is not finite.

    A controller's query, one row per control step: numba unboxes every
    array argument on each call, so five arguments instead of eleven, and
    the finiteness check done here rather than in Python, are what make the
    call cost less than the C library's through ctypes.
    """
    for i in range(len(dims)):
        if not np.isfinite(X[0, i]):
            return False
    par, centre, metric, centre_t, diag_t, table = unpack_one_row(buf, len(dims))
    predict_mean(dims, X, 0, cutoff, centre, metric, centre_t, diag_t, table, par, out)
    return True


@jit
def _predict_with_conf(dims, X, cutoff, keep, centre, metric, centre_t, diag_t, table,
                       pvec, proj, scal, nreg, par, out, conf):
    n_in = len(dims)
    diag_only, kernel, q_cut, qs, act, act_w = scan_setup(par, cutoff, keep.shape[0])
    dx = np.empty(n_in)
    s = np.empty(n_in)
    xu = np.empty(n_in)
    for row in range(X.shape[0]):
        x = X[row]
        m = active_fields(n_in, x, q_cut, cutoff, kernel, diag_only, centre, metric, centre_t, diag_t, qs, act, act_w)
        sum_w, sum_wy = weighted_sums(n_in, x, m, act, act_w, table)
        if sum_w == 0.0:
            out[row] = 0.0
            conf[row] = 1e20
            continue
        out[row] = sum_wy / sum_w
        sum_wyy = 0.0
        sum_conf = 0.0
        for e in range(m):
            t = act[e]
            w = act_w[e]
            yk = affine_prediction(n_in, x, t, table)
            k = keep[t]
            nu = n_used(k, nreg, proj, n_in)
            for i in range(n_in):
                dx[i] = x[i] - table_mean(table, t, i)
            project(n_in, k, dx, pvec, nu, s, xu)
            ss = 0.0
            for j in range(nu):
                ss += s[j] * s[j] / proj[k, SS2, j]
            var = proj[k, SUM_ECV2, nu - 1] / (proj[k, SUM_W, nu - 1] - scal[k, SSP])
            sum_conf += w * var * (1.0 + w * ss)
            sum_wyy += w * yk * yk
        spread = sum_conf + sum_wyy - sum_wy * out[row]
        conf[row] = math.sqrt(abs(spread)) / sum_w


@inline
def predict_one(n_in, x, cutoff, mat, pvec, proj, vec, scal, nreg, count, par, dx, s, xu):
    """Eq. (9) at one normalised point, from the projections (no slopes)."""
    diag_only = par[DIAG_ONLY] != 0.0
    kernel = int(par[KERNEL])
    q_cut = q_limit(cutoff, kernel)
    sum_w = 0.0
    sum_wy = 0.0
    for k in range(count[N_RFS]):
        if scal[k, TRUST] == 0.0:
            continue
        q = mahalanobis(n_in, k, x, mat, vec, diag_only, dx)
        if q >= q_cut:
            continue
        w = activation(q, kernel)[0]
        if w <= cutoff:
            continue
        for i in range(n_in):
            dx[i] = x[i] - vec[k, MEAN_X, i]
        nu = n_used(k, nreg, proj, n_in)
        project(n_in, k, dx, pvec, nu, s, xu)
        yk = scal[k, BETA0]
        for j in range(nu):
            yk += proj[k, BETA, j] * s[j]
        sum_w += w
        sum_wy += w * yk
    return sum_wy / sum_w if sum_w > 0.0 else 0.0
