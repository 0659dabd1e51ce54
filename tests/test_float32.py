"""float32 in, float32 out (issue 14): ``dtype=np.float32`` runs the C core's
float flavour (hd_diff_f32, hd_cascade_f32, hd_ndiff_f32 through the binding's
*F32 banks), never a double computation cast afterwards. Checked here:

* the float32 results against the float64 ones of the same data, within
  tolerances derived from float32's resolution (docs/choosing.md, "float32");
* chunked processing equals one pass bitwise in float32 too (batch, with
  timestamps, cascades, the family), streaming equals batch bitwise;
* the policy: dtypes accepted and refused, a state carries over only in its
  own precision, parameters that do not fit a float.
"""

import pickle

import numpy as np
import pytest

import homodiff  # plain import: a missing extension fails collection (not a skip)
from homodiff import _core

from api_common import GAINS, H, same, signal  # noqa: E402  (tests/api_common.py)

EPS32 = float(np.finfo(np.float32).eps)  # 2^-23
# Velocity: rounding y (or z1) to float32 moves it by up to eps32/2 * |y|;
# differenced over one period that is u = eps32 * max|y| / h, and the
# contracting recursions do not accumulate it. Measured on these signals:
# at most 0.89 u (bd, sidl: the input rounding itself); 4 u leaves room for
# another platform's libm.
F32_VEL_ULPS = 4.0
# Position z1: up to a few ulps of max|y| (measured 3.9 for e2d).
F32_POS_ULPS = 16.0
# A sign-driven velocity update (alpha = 0.5: z2 += h k2 sign(e), SIDES here)
# flips when e is below float32's resolution of y: the velocity then differs
# by one step k2 h (measured: exactly one step with an offset of 100).
SIGN_STEPS = 2.0
# ... and z1 integrates that step until the limit cycles fall in step again:
# measured 2.4 k2 h^2 (SIDES, offset 100).
SIGN_POS_STEPS = 8.0
# Family at a continuous power (alpha above Levant's n/(n+1)) and the
# equivalent scheme: |z_i(f32) - z_i(f64)| relative to max|z_i(f64)|;
# measured at most 5.4e-6 (taylor, z_1, order 2).
F32_FAMILY_REL = 1e-4

CLASSES = {"bd": "BD", "e2d": "E2D", "implicit": "Implicit", "sides": "SIDES",
           "sidl": "SIDL", "sidp": "SIDP", "sidmp": "SIDMP", "sihd1": "SIHD1",
           "sihd2": "SIHD2"}
FAMILY = {
    "euler2": dict(method="euler", order=2, omega=20.0, amplitude=1.0, alpha=0.9),
    "taylor2": dict(method="taylor", order=2, omega=20.0, amplitude=1.0, alpha=0.9),
    "implicit2": dict(method="implicit", order=2, omega=20.0, amplitude=1.0, alpha=0.9),
    "sihd1": dict(method="sihd", order=1, L=1000.0),
    "equivalent1": dict(method="equivalent", order=1, r=5.0),
    "equivalent2": dict(method="equivalent", order=2, r=5.0),
}


def seeds_tolerances(method, y):
    u = EPS32 * float(np.max(np.abs(y))) / H
    tol_v = F32_VEL_ULPS * u
    tol_p = F32_POS_ULPS * EPS32 * float(np.max(np.abs(y)))
    g = GAINS[method]
    if g.get("alpha") == 0.5:
        k2h = g["lambda2"] * g.get("mu", 1.0) ** 2 * H
        tol_v += SIGN_STEPS * k2h
        tol_p += SIGN_POS_STEPS * k2h * H
    return tol_v, tol_p


