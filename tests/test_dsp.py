"""homodiff._dsp (issue 14: numpy is the only runtime dependency) against the
scipy routines it replaces; scipy is a test dependency (the [test] extra).

Each tolerance is relative to the scale of the compared quantity (its
largest magnitude), with the reason next to it."""

import math

import numpy as np
import pytest
import scipy.fft
import scipy.interpolate
import scipy.linalg
import scipy.optimize
import scipy.signal
import scipy.stats

from homodiff import _dsp

# Sums of the same products in another order (taps, FFT butterflies,
# segment averages): a few ulps times the number of terms' log.
SUM_REL_TOL = 1e-13
# The Riccati solution: two valid solvers agree to the conditioning of the
# equation, which grows as the noise ratio falls (measured 4.9e-9 relative at
# ratio 1e-20, order 1, where scipy's residual is 8.5e-14 and ours 4e-17;
# 4e-14 at 1e-12); the residual of ours is checked tightly.
DARE_REL_TOL = 1e-7
DARE_RESIDUAL_TOL = 1e-12
# chi-squared survival: closed forms against scipy's incomplete gamma, both
# to a few ulps of the value (measured below 1e-13 relative down to 1e-100).
CHI2_REL_TOL = 1e-12
# Butterworth sections: the same transfer function (poles and gain) computed
# by two routes; the frequency responses agree to a few ulps of the largest
# coefficient's conditioning (measured 1e-11 at order 10 band-pass).
BUTTER_RESPONSE_TOL = 1e-9
# sosfiltfilt: the recursion through its truncated impulse response (FFT)
# against the section recursion; the truncation is at 1e-18 of the peak, so
# what is left is rounding, amplified by the sections' gain at high order
# (measured 1.6e-10 of the output's std at order 10 band-pass, 2e-14 at
# order 4 low-pass).
FILTFILT_REL_TOL = 1e-8
# The root of a monotone equation, both solvers to xtol + rtol |x|.
ROOT_XTOL, ROOT_RTOL = 1e-15, 1e-14

RNG = np.random.default_rng(14)


def rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)))) / max(
        float(np.max(np.abs(b))), 1e-300)


@pytest.mark.parametrize("taps", [1, 2, 17, 101])
def test_fir_filter_is_lfilter(taps):
    x = RNG.standard_normal((3, 1000))
    b = RNG.standard_normal(taps)
    assert rel(_dsp.fir_filter(b, x), scipy.signal.lfilter(b, [1.0], x, axis=-1)) <= SUM_REL_TOL
    # a NaN spoils only the outputs whose window holds it
    x[1, 500] = np.nan
    out = _dsp.fir_filter(b, x)
    bad = np.flatnonzero(~np.isfinite(out[1]))
    assert bad.tolist() == list(range(500, min(1000, 500 + taps)))


@pytest.mark.parametrize("n1,n2", [(1000, 1000), (999, 37), (1, 5), (4097, 4097)])
def test_fftconvolve_and_lags(n1, n2):
    x = RNG.standard_normal((2, n1))
    y = RNG.standard_normal((2, n2))
    want = scipy.signal.fftconvolve(x, y, mode="full", axes=-1)
    assert rel(_dsp.fftconvolve(x, y), want) <= SUM_REL_TOL
    assert np.array_equal(_dsp.correlation_lags(n1, n2),
                          scipy.signal.correlation_lags(n1, n2, mode="full"))


@pytest.mark.parametrize("n", [1, 2, 5, 7, 8, 97, 1000, 1001, 4097, 65537, 123457])
def test_next_fast_len(n):
    assert _dsp.next_fast_len(n) == scipy.fft.next_fast_len(n, real=True)


@pytest.mark.parametrize("n,nperseg", [(5000, 256), (5000, 1000), (5000, 777), (300, 300)])
def test_welch(n, nperseg):
    x = np.cumsum(RNG.standard_normal(n)) + 3.0 * np.arange(n) / n
    f, p = _dsp.welch(x, 100.0, nperseg)
    f2, p2 = scipy.signal.welch(x, fs=100.0, window="hann", nperseg=nperseg, detrend="linear")
    assert np.allclose(f, f2, rtol=0, atol=0)
    assert rel(p, p2) <= SUM_REL_TOL


@pytest.mark.parametrize("k", [1, 2, 3, 4, 10, 11, 20, 25, 40])
def test_chi2_sf(k):
    for x in (1e-3, 0.5, 1.0, 5.0, 30.0, 100.0, 500.0):
        want = float(scipy.stats.chi2.sf(x, k))
        got = _dsp.chi2_sf(x, k)
        assert abs(got - want) <= CHI2_REL_TOL * want
    assert _dsp.chi2_sf(0.0, k) == 1.0 and _dsp.chi2_sf(math.inf, k) == 0.0
    with pytest.raises(ValueError, match="k: degrees of freedom"):
        _dsp.chi2_sf(1.0, 0)


