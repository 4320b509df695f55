"""The regression update of LANES receptive fields at once, in SIMD lanes.

One field's incremental PLS update (:func:`._learning.update_regression`)
is a few hundred scalar loads, stores and flops, bound on one core by how
many of them issue per cycle.  Fields do not interact in that update, so
four of them can run in the four lanes of a vector register: this module
holds their state lane-interleaved in one flat buffer (value ``r`` of lane
``l`` at ``buf[r * LANES + l]``) and writes every step with the vector
operations of :mod:`._simd`.

Every lane performs the operations of ``update_regression`` (and of
``maybe_add_projection`` and the counts' update after it) in the same order
as the scalar code, and vector arithmetic is IEEE arithmetic lane by lane,
so the fields' states are the same bit for bit.  Where the scalar code
branches per field (the number of projections, a trusted field, a
direction too short to normalise), both sides are computed and a select
keeps the branch's result; a lane never stores into a projection it does
not have.  A discarded side may divide by zero: vector division gives inf
there, never an exception.

:func:`update` and the one-line helpers are compiled apart and linked into
their callers' cached code (:mod:`lwprfq.lwpr.replay` calls them too);
numba's on-disk cache does not notice when a callee changes, so after
editing this module clear the caches (``find lwprfq -name '*.nb[ci]' -delete``,
or set ``NUMBA_CACHE_DIR``) before measuring or testing.
"""

from __future__ import annotations

from numba import njit

from . import _layout as L
from ._simd import WIDTH as LANES
from ._simd import add, all_of, both, div, either, gt, lane, mask, mul, pack, splat, sqrt, sub
from ._simd import load as ld
from ._simd import select as sel
from ._simd import store as st

inline = njit(cache=True, nogil=True, inline="always")
# The one-line helpers called at every step (row numbers, masked stores) are
# compiled apart instead, once for all dimensions, and LLVM inlines them
# (the row numbers then fold to constants as before).  numba's inlining
# would copy and retype their IR at each of some hundred call sites: 4-10 s
# of every cold compile of the replay, at the same speed.
small = njit(cache=True, nogil=True, _nrt=False)
# update() is compiled apart and called: numba inlines by copying the
# callee's IR, which for a function this size cost 6.5 of the 19 s of a
# cold compile of the replay for 6 inputs.  A call per four updates costs
# nothing measurable.
kernel = njit(cache=True, nogil=True, _nrt=False)


# ----------------------------------------------------------------------------
# Rows of the lane buffer, for n inputs: a field's pvec, proj and scal as in
# the store (see _layout), then work rows.


@small
def row_pvec(n, f, j, i):
    return (f * n + j) * n + i


@small
def row_proj(n, f, j):
    return L.N_PVEC * n * n + f * n + j


@small
def row_scal(n, f):
    return L.N_PVEC * n * n + L.N_PROJ * n + f


@small
def row_xres(n, j, i):
    return L.N_PVEC * n * n + L.N_PROJ * n + L.N_SCAL + j * n + i


@small
def row_work(n, f, j):
    """Work vectors: 0 the projected remainder of x, 1 the residuals e_cv, 2 the new projections."""
    return L.N_PVEC * n * n + L.N_PROJ * n + L.N_SCAL + n * n + f * n + j


def buffer_rows(n: int) -> int:
    """Rows of the lane buffer for n inputs."""
    return L.N_PVEC * n * n + L.N_PROJ * n + L.N_SCAL + n * n + 3 * n


# ----------------------------------------------------------------------------
# Masked stores and per-lane reads


@small
def st_where(buf, r, m, v):
    """Store v in the lanes where m holds; the others keep their value."""
    st(buf, r, sel(m, v, ld(buf, r)))


@small
def put(buf, r, full, m, v):
    """Store v in every lane when ``full``, else in the lanes where m holds."""
    if full:
        st(buf, r, v)
    else:
        st_where(buf, r, m, v)


@small
def below(j, nr):
    """Lanes whose field has more than j projections."""
    return mask(j < nr[0], j < nr[1], j < nr[2], j < nr[3])


