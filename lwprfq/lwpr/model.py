"""The LWPR estimator: parameters, validation and the Python-facing API."""

from __future__ import annotations

import inspect
from dataclasses import dataclass

import numpy as np

from ..utils.exceptions import not_fitted
from ..utils.validation import as_float_array, as_generator, check_number
from . import _arithmetic as arithmetic
from . import _layout as L
from . import _learning as learning
from . import _prediction as prediction
from . import cformat
from .derivatives import all_fields, derivative_rows, field_maps, jacobian_one, max_activation_rows

_KERNELS = {"gaussian": L.GAUSSIAN, "bisquare": L.BISQUARE}
_FLOAT64 = np.dtype(np.float64)
_STATE_NAMES = frozenset({"stores_", "n_data_", "n_in_", "n_out_"})
_FLOAT_TYPES = (float, np.float64)

__all__ = ["LWPR", "ReceptiveFields"]


def _full(mats: np.ndarray) -> np.ndarray:
    """Metric arrays of shape (K, N, N) from either layout of the store (see ``_layout``)."""
    if mats.shape[1] == mats.shape[2]:
        return mats
    full = np.zeros(mats.shape[:1] + mats.shape[2:] * 2)
    idx = np.arange(mats.shape[2])
    full[:, idx, idx] = mats[:, 0, :]
    return full


class _SingleCall:
    """The arguments of ``update_single`` but x and y, for one set of store arrays."""

    __slots__ = ("dims", "shape", "arrays", "args")

    def __init__(self, dims: tuple, shape: tuple, arrays: tuple, args: tuple):
        self.dims, self.shape, self.arrays, self.args = dims, shape, arrays, args


@dataclass(frozen=True)
class ReceptiveFields:
    """Read-only snapshot of the receptive fields of one output.

    ``center`` and ``D`` are in input units (so that ellipses can be drawn
    over the data); the PLS quantities (``U``, ``P``, ``beta``, ``mean_x``)
    live in the model's normalised input space ``x / norm_in``.  Projection
    arrays have ``n_in`` slots per field, of which the first ``n_proj`` are
    in use.

    Examples
    --------
    >>> import numpy as np
    >>> from lwprfq import LWPR
    >>> X = np.random.default_rng(0).uniform(-1, 1, (200, 2))
    >>> rf = LWPR(init_D=10.0).fit(X, np.sin(3 * X[:, 0])).receptive_fields()
    >>> len(rf) == rf.center.shape[0], rf.D.shape[1:], bool(rf.trusted.any())
    (True, (2, 2), True)
    """

    center: np.ndarray  #: (K, n_in) centres c
    D: np.ndarray  #: (K, n_in, n_in) distance metrics
    M: np.ndarray  #: (K, n_in, n_in) upper-triangular factors, D = M^T M (normalised)
    n_proj: np.ndarray  #: (K,) PLS projections per field
    U: np.ndarray  #: (K, n_in, n_in) projection directions, row j = direction j
    P: np.ndarray  #: (K, n_in, n_in) input regression (loading) vectors
    beta: np.ndarray  #: (K, n_in) coefficients of the projections
    beta0: np.ndarray  #: (K,) offsets (normalised output units)
    mean_x: np.ndarray  #: (K, n_in) local weighted input means (normalised)
    n_data: np.ndarray  #: (K,) forgetting-weighted number of updates
    trusted: np.ndarray  #: (K,) whether the field is used in predictions
    norm_in: np.ndarray  #: (n_in,) the input normalisation in force

    def __len__(self) -> int:
        return self.center.shape[0]


