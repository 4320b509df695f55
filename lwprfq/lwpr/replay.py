"""Refitting constant-metric LWPR models to new targets: the structure is learnt once, then replayed.

The interface Fitted-Q uses (``lwprfq.fitted_q``): :func:`applies` tells
whether a model can be replayed, :class:`ConstantDPlan` records a model's
structure on a set of inputs and fits fresh models to new targets on them,
:class:`PredictionCache` predicts at fixed inputs from cached activations.
Everything else here is private to the ``lwpr`` package, whose kernels it
drives.

With ``update_D`` off and the samples presented in the same order, LWPR
creates, prunes and activates the same receptive fields at every Fitted-Q
iteration: none of these depends on the targets (section IV of the paper:
"the set of receptive fields ... does not change over iterations").  Only the
local regressions do.  :class:`ConstantDPlan` therefore records once, in a
pass over the inputs, when each field is born (and from which template),
when it is pruned, and which samples update it with which activation.  Each
iteration then replays the regressions field by field, four fields at a
time in the package's vector lanes (``_lanes``): each field's state
stays in cache while it runs through its own samples, instead of thousands
of fields being visited for every sample.  The running means of x in each
field do not depend on the targets either: they are computed once per plan
(``_means``), which costs ``n_in + 2`` floats of memory per update of a
field and takes a division and the means' arithmetic out of every replayed
update.

The replay performs, for every field, the same floating-point operations in
the same order as :meth:`LWPR.fit <lwprfq.LWPR.fit>`; the resulting models, and the
predictions from the cached activations, are identical bit for bit (tested).
"""

from __future__ import annotations

import numpy as np

# these kernels inline helpers of _arithmetic, _learning and _prediction, and numba's disk cache checks only
# this file: after changing those, clear the caches (README, LWPR in a few lines)
from . import _arithmetic as arithmetic
from . import _lanes as V
from . import _layout as L
from . import _learning as learning
from . import _prediction as prediction
from .model import LWPR, checked_init_D_rows, is_plain, kernel_arguments, start_afresh

__all__ = ["ConstantDPlan", "PredictionCache", "applies"]


