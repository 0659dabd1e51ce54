"""homodiff.signals: exact derivatives against finite differences and
integrals of finely sampled signals; sensor models' statistics; validation."""

import numpy as np
import pytest
import scipy.integrate
from hypothesis import given, settings, strategies as st

from homodiff import signals as S

H_FINE = 1e-5
# Central difference error h^2 |x'''| / 6 plus rounding eps |x| / h: for the
# smooth test signals below (|x'''| < 1e4) both are < 1e-6.
FD_TOL = 1e-6
# Trapezoid-rule integral of a piecewise-polynomial derivative: error per
# step <= h^3 max|x'''| / 12, summed over the record, plus one h * jump per
# break where the derivative has a kink.
INT_TOL = 1e-6


def central(y, h):
    return (y[2:] - y[:-2]) / (2 * h)


def cumint(y, t):
    return scipy.integrate.cumulative_trapezoid(y, t, initial=0.0)


@pytest.mark.parametrize("make", [
    lambda: S.sine(0.5, H_FINE, amplitude=2.0, frequency=3.0, phase=0.3, offset=1.0),
    lambda: S.sum_of_sines(0.5, H_FINE, [1.0, 0.3], [1.0, 7.0], [0.0, 1.0]),
    lambda: S.chirp(0.5, H_FINE, f0=0.5, f1=8.0),
    lambda: S.chirp(0.5, H_FINE, f0=0.5, f1=8.0, method="exponential"),
])
def test_smooth_generators_derivatives_match_finite_differences(make):
    s = make()
    assert np.max(np.abs(central(s.position, s.h) - s.velocity[1:-1])) < FD_TOL * max(1, np.abs(s.velocity).max())
    assert np.max(np.abs(central(s.velocity, s.h) - s.acceleration[1:-1])) < FD_TOL * max(1, np.abs(s.acceleration).max())
    np.testing.assert_array_equal(s.measured, s.position)


@pytest.mark.parametrize("profile", ["trapezoidal", "scurve", "rectangular"])
def test_point_to_point_integrals_limits_and_stops(profile):
    wp = [0.0, 1.0, -0.5, -0.45, -0.45, 0.3]
    v_max, a_max, j_max = 0.8, 3.0, 40.0
    s = S.point_to_point(1e-4, wp, v_max=v_max, a_max=a_max, j_max=j_max, profile=profile,
                         dwell=0.4, t_start=0.2, t_end=0.3)
    # position is the integral of velocity everywhere (also across jumps)
    # trapezoid rule: exact on linear pieces, h v_max / 2 lost at each velocity jump
    int_tol = INT_TOL + (len(s.events) + 1) * s.h * v_max
    assert np.max(np.abs(s.position - s.position[0] - cumint(s.velocity, s.t))) < int_tol
    if profile != "rectangular":
        # trapezoidal: <= 4 acceleration jumps per move, each costing <= h a_max / 2
        acc_tol = INT_TOL + 4 * (len(wp) - 1) * s.h * a_max / 2
        assert np.max(np.abs(s.velocity - cumint(s.acceleration, s.t))) < acc_tol
        assert s.events == ()
    else:
        assert np.all(s.acceleration == 0) and len(s.events) == 2 * 4  # 4 non-zero moves
    assert np.max(np.abs(s.velocity)) <= v_max * (1 + 1e-12)
    assert np.max(np.abs(s.acceleration)) <= a_max * (1 + 1e-12)
    if profile == "scurve":
        jerk = np.diff(s.acceleration) / s.h
        assert np.max(np.abs(jerk)) <= j_max * (1 + 1e-6)
    # starts at rest at the first waypoint, ends at rest at the last one
    assert s.position[0] == wp[0] and s.velocity[0] == 0
    assert abs(s.position[-1] - wp[-1]) < 1e-12 and s.velocity[-1] == 0
    # it stops (zero velocity) at every intermediate waypoint
    for w in wp[1:-1]:
        at = np.abs(s.position - w) < 1e-12
        assert np.any(at & (s.velocity == 0))


