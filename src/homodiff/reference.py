"""Reference (non-homogeneous) derivative estimators.

These are the estimators the homogeneous differentiators are compared with:

- :func:`backward_difference`: the seeds' BD, ``v_k = (y_k − y_{k−1}) / h``.
- :func:`diop_weights`, :func:`diop_derivative`: the least-squares polynomial
  interpolation of Diop et al. used as the offline reference of the
  Mechanics & Industry paper ([M] = seed 001, §5.3, eq. 28–30), with its delay
  (centred, causal or in between) as a parameter.
- :func:`savgol_causal`: causal Savitzky–Golay differentiator (end-point
  evaluation of the least-squares polynomial).
- :func:`kalman_derivative`: causal Kalman filter with a constant-velocity or
  constant-acceleration model.

All functions are pure numpy/scipy (no dependency on the C core), work along
``axis`` (default ``-1``, time last) of arrays with any leading channels, and
follow the time convention of ``methods.md``: the value returned at index
``k`` uses samples up to ``y_k`` only (the centred Diop estimate is the one
exception, and says so). Parameter errors raise :class:`ValueError` naming the
parameter and its allowed range before anything is computed.
"""

from __future__ import annotations

import dataclasses
import math
import numbers

import numpy as np

from ._checks import as_signal, normalize_axis, positive

__all__ = ["backward_difference", "diop_weights", "diop_derivative",
           "savgol_causal", "kalman_derivative", "KalmanResult"]

# Relative change of the Kalman gain between two steps below which the
# time-varying gain is taken as converged: the Riccati recursion then only
# moves by rounding noise (a few ulps), so freezing it changes the estimates
# by less than ~1e-13 relative.
_GAIN_CONVERGED_RTOL = 1e-13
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


