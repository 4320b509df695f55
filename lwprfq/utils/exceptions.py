"""Exceptions raised by lwprfq."""

from __future__ import annotations

import functools
import sys


class NotFittedError(ValueError, AttributeError):
    """A model was queried before it learnt anything.

    Subclasses both ``ValueError`` and ``AttributeError``, as scikit-learn's
    exception of the same name does, so that code written for scikit-learn
    estimators catches it.

    Examples
    --------
    >>> from lwprfq import LWPR, NotFittedError
    >>> try:
    ...     LWPR(2).predict([[0.0, 0.0]])
    ... except NotFittedError as err:
    ...     print(isinstance(err, ValueError), err)
    True This LWPR instance has seen no data yet; call update, partial_fit or fit first
    """


class QRangeWarning(UserWarning):
    """Fitted-Q's values left the range that its rewards and discount allow: the iteration diverges.

    With rewards in [r_min, r_max] and discount gamma every return lies in
    [r_min, r_max] / (1 - gamma) (see :func:`lwprfq.fitted_q.iteration.q_bounds`);
    a fitted Q far outside it (by more than the range's width,
    :data:`lwprfq.fitted_q.iteration.Q_RANGE_MARGIN`) extrapolates, or feeds its own errors back.
    Silence it with ``warnings.simplefilter("ignore", QRangeWarning)``.
    """


@functools.lru_cache(maxsize=None)
def _with_sklearn(sklearn_error: type) -> type:
    return type("NotFittedError", (NotFittedError, sklearn_error), {"__module__": __name__})


def not_fitted(message: str) -> NotFittedError:
    """The error to raise for an unfitted model.

    When scikit-learn is loaded the error also derives from its
    ``NotFittedError``, so that its tools recognise it; scikit-learn is never
    imported for this.
    """
    sk = sys.modules.get("sklearn.exceptions")
    if sk is None:
        return NotFittedError(message)
    return _with_sklearn(sk.NotFittedError)(message)