@small
def gather_proj(buf, n, f, nr, back):
    """proj[f, nr - back] of each lane's own field."""
    return pack(buf[row_proj(n, f, nr[0] - back) * LANES], buf[row_proj(n, f, nr[1] - back) * LANES + 1],
                buf[row_proj(n, f, nr[2] - back) * LANES + 2], buf[row_proj(n, f, nr[3] - back) * LANES + 3])


@small
def pick(buf, n, f, nr, back, uniform, hi):
    """proj[f, nr - back] of each lane's field; one vector load when all have ``hi`` projections."""
    if uniform:
        return ld(buf, row_proj(n, f, hi - back))
    return gather_proj(buf, n, f, nr, back)


# ----------------------------------------------------------------------------
# Moving fields between the store and the lanes


@inline
def load(n, k, l, buf, pvec, proj, scal):
    """Field k of the store into lane l."""
    for f in range(L.N_PVEC):
        for j in range(n):
            for i in range(n):
                buf[row_pvec(n, f, j, i) * LANES + l] = pvec[k, f, j, i]
    for f in range(L.N_PROJ):
        for j in range(n):
            buf[row_proj(n, f, j) * LANES + l] = proj[k, f, j]
    for f in range(L.N_SCAL):
        buf[row_scal(n, f) * LANES + l] = scal[k, f]


@inline
def store(n, k, l, buf, pvec, proj, scal):
    """Lane l back into field k of the store."""
    for f in range(L.N_PVEC):
        for j in range(n):
            for i in range(n):
                pvec[k, f, j, i] = buf[row_pvec(n, f, j, i) * LANES + l]
    for f in range(L.N_PROJ):
        for j in range(n):
            proj[k, f, j] = buf[row_proj(n, f, j) * LANES + l]
    for f in range(L.N_SCAL):
        scal[k, f] = buf[row_scal(n, f) * LANES + l]


# ----------------------------------------------------------------------------
# The update


@kernel
def update(dims, nr, active, xmz, rows, ymz, w, buf, par):
    """update_regression, maybe_add_projection and the counts, in every lane.

    ``nr`` holds each lane's number of projections (updated when one is
    added); lane l's x minus its mean is ``xmz[rows[l]]``, its y minus its
    mean and its activation are lane l of the vectors ``ymz`` and ``w``.
    Lanes whose ``active`` is false compute on whatever their rows hold and
    are never added a projection.  The number of inputs is ``len(dims)``, a
    compile-time constant.
    """
    n = len(dims)
    lo, hi = _span(n, nr, active)
    for i in range(n):
        x = pack(xmz[rows[0], i], xmz[rows[1], i], xmz[rows[2], i], xmz[rows[3], i])
        st(buf, row_xres(n, 0, i), x)
        st(buf, row_work(n, 0, i), x)
    _regression(n, lo, hi, nr, ymz, w, buf)
    _maybe_add_projections(n, lo, hi, nr, active, buf, par)
    _count(n, nr, active, buf, par)


@inline
def _span(n, nr, active):
    """The fewest and the most projections of the active lanes' fields."""
    lo = n
    hi = 0
    for l in range(LANES):
        if active[l]:
            lo = min(lo, nr[l])
            hi = max(hi, nr[l])
    return lo, hi


