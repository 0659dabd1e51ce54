"""The offline combination's weights from the discrete schemes, and the
residual-adaptive combination (docs/methods.md, "Offline mode")."""
import numpy as np
import pytest

import homodiff
from homodiff import offline as O
from homodiff import offline_weights as W
from homodiff.family.params import levant_kappa

#: The linear model against the core's alpha = 1 member over 60 steps:
#: rounding of the recursions (relative to the outputs' scale).
MODEL_TOL = 1e-9
#: The discrete weights at a period 1e-5 of the observer's time constant
#: against the continuous ones: the discrete terms are O(omega tau).
LIMIT_TOL = 1e-3


def _gains(order, omega):
    return np.array(levant_kappa(order)) * omega ** np.arange(1, order + 2)


CASES = [("euler", 1, 0.0), ("euler", 2, 0.0), ("taylor", 2, 0.0), ("taylor", 3, 0.0),
         ("implicit", 2, 0.0), ("implicit", 3, 0.0), ("sihd", 2, 0.0), ("sihd", 3, 0.5),
         ("sihd", 2, 0.9)]


def _stable_cases():
    """CASES at both omegas, but explicit Euler where it diverges at h = 10 ms
    (tau k_0 > 1): there is no steady model to compare."""
    return [(s, n, th, om) for s, n, th in CASES for om in (5.0, 60.0)
            if not (s == "euler" and om * 1e-2 * levant_kappa(n)[0] > 1.0)]


@pytest.mark.parametrize("scheme,order,theta,omega", _stable_cases())
def test_discrete_model_is_the_core_at_alpha_one(scheme, order, theta, omega):
    """z_k = Phi z_(k-1) + Gamma y_k (outputs moved to t_k) is what the core
    runs at alpha = 1, from its default start (z = (y_0, 0, ...)); at
    omega = 60 and h = 10 ms the sihd projectors are left for some states
    (g_i = tau k_i), at omega = 5 all are inside (c_i / tau^i)."""
    h = 1e-2
    k = _gains(order, omega)
    rng = np.random.default_rng(order)
    y = np.cumsum(rng.standard_normal(60)) * 0.1
    kw = dict(method=scheme, order=order, gains=list(k), alpha=1.0)
    if scheme == "sihd":
        kw.update(theta=theta, flags=False)
    out = np.stack(homodiff.differentiate(y, h, **kw).derivatives)
    d = 0.0 if scheme == "implicit" else h
    want = W.taylor_matrix(order + 1, -d) @ out
    phi, gam = W.discrete_model(scheme, k, h, theta)
    z = np.zeros(order + 1)
    z[0] = y[0]
    got = [z]
    for yk in y[1:]:
        z = phi @ z + gam[:, 0] * yk
        got.append(z)
    got = np.array(got).T
    scale = np.max(np.abs(want), axis=1, keepdims=True) + 1.0
    assert np.max(np.abs(got - want) / scale) < MODEL_TOL


@pytest.mark.parametrize("scheme", ["taylor", "implicit", "euler"])
def test_discrete_weights_tend_to_the_continuous_ones(scheme):
    k = _gains(3, 30.0)
    wc, _ = W.fraser_potter_weights(k)
    wd, wb = W.fraser_potter_weights(k, scheme, 1e-5 / 30.0)
    s = np.diag(W.signs(4))
    np.testing.assert_allclose(wd + wb, np.eye(4), atol=1e-12)
    np.testing.assert_allclose(wb, s @ wd @ s, atol=1e-12)
    scale = np.abs(wc) + np.abs(np.diag(np.diag(wc)))  # entries differ by powers of omega
    assert np.max(np.abs(wd - wc) / (scale + 1e-300)) < LIMIT_TOL


def test_unstable_member_gets_equal_weights():
    """Explicit Euler with tau k_0 = 3 (diverging): no covariance, equal."""
    assert W.fraser_potter_weights(_gains(2, 100.0), "euler", 1e-2) is None
    kw = dict(method="euler", order=2, omega=100.0, amplitude=1.0, alpha=1.0)
    assert O.combination_for(homodiff.differentiate, kw, 1e-2).equal


