"""The D-initialisation heuristic proposed in section VI of the paper.

"This heuristic would be based on the mean distance between each pairs of
successive states of the training transitions set ... the size of each new
receptive field could be initialized to a slightly larger area than the mean
area covered between two successive states of which one of them is close to
the center of the new receptive field.  When D is updated ... for each next
iteration, the size of each new receptive field could be initialized with the
one of the nearest receptive field in the model of the previous iteration."

All metrics here are diagonal and live in the normalised input space that
Fitted-Q gives its regressors.  A field "covers" a step of length ``s`` along
dimension j when its activation at distance ``factor * s`` is ``w_gen`` --
the activation below which LWPR creates a new field -- which gives
``D_jj = -2 ln(w_gen) / (factor * s)**2``.  ``factor`` (how much "slightly
larger") is not given by the paper.
"""

from __future__ import annotations

import numpy as np

from .transitions import Transitions

__all__ = ["SectionVI", "global_init_D", "local_init_D", "metric_for_step", "nearest_field_init_D",
           "normalised_steps"]


def normalised_steps(T: Transitions, mean, scale) -> np.ndarray:
    """``|s' - s|`` per dimension, in normalised units, of the non-terminal transitions.

    Examples
    --------
    >>> from lwprfq import Transitions
    >>> from lwprfq.fitted_q.heuristics import normalised_steps
    >>> T = Transitions([[0.0, 0.0], [1.0, 0.0]], [0, 0], [0.0, 0.0], [[0.5, 0.2], [9.0, 9.0]], [False, True])
    >>> normalised_steps(T, mean=[0.0, 0.0], scale=[0.5, 0.1]).tolist()    # the terminal row is left out
    [[1.0, 2.0]]
    """
    keep = ~T.terminal
    return np.abs((T.next_states[keep] - T.states[keep]) / np.asarray(scale))


def metric_for_step(step, factor: float = 1.5, w_gen: float = 0.2) -> np.ndarray:
    """Diagonal metric whose activation is ``w_gen`` at ``factor * step``.

    Examples
    --------
    A field with this metric activates a state ``factor * step`` away from its
    centre at exactly ``w_gen`` (Gaussian kernel, ``exp(-q / 2)``):

    >>> import numpy as np
    >>> from lwprfq.fitted_q.heuristics import metric_for_step
    >>> D = metric_for_step([0.1, 0.2])
    >>> D.round(2).tolist()
    [143.06, 35.77]
    >>> float(np.exp(-0.5 * D[0] * (1.5 * 0.1) ** 2).round(6))
    0.2
    """
    if factor <= 0 or not 0 < w_gen < 1:
        raise ValueError(f"need factor > 0 and 0 < w_gen < 1, got {factor} and {w_gen}")
    step = np.maximum(np.asarray(step, dtype=np.float64), 1e-12)
    return -2.0 * np.log(w_gen) / (factor * step) ** 2


def global_init_D(T: Transitions, mean, scale, factor: float = 1.5, w_gen: float = 0.2) -> np.ndarray:
    """One diagonal metric for the run, from the mean step of all transitions.

    Examples
    --------
    >>> import numpy as np
    >>> from lwprfq import MountainCar, random_trajectories
    >>> from lwprfq.fitted_q.heuristics import global_init_D
    >>> data = random_trajectories(MountainCar(), 10, 100, rng=np.random.default_rng(0))
    >>> global_init_D(data, *data.standardisation()).shape    # one metric per input: position and velocity
    (2,)
    """
    return metric_for_step(normalised_steps(T, mean, scale).mean(axis=0), factor, w_gen)