class LWPR:
    """Locally Weighted Projection Regression (Vijayakumar et al. 2005).

    An incremental, non-parametric regressor: a set of receptive fields
    (RFs), each a locally linear model fitted by incremental weighted partial
    least squares (PLS) inside a Gaussian window ``w = exp(-(x-c)^T D (x-c)/2)``.
    A sample that activates no RF above ``w_gen`` creates one at itself; the
    distance metric ``D = M^T M`` of every RF is adapted (``update_D``) by
    stochastic gradient descent on a penalised leave-one-out cross-validation
    cost, with IDBD learning rates when ``meta`` is on; PLS grows a direction
    when the last one cut the cross-validation error below ``add_threshold``
    times the previous one's.  Predictions are the activation-weighted mean
    of the trusted RFs (eq. 9 of the Fitted-Q paper).

    Every statistic, update and threshold follows the reference C library of
    Klanke & Vijayakumar (2007), whose defaults are used.

    Parameters
    ----------
    n_in : int or None, default=None
        Input dimension; ``None`` takes it from the first data seen.
    n_out : int or None, default=None
        Output dimension, each output with its own set of RFs; ``None``
        takes it from the first targets (1 for a 1-D ``y``).
    init_D : float, array of shape (n_in,) or (n_in, n_in), default=25.0
        Distance metric of a new RF (in normalised input units): a scalar
        ``d`` means ``d * I``, a vector a diagonal matrix.  It must be
        symmetric positive definite, and diagonal when ``diag_only``.
    init_alpha : float or array of shape (n_in, n_in), default=50.0
        Initial learning rate(s) of the metric update.
    w_gen : float in (0, 1), default=0.1
        A sample activating no RF above this creates a new RF.
    w_prune : float > 0, default=1.0
        When two RFs are both activated above this, the wider one is
        removed (``>= 1`` disables pruning for the Gaussian kernel).
    penalty : float >= 0, default=1e-6
        Weight P of the penalty on the size of D in eq. (10).
    init_lambda, final_lambda, tau_lambda : float, defaults 0.999, 0.99999 and 0.9999
        The forgetting factor of each projection starts at ``init_lambda``
        and moves towards ``final_lambda`` with rate ``1 - tau_lambda`` at
        each update of its RF.
    add_threshold : float > 0, default=0.5
        Ratio of successive cross-validation errors below which a PLS
        projection is added.
    init_S2 : float > 0, default=1e-10
        Initial sum of squared projections (a regulariser of beta).
    meta : bool, default=False
        Learn the metric's learning rates with IDBD.
    meta_rate : float > 0, default=250.0
        Meta learning rate.
    diag_only : bool, default=True
        Keep D diagonal.
    update_D : bool, default=True
        Learn the distance metrics; ``False`` keeps every D at its initial value.
    kernel : {"gaussian", "bisquare"}, default="gaussian"
        Weighting kernel.
    norm_in : float or array of shape (n_in,), default=1.0
        Inputs are divided by this before anything else.
    norm_out : float or array of shape (n_out,), default=1.0
        Targets are divided by this; predictions are multiplied back.

    Attributes
    ----------
    n_in_, n_out_ : int
        Dimensions in use.
    n_features_in_ : int
        Same as ``n_in_`` (scikit-learn's name).
    n_data_ : int
        Number of samples seen since the last reset.

    Examples
    --------
    The cross function of Vijayakumar et al. from 500 noisy samples, 20 epochs:

    >>> import numpy as np
    >>> from lwprfq import LWPR
    >>> from lwprfq.lwpr.datasets import cross2d, cross_data
    >>> X, y = cross_data(500, seed=0)
    >>> model = LWPR(2, init_D=50.0, init_alpha=250.0, w_gen=0.2).fit(X, y, n_epochs=20, shuffle=True,
    ...                                                               random_state=0)
    >>> grid = np.random.default_rng(1).uniform(-1, 1, (1000, 2))
    >>> nmse = np.mean((model.predict(grid) - cross2d(grid)) ** 2) / np.var(cross2d(grid))
    >>> print(f"nMSE {nmse:.3f} with {model.n_rfs} receptive fields")
    nMSE 0.058 with 49 receptive fields
    >>> y_hat, conf = model.predict(X[:3], return_conf=True)    # confidence bounds too
    >>> y_hat.shape, conf.shape
    ((3,), (3,))
    >>> y0 = model.update(X[0], y[0])         # one more sample, incrementally (returns the prediction at X[0])

    Notes
    -----
    Deviations from the reference library, all without effect on results
    except in rounding: predictions compute each RF's affine map once per
    ``predict`` call (the library caches the same slopes after Jacobian
    queries); ``n_in`` and ``n_out`` may be left to the data; the model-level
    running input mean and variance of the library (reported, never used by
    the algorithm) are not kept.
    """

    def __init__(
        self,
        n_in=None,
        n_out=None,
        *,
        init_D=25.0,
        init_alpha=50.0,
        w_gen=0.1,
        w_prune=1.0,
        penalty=1e-6,
        init_lambda=0.999,
        final_lambda=0.99999,
        tau_lambda=0.9999,
        add_threshold=0.5,
        init_S2=1e-10,
        meta=False,
        meta_rate=250.0,
        diag_only=True,
        update_D=True,
        kernel="gaussian",
        norm_in=1.0,
        norm_out=1.0,
    ):
        self.n_in = n_in
        self.n_out = n_out
        self.init_D = init_D
        self.init_alpha = init_alpha
        self.w_gen = w_gen
        self.w_prune = w_prune
        self.penalty = penalty
        self.init_lambda = init_lambda
        self.final_lambda = final_lambda
        self.tau_lambda = tau_lambda
        self.add_threshold = add_threshold
        self.init_S2 = init_S2
        self.meta = meta
        self.meta_rate = meta_rate
        self.diag_only = diag_only
        self.update_D = update_D
        self.kernel = kernel
        self.norm_in = norm_in
        self.norm_out = norm_out

    # ------------------------------------------------------------------
    # scikit-learn protocol

    @classmethod
    def _param_names(cls) -> list[str]:
        names = cls.__dict__.get("_param_names_cache")
        if names is None:  # inspect.signature costs more than a small prediction: once per class
            names = [p for p in inspect.signature(cls.__init__).parameters if p != "self"]
            cls._param_names_cache = names
        return list(names)

    def get_params(self, deep: bool = True) -> dict:
        """Constructor parameters, as given."""
        return {name: getattr(self, name) for name in self._param_names()}

    def set_params(self, **params) -> "LWPR":
        """Set constructor parameters; they take effect at the next update.

        A fitted model keeps its receptive fields: new metric or threshold
        values apply from then on.  ``n_in``, ``n_out`` and ``diag_only``
        can only change before fitting or through ``fit``, which resets.
        """
        valid = self._param_names()
        for name, value in params.items():
            if name not in valid:
                raise ValueError(f"invalid parameter {name!r} for LWPR; valid parameters: {', '.join(valid)}")
            setattr(self, name, value)
        return self

    def __setattr__(self, name, value):
        # a changed parameter is validated again before it is used; the one-row paths of predict and
        # predict_jacobian hold the fields as they were, so they go when a parameter, the fields or n_data_
        # change (every way of learning adds to n_data_)
        if name in _PARAM_NAMES:
            self.__dict__.pop("_checked", None)
        if name in _PARAM_NAMES or name in _STATE_NAMES:
            self.__dict__.pop("_one_row", None)
        object.__setattr__(self, name, value)

    def __repr__(self) -> str:
        defaults = inspect.signature(type(self).__init__).parameters
        shown = []
        for name in self._param_names():
            value = getattr(self, name)
            default = defaults[name].default
            if isinstance(value, np.ndarray) or not _same(value, default):
                shown.append(f"{name}={value!r}")
        return f"LWPR({', '.join(shown)})"

    def __sklearn_is_fitted__(self) -> bool:
        return hasattr(self, "n_in_")

    def __sklearn_tags__(self):
        # Only called by scikit-learn, which is then importable.
        from sklearn.utils import RegressorTags, Tags, TargetTags

        return Tags(
            estimator_type="regressor",
            target_tags=TargetTags(required=True, multi_output=True, single_output=True),
            regressor_tags=RegressorTags(poor_score=True),
        )

    def score(self, X, y) -> float:
        """Coefficient of determination R^2 of ``predict(X)`` against ``y``."""
        y = np.asarray(y, dtype=np.float64)
        pred = self.predict(X).reshape(y.shape)
        ss_res = ((y - pred) ** 2).sum(axis=0)
        ss_tot = ((y - y.mean(axis=0)) ** 2).sum(axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            r2 = np.where(ss_tot > 0, 1.0 - ss_res / np.where(ss_tot > 0, ss_tot, 1.0), 0.0)
        return float(np.mean(r2))

    # ------------------------------------------------------------------
    # validation, in one place

    def _check_params(self, n_in: int, n_out: int) -> dict:
        """Validate every parameter for the given dimensions.

        Returns the arrays the kernels need; raises ``ValueError`` naming
        the first impossible parameter.  Nothing is modified.  Fitted-Q
        builds a new model per action and iteration with the same
        parameters, so the validated arrays (which no kernel writes) are
        kept per distinct parameter set; each model gets its own work arrays.
        """
        key = _params_key(self.get_params(), n_in, n_out)
        checked = _CHECKED.get(key) if key is not None else None
        if checked is None:
            checked = self._validate_params(n_in, n_out)
            if key is not None:
                if len(_CHECKED) >= 64:
                    _CHECKED.clear()
                _CHECKED[key] = checked
        return {**checked, "scratch": learning.new_scratch(n_in), "no_rows": np.zeros((0, n_in))}

    def _validate_params(self, n_in: int, n_out: int) -> dict:
        n = n_in
        par = np.zeros(L.N_PAR)
        par[L.W_GEN] = check_number(self.w_gen, "w_gen", low=0.0, high=1.0, low_open=True, high_open=True)
        par[L.W_PRUNE] = check_number(self.w_prune, "w_prune", low=0.0, low_open=True)
        par[L.PENALTY] = check_number(self.penalty, "penalty", low=0.0)
        par[L.INIT_LAMBDA] = check_number(self.init_lambda, "init_lambda", low=0.0, high=1.0, low_open=True)
        par[L.FINAL_LAMBDA] = check_number(self.final_lambda, "final_lambda", low=0.0, high=1.0, low_open=True)
        par[L.TAU_LAMBDA] = check_number(self.tau_lambda, "tau_lambda", low=0.0, high=1.0)
        par[L.ADD_THRESHOLD] = check_number(self.add_threshold, "add_threshold", low=0.0, low_open=True)
        par[L.INIT_S2] = check_number(self.init_S2, "init_S2", low=0.0, low_open=True)
        par[L.META_RATE] = check_number(self.meta_rate, "meta_rate", low=0.0, low_open=True)
        for flag in ("meta", "diag_only", "update_D"):
            value = getattr(self, flag)
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"{flag} must be True or False, got {value!r}")
        par[L.META] = float(self.meta)
        par[L.DIAG_ONLY] = float(self.diag_only)
        par[L.UPDATE_D] = float(self.update_D)
        if self.kernel not in _KERNELS:
            raise ValueError(f"kernel must be one of {sorted(_KERNELS)}, got {self.kernel!r}")
        par[L.KERNEL] = _KERNELS[self.kernel]
        init = np.zeros((L.N_INIT, n, n))
        init[L.INIT_D], init[L.INIT_M] = _metric(self.init_D, n, self.diag_only)
        init[L.INIT_ALPHA] = _positive_matrix(self.init_alpha, n, "init_alpha")
        norm_in = _positive_vector(self.norm_in, n, "norm_in")
        norm_out = _positive_vector(self.norm_out, n_out, "norm_out")
        return {
            "par": par,
            "init": init,
            "norm_in": norm_in,
            "norm_out": norm_out,
            "dims": arithmetic.dims(n),
            "unit_norm": bool(np.all(norm_in == 1.0) and np.all(norm_out == 1.0)),
        }

    def _ensure_checked(self) -> dict:
        checked = self.__dict__.get("_checked")
        if checked is None:
            if self.n_in is not None and self.n_in != self.n_in_:
                raise ValueError(f"n_in was changed to {self.n_in} on a model fitted with n_in={self.n_in_}; "
                                 "call fit() to start afresh")
            if self.n_out is not None and self.n_out != self.n_out_:
                raise ValueError(f"n_out was changed to {self.n_out} on a model fitted with n_out={self.n_out_}; "
                                 "call fit() to start afresh")
            if bool(self.diag_only) != self._diag_only_fitted:
                raise ValueError("diag_only cannot change on a fitted model; call fit() to start afresh")
            checked = self._check_params(self.n_in_, self.n_out_)
            self.__dict__["_checked"] = checked
        return checked

    def _dims_from(self, X: np.ndarray, Y: np.ndarray) -> tuple[int, int]:
        for name, value in (("n_in", self.n_in), ("n_out", self.n_out)):
            if value is not None:
                check_number(value, name, low=1, integer=True)
        n_in = X.shape[1]
        n_out = 1 if Y.ndim == 1 else Y.shape[1]
        if self.n_in is not None and self.n_in != n_in:
            raise ValueError(f"X has {n_in} features, but LWPR is expecting {self.n_in} features as input")
        if self.n_out is not None and self.n_out != n_out:
            raise ValueError(f"y has {n_out} outputs, but LWPR was constructed with n_out={self.n_out}")
        return n_in, n_out

    def _check_X(self, X, name="X") -> np.ndarray:
        X = as_float_array(X, name, 2)
        if X.shape[1] != self.n_in_:
            raise ValueError(f"{name} has {X.shape[1]} features, but LWPR is expecting {self.n_in_} features as input")
        return X

    def _check_XY(self, X, Y) -> tuple[np.ndarray, np.ndarray]:
        if Y is None:
            raise ValueError("LWPR requires y to be passed, but the target y is None")
        X = as_float_array(X, "X", 2)
        Y = as_float_array(Y, "y", (1, 2))
        if Y.shape[0] != X.shape[0]:
            raise ValueError(f"X and y have different numbers of rows: {X.shape[0]} and {Y.shape[0]}")
        if X.shape[0] == 0:
            raise ValueError("X and y are empty: 0 samples given, at least 1 required")
        if X.shape[1] == 0:
            raise ValueError(f"X has 0 feature(s) (shape={X.shape}) while a minimum of 1 is required.")
        return X, Y

    # ------------------------------------------------------------------
    # state

    def _reset(self, n_in: int, n_out: int) -> None:
        checked = self._check_params(n_in, n_out)
        for name in [k for k in self.__dict__ if k.endswith("_") and not k.startswith("__")]:
            del self.__dict__[name]
        self.n_in_ = n_in
        self.n_out_ = n_out
        self.n_features_in_ = n_in
        self.n_data_ = 0
        self._diag_only_fitted = bool(self.diag_only)
        self.stores_ = [L.RFStore(n_in, diagonal=self._diag_only_fitted) for _ in range(n_out)]
        self.__dict__["_checked"] = checked

    def _require_fitted(self) -> None:
        if not hasattr(self, "n_in_"):
            raise not_fitted("This LWPR instance has seen no data yet; call update, partial_fit or fit first")

    @property
    def n_rfs(self) -> int:
        """Number of receptive fields, over all outputs."""
        self._require_fitted()
        return sum(s.n_rfs for s in self.stores_)

    @property
    def n_rfs_per_output(self) -> tuple[int, ...]:
        self._require_fitted()
        return tuple(s.n_rfs for s in self.stores_)

    @property
    def n_pruned(self) -> int:
        """Number of receptive fields removed by pruning, over all outputs."""
        self._require_fitted()
        return int(sum(s.count[L.N_PRUNED] for s in self.stores_))

    def receptive_fields(self, output: int = 0) -> ReceptiveFields:
        """A read-only snapshot of the receptive fields of one output."""
        self._require_fitted()
        if not 0 <= output < self.n_out_:
            raise ValueError(f"output must lie in [0, {self.n_out_}), got {output}")
        st = self.stores_[output]
        k = st.n_rfs
        norm = self._ensure_checked()["norm_in"]

        def ro(a):
            a = np.array(a, copy=True)
            a.flags.writeable = False
            return a

        return ReceptiveFields(
            center=ro(st.vec[:k, L.C] * norm),
            D=ro(_full(st.mat[:k, L.D]) / np.outer(norm, norm)),
            M=ro(_full(st.mat[:k, L.M])),
            n_proj=ro(st.nreg[:k]),
            U=ro(st.pvec[:k, L.U]),
            P=ro(st.pvec[:k, L.P]),
            beta=ro(st.proj[:k, L.BETA]),
            beta0=ro(st.scal[:k, L.BETA0]),
            mean_x=ro(st.vec[:k, L.MEAN_X]),
            n_data=ro(st.proj[:k, L.N_DATA, 0]),
            trusted=ro(st.scal[:k, L.TRUST] != 0.0),
            norm_in=ro(norm),
        )

    def __eq__(self, other) -> bool:
        """Whether two models compute the same: the same effective parameters, fields and counters.

        Fitted models are compared by the parameters as validated for their
        dimensions (``init_D=25.0`` and its matrix ``25 I`` alike, ``n_out``
        left to the data or given), every field of every output, the pruned
        counts and ``n_data_``: a model saved and loaded back equals the one
        saved.  Unfitted models compare their parameters as given.  What the
        C library's files carry beside the model (``name_``, ``mean_x_``,
        ``var_x_``) is not compared.

        >>> import numpy as np
        >>> X = np.random.default_rng(0).uniform(-1, 1, (50, 2))
        >>> a = LWPR(init_D=4.0).fit(X, X.sum(axis=1))
        >>> b = LWPR(2, 1, init_D=4.0 * np.eye(2)).fit(X, X.sum(axis=1))
        >>> a == b, a == LWPR(init_D=5.0).fit(X, X.sum(axis=1))
        (True, False)
        """
        if type(other) is not type(self):
            return NotImplemented
        if hasattr(self, "n_in_") != hasattr(other, "n_in_"):
            return False
        if not hasattr(self, "n_in_"):
            return all(_same(a, b) for a, b in zip(self.get_params().values(), other.get_params().values()))
        if (self.n_in_, self.n_out_, self._diag_only_fitted) != (other.n_in_, other.n_out_, other._diag_only_fitted):
            return False
        try:
            mine, theirs = self._ensure_checked(), other._ensure_checked()
        except ValueError:  # a parameter changed into one the fitted model cannot take
            return False
        return (
            all(np.array_equal(mine[k], theirs[k]) for k in ("par", "init", "norm_in", "norm_out"))
            and self.n_data_ == other.n_data_
            and len(self.stores_) == len(other.stores_)
            and all(a.equals(b) for a, b in zip(self.stores_, other.stores_))
        )

    __hash__ = None

    @classmethod
    def load(cls, path) -> "LWPR":
        """A model written by the LWPR C library (``lwpr_write_binary`` or ``lwpr_write_xml``), told apart by content.

        Every parameter, the model's statistics (``n_data_``, and the C
        library's ``mean_x_``, ``var_x_`` and ``name_``) and every field of
        every output, pruned counts included, come back, so that the model
        predicts as the C library does on the same file and learning goes on
        (see :mod:`lwprfq.lwpr.cformat`).  A file that is not such a model,
        or a damaged one, raises :class:`~lwprfq.lwpr.cformat.LWPRFileError`
        (a ``ValueError``) naming the file and what is wrong; a missing one
        ``FileNotFoundError``.
        """
        head, outputs = cformat.read(path)
        model = cls(**cformat.parameters(head))
        n, n_out = head["nIn"], head["nOut"]
        try:
            model._reset(n, n_out)
        except ValueError as err:
            raise cformat.LWPRFileError(path, f"its parameters are not a valid model: {err}") from None
        for store, (n_pruned, fields) in zip(model.stores_, outputs):
            cformat.fill_store(store, n_pruned, fields, model._diag_only_fitted)
        model.n_data_ = int(head["n_data"])
        model.mean_x_, model.var_x_, model.name_ = head["mean_x"], head["var_x"], head["name"]
        return model

    def save(self, path, format: str | None = None) -> None:
        """Write the model in a format of the LWPR C library, which that library reads.

        Parameters
        ----------
        path : str or Path
            The file, written atomically.
        format : {"binary", "xml"} or None, default=None
            None means XML when the suffix is ``.xml``, else binary
            (``lwpr_write_binary``'s layout).  Unlike the C library's XML,
            ours writes every digit: a model read back from it is the one
            saved, bit for bit.

        A model that was not read from a C file has no model-level ``mean_x``
        and ``var_x`` (lwprfq does not keep them): they are written as zeros.
        """
        self._require_fitted()
        checked = self._ensure_checked()
        n = self.n_in_
        values = {"nIn": n, "nOut": self.n_out_, "kernel": self.kernel, "name": getattr(self, "name_", ""),
                  "n_data": int(self.n_data_), "mean_x": getattr(self, "mean_x_", np.zeros(n)),
                  "var_x": getattr(self, "var_x_", np.zeros(n)), "diag_only": int(self._diag_only_fitted),
                  "update_D": int(bool(self.update_D)), "meta": int(bool(self.meta)),
                  "norm_in": checked["norm_in"], "norm_out": checked["norm_out"]}
        head = cformat.head_of(values, checked["par"], checked["init"])
        outputs = [cformat.store_fields(store, checked["init"], self._diag_only_fitted) for store in self.stores_]
        cformat.write(head, outputs, path, format)

    def __getstate__(self):
        state = dict(self.__dict__)
        state.pop("_checked", None)
        state.pop("_one_row", None)
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        if self.__dict__.get("_diag_only_fitted"):
            for store in self.stores_:  # pickled before the diagonal layout: keep the diagonals
                if store.mat.shape[2] > 1:
                    store.mat = np.ascontiguousarray(np.diagonal(store.mat, axis1=2, axis2=3)[:, :, None, :])
                    store.repack()

    # ------------------------------------------------------------------
    # learning

    def update(self, x, y):
        """Learn one sample; return the prediction made while updating.

        As the reference library's ``update``, the returned value is the
        weighted mean of the trusted RFs' predictions after their update.

        Parameters
        ----------
        x : array of shape (n_in,)
        y : float or array of shape (n_out,)

        Returns
        -------
        float, or array of shape (n_out,) when ``n_out > 1``.
        """
        # The fast path costs a few attribute reads on top of the kernel: a
        # robot's control loop calls this once per sample.  It takes only what
        # needs no conversion (a float64 vector of the right shape and a float),
        # with the kernel's arguments built for the store's current arrays.
        checked = self.__dict__.get("_checked")
        call = checked.get("single") if checked is not None else None
        if type(y) is np.ndarray and y.dtype is _FLOAT64 and y.size == 1 and y.ndim <= 1:
            y = y.item()  # a one-element target takes the fast path as a float does
        if (
            call is not None
            and type(x) is np.ndarray
            and x.dtype is _FLOAT64
            and x.shape == call.shape
            and type(y) in _FLOAT_TYPES
            and call.arrays is self.stores_[0].arrays()
        ):
            # the kernel checks finiteness and room before it changes anything;
            # on either failure the general path below redoes the call and says why
            status, yp = learning.update_single(call.dims, x, y, *call.args)
            if status == 0:
                state = self.__dict__  # skips __setattr__, but does what it does for n_data_:
                state["n_data_"] += 1
                if "_one_row" in state:  # the one-row paths hold the old fields
                    del state["_one_row"]
                return yp
        return self._update(x, y)

    def _update(self, x, y):
        x = as_float_array(x, "x", 1)
        y = as_float_array(y, "y", (0, 1)).reshape(-1)
        if not hasattr(self, "n_in_"):
            self._reset(*self._dims_from(x[None, :], y[None, :]))
        if x.shape[0] != self.n_in_:
            raise ValueError(f"x has {x.shape[0]} features, but LWPR is expecting {self.n_in_} features as input")
        if y.shape[0] != self.n_out_:
            raise ValueError(f"y has {y.shape[0]} outputs, but the model has n_out={self.n_out_}")
        checked = self._ensure_checked()
        if self.n_out_ != 1:
            return self._learn(x[None, :], y[None, :])[0]
        status, yp = learning.update_single(checked["dims"], x, float(y[0]), *self._single_call(checked).args)
        if status == 2:
            self.stores_[0].reserve(1)
            status, yp = learning.update_single(checked["dims"], x, float(y[0]), *self._single_call(checked).args)
        if status != 0:  # as_float_array has checked finiteness: not reached
            raise RuntimeError(f"update_single returned status {status} on checked input")
        self.n_data_ += 1
        return yp

    def _single_call(self, checked: dict) -> "_SingleCall":
        """The fast path's arguments for the store's current arrays (kept in ``checked``)."""
        arrays = self.stores_[0].arrays()
        call = checked.get("single")
        if call is None or call.arrays is not arrays:
            args = (checked["norm_in"], checked["norm_out"][0], *arrays, checked["par"], checked["init"],
                    learning.new_single_work(self.n_in_))
            call = checked["single"] = _SingleCall(checked["dims"], (self.n_in_,), arrays, args)
        return call

    def partial_fit(self, X, y, init_D_rows=None) -> "LWPR":
        """Learn the rows of X, y once, in order (a compiled loop).

        Parameters
        ----------
        init_D_rows : array of shape (n_samples, n_in), default=None
            One positive diagonal metric per row, in the units of ``init_D``
            (normalised inputs): a receptive field created by row i starts
            with ``D = diag(init_D_rows[i])`` instead of ``init_D`` (or the
            metric it would copy from a neighbour).  This is
            the per-field initialisation that section VI of the Fitted-Q paper
            proposes; it needs ``diag_only``.
        """
        X, Y = self._check_XY(X, y)
        fresh = not hasattr(self, "n_in_")
        dims = self._dims_from(X, Y) if fresh else None
        if not fresh:
            self._check_X(X)
            n_out = 1 if Y.ndim == 1 else Y.shape[1]
            if n_out != self.n_out_:
                raise ValueError(f"y has {n_out} outputs, but the model has n_out={self.n_out_}")
        rows = self._check_rows(init_D_rows, X)
        if fresh:
            self._reset(*dims)
        self._learn(X, Y.reshape(X.shape[0], -1), rows)
        return self

    def fit(self, X, y, n_epochs: int = 1, shuffle: bool = False, random_state=None, init_D_rows=None) -> "LWPR":
        """Start afresh, then learn X, y for ``n_epochs`` passes.

        Parameters
        ----------
        n_epochs : int, default=1
            Passes over the data.
        shuffle : bool, default=False
            Present each pass in a new random order.
        random_state : None, int, SeedSequence or Generator, default=None
            Source of the shuffling order.
        init_D_rows : array of shape (n_samples, n_in), default=None
            Per-row initial metrics, as in :meth:`partial_fit`; shuffled with X.
        """
        X, Y = self._check_XY(X, y)
        n_epochs = check_number(n_epochs, "n_epochs", low=1, integer=True)
        dims = self._dims_from(X, Y)
        rows = self._check_rows(init_D_rows, X)
        self._reset(*dims)
        Y = Y.reshape(X.shape[0], -1)
        rng = as_generator(random_state) if shuffle else None
        for _ in range(n_epochs):
            if rng is None:
                self._learn(X, Y, rows)
            else:
                order = rng.permutation(X.shape[0])
                self._learn(X[order], Y[order], None if rows is None else rows[order])
        return self

    def _check_rows(self, rows, X: np.ndarray):
        """Validate per-row initial metrics (None passes through)."""
        if rows is None:
            return None
        if not self.diag_only:
            raise ValueError("init_D_rows needs diag_only=True: it holds diagonal metrics")
        rows = as_float_array(rows, "init_D_rows", 2)
        if rows.shape != X.shape:
            raise ValueError(f"init_D_rows must have shape {X.shape} (one diagonal metric per row of X), "
                             f"got {rows.shape}")
        if not np.all(rows > 0):
            bad = np.argwhere(~(rows > 0))[0]
            raise ValueError(f"init_D_rows must be positive, got {rows[tuple(bad)]} at index ({bad[0]}, {bad[1]})")
        return rows

    def _learn(self, X: np.ndarray, Y: np.ndarray, rows=None) -> np.ndarray:
        """Feed validated rows to every output; returns the update predictions."""
        checked = self._ensure_checked()
        Xn = X / checked["norm_in"]
        Yn = Y / checked["norm_out"]
        row_D = checked["no_rows"] if rows is None else rows
        yp = np.empty_like(Yn)
        for o, store in enumerate(self.stores_):
            yo = np.ascontiguousarray(Yn[:, o])
            out = np.empty(X.shape[0])
            row = 0
            while row < X.shape[0]:
                store.reserve(1)
                row = learning.update_rows(checked["dims"], Xn, yo, row, *store.arrays(), checked["par"],
                                           checked["init"], out, *checked["scratch"], row_D)
            yp[:, o] = out
        self.n_data_ += X.shape[0]
        return yp * checked["norm_out"]

    # ------------------------------------------------------------------
    # prediction

    def _gathered(self) -> list:
        """Per output, the trusted fields in the arrays predict_rows scans.

        Cached on each store until the model learns again (``n_data_``
        changes), so that repeated queries of a fixed model -- a policy's
        rollouts -- skip it.  The cache lives on the stores, not on the
        estimator: ``predict`` leaves the estimator's attributes unchanged.
        """
        key = (id(self.stores_), self.n_data_)
        out = []
        for st in self.stores_:
            cached = st.cache.get("gathered")
            if cached is None or cached[0] != key:
                cached = st.cache["gathered"] = (key, prediction.gather_trusted(*st.arrays()))
            out.append(cached[1])
        return out

    def predict(self, X, return_conf: bool = False, cutoff: float = 0.001, check_input: bool = True):
        """Predict every row of X (eq. 9 of the paper).

        Parameters
        ----------
        X : array of shape (n_samples, n_in)
        return_conf : bool, default=False
            Also return the confidence bounds (one standard deviation).
        cutoff : float, default=0.001
            RFs activated at or below this are ignored.
        check_input : bool, default=True
            False skips the checks of ``X`` and ``cutoff``, as scikit-learn's
            trees allow: for a caller that has checked them once (Fitted-Q
            asks every action's model about the same checked states in every
            step of every rollout, where the checks would cost more than the
            prediction).  ``X`` must then be a finite float64 array of shape
            (n, n_in) and ``cutoff`` a float in [0, 1); nothing says so otherwise.

        Returns
        -------
        y : array of shape (n_samples,) or (n_samples, n_out) when n_out > 1
        conf : same shape, when ``return_conf``.  1e20 where no RF is trusted.
        """
        # A controller's query, one row per control step: a float64 row of a model with one output and unit
        # normalisation goes straight to the compiled scan, its arguments built once per model state.
        # (The path is dropped whenever a parameter, the fields or n_data_ change: see __setattr__.)
        one = self.__dict__.get("_one_row")
        if (one is not None and not return_conf and type(X) is np.ndarray and X.dtype is _FLOAT64
                and X.shape == one[0] and type(cutoff) is float and 0.0 <= cutoff < 1.0 and X.flags.c_contiguous):
            out = np.empty(1)
            if prediction.predict_packed_row(one[1], X, cutoff, one[2], out):
                return out
            # a row that is not finite: the general path below says so
        if not check_input:
            return self._predict_checked(X, return_conf, cutoff)
        self._require_fitted()
        X = self._check_X(X)
        cutoff = check_number(cutoff, "cutoff", low=0.0, high=1.0, high_open=True)
        if X.shape[0] == 1 and not return_conf:
            self._prepare_one_row()
        return self._predict_checked(X, return_conf, cutoff)

    def _prepare_one_row(self) -> None:
        """Build the one-row paths of :meth:`predict` and :meth:`predict_jacobian` for the model's current state.

        One buffer serves both (:func:`~lwprfq.lwpr._prediction.pack_one_row`);
        it goes when a parameter, the fields or ``n_data_`` change.
        """
        checked = self._ensure_checked()
        if self.n_out_ != 1 or not checked["unit_norm"] or type(self) is not LWPR:
            return
        keep, centre, metric, centre_t, diag_t, _, _, _, table = self._gathered()[0]
        buf = prediction.pack_one_row(checked["par"], centre, metric, centre_t, diag_t, table)
        self.__dict__["_one_row"] = ((1, self.n_in_), checked["dims"], buf)

    def _predict_checked(self, X, return_conf: bool = False, cutoff: float = 0.001):
        """:meth:`predict` on ``X`` its caller has validated: finite float64, shape (n, n_in_).

        Fitted-Q checks the states once and asks every action's model, in
        every step of every rollout; the checks would otherwise cost more
        than the prediction itself.
        """
        self._require_fitted()
        checked = self._ensure_checked()
        # dividing by a unit norm_in would copy X and change no bit of it
        Xn = np.ascontiguousarray(X) if checked["unit_norm"] else X / checked["norm_in"]
        n = X.shape[0]
        if self.n_out_ == 1 and not return_conf:
            # a policy's query, thousands per rollout: one output written in place, no bounds
            out = self._predict_output(0, Xn, cutoff, False, np.empty(n), _NO_CONF)
            return out if checked["unit_norm"] else out * checked["norm_out"][0]
        out = np.empty((n, self.n_out_))
        conf = np.empty((n, self.n_out_))
        for o in range(self.n_out_):
            yo, co = np.empty(n), np.empty(n)
            self._predict_output(o, Xn, cutoff, bool(return_conf), yo, co)
            out[:, o] = yo
            conf[:, o] = co
        out *= checked["norm_out"]
        if return_conf:
            # 1e20 marks "no trusted field": keep it unscaled
            conf = np.where(conf >= 1e20, 1e20, conf * checked["norm_out"])
        if self.n_out_ == 1:
            out, conf = out[:, 0], conf[:, 0]
        return (out, conf) if return_conf else out

    def predict_jacobian(self, X, return_conf: bool = False, cutoff: float = 0.001):
        """Predict every row of X with the Jacobian of the prediction, as the C library's ``lwpr_predict_J``.

        Parameters
        ----------
        X : array of shape (n_samples, n_in)
        return_conf : bool, default=False
            Also return the confidence bounds and their Jacobian (``lwpr_predict_JcJ``).
        cutoff : float, default=0.001
            RFs activated at or below this are ignored.

        Returns
        -------
        y : array of shape (n_samples,) or (n_samples, n_out)
            As :meth:`predict`.
        J : array of shape (n_samples, n_in) or (n_samples, n_out, n_in)
            ``J[i, o, j] = d y_o / d x_j`` at row i (the output axis squeezed
            as ``predict`` does when ``n_out`` is 1); 0 where no trusted field
            is active.
        conf, Jconf : when ``return_conf``, the bounds as :meth:`predict` gives
            them and their Jacobian, shaped as y and J (see
            :mod:`lwprfq.lwpr.derivatives` for the value at a bound of 0).
        """
        one = self.__dict__.get("_one_row")
        if (one is not None and not return_conf and type(X) is np.ndarray and X.dtype is _FLOAT64
                and X.shape == one[0] and type(cutoff) is float and 0.0 <= cutoff < 1.0 and X.flags.c_contiguous):
            # a controller's query: one row of a one-output, unit-normalised model, straight to the kernel
            J = np.empty(one[0])
            value = jacobian_one(X, cutoff, one[2], J)
            if value == value:  # NaN: a row that is not finite, which the general path below reports
                y = np.empty(1)  # (and a setitem costs half of np.array([value]))
                y[0] = value
                return y, J
        y, J, conf, Jconf, _ = self._derivatives(X, cutoff, return_conf, False)
        if np.shape(X)[0] == 1 and not return_conf:
            self._prepare_one_row()
        return (y, J, conf, Jconf) if return_conf else (y, J)

    def predict_hessian(self, X, cutoff: float = 0.001):
        """Predict every row of X with the Jacobian and Hessian of the prediction, as ``lwpr_predict_JH``.

        Returns ``(y, J, H)``: y and J as :meth:`predict_jacobian`, ``H[i, o, j, k]
        = d2 y_o / dx_j dx_k``, shape (n_samples, n_out, n_in, n_in), the
        output axis squeezed when ``n_out`` is 1.
        """
        y, J, _, _, H = self._derivatives(X, cutoff, False, True)
        return y, J, H

    def max_activation(self, X):
        """The largest activation of any receptive field (trusted or not) per row and output, as ``lwpr_predict``'s
        ``max_w``: shape (n_samples,) or (n_samples, n_out)."""
        self._require_fitted()
        X = self._check_X(X)
        Xn = np.ascontiguousarray(X / self._ensure_checked()["norm_in"])
        out = np.empty((X.shape[0], self.n_out_))
        kernel = _KERNELS[self.kernel]
        for o, store in enumerate(self.stores_):
            column = np.empty(X.shape[0])
            max_activation_rows(Xn, *all_fields(store, self.n_in_), kernel, column)
            out[:, o] = column
        return out[:, 0] if self.n_out_ == 1 else out

    def _derivatives(self, X, cutoff, with_conf: bool, with_hess: bool):
        """y, J, conf, Jconf, H in the model's units, squeezed like predict (None for what was not asked)."""
        self._require_fitted()
        X = self._check_X(X)
        cutoff = check_number(cutoff, "cutoff", low=0.0, high=1.0, high_open=True)
        checked = self._ensure_checked()
        norm_in, norm_out = checked["norm_in"], checked["norm_out"]
        Xn = np.ascontiguousarray(X / norm_in)
        n, n_in, n_out = X.shape[0], self.n_in_, self.n_out_
        y, J = np.empty((n, n_out)), np.empty((n, n_out, n_in))
        Jconf = np.empty((n, n_out, n_in)) if with_conf else None
        H = np.empty((n, n_out, n_in, n_in)) if with_hess else None
        kernel = _KERNELS[self.kernel]
        for o, store in enumerate(self.stores_):
            key = (id(self.stores_), self.n_data_)  # as _gathered: recomputed once the model learns again
            cached = store.cache.get("field_maps")
            if cached is None or cached[0] != key:
                cached = store.cache["field_maps"] = (key, field_maps(store, self._gathered()[o], n_in))
            centre, metric, table, maps, ss2, gamma, n_used = cached[1]
            yo, Jo = np.empty(n), np.empty((n, n_in))
            co, Jco = np.empty(n), np.empty((n, n_in) if with_conf else (0, n_in))
            Ho = np.empty((n, n_in, n_in) if with_hess else (0, n_in, n_in))
            derivative_rows(Xn, cutoff, kernel, centre, metric, table, maps, ss2, gamma, n_used,
                            with_conf, with_hess, yo, Jo, co, Jco, Ho)
            y[:, o] = yo * norm_out[o]
            J[:, o] = Jo * (norm_out[o] / norm_in)
            if with_conf:
                Jconf[:, o] = Jco * (norm_out[o] / norm_in)
            if with_hess:
                H[:, o] = Ho * (norm_out[o] / np.outer(norm_in, norm_in))
        conf = None
        if with_conf:
            conf = self._predict_checked(X, True, cutoff)[1]
        if n_out == 1:
            y, J = y[:, 0], J[:, 0]
            Jconf = Jconf[:, 0] if with_conf else None
            H = H[:, 0] if with_hess else None
        return y, J, conf, Jconf, H

    def _predict_output(self, o: int, Xn: np.ndarray, cutoff: float, with_conf: bool, out: np.ndarray,
                        conf: np.ndarray) -> np.ndarray:
        """Output o at the normalised rows Xn into ``out`` (and its bounds into ``conf``); returns ``out``."""
        checked = self._ensure_checked()
        store = self.stores_[o]
        prediction.predict_rows(checked["dims"], Xn, cutoff, *self._gathered()[o], store.pvec, store.proj, store.scal,
                       store.nreg, checked["par"], with_conf, out, conf)
        return out


