"""Error metrics of the seeds, and a few more.

- :func:`sse`: the pneumatic paper's SSE ([P] = seed 002, §V, Table II),
  ``(1/n) Σ e_l²`` — a mean, despite its name.
- :func:`rmse`, :func:`max_error`.
- :func:`noise_std`: the CRAFT papers' noise measure, the standard deviation
  of an estimate over a common time window (29–31 s in [M] = seed 001, §6,
  Table 1; [S] = seed 000, table "motor 4").
- :func:`best_lag`: the delay of an estimate behind a reference.
- :func:`total_variation`: ``Σ |Δ est|``, a chattering measure.

Common conventions. Time is along ``axis`` (default ``-1``); leading axes are
channels and the result has the shape of the input without ``axis`` (a numpy
scalar for 1-D input). ``est`` and ``ref`` are broadcast together (a 1-D
reference serves every channel). Samples are selected with:

- ``t``: sample times, shape ``(n,)``, finite;
- ``window=(t0, t1)``: keep ``t0 ≤ t ≤ t1`` (needs ``t``; both ends included);
- ``skip``: drop a start-up transient: the first ``skip`` samples (int), or,
  when ``t`` is given, the samples with ``t < t[0] + skip`` (seconds).

Both may be given; a sample is kept if it passes both. Comparisons of times
allow ``1e-9`` of a sampling step, so that ``t = k·h`` computed in floating
point does not lose a window end to rounding.

NaN samples (``nan_policy``): ``'raise'`` (default) raises :class:`ValueError`
with the number of NaN samples in the selection (typical cause: the
start-up NaNs of :func:`homodiff.reference.diop_derivative` — use ``skip``);
``'omit'`` ignores them per channel (a sample is dropped when ``est`` or
``ref`` is NaN; ``n`` is then the number of samples left; a channel with none
left gives NaN); ``'propagate'`` returns NaN for channels containing one.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from . import _dsp
from ._checks import as_signal, normalize_axis

__all__ = ["sse", "rmse", "max_error", "noise_std", "best_lag",
           "total_variation"]

# Slack on time comparisons, in sampling steps: t = k·h in floating point is
# off by ~1e-16 relative, far below this, and a neighbouring sample is a full
# step (1e9 times this) away, so it is never included by mistake.
_TIME_TOL_STEPS = 1e-9
_NAN_POLICIES = ("raise", "omit", "propagate")
# Correlations equal in exact arithmetic (periodic signals, one per period)
# differ by rounding, ~n·eps ≲ 1e-10 for n up to 1e6; distinct peaks of real
# signals differ by far more.
_LAG_TIE_TOL = 1e-9


# ----------------------------------------------------------------- helpers

_real = as_signal
_axis = normalize_axis


def _pair(est, ref, axis):
    """est, ref broadcast together, time moved to the last axis."""
    e = _real(est, "est")
    r = _real(ref, "ref")
    try:
        e, r = np.broadcast_arrays(e, r)
    except ValueError:
        raise ValueError(f"est, ref: shapes {e.shape} and {r.shape} do not broadcast") from None
    ax = _axis(axis, e.ndim)
    return np.moveaxis(e, ax, -1), np.moveaxis(r, ax, -1)


def _nan_policy(nan_policy) -> str:
    if nan_policy not in _NAN_POLICIES:
        raise ValueError(f"nan_policy: must be one of {_NAN_POLICIES}, got {nan_policy!r}")
    return nan_policy


def _selection(n: int, t, window, skip):
    """Boolean mask of the kept samples, and the selected times (or None)."""
    if n < 1:
        raise ValueError("est: must have at least 1 sample along axis, got 0")
    keep = np.ones(n, dtype=bool)
    tt = None
    if t is not None:
        tt = _real(t, "t")
        if tt.ndim != 1 or tt.shape[0] != n:
            raise ValueError(f"t: must have shape ({n},) (the samples along axis), got {tt.shape}")
        if not np.all(np.isfinite(tt)):
            raise ValueError("t: must be finite")
        tol = _TIME_TOL_STEPS * (float(np.median(np.abs(np.diff(tt)))) if n > 1 else 0.0)
    if window is not None:
        if tt is None:
            raise ValueError("window: needs the sample times t (window=(t0, t1) is in seconds)")
        try:
            t0, t1 = (float(v) for v in window)
        except (TypeError, ValueError):
            raise ValueError(f"window: must be a pair of numbers (t0, t1), got {window!r}") from None
        if not (math.isfinite(t0) and math.isfinite(t1) and t0 <= t1):
            raise ValueError(f"window: must be finite with t0 <= t1, got {window!r}")
        keep &= (tt >= t0 - tol) & (tt <= t1 + tol)
    if skip is not None:
        if tt is None:
            if isinstance(skip, bool) or not isinstance(skip, numbers.Integral) or skip < 0:
                raise ValueError(f"skip: without t, must be a number of samples in [0, inf), got {skip!r}")
            keep[: int(skip)] = False
        else:
            try:
                s = float(skip)
            except (TypeError, ValueError):
                raise ValueError(f"skip: with t, must be a time in [0, inf) seconds, got {skip!r}") from None
            if isinstance(skip, bool) or not (math.isfinite(s) and s >= 0.0):
                raise ValueError(f"skip: with t, must be a time in [0, inf) seconds, got {skip!r}")
            keep &= tt >= tt[0] + s - tol
    if not np.any(keep):
        raise ValueError(f"window, skip: leave no samples (window={window!r}, skip={skip!r}, n={n})")
    return keep, (tt[keep] if tt is not None else None)


def _nan_mask(policy: str, arrays, names):
    """Valid-sample mask (or None when no NaN), after applying the policy."""
    nanm = np.zeros(arrays[0].shape, dtype=bool)
    for a in arrays:
        nanm |= np.isnan(a)
    count = int(np.count_nonzero(nanm))
    if count == 0:
        return None
    if policy == "raise":
        raise ValueError(
            f"{', '.join(names)}: {count} NaN sample(s) in the selected samples; "
            "skip the start-up (skip=...) or pass nan_policy='omit' (or 'propagate')")
    return ~nanm


def _scalar(x):
    x = np.asarray(x, dtype=np.float64)
    return x[()] if x.ndim == 0 else x


def _masked_mean(v: np.ndarray, valid, policy: str):
    """Mean along the last axis with the NaN policy (valid None: no NaN)."""
    if valid is None or policy == "propagate":
        return v.mean(axis=-1)
    cnt = valid.sum(axis=-1)
    tot = np.where(valid, v, 0.0).sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(cnt > 0, tot / np.maximum(cnt, 1), np.nan)


def _errors(est, ref, t, window, skip, axis, nan_policy):
    pol = _nan_policy(nan_policy)
    e, r = _pair(est, ref, axis)
    keep, _ = _selection(e.shape[-1], t, window, skip)
    e, r = e[..., keep], r[..., keep]
    valid = _nan_mask(pol, (e, r), ("est", "ref"))
    return e - r, valid, pol


# ------------------------------------------------------------------ metrics

_COMMON = """Parameters
    ----------
    est, ref : array_like
        Estimate and reference (broadcast together); time along ``axis``.
    t : array_like, optional
        Sample times, shape ``(n,)``.
    window : (float, float), optional
        Keep ``t0 ≤ t ≤ t1`` (needs ``t``).
    skip : int or float, optional
        Drop the first ``skip`` samples, or (with ``t``) the first ``skip``
        seconds.
    axis : int
        Time axis.
    nan_policy : {'raise', 'omit', 'propagate'}
        See the module docstring.
