"""Fitted-Q iteration (section II.B) and its on-line variant (section IV).

Both learn one regressor per discrete action on the state alone, from a
fixed set of :class:`~lwprfq.fitted_q.transitions.Transitions`, with inputs
normalised by the training states' mean and standard deviation.
"""

from __future__ import annotations

import functools
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..lwpr import LWPR
from ..utils.exceptions import NotFittedError, QRangeWarning, not_fitted
from ..utils.validation import check_number
from .regressors import LWPRRegressor
from .transitions import Transitions

__all__ = ["FittedQ", "Iteration", "OnlineFittedQ", "QLearner", "Q_RANGE_MARGIN", "greedy_values", "q_bounds"]


@dataclass
class Iteration:
    """What happened in one iteration (one pass, for the on-line variant): an entry of ``history_``.

    Examples
    --------
    >>> import numpy as np
    >>> from lwprfq import FittedQ, MountainCar, random_trajectories
    >>> data = random_trajectories(MountainCar(), 10, 100, rng=np.random.default_rng(0))
    >>> fq = FittedQ(max_iterations=3).fit(data)
    >>> last = fq.history_[-1]
    >>> last.iteration, len(last.n_rfs), last.delta > 0
    (3, 3, True)
    """

    iteration: int
    delta: float  #: sup-norm change of Q on the training inputs
    n_rfs: tuple  #: receptive fields per action (empty for other regressors)
    seconds: float  #: wall time of the iteration, callback excluded
    measured: dict = field(default_factory=dict)  #: what the callback returned
    #: (min, max) of Q over the training states and every action, beside ``QLearner.q_bounds_`` (empty where the
    #: learner does not report it)
    q_range: tuple = ()


