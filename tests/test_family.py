"""The arbitrary-order family: the page's facts (docs/methods.md, "Arbitrary
order"), the plain-Python transcription, the n = 1 members against the
seeds' methods, and the properties every method must have."""

from __future__ import annotations

import math
import pickle
import random
import sys
from pathlib import Path

import numpy as np
import pytest

import homodiff
from homodiff import _core
from homodiff.family import params as fparams

sys.path.insert(0, str(Path(__file__).resolve().parent))
import reference_family as RF  # noqa: E402

SCHEMES = fparams.SCHEMES
ORDERS = (1, 2, 3, 4, 5)
# The transcription (literal powers, bisected roots, exact rational weights)
# and the C core (one power per step, Newton roots, float64 weights) differ by
# a few ulps per step; output z_i carries the input's rounding divided by
# tau^i. Relative to |ref| + Y tau^-i (Y the signal's scale).
TRANSCRIPTION_RTOL = 1e-10
# Coefficients of characteristic polynomials computed in float64 (np.poly on
# matrices with entries up to 5!): a few hundred ulps.
CHARPOLY_TOL = 1e-11
# Scaling a signal by c rescales every output by c up to the rounding of the
# scale factors through the gains (k_i carries A^(1-p_i)).
SCALE_RTOL = 1e-9


def _params(scheme: str, n: int, h: float, **extra) -> dict:
    """A moderate, stable parameter set for every scheme (Levant's gains)."""
    if scheme == "equivalent":
        return dict(method=scheme, order=n, r=extra.pop("r", 30.0),
                    alpha=extra.pop("alpha", (n + 0.5) / (n + 1)), **extra)
    d = dict(method=scheme, order=n, L=extra.pop("L", 50.0), **extra)
    if scheme == "filtering":
        d.setdefault("n_filter", 1 if n < 5 else 0)
    return d


def _signal(n_samples: int, h: float, seed: int = 0, noise: float = 1e-4) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = h * np.arange(n_samples)
    return np.sin(2.0 * t) + 0.3 * t + noise * rng.standard_normal(n_samples)


def _fp(p: dict, h: float) -> RF.FParams:
    fp = fparams.resolve(p["method"], **{k: v for k, v in p.items() if k != "method"})
    return RF.FParams(fp.method, fp.order, h, fp.alpha, fp.gains, fp.theta, fp.flags,
                      fp.n_filter, fp.r or 0.0)


# ---------------------------------------------------------------- the page's facts

def test_levant_gain_formula_against_the_listed_table():
    table = {1: (1.5, 1.1), 2: (2, 2.12, 1.1), 3: (3, 4.16, 3.06, 1.1),
             4: (5, 10.03, 9.30, 4.57, 1.1), 5: (7, 23.72, 32.24, 20.26, 6.75, 1.1)}
    for n, listed in table.items():
        got = homodiff.family.levant_kappa(n)
        assert len(got) == n + 1
        # the page lists two decimals
        assert np.allclose(got, listed, atol=0.006, rtol=0), (n, got)
        assert np.allclose(got, RF.levant_kappa(n), rtol=1e-15)


BDF = {1: (1, 1), 2: (1, 1.5, 1), 3: (1, 11 / 6, 2, 1), 4: (1, 25 / 12, 35 / 12, 5 / 2, 1),
       5: (1, 137 / 60, 15 / 4, 17 / 4, 3, 1)}


@pytest.mark.parametrize("n", ORDERS)
def test_sihd_weights_at_theta_zero_are_the_backward_differentiation_weights(n):
    assert np.allclose(homodiff.family.sihd_weights(n, 0.0), BDF[n], rtol=1e-14, atol=0)


def test_n1_weights_closed_form():
    for th in (0.0, 0.2, 0.5, 0.9, 0.99):
        c = homodiff.family.sihd_weights(1, th)
        assert c[0] == 1.0 - th
        assert c[1] == pytest.approx((1 - math.sqrt(th)) ** 2, rel=1e-15)


def _taylor1(n):
    return np.array([[1 / math.factorial(j - i) if j >= i else 0.0 for j in range(n + 1)]
                     for i in range(n + 1)])


