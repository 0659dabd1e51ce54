"""Summaries of repeated measurements: median with spread."""
from __future__ import annotations

import math

import numpy as np


def summary(values) -> dict:
    """Median, quartiles and extremes of repeated figures (NaNs dropped).

    Every figure of the report is a median over repetitions; the spread is
    the interquartile range [q1, q3] and the min-max range.
    """
    a = np.asarray(list(values), dtype=float)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return {"median": math.nan, "q1": math.nan, "q3": math.nan,
                "min": math.nan, "max": math.nan, "n": 0}
    q1, med, q3 = np.percentile(a, [25, 50, 75])
    return {"median": float(med), "q1": float(q1), "q3": float(q3),
            "min": float(a.min()), "max": float(a.max()), "n": int(a.size)}


def fmt(s: dict, digits: int = 3, spread: str = "iqr") -> str:
    """'median [q1–q3]' (or min–max) with `digits` significant digits."""
    if not s or s.get("n", 0) == 0 or s.get("median") is None or not math.isfinite(s["median"]):
        return "n/a"
    m = num(s["median"], digits)
    if s["n"] == 1:
        return m
    lo, hi = (s["q1"], s["q3"]) if spread == "iqr" else (s["min"], s["max"])
    return f"{m} [{num(lo, digits)}–{num(hi, digits)}]"


def num(x: float, digits: int = 3) -> str:
    """A number with `digits` significant digits, plain or scientific."""
    if x is None or not math.isfinite(x):
        return "n/a"
    if x == 0:
        return "0"
    ax = abs(x)
    if 1e-3 <= ax < 1e5:
        return f"{x:.{digits}g}"
    return f"{x:.{max(digits - 1, 0)}e}"


def ratio_summary(num_values, den_values) -> dict:
    """Summary of per-repetition ratios num[r]/den[r] (same repetition, so
    the two figures saw the same state of the machine)."""
    a = np.asarray(list(num_values), dtype=float)
    b = np.asarray(list(den_values), dtype=float)
    k = min(a.size, b.size)
    return summary(a[:k] / b[:k])