@pytest.mark.parametrize("offset", [0.0, 100.0])
@pytest.mark.parametrize("method", list(GAINS))
def test_seeds_float32_against_float64(method, offset):
    y = signal(4000, (2,)) + offset
    a = homodiff.differentiate(y, H, method=method, **GAINS[method])
    b = homodiff.differentiate(y, H, method=method, **GAINS[method], dtype=np.float32)
    assert b.velocity.dtype == np.float32 and b.position.dtype == np.float32
    tol_v, tol_p = seeds_tolerances(method, y)
    assert np.max(np.abs(b.velocity - a.velocity)) <= tol_v
    assert np.max(np.abs(b.position - a.position)) <= tol_p
    # the same counters' meaning: every sample accepted in both
    assert np.array_equal(b.diagnostics.steps, a.diagnostics.steps)


def test_float32_is_the_float_flavour_not_a_cast():
    # a cast of the double computation would equal the float64 result rounded;
    # the float flavour differs from it (its own rounding at every step)
    y = signal(4000) + 100.0
    a = homodiff.differentiate(y, H, method="sihd2", **GAINS["sihd2"])
    b = homodiff.differentiate(y, H, method="sihd2", **GAINS["sihd2"], dtype=np.float32)
    assert not same(b.velocity, a.velocity.astype(np.float32))
    # ... and equals the f32 bank of the binding run by hand
    bank = _core.new_diff_bank_f32(homodiff.METHODS.index("sihd2"), H,
                                   GAINS["sihd2"]["lambda1"], GAINS["sihd2"]["lambda2"], 1.0,
                                   GAINS["sihd2"]["alpha"], GAINS["sihd2"]["theta"], 1)
    out = np.empty((2, 1, y.size), dtype=np.float32)
    bank.process(y.astype(np.float32)[None, :], out)
    assert same(out[1, 0], b.velocity) and same(out[0, 0], b.position)


def test_cascade_float32_against_float64():
    y = signal(4000, (2,))
    stages = [dict(method="sihd2", **GAINS["sihd2"])] * 2
    a = homodiff.cascade(y, H, stages=stages)
    b = homodiff.cascade(y, H, stages=stages, dtype="float32")
    assert all(d.dtype == np.float32 for d in b.derivatives)
    u = EPS32 * float(np.max(np.abs(y))) / H
    assert np.max(np.abs(b.velocity - a.velocity)) <= F32_VEL_ULPS * u
    # the second derivative: one more difference over h
    assert np.max(np.abs(b.acceleration - a.acceleration)) <= F32_VEL_ULPS * u / H


@pytest.mark.parametrize("name", list(FAMILY))
def test_family_float32_against_float64(name):
    kw = FAMILY[name]
    y = np.sin(2 * np.pi * 1.5 * H * np.arange(4000))
    a = homodiff.differentiate(y, H, **kw)
    b = homodiff.differentiate(y, H, **kw, dtype=np.float32)
    assert b.derivatives.dtype == np.float32 and b.state.dtype == "float32"
    for i in range(kw["order"] + 1):
        scale = float(np.max(np.abs(a.derivatives[i])))
        assert scale > 0
        assert np.max(np.abs(b.derivatives[i] - a.derivatives[i])) <= F32_FAMILY_REL * scale


# ------------------------------------------------------------ bitwise carry


def chunks(n, cuts=(0, 1, 777, 2000, 3999)):
    edges = list(cuts) + [n]
    return list(zip(edges[:-1], edges[1:]))


@pytest.mark.parametrize("method", list(GAINS))
def test_chunked_equals_one_pass_in_float32(method):
    y = signal(4000, (3,), nan_at=(5, 1500))
    kw = dict(method=method, **GAINS[method], dtype=np.float32)
    one = homodiff.differentiate(y, H, **kw)
    st, parts = None, []
    for a, b in chunks(y.shape[-1]):
        r = homodiff.differentiate(y[:, a:b], H, state=st, **kw)
        st = r.state
        parts.append(r.velocity)
    assert same(np.concatenate(parts, axis=-1), one.velocity)
    assert st == one.state and st.dtype == "float32"
    # with timestamps (irregular periods)
    t = 5.0 + np.cumsum(H * (1 + 0.3 * np.sin(np.arange(4000))))
    one = homodiff.differentiate(y, t=t, **kw)
    st, parts = None, []
    for a, b in chunks(y.shape[-1]):
        r = homodiff.differentiate(y[:, a:b], t=t[a:b], state=st, **kw)
        st = r.state
        parts.append(r.velocity)
    assert same(np.concatenate(parts, axis=-1), one.velocity)
    # a float32 state survives pickling, bitwise
    assert pickle.loads(pickle.dumps(st)) == st


