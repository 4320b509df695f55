"""lwprfq: Fitted-Q iteration with Locally Weighted Projection Regression.

A reference implementation of "A Non-Parametric Approach to Approximate
Dynamic Programming": LWPR, the benchmark environments, Fitted-Q in its
three variants, the paper's evaluation criteria and its experiments.
"""

from .exceptions import NotFittedError
from .lwpr import LWPR, ReceptiveFields

__version__ = "0.1.0"

__all__ = ["LWPR", "NotFittedError", "ReceptiveFields", "__version__"]