_PARAM_NAMES = frozenset(LWPR._param_names())
#: where predict_rows would write bounds that were not asked for (it writes none)
_NO_CONF = np.empty(0)

#: validated parameter arrays per distinct parameter set (see LWPR._check_params)
_CHECKED: dict = {}


def _params_key(params: dict, n_in: int, n_out: int):
    """A hashable, type-exact image of ``params`` (None if a value has none).

    Types are part of the key: ``meta=1.0`` must not reuse the check of
    ``meta=True``, which it would fail.
    """
    items = []
    for name, value in sorted(params.items()):
        if isinstance(value, np.ndarray):
            frozen = ("array", value.dtype.str, value.shape, value.tobytes())
        elif isinstance(value, (list, tuple)):
            try:
                arr = np.asarray(value, dtype=np.float64)
            except (TypeError, ValueError):
                return None
            frozen = (type(value).__name__, arr.shape, arr.tobytes())
        else:
            try:
                hash(value)
            except TypeError:
                return None
            frozen = (type(value).__name__, value)
        items.append((name, frozen))
    return (n_in, n_out, tuple(items))


def is_plain(model) -> bool:
    """An LWPR itself (no subclass) with one output and unit normalisation.

    The compiled Fitted-Q paths (the on-line pass, the constant-D structure
    cache) drive such models' stores directly.
    """
    if type(model) is not LWPR:
        return False
    p = model.get_params()
    return (
        p["n_out"] in (None, 1)
        and bool(np.all(np.asarray(p["norm_in"]) == 1.0))
        and bool(np.all(np.asarray(p["norm_out"]) == 1.0))
    )