@pytest.mark.parametrize("n", ORDERS)
@pytest.mark.parametrize("theta", [0.0, 0.1, 0.5, 0.81, 0.95])
def test_projector_linear_mode_has_every_pole_at_sqrt_theta(n, theta):
    """Inside every projector z+ = Phi (z + e (c_i / tau^i)); at tau = 1 the
    closed loop is Phi1 (I - c e1^T): characteristic polynomial
    (lambda - sqrt(theta))^(n+1), spectral radius sqrt(theta)."""
    c = np.array(homodiff.family.sihd_weights(n, theta))
    A = _taylor1(n) @ (np.eye(n + 1) - np.outer(c, np.eye(n + 1)[0]))
    want = np.poly(np.full(n + 1, math.sqrt(theta)))
    assert np.allclose(np.poly(A), want, atol=CHARPOLY_TOL * math.factorial(n + 1))
    # the exact rational solve of the transcription agrees with the C weights
    assert np.allclose(c, RF.sihd_weights(n, theta), rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("n", ORDERS)
@pytest.mark.parametrize("zeta", [0.0, 0.3, 0.9, 0.999])
def test_equivalent_eigenvalues_all_at_zeta(n, zeta):
    tau = 0.01
    gam = np.array(_core.pole_gains(n, 1.0 - zeta))
    g = gam / tau ** np.arange(n + 1)
    Phi = np.array([[tau ** (j - i) / math.factorial(j - i) if j >= i else 0.0
                     for j in range(n + 1)] for i in range(n + 1)])
    A = Phi - np.outer(g, np.eye(n + 1)[0])
    # similarity diag(tau^i) makes the comparison scale-free
    S = np.diag(tau ** np.arange(n + 1))
    assert np.allclose(np.poly(S @ A @ np.linalg.inv(S)), np.poly(np.full(n + 1, zeta)),
                       atol=CHARPOLY_TOL * math.factorial(n + 1))
    assert np.allclose(gam, RF.equivalent_gains(n, zeta), rtol=1e-12, atol=1e-15)


def test_equivalent_closed_forms_of_the_page():
    for zeta in (0.1, 0.5, 0.95):
        d = 1 - zeta
        assert np.allclose(_core.pole_gains(1, d), [2 * d, d ** 2], rtol=1e-14)
        assert np.allclose(_core.pole_gains(2, d), [3 * d, d ** 2 * (zeta + 5) / 2, d ** 3],
                           rtol=1e-14)
        assert np.allclose(_core.pole_gains(3, d),
                           [4 * d, d ** 2 * (zeta ** 2 + 4 * zeta + 13) / 3,
                            d ** 3 * (zeta + 3), d ** 4], rtol=1e-13)


@pytest.mark.parametrize("n", ORDERS)
def test_deadbeat_at_theta_zero_tracks_a_polynomial_after_n_plus_1_steps(n):
    """theta = 0, inside every projector (huge gains): the linear mode
    z+ = Phi (z + e d) is deadbeat, so after n + 1 steps a polynomial of
    degree n is tracked exactly. z+ is Phi applied to the corrected
    estimate: the derivatives at the next sample time t_k + h (the seeds'
    SIHD-2 has the same one-step lead: z1+ = y_k + h z2+ inside SD)."""
    P = np.polynomial.polynomial
    h = 0.05
    t = h * np.arange(4 * (n + 1))
    coef = np.arange(1, n + 2) / 10.0
    y = P.polyval(t, coef)
    r = homodiff.differentiate(y, h, method="sihd", order=n, L=1e30, theta=0.0)
    assert r.diagnostics.share_inside[-1] == 1.0  # inside every projector
    k = n + 1
    for i in range(n + 1):
        want = P.polyval(t[k:] + h, P.polyder(coef, i) if i else coef)
        # the rounding of y divided by tau^i
        assert np.allclose(r.derivatives[i][k:], want, rtol=0,
                           atol=1e-13 * h ** -i * 10), i
        # not yet tracked before n + 1 steps (the test could fail)
    assert not np.allclose(r.derivatives[n][:n], P.polyval(t[:n] + h, P.polyder(coef, n)))


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("n", (1, 2, 3))
def test_scale_free_form_rescales_the_outputs(scheme, n):
    h = 1e-2
    y = _signal(400, h)
    base = dict(method=scheme, order=n, omega=20.0, amplitude=1.0)
    if scheme == "filtering":
        base["n_filter"] = 1
    if scheme != "filtering":
        base["alpha"] = (n + 0.4) / (n + 1)
    r0 = homodiff.differentiate(y, h, **base)
    for c in (1e-6, 1e6):
        r1 = homodiff.differentiate(c * y, h, **{**base, "amplitude": c})
        assert np.allclose(r1.derivatives, c * r0.derivatives, rtol=SCALE_RTOL,
                           atol=SCALE_RTOL * c * np.abs(r0.derivatives).max(axis=1,
                                                                               keepdims=True))
    for c in (1e-3, 1e3):  # time scaled by c, omega by 1/c: z_i scaled by c^-i
        r2 = homodiff.differentiate(y, h * c, **{**base, "omega": 20.0 / c})
        sc = (c ** -np.arange(n + 1.0))[:, None]
        assert np.allclose(r2.derivatives, sc * r0.derivatives, rtol=SCALE_RTOL,
                           atol=SCALE_RTOL * sc * np.abs(r0.derivatives).max(axis=1,
                                                                              keepdims=True))


# ---------------------------------------------------------------- transcription

def _close(got, ref, y_scale, tau, n):
    got, ref = np.asarray(got), np.asarray(ref)
    for i in range(n + 1):
        tol = TRANSCRIPTION_RTOL * (np.abs(ref[:, i]) + y_scale * tau ** -i)
        bad = ~(np.abs(got[:, i] - ref[:, i]) <= tol)
        both_nan = np.isnan(got[:, i]) & np.isnan(ref[:, i])
        bad &= ~both_nan
        assert not bad.any(), (i, int(np.flatnonzero(bad)[0]), got[bad][:3], ref[bad][:3])


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("n", ORDERS)
def test_c_core_equals_the_transcription(scheme, n):
    h = 0.02
    y = _signal(150, h, seed=n)
    y[40] = np.nan  # a rejected sample (gap)
    p = _params(scheme, n, h)
    if scheme == "sihd":
        p["theta"] = 0.3
    r = homodiff.differentiate(y, h, **p)
    ref = RF.run_family(_fp(p, h), list(y))
    _close(r.derivatives.T, ref, 2.0, h, n)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_c_core_equals_the_transcription_irregular(scheme):
    n = 2
    rng = np.random.default_rng(5)
    dt = 0.02 * (1 + 0.5 * (rng.random(120) - 0.5))
    t = np.cumsum(dt)
    y = np.sin(2 * t) + 1e-4 * rng.standard_normal(t.size)
    p = _params(scheme, n, 0.02)
    r = homodiff.differentiate(y, t=t, **p)
    dts = np.diff(t, prepend=np.nan)
    ref = RF.run_family(_fp(p, 1.0), list(y), list(dts))
    _close(r.derivatives.T, ref, 2.0, 0.01, n)


# ---------------------------------------------------------------- n = 1 members

def _n1_inputs():
    h = 1e-2
    rng = np.random.default_rng(11)
    y = np.sin(np.arange(3000) * h) + 1e-3 * rng.standard_normal(3000)
    y[[7, 500, 501, 2000]] = np.nan
    t = np.cumsum(h * (1 + 0.3 * rng.random(3000)))
    return h, y, t


@pytest.mark.parametrize("alpha", [0.5, 0.62, 0.81, 0.95, 1.0])
@pytest.mark.parametrize("pair", [("euler", "e2d"), ("implicit", "implicit"),
                                  ("sihd", "sihd2")])
def test_order_one_members_are_bitwise_the_seeds_methods(alpha, pair):
    fam, seed = pair
    h, y, t = _n1_inputs()
    for kw in (dict(h=h), dict(t=t)):
        a = homodiff.differentiate(y, method=seed, lambda1=30.0, lambda2=300.0,
                                   alpha=alpha, **kw)
        b = homodiff.differentiate(y, method=fam, gains=[30.0, 300.0], alpha=alpha, **kw)
        assert np.array_equal(a.derivatives, b.derivatives, equal_nan=True)
        if fam == "sihd":
            assert np.array_equal(a.diagnostics.inside_sd, b.diagnostics.inside[..., 0])
            assert np.array_equal(a.diagnostics.inside_sd2, b.diagnostics.inside[..., 1])


# ---------------------------------------------------------------- properties

ALL = [(s, n) for s in SCHEMES for n in (1, 2, 3, 5)]


@pytest.mark.parametrize("scheme,n", ALL)
def test_chunked_equals_one_pass_and_step_equals_block(scheme, n):
    h = 0.01
    y = _signal(300, h, seed=3)
    y[100] = np.nan
    p = _params(scheme, n, h)
    full = homodiff.differentiate(y, h, **p)
    st, parts = None, []
    for a, b in ((0, 1), (1, 77), (77, 100), (100, 101), (101, 300)):
        r = homodiff.differentiate(y[a:b], h, state=st, **p)
        st = r.state
        parts.append(r.derivatives)
    assert np.array_equal(np.concatenate(parts, axis=1), full.derivatives, equal_nan=True)
    assert st == full.state
    d = homodiff.Differentiator(h=h, **p)
    zs = np.array([d.update(v) for v in y]).T
    assert np.array_equal(zs, full.derivatives, equal_nan=True)
    assert d.state.steps == full.state.steps
    d.reset()
    again = np.array([d.update(v) for v in y]).T
    assert np.array_equal(again, full.derivatives, equal_nan=True)  # reset = fresh


@pytest.mark.parametrize("scheme,n", ALL)
def test_multi_channel_equals_one_call_per_channel_any_axis(scheme, n):
    h = 0.01
    Y = np.stack([_signal(200, h, seed=s) * (s + 1) for s in range(4)])
    p = _params(scheme, n, h)
    multi = homodiff.differentiate(Y, h, **p)
    assert multi.derivatives.shape == (n + 1, 4, 200)
    for c in range(4):
        one = homodiff.differentiate(Y[c], h, **p)
        assert np.array_equal(multi.derivatives[:, c], one.derivatives)
    t_ax = homodiff.differentiate(Y.T, h, axis=0, **p)
    assert np.array_equal(t_ax.derivatives, np.moveaxis(multi.derivatives, -1, 1))


def test_exact_slope_on_a_ramp_for_the_linear_and_projector_schemes():
    """A ramp y = 2t: the implicit and the semi-implicit (theta = 0, inside)
    schemes reach the exact slope (the linear mode is exact on polynomials
    of degree <= n once converged)."""
    h = 0.1
    y = 2.0 * h * np.arange(60)
    for scheme in ("implicit", "sihd"):
        for n in (1, 2, 3):
            r = homodiff.differentiate(y, h, method=scheme, order=n, L=1e6)
            assert np.allclose(r.velocity[-10:], 2.0, rtol=1e-9), (scheme, n)
            if n >= 2:
                assert np.allclose(r.acceleration[-10:], 0.0, atol=1e-7), (scheme, n)


def test_state_pickles_and_refuses_other_parameters():
    h = 0.01
    y = _signal(50, h)
    r = homodiff.differentiate(y, h, method="taylor", order=3, L=10.0)
    st = pickle.loads(pickle.dumps(r.state))
    assert st == r.state
    a = homodiff.differentiate(y, h, method="taylor", order=3, L=10.0, state=st)
    b = homodiff.differentiate(y, h, method="taylor", order=3, L=10.0, state=r.state)
    assert np.array_equal(a.derivatives, b.derivatives)
    with pytest.raises(ValueError, match="other parameters"):
        homodiff.differentiate(y, h, method="taylor", order=3, L=11.0, state=r.state)
    with pytest.raises(ValueError, match="z must be shaped"):
        homodiff.FamilyState(**{**{k: getattr(r.state, k) for k in
                                  ("params", "channels", "h", "t_last", "w", "gap",
                                   "started", "steps", "rejected", "saturated", "inside")},
                                "z": np.zeros(3)})


# ---------------------------------------------------------------- bad input

@pytest.mark.parametrize("kw,msg", [
    (dict(method="taylor", order=0, L=1.0), "order"),
    (dict(method="taylor", order=8, L=1.0), "order"),
    (dict(method="taylor", order=2.5, L=1.0), "order"),
    (dict(method="taylor", order=2, alpha=0.6, gains=[1, 1, 1]), r"alpha must be in \[order"),
    (dict(method="taylor", order=2), "too short to tune"),  # no gains: tuned, and 5 samples are too few
    (dict(method="taylor", order=2, L=1.0, gains=[1, 2, 3]), "exactly one of gains"),
    (dict(method="taylor", order=2, gains=[1, 2]), "gains must hold"),
    (dict(method="taylor", order=2, gains=[1, -2, 3]), r"gains\[1\]"),
    (dict(method="taylor", order=2, omega=3.0), "amplitude"),
    (dict(method="taylor", order=2, L=1.0, alpha=0.8), "L gives Levant"),
    (dict(method="taylor", order=2, L=1.0, theta=0.5), "theta is read by method 'sihd'"),
    (dict(method="sihd", order=2, L=1.0, theta=1.0), "theta must be in"),
    (dict(method="euler", order=2, L=1.0, n_filter=1), "n_filter is read"),
    (dict(method="filtering", order=5, L=1.0, n_filter=3), "n_filter"),
    (dict(method="equivalent", order=2), "too short to tune"),  # no r: tuned; 5 samples
    (dict(method="equivalent", order=2, r=-1.0), "r must be"),
    (dict(method="euler", order=2, L=1.0, lambda1=3.0), "lambda1 is read"),
    (dict(method="sihd2", lambda1=1.0, lambda2=1.0, alpha=0.7, order=2), "order is read"),
])
def test_bad_parameters_name_themselves(kw, msg):
    with pytest.raises((ValueError, TypeError), match=msg):
        homodiff.differentiate(np.zeros(5), 0.1, **kw)


# ---------------------------------------------------------------- cascades, inputs

def test_mixed_cascade_equals_the_c_cascade_where_the_stages_are_the_same():
    """A family sihd stage (theta = 0) in place of an SIHD-2 stage: the mixed
    cascade (one pass per stage, stage i reads stage i-1's top derivative,
    a sample rejected by stage 0 rejected by all) is bitwise the C cascade."""
    h = 1e-3
    y = np.sin(h * np.arange(3000)) + 1e-4 * np.random.default_rng(2).standard_normal(3000)
    y[[10, 11, 900]] = np.nan
    s = dict(method="sihd2", lambda1=2e3, lambda2=1e3, alpha=0.9)
    c = homodiff.cascade(y, h, stages=[s, s])
    m = homodiff.cascade(y, h, stages=[dict(method="sihd", gains=[2e3, 1e3], alpha=0.9), s])
    assert np.array_equal(c.derivatives, m.derivatives, equal_nan=True)


def test_mixed_cascade_orders_add_up_and_chunks_equal_one_pass():
    h = 1e-2
    y = _signal(500, h)
    st = [dict(method="taylor", order=2, L=5.0), dict(method="implicit", order=2, L=50.0)]
    r = homodiff.cascade(y, h, stages=st)
    assert r.derivatives.shape == (5, 500)  # 0 ... 2 + 2
    a = homodiff.cascade(y[:123], h, stages=st)
    b = homodiff.cascade(y[123:], h, stages=st, state=a.state)
    assert np.array_equal(np.concatenate([a.derivatives, b.derivatives], axis=1), r.derivatives)
    with pytest.raises(TypeError, match=r"stages\[1\].*needs its gains in a cascade"):
        homodiff.cascade(y, h, stages=[st[0], dict(method="taylor", order=2)])


def test_family_masked_samples_are_rejected_like_nan():
    h = 0.01
    y = _signal(100, h)
    mask = np.zeros(100, bool)
    mask[[5, 40]] = True
    p = _params("taylor", 2, h)
    a = homodiff.differentiate(np.ma.masked_array(y, mask=mask), h, **p)
    b = homodiff.differentiate(np.where(mask, np.nan, y), h, **p)
    assert np.array_equal(a.derivatives, b.derivatives)
    assert int(a.diagnostics.rejected) == 2


def test_family_honours_timedelta_units():
    h = 0.01
    y = _signal(100, h)
    p = _params("sihd", 2, h)
    t_ms = (np.arange(100) * 10).astype("m8[ms]")
    a = homodiff.differentiate(y, t=t_ms, **p)
    b = homodiff.differentiate(y, t=np.arange(100) * 0.01, **p)
    assert np.allclose(a.derivatives, b.derivatives, rtol=1e-12, atol=1e-9)


def test_family_results_report_the_health_of_the_velocity():
    """The batch diagnostics of a family result judge the velocity like the
    seeds' (variation against the data's, chattering, divergence)."""
    h = 1e-3
    y = np.sin(3 * h * np.arange(2000))
    bad = homodiff.differentiate(y, h, method="euler", order=2, L=1e9)  # tau k_0 >> 1
    good = homodiff.differentiate(y, h, method="taylor", order=2, L=50.0)
    assert bool(bad.diagnostics.diverged) and bool(bad.diagnostics.chattering)
    assert not bool(good.diagnostics.diverged) and not bool(good.diagnostics.chattering)
    assert good.state.diagnostics.chattering is None  # a state's counters carry no health
