"""Locally Weighted Projection Regression.

- :class:`LWPR`, the estimator, and :class:`ReceptiveFields`, a read-only view of its fields;
- :data:`W_UPDATE`, the activation above which a sample updates a field;
- :mod:`.replay` and :mod:`.online`: the compiled paths that Fitted-Q drives (refitting
  constant-metric models to new targets; the on-line pass), each behind a small interface.
"""

from ._learning import W_UPDATE
from .model import LWPR, ReceptiveFields

__all__ = ["LWPR", "ReceptiveFields", "W_UPDATE"]