class ConstantDPlan:
    """The receptive-field structure of ``factory(n_in).fit(X, y)``, for any y.

    Parameters
    ----------
    factory : callable n_in -> LWPR
        Must build single-output LWPR models with ``update_D=False`` and
        unit normalisation.
    X : array (n, n_in)
        The inputs, in the order they will be presented.
    init_D_rows : array (n, n_in), default=None
        Per-row initial diagonal metrics (see :meth:`LWPR.partial_fit <lwprfq.LWPR.partial_fit>`).

    Examples
    --------
    One plan, many targets: each model is the one ``fit`` would learn, bit for bit.

    >>> import numpy as np
    >>> from lwprfq import LWPR
    >>> from lwprfq.lwpr.replay import ConstantDPlan
    >>> X = np.random.default_rng(0).uniform(-1, 1, (300, 2))
    >>> factory = lambda n_in: LWPR(init_D=9.0, update_D=False)
    >>> plan = ConstantDPlan(factory, X)
    >>> for y in (X[:, 0] ** 2, np.sin(3 * X[:, 1])):
    ...     replayed, fitted = plan.fit(y), factory(2).fit(X, y)
    ...     print(replayed.n_rfs == fitted.n_rfs, bool(np.array_equal(replayed.predict(X), fitted.predict(X))))
    True True
    True True
    """

    def __init__(self, factory, X: np.ndarray, init_D_rows=None):
        self.factory = factory
        self.X = np.ascontiguousarray(X, dtype=np.float64)
        model = factory(self.X.shape[1])
        if not applies(model):
            raise ValueError("ConstantDPlan needs single-output LWPR models with update_D=False and unit normalisation")
        checked = kernel_arguments(model, self.X.shape[1])
        self.par, self.init = checked["par"], checked["init"]
        rows = checked_init_D_rows(model, init_D_rows, self.X)
        self.row_D = checked["no_rows"] if rows is None else rows
        (self.birth, self.template, self.final_slot, self.n_final, self.n_pruned,
         self.upd_start, self.upd_sample, self.upd_w, self.trusted,
         self.field_D) = _structure(arithmetic.dims(self.X.shape[1]), self.X, self.par, self.init, self.row_D)
        self.n_fields = self.birth.shape[0]
        self.means = _means(arithmetic.dims(self.X.shape[1]), self.X, self.upd_start, self.upd_sample, self.upd_w,
                            self.par)
        # the fields born from each template, in order of birth
        has = self.template >= 0
        self.children = np.flatnonzero(has)[np.argsort(self.template[has], kind="stable")]
        counts = np.bincount(self.template[has], minlength=self.n_fields)
        self.child_start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)

    def fit(self, y) -> LWPR:
        """The model ``factory(n_in).fit(X, y, init_D_rows=...)`` would return."""
        y = np.ascontiguousarray(y, dtype=np.float64)
        if y.shape != (self.X.shape[0],):
            raise ValueError(f"y must have shape ({self.X.shape[0]},), got {y.shape}")
        model = self.factory(self.X.shape[1])
        start_afresh(model, self.X.shape[1])
        store = model.stores_[0]
        store.reserve(self.n_final + V.LANES)  # a spare slot per lane for fields that get pruned
        snaps = (np.empty(self.n_fields, dtype=np.int64), np.empty(self.n_fields))
        _replay(arithmetic.dims(self.X.shape[1]), self.X, y, self.birth, self.template, self.final_slot, self.upd_start,
                self.upd_sample, self.upd_w, *self.means, self.child_start, self.children, *snaps, *store.arrays(),
                self.par, self.init, self.row_D, *_lane_scratch(self.n_fields, self.X.shape[1]))
        store.count[L.N_RFS] = self.n_final
        store.count[L.N_PRUNED] = self.n_pruned
        model.n_data_ = self.X.shape[0]
        return model

    def prediction_cache(self, Z: np.ndarray, cutoff: float = 0.001) -> "PredictionCache":
        """Activations of the final trusted fields at the rows of Z (fixed for every y)."""
        return PredictionCache(self, np.ascontiguousarray(Z, dtype=np.float64), cutoff)


class PredictionCache:
    """``model.predict(Z)`` for the models of one plan, from cached activations (see
    :meth:`ConstantDPlan.prediction_cache`).

    Examples
    --------
    >>> import numpy as np
    >>> from lwprfq import LWPR
    >>> from lwprfq.lwpr.replay import ConstantDPlan
    >>> X = np.random.default_rng(0).uniform(-1, 1, (300, 2))
    >>> plan = ConstantDPlan(lambda n_in: LWPR(init_D=9.0, update_D=False), X)
    >>> cache = plan.prediction_cache(X[:5])
    >>> model = plan.fit(X[:, 0] * X[:, 1])
    >>> bool(np.array_equal(cache.predict(model), model.predict(X[:5])))
    True
    """

    def __init__(self, plan: ConstantDPlan, Z: np.ndarray, cutoff: float):
        centres = np.zeros((plan.n_final, Z.shape[1]))
        metrics = np.zeros((plan.n_final, Z.shape[1]))
        trusted = np.zeros(plan.n_final, dtype=bool)
        alive = plan.final_slot >= 0
        centres[plan.final_slot[alive]] = plan.X[plan.birth[alive]]
        metrics[plan.final_slot[alive]] = plan.field_D[alive]
        trusted[plan.final_slot[alive]] = plan.trusted[alive]
        self.Z = Z
        self.start, self.slot, self.w = _activations(arithmetic.dims(Z.shape[1]), Z, centres, metrics, trusted,
                                                     plan.init, plan.par, cutoff)

    def predict(self, model: LWPR) -> np.ndarray:
        store = model.stores_[0]
        out = np.empty(self.Z.shape[0])
        _predict_cached(arithmetic.dims(self.Z.shape[1]), self.Z, self.start, self.slot, self.w, *store.arrays(), out)
        return out