@inline
def _regression(n, lo, hi, nr, ymz, w, buf):  # noqa: C901 - a compiled kernel
    """update_regression in the lanes, x minus its mean in work rows 0 and xres row 0.

    Every active lane has the projections below ``lo``, and stores into
    those above only up to its own ``nr[l]``.  The active fields almost
    always have as many projections: the masks are then not applied (a
    branch per store, the same for the four lanes).
    """
    # residual inputs of every projection, and the projections before the update
    for j in range(hi):
        full = j < lo
        m = below(j, nr)
        sj = splat(0.0)
        for i in range(n):
            sj = add(sj, mul(ld(buf, row_pvec(n, L.U, j, i)), ld(buf, row_xres(n, j, i))))
        put(buf, row_proj(n, L.S, j), full, m, sj)
        if j + 1 < hi:
            for i in range(n):
                st(buf, row_xres(n, j + 1, i),
                   sub(ld(buf, row_xres(n, j, i)), mul(ld(buf, row_pvec(n, L.P, j, i)), sj)))
    yres = splat(0.0)
    for j in range(hi):
        yres = add(yres, mul(ld(buf, row_proj(n, L.BETA, j)), ld(buf, row_proj(n, L.S, j))))
        st(buf, row_work(n, 1, j), sub(ymz, yres))
        r = row_proj(n, L.SUM_W, j)
        put(buf, r, j < lo, below(j, nr), add(mul(ld(buf, r), ld(buf, row_proj(n, L.LAM, j))), w))
    ws2_ss2 = splat(0.0)
    for j in range(hi):
        full = j < lo
        m = below(j, nr)
        lam = ld(buf, row_proj(n, L.LAM, j))
        target = ymz if j == 0 else ld(buf, row_work(n, 1, j - 1))
        # the projection direction forgets more slowly than the statistics
        lam_slow = add(splat(0.9), mul(splat(0.1), lam))
        w_target = mul(w, target)
        norm2 = splat(0.0)
        for i in range(n):
            r = row_pvec(n, L.SXY, j, i)
            sxy = add(mul(ld(buf, r), lam_slow), mul(w_target, ld(buf, row_xres(n, j, i))))
            put(buf, r, full, m, sxy)
            norm2 = add(norm2, mul(sxy, sxy))
        long_enough = both(m, gt(norm2, splat(1e-24)))
        inv_norm = div(splat(1.0), sqrt(norm2))
        all_long = all_of(long_enough)
        for i in range(n):
            put(buf, row_pvec(n, L.U, j, i), all_long, long_enough, mul(ld(buf, row_pvec(n, L.SXY, j, i)), inv_norm))
        sj = ld(buf, row_proj(n, L.S, j))
        wsj = mul(w, sj)
        ss2 = add(mul(lam, ld(buf, row_proj(n, L.SS2, j))), mul(sj, wsj))
        ssy = add(mul(lam, ld(buf, row_proj(n, L.SSY, j))), mul(target, wsj))
        inv_ss2 = div(splat(1.0), ss2)
        put(buf, row_proj(n, L.SS2, j), full, m, ss2)
        put(buf, row_proj(n, L.SSY, j), full, m, ssy)
        put(buf, row_proj(n, L.BETA, j), full, m, mul(ssy, inv_ss2))
        for i in range(n):
            r = row_pvec(n, L.SXX, j, i)
            sxx = add(mul(lam, ld(buf, r)), mul(wsj, ld(buf, row_xres(n, j, i))))
            put(buf, r, full, m, sxx)
            put(buf, row_pvec(n, L.P, j, i), full, m, mul(sxx, inv_ss2))
        more = add(ws2_ss2, mul(mul(wsj, wsj), inv_ss2))
        ws2_ss2 = more if full else sel(m, more, ws2_ss2)
    lam_last = pick(buf, n, L.LAM, nr, 1, lo == hi, hi)
    r = row_scal(n, L.SSP)
    st(buf, r, add(mul(lam_last, ld(buf, r)), ws2_ss2))
    # projections of the sample on the updated directions (project())
    for j in range(hi):
        sj = splat(0.0)
        for i in range(n):
            sj = add(sj, mul(ld(buf, row_pvec(n, L.U, j, i)), ld(buf, row_work(n, 0, i))))
        st(buf, row_work(n, 2, j), sj)
        put(buf, row_proj(n, L.S, j), j < lo, below(j, nr), sj)
        for i in range(n):
            r = row_work(n, 0, i)
            st(buf, r, sub(ld(buf, r), mul(ld(buf, row_pvec(n, L.P, j, i)), sj)))
    # n_used: the newest projection only once it is trusted
    newest_trusted = gt(pick(buf, n, L.N_DATA, nr, 1, lo == hi, hi), splat(2.0 * n))
    ypred = splat(0.0)
    for j in range(hi):
        used = both(below(j, nr), either(below(j + 1, nr), newest_trusted))
        more = add(ypred, mul(ld(buf, row_proj(n, L.BETA, j)), ld(buf, row_work(n, 2, j))))
        ypred = more if all_of(used) else sel(used, more, ypred)
    e = sub(ymz, ypred)
    n_data0 = ld(buf, row_proj(n, L.N_DATA, 0))
    forgetting = gt(mul(n_data0, sub(splat(1.0), ld(buf, row_proj(n, L.LAM, 0)))), splat(0.1))
    all_forgetting = all_of(forgetting)
    r = row_scal(n, L.SUM_E2)
    put(buf, r, all_forgetting, forgetting, add(mul(ld(buf, r), lam_last), mul(mul(w, e), e)))
    for j in range(hi):
        r = row_proj(n, L.SUM_ECV2, j)
        e_cv = ld(buf, row_work(n, 1, j))
        put(buf, r, all_forgetting and j < lo, both(forgetting, below(j, nr)),
            add(mul(ld(buf, r), ld(buf, row_proj(n, L.LAM, j))), mul(mul(w, e_cv), e_cv)))
    trusted = gt(n_data0, splat(2.0 * n))
    put(buf, row_scal(n, L.TRUST), all_of(trusted), trusted, splat(1.0))