# --- what the package's other learners (replay, online) take of a model ------
# They drive the stores of plain models (see is_plain) with the compiled kernels, from the arrays that the
# model's one place of validation gives; these functions are that interface, so that no module reaches into
# the estimator's private methods.


def kernel_arguments(model: LWPR, n_in: int) -> dict:
    """The validated arrays the kernels take for a single-output ``model`` of ``n_in`` inputs, before fitting.

    ``par`` and ``init`` (see :mod:`._layout`), ``norm_in``, ``norm_out``,
    ``dims``, and work arrays of its own; ``ValueError`` names an impossible parameter.
    """
    return model._check_params(n_in, 1)


def fitted_arguments(model: LWPR) -> dict:
    """:func:`kernel_arguments` of a fitted ``model``, as its own learning and prediction use them."""
    return model._ensure_checked()


def checked_init_D_rows(model: LWPR, rows, X: np.ndarray):
    """``fit``'s ``init_D_rows`` checked against ``X`` (None when not given), as ``fit`` checks it."""
    return model._check_rows(rows, X)


def start_afresh(model: LWPR, n_in: int) -> None:
    """Empty ``model``'s fields for ``n_in`` inputs and one output, as ``fit`` does before learning."""
    model._reset(n_in, 1)


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(np.asarray(a), np.asarray(b))
    return type(a) is type(b) and a == b