# ------------------------------------------------------------ the large-omega-h hazard

#: At large omega h the default (Fraser-Potter) combination may lose to the
#: equal weights (neither is best everywhere), but by at most this factor
#: (measured at most 0.78 here). Before the implicit scheme's passes were
#: made exact on polynomials (polynomial_map), these cases measured 73x
#: (sine, alpha = 1) and 8.5x (sum of sines, alpha = 0.75): the weights' other-parity
#: terms, e.g. w_10 (B_0 - F_0) in the velocity, carried the scheme's bias.
HAZARD_TOL = 1.5
H10 = 1e-2
T10 = np.arange(0.0, 6.0, H10)
PARTS = ((1.0, 0.3), (0.3, 1.1), (0.1, 3.7))  # the benchmark's sum of sines
HAZARD_SIGNALS = {
    "sine": (np.sin(np.pi * T10), np.pi * np.cos(np.pi * T10)),
    "sines": (sum(a * np.sin(2 * np.pi * f * T10) for a, f in PARTS),
              sum(a * 2 * np.pi * f * np.cos(2 * np.pi * f * T10) for a, f in PARTS)),
}


def _velocity_rmse(kind, kw, y, v, h, sel):
    with O.combining(kind):
        est = homodiff.differentiate(y, h, causal=False, **kw).velocity
    return float(np.sqrt(np.mean((est - v)[sel] ** 2)))


@pytest.mark.parametrize("sig", sorted(HAZARD_SIGNALS))
@pytest.mark.parametrize("scheme", ["implicit", "taylor", "sihd"])
@pytest.mark.parametrize("alpha", [1.0, 0.75])
def test_default_not_worse_than_equal_at_large_omega_h(sig, scheme, alpha):
    """h = 10 ms, the observer at omega = 0.5/h (the benchmark's largest),
    order 3: the default against the equal weights."""
    y, v = HAZARD_SIGNALS[sig]
    sel = (T10 > 1.0) & (T10 < 5.5)
    kw = dict(method=scheme, order=3, omega=0.5 / H10, amplitude=1.0, alpha=alpha)
    fp = _velocity_rmse("fraser-potter", kw, y, v, H10, sel)
    eq = _velocity_rmse("equal", kw, y, v, H10, sel)
    assert fp <= HAZARD_TOL * eq, (fp, eq)


#: The implicit scheme is exact on a cubic once its passes are mapped by
#: M^-1 (before: 1.5e-5, tests/test_offline_weights.py's CUBIC_TOL).
IMPLICIT_CUBIC_TOL = 1e-9


def test_implicit_exact_on_a_cubic():
    h = 1e-3
    t = np.arange(0.0, 8.0, h)
    y = t ** 3 / 6 - t ** 2
    kw = dict(method="implicit", order=3, omega=42.0, amplitude=1.0, alpha=1.0)
    sel = (t > 2) & (t < 6)
    for kind in ("fraser-potter", "fraser-potter-discrete"):
        with O.combining(kind):
            v = homodiff.differentiate(y, h, causal=False, **kw).velocity
        assert np.max(np.abs(v - (t ** 2 / 2 - 2 * t))[sel]) < IMPLICIT_CUBIC_TOL


# ------------------------------------------------------------ the adaptive kind

H = 1e-3
N = 4000
T = np.arange(N) * H
WIN = slice(1000, N - 500)
ADAPT = dict(method="taylor", order=2, omega=20.0, amplitude=1.0, alpha=0.8)
#: A linear member exact on cubics (taylor n = 3), after the start-up: rounding
#: over 8000 steps (as the constant combination, tests/test_offline_weights.py).
CUBIC_TOL = 1e-9


def _adaptive(y, kw, **call):
    with O.combining("adaptive"):
        return homodiff.differentiate(y, causal=False, **kw, **call)