@inline
def _maybe_add_projections(n, lo, hi, nr, active, buf, par):
    """maybe_add_projection in each active lane (``lo`` and ``hi`` as in :func:`_regression`)."""
    uniform = lo == hi
    if lo >= n:  # every active field has all its projections
        return
    mse_last = add(div(pick(buf, n, L.SUM_ECV2, nr, 1, uniform, hi), pick(buf, n, L.SUM_W, nr, 1, uniform, hi)),
                   splat(1e-10))
    mse_prev = add(div(pick(buf, n, L.SUM_ECV2, nr, 2, uniform, hi), pick(buf, n, L.SUM_W, nr, 2, uniform, hi)),
                   splat(1e-10))
    better = gt(mul(splat(par[L.ADD_THRESHOLD]), mse_prev), mse_last)
    n_last = pick(buf, n, L.N_DATA, nr, 1, uniform, hi)
    enough = gt(n_last, mul(splat(0.99), ld(buf, row_proj(n, L.N_DATA, 0))))
    settled = gt(mul(n_last, sub(splat(1.0), pick(buf, n, L.LAM, nr, 1, uniform, hi))), splat(0.5))
    for l in range(LANES):
        if active[l] and nr[l] < n and lane(better, l) and lane(enough, l) and lane(settled, l):
            _add_projection(n, l, nr[l], buf, par)
            nr[l] += 1


@inline
def _add_projection(n, l, nr, buf, par):
    """maybe_add_projection's new direction number nr, in lane l."""
    for f in range(L.N_PROJ):
        buf[row_proj(n, f, nr) * LANES + l] = 0.0
    for f in range(L.N_PVEC):
        for i in range(n):
            buf[row_pvec(n, f, nr, i) * LANES + l] = 0.0
    buf[row_proj(n, L.SS2, nr) * LANES + l] = par[L.INIT_S2]
    buf[row_pvec(n, L.U, nr, nr) * LANES + l] = 1.0
    buf[row_pvec(n, L.P, nr, nr) * LANES + l] = 1.0
    buf[row_proj(n, L.SUM_W, nr) * LANES + l] = 1e-10
    buf[row_proj(n, L.LAM, nr) * LANES + l] = par[L.INIT_LAMBDA]
    buf[row_scal(n, L.SSP) * LANES + l] = 0.0


@inline
def _count(n, nr, active, buf, par):
    """Each projection's sample count and forgetting factor after the update."""
    tau = par[L.TAU_LAMBDA]
    lam_inf = par[L.FINAL_LAMBDA] * (1.0 - tau)
    lo, hi = _span(n, nr, active)
    for j in range(hi):
        full = j < lo
        m = below(j, nr)
        lam = ld(buf, row_proj(n, L.LAM, j))
        r = row_proj(n, L.N_DATA, j)
        put(buf, r, full, m, add(mul(ld(buf, r), lam), splat(1.0)))
        put(buf, row_proj(n, L.LAM, j), full, m, add(mul(splat(tau), lam), splat(lam_inf)))