def _dare_residual(X, A, B, Q, R):
    r = A.T @ X @ A - X - A.T @ X @ B @ np.linalg.solve(R + B.T @ X @ B, B.T @ X @ A) + Q
    return float(np.max(np.abs(r))) / float(np.max(np.abs(X)))


@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("ratio", [1e-20, 1e-12, 1e-6, 1.0, 1e6])
def test_solve_dare(order, ratio):
    # the Kalman filter's equation: integrator chain, white-noise model
    s = order + 1
    F = np.array([[1.0 / math.factorial(j - i) if j >= i else 0.0 for j in range(s)]
                  for i in range(s)])
    Q = np.array([[1.0 / ((2 * order - i - j + 1) * math.factorial(order - i)
                          * math.factorial(order - j)) for j in range(s)] for i in range(s)])
    A, B, R = F.T, np.eye(s)[:, :1], np.eye(1)
    X = _dsp.solve_dare(A, B, ratio * Q, R)
    want = scipy.linalg.solve_discrete_are(A, B, ratio * Q, R)
    assert rel(X, want) <= DARE_REL_TOL
    assert _dare_residual(X, A, B, ratio * Q, R) <= DARE_RESIDUAL_TOL


@pytest.mark.parametrize("deg", [1, 3, 5])
def test_piecewise_poly(deg):
    br = np.array([0.0, 1.0, 2.5, 4.0, 4.1])
    c = RNG.standard_normal((deg + 1, br.size - 1))
    ours, theirs = _dsp.PiecewisePoly(c, br), scipy.interpolate.PPoly(c, br, extrapolate=True)
    t = np.concatenate([np.linspace(-1.0, 5.0, 1001), br])  # the breaks themselves too
    for nu in range(deg + 2):
        assert rel(ours(t, nu), theirs(t, nu)) <= SUM_REL_TOL or not np.any(theirs(t, nu))
    for nu in (1, 2):
        assert rel(ours.antiderivative(nu)(t), theirs.antiderivative(nu)(t)) <= SUM_REL_TOL
    assert ours.antiderivative(1)(np.array([br[0]]))[0] == 0.0


def test_bisect_root():
    for f, lo, hi in ((lambda v: v ** 3 + v - 10.0, 0.0, 5.0),
                      (lambda v: v * (2.0 + math.sqrt(v)) - 0.3, 0.0, 1.0)):
        got = _dsp.bisect_root(f, lo, hi, ROOT_XTOL, ROOT_RTOL)
        want = scipy.optimize.brentq(f, lo, hi, xtol=ROOT_XTOL, rtol=ROOT_RTOL)
        assert abs(got - want) <= 2 * (ROOT_XTOL + ROOT_RTOL * abs(want))
    with pytest.raises(ValueError, match="change sign"):
        _dsp.bisect_root(lambda v: v * v + 1.0, -1.0, 1.0, ROOT_XTOL, ROOT_RTOL)


BUTTER = [(1, 10.0), (3, 50.0), (4, 50.0), (8, 200.0), (2, (5.0, 50.0)), (4, (5.0, 50.0)),
          (10, (1.0, 30.0)), (7, (0.5, 2.0))]


@pytest.mark.parametrize("order,band", BUTTER)
def test_butter_sos_and_sosfiltfilt(order, band):
    fs = 1000.0
    sos = _dsp.butter_sos(order, band, fs)
    btype = "lowpass" if np.ndim(band) == 0 else "bandpass"
    want = scipy.signal.butter(order, band, btype=btype, fs=fs, output="sos")
    assert sos.shape == want.shape
    _, h1 = scipy.signal.sosfreqz(sos, 4096)
    _, h2 = scipy.signal.sosfreqz(want, 4096)
    assert float(np.max(np.abs(h1 - h2))) <= BUTTER_RESPONSE_TOL
    x = RNG.standard_normal((2, 5000)) + 2.0  # an offset: the steady-state start matters
    ref = scipy.signal.sosfiltfilt(want, x, axis=-1)
    assert float(np.max(np.abs(_dsp.sosfiltfilt(sos, x) - ref))) <= \
        FILTFILT_REL_TOL * float(np.std(ref) + np.mean(np.abs(ref)))


def test_sosfiltfilt_refuses_short_signals_and_narrow_bands():
    sos = _dsp.butter_sos(4, 50.0, 1000.0)  # 2 sections: padlen 3 (2 * 2 + 1) = 15
    with pytest.raises(ValueError, match="needs more than 15 samples"):
        _dsp.sosfiltfilt(sos, np.ones(15))
    assert _dsp.sosfiltfilt(sos, np.ones(16)).shape == (16,)
    with pytest.raises(ValueError, match="not stable.*too narrow"):
        _dsp.sosfiltfilt(_dsp.butter_sos(10, (1e-7, 2e-7), 1000.0), np.ones(100))
    with pytest.raises(ValueError, match="too narrow.*longer than"):
        _dsp.sosfiltfilt(_dsp.butter_sos(2, 1e-4, 1000.0), np.ones(100))