class QLearner:
    """The base of every batch Q-learner here (:class:`FittedQ`, :class:`OnlineFittedQ`, LSPI).

    Shared parts: parameters, normalisation, Q evaluation, stopping.  A new
    method plugs in by subclassing it: a subclass sets its fitted state (``_fitted_attribute``) and
    ``n_actions_``/``state_dim_`` in ``fit``, and computes Q on normalised
    states in ``_q_normalised``; the rest -- checks, greedy policy, the
    iteration history and the stopping rules -- is shared.

    Examples
    --------
    A myopic learner, Q(s, a) = the mean reward of action a, in a few lines
    (``fit`` uses the shared checks and normalisation):

    >>> import numpy as np
    >>> from lwprfq import Transitions
    >>> from lwprfq.fitted_q.iteration import QLearner
    >>> class MeanReward(QLearner):
    ...     _fitted_attribute = "means_"
    ...     def fit(self, transitions, callback=None):
    ...         T = self._check(transitions)
    ...         self._set_normalisation(T)
    ...         self.means_ = np.array([T.rewards[T.actions == a].mean() for a in range(T.n_actions)])
    ...         return self
    ...     def _q_normalised(self, Sn):
    ...         return np.tile(self.means_, (len(Sn), 1))
    >>> T = Transitions([[0.0], [1.0], [2.0]], [0, 1, 1], [0.0, 1.0, 3.0], [[1.0], [2.0], [3.0]], [False] * 3)
    >>> learner = MeanReward().fit(T)
    >>> learner.q_values([[5.0]]).tolist(), learner.greedy_action([[5.0]]).tolist()
    ([[0.0, 2.0]], [1])
    """

    _fitted_attribute = "models_"

    def __init__(self, regressor=None, *, gamma=0.95, max_iterations=200, tol=None, normalize=True,
                 cache_structure=True, init_D_rows=None, action_input=False):
        self.regressor = regressor
        self.gamma = gamma
        self.max_iterations = max_iterations
        self.tol = tol
        self.normalize = normalize
        self.cache_structure = cache_structure
        self.init_D_rows = init_D_rows
        self.action_input = action_input

    def _check(self, transitions) -> Transitions:
        if not isinstance(transitions, Transitions):
            raise ValueError(f"expected Transitions, got {type(transitions).__name__}")
        if len(transitions) == 0:
            raise ValueError("no transitions to learn from")
        check_number(self.gamma, "gamma", low=0.0, high=1.0, high_open=True)
        check_number(self.max_iterations, "max_iterations", low=1, integer=True)
        if self.tol is not None:
            check_number(self.tol, "tol", low=0.0)
        return transitions

    def _factory(self, T: Transitions, online: bool = False):
        """The regressor factory, checked, and the per-row metrics: ``(factory, init_D_rows)``.

        The factory is a callable ``n_in -> regressor`` whose regressors fit and
        predict; they are checked as they are built, not by a trial build (a
        factory may draw each regressor's seed from a generator of its own).
        A factory with a method ``for_transitions(T, online)`` is resolved on
        ``T`` first: it returns the factory to use and per-row initial metrics
        or None (``LWPRRegressor(d="heuristic")`` so sizes its fields).
        """
        factory = self.regressor if self.regressor is not None else LWPRRegressor()
        if isinstance(factory, type):
            raise TypeError(f"{type(self).__name__} takes a regressor factory, not the class {factory.__name__}: "
                            f"pass {factory.__name__}() if its instances are factories; {FACTORY_HOW}")
        if not callable(factory):
            kind = "a regressor" if hasattr(factory, "fit") else "an object"
            raise TypeError(f"{type(self).__name__} takes a regressor factory, got {kind} of type "
                            f"{type(factory).__name__}: it builds a fresh regressor per action and iteration, "
                            f"so {FACTORY_HOW}")
        rows = self.init_D_rows
        if hasattr(factory, "for_transitions"):
            given = factory
            factory, heuristic_rows = factory.for_transitions(T, online)
            if heuristic_rows is not None and rows is not None:
                raise ValueError(f"{given!r} (its for_transitions) and init_D_rows both set the new fields' metrics; "
                                 "give one of them")
            rows = rows if heuristic_rows is None else heuristic_rows
        return functools.partial(_built, factory), rows

    def _set_normalisation(self, T: Transitions) -> None:
        if self.normalize:
            self.mean_, self.scale_ = T.standardisation()
        else:
            self.mean_ = np.zeros(T.state_dim)
            self.scale_ = np.ones(T.state_dim)
        self.n_actions_ = T.n_actions
        self.state_dim_ = T.state_dim

    def normalise(self, states) -> np.ndarray:
        """``states`` as the regressors see them: less the training states' mean, over their spread (``mean_``,
        ``scale_``; 0 and 1 where the learner does not normalise)."""
        return (np.asarray(states, dtype=np.float64) - self.mean_) / self.scale_

    def _q_normalised(self, Sn: np.ndarray) -> np.ndarray:
        if self.action_input:
            (model,) = self.models_
            return model.predict(_with_actions(Sn, self.n_actions_)).reshape(self.n_actions_, -1).T
        out = np.zeros((Sn.shape[0], self.n_actions_))
        for a, model in enumerate(self.models_):
            if model is not None:
                try:  # Sn is checked: an LWPR model (whose predict is not overridden) skips its own checks
                    fast = type(model).predict is LWPR.predict
                    out[:, a] = model.predict(Sn, check_input=False) if fast else model.predict(Sn)
                except NotFittedError:  # an on-line model that has seen nothing is Q = 0
                    pass
        return out

    def _start_history(self, T: Transitions) -> None:
        """An empty history, and the range Q may take with ``T``'s rewards (``q_bounds_``)."""
        self.history_ = []
        self.stopped_by_ = None
        self.reward_range_ = (float(T.rewards.min()), float(T.rewards.max()))
        self.q_bounds_ = q_bounds(T.rewards, self.gamma)
        self._range_warned = False

    def _check_range(self, it: int, q_range: tuple) -> None:
        """Warn (once per fit) when Q leaves ``q_bounds_`` by more than ``Q_RANGE_MARGIN`` of its width."""
        low, high = self.q_bounds_
        margin = Q_RANGE_MARGIN * (high - low)
        if self._range_warned or (q_range[0] >= low - margin and q_range[1] <= high + margin):
            return
        self._range_warned = True
        warnings.warn(f"{type(self).__name__}: Q on the training states spans [{q_range[0]:.4g}, {q_range[1]:.4g}] "
                      f"at iteration {it}, outside [{low:.4g}, {high:.4g}], the range that rewards in "
                      f"[{self.reward_range_[0]:.4g}, {self.reward_range_[1]:.4g}] allow with gamma = "
                      f"{self.gamma}, by more than {Q_RANGE_MARGIN:.0%} of its width: these are no returns any policy "
                      f"could get, and the iteration may be diverging (history_[i].q_range has every iteration's "
                      f"range; a lower gamma, other receptive fields or more data may help)", QRangeWarning,
                      stacklevel=4)

    def q_values(self, states) -> np.ndarray:
        """Q(s, a) for every row of ``states`` and every action: (n, n_actions)."""
        if not hasattr(self, self._fitted_attribute):
            raise not_fitted(f"This {type(self).__name__} has not been fitted yet; call fit first")
        S = np.asarray(states, dtype=np.float64)
        if S.ndim != 2 or S.shape[1] != self.state_dim_:
            raise ValueError(f"states must have shape (n, {self.state_dim_}), got {S.shape}")
        if not np.isfinite(S).all():
            raise ValueError("states contain NaN or inf")
        return self._q_normalised(self.normalise(S))

    def __call__(self, states) -> np.ndarray:
        return self.q_values(states)

    def greedy_action(self, states) -> np.ndarray:
        """argmax_a Q(s, a) for every row (ties go to the lowest index)."""
        return np.argmax(self.q_values(states), axis=1)

    def _after_iteration(self, it, delta, seconds, callback, q=None) -> bool:
        """Record the iteration (with the range of ``q``, Q on the training states, if given); True when a stopping
        rule fires."""
        models = getattr(self, "models_", ())
        n_rfs = tuple(m.n_rfs if isinstance(m, LWPR) and hasattr(m, "n_in_") else 0 for m in models)
        record = Iteration(it, float(delta), n_rfs if any(isinstance(m, LWPR) for m in models) else (), seconds)
        if q is not None and q.size:
            record.q_range = (float(q.min()), float(q.max()))
            self._check_range(it, record.q_range)
        self.history_.append(record)
        self.n_iterations_ = it
        stop = False
        if callback is not None:
            out = callback(it, self)
            if isinstance(out, dict):
                record.measured = dict(out)
                stop = bool(out.get("stop", False))
            else:
                stop = bool(out)
        if stop:
            self.stopped_by_ = "callback"
        elif self.tol is not None and delta < self.tol:
            self.stopped_by_ = "tol"
        elif it >= self.max_iterations:
            self.stopped_by_ = "max_iterations"
        return self.stopped_by_ is not None