@pytest.mark.parametrize("method", list(GAINS))
def test_streaming_equals_batch_in_float32(method):
    y = signal(600, (2,), nan_at=(7,))
    kw = {k: v for k, v in GAINS[method].items()}
    r = homodiff.differentiate(y, H, method=method, **kw, dtype=np.float32)
    cls = getattr(homodiff, CLASSES[method])
    scalar = cls(H, **kw, dtype=np.float32)
    est = [scalar.update(float(v)) for v in y[1]]
    # Python floats holding the float32 results exactly
    assert all(type(e.velocity) is float and float(np.float32(e.velocity)) == e.velocity
               or e.velocity != e.velocity for e in est)
    assert same(np.array([e.velocity for e in est], dtype=np.float32), r.velocity[1])
    multi = cls(H, **kw, channels=2, dtype=np.float32)
    est = np.stack([multi.update(y[:, k]).velocity for k in range(y.shape[-1])], axis=-1)
    assert est.dtype == np.float32 and same(est, r.velocity)
    assert multi.state == r.state and multi.dtype == np.float32
    # a batch float32 state continues in a streaming object and back
    half = homodiff.differentiate(y[:, :300], H, method=method, **kw, dtype=np.float32)
    obj = cls(H, **kw, channels=2, dtype=np.float32, state=half.state)
    rest = np.stack([obj.update(y[:, k]).velocity for k in range(300, 600)], axis=-1)
    assert same(rest, r.velocity[:, 300:])


def test_cascade_chunked_and_streaming_in_float32():
    y = signal(3000, (2,))
    stages = [dict(method="sihd2", **GAINS["sihd2"]), dict(method="sidp", **GAINS["sidp"])]
    one = homodiff.cascade(y, H, stages=stages, dtype=np.float32)
    st, parts = None, []
    for a, b in chunks(3000, (0, 999, 1000)):
        r = homodiff.cascade(y[:, a:b], H, stages=stages, state=st, dtype=np.float32)
        st = r.state
        parts.append(r.acceleration)
    assert same(np.concatenate(parts, axis=-1), one.acceleration)
    c = homodiff.Cascade(H, stages=stages, channels=2, dtype=np.float32)
    acc = np.stack([c.update(y[:, k]).acceleration for k in range(3000)], axis=-1)
    assert same(acc, one.acceleration)


@pytest.mark.parametrize("name", list(FAMILY))
def test_family_chunked_and_streaming_in_float32(name):
    kw = FAMILY[name]
    y = np.sin(2 * np.pi * 1.5 * H * np.arange(3000))[None, :] * np.array([[1.0], [2.0]])
    one = homodiff.differentiate(y, H, **kw, dtype=np.float32)
    st, parts = None, []
    for a, b in chunks(3000, (0, 5, 1234)):
        r = homodiff.differentiate(y[:, a:b], H, state=st, **kw, dtype=np.float32)
        st = r.state
        parts.append(r.derivatives)
    assert same(np.concatenate(parts, axis=-1), one.derivatives)
    assert st == one.state
    d = homodiff.Differentiator(h=H, channels=2, dtype=np.float32,
                                **{k: v for k, v in kw.items()})
    z = np.stack([d.update(y[:, k]) for k in range(3000)], axis=-1)
    assert z.dtype == np.float32 and same(z, one.derivatives)
    assert d.state == one.state


def test_mixed_cascade_in_float32():
    y = signal(2000)
    stages = [dict(method="taylor", order=2, omega=20.0, amplitude=1.0, alpha=0.9),
              dict(method="sihd2", **GAINS["sihd2"])]
    r = homodiff.cascade(y, H, stages=stages, dtype=np.float32)
    assert r.derivatives.dtype == np.float32
    assert all(s.dtype == "float32" for s in r.state.stages)


