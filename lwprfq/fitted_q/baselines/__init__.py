"""The methods the paper cites, run on the same data, seeds and criteria.

- :class:`ExtraTrees`: tree-based Fitted-Q (Ernst, Geurts & Wehenkel 2005),
  used as ``FittedQ(ExtraTrees(...), action_input=True)``; needs
  scikit-learn (a dependency of lwprfq).
- :class:`LSPI` with :class:`GaussianRBF` features (Lagoudakis & Parr 2003);
  numpy only.
- :class:`NFQ`: neural fitted Q iteration (Riedmiller 2005), a perceptron on
  (state, action) trained by Rprop, used as ``FittedQ(NFQ(...),
  action_input=True)``; numpy only.
"""

from .lspi import LSPI, GaussianRBF, box_features, pendulum_features
from .nfq import NFQ, Perceptron
from .trees import ExtraTrees, PackedForest, require_sklearn


def trees_available() -> bool:
    """Whether scikit-learn, which the tree baseline needs, can be imported.

    Examples
    --------
    >>> from lwprfq.fitted_q.baselines import trees_available
    >>> trees_available()    # scikit-learn is a dependency of lwprfq
    True
    """
    try:
        require_sklearn()
    except ImportError:
        return False
    return True


__all__ = ["NFQ", "ExtraTrees", "GaussianRBF", "LSPI", "PackedForest", "Perceptron", "box_features",
           "pendulum_features", "require_sklearn", "trees_available"]
