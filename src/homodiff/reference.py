"""Reference (non-homogeneous) derivative estimators.

These are the estimators the homogeneous differentiators are compared with:

- :func:`backward_difference`: the seeds' BD, ``v_k = (y_k − y_{k−1}) / h``.
- :func:`diop_weights`, :func:`diop_derivative`: the least-squares polynomial
  interpolation of Diop et al. used as the offline reference of the
  Mechanics & Industry paper ([M] = seed 001, §5.3, eq. 28–30), with its delay
  (centred, causal or in between) as a parameter.
- :func:`savgol_weights`, :func:`savgol_causal`: causal Savitzky–Golay
  differentiator of any degree (end-point evaluation of the least-squares
  polynomial), every derivative.
- :func:`kalman_derivative`: causal Kalman filter of order 1–3 (constant
  velocity, acceleration, jerk), regular or irregular sampling, NaN samples
  skipped.
- :func:`alpha_beta_gains`, :func:`alpha_beta_derivative`: the fixed-gain
  α-β(-γ) observer (orders 1–3), gains direct, from Kalata's tracking index or
  from a noise ratio.

The Kalman filter and the α-β observer are the order-matched linear peers of
the homogeneous differentiators; their recursion runs in the C core
(``homodiff/linear.h``, one filter per channel, GIL released); the others are
pure numpy. All work along
``axis`` (default ``-1``, time last) of arrays with any leading channels, and
follow the time convention of ``docs/methods.md``: the value returned at index
``k`` uses samples up to ``y_k`` only (the centred Diop estimate is the one
exception, and says so). Parameter errors raise :class:`ValueError` naming the
parameter and its allowed range before anything is computed.
"""

from __future__ import annotations

import dataclasses
import math
import numbers

import numpy as np

from . import _dsp
from ._checks import as_signal, normalize_axis, positive

__all__ = ["backward_difference", "diop_weights", "diop_derivative",
           "savgol_weights", "savgol_causal", "kalman_derivative", "KalmanResult",
           "alpha_beta_gains", "alpha_beta_derivative", "AlphaBetaResult", "LinearState"]

# Tolerance on the symmetry and on negative eigenvalues of a user P0, relative
# to its largest entry (rounding of a covariance computed elsewhere).
_COV_RTOL = 1e-10


# ----------------------------------------------------------------- validation

_signal = as_signal
_axis = normalize_axis
_positive = positive


def _integer(name: str, value, lo: int, hi: int | None = None) -> int:
    rng = f"[{lo}, {hi}]" if hi is not None else f"[{lo}, inf)"
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name}: must be an integer in {rng}, got {value!r}")
    v = int(value)
    if v < lo or (hi is not None and v > hi):
        raise ValueError(f"{name}: must be in {rng}, got {v}")
    return v


def _bool(name, value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name}: must be True or False, got {value!r}")
    return bool(value)


def _sample_times(t, shape, ax: int, n: int) -> np.ndarray:
    """Checked time stamps, time last: shape ``(n,)`` or the shape of ``y``
    (moved like ``y``); finite and strictly increasing."""
    tt = _signal(t, "t")
    if tt.ndim == 1:
        if tt.shape[0] != n:
            raise ValueError(f"t: must have {n} samples (the length of y along axis), got {tt.shape[0]}")
    else:
        if tt.shape != tuple(shape):
            raise ValueError(f"t: must have shape ({n},) or the shape of y, got {tt.shape}")
        tt = np.moveaxis(tt, ax, -1)
    if not np.all(np.isfinite(tt)):
        raise ValueError("t: must be finite")
    if np.any(np.diff(tt, axis=-1) <= 0):
        raise ValueError("t: must be strictly increasing along axis")
    return tt


