"""Tests of homodiff.metrics against values computed by hand."""

import importlib.util
import math
import pathlib
import sys

import numpy as np
import pytest
import scipy.signal

try:
    from homodiff import metrics
except ImportError:  # compiled core not built yet: the module is pure Python, load it by path
    _path = pathlib.Path(__file__).resolve().parents[1] / "src" / "homodiff" / "metrics.py"
    _spec = importlib.util.spec_from_file_location("_homodiff_metrics", _path)
    metrics = importlib.util.module_from_spec(_spec)
    sys.modules[_spec.name] = metrics
    _spec.loader.exec_module(metrics)

# Hand-computed values are exact decimal fractions; float evaluation of a few
# sums and one sqrt is off by a few ulps.
EXACT_RTOL = 1e-14
# Sub-sample lag of a smooth pulse by a parabola through three correlation
# values: the parabola's bias for a Gaussian correlation peak is a few 1e-2 samples.
SUBSAMPLE_ATOL = 0.05

EST = np.array([1.0, 2.0, 3.0, 4.0])
REF = np.array([1.0, 0.0, 3.0, 1.0])
# e = EST - REF = [0, 2, 0, 3]; e² = [0, 4, 0, 9]


def test_sse_rmse_max_by_hand():
    assert metrics.sse(EST, REF) == pytest.approx((0 + 4 + 0 + 9) / 4, rel=EXACT_RTOL)   # 3.25
    assert metrics.rmse(EST, REF) == pytest.approx(math.sqrt(3.25), rel=EXACT_RTOL)
    assert metrics.max_error(EST, REF) == 3.0
    assert metrics.max_error(-EST, -REF) == 3.0                                           # |e|, not e
    assert isinstance(metrics.sse(EST, REF), np.floating)


def test_multichannel_broadcast_and_axis():
    est = np.stack([EST, 2 * EST])            # channel 1: e = [1, 4, 3, 7] -> e² sum 1+16+9+49 = 75
    out = metrics.sse(est, REF)
    np.testing.assert_allclose(out, [13 / 4, 75 / 4], rtol=EXACT_RTOL)
    np.testing.assert_allclose(metrics.sse(est.T, REF[:, None], axis=0), out, rtol=EXACT_RTOL)
    np.testing.assert_allclose(metrics.max_error(est, REF), [3.0, 7.0])
    with pytest.raises(ValueError, match="do not broadcast"):
        metrics.sse(est, REF[:3])


def test_skip_samples_and_time_window():
    t = np.arange(4) * 0.1                     # 0.30000000000000004 for k = 3
    # skip 1 sample: e² = [4, 0, 9] -> 13/3
    assert metrics.sse(EST, REF, skip=1) == pytest.approx(13 / 3, rel=EXACT_RTOL)
    # window [0.1, 0.3] keeps k = 1, 2, 3 although t[3] > 0.3 by rounding
    assert metrics.sse(EST, REF, t=t, window=(0.1, 0.3)) == pytest.approx(13 / 3, rel=EXACT_RTOL)
    # skip 0.15 s from t[0]: keeps k = 2, 3: e² = [0, 9] -> 4.5
    assert metrics.sse(EST, REF, t=t, skip=0.15) == pytest.approx(4.5, rel=EXACT_RTOL)
    # both: window [0, 0.2] and skip 0.05 s: k = 1, 2: e² = [4, 0] -> 2
    assert metrics.sse(EST, REF, t=t, window=(0.0, 0.2), skip=0.05) == pytest.approx(2.0, rel=EXACT_RTOL)
    assert metrics.max_error(EST, REF, t=t, window=(0.0, 0.25)) == 2.0


def test_craft_window_29_31_s_holds_2001_samples():
    h = 1e-3
    t = np.arange(40000) * h
    x = np.random.default_rng(0).standard_normal(40000)
    sel = x[29000:31001]                     # 29.000 s ... 31.000 s inclusive
    assert metrics.noise_std(x, t=t, window=(29.0, 31.0)) == pytest.approx(np.std(sel), rel=1e-12)


@pytest.mark.parametrize("kwargs, match", [
    (dict(window=(0.0, 1.0)), "window: needs the sample times t"),
    (dict(t=np.arange(3.0)), r"t: must have shape \(4,\)"),
    (dict(t=np.arange(4.0), window=(2.0, 1.0)), "t0 <= t1"),
    (dict(t=np.arange(4.0), window=(5.0, 6.0)), "leave no samples"),
    (dict(skip=4), "leave no samples"),
    (dict(skip=-1), "skip: without t"),
    (dict(skip=1.5), "skip: without t"),
    (dict(t=np.arange(4.0), skip=-0.1), "skip: with t"),
    (dict(nan_policy="ignore"), "nan_policy: must be one of"),
    (dict(axis=1), "axis: must be in"),
])
def test_selection_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        metrics.sse(EST, REF, **kwargs)