def applies(model) -> bool:
    """Whether a freshly built regressor can use the plan.

    Examples
    --------
    >>> from lwprfq import LWPR
    >>> from lwprfq.lwpr.replay import applies
    >>> applies(LWPR(update_D=False)), applies(LWPR(update_D=True))
    (True, False)
    """
    return is_plain(model) and not model.update_D


def _structure(dims, X, par, init, row_D) -> tuple:
    """Births, templates, prunings and activations, by the rules of ``step``.

    Every field keeps the metric it was born with: ``init_D`` (copied from
    template to template), or the diagonal ``row_D[birth]`` when given.  The
    scan (:func:`_scan_structure`) runs without reference counting, so it
    cannot allocate: when its list of updates is full it stops, and is
    resumed here with a list twice as long.
    """
    n, n_in = X.shape
    fields = (np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64), np.empty((n, n_in)),  # at most one
              np.empty(n), np.empty(n), np.zeros(n, dtype=np.bool_), np.empty(n, dtype=np.int64))  # per sample
    birth, template, field_D, _, _, trust, slot_id = fields
    state = np.zeros(4, dtype=np.int64)  # slots, field ids, prunings, updates
    updates = (np.empty(16 * n, dtype=np.int64), np.empty(16 * n, dtype=np.int64), np.empty(16 * n))
    row = 0
    while True:
        row = _scan_structure(dims, X, par, init, row_D, row, state, *fields, *updates)
        if row == n:
            break
        updates = tuple(np.concatenate([u, np.empty_like(u)]) for u in updates)
    n_slots, n_ids, n_pruned, n_ent = (int(v) for v in state)
    ent_id, ent_sample, ent_w = (u[:n_ent] for u in updates)
    final_slot = np.full(n_ids, -1, dtype=np.int64)
    final_slot[slot_id[:n_slots]] = np.arange(n_slots)
    # updates grouped by field, each group in sample order
    order = np.argsort(ent_id, kind="mergesort")
    upd_start = np.concatenate([[0], np.cumsum(np.bincount(ent_id, minlength=n_ids))]).astype(np.int64)
    return (birth[:n_ids].copy(), template[:n_ids].copy(), final_slot, n_slots, n_pruned,
            upd_start, ent_sample[order], ent_w[order], trust[:n_ids].copy(), field_D[:n_ids].copy())


