"""Exceptions raised by lwprfq."""

from __future__ import annotations

import functools
import sys


class NotFittedError(ValueError, AttributeError):
    """A model was queried before it learnt anything.

    Subclasses both ``ValueError`` and ``AttributeError``, as scikit-learn's
    exception of the same name does, so that code written for scikit-learn
    estimators catches it.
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
