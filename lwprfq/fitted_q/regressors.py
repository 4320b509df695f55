"""Regressors for Fitted-Q, behind one small interface.

Fitted-Q needs, per action, a fresh regressor built by a *factory*
``factory(n_in) -> regressor`` with ``fit(X, y) -> self`` and
``predict(X) -> (n,)``; the on-line variant also calls ``update(x, y)``.
:class:`LWPRRegressor` is the paper's choice, configured by the protocol;
:class:`Tabular` is an exact lookup table for tests and finite problems.
Any scikit-learn regressor can be used through ``lambda n_in: Estimator()``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from ..lwpr import LWPR


@dataclass(frozen=True)
class LWPRRegressor:
    """Factory of LWPR models with the protocol's settings.

    ``d`` sets the initial metric ``D = d I`` on normalised inputs.  With
    ``update_D`` off (the paper's "constant D") the receptive fields never
    change shape; with it on ("learning D") the metric follows the penalised
    leave-one-out cost with weight ``penalty``, with IDBD learning rates
    (``meta``) as in the paper.  ``w_gen = 0.2`` and a diagonal metric are
    the paper's; everything else is the LWPR library's default unless given
    in ``options``.
    """

    d: float = 25.0
    update_D: bool = False
    penalty: float = 1e-6
    w_gen: float = 0.2
    meta: bool | None = None
    diag_only: bool = True
    options: dict = field(default_factory=dict)

    def __call__(self, n_in: int) -> LWPR:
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