def _fir_causal(y_last: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Causal FIR ``out_k = Σ_m b[m] y_{k−m}`` along the last axis.

    The first ``len(b) − 1`` outputs (window not yet full) are NaN. A NaN
    sample only spoils the ``len(b)`` outputs whose window contains it.
    """
    n = y_last.shape[-1]
    out = np.full(y_last.shape, np.nan)
    if n >= b.size:
        import scipy.signal  # lazy: importing scipy.signal costs ~1 s at start-up
        out[..., b.size - 1:] = scipy.signal.lfilter(b, [1.0], y_last, axis=-1)[..., b.size - 1:]
    return out


# ---------------------------------------------------------- backward difference

def backward_difference(y, h=None, *, t=None, axis=-1):
    """Backward difference (the seeds' BD), one sample of delay.

    .. math:: v_k = \\frac{y_k - y_{k-1}}{h_k}, \\qquad v_0 = 0,

    with ``h_k = h`` (regular sampling) or ``h_k = t_k − t_{k−1}`` (time
    stamps). This is the "BD" of the CRAFT slides ([S], Table of σ) and paper
    ([M], Table 1; MATLAB ``diff``) and of methods.md ("BD").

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
        method in methods.md). A NaN sample ``y_k`` makes ``v_k`` and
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
        tt = _signal(t, "t")
        if tt.ndim == 1:
            if tt.shape[0] != n:
                raise ValueError(f"t: must have {n} samples (the length of y along axis), got {tt.shape[0]}")
        else:
            if tt.shape != shape:
                raise ValueError(f"t: must have shape ({n},) or the shape of y, got {tt.shape}")
            tt = np.moveaxis(tt, ax, -1)
        if not np.all(np.isfinite(tt)):
            raise ValueError("t: must be finite")
        dt = np.diff(tt, axis=-1)
        if np.any(dt <= 0):
            raise ValueError("t: must be strictly increasing along axis")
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

def savgol_causal(y, h, *, window, polyorder, deriv=1, axis=-1):
    """Causal Savitzky–Golay derivative (end-point least-squares polynomial).

    Output ``k`` is the ``deriv``-th derivative at ``t_k`` of the polynomial of
    degree ``polyorder`` fitted by least squares to the last ``window``
    samples ``y_{k−window+1}, …, y_k`` (:func:`scipy.signal.savgol_coeffs`
    with ``pos=window−1``). It is the causal ("end") Diop estimate with
    ``w = window − 1``. Unlike :func:`diop_weights`, ``window`` counts
    *samples* here (SciPy's ``window_length``).

    Parameters
    ----------
    y : array_like
        Samples, regular period ``h``; time along ``axis``.
    h : float
        Sampling period in (0, inf).
    window : int
        Number of samples, in [polyorder + 1, inf).
    polyorder : int
        Polynomial degree in [0, window − 1].
    deriv : int
        Derivative order in [0, polyorder].
    axis : int
        Time axis.

    Returns
    -------
    numpy.ndarray
        The shape of ``y``; the first ``window − 1`` samples are NaN (window
        not full). Polynomials of degree ``≤ polyorder`` give their exact
        derivative.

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
    dv = _integer("deriv", deriv, 0, p)
    hh = _positive("h", h)
    import scipy.signal  # lazy: importing scipy.signal costs ~1 s at start-up
    coeffs = scipy.signal.savgol_coeffs(n_win, p, deriv=dv, delta=hh, pos=n_win - 1, use="dot")
    out = _fir_causal(np.moveaxis(y, ax, -1), coeffs[::-1])   # oldest-first → newest-first
    return np.moveaxis(out, -1, ax)


# --------------------------------------------------------------------- Kalman

@dataclasses.dataclass(frozen=True)
class KalmanResult:
    """Output of :func:`kalman_derivative`.

    ``position``, ``velocity`` (and ``acceleration`` for ``model='ca'``,
    else None) have the shape of ``y``: the posterior (filtered) estimates at
    each ``t_k``. ``gain`` is the gain of the last step and ``covariance`` the
    posterior covariance after it (shared by all channels).
    ``next_x0`` (leading shape of ``y`` + ``(s,)``) and ``next_P0`` are the
    prediction to the sample after the last one: pass them as ``x0``, ``P0``
    to continue the same filter on the next block. ``converged_at`` is the
    step from which the time-varying gain was constant to rounding (0 for
    ``steady_state=True``; None if it had not converged by the last sample).
    """

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray | None
    gain: np.ndarray
    covariance: np.ndarray
    next_x0: np.ndarray
    next_P0: np.ndarray
    converged_at: int | None


def _kalman_model(model: str, h: float, q: float):
    """Exact discretisation of the continuous white-noise models.

    CV (white-noise acceleration of spectral density q) and CA (white-noise
    jerk): ``x_{k+1} = F x_k + w_k``, ``w_k ~ N(0, Q)``, with
    ``Q = ∫_0^h e^{Aτ} G q Gᵀ e^{Aᵀτ} dτ`` (Bar-Shalom, Li & Kirubarajan,
    *Estimation with Applications to Tracking and Navigation*, 2001, §6.2).
    """
    if model == "cv":
        F = np.array([[1.0, h], [0.0, 1.0]])
        Q = q * np.array([[h**3 / 3, h**2 / 2], [h**2 / 2, h]])
    elif model == "ca":
        F = np.array([[1.0, h, h**2 / 2], [0.0, 1.0, h], [0.0, 0.0, 1.0]])
        Q = q * np.array([[h**5 / 20, h**4 / 8, h**3 / 6],
                          [h**4 / 8, h**3 / 3, h**2 / 2],
                          [h**3 / 6, h**2 / 2, h]])
    else:
        raise ValueError(f"model: must be 'cv' or 'ca', got {model!r}")
    return F, Q


def _joseph_update(Pm: np.ndarray, r: float):
    """Gain and posterior covariance for the measurement ``y = x[0] + v``."""
    K = Pm[:, 0] / (Pm[0, 0] + r)
    IKH = np.eye(Pm.shape[0])
    IKH[:, 0] -= K
    P = IKH @ Pm @ IKH.T + r * np.outer(K, K)   # Joseph form: stays symmetric PSD
    return K, P


def _lti_scan(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Solve ``x_j = A x_{j−1} + B_j`` (``x_{−1} = 0``) for all j at once.

    ``B`` has shape (m, s, c). Hillis–Steele prefix scan: after the pass with
    step ``d``, ``B_j = Σ_{l<2d} A^l B_{j−l}``; log2(m) passes of one matrix
    product each, vectorised over samples and channels.
    """
    Ad = A.copy()
    d = 1
    m = B.shape[0]
    while d < m:
        B[d:] += np.matmul(Ad, B[:-d])            # temporary first: reads the old B
        Ad = Ad @ Ad
        d *= 2
    return B


def kalman_derivative(y, h, *, model="cv", q, r, axis=-1, x0=None, P0=None, steady_state=False):
    """Causal Kalman-filter estimates of the velocity (and acceleration).

    State ``x = (p, v)`` (``model='cv'``: constant velocity, white-noise
    acceleration of spectral density ``q``) or ``x = (p, v, a)``
    (``model='ca'``: constant acceleration, white-noise jerk of density
    ``q``), discretised exactly over ``h`` (see ``_kalman_model``); measurement
    ``y_k = p_k + η_k``, ``η_k`` white with variance ``r``. Each step (methods.md time
    convention: the estimate at ``t_k`` uses ``y_k``):

    .. math::
        x^-_k = F x_{k-1},\\; P^-_k = F P_{k-1} F^T + Q,\\;
        K_k = P^-_k H^T / (H P^-_k H^T + r),\\;
        x_k = x^-_k + K_k (y_k - H x^-_k),

    with ``(x0, P0)`` the prior at ``t_0`` (no prediction before ``y_0``). The
    gains do not depend on the data, so they are computed once for all
    channels; the time-varying gain is followed exactly until it is constant
    to rounding, after which the filter is linear time-invariant and is run
    as a vectorised prefix scan (no Python loop over those samples).

    Parameters
    ----------
    y : array_like
        Samples, regular period ``h``; time along ``axis``, any channels
        (each channel has its own filter, with the same model).
    h : float
        Sampling period in (0, inf).
    model : {'cv', 'ca'}
        Constant velocity or constant acceleration.
    q : float
        Process-noise spectral density in (0, inf): units of
        ``y²/s³`` (cv) or ``y²/s⁵`` (ca). Larger ``q``: faster, noisier.
    r : float
        Measurement-noise variance in (0, inf), units of ``y²``.
    axis : int
        Time axis.
    x0 : array_like, optional
        Prior mean at ``t_0``: shape ``(s,)`` (all channels) or the leading
        shape of ``y`` + ``(s,)``; ``s`` = 2 (cv) or 3 (ca). Default
        ``(y_0, 0[, 0])``.
    P0 : array_like, optional
        Prior covariance ``(s, s)``, symmetric positive semi-definite.
        Default ``diag(r, 2r/h², 6r/h⁴)`` (cut to ``s``): the variances of
        the position sample and of the first and second differences of
        white noise of variance ``r`` (as uncertain as one finite difference).
    steady_state : bool
        Use the steady-state gain from the discrete algebraic Riccati
        import scipy.linalg  # lazy: importing scipy.signal costs ~1 s at start-up
        equation (:func:`scipy.linalg.solve_discrete_are`) from the first
        sample instead of the exact time-varying gain (default False).

    Returns
    -------
    KalmanResult
        ``position``, ``velocity``, ``acceleration`` (None for cv) with the
        shape of ``y``, and the last gain, covariance and prediction (to
        continue on a next block). NaN samples propagate: from the first NaN
        on, that channel's estimates are NaN (no missing-data handling, which
        would make the gains channel-dependent).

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
    if not isinstance(model, str):
        raise ValueError(f"model: must be 'cv' or 'ca', got {model!r}")
    hh = _positive("h", h)
    qq = _positive("q", q)
    rr = _positive("r", r)
    if not isinstance(steady_state, (bool, np.bool_)):
        raise ValueError(f"steady_state: must be True or False, got {steady_state!r}")
    F, Q = _kalman_model(model, hh, qq)
    s = F.shape[0]
    yl = np.moveaxis(y, ax, -1)
    lead, n = yl.shape[:-1], yl.shape[-1]
    if n < 1:
        raise ValueError("y: must have at least 1 sample along axis, got 0")

    if P0 is None:
        P = np.diag([rr, 2.0 * rr / hh**2, 6.0 * rr / hh**4][:s])
    else:
        P = _signal(P0, "P0")
        if P.shape != (s, s):
            raise ValueError(f"P0: must have shape ({s}, {s}) for model {model!r}, got {P.shape}")
        if not np.all(np.isfinite(P)):
            raise ValueError("P0: must be finite")
        scale = max(float(np.max(np.abs(P))), np.finfo(float).tiny)
        if np.max(np.abs(P - P.T)) > _COV_RTOL * scale:
            raise ValueError("P0: must be symmetric")
        if np.min(np.linalg.eigvalsh(P)) < -_COV_RTOL * scale:
            raise ValueError("P0: must be positive semi-definite")
        P = 0.5 * (P + P.T)
    if x0 is None:
        x = np.zeros(lead + (s,))
        x[..., 0] = yl[..., 0]
    else:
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

    yc = yl.reshape(-1, n)                   # (c, n)
    xc = x.reshape(-1, s).T.copy()           # (s, c)
    c = yc.shape[0]
    est = np.empty((n, s, c))

    if steady_state:
        import scipy.linalg  # lazy: importing scipy.signal costs ~1 s at start-up
        Pm_inf = scipy.linalg.solve_discrete_are(F.T, np.eye(s)[:, :1], Q, np.array([[rr]]))
        K_inf, P_inf = _joseph_update(Pm_inf, rr)
        xc = xc + K_inf[:, None] * (yc[:, 0] - xc[0])     # k = 0: update only
        est[0] = xc
        K_last, P_last, m, converged_at = K_inf, P_inf, 1, 0
    else:
        K_prev = None
        converged_at = None
        Pm = P
        for k in range(n):
            if k > 0:
                Pm = F @ P @ F.T + Q
            K, P = _joseph_update(Pm, rr)
            xm = F @ xc if k > 0 else xc
            xc = xm + K[:, None] * (yc[:, k] - xm[0])
            est[k] = xc
            if K_prev is not None and np.all(np.abs(K - K_prev) <= _GAIN_CONVERGED_RTOL * np.abs(K)):
                converged_at = k
                break
            K_prev = K
        K_last, P_last, m = K, P, k + 1
    if m < n:
        # LTI part: x_k = A x_{k−1} + K y_k with A = (I − K H) F.
        IKH = np.eye(s)
        IKH[:, 0] -= K_last
        A = IKH @ F
        B = K_last[None, :, None] * yc.T[m:, None, :]     # (n − m, s, c)
        B[0] += A @ xc
        est[m:] = _lti_scan(A, B)
    xc = est[-1]
    next_x0 = (F @ xc).T.reshape(lead + (s,))
    next_P0 = F @ P_last @ F.T + Q

    def field(j):
        return np.moveaxis(est[:, j, :].T.reshape(lead + (n,)), -1, ax)

    return KalmanResult(position=field(0), velocity=field(1),
                        acceleration=field(2) if s == 3 else None,
                        gain=K_last.copy(), covariance=P_last, next_x0=next_x0,
                        next_P0=next_P0, converged_at=converged_at)