class FittedQ(QLearner):
    """Fitted-Q iteration with one regressor per action (section II.B).

    Q_0 = 0.  Iteration N computes the targets ``r + gamma max_a
    Q_{N-1}(s', a)`` (``r`` alone on terminal transitions) and induces Q_N
    with one fresh regressor per action, fed that action's samples once in
    the dataset's order.  The loop stops after ``max_iterations``, when the
    largest change of Q on the training inputs falls below ``tol``, or when
    the callback says so.

    Parameters
    ----------
    regressor : callable n_in -> regressor, default=None
        Factory of the per-action regressors (``fit``/``predict``); None
        means :class:`~lwprfq.fitted_q.regressors.LWPRRegressor` (constant D, d = 25).
    gamma : float in [0, 1), default=0.95
        Discount factor.
    max_iterations : int, default=200
        Iterations at most.
    tol : float or None, default=None
        Sup-norm threshold of the change in Q; None disables it.
    normalize : bool, default=True
        Standardise inputs with the training states' mean and deviation.
    cache_structure : bool, default=True
        With constant-D LWPR (the paper's first variant) the receptive
        fields are the same at every iteration; learn them once and replay
        only the local regressions.  The models are identical bit for bit
        to those fitted afresh, and an iteration is several times faster.
    init_D_rows : callable, default=None
        ``init_D_rows(iteration, action, X, previous_model) -> array or None``:
        per-sample initial metrics for the LWPR model of ``action`` (X are
        that action's normalised training states, ``previous_model`` its
        model of the last iteration, None at the first).  This is how the
        D-initialisation heuristic of section VI plugs in (see
        :mod:`lwprfq.fitted_q.heuristics`).  With a constant D it is asked once.
    action_input : bool, default=False
        Learn one regressor on (state, action index) pairs instead of one
        per action -- the action as an input, as Ernst et al. (2005) do with
        trees (see :mod:`lwprfq.fitted_q.baselines`); the factory is asked for
        ``state_dim + 1`` inputs.  The index is the input: for tree methods,
        which only compare inputs with thresholds, it is as good as the
        action's value whenever values are ordered like their indices.

    Attributes
    ----------
    models_ : list
        The per-action regressors of the last iteration (None for an action
        absent from the data: its Q is 0); with ``action_input`` the one
        joint regressor.
    history_ : list of :class:`Iteration`
        One entry per iteration: its change of Q, time, fields and measurements.
    n_iterations_ : int
        Iterations run.
    stopped_by_ : {"max_iterations", "tol", "callback"}
        What ended the loop.

    Examples
    --------
    Constant-D Fitted-Q on random mountain-car trajectories, then its greedy
    policy from 100 starts (E[n], and the share of starts reaching the goal):

    >>> import numpy as np
    >>> from lwprfq import FittedQ, LWPRRegressor, MountainCar, random_trajectories, steps_to_goal
    >>> car = MountainCar()
    >>> data = random_trajectories(car, 20, 200, rng=np.random.default_rng(0))
    >>> fq = FittedQ(LWPRRegressor(d=25.0), max_iterations=30).fit(data)
    >>> fq.n_iterations_, fq.stopped_by_
    (30, 'max_iterations')
    >>> res = steps_to_goal(car, fq.greedy_action, car.sample_starts(100, np.random.default_rng(1)), 2000)
    >>> print(f"E[n] = {res.mean_steps:.1f}, success {res.success_fraction:.2f}")
    E[n] = ..., success ...
    >>> fq.q_values(data.states[:2]).shape    # Q(s, a) for each of the 3 actions
    (2, 3)
    """

    def fit(self, transitions: Transitions, callback=None, q_init=None) -> "FittedQ":
        """Run Fitted-Q on ``transitions``.

        ``callback(iteration, fitted_q)`` runs after each iteration with the
        current Q; it may return True to stop, or a dict of measurements to
        record in ``history_`` (a true ``"stop"`` entry stops).

        ``q_init(states) -> (n, n_actions)`` replaces Q_0 = 0: the first
        targets bootstrap from it, so the iterations continue from an earlier
        estimate (the previous round's Q in a growing batch, say) instead of
        starting again from zero.  The regressors are fitted afresh all the same.

        Examples
        --------
        >>> import numpy as np
        >>> from lwprfq import FittedQ, InvertedPendulum, LWPRRegressor, random_trajectories
        >>> data = random_trajectories(InvertedPendulum(), 30, 3000, rng=np.random.default_rng(0))
        >>> first = FittedQ(LWPRRegressor(d=5.0), max_iterations=10).fit(data)
        >>> more = FittedQ(LWPRRegressor(d=5.0), max_iterations=10).fit(data, q_init=first.q_values)
        >>> bool(more.history_[0].delta < first.history_[0].delta)    # it starts near where the first stopped
        True
        """
        T = self._check(transitions)
        q_start = None if q_init is None else _initial_q(q_init, T)
        factory, init_D_rows = self._factory(T)
        if self.action_input and init_D_rows is not None:
            raise ValueError("init_D_rows sets per-action LWPR metrics; it cannot be combined with action_input=True")
        self._set_normalisation(T)
        S = self.normalise(T.states)
        S2 = self.normalise(T.next_states)
        # Q is only ever needed on the states and next states, which mostly
        # coincide along trajectories: evaluate it once per distinct state.
        distinct, where = np.unique(np.vstack([S, S2]), axis=0, return_inverse=True)
        where = where.reshape(-1)
        at_s, at_next = where[: len(T)], where[len(T):]
        at_sa = at_s * T.n_actions + T.actions  # Q(s_i, a_i) in the flattened table
        rows = [np.flatnonzero(T.actions == a) for a in range(T.n_actions)]
        bootstrap = self.gamma * (~T.terminal)
        q = np.zeros((distinct.shape[0], T.n_actions))
        if q_start is not None:
            q[at_s], q[at_next] = q_start
        self.models_ = [None] * T.n_actions
        self._start_history(T)
        t_setup = time.perf_counter()
        fit_predict = self._structure_cache(factory, S, rows, distinct, T.state_dim, init_D_rows)
        for it in range(1, self.max_iterations + 1):
            t0 = t_setup if it == 1 else time.perf_counter()  # the first iteration pays for the structure
            targets = T.rewards + bootstrap * greedy_values(q)[at_next]
            if self.action_input:
                self.models_ = [factory(T.state_dim + 1).fit(np.column_stack([S, T.actions]), targets)]
                q_new = self._q_normalised(distinct)
            elif fit_predict is not None:
                self.models_, q_new = fit_predict(targets)
            else:
                self.models_ = [self._fit_one(factory, it, a, S[r], targets[r], init_D_rows) if r.size else None
                                for a, r in enumerate(rows)]
                q_new = self._q_normalised(distinct)
            delta = np.abs(q_new.ravel()[at_sa] - q.ravel()[at_sa]).max()
            q = q_new
            if self._after_iteration(it, delta, time.perf_counter() - t0, callback, q[at_s]):
                break
        return self


    def _fit_one(self, factory, iteration, action, X, y, init_D_rows):
        """A fresh regressor for one action, with its per-row metrics if asked for."""
        model = factory(X.shape[1])
        if init_D_rows is None:
            return model.fit(X, y)
        previous = self.models_[action] if iteration > 1 else None
        rows = init_D_rows(iteration, action, X, previous)
        return model.fit(X, y) if rows is None else model.fit(X, y, init_D_rows=rows)

    def _structure_cache(self, factory, S, rows, distinct, n_in, metric):
        """With constant-D LWPR, fit and predict by replaying a fixed structure.

        Returns ``targets -> (models, Q on distinct states)``, or None when
        the regressor does not qualify.  Results are identical to fitting
        fresh models (see :mod:`lwprfq.lwpr.replay`).
        """
        from ..lwpr import replay

        if self.action_input or not self.cache_structure or not replay.applies(factory(n_in)):
            return None
        plans = [replay.ConstantDPlan(factory, S[r], None if metric is None else metric(1, a, S[r], None))
                 if r.size else None for a, r in enumerate(rows)]
        caches = [p.prediction_cache(distinct) if p is not None else None for p in plans]

        def fit_predict(targets):
            models = [p.fit(targets[r]) if p is not None else None for p, r in zip(plans, rows)]
            q = np.zeros((distinct.shape[0], len(rows)))
            for a, (m, c) in enumerate(zip(models, caches)):
                if m is not None:
                    q[:, a] = c.predict(m)
            return models, q

        return fit_predict


