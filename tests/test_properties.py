"""Property-based tests (hypothesis) of the public API, for every method and
random valid parameters, signals (with NaN/inf samples), chunkings and
timestamps."""

import math
import pickle

import numpy as np
import pytest

import homodiff  # plain import: a missing extension fails collection (not a skip)
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

SETTINGS = settings(max_examples=60, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])
CLASSES = {"bd": "BD", "e2d": "E2D", "implicit": "Implicit", "sides": "SIDES", "sidl": "SIDL",
           "sidp": "SIDP", "sidmp": "SIDMP", "sihd1": "SIHD1", "sihd2": "SIHD2"}


def log_uniform(lo, hi):
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: float(10.0 ** e))


@st.composite
def stage(draw, method=None, extreme=False):
    """A method and valid parameters (extreme: the whole range the core allows)."""
    m = draw(st.sampled_from(homodiff.METHODS)) if method is None else method
    if m == "bd":
        return {"method": m}
    lo, hi = (1e-6, 1e12) if extreme else (1e-2, 1e5)
    out = {
        "method": m,
        "lambda1": draw(log_uniform(lo, hi)),
        "lambda2": draw(log_uniform(lo, hi)),
        "alpha": draw(st.one_of(st.sampled_from([0.5, 1.0]), st.floats(0.5, 1.0))),
        "mu": draw(log_uniform(1e-2, 1e2)),
        "theta": draw(st.one_of(st.just(0.0), st.floats(0.0, 0.999))),
    }
    if not homodiff.method_info(m)["uses_theta"]:  # unread parameters are refused (issue 13)
        del out["theta"]
    return out


finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
sample = st.one_of(finite, finite, finite, finite, finite, finite, finite,
                   st.sampled_from([math.nan, math.inf, -math.inf]))
periods = log_uniform(1e-4, 0.5)


@st.composite
def signals(draw, max_len=60, channels=None):
    c = draw(st.integers(1, 3)) if channels is None else channels
    n = draw(st.integers(0, max_len))
    y = np.array(draw(st.lists(sample, min_size=n * c, max_size=n * c)), dtype=np.float64)
    return y.reshape(c, n)


@st.composite
def cuts(draw, n):
    k = draw(st.lists(st.integers(0, n), max_size=4))
    return [0] + sorted(set(k) - {0, n}) + [n]  # at least one chunk, maybe empty


def same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def diff(y, stg, **kw):
    return homodiff.differentiate(y, **stg, **kw)


@SETTINGS
@given(stg=stage(), y=signals(), h=periods, data=st.data())
def test_chunked_equals_one_pass(stg, y, h, data):
    one = diff(y, stg, h=h)
    state, parts = None, []
    cc = data.draw(cuts(y.shape[-1]))
    for a, b in zip(cc[:-1], cc[1:]):
        r = diff(y[:, a:b], stg, h=h, state=state)
        state = r.state
        parts.append(r.velocity)
    assert same(np.concatenate(parts, axis=-1), one.velocity)
    assert state == one.state


@SETTINGS
@given(stg=stage(), y=signals(), data=st.data())
def test_chunked_equals_one_pass_with_timestamps(stg, y, data):
    n = y.shape[-1]
    inc = data.draw(st.lists(periods, min_size=n, max_size=n))
    t = 10.0 + np.cumsum(inc) if n else np.empty(0)
    one = diff(y, stg, t=t)
    state, parts = None, []
    cc = data.draw(cuts(n))
    for a, b in zip(cc[:-1], cc[1:]):
        r = diff(y[:, a:b], stg, t=t[a:b], state=state)
        state = r.state
        parts.append(r.position)
    assert same(np.concatenate(parts, axis=-1), one.position)
    assert state == one.state


@SETTINGS
@given(stg=stage(), y=signals(channels=1), h=periods)
def test_streaming_equals_batch(stg, y, h):
    y = y[0]
    r = diff(y, stg, h=h)
    kw = {k: v for k, v in stg.items() if k != "method"}
    if stg["method"] not in ("sidp", "sidmp", "sihd1", "sihd2"):
        kw.pop("theta", None)
    d = getattr(homodiff, CLASSES[stg["method"]])(h=h, **kw)
    est = [d.update(float(v)) for v in y]
    assert same(np.array([e.velocity for e in est], dtype=np.float64).reshape(-1), r.velocity)
    assert same(np.array([e.position for e in est], dtype=np.float64).reshape(-1), r.position)
    assert d.state == r.state


@SETTINGS
@given(stg=stage(), y=signals(), h=periods)
def test_multichannel_equals_per_channel(stg, y, h):
    r = diff(y, stg, h=h)
    for c in range(y.shape[0]):
        rc = diff(y[c], stg, h=h)
        assert same(r.velocity[c], rc.velocity) and same(r.position[c], rc.position)
        assert r.state.steps[c] == rc.state.steps


@SETTINGS
@given(stg=stage(extreme=True), y=signals(max_len=80),
       h=log_uniform(1e-6, 10.0))
