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

from .._validation import as_float_array, as_generator
from ..exceptions import not_fitted


def require_sklearn():
    """scikit-learn's ``ExtraTreesRegressor``, or an ImportError naming the extra to install."""
    try:
        from sklearn.ensemble import ExtraTreesRegressor
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise ImportError("tree-based Fitted-Q needs scikit-learn: pip install 'lwprfq[baselines]'") from err
    return ExtraTreesRegressor


class ExtraTrees:
    """Factory of :class:`PackedForest` regressors (extremely randomised trees).

    Parameters
    ----------
    n_estimators : int
        Trees per ensemble (M = 50 in Ernst et al.).
    min_samples_split : int
        n_min, the smallest node that is split (2: fully grown trees).
    max_features : int, float or None
        K, inputs tried at each split; None tries them all.
    random_state : int, numpy.random.Generator or None
        Each ensemble built by the factory draws its scikit-learn seed from
        this generator, so a Fitted-Q run is reproducible from one seed.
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
        self.roots_, self.depths_, self.nodes_, self.values_ = _pack(fitted.estimators_)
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
        return _predict(X32, self.roots_, self.depths_, self.nodes_, self.values_)


def _pack(trees):
    """All trees in one array of nodes laid out for a branch-free descent.

    Row ``k`` is (threshold, first child, feature) and ``values[k]`` the
    node's output; a node's two children are adjacent, so a step is
    ``node = child + (x[feature] > threshold)``.  A leaf is its own child
    with an infinite threshold: a descent that has arrived stays put, and
    every sample can take the tree's full depth in lock-step.
    """
    roots, depths, blocks, values = [], [], [], []
    offset = 0
    for est in trees:
        t = est.tree_
        block, value = _relayout(t.children_left, t.children_right, t.feature, t.threshold, t.value[:, 0, 0], offset)
        roots.append(offset)
        depths.append(t.max_depth)
        blocks.append(block)
        values.append(value)
        offset += t.node_count
    return (np.array(roots, dtype=np.int64), np.array(depths, dtype=np.int64), np.concatenate(blocks),
            np.concatenate(values))


@numba.njit(cache=True)
def _relayout(left, right, feature, threshold, value, offset):  # pragma: no cover - compiled
    """Breadth-first renumbering of one tree, children in adjacent slots."""
    n = left.shape[0]
    block = np.empty((n, 3))
    out_value = np.empty(n)
    queue = np.empty(n, dtype=np.int64)  # queue[new id] = old id
    queue[0] = 0
    free = 1
    for new in range(n):
        old = queue[new]
        out_value[new] = value[old]
        if left[old] < 0:
            block[new, 0] = np.inf
            block[new, 1] = new + offset
            block[new, 2] = 0
        else:
            block[new, 0] = threshold[old]
            block[new, 1] = free + offset
            block[new, 2] = feature[old]
            queue[free] = left[old]
            queue[free + 1] = right[old]
            free += 2
    return block, out_value


@numba.njit(cache=True, nogil=True)
def _predict(X, roots, depths, nodes, values):  # pragma: no cover - compiled
    """The mean of the trees' leaf values, summed tree by tree as scikit-learn does.

    Trees are the outer loop, so that one tree stays in cache while all
    samples descend it level by level; the descents are independent and
    branch-free, which lets the processor overlap their memory reads.
    """
    n = X.shape[0]
    out = np.zeros(n)
    at = np.empty(n, dtype=np.int64)
    for r in range(roots.shape[0]):
        at[:] = roots[r]
        for _ in range(depths[r]):
            for i in range(n):
                k = at[i]
                at[i] = int(nodes[k, 1]) + (X[i, int(nodes[k, 2])] > nodes[k, 0])
        for i in range(n):
            out[i] += values[at[i]]
    for i in range(n):
        out[i] /= roots.shape[0]
    return out
