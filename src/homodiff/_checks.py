"""Argument checks shared by the pure-numpy modules (reference, metrics):
one wording for every error, each naming the parameter."""

from __future__ import annotations

import math
import numbers

import numpy as np


def as_signal(y, name: str = "y") -> np.ndarray:
    """``y`` as a real float64 array with at least one dimension."""
    try:
        arr = np.asarray(y)
    except Exception as exc:  # ragged lists and the like
        raise ValueError(f"{name}: must be an array of real numbers ({exc})") from None
    if arr.dtype == object or arr.dtype.kind not in "biuf":
        raise ValueError(f"{name}: must be an array of real numbers, got dtype {arr.dtype}")
    if arr.ndim == 0:
        raise ValueError(f"{name}: must have at least one dimension (samples), got a scalar")
    return arr.astype(np.float64, copy=False)


def normalize_axis(axis, ndim: int, name: str = "axis") -> int:
    """``axis`` as an index in [0, ndim)."""
    if isinstance(axis, bool) or not isinstance(axis, numbers.Integral):
        raise ValueError(f"{name}: must be an integer in [-{ndim}, {ndim - 1}], got {axis!r}")
    axis = int(axis)
    if not -ndim <= axis < ndim:
        raise ValueError(f"{name}: must be in [-{ndim}, {ndim - 1}], got {axis}")
    return axis % ndim


def positive(name: str, value) -> float:
    """``value`` as a finite float > 0."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a number in (0, inf), got {value!r}") from None
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name}: must be in (0, inf), got {value!r}")
    return v