def test_outputs_finite_and_counters(stg, y, h):
    # valid parameters and finite samples can never make the state NaN/inf
    r = diff(y, stg, h=h)
    ok = np.isfinite(y)
    started = np.cumsum(ok, axis=-1) > 0
    assert np.all(np.isfinite(r.velocity[started])) and np.all(np.isfinite(r.position[started]))
    assert np.all(np.isnan(r.velocity[~started]))
    assert np.array_equal(r.diagnostics.rejected, (~ok).sum(axis=-1))
    assert np.array_equal(r.diagnostics.steps, ok.sum(axis=-1))
    st_ = r.state
    for f in (st_.z1, st_.z2, st_.eps, st_.gap):
        assert np.all(np.isfinite(f[st_.started]))
    if homodiff.method_info(stg["method"])["has_projector"]:
        share = r.diagnostics.share_sd[st_.started]
        assert np.all((share >= 0) & (share <= 1))
        assert np.all(r.diagnostics.inside_sd2 <= r.diagnostics.inside_sd)


@SETTINGS
@given(stg=stage(extreme=True), c=finite, n=st.integers(1, 40), h=periods)
def test_constant_input_stays_put(stg, c, n, h):
    # e = 0 at every step: z1 = y and z2 = 0 exactly, for every method
    r = diff(np.full(n, c), stg, h=h)
    assert np.all(r.position == c) and np.all(r.velocity == 0.0)


@SETTINGS
@given(stg=stage(), y=signals(max_len=30), h=periods)
def test_state_pickle_round_trip(stg, y, h):
    r = diff(y, stg, h=h)
    s2 = pickle.loads(pickle.dumps(r.state))
    assert s2 == r.state
    more = np.linspace(0, 1, 7)[None, :].repeat(y.shape[0], axis=0)
    assert same(diff(more, stg, h=h, state=s2).velocity,
                diff(more, stg, h=h, state=r.state).velocity)


@SETTINGS
@given(stages=st.lists(stage(), min_size=1, max_size=4), y=signals(max_len=40), h=periods,
       data=st.data())
def test_cascade_chunked_and_streaming(stages, y, h, data):
    one = homodiff.cascade(y, h, stages=stages)
    assert len(one.derivatives) == len(stages) + 1
    state, parts = None, []
    cc = data.draw(cuts(y.shape[-1]))
    for a, b in zip(cc[:-1], cc[1:]):
        r = homodiff.cascade(y[:, a:b], h, stages=stages, state=state)
        state = r.state
        parts.append(np.stack(r.derivatives))
    assert same(np.concatenate(parts, axis=-1), np.stack(one.derivatives))
    assert state == one.state
    c = homodiff.Cascade(h=h, stages=stages, channels=y.shape[0])
    outs = [np.stack(c.update(y[:, k]).derivatives) for k in range(y.shape[-1])]
    if outs:
        assert same(np.stack(outs, axis=-1), np.stack(one.derivatives))
    assert c.state == one.state


@SETTINGS
@given(stg=stage(), y=signals(max_len=30), h=periods)
def test_float32_input_equals_its_float64(stg, y, h):
    # float32 input, default dtype: the float64 computation of the widened
    # samples, checked against another path (issue 17): a streaming object
    # per channel fed the samples as Python floats
    y32 = y.astype(np.float32)
    got = diff(y32, stg, h=h).velocity
    assert got.dtype == np.float64
    kw = {k: v for k, v in stg.items() if k != "method"}
    if stg["method"] not in ("sidp", "sidmp", "sihd1", "sihd2"):
        kw.pop("theta", None)
    cls = getattr(homodiff, CLASSES[stg["method"]])
    for c in range(y32.shape[0]):
        obj = cls(h=h, **kw)
        want = [obj.update(float(v)).velocity for v in y32[c]]
        assert same(got[c], np.array(want, dtype=np.float64))


# ---------------------------------------------------------------- validation

INVALID = {
    "lambda1": st.one_of(st.floats(max_value=0.0), st.just(math.inf), st.just(math.nan)),
    "lambda2": st.one_of(st.floats(max_value=0.0), st.just(math.inf), st.just(math.nan)),
    "mu": st.one_of(st.floats(max_value=0.0), st.just(math.inf), st.just(math.nan)),
    "alpha": st.one_of(st.floats(max_value=0.5, exclude_max=True), st.floats(min_value=1.0,
                       exclude_min=True), st.just(math.nan)),
    "theta": st.one_of(st.floats(max_value=0.0, exclude_max=True), st.floats(min_value=1.0),
                       st.just(math.nan)),
}


@SETTINGS
@given(stg=stage(method="sihd2"), name=st.sampled_from(list(INVALID)), data=st.data())
def test_any_invalid_value_names_its_parameter(stg, name, data):
    value = data.draw(INVALID[name])
    bad = dict(stg, **{name: value})
    with pytest.raises(ValueError, match=f"^{name} must be in "):
        homodiff.differentiate(np.zeros(3), 1e-3, **bad)
    with pytest.raises(ValueError, match=f"^{name} must be in "):
        homodiff.SIHD2(h=1e-3, **{k: v for k, v in bad.items() if k != "method"})


@SETTINGS
@given(h=st.one_of(st.floats(max_value=0.0), st.just(math.inf), st.just(math.nan)))
def test_any_invalid_h_names_h(h):
    with pytest.raises(ValueError, match="^h must be in "):
        homodiff.differentiate(np.zeros(3), h, method="bd")