@arithmetic.jit_no_refcount
def _scan_structure(dims, X, par, init, row_D, row0, state, birth, template, field_D, n_data, lam, trust,  # noqa: C901 - a compiled kernel
                    slot_id, ent_id, ent_sample, ent_w):
    """The pass of :func:`_structure` from ``row0``; returns the first row not scanned.

    Stops before a row when the update lists might not hold its updates (at
    most one per live field).  ``state`` holds the counts between calls.
    """
    n = X.shape[0]
    n_in = len(dims)
    diag_only = par[L.DIAG_ONLY] != 0.0
    kernel = int(par[L.KERNEL])
    tau = par[L.TAU_LAMBDA]
    lam_inf = par[L.FINAL_LAMBDA] * (1.0 - tau)
    q_upd = arithmetic.q_limit(learning.W_UPDATE, kernel)
    D = init[L.INIT_D]
    n_slots, n_ids, n_pruned, n_ent = state[0], state[1], state[2], state[3]
    row = row0
    while row < n and n_ent + n_slots <= ent_id.shape[0]:
        x = X[row]
        q_max = np.inf
        q_sec = np.inf
        i_max = -1
        i_sec = -1
        for k in range(n_slots):
            f = slot_id[k]
            c = birth[f]
            if diag_only:
                q = arithmetic.diag_distance(n_in, x, X, c, field_D, f)
            else:
                q = arithmetic.full_distance(n_in, x, X, c, init, L.INIT_D)
            i_max, q_max, i_sec, q_sec = learning.top_two(k, q, i_max, q_max, i_sec, q_sec)
            if q >= q_upd:
                continue
            w = arithmetic.activation(q, kernel)[0]
            if w <= learning.W_UPDATE:
                continue
            ent_id[n_ent] = f
            ent_sample[n_ent] = row
            ent_w[n_ent] = w
            n_ent += 1
            # update_regression trusts a field from its count before this update
            if n_data[f] > 2.0 * n_in:
                trust[f] = True
            n_data[f] = n_data[f] * lam[f] + 1.0
            lam[f] = tau * lam[f] + lam_inf
        w_max = arithmetic.activation(q_max, kernel)[0] if i_max >= 0 else 0.0
        w_sec = arithmetic.activation(q_sec, kernel)[0] if i_sec >= 0 else 0.0
        if w_max <= par[L.W_GEN]:
            t = slot_id[i_max] if (w_max > 0.1 * par[L.W_GEN] and trust[slot_id[i_max]]) else -1
            birth[n_ids] = row
            template[n_ids] = t
            for i in range(n_in):
                field_D[n_ids, i] = row_D[row, i] if row_D.shape[0] > 0 else D[i, i]
            n_data[n_ids] = 1e-10
            lam[n_ids] = par[L.INIT_LAMBDA]
            slot_id[n_slots] = n_ids
            n_slots += 1
            n_ids += 1
        elif w_sec > par[L.W_PRUNE]:
            # as prune(): of the two, the field whose metric has the smaller trace
            tr_max = 0.0
            tr_sec = 0.0
            for i in range(n_in):
                tr_max += field_D[slot_id[i_max], i]
                tr_sec += field_D[slot_id[i_sec], i]
            victim = i_max if tr_max < tr_sec else i_sec
            slot_id[victim] = slot_id[n_slots - 1]
            n_slots -= 1
            n_pruned += 1
        row += 1
    state[0], state[1], state[2], state[3] = n_slots, n_ids, n_pruned, n_ent
    return row


# How far past the oldest field not yet started the replay looks for one
# that can start (whose template has passed its birth).
WINDOW = 64


def _lane_scratch(n_fields: int, n_in: int) -> tuple:
    """The work arrays of :func:`_replay` (which cannot allocate)."""
    lanes = np.zeros((5, V.LANES), dtype=np.int64)  # field, slot, next update, next child, projections
    return (lanes, np.zeros(V.buffer_rows(n_in) * V.LANES), np.zeros(n_fields, dtype=np.bool_),
            np.zeros(n_fields, dtype=np.bool_))