def _metric(init_D, n: int, diag_only: bool) -> tuple[np.ndarray, np.ndarray]:
    """D and its upper-triangular Cholesky factor M (D = M^T M)."""
    D = _metric_matrix(init_D, n)
    if not np.allclose(D, D.T, rtol=1e-12, atol=0.0):
        raise ValueError("init_D must be symmetric")
    if diag_only and np.any(D[~np.eye(n, dtype=bool)] != 0.0):
        raise ValueError("init_D must be diagonal when diag_only=True")
    try:
        lower = np.linalg.cholesky(D)
    except np.linalg.LinAlgError:
        raise ValueError("init_D must be positive definite") from None
    if not np.all(np.diag(lower) > 0):
        raise ValueError("init_D must be positive definite")
    return D, lower.T.copy()


def _metric_matrix(init_D, n: int) -> np.ndarray:
    """``init_D`` as an n x n matrix: a number times the identity, a vector on the diagonal, or the matrix."""
    D = np.asarray(init_D, dtype=np.float64) if not isinstance(init_D, str) else None
    if D is None or D.ndim > 2:
        raise ValueError(f"init_D must be a number, a vector or a matrix, got {init_D!r}")
    if not np.all(np.isfinite(D)):
        raise ValueError("init_D must be finite")
    if D.ndim == 0:
        return float(D) * np.eye(n)
    if D.ndim == 1:
        if D.shape != (n,):
            raise ValueError(f"init_D as a vector must have length n_in={n}, got shape {D.shape}")
        return np.diag(D)
    if D.shape != (n, n):
        raise ValueError(f"init_D as a matrix must have shape ({n}, {n}), got {D.shape}")
    return D


def _positive_matrix(value, n: int, name: str) -> np.ndarray:
    a = np.asarray(value, dtype=np.float64)
    if a.ndim == 0:
        a = np.full((n, n), float(a))
    if a.shape != (n, n):
        raise ValueError(f"{name} must be a number or a ({n}, {n}) matrix, got shape {a.shape}")
    if not (np.all(np.isfinite(a)) and np.all(a > 0)):
        raise ValueError(f"{name} must be positive and finite")
    return a


def _positive_vector(value, n: int, name: str) -> np.ndarray:
    a = np.asarray(value, dtype=np.float64)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,):
        raise ValueError(f"{name} must be a number or have length {n}, got shape {a.shape}")
    if not (np.all(np.isfinite(a)) and np.all(a > 0)):
        raise ValueError(f"{name} must be positive and finite")
    return a