def test_adaptive_is_a_selectable_kind():
    with O.combining("adaptive"):
        c = O.combination_for(homodiff.differentiate, ADAPT, H)
    assert c.adaptive and c.extra_rows == 1 and not c.equal
    assert not O.combination_for(homodiff.differentiate, ADAPT, H).adaptive
    with O.combining("adaptive"):  # methods outside the chain schemes: equal
        assert O.combination_for(homodiff.differentiate, dict(method="sihd2", lambda1=40.0,
                                                              lambda2=400.0), H).equal


def test_adaptive_exact_on_a_cubic():
    h = 1e-3
    t = np.arange(0.0, 8.0, h)
    y = t ** 3 / 6 - t ** 2
    kw = dict(method="taylor", order=3, omega=42.0, amplitude=1.0, alpha=1.0)
    v = _adaptive(y, kw, h=h).velocity
    sel = (t > 2) & (t < 6)
    assert np.max(np.abs(v - (t ** 2 / 2 - 2 * t))[sel]) < CUBIC_TOL


#: Best lag "within one sample" (issue 12's test) and the causal one's.
ZERO_LAG_TOL = 1
CAUSAL_MIN_LAG = 3


@pytest.mark.parametrize("kw", [dict(method="taylor", order=1, omega=20.0, amplitude=1.0,
                                      alpha=1.0),
                                 dict(method="implicit", order=2, omega=20.0, amplitude=1.0,
                                      alpha=1.0),
                                 dict(method="implicit", order=1, omega=10.0, amplitude=1.0,
                                      alpha=0.75),
                                 dict(method="sihd", order=3, omega=10.0, amplitude=1.0,
                                      theta=0.5, alpha=0.9, flags=False)])
def test_adaptive_zero_lag_on_a_sine(kw):
    from homodiff import metrics
    y = np.sin(2 * np.pi * 0.7 * T)
    v = 2 * np.pi * 0.7 * np.cos(2 * np.pi * 0.7 * T)
    causal = homodiff.differentiate(y, H, **kw).velocity
    off = _adaptive(y, kw, h=H).velocity
    assert abs(metrics.best_lag(causal[WIN], v[WIN], max_lag=200)) >= CAUSAL_MIN_LAG
    assert abs(metrics.best_lag(off[WIN], v[WIN], max_lag=200)) <= ZERO_LAG_TOL


RNG = np.random.default_rng(5)
NOISY = np.sin(2 * np.pi * 0.7 * T) + 1e-3 * RNG.standard_normal(N)
NOISY_NAN = NOISY.copy()
NOISY_NAN[[0, 1, 500, 501, 502, 2000, N - 1]] = np.nan
JITTER_T = np.cumsum(H * (1 + 0.3 * RNG.uniform(-1, 1, N)))


def _two_pass(kw, y, t, chunk):
    step = O.stepper(homodiff.differentiate, None if t is not None else H, kw)
    y2 = np.atleast_2d(y)
    probe, _ = step(y2[:, :1], None if t is None else t[:1], None)
    store = O.ArrayStore(probe.shape[0], 1, N)
    O.TwoPass(step, O.ArraySource(y2, t), store, chunk).run()
    return store.a[:probe.shape[0] - 1]


@pytest.mark.parametrize("chunk", [1, 7, 333, 2049])
@pytest.mark.parametrize("case", ["plain", "nan", "irregular"])
def test_adaptive_chunked_equals_whole_bitwise(case, chunk):
    y = NOISY_NAN if case == "nan" else NOISY
    t = JITTER_T if case == "irregular" else None
    with O.combining("adaptive"):
        whole = np.asarray(homodiff.differentiate(
            y, causal=False, **ADAPT, **({"h": H} if t is None else {"t": t})).derivatives)
        parts = _two_pass(ADAPT, y, t, chunk)
    assert whole.shape == parts[:, 0].shape
    np.testing.assert_array_equal(parts[:, 0], whole)