@arithmetic.jit_no_refcount
def _replay(dims, X, y, birth, template, final_slot, upd_start, upd_sample, upd_w, upd_xmz, upd_swl, upd_inv,  # noqa: C901 - a compiled kernel
            mean_x, var_x, child_start, children, snap_nreg, snap_beta0, mat, pvec, proj, vec, scal, nreg, count, par,
            init, row_D, lanes, buf, ready, started):
    """Every field's regressions, in the LANES lanes of :mod:`lwprfq.lwpr._lanes`.

    A field's updates run in sample order, one per step of its lane.
    Fields are independent, except that a field born from a template starts
    from the template's number of projections and offset as they were at
    its birth: those snapshots are taken while the template is replayed
    (templates are older), and a field enters a lane only once its
    snapshot is taken.  Free lanes take the oldest fields that can start.
    """
    n_ids = birth.shape[0]
    n_in = len(dims)
    field, slot, nxt, child, nr = lanes[0], lanes[1], lanes[2], lanes[3], lanes[4]
    for f in range(n_ids):
        ready[f] = template[f] < 0
        started[f] = False
    for l in range(V.LANES):
        field[l] = -1
        nr[l] = 1
    first = 0  # every field before this one has started
    while True:
        for l in range(V.LANES):
            while field[l] < 0:
                first, f = _next_field(first, started, ready)
                if f < 0:
                    break
                started[f] = True
                k = final_slot[f] if final_slot[f] >= 0 else nreg.shape[0] - 1 - l  # a spare slot per lane
                _start_field(dims, f, k, X, y, birth, template, snap_nreg, snap_beta0, mat, pvec, proj, vec, scal, nreg,
                             par, init, row_D)
                V.load(n_in, k, l, buf, pvec, proj, scal)
                field[l], slot[l], nxt[l], child[l], nr[l] = f, k, upd_start[f], child_start[f], nreg[k]
                if nxt[l] == upd_start[f + 1]:  # a field no sample updates
                    _finish_field(n_in, l, X.shape[0], lanes, upd_start, upd_sample, upd_w, mean_x, var_x, birth,
                                  child_start, children, snap_nreg, snap_beta0, pvec, proj, vec, scal, nreg, ready, buf)
        active = (field[0] >= 0, field[1] >= 0, field[2] >= 0, field[3] >= 0)
        if not (active[0] or active[1] or active[2] or active[3]):
            return
        for l in range(V.LANES):
            if active[l]:
                child[l] = _snapshots(n_in, l, child[l], child_start[field[l] + 1], upd_sample[nxt[l]], birth, children,
                                      snap_nreg, snap_beta0, nr, ready, buf)
        # an idle lane computes on update 0, and nothing of it is kept
        e = (nxt[0] if active[0] else 0, nxt[1] if active[1] else 0, nxt[2] if active[2] else 0,
             nxt[3] if active[3] else 0)
        _step(dims, e, nr, active, y, upd_sample, upd_w, upd_xmz, upd_swl, upd_inv, buf, par)
        for l in range(V.LANES):
            if active[l]:
                nxt[l] += 1
                if nxt[l] == upd_start[field[l] + 1]:
                    _finish_field(n_in, l, X.shape[0], lanes, upd_start, upd_sample, upd_w, mean_x, var_x, birth,
                                  child_start, children, snap_nreg, snap_beta0, pvec, proj, vec, scal, nreg, ready, buf)


@V.inline
def _next_field(first, started, ready):
    """(the oldest field not started, the oldest that can start within WINDOW of it or -1)."""
    n_ids = started.shape[0]
    while first < n_ids and started[first]:
        first += 1
    for f in range(first, min(n_ids, first + WINDOW)):
        if ready[f] and not started[f]:
            return first, f
    return first, -1


@V.inline
def _step(dims, e, nr, active, y, upd_sample, upd_w, upd_xmz, upd_swl, upd_inv, buf, par):
    """Update e[l] of the field in each lane l: LWPR's update, less what _means computed."""
    n_in = len(dims)
    w = V.pack(upd_w[e[0]], upd_w[e[1]], upd_w[e[2]], upd_w[e[3]])
    y_e = V.pack(y[upd_sample[e[0]]], y[upd_sample[e[1]]], y[upd_sample[e[2]]], y[upd_sample[e[3]]])
    # update_means for the offset, with its target-independent terms from _means
    r = V.row_scal(n_in, L.BETA0)
    swl = V.pack(upd_swl[e[0]], upd_swl[e[1]], upd_swl[e[2]], upd_swl[e[3]])
    inv = V.pack(upd_inv[e[0]], upd_inv[e[1]], upd_inv[e[2]], upd_inv[e[3]])
    beta0 = V.mul(V.add(V.mul(swl, V.ld(buf, r)), V.mul(w, y_e)), inv)
    V.st(buf, r, beta0)
    V.update(dims, nr, active, upd_xmz, e, V.sub(y_e, beta0), w, buf, par)