def _initial_q(q_init, T: Transitions) -> tuple[np.ndarray, np.ndarray]:
    """``q_init`` on the states and the next states, checked: (n, n_actions) arrays of finite numbers."""
    if not callable(q_init):
        raise TypeError(f"q_init must be a function states -> Q values, got {type(q_init).__name__}")
    values = []
    for states, name in ((T.states, "states"), (T.next_states, "next states")):
        q = np.asarray(q_init(states), dtype=np.float64)
        if q.shape != (len(T), T.n_actions):
            raise ValueError(f"q_init gave an array of shape {q.shape} on the {name}; expected {(len(T), T.n_actions)}"
                             f" (one Q value per transition and action)")
        if not np.isfinite(q).all():
            raise ValueError(f"q_init gave non-finite Q values on the {name}")
        values.append(q)
    return values[0], values[1]


#: how far Q may leave q_bounds, as a share of their width, before QRangeWarning says so: regression error alone
#: takes a fit a little outside (LWPR's fields extrapolate at the data's edge: on CartPole-v1 with d = 1, Q spans
#: [-6.6, 21] where [1, 20] is possible), a diverging one goes far (d = 5 there: up to 4172)
Q_RANGE_MARGIN = 1.0


def q_bounds(rewards, gamma: float) -> tuple[float, float]:
    """The range every discounted return can take with these rewards: [r_min, r_max] / (1 - gamma), with 0 in it.

    Precisely ``[min(r_min, r_min / (1 - gamma)), max(r_max, r_max / (1 - gamma))]``: where every reward is
    positive (or every one negative) an episode can still end after one step, so the bound nearer 0 is the
    reward itself.  Fitted-Q's exact iterates stay in it; a fitted Q outside it by much has diverged.

    Examples
    --------
    >>> from lwprfq.fitted_q.iteration import q_bounds
    >>> [round(b, 6) for b in q_bounds([-1.0, 0.0], 0.95)]    # the pendulum's rewards
    [-20.0, 0.0]
    >>> [round(b, 6) for b in q_bounds([1.0], 0.9)]           # CartPole's: an episode may end after one step
    [1.0, 10.0]
    """
    r = np.asarray(rewards, dtype=np.float64)
    r_min, r_max = float(r.min()), float(r.max())
    return min(r_min, r_min / (1.0 - gamma)), max(r_max, r_max / (1.0 - gamma))


