"""Packed storage of the receptive fields of one LWPR output.

The compiled kernels receive a handful of large arrays rather than one array
per statistic: numba's dispatcher spends about 0.1 us unboxing each argument,
and a single ``LWPR.update`` call must stay within a few microseconds.  Each
array holds several named fields along its second axis; the integer constants
below name them, so that kernel code reads ``mat[k, D]`` for "the distance
metric of receptive field k".

Shapes, for capacity K, input dimension N and at most R = N projections:

``mat``   (K, 5, N, N)  D, M, ALPHA, LOG_ALPHA, META_H; (K, 5, 1, N) when diagonal
``pvec``  (K, 4, R, N)  U, P, SXY, SXX
``proj``  (K, 10, R)    BETA, SS2, SSY, H, RR, SUM_W, SUM_ECV2, N_DATA, LAM, S
``vec``   (K, 3, N)     C, MEAN_X, VAR_X
``scal``  (K, 5)        BETA0, SUM_E2, SSP, W, TRUST
``nreg``  (K,)          number of PLS projections in use
``count`` (2,)          number of receptive fields, number pruned so far

With ``diag_only`` the metric arrays hold only their diagonals, entry (i, i)
at ``mat[k, f, 0, i]``: with 10 inputs the diagonals of a field's five
metrics then fill 7 cache lines instead of 50, and ``bench cross10d`` learnt
1.37x faster than with full matrices of which it read the diagonals (the
same results bit for bit).
Kernels that serve both layouts find the row of entry (i, i) with
``_arithmetic.diag_row``.
"""

from __future__ import annotations

import operator

import numpy as np

# mat: per-RF N x N matrices
D, M, ALPHA, LOG_ALPHA, META_H = range(5)
N_MAT = 5
# pvec: per-projection vectors of length N
U, P, SXY, SXX = range(4)
N_PVEC = 4
# proj: per-projection scalars
BETA, SS2, SSY, H, RR, SUM_W, SUM_ECV2, N_DATA, LAM, S = range(10)
N_PROJ = 10
# vec: per-RF vectors of length N
C, MEAN_X, VAR_X = range(3)
N_VEC = 3
# scal: per-RF scalars
BETA0, SUM_E2, SSP, W, TRUST = range(5)
N_SCAL = 5
# count
N_RFS, N_PRUNED = range(2)

# par: model parameters handed to the kernels as one float array
(
    W_GEN,
    W_PRUNE,
    PENALTY,
    INIT_LAMBDA,
    FINAL_LAMBDA,
    TAU_LAMBDA,
    ADD_THRESHOLD,
    INIT_S2,
    META_RATE,
    UPDATE_D,
    META,
    DIAG_ONLY,
    KERNEL,
) = range(13)
N_PAR = 13
GAUSSIAN, BISQUARE = 0, 1

# init: the metric a new receptive field starts from when it copies none
INIT_D, INIT_M, INIT_ALPHA = range(3)
N_INIT = 3


class RFStore:
    """The receptive fields of one output, in growable packed arrays."""

    FIELDS = ("mat", "pvec", "proj", "vec", "scal", "nreg", "count")

    def __init__(self, n_in: int, capacity: int = 16, diagonal: bool = False):
        n = n_in
        self.mat = np.zeros((capacity, N_MAT, 1 if diagonal else n, n))
        self.pvec = np.zeros((capacity, N_PVEC, n, n))
        self.proj = np.zeros((capacity, N_PROJ, n))
        self.vec = np.zeros((capacity, N_VEC, n))
        self.scal = np.zeros((capacity, N_SCAL))
        self.nreg = np.zeros(capacity, dtype=np.int64)
        self.count = np.zeros(2, dtype=np.int64)
        self.repack()

    def repack(self) -> None:
        """Take the arrays as they are now into :meth:`arrays`, after they were replaced (and drop :attr:`cache`).

        Every (re)allocation ends here, so a caller holding the tuple that
        ``arrays()`` returned can tell by identity whether it is still current.
        """
        self._arrays = _ARRAYS(self)
        #: what a model derives from these fields for its predictions (the trusted fields gathered, their
        #: derivative maps), each entry ``(key, value)`` with the model's state as its key
        self.cache = {}

    @property
    def n_rfs(self) -> int:
        return int(self.count[N_RFS])

    @property
    def capacity(self) -> int:
        return self.nreg.shape[0]

    def arrays(self) -> tuple:
        """The arrays in the order the kernels take them.

        The same tuple object until the store is reallocated (``reserve``
        growing it), so ``arrays() is old`` tells whether ``old`` is current.
        """
        return self._arrays

    def reserve(self, n_free: int) -> None:
        """Make room for at least ``n_free`` more receptive fields."""
        need = self.n_rfs + n_free
        if need <= self.capacity:
            return
        new_cap = max(need, 2 * self.capacity)
        for f in self.FIELDS[:-1]:
            old = getattr(self, f)
            new = np.zeros((new_cap,) + old.shape[1:], dtype=old.dtype)
            new[: self.capacity] = old
            setattr(self, f, new)
        self.repack()

    def copy(self) -> "RFStore":
        new = RFStore.__new__(RFStore)
        for f in self.FIELDS:
            setattr(new, f, getattr(self, f).copy())
        new.repack()
        return new

    def __getstate__(self):
        # Pickle only the fields in use: capacity is an implementation detail.
        k = self.n_rfs
        state = {f: getattr(self, f)[:k].copy() for f in self.FIELDS[:-1]}
        state["count"] = self.count.copy()
        return state

    def __setstate__(self, state):
        for f in self.FIELDS:
            setattr(self, f, np.ascontiguousarray(state[f]))
        self.repack()
        self.reserve(1)

    def equals(self, other: "RFStore") -> bool:
        """Exact equality of the receptive fields in use."""
        k = self.n_rfs
        if k != other.n_rfs or self.count[N_PRUNED] != other.count[N_PRUNED]:
            return False
        return all(
            np.array_equal(getattr(self, f)[:k], getattr(other, f)[:k])
            for f in self.FIELDS[:-1]
        )


_ARRAYS = operator.attrgetter(*RFStore.FIELDS)
