"""Tree-based Fitted-Q (Ernst, Geurts & Wehenkel 2005, reference [7]).

:class:`ExtraTrees` is a factory of extremely randomised tree ensembles
(scikit-learn's ``ExtraTreesRegressor``) for :class:`~lwprfq.FittedQ` with
``action_input=True``: one ensemble on (state, action) pairs, the action
given as an input as in that paper.  Its defaults are the paper's: 50
trees, all inputs tried at each split (K = n), at least 2 samples to split.

Fitting is scikit-learn's.  Prediction is ours: the fitted trees are packed
into flat arrays and traversed by one compiled loop, which returns exactly
what ``ExtraTreesRegressor.predict`` returns (tested) but costs microseconds
per call instead of milliseconds -- a greedy policy is queried once per
simulated step, thousands of times per evaluation.
"""

from __future__ import annotations

import numba
import numpy as np

from ...utils.exceptions import not_fitted
from ...utils.validation import as_float_array, as_generator

__all__ = ["ExtraTrees", "PackedForest", "require_sklearn"]


def require_sklearn():
    """scikit-learn's ``ExtraTreesRegressor``, or an ImportError naming the extra to install.

    Examples
    --------
    >>> from lwprfq.fitted_q.baselines import require_sklearn
    >>> require_sklearn().__name__
    'ExtraTreesRegressor'
    """
    try:
        from sklearn.ensemble import ExtraTreesRegressor
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise ImportError("tree-based Fitted-Q needs scikit-learn: pip install scikit-learn (a dependency of lwprfq, "
                          "missing only from an install without its dependencies)") from err
    return ExtraTreesRegressor


class ExtraTrees:
    """Factory of :class:`PackedForest` regressors (extremely randomised trees).

    Parameters
    ----------
    n_estimators : int, default=50
        Trees per ensemble (M = 50 in Ernst et al.).
    min_samples_split : int, default=2
        n_min, the smallest node that is split (2: fully grown trees).
    max_features : int, float or None, default=None
        K, inputs tried at each split; None tries them all.
    random_state : int, numpy.random.Generator or None, default=None
        Each ensemble built by the factory draws its scikit-learn seed from
        this generator, so a Fitted-Q run is reproducible from one seed.

    Examples
    --------
    Tree-based Fitted-Q (Ernst et al. 2005) on random mountain-car trajectories:

    >>> import numpy as np
    >>> from lwprfq import FittedQ, MountainCar, random_trajectories
    >>> from lwprfq.fitted_q.baselines import ExtraTrees
    >>> data = random_trajectories(MountainCar(), 20, 100, rng=np.random.default_rng(0))
    >>> fq = FittedQ(ExtraTrees(n_estimators=10, random_state=0), action_input=True, max_iterations=5).fit(data)
    >>> fq.q_values(data.states[:2]).shape, type(fq.models_[0]).__name__
    ((2, 3), 'PackedForest')
    """

    def __init__(self, n_estimators=50, min_samples_split=2, max_features=None, random_state=None):
        self.n_estimators = n_estimators
        self.min_samples_split = min_samples_split
        self.max_features = max_features
        self.random_state = random_state
        self._rng = as_generator(random_state)

    def __call__(self, n_in: int) -> "PackedForest":
        estimator = require_sklearn()(
            n_estimators=self.n_estimators,
            min_samples_split=self.min_samples_split,
            max_features=self.max_features,
            random_state=int(self._rng.integers(2**31 - 1)),
            n_jobs=1,  # parallelism belongs to the experiment runner
        )
        return PackedForest(estimator, n_in)

    def __repr__(self) -> str:
        return (f"ExtraTrees(n_estimators={self.n_estimators}, min_samples_split={self.min_samples_split}, "
                f"max_features={self.max_features})")


class PackedForest:
    """A scikit-learn tree ensemble whose prediction runs compiled.

    ``fit(X, y)`` fits a clone of the wrapped (unfitted) estimator and packs
    its trees; the fitted scikit-learn forest is then dropped -- the packed
    arrays are all prediction needs, and a fully grown forest on 10^5
    samples is large.

    Examples
    --------
    The same predictions as scikit-learn's, from the packed trees:

    >>> import numpy as np
    >>> from sklearn.ensemble import ExtraTreesRegressor
    >>> from lwprfq.fitted_q.baselines import PackedForest
    >>> rng = np.random.default_rng(0)
    >>> X, y = rng.uniform(-1, 1, (300, 2)), rng.normal(size=300)
    >>> ours = PackedForest(ExtraTreesRegressor(n_estimators=5, random_state=0), 2).fit(X, y)
    >>> theirs = ExtraTreesRegressor(n_estimators=5, random_state=0).fit(X, y)
    >>> bool(np.array_equal(ours.predict(X), theirs.predict(X)))
    True
    """

    def __init__(self, estimator, n_in: int):
        self.estimator = estimator
        self.n_in = n_in

    def fit(self, X, y) -> "PackedForest":
        from sklearn.base import clone

        X = as_float_array(X, "X", 2)
        y = as_float_array(y, "y", 1)
        if X.shape[1] != self.n_in or X.shape[0] != y.shape[0]:
            raise ValueError(f"X must have shape (n, {self.n_in}) and y (n,), got {X.shape} and {y.shape}")
        fitted = clone(self.estimator).fit(X, y)
        self.roots_, self.nodes_, self.values_, self.shift_ = _pack(fitted.estimators_, self.n_in)
        self.n_nodes_ = self.nodes_.shape[0]
        return self

    def predict(self, X) -> np.ndarray:
        if not hasattr(self, "roots_"):
            raise not_fitted("This PackedForest has not been fitted yet; call fit first")
        X = as_float_array(X, "X", 2)
        if X.shape[1] != self.n_in:
            raise ValueError(f"X must have {self.n_in} columns, got {X.shape[1]}")
        # scikit-learn compares float32 inputs with float64 thresholds
        X32 = np.ascontiguousarray(X, dtype=np.float32)
        return _predict(X32, self.roots_, self.nodes_, self.values_, self.shift_)