def test_short_move_triangular_and_scurve_without_cruise():
    s = S.point_to_point(1e-4, [0.0, 0.01], v_max=1.0, a_max=1.0, profile="trapezoidal")
    # too short to reach v_max: peak sqrt(d a) = 0.1
    assert abs(np.max(s.velocity) - 0.1) < 1e-3
    c = S.point_to_point(1e-4, [0.0, 0.01], v_max=1.0, a_max=1.0, j_max=5.0, profile="scurve")
    assert abs(c.position[-1] - 0.01) < 1e-12 and np.max(c.velocity) < 0.1


def test_polynomial_segments_values_and_events():
    s = S.polynomial_segments(1e-3, [0.0, 1.0, 2.0, 3.0],
                              [[0.0, 1.0, 1.0], [2.0, 3.0, 0.0, 1.0], [0.0, 5.0]])
    k = np.searchsorted(s.t, 0.5)
    assert s.position[k] == pytest.approx(0.5 + 0.25)
    assert s.velocity[k] == pytest.approx(1 + 2 * 0.5)
    assert s.acceleration[k] == pytest.approx(2.0)
    k = np.searchsorted(s.t, 1.5)
    assert s.position[k] == pytest.approx(2 + 3 * 0.5 + 0.125)
    # joins at t=1 (value 2, slope 3 both sides); jumps at t=2
    assert s.events == (2.0,)


def test_noise_statistics_seed_and_snr():
    base = S.sine(20.0, 1e-3, amplitude=1.0, frequency=0.5)
    a = S.add_white_noise(base, 0.01, seed=3)
    b = S.add_white_noise(base, 0.01, seed=3)
    c = S.add_white_noise(base, 0.01, seed=4)
    np.testing.assert_array_equal(a.measured, b.measured)
    assert not np.array_equal(a.measured, c.measured)
    n = a.measured - base.position
    # 20 001 samples: the sample std is within 3 % of sigma (~ 4 std errors)
    assert abs(np.std(n) / 0.01 - 1) < 0.03 and abs(np.mean(n)) < 0.01 * 4 / np.sqrt(n.size)
    d = S.add_white_noise(base, snr_db=20.0, seed=1)
    snr = 10 * np.log10(np.var(base.position) / np.var(d.measured - base.position))
    assert abs(snr - 20.0) < 0.3
    np.testing.assert_array_equal(d.position, base.position)   # exact part untouched


def test_quantize_encoder_step_and_error_bound():
    base = S.sine(2.0, 1e-3, amplitude=0.7, frequency=1.0)
    q = 2 * np.pi / (1024 * 8)
    r = S.quantize(base, counts_per_rev=1024, gear_ratio=8)
    f = S.quantize(base, counts_per_rev=1024, gear_ratio=8, mode="floor")
    np.testing.assert_allclose(r.measured / q, np.round(r.measured / q), atol=1e-9)
    assert np.max(np.abs(r.measured - base.position)) <= q / 2 * (1 + 1e-9)
    e = base.position - f.measured
    assert np.all(e >= -1e-12) and np.all(e < q * (1 + 1e-9))
    assert len(np.unique(np.round(r.measured / q))) > 100
    s = S.quantize(base, step=0.25)
    assert set(np.unique(s.measured)) <= {-0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75}


def test_outliers_dropped_band_limited_and_sinusoidal():
    base = S.sine(10.0, 1e-3)
    o = S.add_outliers(base, 0.05, 2.0, seed=0)
    d = np.abs(o.measured - base.position)
    assert set(np.round(np.unique(d), 12)) <= {0.0, 2.0}
    assert abs(np.mean(d > 0) - 0.05) < 0.01
    dr = S.drop_samples(base, 0.1, burst=4, seed=2)
    nan = np.isnan(dr.measured)
    assert not nan[0] and 0.06 < nan.mean() < 0.12
    runs = np.diff(np.flatnonzero(np.diff(np.r_[0, nan.astype(int), 0])))[::2]
    assert runs.min() >= 4                     # bursts of >= 4 (touching bursts merge)
    bl = S.add_band_limited_noise(base, 0.05, 20.0, 60.0, seed=0)
    n = bl.measured - base.position
    assert abs(np.std(n) - 0.05) < 1e-12
    f = np.fft.rfftfreq(n.size, base.h)
    p = np.abs(np.fft.rfft(n)) ** 2
    assert p[(f > 15) & (f < 70)].sum() > 0.95 * p.sum()
    sn = S.add_sinusoidal_noise(base, 0.1, 50.0)
    np.testing.assert_allclose(sn.measured - base.position, 0.1 * np.sin(2 * np.pi * 50 * base.t), atol=1e-15)