"""


def _common_doc(f):
    """Insert the shared parameter section where the docstring says %(common)s."""
    f.__doc__ = f.__doc__.replace("%(common)s", _COMMON.rstrip())
    return f


@_common_doc
def sse(est, ref, *, t=None, window=None, skip=None, axis=-1, nan_policy="raise"):
    """SSE of the pneumatic seed: the *mean* squared error.

    .. math:: \\mathrm{SSE}(e) = \\frac{1}{n} \\sum_{l=1}^{n} e_l^2, \\qquad e = \\text{est} - \\text{ref},

    "Sum of Square Error" in [P] (§V, after Fig. 3; Table II), where ``n`` is
    the file size (100000 samples at h = 0.2 ms, 100 at h = 0.2 s); here ``n``
    is the number of selected samples.

    %(common)s

    Returns
    -------
    numpy.float64 or numpy.ndarray
        One value per channel.

    Examples
    --------
    >>> from homodiff.metrics import sse
    >>> float(sse([1.0, 2.0, 3.0], [1.0, 1.0, 1.0]))   # (0 + 1 + 4) / 3
    1.6666666666666667
    """
    e, valid, pol = _errors(est, ref, t, window, skip, axis, nan_policy)
    return _scalar(_masked_mean(e * e, valid, pol))


@_common_doc
def rmse(est, ref, *, t=None, window=None, skip=None, axis=-1, nan_policy="raise"):
    """Root-mean-square error, ``sqrt(SSE)`` (see :func:`sse`).

    %(common)s

    Examples
    --------
    >>> from homodiff.metrics import rmse
    >>> float(rmse([3.0, -3.0, 3.0, -3.0], [0.0, 0.0, 0.0, 0.0]))
    3.0
    """
    return _scalar(np.sqrt(sse(est, ref, t=t, window=window, skip=skip, axis=axis,
                               nan_policy=nan_policy)))


@_common_doc
def max_error(est, ref, *, t=None, window=None, skip=None, axis=-1, nan_policy="raise"):
    """Largest absolute error, ``max_l |est_l − ref_l|``.

    %(common)s

    Examples
    --------
    >>> from homodiff.metrics import max_error
    >>> float(max_error([1.0, -4.0, 2.0], [0.0, 0.0, 0.0]))
    4.0
    """
    e, valid, pol = _errors(est, ref, t, window, skip, axis, nan_policy)
    a = np.abs(e)
    if valid is None or pol == "propagate":
        return _scalar(a.max(axis=-1))
    m = np.where(valid, a, -np.inf).max(axis=-1)
    return _scalar(np.where(np.isneginf(m), np.nan, m))


def noise_std(est, *, t=None, window=None, skip=None, axis=-1, ddof=0, detrend=None,
              nan_policy="raise"):
    """Standard deviation of an estimate over a time window (noise measure).

    The CRAFT papers measure noise sensitivity by "the standard deviation"
    of the estimated velocity and acceleration in the common window 29–31 s
    ([M] §6 and Table 1; [S], table "motor 4": BD 0.032, SIHD-1 0.017,
    SIHD-2 0.017 rad/s). They say nothing of detrending, so the default is the
    plain standard deviation (``detrend=None``), about the window mean:

    .. math:: \\sigma = \\sqrt{\\frac{1}{n - \\text{ddof}} \\sum_l (x_l - \\bar x)^2}.

    Parameters
    ----------
    est : array_like
        The estimate; time along ``axis``.
    t, window, skip, axis, nan_policy
        As for :func:`sse` (``window=(29.0, 31.0)`` with ``t`` for the seeds).
    ddof : int
        In [0, n − 1]. 0 (numpy's default) divides by ``n``; 1 is MATLAB's
        ``std`` (relative difference ``sqrt(n/(n−1)) − 1``, 2.5e-4 for the
        2001 samples of 29–31 s at 1 ms).
    detrend : {None, 'linear'}
        ``'linear'``: deviation about the least-squares line in time (in the
        sample index without ``t``), for windows where the true signal is not
        constant (the line then removes the signal, not the noise).

    Returns
    -------
    numpy.float64 or numpy.ndarray
        One value per channel.

    Examples
    --------
    >>> from homodiff.metrics import noise_std
    >>> float(noise_std([1.0, 3.0, 1.0, 3.0]))                      # about the mean 2
    1.0
    >>> float(noise_std([0.0, 1.0, 2.0, 3.0], detrend="linear"))    # a pure line
    0.0
    """
    pol = _nan_policy(nan_policy)
    x = _real(est, "est")
    ax = _axis(axis, x.ndim)
    x = np.moveaxis(x, ax, -1)
    keep, tsel = _selection(x.shape[-1], t, window, skip)
    x = x[..., keep]
    if detrend not in (None, "linear"):
        raise ValueError(f"detrend: must be None or 'linear', got {detrend!r}")
    n = x.shape[-1]
    if isinstance(ddof, bool) or not isinstance(ddof, numbers.Integral) or not 0 <= ddof < n:
        raise ValueError(f"ddof: must be an integer in [0, {n - 1}] (n - 1 selected samples), got {ddof!r}")
    valid = _nan_mask(pol, (x,), ("est",))
    if valid is None or pol == "propagate":
        valid = np.ones(x.shape, dtype=bool)
    w = valid.astype(np.float64)
    xv = np.where(valid, x, 0.0)
    cnt = w.sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        if pol == "propagate":
            xv = x                                   # NaN flows into the sums
        mean = (w * xv).sum(axis=-1) / cnt
        res = xv - mean[..., None]
        if detrend == "linear":
            s = tsel if tsel is not None else np.arange(n, dtype=np.float64)
            s = s - s.mean()                         # centred abscissa: well conditioned
            sm = (w * s).sum(axis=-1) / cnt          # weighted mean of s per channel
            sc = s - sm[..., None]
            slope = (w * sc * res).sum(axis=-1) / (w * sc * sc).sum(axis=-1)
            res = res - slope[..., None] * sc
        var = (w * res * res).sum(axis=-1) / (cnt - ddof)
        out = np.where(cnt - ddof > 0, np.sqrt(var), np.nan)
    return _scalar(out)


def best_lag(est, ref, *, h=None, max_lag=None, axis=-1, subsample=False):
    """Delay of ``est`` behind ``ref`` that maximises their correlation.

    For each lag ``L`` with ``|L| ≤ max_lag`` the Pearson correlation of the
    overlapping pairs ``(est_k, ref_{k−L})`` is computed (cross-products by
    FFT (``homodiff._dsp.fftconvolve``) over channels; segment means and energies by
    cumulative sums). Normalising by each lag's own overlap removes the bias
    of the raw cross-correlation towards lag 0. The lag of the largest
    (positive) correlation is returned: positive means ``est`` lags behind
    ``ref`` (``est_k ≈ ref_{k−L}``). Ties (a periodic signal, equally
    correlated at every period) go to the smallest ``|L|``; for noisy
    periodic signals keep ``max_lag`` below half a period.

    Parameters
    ----------
    est, ref : array_like
        Broadcast together; time along ``axis``; no NaN.
    h : float, optional
        Sampling period in (0, inf): if given, lags (and ``max_lag``) are in
        seconds, otherwise in samples.
    max_lag : int or float, optional
        Largest lag searched; at most ``n − 2`` samples (an overlap of at
        least 2 samples). Default ``(n − 1) // 2``: at least half the record
        overlaps (short overlaps give spuriously high correlations).
    axis : int
        Time axis.
    subsample : bool
        Refine by a parabola through the correlation at ``L − 1, L, L + 1``
        (result then a float, within ±0.5 sample of the integer lag).

    Returns
    -------
    int or float, or an array of them (one per channel)
        Integer samples (``h`` None, ``subsample`` False), else float.

    Examples
    --------
    >>> import numpy as np
    >>> from homodiff.metrics import best_lag
    >>> k = np.arange(400)
    >>> int(best_lag(np.sin(0.05 * (k - 7)), np.sin(0.05 * k)))
    7
    """
    e, r = _pair(est, ref, axis)
    n = e.shape[-1]
    if n < 2:
        raise ValueError(f"est, ref: need at least 2 samples along axis, got {n}")
    if np.isnan(e).any() or np.isnan(r).any() or not (np.isfinite(e).all() and np.isfinite(r).all()):
        raise ValueError("est, ref: must be finite (no NaN or inf) for best_lag")
    if not isinstance(subsample, (bool, np.bool_)):
        raise ValueError(f"subsample: must be True or False, got {subsample!r}")
    hh = None
    if h is not None:
        try:
            hh = float(h)
        except (TypeError, ValueError):
            raise ValueError(f"h: must be a number in (0, inf), got {h!r}") from None
        if not (math.isfinite(hh) and hh > 0.0):
            raise ValueError(f"h: must be in (0, inf), got {h!r}")
    unit = "s" if hh is not None else "samples"
    top = n - 2
    if max_lag is None:
        L = (n - 1) // 2
    else:
        try:
            ml = float(max_lag)
        except (TypeError, ValueError):
            raise ValueError(f"max_lag: must be a number in [0, {top}] samples, got {max_lag!r}") from None
        if hh is None and not (isinstance(max_lag, numbers.Integral) and not isinstance(max_lag, bool)):
            raise ValueError(f"max_lag: without h, must be an integer number of samples in [0, {top}], got {max_lag!r}")
        L = int(round(ml / hh)) if hh is not None else int(ml)
        if not (math.isfinite(ml) and 0 <= L <= top):
            lim = f"{top * hh} {unit}" if hh is not None else f"{top} {unit}"
            raise ValueError(f"max_lag: must be in [0, {lim}] (overlap of 2 samples at least), got {max_lag!r}")

    lead = e.shape[:-1]
    x = e.reshape(-1, n)
    y = r.reshape(-1, n)
    x = x - x.mean(axis=-1, keepdims=True)         # global centring: less cancellation below
    y = y - y.mean(axis=-1, keepdims=True)
    lags_all = _dsp.correlation_lags(n, n)
    sel = np.abs(lags_all) <= L
    lags = lags_all[sel]
    sxy = _dsp.fftconvolve(x, y[:, ::-1])[:, sel]
    # Overlap of lag l: est[a:b] with ref[a−l:b−l]; sums by cumulative sums.
    a = np.maximum(lags, 0)
    b = np.minimum(n, n + lags)
    m = (b - a).astype(np.float64)

    def seg(c, lo, hi):
        return c[:, hi] - c[:, lo]

    zeros = np.zeros((x.shape[0], 1))
    cx, cxx = (np.concatenate([zeros, np.cumsum(v, axis=-1)], axis=-1) for v in (x, x * x))
    cy, cyy = (np.concatenate([zeros, np.cumsum(v, axis=-1)], axis=-1) for v in (y, y * y))
    sx, sxx = seg(cx, a, b), seg(cxx, a, b)
    sy, syy = seg(cy, a - lags, b - lags), seg(cyy, a - lags, b - lags)
    cov = sxy - sx * sy / m
    vx = sxx - sx * sx / m
    vy = syy - sy * sy / m
    den = vx * vy
    ok = den > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = np.where(ok, cov / np.sqrt(np.where(ok, den, 1.0)), -np.inf)
    bad = ~np.isfinite(corr).any(axis=-1)
    if bad.any():
        raise ValueError("est, ref: a channel is constant over every overlap; its lag is undefined")
    # Ties (a periodic signal correlates equally at every period): the
    # smallest |lag| among the lags within _LAG_TIE_TOL of the best.
    best = corr.max(axis=-1, keepdims=True)
    near = corr >= best - _LAG_TIE_TOL
    j = np.argmin(np.where(near, np.abs(lags), np.iinfo(np.int64).max), axis=-1)
    lag = lags[j].astype(np.float64)
    if subsample:
        rows = np.arange(corr.shape[0])
        inner = (j > 0) & (j < lags.size - 1)
        jm, jp = np.clip(j - 1, 0, lags.size - 1), np.clip(j + 1, 0, lags.size - 1)
        c0, cm, cp = corr[rows, j], corr[rows, jm], corr[rows, jp]
        inner &= np.isfinite(cm) & np.isfinite(cp)
        curv = cm - 2.0 * c0 + cp
        with np.errstate(invalid="ignore", divide="ignore"):
            delta = np.where(inner & (curv < 0), 0.5 * (cm - cp) / np.where(curv < 0, curv, -1.0), 0.0)
        lag = lag + np.clip(delta, -0.5, 0.5)
    lag = lag.reshape(lead)
    if hh is not None:
        return _scalar(lag * hh)
    if subsample:
        return _scalar(lag)
    out = lag.astype(np.int64)
    return out[()] if out.ndim == 0 else out


def total_variation(est, *, t=None, window=None, skip=None, axis=-1, per_second=False, h=None,
                    nan_policy="raise"):
    """Total variation ``Σ_k |est_{k+1} − est_k|`` over the selected samples.

    A chattering measure: a smooth estimate's total variation is that of the
    true signal; chattering and noise add ``2·amplitude`` per oscillation.
    With ``per_second=True`` it is divided by the duration of the selection
    (``t_last − t_first``, or ``(n − 1)·h`` without ``t``), giving a rate that
    does not depend on the record length (units of ``est`` per second).

    Parameters
    ----------
    est : array_like
        The estimate; time along ``axis``.
    t, window, skip, axis
        As for :func:`sse`.
    per_second : bool
        Normalise by the duration (needs ``t`` or ``h``).
    h : float, optional
        Sampling period in (0, inf), for ``per_second`` without ``t``.
    nan_policy : {'raise', 'omit', 'propagate'}
        ``'omit'`` drops the differences touching a NaN sample (the duration
        stays that of the whole selection).

    Returns
    -------
    numpy.float64 or numpy.ndarray
        One value per channel (0 for a single sample).

    Examples
    --------
    >>> from homodiff.metrics import total_variation
    >>> float(total_variation([0.0, 1.0, -1.0, 0.0]))           # 1 + 2 + 1
    4.0
    >>> float(total_variation([0.0, 1.0, -1.0, 0.0], per_second=True, h=0.5))  # 4 / 1.5 s
    2.6666666666666665
    """
    pol = _nan_policy(nan_policy)
    if not isinstance(per_second, (bool, np.bool_)):
        raise ValueError(f"per_second: must be True or False, got {per_second!r}")
    x = _real(est, "est")
    ax = _axis(axis, x.ndim)
    x = np.moveaxis(x, ax, -1)
    keep, tsel = _selection(x.shape[-1], t, window, skip)
    x = x[..., keep]
    duration = None
    if per_second:
        if tsel is not None and h is not None:
            raise ValueError("h, t: give only one of them for per_second (t sets the duration)")
        if tsel is not None:
            duration = float(tsel[-1] - tsel[0])
        elif h is not None:
            try:
                hh = float(h)
            except (TypeError, ValueError):
                raise ValueError(f"h: must be a number in (0, inf), got {h!r}") from None
            if not (math.isfinite(hh) and hh > 0.0):
                raise ValueError(f"h: must be in (0, inf), got {h!r}")
            duration = (x.shape[-1] - 1) * hh
        else:
            raise ValueError("per_second: needs the times t or the sampling period h")
        if not duration > 0:
            raise ValueError("per_second: the selection must span a positive duration (2 samples at least)")
    elif h is not None:
        raise ValueError("h: only used with per_second=True")
    _nan_mask(pol, (x,), ("est",))
    d = np.abs(np.diff(x, axis=-1))
    if pol == "omit":
        d = np.where(np.isnan(d), 0.0, d)
    tv = d.sum(axis=-1)
    if duration is not None:
        tv = tv / duration
    return _scalar(tv)