def local_init_D(T: Transitions, mean, scale, factor: float = 1.5, w_gen: float = 0.2, k: int = 10) -> np.ndarray:
    """Per training state, a metric from the mean step of its ``k`` nearest transitions.

    Row i is the initial metric of a field created by transition i (whose
    state is the new field's centre): "the mean area covered between two
    successive states of which one of them is close to the center".

    Examples
    --------
    A metric for every training state, each from the steps around it (here
    the pendulum's random episodes):

    >>> import numpy as np
    >>> from lwprfq import InvertedPendulum, Transitions, random_trajectories
    >>> from lwprfq.fitted_q.heuristics import local_init_D
    >>> data: Transitions = random_trajectories(InvertedPendulum(), 20, 3000, rng=np.random.default_rng(0))
    >>> rows = local_init_D(data, *data.standardisation(), k=5)
    >>> rows.shape == (len(data), 2), bool(rows.min() > 0)
    (True, True)
    """
    from scipy.spatial import cKDTree

    keep = ~T.terminal
    S = (T.states - np.asarray(mean)) / np.asarray(scale)
    steps = normalised_steps(T, mean, scale)
    tree = cKDTree(S[keep])
    k = min(k, int(keep.sum()))
    _, idx = tree.query(S, k=k)
    idx = np.asarray(idx).reshape(len(S), k)
    return metric_for_step(steps[idx].mean(axis=1), factor, w_gen)


def nearest_field_init_D(model, X: np.ndarray) -> np.ndarray:
    """Per row of X, the diagonal metric of the nearest receptive field of ``model``.

    Nearest by Euclidean distance in the model's (normalised) input space.

    Examples
    --------
    >>> import numpy as np
    >>> from lwprfq import LWPR
    >>> from lwprfq.fitted_q.heuristics import nearest_field_init_D
    >>> X = np.linspace(-1, 1, 200)[:, None]
    >>> model = LWPR(init_D=50.0).fit(X, np.sin(3 * X[:, 0]))
    >>> nearest_field_init_D(model, [[0.0], [0.5]]).round(1).tolist()    # D is not learnt here: the initial 50
    [[50.0], [50.0]]
    """
    from scipy.spatial import cKDTree

    rfs = model.receptive_fields()
    if len(rfs) == 0:
        raise ValueError("the previous model has no receptive fields")
    centres = rfs.center / rfs.norm_in
    _, nearest = cKDTree(centres).query(np.asarray(X, dtype=np.float64) / rfs.norm_in)
    return np.diagonal(rfs.D, axis1=1, axis2=2)[nearest] * rfs.norm_in**2


class SectionVI:
    """The heuristic as a ``FittedQ(init_D_rows=...)`` callable.

    Parameters
    ----------
    transitions : Transitions
        The training set (the metrics are computed from its steps, in the
        normalisation FittedQ uses: the states' mean and deviation).
    mode : {"global", "local"}, default="local"
        One metric from the mean step of all transitions, or one per new
        field from the steps near its centre.
    nearest_after_first : bool, default=False
        From the second iteration on, give a new field the metric of the
        nearest field of the previous iteration's model (for learnt D).
    factor, w_gen, k : see :func:`metric_for_step` and :func:`local_init_D`; defaults 1.5, 0.2 and 10

    Examples
    --------
    Constant-D Fitted-Q on mountain car with each new field's metric from the
    steps around its centre:

    >>> import numpy as np
    >>> from lwprfq import FittedQ, LWPRRegressor, MountainCar, random_trajectories
    >>> from lwprfq.fitted_q.heuristics import SectionVI
    >>> data = random_trajectories(MountainCar(), 10, 100, rng=np.random.default_rng(0))
    >>> fq = FittedQ(LWPRRegressor(), init_D_rows=SectionVI(data), max_iterations=5).fit(data)
    >>> fq.n_iterations_, len(fq.models_)
    (5, 3)
    """

    def __init__(self, transitions: Transitions, mode: str = "local", nearest_after_first: bool = False,
                 factor: float = 1.5, w_gen: float = 0.2, k: int = 10):
        if mode not in ("global", "local"):
            raise ValueError(f"mode must be 'global' or 'local', got {mode!r}")
        mean, scale = transitions.standardisation()
        if mode == "global":
            rows = np.broadcast_to(global_init_D(transitions, mean, scale, factor, w_gen), transitions.states.shape)
        else:
            rows = local_init_D(transitions, mean, scale, factor, w_gen, k)
        self.rows = np.ascontiguousarray(rows)
        self.actions = transitions.actions
        self.nearest_after_first = nearest_after_first

    def __call__(self, iteration, action, X, previous_model):
        if self.nearest_after_first and previous_model is not None:
            return nearest_field_init_D(previous_model, X)
        return self.rows[self.actions == action]