@arithmetic.jit_no_refcount
def _start_field(dims, f, k, X, y, birth, template, snap_nreg, snap_beta0, mat, pvec, proj, vec, scal, nreg, par, init,
                 row_D):
    """Field f as it is born, in slot k of the store (compiled apart, like :func:`lwprfq.lwpr._lanes.update`)."""
    n_in = len(dims)
    b = birth[f]
    if template[f] < 0:
        learning.init_rf(n_in, k, X[b], y[b], -1, init, mat, pvec, proj, vec, scal, nreg, par, row_D, b)
        return
    # init_rf with a template copies its metric (init_D here; row_D[b]
    # overrides both), its number of projections and its offset at birth
    learning.init_rf(n_in, k, X[b], 0.0, -1, init, mat, pvec, proj, vec, scal, nreg, par, row_D, b)
    nr = snap_nreg[f]
    scal[k, L.BETA0] = snap_beta0[f]
    for j in range(nr):
        proj[k, L.SS2, j] = par[L.INIT_S2]
        pvec[k, L.U, j, j] = 1.0
        pvec[k, L.P, j, j] = 1.0
        proj[k, L.SUM_W, j] = 1e-10
        proj[k, L.N_DATA, j] = 1e-10
        proj[k, L.LAM, j] = par[L.INIT_LAMBDA]
    nreg[k] = nr


@V.inline
def _snapshots(n_in, l, c, c_end, row, birth, children, snap_nreg, snap_beta0, nr, ready, buf):
    """The field in lane l as its children born before ``row`` start from it; returns the next child."""
    while c < c_end and birth[children[c]] < row:
        snap_nreg[children[c]] = nr[l]
        snap_beta0[children[c]] = buf[V.row_scal(n_in, L.BETA0) * V.LANES + l]
        ready[children[c]] = True
        c += 1
    return c


@V.inline
def _finish_field(n_in, l, n, lanes, upd_start, upd_sample, upd_w, mean_x, var_x, birth, child_start, children,
                  snap_nreg, snap_beta0, pvec, proj, vec, scal, nreg, ready, buf):
    """Lane l's field back into the store, with its means from _means; the lane is then free."""
    field, slot, child, nr = lanes[0], lanes[1], lanes[3], lanes[4]
    f = field[l]
    k = slot[l]
    # the children not snapshotted yet start from the field as it ends (all are born before row n)
    _snapshots(n_in, l, child[l], child_start[f + 1], n, birth, children, snap_nreg, snap_beta0, nr, ready, buf)
    V.store(n_in, k, l, buf, pvec, proj, scal)
    nreg[k] = nr[l]
    for i in range(n_in):
        vec[k, L.MEAN_X, i] = mean_x[f, i]
        vec[k, L.VAR_X, i] = var_x[f, i]
    # the activation of the last sample, as the sample-by-sample loop leaves it
    last = upd_start[f + 1] - 1
    scal[k, L.W] = upd_w[last] if last >= upd_start[f] and upd_sample[last] == n - 1 else 0.0
    field[l] = -1


@arithmetic.jit
def _means(dims, X, upd_start, upd_sample, upd_w, par):
    """The terms of ``update_means`` that do not depend on the targets.

    A field's forgetting weight sum_w * lambda of its first projection, and
    so its running means and variances of x, evolve the same way at every
    iteration.  For each update: x minus its new mean, sum_w * lambda and
    1 / (sum_w * lambda + w), as update_means computes them; for each field
    the final means and variances.
    """
    n_in = len(dims)
    n_ids = upd_start.shape[0] - 1
    tau = par[L.TAU_LAMBDA]
    lam_inf = par[L.FINAL_LAMBDA] * (1.0 - tau)
    n_upd = upd_sample.shape[0]
    xmz = np.empty((n_upd, n_in))
    swl = np.empty(n_upd)
    inv = np.empty(n_upd)
    mean_x = np.zeros((n_ids, n_in))
    var_x = np.zeros((n_ids, n_in))
    for f in range(n_ids):
        sum_w = 1e-10  # as init_rf leaves the first projection
        lam = par[L.INIT_LAMBDA]
        for e in range(upd_start[f], upd_start[f + 1]):
            x = X[upd_sample[e]]
            w = upd_w[e]
            s = sum_w * lam
            r = 1.0 / (s + w)
            for i in range(n_in):
                mean = (s * mean_x[f, i] + w * x[i]) * r
                mean_x[f, i] = mean
                xmz[e, i] = x[i] - mean
                var_x[f, i] = (s * var_x[f, i] + w * xmz[e, i] * xmz[e, i]) * r
            swl[e] = s
            inv[e] = r
            sum_w = s + w  # update_regression: sum_w * lambda + w
            lam = tau * lam + lam_inf
    return xmz, swl, inv, mean_x, var_x


