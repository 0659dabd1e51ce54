"""Objectives of the tuner (issue 11): what a parameter set's estimate costs.

Every objective is built once from the data (:func:`make_objective`) and then
called on the estimates of a chunk of parameter sets, ``loss(z1, z2)`` with
arrays shaped (sets, channels, n), returning one loss per set. The first
``WARMUP_FRACTION`` of the samples from the first accepted one (the latest
channel's) is left out of every loss (the start-up transient from
``z2 = 0``). With several channels the loss of a set is the
geometric mean of its channels' losses, so channels in different units weigh
the same and the loss keeps the units of a single channel's.

Objectives
----------
``"vbkb"`` (no ground truth)
    van Breugel, Kutz & Brunton, "Numerical differentiation of noisy data: a
    unifying multi-objective optimization framework", IEEE Access 8 (2020)
    196865-196877, doi:10.1109/ACCESS.2020.3034077: fidelity of the integrated
    derivative to the data plus ``gamma`` times the total variation of the
    derivative. Fidelity: a Huber root-mean error of ``y - (int v dt + c)``
    (``c`` the median offset), quadratic within ``HUBER_M`` robust standard
    deviations of the residual and linear beyond, so that outliers do not
    decide the gains. Total variation: ``sum |v_{k+1} - v_k| / n``, the
    normalisation of the paper's code. ``gamma`` from the cutoff (see
    :func:`vbkb_gamma`), the cutoff given or estimated from the spectrum
    (:func:`estimate_cutoff`).
``"prediction"`` (no ground truth)
    One-step-ahead prediction error of ``y``: our schemes predict the next
    sample as ``z1_k + h_{k+1} z2_k``; the loss is the Huber root-mean
    prediction error (the prediction-error criterion whose minimum gives a
    Kalman filter its optimal gain on linear Gaussian problems: Ljung,
    "System Identification: Theory for the User", 2nd ed., Prentice Hall
    1999, ch. 7). :func:`whiteness` checks the residual of the chosen set.
``"smoother"`` (no ground truth; the default of ``objective="auto"``)
    RMSE of the velocity against a surrogate reference: the derivative of a
    zero-phase (non-causal) low-pass of the data, whose cutoff is chosen by
    the ``"vbkb"`` loss (:func:`smoother_reference`). The multi-objective
    loss was built for, and fitted on, such offline smoothers (van Breugel et
    al. tune a Butterworth ``filtfilt`` derivative with it); a centred
    smoother has no lag, so its error is several times below that of any
    causal differentiator on the same data (measured 5-20x on the benchmark,
    docs/tuning.md), and the RMSE against it ranks the causal method's
    parameter sets -- its lag (theta, omega) and its noise together -- nearly
    as the RMSE against the truth does. ``"vbkb"`` applied to the causal
    method itself ranks theta wrongly (it rewards the smoothness of a lagging
    estimate), measured in docs/tuning.md.
``"reference"`` (ground truth)
    RMSE of the velocity against a reference (a trusted sensor, a
    simulation's truth), over the finite reference samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import _dsp

__all__ = ["OBJECTIVES", "WARMUP_FRACTION", "HUBER_M", "noise_sigma", "estimate_cutoff",
           "vbkb_gamma", "whiteness", "make_objective", "Objective", "smoother_reference",
           "smoothed_derivatives"]

OBJECTIVES = ("auto", "smoother", "vbkb", "prediction", "reference")
#: What objective="auto" uses without a reference (docs/tuning.md: measured
#: on bench/accuracy.py's 12 classic problems with bench/tune_bench.py
#: --objectives-only: RMSE over the truth-tuned RMSE, geometric mean over the
#: problems; smoother 1.00-1.03 for every seeds' method, vbkb 1.06-1.42,
#: prediction 1.0-2.0).
AUTO_NO_REFERENCE = "smoother"
#: Per-method exceptions to AUTO_NO_REFERENCE (none since the smoother
#: objective: the implicit scheme, 1.001 with "prediction", is at 1.00 with
#: it too).
AUTO_BY_METHOD: dict[str, str] = {}

# Share of the samples left out of every loss at the start: the transient of a
# differentiator started at z2 = 0 (the benchmark leaves out 1 s of 6 s; 5 %
# keeps most of the data while excluding the first time constants of every
# bandwidth the search reaches, >= 3 / n).
WARMUP_FRACTION = 0.05
# Huber threshold in robust standard deviations (1.4826 MAD) of the residual:
# quadratic (an RMS) for Gaussian residuals up to 3 sigma, linear beyond, so
# isolated outliers count by their size, not its square.
HUBER_M = 3.0
# Robust scale statistics (median) on at most this many samples per set: the
# gather and the two partitions cost more than the native pass itself on 2^14
# samples (3 ms against 0.75 ms per set of 32768 samples, measured); 2^12
# give the MAD and the median offset to ~2 % of the residual's scatter, a
# small change of the Huber threshold (3 sigma) and of a constant offset.
ROBUST_SUBSAMPLE = 1 << 12
# Order of the differences of the noise estimate: the 4th difference of a
# smooth signal is ~ h^4 y'''' (negligible), that of white noise has variance
# C(8, 4) sigma^2 = 70 sigma^2.
NOISE_DIFF_ORDER = 4
# Cutoff estimate: the frequency below which this share of the signal's power
# above the noise floor lies.
CUTOFF_POWER_SHARE = 0.99
# The noise floor of the spectrum is the median power density over the upper
# part [CUTOFF_FLOOR_BAND * f_Nyquist, f_Nyquist] (assumed noise-dominated).
CUTOFF_FLOOR_BAND = 0.5
# Welch segments of n / CUTOFF_SEGMENTS samples (50 % overlap): the
# resolution 1 / (segment duration) must resolve the slow content of a short
# record (a 6 s record: 0.5 Hz), the median floor tolerates the variance.
CUTOFF_SEGMENTS = 2
# Lags of the whiteness check (Ljung & Box, "On a measure of lack of fit in
# time series models", Biometrika 65 (1978) 297-303).
WHITENESS_LAGS = 10
_MAD_TO_SIGMA = 1.4826  # 1 / Phi^-1(3/4): MAD of a Gaussian -> its sigma
# The surrogate reference of "smoother": the magnitude response of a
# Butterworth low-pass of this order applied forward and backward
# (|H|^2 = 1 / (1 + (f / f_c)^(2 N)), zero phase): sharp enough to keep the
# signal's band and drop the noise above it, smooth enough (no brick wall) not
# to ring over a record's steps.
SMOOTHER_ORDER = 4
# Cutoffs tried for the smoother: SMOOTHER_CUTOFFS log-spaced over
# [f_c / SMOOTHER_SPAN_DOWN, min(f_c * SMOOTHER_SPAN_UP, SMOOTHER_MAX_NYQ f_N)]
# around the spectrum's estimate f_c (the vbkb loss of the smoother chose
# 7-15 f_c on the benchmark: the 99 % power share is conservative), then
# SMOOTHER_REFINE more within one step of the best.
SMOOTHER_CUTOFFS = 24
SMOOTHER_REFINE = 6
SMOOTHER_SPAN_DOWN = 10.0
SMOOTHER_SPAN_UP = 100.0
SMOOTHER_MAX_NYQ = 0.9
# Reflected padding on each side (share of n): the FFT's circular wrap-around
# sees a continuous, odd-symmetric extension instead of a jump.
SMOOTHER_PAD = 0.25
# The surrogate is left out (NaN) over the last max(SMOOTHER_EDGE n, 1 / f_c)
# of the record (s): its edge effect (the first samples are the warm-up).
SMOOTHER_EDGE = 0.01
# Records longer than this: the smoother's cutoff is chosen on
# SMOOTHER_SEGMENTS evenly spaced segments of SMOOTHER_SELECT_SAMPLES /
# SMOOTHER_SEGMENTS samples (the surrogate itself is computed on the whole
# record): 0.3 s -> 0.1 s on 10^5 samples (measured with 2^15; 2^14 halves
# the rest, the same tuned RMSE on the benchmark's 10^5-sample signal).
SMOOTHER_SELECT_SAMPLES = 1 << 14
SMOOTHER_SEGMENTS = 4
# Sets of smoother cutoffs per vbkb loss call (memory: sets * n doubles).
_SMOOTHER_CHUNK = 8


# --------------------------------------------------------------------------
# data statistics


def _mad_sigma(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    if x.size == 0:
        return 0.0
    return float(_MAD_TO_SIGMA * np.median(np.abs(x - np.median(x))))


def noise_sigma(y: np.ndarray) -> float:
    """White-noise standard deviation of one channel, from its 4th differences.

    ``sigma = MAD(diff(y, 4)) * 1.4826 / sqrt(70)``, NaN samples dropped (the
    differences then span them, which the median shrugs off). When more than
    half the differences are 0 (a quantised, slow signal: the MAD is 0), the
    RMS of the differences is used instead.
    """
    y = np.asarray(y, dtype=np.float64)
    y = y[np.isfinite(y)]
    k = NOISE_DIFF_ORDER
    if y.size <= k + 1:
        return 0.0
    d = np.diff(y, k)
    norm = math.sqrt(math.comb(2 * k, k))
    s = _mad_sigma(d)
    if s == 0.0:
        s = float(np.sqrt(np.mean(d * d)))
    return s / norm


def estimate_cutoff(y: np.ndarray, h: float) -> float:
    """Cutoff frequency (Hz) of the signal's content, from its spectrum.

    Welch's power spectral density (homodiff._dsp.welch, Hann windows, linear
    detrend) of the first difference of ``y`` (pre-whitening: the spectra of
    positions fall too steeply for a window's leakage), divided by the
    difference's gain ``|2 sin(pi f h)|^2 / h^2``; the noise floor is the
    median density over ``[0.5 f_N, f_N]``; the cutoff is the frequency below
    which ``CUTOFF_POWER_SHARE`` of the power above that floor lies. Bounded
    to ``[2 / (n h), f_N / 2]``. NaN samples are filled by linear
    interpolation first (the spectrum needs a regular grid; with timestamps
    the nominal period is used).
    """
    y = np.asarray(y, dtype=np.float64)
    n = y.size
    ok = np.isfinite(y)
    if not ok.all():
        idx = np.arange(n)
        y = np.interp(idx, idx[ok], y[ok])
    fn = 0.5 / h
    lo, hi = 2.0 / (n * h), 0.5 * fn
    d = np.diff(y) / h
    nper = int(min(d.size, max(256, d.size // CUTOFF_SEGMENTS)))
    f, p = _dsp.welch(d, 1.0 / h, nper)
    g = (2.0 * np.sin(np.pi * f * h) / h) ** 2
    keep = f > 0
    f, p = f[keep], p[keep] / g[keep]
    band = f >= CUTOFF_FLOOR_BAND * fn
    floor = float(np.median(p[band])) if band.any() else 0.0
    excess = np.clip(p - floor, 0.0, None)
    total = float(excess.sum())
    if not total > 0:
        return hi
    c = np.cumsum(excess) / total
    fc = float(f[min(int(np.searchsorted(c, CUTOFF_POWER_SHARE)), f.size - 1)])
    return float(min(max(fc, lo), hi))


def _regular(y: np.ndarray, h: float, h_k: np.ndarray | None) -> tuple:
    """y on a regular grid of period h (NaN filled by linear interpolation;
    irregular samples interpolated at the nominal period) and the sample
    times (None when y is regular)."""
    y = np.asarray(y, dtype=np.float64)
    n = y.size
    ok = np.isfinite(y)
    if h_k is None:
        if not ok.all():
            idx = np.arange(n)
            y = np.interp(idx, idx[ok], y[ok])
        return y, None
    t = np.concatenate([[0.0], np.cumsum(h_k[1:])])
    tg = np.arange(0.0, t[-1] + 0.5 * h, h)
    return np.interp(tg, t[ok], y[ok]), t


def smoothed_derivatives(y: np.ndarray, h: float, cutoffs) -> np.ndarray:
    """Derivatives of zero-phase low-passes of a regular signal y (n,), one
    per cutoff (Hz): shaped (len(cutoffs), n).

    y is extended by odd reflection about each end (SMOOTHER_PAD n samples),
    transformed once (numpy.fft.rfft), multiplied by the zero-phase
    Butterworth magnitude ``1 / (1 + (f / f_c)^(2 N))`` (N =
    SMOOTHER_ORDER; S. Butterworth, "On the theory of filter amplifiers",
    Wireless Engineer 7 (1930) 536-541; what ``filtfilt`` of an order-N
    Butterworth gives in magnitude) and by ``2 pi i f`` (the derivative),
    and transformed back."""
    n = y.size
    pad = min(n - 1, max(1, int(SMOOTHER_PAD * n)))
    a = np.concatenate([2.0 * y[0] - y[pad:0:-1], y, 2.0 * y[-1] - y[-2:-pad - 2:-1]])
    N = a.size
    F = np.fft.rfft(a)
    f = np.fft.rfftfreq(N, h)
    dF = F * (2j * np.pi * f)
    out = np.empty((len(cutoffs), n))
    for i, fc in enumerate(cutoffs):
        g = 1.0 / (1.0 + (f / fc) ** (2 * SMOOTHER_ORDER))
        out[i] = np.fft.irfft(dF * g, N)[pad:pad + n]
    return out


def smoother_reference(y2: np.ndarray, h: float, h_k: np.ndarray | None = None,
                       cutoff: float | None = None) -> tuple[np.ndarray, dict]:
    """The surrogate reference velocity of the ``"smoother"`` objective.

    Per channel: derivatives of zero-phase low-passes of the data
    (:func:`smoothed_derivatives`) over a log-spaced range of cutoffs around
    ``cutoff`` (given, else :func:`estimate_cutoff`), refined around the
    best; the one with the lowest ``"vbkb"`` loss (Huber fidelity of its
    integral plus gamma times its total variation, gamma from ``cutoff``)
    is the reference. NaN at the input's NaN samples and over the last
    ``max(SMOOTHER_EDGE n, 1 / f)`` samples (its edge). Irregular samples
    (``h_k``): computed on a regular grid of period h, interpolated back.

    Returns (reference (C, n), info: ``smoother_cutoff`` per channel and the
    ``cutoff`` (the spectrum's) it was centred on).
    """
    C, n = y2.shape
    ref = np.empty((C, n))
    chosen, centres = [], []
    fn = 0.5 / h
    for c in range(C):
        yr, t = _regular(y2[c], h, h_k)
        fc0 = float(cutoff) if cutoff is not None else estimate_cutoff(yr, h)
        m = yr.size
        lo = max(fc0 / SMOOTHER_SPAN_DOWN, 1.0 / (m * h))
        hi = max(min(fc0 * SMOOTHER_SPAN_UP, SMOOTHER_MAX_NYQ * fn), lo * 1.0001)
        # a long record: the cutoff is chosen on SMOOTHER_SEGMENTS evenly
        # spaced segments (smoothed each on its own, one joint loss), as the
        # search's coarse grid is (the choice costs the same for any length)
        if m > SMOOTHER_SELECT_SAMPLES:
            w = SMOOTHER_SELECT_SAMPLES // SMOOTHER_SEGMENTS
            starts = np.linspace(0, m - w, SMOOTHER_SEGMENTS).round().astype(int)
            segs = [yr[a:a + w] for a in starts]
        else:
            segs = [yr]
        ob = make_objective("vbkb", np.vstack(segs), h, None, cutoff=fc0)

        def losses(fcs):
            L = np.empty(len(fcs))
            for a in range(0, len(fcs), _SMOOTHER_CHUNK):
                part = fcs[a:a + _SMOOTHER_CHUNK]
                V = np.stack([smoothed_derivatives(sg, h, part) for sg in segs], axis=1)
                L[a:a + _SMOOTHER_CHUNK] = ob(V, V)
            return L

        fcs = np.geomspace(lo, hi, SMOOTHER_CUTOFFS)
        L = losses(fcs)
        k = int(np.argmin(L))
        step = (hi / lo) ** (1.0 / (SMOOTHER_CUTOFFS - 1))
        fine = fcs[k] * step ** np.linspace(-1.0, 1.0, SMOOTHER_REFINE + 2)[1:-1]
        fine = np.clip(fine, lo, hi)
        Lf = losses(fine)
        best = fine[int(np.argmin(Lf))] if Lf.min() < L[k] else fcs[k]
        v = smoothed_derivatives(yr, h, [best])[0]
        if t is not None:
            v = np.interp(t, np.arange(v.size) * h, v)
        v[~np.isfinite(y2[c])] = np.nan
        edge = max(int(SMOOTHER_EDGE * n), int(math.ceil(1.0 / (best * h))))
        v[max(n - edge, n // 2):] = np.nan
        ref[c] = v
        chosen.append(float(best))
        centres.append(fc0)
    return ref, {"smoother_cutoff": chosen, "cutoff": float(np.exp(np.mean(np.log(centres))))}


def vbkb_gamma(cutoff: float, dt: float, *, paper: bool = False) -> float:
    """Weight of the total variation in the van Breugel-Kutz-Brunton loss.

    The paper's heuristic (Sec. V) is ``ln gamma = -1.6 ln f_c - 0.71 ln dt
    - 5.1`` (``f_c`` in Hz, ``dt`` in s): ``paper=True``. Its ``gamma`` has
    units s^0.89 where the loss needs seconds (fidelity [y] = gamma * TV
    [y/s]), so it is not invariant under a change of time unit (the loss
    changes by c^0.11 when time is scaled by c). The default is the
    dimensionally consistent form nearest to it: the exponent of ``dt`` set to
    -0.6 (so gamma ~ s^1) and the constant matched to the paper's at
    ``dt = 10 ms``, the geometric centre of the periods it was fitted on:
    ``ln gamma = -1.6 ln f_c - 0.6 ln dt - 5.1 - 0.11 ln 0.01``. The two
    differ by at most a factor 1.7 over dt in [0.1 ms, 1 s].
    """
    if paper:
        return math.exp(-1.6 * math.log(cutoff) - 0.71 * math.log(dt) - 5.1)
    return math.exp(-1.6 * math.log(cutoff) - 0.6 * math.log(dt) - 5.1 - 0.11 * math.log(0.01))


def whiteness(r: np.ndarray, lags: int = WHITENESS_LAGS) -> dict[str, float]:
    """Whiteness of a residual: autocorrelations and the Ljung-Box statistic.

    Returns ``rho1`` (lag-1 autocorrelation), ``max_rho`` (largest |rho_k|,
    k = 1..lags), ``q`` (Ljung-Box Q) and ``p_value`` (chi-squared with
    ``lags`` degrees of freedom). On long records a small p-value flags even
    a harmless correlation: read ``max_rho`` for the size of it.
    """
    r = np.asarray(r, dtype=np.float64)
    r = r[np.isfinite(r)]
    n = r.size
    if n <= lags + 1:
        return {"rho1": math.nan, "max_rho": math.nan, "q": math.nan, "p_value": math.nan}
    r = r - r.mean()
    den = float(np.einsum("i,i->", r, r))
    if den == 0.0:
        return {"rho1": 0.0, "max_rho": 0.0, "q": 0.0, "p_value": 1.0}
    # elementwise products, not np.dot: a BLAS call spins its threads, which
    # cost 0.3 s on 10^5 samples on the loaded two-core machine (measured)
    rho = np.array([float(np.einsum("i,i->", r[k:], r[:-k])) / den
                    for k in range(1, lags + 1)])
    q = float(n * (n + 2) * np.sum(rho ** 2 / (n - np.arange(1, lags + 1))))
    return {"rho1": float(rho[0]), "max_rho": float(np.max(np.abs(rho))), "q": q,
            "p_value": _dsp.chi2_sf(q, lags)}


# --------------------------------------------------------------------------
# losses on (sets, channels, n) estimates


def _robust_center_scale(r: np.ndarray, sub: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Median and robust standard deviation (1.4826 MAD) of each row of
    r (p, C, m), on the subsample indices ``sub[c]`` of channel c -> (p, C, 1)."""
    p, C = r.shape[0], r.shape[1]
    med = np.empty((p, C, 1))
    sd = np.empty((p, C, 1))
    for c in range(C):
        x = r[:, c, sub[c]]
        m = np.median(x, axis=-1, keepdims=True)
        med[:, c] = m
        sd[:, c] = _MAD_TO_SIGMA * np.median(np.abs(x - m), axis=-1, keepdims=True)
    return med, sd


def _huber_rme(r: np.ndarray, sub: list[np.ndarray], mask: np.ndarray | None = None,
               scale: np.ndarray | None = None) -> np.ndarray:
    """Huber root-mean error of residuals (p, C, m) -> (p, C); ``r`` is
    overwritten (the losses run on large chunks: no temporaries).

    ``s * sqrt(2 mean(rho(r / s)))``, ``rho`` the Huber function with
    threshold ``c = HUBER_M`` and ``s`` the robust standard deviation (1.4826
    MAD, on the strided subsample ``sub``) of each row: equals the RMS for
    Gaussian residuals within the threshold. With ``m = min(|r|/s, c)``,
    ``rho = m^2 / 2 + c (|r|/s - m)``. Masked-out samples (False in ``mask``,
    (1, C, m)) do not count; ``r`` must be 0 there.
    """
    if scale is None:
        _, scale = _robust_center_scale(r, sub)
    count = float(r.shape[-1]) if mask is None else np.maximum(mask.sum(axis=-1), 1)
    s = scale
    if np.any(s <= 0):
        # a residual with more than half its samples equal (s = 0): its RMS
        rms = np.sqrt(np.einsum("...i,...i->...", r, r) / count)[..., None]
        s = np.where(s > 0, s, rms)
        s = np.where(s > 0, s, 1.0)
    c = HUBER_M
    np.abs(r, out=r)
    r *= 1.0 / s
    sum_a = r.sum(axis=-1)
    np.minimum(r, c, out=r)
    sum_m = r.sum(axis=-1)
    sum_m2 = np.einsum("...i,...i->...", r, r)
    rho = 0.5 * sum_m2 + (c * (sum_a - sum_m) if math.isfinite(c) else 0.0)  # c = inf: RMS
    return s[..., 0] * np.sqrt(2.0 * rho / count)


def _masked_mean(x: np.ndarray, mask: np.ndarray | None) -> np.ndarray:
    if mask is None:
        return x.mean(axis=-1)
    w = mask.astype(np.float64)
    return (x * w).sum(axis=-1) / np.maximum(w.sum(axis=-1), 1.0)


def _combine(per_channel: np.ndarray) -> np.ndarray:
    """(p, C) -> (p,): geometric mean over channels; non-finite -> inf."""
    with np.errstate(divide="ignore", invalid="ignore"):
        # a channel with a zero loss (exactly fitted, e.g. a flat segment) adds
        # the same large negative log to every set instead of -inf
        lg = np.log(np.maximum(per_channel, np.finfo(np.float64).tiny))
    out = np.exp(lg.mean(axis=-1))
    out[~np.isfinite(out)] = np.inf
    bad = ~np.all(np.isfinite(per_channel), axis=-1)
    out[bad] = np.inf
    return out


@dataclass
class Objective:
    """A loss built from the data; ``loss(z1, z2)`` on (p, C, n) estimates."""

    name: str
    y: np.ndarray              # (C, n)
    h: float                   # nominal period
    h_k: np.ndarray | None     # per-sample periods or None
    start: int                 # first sample counted
    info: dict[str, Any] = field(default_factory=dict)
    reference: np.ndarray | None = None
    _valid: np.ndarray | None = None

    def __post_init__(self) -> None:
        self._valid = np.isfinite(self.y)
        self._all_valid = bool(self._valid.all())
        self._subs: dict = {}
        if self.reference is not None:
            # counted: a finite reference from the first accepted sample on
            # (no estimate before it: NaN outputs)
            started = np.cumsum(self._valid, axis=-1) > 0
            self._ref_ok = np.isfinite(self.reference) & started
            self._ref0 = np.where(self._ref_ok, self.reference, 0.0)
        for s in (self.start, self.start + 1):  # before any thread reads them
            self._subsample(s)

    def _mask(self, s: int) -> np.ndarray | None:
        """Finite samples from s on, (1, C, n - s); None when all are."""
        return None if self._all_valid else self._valid[None, :, s:]

    def _subsample(self, s: int) -> list[np.ndarray]:
        """Per channel: indices (from s on) of a strided subsample of the
        finite samples, at most ROBUST_SUBSAMPLE of them."""
        if s not in self._subs:
            out = []
            for c in range(self.y.shape[0]):
                idx = np.flatnonzero(self._valid[c, s:])
                out.append(idx[:: max(1, idx.size // ROBUST_SUBSAMPLE)])
            self._subs[s] = out
        return self._subs[s]

    def __call__(self, z1: np.ndarray, z2: np.ndarray) -> np.ndarray:
        name = "reference" if self.name == "smoother" else self.name
        return getattr(self, "_loss_" + name)(z1, z2)

    # -- van Breugel, Kutz & Brunton 2020
    def _loss_vbkb(self, z1: np.ndarray, z2: np.ndarray) -> np.ndarray:
        s = self.start
        v = z2[..., s:]
        mask = self._mask(s)
        if mask is not None:  # (NaN before the first accepted sample)
            v = np.where(np.isfinite(v), v, 0.0)
        if self.h_k is None:
            # trapezoid: I_k = h (S_k - v_0 / 2 - v_k / 2), S the running sum
            r = np.cumsum(v, axis=-1)
            r -= 0.5 * v[..., :1]
            r -= 0.5 * v
            r *= -self.h
        else:
            inc = 0.5 * self.h_k[s + 1:] * (v[..., 1:] + v[..., :-1])
            r = np.zeros_like(v)
            np.cumsum(inc, axis=-1, out=r[..., 1:])
            r *= -1.0
        r += self.y[None, :, s:]  # y - integral
        if mask is not None:
            r *= mask
            np.nan_to_num(r, copy=False, nan=0.0)
        sub = self._subsample(s)
        med, scale = _robust_center_scale(r, sub)
        r -= med  # the offset c
        if mask is not None:
            r *= mask
        fid = _huber_rme(r, sub, mask, scale)
        d = r  # reused as the buffer of the velocity's differences
        d = d[..., 1:]
        np.subtract(v[..., 1:], v[..., :-1], out=d)
        np.abs(d, out=d)
        tv = d.sum(axis=-1) / v.shape[-1]
        return _combine(fid + self.info["gamma"] * tv)

    # -- one-step-ahead prediction error
    def _prediction_residual(self, z1: np.ndarray, z2: np.ndarray) -> np.ndarray:
        s = self.start
        hk = self.h if self.h_k is None else self.h_k[s + 1:]
        r = z2[..., s:-1] * (-hk)
        r -= z1[..., s:-1]
        r += self.y[None, :, s + 1:]
        return r

    def _loss_prediction(self, z1: np.ndarray, z2: np.ndarray) -> np.ndarray:
        r = self._prediction_residual(z1, z2)
        mask = self._mask(self.start + 1)
        if mask is not None:
            r *= mask
            np.nan_to_num(r, copy=False, nan=0.0)
        sub = self._subsample(self.start + 1)
        med, scale = _robust_center_scale(r, sub)
        return _combine(_huber_rme(r, sub, mask, scale))

    # -- against a reference velocity
    def _loss_reference(self, z1: np.ndarray, z2: np.ndarray) -> np.ndarray:
        s = self.start
        d = z2[..., s:] - self._ref0[None, :, s:]
        d *= self._ref_ok[None, :, s:]
        if not self._all_valid:  # NaN outputs before the first accepted sample
            np.nan_to_num(d, copy=False, nan=0.0)
        count = np.maximum(self._ref_ok[None, :, s:].sum(axis=-1), 1)
        return _combine(np.sqrt(np.einsum("...i,...i->...", d, d) / count))

    def residual_check(self, z1: np.ndarray, z2: np.ndarray) -> dict[str, float]:
        """Whiteness of the one-step prediction residual of one set (C, n),
        on channel 0 (the worst channel's ``max_rho`` is reported too)."""
        r = self._prediction_residual(z1[None], z2[None])[0]
        mask = self._valid[:, self.start + 1:]
        checks = [whiteness(np.where(mask[c], r[c], np.nan)) for c in range(r.shape[0])]
        out = dict(checks[0])
        out["worst_max_rho"] = max(c["max_rho"] for c in checks)
        return out


def make_objective(name: str, y2: np.ndarray, h: float, h_k: np.ndarray | None, *,
                   cutoff: float | None = None, reference: np.ndarray | None = None,
                   surrogate: np.ndarray | None = None) -> Objective:
    """The objective ``name`` (not "auto") for the signal ``y2`` (C, n).

    ``surrogate``: for ``"smoother"``, a surrogate reference already computed
    (segments of a long record's, :func:`smoother_reference` on the whole
    record)."""
    n = y2.shape[1]
    # the warm-up counts from the first accepted sample (the latest channel's)
    first = max(int(np.argmax(np.isfinite(row))) for row in y2)
    start = min(first + int(WARMUP_FRACTION * (n - first)), max(n - 32, 0))
    info: dict[str, Any] = {}
    if name == "vbkb":
        if cutoff is None:
            fcs = [estimate_cutoff(y2[c], h) for c in range(y2.shape[0])]
            fc = float(np.exp(np.mean(np.log(fcs))))
            info["cutoff_source"] = "estimated from the spectrum"
        else:
            fc = float(cutoff)
            info["cutoff_source"] = "given"
        info["cutoff"] = fc
        info["gamma"] = vbkb_gamma(fc, h)
    elif name == "smoother":
        if surrogate is None:
            surrogate, sinfo = smoother_reference(y2, h, h_k, cutoff)
            info.update(sinfo)
            info["cutoff_source"] = "given" if cutoff is not None else \
                "estimated from the spectrum"
        reference = surrogate
    elif name == "reference":
        if reference is None:
            raise ValueError("reference: objective='reference' needs reference= (a velocity "
                             "shaped like y)")
    elif name != "prediction":
        raise ValueError(f"objective must be one of {', '.join(OBJECTIVES)}; got {name!r}")
    info["noise_sigma"] = [noise_sigma(y2[c]) for c in range(y2.shape[0])]
    return Objective(name, y2, h, h_k, start, info, reference)