def _fir_causal(y_last: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Causal FIR ``out_k = Σ_m b[m] y_{k−m}`` along the last axis.

    The first ``len(b) − 1`` outputs (window not yet full) are NaN. A NaN
    sample only spoils the ``len(b)`` outputs whose window contains it.
    """
    n = y_last.shape[-1]
    out = np.full(y_last.shape, np.nan)
    if n >= b.size:
        out[..., b.size - 1:] = _dsp.fir_filter(b, y_last)[..., b.size - 1:]
    return out


# ---------------------------------------------------------- backward difference

def backward_difference(y, h=None, *, t=None, axis=-1):
    """Backward difference (the seeds' BD), one sample of delay.

    .. math:: v_k = \\frac{y_k - y_{k-1}}{h_k}, \\qquad v_0 = 0,

    with ``h_k = h`` (regular sampling) or ``h_k = t_k − t_{k−1}`` (time
    stamps). This is the "BD" of the CRAFT slides ([S], Table of σ) and paper
    ([M], Table 1; MATLAB ``diff``) and of docs/methods.md ("BD").

    Parameters
    ----------
    y : array_like
        Samples; time along ``axis``, any leading channels.
    h : float, optional
        Sampling period, in (0, inf). Give exactly one of ``h`` and ``t``.
    t : array_like, optional
        Sample times, strictly increasing: shape ``(n,)`` (shared by all
        channels) or the shape of ``y``.
    axis : int
        Time axis of ``y`` (and of ``t`` if it has the shape of ``y``).

    Returns
    -------
    numpy.ndarray
        Velocity estimates, the shape of ``y``. The first sample has no
        predecessor and is set to 0 (the default start ``z2 = 0`` of every
        method in docs/methods.md). A NaN sample ``y_k`` makes ``v_k`` and
        ``v_{k+1}`` NaN and nothing else (NaN propagates, it is not filled).

    Examples
    --------
    >>> from homodiff.reference import backward_difference
    >>> backward_difference([0.0, 1.0, 4.0, 9.0], h=0.5)
    array([ 0.,  2.,  6., 10.])
    >>> backward_difference([0.0, 1.0, 3.0], t=[0.0, 0.5, 1.5])
    array([0., 2., 2.])
    """
    y = _signal(y)
    ax = _axis(axis, y.ndim)
    shape = y.shape
    y = np.moveaxis(y, ax, -1)
    n = y.shape[-1]
    if n < 1:
        raise ValueError("y: must have at least 1 sample along axis, got 0")
    if (h is None) == (t is None):
        raise ValueError("h, t: give exactly one of the sampling period h and the times t")
    if h is not None:
        dt = _positive("h", h)
    else:
        dt = np.diff(_sample_times(t, shape, ax, n), axis=-1)
    v = np.zeros(y.shape)
    v[..., 1:] = np.diff(y, axis=-1) / dt
    return np.moveaxis(v, -1, ax)


# --------------------------------------------------------------- Diop et al.

def _delay_samples(delay, window: int) -> float:
    if isinstance(delay, str):
        if delay in ("centre", "center"):
            return window / 2.0
        if delay == "end":
            return 0.0
        raise ValueError(f"delay: must be 'centre', 'end' or a number of samples in [0, {window}], got {delay!r}")
    try:
        d = float(delay)
    except (TypeError, ValueError):
        raise ValueError(f"delay: must be 'centre', 'end' or a number of samples in [0, {window}], got {delay!r}") from None
    if isinstance(delay, bool) or not (0.0 <= d <= window):
        raise ValueError(f"delay: must be in [0, {window}] samples (the window), got {delay!r}")
    return d


def diop_weights(window, degree, order=1, *, h=1.0, delay="centre"):
    """FIR weights of Diop et al.'s polynomial-interpolation differentiator.

    On the ``w + 1`` samples ``y_{k−w}, …, y_k`` (``w`` = ``window``, the
    window lasts ``w·h`` seconds: [M] §5.3, after eq. 28) fit by least squares
    ([M] eq. 29) the polynomial

    .. math:: p(t) = \\sum_{n=0}^{N} c_n (t - t^*)^n, \\qquad N = \\text{degree} \\le w,

    and estimate the ``i``-th derivative at ``t*`` by ``i!·c_i`` ([M] eq. 30).
    The estimate is linear in the samples, so it is the FIR filter
    ``Σ_m weights[m] · y_{k−m}``; its weights are computed here once (SVD
    pseudo-inverse of the Vandermonde matrix in ``(t − t*) / (w·h) ∈ [−1, 1]``,
    well conditioned, then scaled back by ``(w·h)^−i``).

    Parameters
    ----------
    window : int
        ``w`` in [1, inf): the number of sampling *intervals* in the window;
        the window holds ``w + 1`` samples (so ``len(weights) == w + 1``).
    degree : int
        ``N`` in [0, w]: polynomial degree (``N < w + 1``: least squares, not
        under-determined; ``N = w`` interpolates exactly).
    order : int
        ``i`` in [0, N]: derivative order (0 gives the smoothed position).
    h : float
        Sampling period in (0, inf); the weights scale as ``h^−i``.
    delay : {'centre', 'end'} or float
        Where ``t*`` is, in samples before the newest one ``t_k``:
        ``'centre'`` (``w/2``; the offline reference of [M], non-causal
        when re-aligned to ``t*``), ``'end'`` (0: causal, ``t* = t_k``), or a
        number in ``[0, w]``. More delay, less error (the centre is best).

    Returns
    -------
    numpy.ndarray, shape (w + 1,)
        ``weights[m]`` multiplies ``y_{k−m}`` (newest first: this is
        ``b`` of :func:`scipy.signal.lfilter`). For any polynomial of degree
        ``≤ N`` the filter returns its ``i``-th derivative at ``t*`` exactly.

    Examples
    --------
    Three samples, straight line, slope at the centre: the central difference.

    >>> from homodiff.reference import diop_weights
    >>> diop_weights(2, 1, h=0.5).round(12) + 0.0   # (+ 0.0 turns -0. into 0.)
    array([ 1.,  0., -1.])
    >>> diop_weights(1, 1, delay="end")      # N = w = 1: the backward difference
    array([ 1., -1.])
    """
    w = _integer("window", window, 1)
    deg = _integer("degree", degree, 0, w)
    i = _integer("order", order, 0, deg)
    hh = _positive("h", h)
    d = _delay_samples(delay, w)
    m = np.arange(w + 1)
    u = (d - m) / w                                  # (t_{k−m} − t*) / (w h)
    vander = u[:, None] ** np.arange(deg + 1)[None, :]
    a_i = np.linalg.pinv(vander)[i]                  # coefficient of u^i, per sample
    return math.factorial(i) * a_i / (w * hh) ** i


def diop_derivative(y, h, *, window, degree, order=1, delay="centre", align=False, axis=-1):
    """Diop et al.'s polynomial-interpolation derivative ([M] §5.3, eq. 28–30).

    Applies :func:`diop_weights` as a causal FIR filter along ``axis``.

    Time convention. Output ``k`` is computed from ``y_{k−w}, …, y_k`` and is
    the estimate of the derivative at ``t* = t_k − d·h`` (``d`` = the delay
    in samples): with ``align=False`` (default) it is what a real-time user
    has at ``t_k`` (``d·h`` seconds late). With ``align=True`` the result is
    shifted back by ``d`` samples so that output ``k`` estimates the
    derivative *at* ``t_k`` (offline use, e.g. the centred reference of [M]):
    this needs an integer delay (for ``'centre'``, an even ``window``).

    Parameters
    ----------
    y : array_like
        Samples, regular period ``h``; time along ``axis``.
    h : float
        Sampling period in (0, inf).
    window, degree, order, delay
        As in :func:`diop_weights` (``window`` = ``w``, ``w + 1`` samples).
    align : bool
        Shift estimates back to the time they estimate (see above).
    axis : int
        Time axis.

    Returns
    -------
    numpy.ndarray
        The shape of ``y``. NaN where the window is not full: the first ``w``
        samples (``align=False``), or the first ``w − d`` and the last ``d``
        (``align=True``). A NaN sample spoils the ``w + 1`` estimates whose
        window contains it.

    Examples
    --------
    >>> import numpy as np
    >>> from homodiff.reference import diop_derivative
    >>> t = np.arange(6) * 0.1
    >>> diop_derivative(t**2, 0.1, window=2, degree=2, align=True).round(12)
    array([nan, 0.2, 0.4, 0.6, 0.8, nan])
    """
    y = _signal(y)
    ax = _axis(axis, y.ndim)
    if not isinstance(align, (bool, np.bool_)):
        raise ValueError(f"align: must be True or False, got {align!r}")
    b = diop_weights(window, degree, order, h=h, delay=delay)
    w = b.size - 1
    d = _delay_samples(delay, w)
    if align and d != int(d):
        raise ValueError(f"delay: align=True needs a whole number of samples of delay, got {d} "
                         f"(for delay='centre' use an even window, got window={w})")
    out = _fir_causal(np.moveaxis(y, ax, -1), b)
    if align and d > 0:
        s = int(d)
        out[..., :-s] = out[..., s:].copy()
        out[..., -s:] = np.nan
    return np.moveaxis(out, -1, ax)


# ------------------------------------------------------------- Savitzky–Golay

def savgol_weights(window, polyorder, deriv=1, *, h=1.0):
    """FIR weights of the causal Savitzky–Golay differentiator.

    The least-squares polynomial of degree ``polyorder`` through the last
    ``window`` samples, differentiated ``deriv`` times at the newest sample
    (Savitzky & Golay, *Anal. Chem.* 36, 1964, evaluated at the window's end
    instead of its centre). The fit is done in the Legendre basis on the
    window mapped to ``[−1, 1]`` (newest sample at ``+1``), whose Vandermonde
    matrix stays well conditioned to high degrees, so any ``polyorder`` (up to
    ``window − 1``) and any ``deriv ≤ polyorder`` give weights accurate to
    rounding; :func:`scipy.signal.savgol_coeffs` with ``pos = window − 1`` fits
    in the raw monomial basis and loses every digit from about degree 8
    (measured: relative error ~1 on the slope of a degree-8 polynomial over 60
    samples).

    Parameters
    ----------
    window : int
        Number of samples, in [1, inf).
    polyorder : int
        Polynomial degree in [0, window − 1].
    deriv : int
        Derivative order in [0, polyorder].
    h : float
        Sampling period in (0, inf); the weights scale as ``h^−deriv``.

    Returns
    -------
    numpy.ndarray, shape (window,)
        ``weights[m]`` multiplies ``y_{k−m}`` (newest first). Polynomials of
        degree ``≤ polyorder`` give their exact derivative (to rounding).
    """
    n_win = _integer("window", window, 1)
    p = _integer("polyorder", polyorder, 0, n_win - 1)
    dv = _integer("deriv", deriv, 0, p)
    hh = _positive("h", h)
    from numpy.polynomial import legendre
    w = n_win - 1
    tau = 1.0 - 2.0 * np.arange(n_win) / w if w else np.ones(1)
    coef_of_samples = np.linalg.pinv(legendre.legvander(tau, p))   # (p + 1, window)
    eye = np.eye(p + 1)
    at_end = np.array([legendre.legval(1.0, legendre.legder(eye[j], dv)) for j in range(p + 1)])
    scale = (2.0 / (w * hh)) ** dv if dv else 1.0
    return scale * (at_end @ coef_of_samples)


def savgol_causal(y, h, *, window, polyorder, deriv=1, axis=-1, state=None, return_state=False):
    """Causal Savitzky–Golay derivative (end-point least-squares polynomial).

    Output ``k`` is the ``deriv``-th derivative at ``t_k`` of the polynomial of
    degree ``polyorder`` fitted by least squares to the last ``window``
    samples ``y_{k−window+1}, …, y_k`` (weights: :func:`savgol_weights`). It
    is the causal ("end") Diop estimate with ``w = window − 1``. Unlike
    :func:`diop_weights`, ``window`` counts *samples* here (SciPy's
    ``window_length``).

    Parameters
    ----------
    y : array_like
        Samples, regular period ``h``; time along ``axis``.
    h : float
        Sampling period in (0, inf).
    window : int
        Number of samples, in [polyorder + 1, inf).
    polyorder : int
        Polynomial degree in [0, window − 1] (any degree).
    deriv : int or 'all'
        Derivative order in [0, polyorder], or ``'all'`` for every order
        0 … polyorder at once.
    axis : int
        Time axis.
    state : array_like, optional
        The ``window − 1`` samples before ``y`` (the state returned with
        ``return_state=True`` by the previous block): time along ``axis``,
        the other axes those of ``y``. Processing in chunks with it equals one
        pass, bitwise. Default: none (NaN: the window starts empty).
    return_state : bool
        Also return the state for the next block (default False).

    Returns
    -------
    numpy.ndarray or (numpy.ndarray, numpy.ndarray)
        The shape of ``y`` (``deriv='all'``: shape ``(polyorder + 1, *y.shape)``,
        row ``i`` the ``i``-th derivative); the first ``window − 1`` samples are
        NaN (window not full) unless ``state`` fills it, and a NaN sample
        spoils the ``window`` outputs whose window holds it. Polynomials of
        degree ``≤ polyorder`` give their exact derivative. With
        ``return_state=True``, also the last ``window − 1`` samples seen.

    Examples
    --------
    >>> import numpy as np
    >>> from homodiff.reference import savgol_causal
    >>> savgol_causal(3.0 * np.arange(5) * 0.01, 0.01, window=3, polyorder=1).round(12)
    array([nan, nan,  3.,  3.,  3.])
    """
    y = _signal(y)
    ax = _axis(axis, y.ndim)
    n_win = _integer("window", window, 1)
    p = _integer("polyorder", polyorder, 0, n_win - 1)
    if isinstance(deriv, str):
        if deriv != "all":
            raise ValueError(f"deriv: must be an integer in [0, {p}] or 'all', got {deriv!r}")
        orders = list(range(p + 1))
    else:
        orders = [_integer("deriv", deriv, 0, p)]
    hh = _positive("h", h)
    want_state = _bool("return_state", return_state)
    yl = np.moveaxis(y, ax, -1)
    m = n_win - 1
    if state is None:
        prev = np.full(yl.shape[:-1] + (m,), np.nan)
    else:
        prev = np.moveaxis(_signal(state, "state"), ax, -1) if np.ndim(state) == y.ndim else None
        if prev is None or prev.shape != yl.shape[:-1] + (m,):
            want = list(y.shape)
            want[ax] = m
            raise ValueError(f"state: must have shape {tuple(want)} (the window − 1 samples "
                             f"before y), got {np.shape(state)}")
    full = np.concatenate([prev, yl], axis=-1)
    outs = [np.moveaxis(_fir_causal(full, savgol_weights(n_win, p, d, h=hh))[..., m:], -1, ax)
            for d in orders]
    out = outs[0] if not isinstance(deriv, str) else np.stack(outs)
    if want_state:
        return out, np.moveaxis(full[..., full.shape[-1] - m:], -1, ax).copy()
    return out


# ------------------------------------------------------------ linear peers

# The order-matched linear observers run in the C core (core/src/linear.c,
# include/homodiff/linear.h): one state per channel, per-step periods, NaN
# samples predicted only. Python holds the policy: priors, gains, checks.

_KALMAN_MODELS = {"cv": 1, "ca": 2, "cj": 3}
_MAX_ORDER = 3


def _core():
    from homodiff import _core as core   # absolute: this file may be loaded by path in tests
    return core


def _white_noise_model(order: int, h: float, q: float):
    """Exact discretisation of the continuous white-noise model of order n.

    The (n+1)-th derivative is white noise of spectral density ``q`` (n = 1
    constant velocity / white-noise acceleration, n = 2 constant
    acceleration / white-noise jerk, n = 3 constant jerk / white-noise snap):
    ``x_{k+1} = F x_k + w_k``, ``F_ij = h^(j−i)/(j−i)!``, ``w_k ~ N(0, Q)``
    with ``Q = ∫_0^h e^{Aτ} G q Gᵀ e^{Aᵀτ} dτ``, i.e.
    ``Q_ij = q h^(m+1) / ((m+1)(n−i)!(n−j)!)``, ``m = 2n − i − j``
    (Bar-Shalom, Li & Kirubarajan, *Estimation with Applications to Tracking
    and Navigation*, Wiley 2001, §6.2; the C kernel uses the same formulas).
    """
    s = order + 1
    i, j = np.indices((s, s))
    d = j - i
    F = np.where(d >= 0, h ** np.maximum(d, 0) / _FACT[np.maximum(d, 0)], 0.0)
    m = 2 * order - i - j
    Q = q * h ** (m + 1) / ((m + 1) * _FACT[order - i] * _FACT[order - j])
    return F, Q


_FACT = np.array([math.factorial(k) for k in range(2 * _MAX_ORDER + 2)], dtype=float)


def _kalman_model(model: str, h: float, q: float):
    """F and Q of ``model`` ('cv', 'ca', 'cj') over ``h`` (:func:`_white_noise_model`)."""
    if model not in _KALMAN_MODELS:
        raise ValueError(f"model: must be 'cv', 'ca' or 'cj', got {model!r}")
    return _white_noise_model(_KALMAN_MODELS[model], h, q)


def _joseph_update(Pm: np.ndarray, r: float):
    """Gain and posterior covariance for the measurement ``y = x[0] + v``."""
    K = Pm[:, 0] / (Pm[0, 0] + r)
    IKH = np.eye(Pm.shape[0])
    IKH[:, 0] -= K
    P = IKH @ Pm @ IKH.T + r * np.outer(K, K)   # Joseph form: stays symmetric PSD
    return K, P


def _steady_state(order: int, h: float, q: float, r: float):
    """Steady-state gain ``K`` and posterior covariance of the regular filter.

    The discrete algebraic Riccati equation is solved in the scaled state
    ``x̃_i = h^i x_i`` (there F is F at h = 1 and Q is ``q h^(2n+1)`` times Q
    at h = 1, so the problem only depends on the noise ratio
    ``q h^(2n+1) / r`` and stays well conditioned at small h), then scaled
    back: ``K_i = K̃_i / h^i``.
    """
    s = order + 1
    F1, Q1 = _white_noise_model(order, 1.0, 1.0)
    ratio = q * h ** (2 * order + 1) / r
    Pm = _dsp.solve_dare(F1.T, np.eye(s)[:, :1], ratio * Q1, np.array([[1.0]]))
    Kt, Pt = _joseph_update(Pm, 1.0)
    scale = h ** -np.arange(s, dtype=float)
    return Kt * scale, r * Pt * np.outer(scale, scale), Kt


@dataclasses.dataclass(frozen=True, eq=False)
class LinearState:
    """Saved state of a linear peer (:func:`kalman_derivative`,
    :func:`alpha_beta_derivative`), for every channel.

    Returned as ``result.state``; pass it back as ``state=`` to go on where it
    stopped: processing in chunks equals one pass (with time stamps too, the
    state remembers the last one). ``x`` (channels + ``(s,)``) is the estimate
    at the last sample, ``P`` (channels + ``(s, s)``) its covariance (Kalman;
    zeros for the fixed-gain observer, the steady-state covariance for
    ``steady_state=True``), ``gain`` the last gain, ``counts`` (channels +
    ``(3,)``) the samples used, skipped (NaN) and rejected, ``t_last`` the time
    of the last sample (NaN after a run with ``h``; channels-shaped).
    """

    order: int
    x: np.ndarray
    P: np.ndarray
    gain: np.ndarray
    counts: np.ndarray
    t_last: np.ndarray

    @property
    def channel_shape(self) -> tuple:
        return self.x.shape[:-1]

    @property
    def skipped(self) -> np.ndarray:
        """NaN samples (predicted only), per channel."""
        return self.counts[..., 1]

    @property
    def steps(self) -> np.ndarray:
        """Samples used in an update, per channel."""
        return self.counts[..., 0]


@dataclasses.dataclass(frozen=True)
class KalmanResult:
    """Output of :func:`kalman_derivative`.

    ``derivatives`` (shape ``(s, *y.shape)``, ``s = order + 1``) holds the
    posterior (filtered) estimates at each ``t_k`` of position, velocity,
    acceleration (ca, cj), jerk (cj); ``position``, ``velocity``,
    ``acceleration`` (None for cv) and ``jerk`` (None but for cj) are its
    rows. ``gain`` (leading shape of ``y`` + ``(s,)``) is each channel's gain
    of its last update and ``covariance`` (+ ``(s, s)``) its posterior
    covariance after the last sample (channels differ when their NaN samples
    differ). ``state`` continues the filter on the next block (``state=``).
    ``next_x0``, ``next_P0`` are the prediction to one period ``h`` after the
    last sample (``x0``, ``P0`` of a next block; None with ``t``).
    ``converged_at`` is 0 for ``steady_state=True`` and None otherwise (the C
    kernel follows the time-varying gain at every step).
    """

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray | None
    gain: np.ndarray
    covariance: np.ndarray
    next_x0: np.ndarray | None
    next_P0: np.ndarray | None
    converged_at: int | None
    derivatives: np.ndarray | None = None
    jerk: np.ndarray | None = None
    state: LinearState | None = None


@dataclasses.dataclass(frozen=True)
class AlphaBetaResult:
    """Output of :func:`alpha_beta_derivative`: ``derivatives`` (shape
    ``(order + 1, *y.shape)``) and its rows ``position``, ``velocity``,
    ``acceleration`` (order ≥ 2, else None), ``jerk`` (order 3); ``gains``
    the dimensionless gains used (α, β[, γ[, δ]]); ``state`` to continue."""

    derivatives: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray | None
    jerk: np.ndarray | None
    gains: np.ndarray
    state: LinearState


def _prior_x(x0, yl: np.ndarray, s: int) -> np.ndarray:
    lead = yl.shape[:-1]
    if x0 is None:
        # position: the channel's first finite sample (0 if none); derivatives 0
        x = np.zeros(lead + (s,))
        finite = np.isfinite(yl)
        first = np.argmax(finite, axis=-1)
        y_first = np.take_along_axis(yl, first[..., None], axis=-1)[..., 0]
        x[..., 0] = np.where(finite.any(axis=-1), y_first, 0.0)
        return x
    xa = _signal(x0, "x0")
    if xa.shape == (s,):
        x = np.broadcast_to(xa, lead + (s,)).copy()
    elif xa.shape == lead + (s,):
        x = xa.copy()
    else:
        raise ValueError(f"x0: must have shape ({s},) or {lead + (s,)} "
                         f"(leading shape of y + state size), got {xa.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("x0: must be finite")
    return x


def _prior_P(P0, lead: tuple, s: int, r: float, h_nom: float, model: str) -> np.ndarray:
    if P0 is None:
        # variance of the position sample and of the i-th differences of white
        # noise of variance r over h: C(2i, i) r / h^(2i) (as uncertain as one
        # finite difference)
        d = np.array([math.comb(2 * i, i) * r / h_nom ** (2 * i) for i in range(s)])
        return np.broadcast_to(np.diag(d), lead + (s, s)).copy()
    P = _signal(P0, "P0")
    if P.shape == (s, s):
        P = np.broadcast_to(P, lead + (s, s)).copy()
    elif P.shape != lead + (s, s):
        raise ValueError(f"P0: must have shape ({s}, {s}) for model {model!r} or "
                         f"{lead + (s, s)}, got {P.shape}")
    if not np.all(np.isfinite(P)):
        raise ValueError("P0: must be finite")
    scale = np.maximum(np.max(np.abs(P), axis=(-2, -1)), np.finfo(float).tiny)
    PT = np.swapaxes(P, -1, -2)
    if np.any(np.max(np.abs(P - PT), axis=(-2, -1)) > _COV_RTOL * scale):
        raise ValueError("P0: must be symmetric")
    if np.any(np.min(np.linalg.eigvalsh(P), axis=-1) < -_COV_RTOL * scale):
        raise ValueError("P0: must be positive semi-definite")
    return 0.5 * (P + PT)


def _check_state(state, order: int, lead: tuple) -> LinearState:
    if not isinstance(state, LinearState):
        raise ValueError(f"state: must be a LinearState (result.state), got {type(state).__name__}")
    if state.order != order:
        raise ValueError(f"state: was made at order {state.order}, this call has order {order}")
    if state.channel_shape != lead:
        raise ValueError(f"state: has channels shaped {state.channel_shape}, y has {lead}")
    return state


def _periods(h, t, y_shape, ax: int, n: int):
    """-> (h or None, times moved last or None, nominal period)."""
    if (h is None) == (t is None):
        raise ValueError("h, t: give exactly one of the sampling period h and the times t")
    if h is not None:
        hh = _positive("h", h)
        return hh, None, hh
    tt = _sample_times(t, y_shape, ax, n)
    # nominal period (default prior, q/r gains): the median period; 1 for one sample
    h_nom = float(np.median(np.diff(tt, axis=-1))) if n > 1 else 1.0
    return None, tt, h_nom


def _run_linear(kind: int, order: int, q: float, r: float, cgains, yl, hh, tt,
                x, P, k, counts, t_prev, continuing: bool):
    """Run the C kernel; returns (estimates (s,) + lead + (n,), state arrays)."""
    core = _core()
    s = order + 1
    lead, n = yl.shape[:-1], yl.shape[-1]
    yc = np.ascontiguousarray(yl.reshape(-1, n), dtype=np.float64)
    c = yc.shape[0]
    xc = np.ascontiguousarray(x.reshape(c, s), dtype=np.float64).copy()
    Pc = np.ascontiguousarray(P.reshape(c, s, s), dtype=np.float64).copy()
    kc = np.ascontiguousarray(k.reshape(c, s), dtype=np.float64).copy()
    cc = np.ascontiguousarray(counts.reshape(c, 3), dtype=np.uint64).copy()
    out = np.empty((s, c, n))
    gains = [float(g) for g in cgains]
    if tt is None:
        core.linear_process(kind, order, q, r, gains, xc, Pc, kc, cc, yc,
                            hh if continuing else 0.0, hh, out)
        t_last = t_prev + n * hh
    else:
        tl = np.broadcast_to(tt, lead + (n,)).reshape(c, n) if tt.ndim > 1 else tt
        if continuing:
            tp = np.broadcast_to(t_prev, lead).reshape(c)
            if np.isnan(tp).any():
                raise ValueError("t: the state has no time stamp (it ended a run with h); "
                                 "continue it with h")
            first = (tl[..., 0] if tl.ndim > 1 else np.full(c, tl[0])) - tp
            if np.any(first <= 0):
                raise ValueError("t: the first time must be after the state's t_last")
        else:
            first = np.zeros(c)
        if tl.ndim == 1 and np.all(first == first[0]):
            dt = np.empty((1, n))
            dt[0, 1:] = np.diff(tl)
            dt[0, 0] = first[0]
        else:
            dt = np.empty((c, n))
            dt[:, 1:] = np.diff(np.broadcast_to(tl, (c, n)), axis=-1)
            dt[:, 0] = first
        core.linear_process_dt(kind, order, q, r, gains, xc, Pc, kc, cc, yc,
                               np.ascontiguousarray(dt), out)
        t_last = (tt[..., -1] if tt.ndim > 1 else np.full(lead, tt[-1]))
    state = LinearState(order=order, x=xc.reshape(lead + (s,)), P=Pc.reshape(lead + (s, s)),
                        gain=kc.reshape(lead + (s,)), counts=cc.reshape(lead + (3,)),
                        t_last=np.asarray(np.broadcast_to(t_last, lead), dtype=float).copy())
    return out.reshape((s,) + lead + (n,)), state


def kalman_derivative(y, h=None, *, t=None, model="cv", q, r, axis=-1, x0=None, P0=None,
                      steady_state=False, state=None):
    """Causal Kalman filter of order 1–3: all derivatives, any sampling, NaN gaps.

    State ``x = (p, p', …, p^(n))`` of the continuous white-noise model of
    order n: ``model='cv'`` (n = 1, constant velocity, white-noise
    acceleration of spectral density ``q``), ``'ca'`` (n = 2, constant
    acceleration, white-noise jerk) or ``'cj'`` (n = 3, constant jerk,
    white-noise snap), discretised exactly over each period (Bar-Shalom, Li &
    Kirubarajan 2001, §6.2; see ``_white_noise_model``); measurement
    ``y_k = p_k + η_k``, ``η_k`` white with variance ``r``. Each step (docs/methods.md
    time convention: the estimate at ``t_k`` uses ``y_k``):

    .. math::
        x^-_k = F_k x_{k-1},\\; P^-_k = F_k P_{k-1} F_k^T + Q_k,\\;
        K_k = P^-_k H^T / (H P^-_k H^T + r),\\;
        x_k = x^-_k + K_k (y_k - H x^-_k),

    with ``F_k``, ``Q_k`` over ``h_k = t_k − t_{k−1}`` (irregular sampling:
    give ``t``), the covariance updated in Joseph form, and ``(x0, P0)`` the
    prior at ``t_0`` (no prediction before ``y_0``). A NaN (or infinite)
    sample is skipped: the filter predicts over it and does not update, so
    the estimate there is the prediction and the covariance grows. The
    recursion runs in the C core (``homodiff/linear.h``), one filter per
    channel, with the GIL released.

    Parameters
    ----------
    y : array_like
        Samples; time along ``axis``, any channels (each channel has its own
        filter, with the same model).
    h : float, optional
        Sampling period in (0, inf). Give exactly one of ``h`` and ``t``.
    t : array_like, optional
        Sample times, finite and strictly increasing: shape ``(n,)`` (shared)
        or the shape of ``y``.
    model : {'cv', 'ca', 'cj'}
        Constant velocity, acceleration or jerk (order 1, 2, 3).
    q : float
        Process-noise spectral density in (0, inf): units ``y²/s³`` (cv),
        ``y²/s⁵`` (ca), ``y²/s⁷`` (cj). Larger ``q``: faster, noisier.
    r : float
        Measurement-noise variance in (0, inf), units of ``y²``.
    axis : int
        Time axis.
    x0 : array_like, optional
        Prior mean at ``t_0``: shape ``(s,)`` (all channels) or the leading
        shape of ``y`` + ``(s,)``; ``s`` = order + 1. Default: the channel's
        first finite sample as position (0 if none), derivatives 0.
    P0 : array_like, optional
        Prior covariance ``(s, s)`` or leading shape of ``y`` + ``(s, s)``,
        symmetric positive semi-definite. Default ``diag(C(2i, i) r / h^(2i))``
        (``r, 2r/h², 6r/h⁴, 20r/h⁶``: the variances of the position sample and
        of the i-th differences of white noise of variance ``r``; with ``t``,
        ``h`` is the block's median period, so a chunked run that must equal
        one pass gives ``P0``).
    steady_state : bool
        Use the steady-state gain (discrete algebraic Riccati equation) from
        the first sample instead of the time-varying gain (default False).
        Needs regular sampling (``h``); NaN samples are still predicted over.
    state : LinearState, optional
        ``result.state`` of a previous block: continue that filter (the first
        sample is ``h`` after its last one, or at ``t[0]``). Excludes ``x0``,
        ``P0``.

    Returns
    -------
    KalmanResult
        ``derivatives`` ``(s, *y.shape)``, its rows ``position``, ``velocity``,
        ``acceleration`` (None for cv), ``jerk`` (None but for cj); the last
        gain and covariance per channel; ``state`` (continue with
        ``state=``); ``next_x0``, ``next_P0`` (with ``h``).

    Examples
    --------
    A noiseless ramp of slope 2: the velocity converges to 2.

    >>> import numpy as np
    >>> from homodiff.reference import kalman_derivative
    >>> k = kalman_derivative(2.0 * np.arange(2000) * 0.01, 0.01, q=1.0, r=1e-4)
    >>> round(float(k.velocity[-1]), 9)
    2.0
    """
    y = _signal(y)
    ax = _axis(axis, y.ndim)
    if not isinstance(model, str) or model not in _KALMAN_MODELS:
        raise ValueError(f"model: must be 'cv', 'ca' or 'cj', got {model!r}")
    order = _KALMAN_MODELS[model]
    s = order + 1
    qq = _positive("q", q)
    rr = _positive("r", r)
    ss = _bool("steady_state", steady_state)
    yl = np.moveaxis(y, ax, -1)
    lead, n = yl.shape[:-1], yl.shape[-1]
    if n < 1:
        raise ValueError("y: must have at least 1 sample along axis, got 0")
    hh, tt, h_nom = _periods(h, t, y.shape, ax, n)
    if ss and hh is None:
        raise ValueError("steady_state: needs regular sampling (h), not time stamps t "
                         "(the steady-state gain is that of one period)")
    if state is not None:
        if x0 is not None or P0 is not None:
            raise ValueError("state: give either state or x0/P0, not both")
        st = _check_state(state, order, lead)
        x, P, k, counts, t_prev = st.x, st.P, st.gain, st.counts, st.t_last
    else:
        x = _prior_x(x0, yl, s)
        P = _prior_P(P0, lead, s, rr, h_nom, model)
        k = np.zeros(lead + (s,))
        counts = np.zeros(lead + (3,), dtype=np.uint64)
        t_prev = np.full(lead, np.nan)
    core = _core()
    if ss:
        K_inf, P_inf, Kt = _steady_state(order, hh, qq, rr)
        P = np.broadcast_to(P_inf, lead + (s, s))       # the fixed-gain kernel keeps P as is
        est, st = _run_linear(core.LINEAR_FIXED, order, qq, rr, Kt, yl, hh, None,
                              x, P, k, counts, t_prev, state is not None)
    else:
        est, st = _run_linear(core.LINEAR_KALMAN, order, qq, rr, [], yl, hh, tt,
                              x, P, k, counts, t_prev, state is not None)
    if hh is not None:
        F, Q = _white_noise_model(order, hh, qq)
        next_x0 = st.x @ F.T
        next_P0 = F @ st.P @ F.T + Q
    else:
        next_x0 = next_P0 = None
    der = np.moveaxis(est, -1, ax + 1)
    return KalmanResult(position=der[0], velocity=der[1],
                        acceleration=der[2] if s >= 3 else None,
                        gain=st.gain.copy(), covariance=st.P.copy(), next_x0=next_x0,
                        next_P0=next_P0, converged_at=0 if ss else None,
                        derivatives=der, jerk=der[3] if s >= 4 else None, state=st)


# ------------------------------------------------- fixed-gain α-β(-γ) observer

def _observer_radius(order: int, g: np.ndarray) -> float:
    """Spectral radius of the error dynamics ``(I − K H) F`` at h = 1 with
    ``K_i = g_i / i!`` (scale-free: the same at every period)."""
    F1, _ = _white_noise_model(order, 1.0, 1.0)
    A = np.eye(order + 1)
    A[:, 0] -= g / _FACT[: order + 1]
    return float(np.max(np.abs(np.linalg.eigvals(A @ F1))))


def _kalata_alpha_beta(lam: float) -> np.ndarray:
    """Kalata (1984) α-β gains from the tracking index λ = σ_w T² / σ_v (the
    piecewise-constant white-acceleration model): with
    ``ρ = (λ + 4 − √(λ² + 8λ)) / 4``, ``α = 1 − ρ²`` and ``β = 2 (1 − ρ)²``;
    they satisfy ``λ² = β² / (1 − α)`` and ``β = 2(2 − α) − 4√(1 − α)``."""
    rho = (lam + 4.0 - math.sqrt(lam * lam + 8.0 * lam)) / 4.0
    return np.array([1.0 - rho * rho, 2.0 * (1.0 - rho) ** 2])


def alpha_beta_gains(order=1, *, tracking_index=None, q=None, r=None, h=None):
    """Gains ``(α, β[, γ[, δ]])`` of the fixed-gain observer of ``order``.

    Convention (Bar-Shalom, Li & Kirubarajan 2001, ch. 6): the update is
    ``x_i += g_i / (i! h^i) · (y − x⁻_0)``, i.e. the gain vector is
    ``(α, β/h, γ/(2h²), δ/(6h³))``. Two ways to set them (give exactly one):

    - ``q``, ``r``, ``h``: the steady-state Kalman gain of the continuous
      white-noise model of the same order (the peers' model,
      :func:`kalman_derivative`; Riccati equation), which depends only on the
      noise ratio ``q h^(2n+1) / r``. Any order 1–3.
    - ``tracking_index`` λ in (0, inf) (Kalata, "The tracking index: a
      generalized parameter for α-β and α-β-γ target trackers", IEEE Trans.
      AES 20(2), 1984): ``λ = σ_w T² / σ_v``, the steady state of the
      *discrete* models of Bar-Shalom et al. (2001, §6.3): order 1 with a
      piecewise-constant white acceleration of std σ_w (closed form, see
      ``_kalata_alpha_beta``), order 2 with a white acceleration increment of
      std σ_w per period (Wiener-process acceleration; Riccati equation).
      Orders 1–2 only.

    Returns
    -------
    numpy.ndarray, shape (order + 1,)
        ``(α, β[, γ[, δ]])``, dimensionless.
    """
    n = _integer("order", order, 1, _MAX_ORDER)
    if tracking_index is not None:
        if q is not None or r is not None or h is not None:
            raise ValueError("tracking_index: give either tracking_index or q, r, h, not both")
        lam = _positive("tracking_index", tracking_index)
        if n == 1:
            return _kalata_alpha_beta(lam)
        if n != 2:
            raise ValueError(f"order: the tracking index form is for orders [1, 2], got {n} "
                             "(use q, r, h or gains)")
        G = np.array([[0.5], [1.0], [1.0]])              # Wiener-process acceleration, T = 1
        F1, _ = _white_noise_model(2, 1.0, 1.0)
        Pm = _dsp.solve_dare(F1.T, np.eye(3)[:, :1], lam * lam * (G @ G.T), np.array([[1.0]]))
        Kt, _ = _joseph_update(Pm, 1.0)
        return Kt * _FACT[:3]
    if q is None or r is None or h is None:
        raise ValueError("q, r, h: give q, r and h (or tracking_index)")
    _, _, Kt = _steady_state(n, _positive("h", h), _positive("q", q), _positive("r", r))
    return Kt * _FACT[: n + 1]


def alpha_beta_derivative(y, h=None, *, t=None, order=1, gains=None, tracking_index=None,
                          q=None, r=None, axis=-1, x0=None, state=None):
    """Fixed-gain α-β (order 1), α-β-γ (order 2) or order-3 observer.

    The Kalman filter's predictor with a frozen gain (Bar-Shalom, Li &
    Kirubarajan 2001, ch. 6; Kalata 1984): each step predicts
    ``x⁻ = F(h_k) x`` (the exact polynomial extrapolation over the period
    ``h_k``) and, for a finite sample, corrects ``x_i = x⁻_i + g_i / (i! h_k^i)
    (y_k − x⁻_0)`` with the dimensionless gains ``g = (α, β, γ, δ)``. The gains
    are held per *period*: with irregular sampling (``t``) each step uses its
    own ``h_k``, which gives each step's error matrix the eigenvalues it has
    at a regular period (a choice: it is not the Kalman gain at that period,
    and with strongly varying periods stability is not guaranteed). A
    NaN sample is predicted over, not corrected. A polynomial of degree
    ≤ order is followed with zero steady-state error (its true state is
    propagated exactly by F, so the error decays as the stable recursion
    ``e_k = (I − K H) F e_{k−1}``). Runs in the C core, per channel.

    Parameters
    ----------
    y : array_like
        Samples; time along ``axis``, any channels.
    h, t
        Period in (0, inf), or strictly increasing times (``(n,)`` or the
        shape of ``y``): exactly one.
    order : int
        In [1, 3]: the number of derivatives estimated.
    gains : array_like, optional
        ``(α, β[, γ[, δ]])``: ``order + 1`` finite values making the observer
        stable (spectral radius of ``(I − K H) F`` below 1; checked), e.g.
        α in (0, 1], β in (0, 4 − 2α) for α-β.
    tracking_index : float, optional
        Kalata's λ in (0, inf) (orders 1–2; :func:`alpha_beta_gains`).
    q, r : float, optional
        Noise density and variance in (0, inf): the gains of the steady-state
        Kalman filter of the same order at period ``h`` (with ``t``: at the
        block's median period, so chunks that must equal one pass give
        ``gains=alpha_beta_gains(...)`` instead). Give exactly one of
        ``gains``, ``tracking_index`` and ``q``/``r``.
    axis : int
        Time axis.
    x0 : array_like, optional
        Initial estimate at ``t_0``, ``(order + 1,)`` or per channel; default
        the first finite sample as position, derivatives 0. The first sample
        corrects the position only (no time has passed).
    state : LinearState, optional
        ``result.state`` of a previous block (excludes ``x0``).

    Returns
    -------
    AlphaBetaResult
    """
    y = _signal(y)
    ax = _axis(axis, y.ndim)
    n_ord = _integer("order", order, 1, _MAX_ORDER)
    s = n_ord + 1
    yl = np.moveaxis(y, ax, -1)
    lead, n = yl.shape[:-1], yl.shape[-1]
    if n < 1:
        raise ValueError("y: must have at least 1 sample along axis, got 0")
    hh, tt, h_nom = _periods(h, t, y.shape, ax, n)
    given = sum(v is not None for v in (gains, tracking_index)) + (q is not None or r is not None)
    if given != 1:
        raise ValueError("gains, tracking_index, q/r: give exactly one way to set the gains")
    if gains is not None:
        g = _signal(gains, "gains")
        if g.shape != (s,) or not np.all(np.isfinite(g)):
            raise ValueError(f"gains: must be {s} finite values (α, β[, γ[, δ]]) for order {n_ord}, "
                             f"got shape {g.shape}")
    elif tracking_index is not None:
        g = alpha_beta_gains(n_ord, tracking_index=tracking_index)
    else:
        if q is None or r is None:
            raise ValueError("q, r: give both")
        g = alpha_beta_gains(n_ord, q=q, r=r, h=h_nom)
    rho = _observer_radius(n_ord, g)
    if not rho < 1.0:
        raise ValueError(f"gains: the observer is unstable with {tuple(float(v) for v in g)} "
                         f"(spectral radius of (I - K H) F = {rho:.6g}, must be < 1)")
    if state is not None:
        if x0 is not None:
            raise ValueError("state: give either state or x0, not both")
        st = _check_state(state, n_ord, lead)
        x, P, k, counts, t_prev = st.x, st.P, st.gain, st.counts, st.t_last
    else:
        x = _prior_x(x0, yl, s)
        P = np.zeros(lead + (s, s))
        k = np.zeros(lead + (s,))
        counts = np.zeros(lead + (3,), dtype=np.uint64)
        t_prev = np.full(lead, np.nan)
    core = _core()
    est, st = _run_linear(core.LINEAR_FIXED, n_ord, 1.0, 1.0, g / _FACT[:s], yl, hh, tt,
                          x, P, k, counts, t_prev, state is not None)
    der = np.moveaxis(est, -1, ax + 1)
    return AlphaBetaResult(derivatives=der, position=der[0], velocity=der[1],
                           acceleration=der[2] if s >= 3 else None,
                           jerk=der[3] if s >= 4 else None, gains=g.copy(), state=st)