def _node_dtype(n_nodes: int, n_in: int):
    """A node in 8 bytes when its child and feature fit in 32 bits, else 16."""
    shift = max(1, int(n_in - 1).bit_length())
    fits = (n_nodes << shift) < 2**31
    return np.dtype([("threshold", np.float32), ("link", np.int32 if fits else np.int64)]), shift


def _pack(trees, n_in: int):
    """All trees in one array of nodes laid out for a branch-free descent.

    ``nodes[k]`` is (threshold, link): ``link >> shift`` is the first child
    and ``link & (2**shift - 1)`` the feature; ``values[k]`` is the node's
    output.  A node's two children are adjacent, so a step is
    ``node = child + (x[feature] > threshold)``.  A leaf is its own child
    with an infinite threshold, so a descent that has arrived stays put.

    The thresholds are scikit-learn's float64 ones rounded down to float32:
    for a float32 input x and a float64 threshold t, ``x > t`` holds exactly
    when x exceeds the largest float32 not above t, so the descent is
    unchanged and a node takes 8 bytes instead of 24 (the forest's memory
    traffic is what a prediction costs).
    """
    trees = [est.tree_ for est in trees]
    sizes = np.array([t.node_count for t in trees], dtype=np.int64)
    roots = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    dtype, shift = _node_dtype(int(sizes.sum()), n_in)
    nodes = np.empty(int(sizes.sum()), dtype=dtype)
    values = np.empty(int(sizes.sum()))
    for t, offset, size in zip(trees, roots, sizes):
        _relayout(t.children_left, t.children_right, t.feature, t.threshold, t.value[:, 0, 0], offset, shift,
                  nodes[offset:offset + size], values[offset:offset + size])
    return roots, nodes, values, shift


@numba.njit(cache=True)
def _relayout(left, right, feature, threshold, value, offset, shift, nodes, out_value):  # pragma: no cover - compiled
    """Breadth-first renumbering of one tree into ``nodes``, children in adjacent slots."""
    n = left.shape[0]
    queue = np.empty(n, dtype=np.int64)  # queue[new id] = old id
    queue[0] = 0
    free = 1
    for new in range(n):
        old = queue[new]
        out_value[new] = value[old]
        if left[old] < 0:
            nodes[new].threshold = np.inf
            nodes[new].link = (new + offset) << shift
        else:
            t32 = np.float32(threshold[old])
            if t32 > threshold[old]:  # rounded up: take the float32 below
                t32 = np.nextafter(t32, np.float32(-np.inf))
            nodes[new].threshold = t32
            nodes[new].link = ((free + offset) << shift) | feature[old]
            queue[free] = left[old]
            queue[free + 1] = right[old]
            free += 2


# Levels between removals of the descents that reached a leaf: 4 rather than 2 for batches
# of SMALL_BATCH rows or more, where the removal pass costs about as much as a level and a
# fully grown tree's leaves lie deep (1.1 to 1.2x from 300 rows up on Table I, Table II and
# mountain-car forests).  A few rows (one state's actions) ran 0.64 to 0.75x with 4, so
# they keep 2.  The sums are the same either way.
COMPACT_EVERY = 4
SMALL_BATCH = 32


@numba.njit(cache=True, nogil=True)
def _predict(X, roots, nodes, values, shift):  # pragma: no cover - compiled
    """The mean of the trees' leaf values, summed tree by tree as scikit-learn does.

    Trees are the outer loop, so that one tree stays in cache while the
    samples descend it; the descents are independent and branch-free, which
    lets the processor overlap their memory reads.  Every few levels
    (COMPACT_EVERY, or 2 for a small batch) the descents that reached a
    leaf leave the batch: a fully grown tree is about twice as deep as its
    average leaf.
    """
    n = X.shape[0]
    mask = (1 << shift) - 1
    every = COMPACT_EVERY if n >= SMALL_BATCH else 2
    out = np.zeros(n)
    at = np.empty(n, dtype=np.int64)
    row = np.empty(n, dtype=np.int64)
    for r in range(roots.shape[0]):
        for i in range(n):
            at[i] = roots[r]
            row[i] = i
        m = n
        while m > 0:
            for _ in range(every):
                for j in range(m):
                    node = nodes[at[j]]
                    link = node.link
                    at[j] = (link >> shift) + (X[row[j], link & mask] > node.threshold)
            kept = 0
            for j in range(m):
                k = at[j]
                if nodes[k].threshold == np.inf:
                    out[row[j]] += values[k]
                else:
                    at[kept] = k
                    row[kept] = row[j]
                    kept += 1
            m = kept
    for i in range(n):
        out[i] /= roots.shape[0]
    return out
