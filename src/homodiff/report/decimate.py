"""Decimation for display that keeps the extremes.

A trace of n samples is cut into ``buckets`` runs of consecutive samples;
each run is shown by its smallest and its largest sample, in the order they
occur, at their own times. So every peak, spike, stop and divergence of the
full trace is on the page (a stride would skip them), while the number of
points drawn is bounded by 2 * buckets whatever n is.
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["Decimated", "minmax_indices", "decimate"]


@dataclasses.dataclass(frozen=True)
class Decimated:
    """``x``, ``y`` to draw; ``n`` samples they stand for; ``decimated``:
    whether points were left out (then ``x``, ``y`` are min/max per bucket)."""

    x: np.ndarray
    y: np.ndarray
    n: int
    decimated: bool


def minmax_indices(y: np.ndarray, buckets: int) -> np.ndarray:
    """Sorted indices of the smallest and largest finite sample of each of
    ``buckets`` runs of consecutive samples of ``y`` (1-D). A run without a
    finite sample contributes its first index (a NaN there breaks the line,
    as the gap in the data does). ``len(y) <= 2 * buckets``: every index."""
    y = np.asarray(y, dtype=np.float64)
    if y.ndim != 1:
        raise ValueError(f"y: must be one-dimensional, got shape {y.shape}")
    if buckets < 1:
        raise ValueError(f"buckets: must be >= 1, got {buckets}")
    n = y.size
    if n <= 2 * buckets:
        return np.arange(n)
    size = -(-n // buckets)  # ceil: every bucket but the last holds `size` samples
    nb = -(-n // size)
    pad = nb * size - n
    finite = np.isfinite(y)
    lo = np.where(finite, y, np.inf)
    hi = np.where(finite, y, -np.inf)
    if pad:
        lo = np.concatenate([lo, np.full(pad, np.inf)])
        hi = np.concatenate([hi, np.full(pad, -np.inf)])
    lo = lo.reshape(nb, size)
    hi = hi.reshape(nb, size)
    base = np.arange(nb) * size
    imin = base + np.argmin(lo, axis=1)
    imax = base + np.argmax(hi, axis=1)
    empty = ~np.isfinite(lo.min(axis=1))
    imin[empty] = base[empty]
    imax[empty] = base[empty]
    both = np.stack([np.minimum(imin, imax), np.maximum(imin, imax)], axis=1).reshape(-1)
    return np.unique(np.minimum(both, n - 1))


def decimate(x: np.ndarray, y: np.ndarray, buckets: int) -> Decimated:
    """``(x, y)`` (1-D, same length) reduced to the min and max of
    ``buckets`` runs (:func:`minmax_indices`)."""
    x = np.asarray(x)
    y = np.asarray(y, dtype=np.float64)
    if x.shape != y.shape:
        raise ValueError(f"x and y: must have the same shape, got {x.shape} and {y.shape}")
    idx = minmax_indices(y, buckets)
    return Decimated(x[idx], y[idx], int(y.size), bool(idx.size < y.size))
