"""Pneumatic bench simulator ([P] eq. 14) against physics: the seed's force
figure, rest equilibria, the polytropic law of a closed chamber, consistent
exact derivatives, and the closed loop of [P] §VI."""

import dataclasses

import numpy as np
import pytest

from homodiff.sim import pneumatic as P

PRM = P.PneumaticParameters()

# equilibrium() solves with fsolve at xtol = 1e-13 on pressures in bar: a
# pressure is off by at most ~1e-13 * 7e5 Pa = 7e-8 Pa. The chamber rates
# move by < 0.1 Pa/s per Pa of pressure at rest (measured 0.078), so they
# are below 1e-8 Pa/s; the force S (pP - pN) is off by 4.5e-3 m^2 * 1.4e-7 Pa,
# an acceleration < 1e-10 m/s^2 on the 17 kg load.
REST_PRESSURE_RATE_TOL = 1e-8          # Pa/s
REST_ACCEL_TOL = 1e-10                 # m/s^2
# Held for 1 s at that acceleration: v < REST_ACCEL_TOL * 1 s, y < REST_ACCEL_TOL * (1 s)^2 / 2.
REST_HOLD_S = 1.0
# The std of n samples of noise is off by ~1/sqrt(2n) of itself (Gaussian
# estimate; 25 000 samples: 0.45 %): 4 standard errors.
NOISE_STD_SIGMAS = 4.0


def quiet(**kw):
    """Parameters without perturbation oscillation nor sensor noise."""
    base = dict(f_ext_amplitudes=(0.0, 0.0), noise_sigma=0.0, adc_bits=0)
    base.update(kw)
    return dataclasses.replace(PRM, **base)


def test_seed_figures_area_and_maximum_force():
    # [P] §IV: 80 mm piston, 25 mm rod, 7 bar, 2720 N; 0.1 % covers the seed's rounding
    assert PRM.area == pytest.approx(np.pi / 4 * (0.08 ** 2 - 0.025 ** 2))
    assert PRM.max_force == pytest.approx(2720.0, rel=1e-3)


def test_fast_rates_agree_with_the_written_out_model():
    rates = P._make_rates(PRM)
    rng = np.random.default_rng(0)
    for _ in range(50):
        st = (rng.uniform(-0.2, 0.2), rng.uniform(-0.5, 0.5),
              rng.uniform(1.2e5, 6.9e5), rng.uniform(1.2e5, 6.9e5))
        u = rng.uniform(-1, 1)
        d = P.derivatives(st, u, 0.0, PRM)
        r = rates(*st)
        cP, cN = (r[2], r[4]) if u >= 0 else (r[3], r[5])
        np.testing.assert_allclose([r[0] + cP * u, r[1] + cN * u], d[2:], rtol=1e-12, atol=1e-6)


def test_flow_function_limits():
    C, b = PRM.conductance, PRM.critical_ratio
    assert P.flow(5e5, 5e5, C, b) == 0.0
    assert P.flow(7e5, 1e5, C, b) == pytest.approx(C * 7e5)          # choked
    assert P.flow(3e5, 4e5, C, b) == -P.flow(4e5, 3e5, C, b)
    q = [P.flow(7e5, p, C, b) for p in np.linspace(1e5, 7e5, 50)]
    assert np.all(np.diff(q) <= 1e-18)                               # less flow as p_down rises


def test_rest_equilibrium_is_a_fixed_point_and_holds():
    prm = quiet()
    f = float(prm.f_ext(0.0))
    pP, pN, u = P.equilibrium(prm, 0.01, f)
    d = P.derivatives((0.01, 0.0, pP, pN), u, f, prm)
    assert abs(d[1]) < REST_ACCEL_TOL
    assert abs(d[2]) < REST_PRESSURE_RATE_TOL and abs(d[3]) < REST_PRESSURE_RATE_TOL
    assert prm.area * (pP - pN) == pytest.approx(f, abs=REST_ACCEL_TOL * prm.mass)
    n = int(round(REST_HOLD_S / prm.h))
    r = P.simulate(n, params=prm, control=False, u_open_loop=lambda t: u,
                   initial=(0.01, 0.0, pP, pN))
    s = r.signal
    assert np.max(np.abs(s.acceleration)) < REST_ACCEL_TOL
    assert np.max(np.abs(s.velocity)) < REST_ACCEL_TOL * REST_HOLD_S
    assert np.max(np.abs(s.position - 0.01)) < REST_ACCEL_TOL * REST_HOLD_S ** 2 / 2