# ------------------------------------------------------------------ policy


@pytest.mark.parametrize("dtype", [np.float32, "float32", np.dtype("float32"), "f4"])
def test_float32_spellings(dtype):
    y = signal(100)
    r = homodiff.differentiate(y, H, method="bd", dtype=dtype)
    assert r.velocity.dtype == np.float32


def test_default_is_float64_even_for_float32_input():
    y32 = signal(100).astype(np.float32)
    assert homodiff.differentiate(y32, H, method="bd").velocity.dtype == np.float64
    assert homodiff.differentiate(y32, H, method="bd", dtype=float).velocity.dtype == np.float64


@pytest.mark.parametrize("dtype,exc,match", [
    (np.float16, ValueError, "dtype must be float64 or float32.*float16"),
    (np.int32, ValueError, "dtype must be float64 or float32.*int32"),
    ("double precision", TypeError, "dtype must be np.float64 or np.float32"),
])
def test_bad_dtype_is_refused_everywhere(dtype, exc, match):
    y = signal(50)
    with pytest.raises(exc, match=match):
        homodiff.differentiate(y, H, method="bd", dtype=dtype)
    with pytest.raises(exc, match=match):
        homodiff.cascade(y, H, stages=[dict(method="bd")], dtype=dtype)
    with pytest.raises(exc, match=match):
        homodiff.SIHD2(H, **GAINS["sihd2"], dtype=dtype)
    with pytest.raises(exc, match=match):
        homodiff.Differentiator(h=H, dtype=dtype, **FAMILY["taylor2"])
    with pytest.raises(exc, match=match):
        homodiff.differentiate(y, H, dtype=dtype, **FAMILY["taylor2"])


def test_state_carries_over_in_its_own_precision_only():
    y = signal(200)
    kw = dict(method="sihd2", **GAINS["sihd2"])
    s64 = homodiff.differentiate(y, H, **kw).state
    s32 = homodiff.differentiate(y, H, **kw, dtype=np.float32).state
    with pytest.raises(ValueError, match="state was computed in float64.*dtype=float32"):
        homodiff.differentiate(y, H, **kw, state=s64, dtype=np.float32)
    with pytest.raises(ValueError, match="state was computed in float32.*dtype=float64"):
        homodiff.differentiate(y, H, **kw, state=s32)
    obj = homodiff.SIHD2(H, **GAINS["sihd2"])
    with pytest.raises(ValueError, match="state was computed in float32"):
        obj.state = s32
    f32 = homodiff.differentiate(y, H, **FAMILY["taylor2"], dtype=np.float32).state
    with pytest.raises(ValueError, match="state was computed in float32"):
        homodiff.differentiate(y, H, **FAMILY["taylor2"], state=f32)
    d = homodiff.Differentiator(h=H, **FAMILY["taylor2"])
    with pytest.raises(ValueError, match="state was computed in float32"):
        d.state = f32
    assert s32 != s64  # a state's precision is part of it


def test_parameters_that_do_not_fit_a_float_are_named():
    y = signal(50)
    with pytest.raises(ValueError, match="dtype=float32: lambda1 .*rounded to float32"):
        homodiff.differentiate(y, H, method="e2d", lambda1=1e39, lambda2=1.0, alpha=0.8,
                               dtype=np.float32)
    with pytest.raises(ValueError, match="dtype=float32: h .*rounded to float32"):
        homodiff.differentiate(y, 1e-50, method="bd", dtype=np.float32)
    with pytest.raises(ValueError, match="dtype=float32: .*gain.*rounded to float32"):
        homodiff.differentiate(y, H, method="taylor", order=1, gains=[1e39, 1.0],
                               dtype=np.float32)
    # the same parameters are valid in float64
    homodiff.differentiate(y, H, method="e2d", lambda1=1e39, lambda2=1.0, alpha=0.8)