def test_nan_policies():
    est = np.array([np.nan, 2.0, 3.0, 4.0])
    with pytest.raises(ValueError, match="1 NaN sample"):
        metrics.sse(est, REF)
    # omit: e² = [4, 0, 9] over n = 3
    assert metrics.sse(est, REF, nan_policy="omit") == pytest.approx(13 / 3, rel=EXACT_RTOL)
    assert metrics.max_error(est, REF, nan_policy="omit") == 3.0
    assert np.isnan(metrics.sse(est, REF, nan_policy="propagate"))
    assert metrics.sse(est, REF, skip=1) == pytest.approx(13 / 3, rel=EXACT_RTOL)   # NaN skipped
    # a NaN in ref counts too; a channel with no sample left gives NaN
    two = np.array([[np.nan, np.nan], [1.0, 3.0]])
    out = metrics.sse(two, np.zeros(2), nan_policy="omit")
    assert np.isnan(out[0]) and out[1] == pytest.approx((1 + 9) / 2, rel=EXACT_RTOL)
    assert np.isnan(metrics.max_error(two, 0.0 * two[1], nan_policy="omit")[0])


# ----------------------------------------------------------------- noise_std

def test_noise_std_by_hand():
    x = [1.0, 3.0, 1.0, 3.0]                 # mean 2, deviations ±1
    assert metrics.noise_std(x) == pytest.approx(1.0, rel=EXACT_RTOL)            # 4/4
    assert metrics.noise_std(x, ddof=1) == pytest.approx(math.sqrt(4 / 3), rel=EXACT_RTOL)
    # linear detrend of [0, 2, 1, 3] against k: centred k = [-1.5, -.5, .5, 1.5],
    # x - 1.5 = [-1.5, .5, -.5, 1.5], slope = (2.25 - .25 - .25 + 2.25) / 5 = 0.8,
    # residuals [-0.3, 0.9, -0.9, 0.3], variance (0.09 + 0.81 + 0.81 + 0.09) / 4 = 0.45
    assert metrics.noise_std([0.0, 2.0, 1.0, 3.0], detrend="linear") == pytest.approx(
        math.sqrt(0.45), rel=EXACT_RTOL)


def test_noise_std_detrend_against_scipy_with_times_and_channels():
    rng = np.random.default_rng(7)
    t = np.sort(rng.uniform(0.0, 10.0, 300))
    x = 3.0 * t + rng.standard_normal((2, 300))
    got = metrics.noise_std(x, t=t, detrend="linear")
    # least-squares line in t per channel, by numpy.polyfit
    for c in range(2):
        fit = np.polyval(np.polyfit(t, x[c], 1), t)
        assert got[c] == pytest.approx(np.std(x[c] - fit), rel=1e-10)
    # regular sampling: same as scipy.signal.detrend
    y = rng.standard_normal(200) + np.linspace(0, 5, 200)
    assert metrics.noise_std(y, detrend="linear") == pytest.approx(
        np.std(scipy.signal.detrend(y, type="linear")), rel=1e-10)
    assert metrics.noise_std(x, t=t) == pytest.approx(np.std(x, axis=-1), rel=1e-12)


def test_noise_std_omit_nan_and_errors():
    x = np.array([1.0, np.nan, 3.0, 1.0, 3.0])
    assert metrics.noise_std(x, nan_policy="omit") == pytest.approx(1.0, rel=EXACT_RTOL)
    with pytest.raises(ValueError, match="est: 1 NaN"):
        metrics.noise_std(x)
    with pytest.raises(ValueError, match="detrend: must be None or 'linear'"):
        metrics.noise_std([1.0, 2.0], detrend="quadratic")
    with pytest.raises(ValueError, match=r"ddof: must be an integer in \[0, 1\]"):
        metrics.noise_std([1.0, 2.0], ddof=2)


# ------------------------------------------------------------------ best_lag

def test_best_lag_sine_shifted_by_7():
    k = np.arange(500)
    ref = np.sin(2 * np.pi * k / 60)
    est = np.sin(2 * np.pi * (k - 7) / 60)   # est lags ref by 7 samples
    assert metrics.best_lag(est, ref) == 7
    assert metrics.best_lag(ref, est) == -7
    assert metrics.best_lag(est, ref, h=1e-3) == pytest.approx(7e-3, rel=EXACT_RTOL)
    assert isinstance(metrics.best_lag(est, ref), (int, np.integer))