#: rad/s next to a NaN (the passes predict over it; the estimate's own error
#: here is ~0.05 rad/s) and 0.3 s away from any (as tests/test_offline.py).
NAN_NEAR_TOL = 0.3
NAN_FAR_TOL = 0.01


def test_adaptive_nan_samples():
    o = _adaptive(NOISY_NAN, ADAPT, h=H).velocity
    ref = _adaptive(NOISY, ADAPT, h=H).velocity
    assert np.all(np.isfinite(o))
    assert np.max(np.abs(o - ref)) < NAN_NEAR_TOL
    far = np.ones(N, bool)
    for k in (0, 500, 2000, N - 1):
        far[max(0, k - 300):k + 300] = False
    assert np.max(np.abs(o - ref)[far]) < NAN_FAR_TOL


#: 30 % jitter costs little: at most this factor on the RMSE of regular sampling.
IRREG_RMSE_FACTOR = 1.5


def test_adaptive_irregular_timestamps():
    w = 2 * np.pi * 0.7
    y = np.sin(w * JITTER_T) + 1e-3 * RNG.standard_normal(N)
    err = _adaptive(y, ADAPT, t=JITTER_T).velocity - w * np.cos(w * JITTER_T)
    reg = _adaptive(NOISY, ADAPT, h=H).velocity - w * np.cos(w * T)
    assert np.sqrt(np.mean(err[WIN] ** 2)) < IRREG_RMSE_FACTOR * np.sqrt(np.mean(reg[WIN] ** 2))


#: The reason for the kind: on a velocity jump (a kink), after it the forward
#: pass is wrong until it converges while the backward one has converged; the
#: adaptive combination errs less than the constant one by at least this factor.
KINK_GAIN = 1.5


def test_adaptive_beats_the_constant_combination_at_a_kink():
    rng = np.random.default_rng(1)
    y = np.where(T < 2.0, 0.5 * T, 1.0 - 0.4 * (T - 2.0)) + 1e-4 * rng.standard_normal(N)
    v = np.where(T < 2.0, 0.5, -0.4)
    kw = dict(method="taylor", order=2, omega=30.0, amplitude=1.0, alpha=0.8)
    fp = homodiff.differentiate(y, H, causal=False, **kw).velocity
    ad = _adaptive(y, kw, h=H).velocity
    e_fp = np.sqrt(np.mean((fp - v)[WIN] ** 2))
    e_ad = np.sqrt(np.mean((ad - v)[WIN] ** 2))
    assert e_ad * KINK_GAIN < e_fp, (e_ad, e_fp)


def test_tune_offline_refuses_the_adaptive_kind():
    y = np.sin(T[:800])
    with O.combining("adaptive"), pytest.raises(ValueError, match="adaptive"):
        homodiff.tune(y, H, method="taylor", order=2, causal=False, budget=16)


@pytest.mark.parametrize("scheme,theta", [("taylor", 0.0), ("sihd", 0.5), ("implicit", 0.0),
                                          ("euler", 0.0)])
def test_polynomial_map(scheme, theta):
    """zhat_k = M x_k on polynomials: the identity for taylor and sihd (their
    shifted outputs are exact), and what the linear recursion settles to on a
    cubic for the others."""
    h, order = 1e-2, 3
    k = _gains(order, 20.0)
    m = W.polynomial_map(scheme, k, h, theta)
    if scheme in ("taylor", "sihd"):
        np.testing.assert_allclose(m, np.eye(order + 1), atol=1e-9)
    phi, gam = W.discrete_model(scheme, k, h, theta)
    x = np.array([0.3, -1.0, 0.5, 2.0])  # a cubic's states at t_0
    z = m @ x
    for _ in range(5):
        x = W.taylor_matrix(order + 1, h) @ x
        z = phi @ z + gam[:, 0] * x[0]
        np.testing.assert_allclose(z, m @ x, rtol=1e-9, atol=1e-9)