#: how to make a regressor factory, for the errors that find none
FACTORY_HOW = ("a factory is a callable n_in -> fresh regressor, e.g. LWPRRegressor(d=5.0), "
               "lambda n_in: LWPR(n_in, init_D=5.0, update_D=False), or lambda n_in: ExtraTreesRegressor()")


def _built(factory, n_in: int):
    """``factory(n_in)``, refused with a TypeError unless it can ``fit`` and ``predict``."""
    model = factory(n_in)
    missing = [m for m in ("fit", "predict") if not callable(getattr(model, m, None))]
    if missing:
        raise TypeError(f"the regressor factory returned {type(model).__name__}, which has no "
                        f"{' or '.join(missing)}; {FACTORY_HOW}")
    return model


def greedy_values(q: np.ndarray) -> np.ndarray:
    """max_a Q(s, a) for every row of ``q`` (n, n_actions): ``q.max(axis=1)``, column by column.

    numpy reduces a short inner axis slowly: on 10^5 rows of three actions,
    the maximum of the columns took 1.2 ms against 4.4 for ``max(axis=1)``,
    and gathering the targets after the maximum instead of before it left
    1.4 of 8.6 ms.  A constant-D Fitted-Q iteration on mountain car's 500
    trajectories spent 8.5 ms less, its whole fit 1.27x faster.  The values
    are the same (a maximum does not round; a NaN propagates in both).

    Examples
    --------
    >>> import numpy as np
    >>> from lwprfq.fitted_q.iteration import greedy_values
    >>> greedy_values(np.array([[1.0, 3.0, 2.0], [0.0, -1.0, -2.0]]))
    array([3., 0.])
    """
    return functools.reduce(np.maximum, q.T)


