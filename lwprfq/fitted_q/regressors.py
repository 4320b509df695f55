"""Regressors for Fitted-Q, behind one small interface.

Fitted-Q needs, per action, a fresh regressor built by a *factory*
``factory(n_in) -> regressor`` with ``fit(X, y) -> self`` and
``predict(X) -> (n,)``; the on-line variant also calls ``update(x, y)``.
:class:`LWPRRegressor` is the paper's choice, configured by the protocol;
:class:`Tabular` is an exact lookup table for tests and finite problems.
Any scikit-learn regressor can be used through ``lambda n_in: Estimator()``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

import numpy as np

from ..lwpr import LWPR
from .heuristics import SectionVI, global_init_D

__all__ = ["LWPRRegressor", "Tabular"]

#: the word for ``d`` that sizes the fields by section VI's heuristic
HEURISTIC = "heuristic"


@dataclass(frozen=True)
class LWPRRegressor:
    """Factory of LWPR models with the protocol's settings.

    ``d`` sets the initial metric ``D = d I`` on normalised inputs (LWPR's
    ``init_D``: a field's activation falls to ``w_gen`` at a distance of
    ``sqrt(-2 ln(w_gen) / d)`` standard deviations of the training states).  With
    ``update_D`` off (the paper's "constant D") the receptive fields never
    change shape; with it on ("learning D") the metric follows the penalised
    leave-one-out cost with weight ``penalty``, with IDBD learning rates
    (``meta``) as in the paper.  ``w_gen = 0.2`` and a diagonal metric are
    the paper's; everything else is the LWPR library's default unless given
    in ``options``.

    ``d="heuristic"`` sizes the fields from the training transitions, by the
    rule section VI of the paper proposes (:mod:`lwprfq.fitted_q.heuristics`):
    [paper] each new field "slightly larger ... than the mean area covered
    between two successive states of which one of them is close to the
    center", and with ``update_D`` each later iteration's new fields "the
    one of the nearest receptive field in the model of the previous
    iteration"; [choice] a field covers a step s along input j when its
    activation at ``factor * s`` is ``w_gen``, so D_jj = -2 ln(w_gen) /
    (factor s_j)^2, s_j the mean step of the 10 transitions nearest the
    field's centre.  "Slightly larger" is ``factor``, 1.5 by default
    [choice]: on the paper's pendulum that is the best factor, on mountain
    car 6 is (notebook 04).  :class:`FittedQ` and :class:`OnlineFittedQ`
    resolve it when they fit (:meth:`for_transitions`; the on-line variant
    takes the global metric, one D from the mean step of all transitions).

    Examples
    --------
    >>> import numpy as np
    >>> from lwprfq import FittedQ, InvertedPendulum, LWPRRegressor, random_trajectories
    >>> data = random_trajectories(InvertedPendulum(), 50, 3000, rng=np.random.default_rng(0))
    >>> fq = FittedQ(LWPRRegressor(d="heuristic"), max_iterations=10).fit(data)
    >>> resolved, _ = LWPRRegressor(d="heuristic").for_transitions(data)
    >>> np.round(resolved.d, 1)      # the global metric: D per input, normalised units
    array([16.9, 13.5])
    """

    d: float | str = 25.0
    update_D: bool = False
    penalty: float = 1e-6
    w_gen: float = 0.2
    meta: bool | None = None
    diag_only: bool = True
    options: dict = field(default_factory=dict)
    factor: float = 1.5  #: with ``d="heuristic"``: how much larger than the mean step a field is

    def __post_init__(self):
        if isinstance(self.d, str) and self.d != HEURISTIC:
            raise ValueError(f"d must be a number or {HEURISTIC!r} (section VI's rule), got {self.d!r}")
        if not isinstance(self.options, dict):
            raise TypeError(f"options must be a dict of LWPR parameters, got {type(self.options).__name__}")
        own = {"init_D": "d", "update_D": "update_D", "penalty": "penalty", "w_gen": "w_gen", "meta": "meta",
               "diag_only": "diag_only", "n_in": "the factory's argument", "n_out": "1 (one model per action)"}
        clash = sorted(set(self.options) & set(own))
        if clash:
            said = "; ".join(f"{k} is set by {own[k]}" for k in clash)
            raise ValueError(f"options={self.options!r} sets what LWPRRegressor's own arguments set ({said}): "
                             f"give those as LWPRRegressor(d=..., update_D=..., ...) instead")
        valid = set(LWPR().get_params())
        unknown = sorted(set(self.options) - valid)
        if unknown:
            raise ValueError(f"options {unknown} are not LWPR parameters; valid: {', '.join(sorted(valid - set(own)))}")

    def for_transitions(self, transitions, online: bool = False):
        """``(factory, init_D_rows)`` for fitting on ``transitions``: this one and None, unless ``d="heuristic"``.

        Then the factory has ``d`` set to the global metric (a vector: one D
        per input) and, for the batch variants, ``init_D_rows`` is section
        VI's per-field rule (:class:`~lwprfq.fitted_q.heuristics.SectionVI`).
        """
        if not (isinstance(self.d, str) and self.d == HEURISTIC):
            return self, None
        mean, scale = transitions.standardisation()
        metric = global_init_D(transitions, mean, scale, self.factor, self.w_gen)
        resolved = replace(self, d=np.asarray(metric))
        if online:
            return resolved, None
        return resolved, SectionVI(transitions, "local", nearest_after_first=self.update_D, factor=self.factor,
                                   w_gen=self.w_gen)

    def __call__(self, n_in: int) -> LWPR:
        if isinstance(self.d, str):
            raise ValueError(f"LWPRRegressor(d={self.d!r}) sizes its fields from the training transitions, which "
                             "a factory called with n_in alone does not have: FittedQ and OnlineFittedQ resolve it "
                             "when they fit (for_transitions); alone, give d a number")
        meta = self.update_D if self.meta is None else self.meta
        return LWPR(
            n_in,
            1,
            init_D=self.d,
            update_D=self.update_D,
            penalty=self.penalty,
            w_gen=self.w_gen,
            meta=meta,
            diag_only=self.diag_only,
            **self.options,
        )

    def describe(self) -> dict:
        return asdict(self)


class Tabular:
    """Exact regression on a finite input set: the mean target of each input.

    Inputs never seen predict ``default``.  ``update`` keeps running means,
    so the on-line variant works too.

    Examples
    --------
    >>> from lwprfq import Tabular
    >>> Tabular().fit([[0.0], [0.0], [1.0]], [1.0, 3.0, 5.0]).predict([[0.0], [1.0], [2.0]])
    array([2., 5., 0.])
    """

    def __init__(self, default: float = 0.0):
        self.default = default
        self.table_: dict[bytes, list[float]] = {}

    def fit(self, X, y) -> "Tabular":
        self.table_ = {}
        for x, t in zip(np.asarray(X, dtype=np.float64), np.asarray(y, dtype=np.float64)):
            self.update(x, t)
        return self

    def update(self, x, y) -> float:
        key = np.asarray(x, dtype=np.float64).tobytes()
        total, count = self.table_.get(key, (0.0, 0))
        self.table_[key] = (total + float(y), count + 1)
        return (total + float(y)) / (count + 1)

    def predict(self, X) -> np.ndarray:
        out = []
        for x in np.asarray(X, dtype=np.float64):
            total, count = self.table_.get(x.tobytes(), (None, 0))
            out.append(self.default if count == 0 else total / count)
        return np.array(out)

    def __call__(self, n_in: int) -> "Tabular":
        """A ``Tabular`` is its own factory."""
        return Tabular(self.default)
