"""The few signal-processing and numerical routines the package needs, in
numpy alone (issue 14: the runtime dependency is numpy only; scipy stays a
test dependency, and tests/test_dsp.py checks each routine against its scipy
counterpart with named tolerances).

* :func:`fir_filter` — a causal FIR ``out_k = Σ_m b[m] x_{k−m}`` (what
  ``scipy.signal.lfilter(b, [1], x)`` computes), tap by tap, so a NaN spoils
  only the outputs whose window holds it;
* :func:`fftconvolve` — the full linear convolution along the last axis by
  real FFTs (``scipy.signal.fftconvolve(x, y, mode="full", axes=-1)``);
* :func:`welch` — Welch's averaged periodogram: periodic Hann windows, half
  overlap, linear detrend per segment, one-sided density
  (``scipy.signal.welch(..., window="hann", detrend="linear")``);
  P. D. Welch, "The use of fast Fourier transform for the estimation of power
  spectra", IEEE Trans. Audio Electroacoust. 15(2), 1967,
  doi:10.1109/TAU.1967.1161901;
* :func:`chi2_sf` — the chi-squared survival function for an integer number
  of degrees of freedom, by its closed forms (the Poisson sum for even k,
  ``erfc`` plus a sum for odd k);
* :func:`solve_dare` — the discrete algebraic Riccati equation
  ``X = AᵀXA − AᵀXB (R + BᵀXB)⁻¹ BᵀXA + Q`` by the structured doubling
  algorithm (E. K.-W. Chu, H.-Y. Fan, W.-W. Lin, "A structure-preserving
  doubling algorithm for continuous-time algebraic Riccati equations",
  Linear Algebra Appl. 396, 2005; the discrete form of its Sec. 2);
* :class:`PiecewisePoly` — a piecewise polynomial (the part of
  ``scipy.interpolate.PPoly`` the signals use: evaluation with derivatives,
  extrapolation by the end pieces, the antiderivative that is continuous and
  0 at the first break);
* :func:`bisect_root` — a root bracketed by a sign change (for the signals'
  monotone equations, where ``scipy.optimize.brentq`` was used);
* :func:`butter_sos` and :func:`sosfiltfilt` — a digital Butterworth
  low-pass or band-pass as second-order sections (analog prototype, band
  transformation, bilinear transform with pre-warping: S. Butterworth, "On
  the theory of filter amplifiers", Wireless Engineer 7, 1930; A. V.
  Oppenheim, R. W. Schafer, "Discrete-Time Signal Processing", 3rd ed.,
  Sec. 7.2), applied forward and backward with odd extension and
  steady-state initial conditions as ``scipy.signal.sosfiltfilt`` does
  (F. Gustafsson, "Determining the initial states in forward-backward
  filtering", IEEE Trans. Signal Process. 44(4), 1996). The recursion is
  applied through its impulse response (closed form per section, the
  sections convolved, truncated where it has decayed below double
  precision), so the filter runs in FFTs rather than a Python loop.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

__all__ = ["fir_filter", "fftconvolve", "correlation_lags", "welch", "chi2_sf",
           "solve_dare", "PiecewisePoly", "bisect_root", "butter_sos", "sosfiltfilt",
           "sim_extra_missing"]


def sim_extra_missing(what: str) -> ImportError:
    """The error of a part that needs scipy (the simulators and the seeds'
    reproductions: the [sim] extra, also part of [cli]) when it is missing;
    ``name="scipy"`` lets the command line word it as a missing extra."""
    return ImportError(f"{what} needs scipy, which homodiff does not install by default: "
                       "pip install 'homodiff[sim]'", name="scipy")


# ------------------------------------------------------------------ FIR, FFT


def fir_filter(b: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``out[..., k] = Σ_{m ≤ k} b[m] x[..., k − m]`` along the last axis (zero
    initial state, as ``scipy.signal.lfilter(b, [1.0], x, axis=-1)``)."""
    b = np.asarray(b, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    out = np.zeros(x.shape)
    n = x.shape[-1]
    for m in range(min(b.size, n)):
        out[..., m:] += b[m] * x[..., : n - m]
    return out


def next_fast_len(n: int) -> int:
    """The smallest 2-3-5-smooth integer >= n (a fast FFT length)."""
    if n <= 6:
        return max(n, 1)
    best = 1 << (n - 1).bit_length()
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            q = -(-n // p35)  # ceil(n / p35), times the power of 2 reaching it
            p2 = 1 << (q - 1).bit_length()
            best = min(best, p2 * p35)
            p35 *= 3
        p5 *= 5
    return best


def fftconvolve(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Full linear convolution of the last axes (leading axes broadcast)."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    m = x.shape[-1] + y.shape[-1] - 1
    if x.shape[-1] == 0 or y.shape[-1] == 0:
        return np.zeros(np.broadcast_shapes(x.shape[:-1], y.shape[:-1]) + (0,))
    nf = next_fast_len(m)
    return np.fft.irfft(np.fft.rfft(x, nf) * np.fft.rfft(y, nf), nf)[..., :m]


def correlation_lags(n1: int, n2: int) -> np.ndarray:
    """The lags of a full cross-correlation of lengths n1 and n2."""
    return np.arange(-(n2 - 1), n1)


# -------------------------------------------------------------------- Welch


def welch(x: np.ndarray, fs: float, nperseg: int) -> tuple[np.ndarray, np.ndarray]:
    """One-sided power spectral density of a 1-D ``x`` (units²/Hz): periodic
    Hann windows of ``nperseg`` samples, overlap ``nperseg // 2``, each
    segment's least-squares line removed, the periodograms averaged."""
    x = np.asarray(x, dtype=np.float64)
    n = x.size
    nperseg = int(min(nperseg, n))
    step = nperseg - nperseg // 2
    k = np.arange(nperseg)
    win = 0.5 - 0.5 * np.cos(2.0 * np.pi * k / nperseg)  # periodic Hann
    nseg = (n - nperseg) // step + 1
    idx = np.arange(nseg)[:, None] * step + k[None, :]
    seg = x[idx]
    # linear detrend of each segment (least squares on a centred abscissa)
    u = k - 0.5 * (nperseg - 1)
    uu = float(np.dot(u, u))
    slope = (seg @ u) / uu if uu > 0 else np.zeros(nseg)
    seg = seg - seg.mean(axis=1, keepdims=True) - slope[:, None] * u[None, :]
    spec = np.abs(np.fft.rfft(seg * win, axis=1)) ** 2 / (fs * float(np.dot(win, win)))
    if nperseg % 2:
        spec[:, 1:] *= 2.0
    else:
        spec[:, 1:-1] *= 2.0
    return np.fft.rfftfreq(nperseg, 1.0 / fs), spec.mean(axis=0)


# --------------------------------------------------------------- chi-squared


def chi2_sf(x: float, k: int) -> float:
    """P(X > x) for X chi-squared with an integer k >= 1 degrees of freedom.

    Even k: ``exp(−x/2) Σ_{j < k/2} (x/2)^j / j!``; odd k:
    ``erfc(√(x/2)) + exp(−x/2) Σ_{j=1}^{(k−1)/2} (x/2)^(j−1/2) / Γ(j + 1/2)``.
    """
    k = int(k)
    if k < 1:
        raise ValueError(f"k: degrees of freedom must be >= 1, got {k}")
    if not x > 0:
        return 1.0 if not math.isnan(x) else math.nan
    if math.isinf(x):
        return 0.0
    half = 0.5 * x
    if k % 2 == 0:
        term, s = 1.0, 1.0
        for j in range(1, k // 2):
            term *= half / j
            s += term
        return min(1.0, math.exp(-half) * s)
    s = math.erfc(math.sqrt(half))
    if k > 1:
        term = math.sqrt(half) / math.gamma(1.5)  # j = 1
        acc = term
        for j in range(2, (k - 1) // 2 + 1):
            term *= half / (j - 0.5)
            acc += term
        s += math.exp(-half) * acc
    return min(1.0, s)


# --------------------------------------------------------------------- DARE

# The doubling stops when the update of X is this small relative to X (it
# converges quadratically: a few more steps reach the rounding floor).
_DARE_RTOL = 1e-15
_DARE_MAX_STEPS = 200


def solve_dare(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The stabilizing solution X of ``X = AᵀXA − AᵀXB (R + BᵀXB)⁻¹ BᵀXA + Q``
    (scipy.linalg.solve_discrete_are's convention), by structured doubling:
    ``A₀ = A, G₀ = B R⁻¹ Bᵀ, H₀ = Q``, then with ``W = I + G H``:
    ``A⁺ = A W⁻¹ A, G⁺ = G + A W⁻¹ G Aᵀ, H⁺ = H + Aᵀ H W⁻¹ A``; H → X."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    q = np.asarray(q, dtype=np.float64)
    r = np.asarray(r, dtype=np.float64)
    n = a.shape[0]
    eye = np.eye(n)
    ak = a.copy()
    gk = b @ np.linalg.solve(r, b.T)
    hk = q.copy()
    for _ in range(_DARE_MAX_STEPS):
        w = eye + gk @ hk
        wa = np.linalg.solve(w, ak)           # W⁻¹ A
        wg = np.linalg.solve(w, gk)           # W⁻¹ G
        h_new = hk + ak.T @ hk @ wa
        gk = gk + ak @ wg @ ak.T
        ak = ak @ wa
        h_new = 0.5 * (h_new + h_new.T)
        gk = 0.5 * (gk + gk.T)
        done = np.max(np.abs(h_new - hk)) <= _DARE_RTOL * max(np.max(np.abs(h_new)), 1e-300)
        hk = h_new
        if done:
            return hk
    raise np.linalg.LinAlgError("solve_dare: the doubling did not converge")


# -------------------------------------------------------- piecewise polynomials


class PiecewisePoly:
    """Piecewise polynomial: on ``[x[i], x[i+1])`` the polynomial with
    coefficients ``c[:, i]`` (highest power first) in ``t − x[i]``; outside
    ``[x[0], x[-1]]`` the end pieces extrapolate (scipy's PPoly layout)."""

    def __init__(self, c: np.ndarray, x: np.ndarray):
        self.c = np.asarray(c, dtype=np.float64)
        self.x = np.asarray(x, dtype=np.float64)
        if self.c.ndim != 2 or self.c.shape[1] != self.x.size - 1:
            raise ValueError("PiecewisePoly: c must be (degree + 1, len(x) - 1)")

    def __call__(self, t: np.ndarray, nu: int = 0) -> np.ndarray:
        c = self.c
        k = c.shape[0]
        for _ in range(nu):  # derivative coefficients
            if k == 1:
                return np.zeros(np.shape(t))
            c = c[:-1] * np.arange(k - 1, 0, -1)[:, None]
            k -= 1
        t = np.asarray(t, dtype=np.float64)
        i = np.clip(np.searchsorted(self.x, t, side="right") - 1, 0, self.x.size - 2)
        s = t - self.x[i]
        out = c[0, i]
        for j in range(1, k):
            out = out * s + c[j, i]
        return np.asarray(out, dtype=np.float64) * np.ones(t.shape)

    def antiderivative(self, nu: int = 1) -> "PiecewisePoly":
        """The antiderivative of order ``nu``: continuous, 0 at ``x[0]``."""
        pp = self
        for _ in range(nu):
            k = pp.c.shape[0]
            c2 = np.zeros((k + 1, pp.c.shape[1]))
            c2[:k] = pp.c / np.arange(k, 0, -1)[:, None]
            dx = np.diff(pp.x)
            ends = np.zeros(dx.size)  # each piece's integral over its interval
            for j in range(k):
                ends = ends * dx + c2[j]
            ends = ends * dx
            c2[k, 1:] = np.cumsum(ends[:-1])
            pp = PiecewisePoly(c2, pp.x)
        return pp


def bisect_root(f: Callable[[float], float], lo: float, hi: float, xtol: float,
                rtol: float) -> float:
    """A root of ``f`` in ``[lo, hi]`` where f changes sign, by bisection until
    the bracket is below ``xtol + rtol |x|`` (or two adjacent doubles)."""
    flo = f(lo)
    if flo == 0:
        return lo
    if (flo > 0) == (f(hi) > 0):
        raise ValueError("bisect_root: f must change sign over [lo, hi]")
    for _ in range(2200):
        mid = 0.5 * (lo + hi)
        if hi - lo <= xtol + rtol * abs(mid) or mid in (lo, hi):
            return mid
        fm = f(mid)
        if fm == 0:
            return mid
        if (fm > 0) == (flo > 0):
            lo, flo = mid, fm
        else:
            hi = mid
    return 0.5 * (lo + hi)


# -------------------------------------------------------------- Butterworth


def butter_sos(order: int, f: float | tuple[float, float], fs: float) -> np.ndarray:
    """Digital Butterworth of ``order`` as second-order sections (rows b0 b1 b2
    1 a1 a2): a low-pass with cutoff ``f`` Hz, or a band-pass ``(f_low,
    f_high)`` (2 ``order`` poles), at sampling rate ``fs``."""
    n = int(order)
    m = np.arange(-n + 1, n, 2)
    p = -np.exp(1j * np.pi * m / (2 * n))     # analog prototype, cutoff 1 rad/s
    fb = 2.0                                  # bilinear transform at fs = 2 (normalised)
    band = np.atleast_1d(np.asarray(f, dtype=np.float64)) * (2.0 / fs)
    warped = 2 * fb * np.tan(np.pi * band / fb)
    if band.size == 1:
        p = p * warped[0]
        k = warped[0] ** n
        z = np.zeros(0)
        nz_m1 = n                             # zeros at z = -1
        nz_p1 = 0
    else:
        wo = math.sqrt(warped[0] * warped[1])
        bw = warped[1] - warped[0]
        plp = p * bw / 2
        root = np.sqrt(plp * plp - wo * wo + 0j)
        p = np.concatenate([plp + root, plp - root])
        k = bw ** n
        z = np.zeros(n)                       # analog zeros at s = 0 -> z = +1
        nz_m1 = n
        nz_p1 = n
    pz = (2 * fb + p) / (2 * fb - p)
    kz = float(np.real(k * np.prod(2 * fb - z) / np.prod(2 * fb - p)))
    # sections: one conjugate pair (or the real pole) each, with two zeros
    upper = pz[pz.imag > 1e-14 * np.abs(pz)]
    real = np.sort(np.real(pz[np.abs(pz.imag) <= 1e-14 * np.abs(pz)]))
    upper = upper[np.argsort(np.abs(upper))]
    dens = [np.array([1.0, -2 * q.real, abs(q) ** 2]) for q in upper]
    for i in range(0, real.size, 2):
        rr = real[i:i + 2]
        dens.append(np.real(np.poly(rr)) if rr.size == 2 else np.array([1.0, -rr[0], 0.0]))
    zeros = [1.0] * nz_p1 + [-1.0] * nz_m1
    if nz_p1:  # band-pass: each section one zero at +1 and one at -1
        pairs = [(1.0, -1.0)] * len(dens)
    else:
        pairs = [tuple(zeros[2 * i:2 * i + 2]) for i in range(len(dens))]
    sos = np.zeros((len(dens), 6))
    for i, (d, zz) in enumerate(zip(dens, pairs)):
        num = np.real(np.poly(np.array(zz)))
        sos[i, : num.size] = num
        sos[i, 3:3 + d.size] = d
    sos[0, :3] *= kz
    return sos


# The impulse response is cut where what is left of it is below this share of
# its peak magnitude: far below double rounding of the filtered signal.
_IMPULSE_TAIL = 1e-18
_IMPULSE_MAX = 1 << 24


def _section_impulse(s: np.ndarray, n: int) -> np.ndarray:
    """Impulse response of one section over n samples, in closed form:
    1/A(z) with poles r e^{±iθ} gives g_j = r^j sin((j+1)θ)/sin θ (a real
    pole pair p1 ≠ p2: (p1^{j+1} − p2^{j+1})/(p1 − p2); one pole: p^j)."""
    b0, b1, b2, _, a1, a2 = s
    j = np.arange(n, dtype=np.float64)
    disc = a1 * a1 - 4 * a2
    if a2 == 0:
        g = (-a1) ** j
    elif disc < 0:
        r = math.sqrt(a2)
        th = math.acos(max(-1.0, min(1.0, -a1 / (2 * r))))
        g = r ** j * np.sin((j + 1) * th) / math.sin(th)
    else:
        sq = math.sqrt(disc)
        p1, p2 = (-a1 + sq) / 2, (-a1 - sq) / 2
        g = (p1 ** (j + 1) - p2 ** (j + 1)) / (p1 - p2) if p1 != p2 else (j + 1) * p1 ** j
    h = b0 * g
    h[1:] += b1 * g[:-1]
    h[2:] += b2 * g[:-2]
    return h


def _impulse(sos: np.ndarray) -> np.ndarray:
    n = 0
    for s in sos:  # decay length of each section, summed (the cascade's length)
        a1, a2 = s[4], s[5]
        rad = max(abs(np.roots([1.0, a1, a2]))) if a2 != 0 else abs(a1)
        if not rad < 1:
            raise ValueError("sosfiltfilt: the filter is not stable in double precision "
                             "(the band is too narrow for the sampling rate)")
        n += int(math.ceil(math.log(_IMPULSE_TAIL) / math.log(rad))) + 3 if rad > 0 else 3
    if n > _IMPULSE_MAX:
        raise ValueError("sosfiltfilt: the band is too narrow for this sampling rate "
                         f"(impulse response longer than {_IMPULSE_MAX} samples)")
    h = np.zeros(1)
    h[0] = 1.0
    for s in sos:
        h = fftconvolve(h, _section_impulse(s, n))[:n]
    return h


def _steady_filter(h: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Filter the last axis of x through impulse response h, starting in the
    steady state of the constant x[..., 0] (as sosfilt with sosfilt_zi * x0)."""
    n = x.shape[-1]
    y = fftconvolve(x, h)[..., :n]
    tail = float(h.sum()) - np.cumsum(h)[:n]      # Σ_{m > k} h[m]
    if tail.size < n:
        tail = np.concatenate([tail, np.zeros(n - tail.size)])
    return y + x[..., :1] * tail


def sosfiltfilt(sos: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Zero-phase filtering of the last axis: odd extension by scipy's default
    ``padlen = 3 (2 sections + 1 − trailing zeros)``, the filter forward from
    the steady state of the first sample, then backward likewise."""
    sos = np.asarray(sos, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    nz = min(int((sos[:, 2] == 0).sum()), int((sos[:, 5] == 0).sum()))
    padlen = 3 * (2 * len(sos) + 1 - nz)
    n = x.shape[-1]
    if n <= padlen:
        raise ValueError(f"sosfiltfilt: the signal needs more than {padlen} samples")
    left = 2 * x[..., :1] - x[..., padlen:0:-1]
    right = 2 * x[..., -1:] - x[..., -2:-padlen - 2:-1]
    ext = np.concatenate([left, x, right], axis=-1)
    h = _impulse(sos)
    y = _steady_filter(h, ext)
    y = _steady_filter(h, y[..., ::-1])[..., ::-1]
    return y[..., padlen:padlen + n]