def test_closed_chamber_follows_the_polytropic_law():
    """Valve shut (u = 0, no leakage): each chamber keeps its air, so
    p V^k is constant while the piston oscillates on the two air springs."""
    prm = quiet(leak_ratio=0.0, f_ext_offset=0.0, f_ext_amplitudes=(200.0, 0.0),
                f_ext_frequencies=(2.0, 1.0), b_v=5.0)
    r = P.simulate(10000, params=prm, control=False, initial=(0.0, 0.0, 4e5, 4e5))
    y = r.signal.position
    assert np.ptp(y) > 1e-3                                  # it really moves
    VP = prm.dead_volume + prm.area * (prm.stroke / 2 + y)
    VN = prm.dead_volume + prm.area * (prm.stroke / 2 - y)
    for p, V in ((r.p_P, VP), (r.p_N, VN)):
        inv = p * V ** prm.k
        # RK4 at 0.2 ms on a ~30 rad/s air spring: relative drift < 1e-9
        assert np.ptp(inv) / inv[0] < 1e-9


@pytest.fixture(scope="module")
def run():
    return P.simulate(25000, seed=0)                   # 5 s of the default bench


def test_exact_derivatives_are_consistent(run):
    s = run.signal
    h = s.h
    fd_v = (s.position[2:] - s.position[:-2]) / (2 * h)
    fd_a = (s.velocity[2:] - s.velocity[:-2]) / (2 * h)
    # central differences: h^2 |x'''| / 6 for v; the jerk jumps with the held
    # control, so the acceleration check allows h * max|jerk jump|
    assert np.max(np.abs(fd_v - s.velocity[1:-1])) < 1e-6
    assert np.max(np.abs(fd_a - s.acceleration[1:-1])) < 5e-3
    assert np.sqrt(np.mean((fd_a - s.acceleration[1:-1]) ** 2)) < 5e-4


def test_closed_loop_tracks_the_seed_reference(run):
    s, ref = run.signal, run.reference
    np.testing.assert_allclose(ref.position, 0.04 * np.sin(0.15 * run.t))
    np.testing.assert_allclose(ref.acceleration, -0.04 * 0.15 ** 2 * np.sin(0.15 * run.t))
    late = run.t > 1.0
    assert np.max(np.abs(s.position - ref.position)[late]) < 1e-3    # sub-millimetre tracking
    assert np.all(np.abs(run.u) <= 1.0)
    # pressures stay between exhaust and supply
    for p in (run.p_P, run.p_N):
        assert np.all(p > PRM.p_exhaust) and np.all(p < PRM.p_supply)
    # the perturbation moves the acceleration away from the reference's
    assert np.std(s.acceleration - ref.acceleration) > 1e-3


def test_sensor_model_and_downsampling(run):
    s = run.signal
    step = PRM.stroke / 2 ** PRM.adc_bits
    lv = s.measured / step
    np.testing.assert_allclose(lv, np.round(lv), atol=1e-6)
    err = s.measured - s.position
    want = np.sqrt(PRM.noise_sigma ** 2 + step ** 2 / 12)   # white noise + quantisation
    assert abs(np.std(err) - want) < NOISE_STD_SIGMAS / np.sqrt(2 * err.size) * want
    d, dref = P.simulate(2000, seed=0).downsampled(0.2 * 1e-1)     # h2/10 on a short run
    assert d.n == 20 and d.h == pytest.approx(0.02)
    again = P.simulate(2000, seed=0).signal.measured
    np.testing.assert_array_equal(again, s.measured[:2000])


def test_default_record_matches_the_seed_sizes():
    r = P.simulate(3000)
    assert r.signal.n == 3000 and r.signal.h == 2e-4
    assert r.downsampled(0.2)[0].n == 3                       # every 1000th of 0.2 ms


@pytest.mark.parametrize("kw, name", [
    (dict(piston_diameter=-0.08), "piston_diameter"), (dict(rod_diameter=0.09), "rod_diameter"),
    (dict(p_exhaust=8e5), "p_exhaust"), (dict(critical_ratio=1.0), "critical_ratio"),
    (dict(adc_bits=40), "adc_bits"), (dict(ref_amplitude=0.3), "ref_amplitude"),
    (dict(mass=0.0), "mass"),
])
def test_bad_parameters_are_named(kw, name):
    with pytest.raises(ValueError, match=name):
        P.PneumaticParameters(**kw)


def test_bad_simulate_arguments_are_named():
    with pytest.raises(ValueError, match="n_samples"):
        P.simulate(1)
    with pytest.raises(ValueError, match="u_open_loop"):
        P.simulate(10, control=False, u_open_loop=lambda t: 2.0)
    with pytest.raises(ValueError, match="initial"):
        P.simulate(10, initial=(0.0, 0.0))
    with pytest.raises(ValueError, match="f_ext"):
        P.equilibrium(PRM, 0.0, 5000.0)