def test_resample_and_multichannel():
    base = S.sine(1.0, 1e-3, frequency=2.0)
    r = S.resample(base, 0.01)
    assert r.h == pytest.approx(0.01) and r.n == 101
    np.testing.assert_array_equal(r.velocity, base.velocity[::10])
    two = S.Signal(t=base.t, position=np.vstack([base.position] * 2),
                   velocity=np.vstack([base.velocity] * 2),
                   acceleration=np.vstack([base.acceleration] * 2),
                   measured=np.vstack([base.position] * 2), h=base.h)
    w = S.add_white_noise(two, snr_db=30, seed=0)
    assert w.measured.shape == (2, base.n) and not np.array_equal(w.measured[0], w.measured[1])
    assert S.resample(w, 0.005).measured.shape == (2, 201)


@settings(max_examples=30, deadline=None)
@given(d=st.floats(0.01, 5.0), v=st.floats(0.05, 2.0), a=st.floats(0.1, 10.0), j=st.floats(1.0, 200.0))
def test_scurve_reaches_target_within_limits(d, v, a, j):
    s = S.point_to_point(1e-3, [0.0, d], v_max=v, a_max=a, j_max=j, profile="scurve",
                         t_start=0.0, t_end=0.01)
    assert abs(s.position[-1] - d) < 1e-9 * max(1, d)
    assert np.max(s.velocity) <= v * (1 + 1e-9) and np.max(np.abs(s.acceleration)) <= a * (1 + 1e-9)


@pytest.mark.parametrize("call, name", [
    (lambda: S.sine(1.0, 0.0), "h"),
    (lambda: S.sine(1.0, 2.0), "h"),
    (lambda: S.sine(-1.0, 0.1), "duration"),
    (lambda: S.chirp(1.0, 0.01, f0=0.0, f1=1.0), "f0"),
    (lambda: S.chirp(1.0, 0.01, f0=1.0, f1=2.0, method="log"), "method"),
    (lambda: S.point_to_point(0.01, [0.0], v_max=1.0), "waypoints"),
    (lambda: S.point_to_point(0.01, [0.0, 1.0], v_max=-1.0), "v_max"),
    (lambda: S.point_to_point(0.01, [0.0, 1.0], v_max=1.0, profile="scurve"), "j_max"),
    (lambda: S.point_to_point(0.01, [0.0, 1.0], v_max=1.0, profile="cubic"), "profile"),
    (lambda: S.polynomial_segments(0.01, [0.0, 0.0], [[1.0]]), "breaks"),
    (lambda: S.add_white_noise(S.sine(1.0, 0.01), -1.0), "sigma"),
    (lambda: S.add_white_noise(S.sine(1.0, 0.01)), "sigma, snr_db"),
    (lambda: S.add_white_noise(S.sine(1.0, 0.01), 0.1, seed=-2), "seed"),
    (lambda: S.quantize(S.sine(1.0, 0.01), counts_per_rev=0), "counts_per_rev"),
    (lambda: S.quantize(S.sine(1.0, 0.01), step=0.1, mode="ceil"), "mode"),
    (lambda: S.add_outliers(S.sine(1.0, 0.01), 1.5, 1.0), "rate"),
    (lambda: S.drop_samples(S.sine(1.0, 0.01), 0.1, burst=0), "burst"),
    (lambda: S.add_band_limited_noise(S.sine(1.0, 0.01), 0.1, 1.0, 80.0), "f_high"),
    (lambda: S.resample(S.sine(1.0, 0.01), 0.015), "h_new"),
    (lambda: S.resample("not a signal", 0.02), "signal"),
])
def test_bad_input_names_the_parameter(call, name):
    with pytest.raises(ValueError, match=name):
        call()