def test_best_lag_slow_signal_not_biased_to_zero():
    # one slow period over the record: a raw (unnormalised) cross-correlation
    # peaks nearer lag 0 because overlaps shrink; the per-lag Pearson does not.
    k = np.arange(2000)
    ref = np.sin(2 * np.pi * k / 1500) + 0.3
    est = np.sin(2 * np.pi * (k - 12) / 1500) + 0.3
    raw = scipy.signal.correlate(est - est.mean(), ref - ref.mean())
    lags = scipy.signal.correlation_lags(2000, 2000)
    assert lags[np.argmax(raw)] != 12          # the bias this metric avoids
    assert metrics.best_lag(est, ref) == 12


def test_best_lag_multichannel_max_lag_and_subsample():
    rng = np.random.default_rng(1)
    base = np.convolve(rng.standard_normal(1100), np.ones(15) / 15, mode="same")
    ref = base[50:1050]
    est = np.stack([base[47:1047], base[55:1055]])   # lags +3 and -5
    np.testing.assert_array_equal(metrics.best_lag(est, ref), [3, -5])
    assert abs(metrics.best_lag(est[1], ref, max_lag=2)) <= 2
    np.testing.assert_array_equal(metrics.best_lag(est.T, ref[:, None], axis=0), [3, -5])
    # Gaussian pulse delayed by 2.3 samples
    k = np.arange(400.0)
    g = lambda c: np.exp(-0.5 * ((k - c) / 12.0) ** 2)
    assert metrics.best_lag(g(202.3), g(200.0)) == 2
    assert metrics.best_lag(g(202.3), g(200.0), subsample=True) == pytest.approx(2.3, abs=SUBSAMPLE_ATOL)


@pytest.mark.parametrize("est, kwargs, match", [
    (np.r_[np.nan, np.ones(9)], {}, "must be finite"),
    (np.ones(10), {}, "constant"),
    (np.arange(10.0), dict(max_lag=9), r"max_lag: must be in \[0, 8 samples\]"),
    (np.arange(10.0), dict(max_lag=2.5), "max_lag: without h, must be an integer"),
    (np.arange(10.0), dict(h=-1.0), "h: must be in"),
    (np.arange(1.0), {}, "at least 2 samples"),
])
def test_best_lag_errors(est, kwargs, match):
    ref = np.sin(np.arange(est.size))
    with pytest.raises(ValueError, match=match):
        metrics.best_lag(est, ref, **kwargs)


# ------------------------------------------------------------ total_variation

def test_total_variation_by_hand():
    x = np.array([0.0, 1.0, -1.0, 0.0, 2.0])   # |1| + |-2| + |1| + |2| = 6
    assert metrics.total_variation(x) == 6.0
    # per second with h = 0.5: duration (5 - 1) * 0.5 = 2 s -> 3 per second
    assert metrics.total_variation(x, per_second=True, h=0.5) == pytest.approx(3.0, rel=EXACT_RTOL)
    t = np.array([0.0, 0.5, 1.0, 2.0, 4.0])
    # window [0.5, 2.0]: x = [1, -1, 0] -> 2 + 1 = 3, over 1.5 s -> 2
    assert metrics.total_variation(x, t=t, window=(0.5, 2.0)) == 3.0
    assert metrics.total_variation(x, t=t, window=(0.5, 2.0), per_second=True) == pytest.approx(
        2.0, rel=EXACT_RTOL)
    np.testing.assert_allclose(metrics.total_variation(np.stack([x, 3 * x])), [6.0, 18.0])
    assert metrics.total_variation([5.0]) == 0.0


def test_total_variation_nan_and_errors():
    x = np.array([0.0, 1.0, np.nan, 3.0, 2.0])   # omit: |1| + |-1| (pairs with NaN dropped)
    assert metrics.total_variation(x, nan_policy="omit") == 2.0
    assert np.isnan(metrics.total_variation(x, nan_policy="propagate"))
    with pytest.raises(ValueError, match="NaN"):
        metrics.total_variation(x)
    with pytest.raises(ValueError, match="per_second: needs"):
        metrics.total_variation([0.0, 1.0], per_second=True)
    with pytest.raises(ValueError, match="h: only used with per_second"):
        metrics.total_variation([0.0, 1.0], h=0.1)
    with pytest.raises(ValueError, match="positive duration"):
        metrics.total_variation([0.0], per_second=True, h=0.1)
