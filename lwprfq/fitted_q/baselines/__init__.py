"""The methods the paper cites, run on the same data, seeds and criteria.

- :class:`ExtraTrees`: tree-based Fitted-Q (Ernst, Geurts & Wehenkel 2005),
  used as ``FittedQ(ExtraTrees(...), action_input=True)``; needs
  scikit-learn (a dependency of lwprfq).
- :class:`LSPI` with :class:`GaussianRBF` features (Lagoudakis & Parr 2003);
  numpy only.
"""

from .lspi import LSPI, GaussianRBF, box_features, pendulum_features
from .trees import ExtraTrees, PackedForest, require_sklearn


def trees_available() -> bool:
    """Whether scikit-learn, which the tree baseline needs, can be imported."""
    try:
        require_sklearn()
    except ImportError:
        return False
    return True


__all__ = ["ExtraTrees", "GaussianRBF", "LSPI", "PackedForest", "box_features", "pendulum_features",
           "require_sklearn", "trees_available"]
