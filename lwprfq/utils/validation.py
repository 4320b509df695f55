"""Checks of user input shared by the library: one message style everywhere."""

from __future__ import annotations

import numbers

import numpy as np


def as_float_array(a, name: str, ndim: int | tuple[int, ...]) -> np.ndarray:
    """``a`` as a C-contiguous float64 array of the given dimension(s).

    Raises ``ValueError`` for complex data, a wrong number of dimensions, or
    NaN/inf entries, and ``TypeError`` for entries that are not numbers.
    """
    if hasattr(a, "toarray") and hasattr(a, "nnz"):
        raise TypeError(f"{name}: sparse input is not supported; pass a dense array, e.g. {name}.toarray()")
    arr = np.asarray(a)
    if np.iscomplexobj(arr):
        raise ValueError(f"{name}: Complex data not supported")
    if arr.dtype.kind not in "biuf":
        arr = arr.astype(np.float64)  # raises TypeError for non-numbers
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    ndims = (ndim,) if isinstance(ndim, int) else ndim
    if arr.ndim not in ndims:
        want = " or ".join(f"{d}-D" for d in ndims)
        hint = "; Reshape your data with x.reshape(1, -1) for a single sample" if 2 in ndims and arr.ndim == 1 else ""
        raise ValueError(f"{name} must be {want}, got an array of shape {arr.shape}{hint}")
    check_finite(arr, name)
    return arr


def check_finite(arr: np.ndarray, name: str) -> None:
    """Raise ``ValueError`` naming the first NaN or inf entry of ``arr``."""
    if not np.isfinite(arr).all():
        bad = np.argwhere(~np.isfinite(arr))[0]
        where = ", ".join(str(int(i)) for i in bad)
        value = arr[tuple(bad)]
        kind = "NaN" if np.isnan(value) else "inf"
        raise ValueError(f"{name} contains {kind} at index ({where}); inputs must be finite")


def check_number(value, name: str, *, low=None, high=None, low_open=False, high_open=False, integer=False):
    """Return ``value`` as a float (or int) after checking it lies in range."""
    kinds = numbers.Integral if integer else numbers.Real
    if isinstance(value, bool) or not isinstance(value, kinds):
        what = "an integer" if integer else "a real number"
        raise ValueError(f"{name} must be {what}, got {value!r}")
    if not np.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    bad_low = low is not None and (value <= low if low_open else value < low)
    bad_high = high is not None and (value >= high if high_open else value > high)
    if bad_low or bad_high:
        lb = "(" if low_open else "["
        hb = ")" if high_open else "]"
        lo = "-inf" if low is None else repr(low)
        hi = "inf" if high is None else repr(high)
        raise ValueError(f"{name} must lie in {lb}{lo}, {hi}{hb}, got {value!r}")
    return int(value) if integer else float(value)


def as_generator(random_state) -> np.random.Generator:
    """A ``numpy.random.Generator`` from None, a seed, a SeedSequence or a Generator."""
    if isinstance(random_state, np.random.Generator):
        return random_state
    return np.random.default_rng(random_state)