def _activations(dims, Z, centres, metrics, trusted, init, par, cutoff) -> tuple:
    """For each row of Z, the trusted fields activated above ``cutoff`` (CSR).

    Like :func:`_structure`, the scan runs without reference counting and is
    resumed with longer lists when they fill up.
    """
    n = Z.shape[0]
    start = np.zeros(n + 1, dtype=np.int64)
    lists = (np.empty(16 * n + 16, dtype=np.int64), np.empty(16 * n + 16))
    row = 0
    while True:
        row = _scan_activations(dims, Z, centres, metrics, trusted, init, par, cutoff, row, start, *lists)
        if row == n:
            break
        lists = tuple(np.concatenate([a, np.empty_like(a)]) for a in lists)
    m = start[n]
    return start, lists[0][:m].copy(), lists[1][:m].copy()


@arithmetic.jit_no_refcount
def _scan_activations(dims, Z, centres, metrics, trusted, init, par, cutoff, row0, start, slots, ws):
    """The scan of :func:`_activations` from ``row0``; returns the first row not scanned."""
    n = Z.shape[0]
    n_in = len(dims)
    K_ = centres.shape[0]
    diag_only = par[L.DIAG_ONLY] != 0.0
    kernel = int(par[L.KERNEL])
    q_cut = arithmetic.q_limit(cutoff, kernel)
    m = start[row0]
    row = row0
    while row < n and m + K_ <= slots.shape[0]:
        z = Z[row]
        for k in range(K_):
            if not trusted[k]:
                continue
            if diag_only:
                q = arithmetic.diag_distance(n_in, z, centres, k, metrics, k)
            else:
                q = arithmetic.full_distance(n_in, z, centres, k, init, L.INIT_D)
            if q >= q_cut:
                continue
            w = arithmetic.activation(q, kernel)[0]
            if w <= cutoff:
                continue
            slots[m] = k
            ws[m] = w
            m += 1
        start[row + 1] = m
        row += 1
    return row


@arithmetic.jit
def _predict_cached(dims, Z, start, slots, ws, mat, pvec, proj, vec, scal, nreg, count, out):
    """Eq. (9) from cached activations, with the arithmetic of predict_rows.

    Each field's offset, slope and mean are first packed into one row of a
    small table, interleaved as they are read (the first columns of the
    field table of :func:`~lwprfq.lwpr._prediction.gather_trusted`): the queries visit fields in
    no order, and one or two cache lines per field instead of four or five
    made this loop 1.3x faster on Table II's models.
    """
    n_in = len(dims)
    slopes = prediction.local_slopes(pvec, proj, nreg, count, n_in)
    table = np.empty((count[L.N_RFS], 2 * n_in + 1))
    for k in range(count[L.N_RFS]):
        table[k, 0] = scal[k, L.BETA0]
        for i in range(n_in):
            table[k, 1 + 2 * i] = slopes[k, i]
            table[k, 2 + 2 * i] = vec[k, L.MEAN_X, i]
    for row in range(Z.shape[0]):
        z = Z[row]
        sum_w = 0.0
        sum_wy = 0.0
        for e in range(start[row], start[row + 1]):
            k = slots[e]
            w = ws[e]
            sum_w += w
            sum_wy += w * arithmetic.affine_prediction(n_in, z, k, table)
        out[row] = sum_wy / sum_w if sum_w > 0.0 else 0.0