class OnlineFittedQ(QLearner):
    """On-line Fitted-Q iteration (section IV, "On-line Fitted-Q iteration").

    One incremental model per action, updated after every transition with
    the target ``r + gamma max_a Q(s', a)`` from the current models; the
    dataset is presented again and again in the same order.  An "iteration"
    is one pass; the stopping rules are those of :class:`FittedQ`, the change
    in Q being measured between passes.  Models that have seen no sample
    predict 0.

    The regressors must provide ``update(x, y)``; with LWPR (the default)
    each pass runs as one compiled loop.  Parameters and attributes are
    those of :class:`FittedQ`, but for ``action_input`` (not supported) and
    ``cache_structure`` and ``init_D_rows`` (not used).

    Examples
    --------
    >>> import numpy as np
    >>> from lwprfq import InvertedPendulum, LWPRRegressor, OnlineFittedQ, random_trajectories
    >>> data = random_trajectories(InvertedPendulum(), 50, 3000, rng=np.random.default_rng(0))
    >>> online = OnlineFittedQ(LWPRRegressor(d=5.0), max_iterations=5).fit(data)
    >>> len(online.history_), len(online.models_)
    (5, 3)
    >>> online.greedy_action(np.zeros((1, 2))).shape
    (1,)
    """

    def fit(self, transitions: Transitions, callback=None) -> "OnlineFittedQ":
        """Run on-line Fitted-Q on ``transitions``: one pass over them per iteration.

        Parameters
        ----------
        transitions : Transitions
            The logged data, presented in its order at every pass.
        callback : callable, default=None
            ``callback(iteration, learner)`` after each pass, as for
            :meth:`FittedQ.fit`: True (or a dict with a true ``"stop"``)
            stops, a dict is recorded in ``history_``.

        Returns
        -------
        self : OnlineFittedQ
        """
        T = self._check(transitions)
        if self.action_input:
            raise ValueError("OnlineFittedQ learns one model per action; action_input=True is not supported")
        factory, _ = self._factory(T, online=True)
        self._set_normalisation(T)
        S = self.normalise(T.states)
        S2 = self.normalise(T.next_states)
        self.models_ = [factory(T.state_dim) for _ in range(T.n_actions)]
        if not callable(getattr(self.models_[0], "update", None)):
            raise TypeError(f"OnlineFittedQ updates its regressors sample by sample: "
                            f"{type(self.models_[0]).__name__} has no update(x, y); {FACTORY_HOW}")
        self._start_history(T)
        q_prev = np.zeros(len(T))
        for it in range(1, self.max_iterations + 1):
            t0 = time.perf_counter()
            self._one_pass(S, T.actions, T.rewards, S2, T.terminal)
            q_all = self._q_normalised(S)
            q_now = q_all[np.arange(len(T)), T.actions]
            delta = np.abs(q_now - q_prev).max()
            q_prev = q_now
            if self._after_iteration(it, delta, time.perf_counter() - t0, callback, q_all):
                break
        return self

    def _one_pass(self, S, A, R, S2, terminal) -> None:
        from ..lwpr import online

        if online.compiled_pass_applies(self.models_):
            online.lwpr_pass(self.models_, S, A, R, S2, terminal, self.gamma)
            return
        for s, a, r, s2, term in zip(S, A, R, S2, terminal):
            target = r if term else r + self.gamma * self._q_normalised(s2[None, :])[0].max()
            self.models_[a].update(s, target)


def _with_actions(S: np.ndarray, n_actions: int) -> np.ndarray:
    """Every row of ``S`` with every action index appended: action-major, (n_actions * n, d + 1)."""
    n = S.shape[0]
    return np.column_stack([np.tile(S, (n_actions, 1)), np.repeat(np.arange(n_actions, dtype=np.float64), n)])
