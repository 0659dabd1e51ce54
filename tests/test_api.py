"""Public Python API of homodiff: shapes, axes, dtypes, timestamps, states,
streaming, diagnostics (issue 3). The numerical content of each recursion is
checked against the plain-Python transcription in test_transcription.py; here
the policy layer is checked against the C core through the API itself."""

import math
import pickle
import threading

import numpy as np
import pytest

import homodiff  # plain import: a missing extension fails collection (not a skip)

from api_common import GAINS, H, same, signal  # noqa: E402  (tests/api_common.py)
import reference_impl  # noqa: E402  (tests/reference_impl.py: the plain-Python transcription)

CLASSES = {
    "bd": "BD", "e2d": "E2D", "implicit": "Implicit", "sides": "SIDES", "sidl": "SIDL",
    "sidp": "SIDP", "sidmp": "SIDMP", "sihd1": "SIHD1", "sihd2": "SIHD2",
}
CASCADES = {
    "sihd2x2": [dict(method="sihd2", **GAINS["sihd2"]), dict(method="sihd2", **GAINS["sihd2"])],
    "mixed3": [dict(method="sidp", **GAINS["sidp"]), dict(method="implicit", **GAINS["implicit"]),
               dict(method="bd")],
    "pneumatic": [dict(method="e2d", lambda1=1.5, lambda2=0.625, alpha=0.75),
                  dict(method="e2d", lambda1=1.5, lambda2=0.625, alpha=0.7)],
}
# Periods t_k - t_{k-1} of timestamps near 5 s at h = 1 ms differ from h by
# ~1e-15 s, i.e. ~1e-12 relative; 100x margin for what the recursions add.
REL_TOL_PERIOD = 1e-10


def run(method, y, **kw):
    return homodiff.differentiate(y, method=method, **GAINS[method], **kw)


def streaming(method, **kw):
    return getattr(homodiff, CLASSES[method])(**GAINS[method], **kw)


ALL = list(GAINS)


def test_public_names():
    for name in ["differentiate", "cascade", "BD", "E2D", "Implicit", "SIDES", "SIDL", "SIDP",
                 "SIDMP", "SIHD1", "SIHD2", "Cascade", "State", "__version__",
                 "backward_difference", "diop_weights", "sse", "rmse"]:
        assert hasattr(homodiff, name), name
        assert name in homodiff.__all__ or name == "__version__"
    assert homodiff.METHODS == tuple(GAINS)


# ---------------------------------------------------------------- shapes, axes


@pytest.mark.parametrize("method", ALL)
def test_shapes_and_dtype(method):
    for shape, axis in [((50,), -1), ((3, 50), -1), ((50, 3), 0), ((2, 50, 4), 1),
                        ((2, 3, 50), 2)]:
        y = np.random.default_rng(1).standard_normal(shape)
        r = run(method, y, h=H, axis=axis)
        assert r.position.shape == shape and r.velocity.shape == shape
        assert r.position.dtype == np.float64 and r.velocity.dtype == np.float64
        assert r.acceleration is None and len(r.derivatives) == 2
        chan = tuple(s for i, s in enumerate(shape) if i != axis % len(shape))
        assert r.state.channel_shape == chan
        assert r.diagnostics.steps.shape == chan
        assert np.all(r.diagnostics.steps == shape[axis])


@pytest.mark.parametrize("method", ALL)
def test_axis_equals_transpose(method):
    y = signal(200, (3,))
    a = run(method, y, h=H)
    b = run(method, y.T.copy(), h=H, axis=0)
    c = run(method, y.T, h=H, axis=-2)  # a non-contiguous view
    assert same(a.velocity, np.ascontiguousarray(b.velocity.T))
    assert same(a.position, np.ascontiguousarray(c.position.T))


@pytest.mark.parametrize("method", ALL)
def test_multichannel_equals_per_channel(method):
    y = signal(300, (2, 3), nan_at=(7, 150))
    y[1, 2, 0] = np.inf  # a channel that starts late
    r = run(method, y, h=H)
    for i in range(2):
        for j in range(3):
            rc = run(method, y[i, j], h=H)
            assert same(r.velocity[i, j], rc.velocity)
            assert same(r.position[i, j], rc.position)
            assert r.diagnostics.rejected[i, j] == rc.diagnostics.rejected
            assert same(r.state.z2[i, j], rc.state.z2)


# The core's contract with the plain-Python transcription (issue 2;
# test_transcription.REL_TOL): |got - ref| <= TRANSCRIPTION_REL_TOL * max(1, |ref|).
TRANSCRIPTION_REL_TOL = 1e-12


@pytest.mark.parametrize("method", ALL)
def test_float32_and_int_inputs_computed_in_float64(method):
    # float32 input, default dtype: computed in float64 from the exact widening
    # of each float32 sample, checked against another path, the plain-Python
    # transcription fed those values as Python floats (issue 17)
    y32 = signal(200).astype(np.float32)
    a = run(method, y32, h=H)
    assert a.velocity.dtype == np.float64 and a.position.dtype == np.float64
    z1, z2 = reference_impl.run(method, dict(GAINS[method], h=H), [float(v) for v in y32])
    for got, want in ((a.position, np.array(z1)), (a.velocity, np.array(z2))):
        assert np.all(np.abs(got - want) <= TRANSCRIPTION_REL_TOL * np.maximum(1, np.abs(want)))
    yi = np.arange(100, dtype=np.int32) * 3
    c = run(method, yi, h=H)
    d = run(method, yi.astype(np.float64), h=H)
    assert same(c.velocity, d.velocity)
    e = run(method, yi.tolist(), h=H)  # plain lists too
    assert same(e.velocity, d.velocity)


def test_strided_input_not_copied_wrongly():
    y = signal(400, (4,))
    view = y[::2, ::3]  # strided in both axes
    a = run("sihd2", view, h=H)
    b = run("sihd2", np.ascontiguousarray(view), h=H)
    assert same(a.velocity, b.velocity)


def test_empty_input_keeps_state():
    y = signal(50)
    a = run("sihd2", y, h=H)
    e = run("sihd2", y[:0], h=H, state=a.state)
    assert e.velocity.shape == (0,) and e.state == a.state
    e2 = run("sihd2", np.empty((3, 0)), h=H)
    assert e2.velocity.shape == (3, 0)


# ---------------------------------------------------------------- timestamps


@pytest.mark.parametrize("method", ALL)
def test_uniform_t_equals_h(method):
    y = signal(500, (2,), nan_at=(20,))
    a = run(method, y, h=H)
    b = run(method, y, t=H * np.arange(500))  # exact periods (dyadic h)
    assert same(a.velocity, b.velocity) and same(a.position, b.position)
    assert b.state.t_last == H * 499


@pytest.mark.parametrize("method", ALL)
def test_uniform_t_non_dyadic_close_to_h(method):
    # t = h*k with h = 1 ms: periods differ from h in the last bits only
    h = 1e-3
    y = signal(400, h=h)
    a = run(method, y, h=h)
    b = run(method, y, t=h * np.arange(400) + 5.0)
    scale = np.maximum(1.0, np.abs(a.velocity))
    assert np.all(np.abs(a.velocity - b.velocity) <= REL_TOL_PERIOD * scale)


def test_irregular_t_uses_each_period():
    # BD with timestamps is (y_k - y_{k-1}) / (t_k - t_{k-1}) exactly
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.5e-3, 2e-3, 300))
    y = np.sin(t * 7)
    r = homodiff.differentiate(y, t=t, method="bd")
    expect = np.diff(y) / np.diff(t)
    assert np.array_equal(r.velocity[1:], expect)
    assert r.velocity[0] == 0.0


def test_dropped_sample_period_goes_to_next_sample():
    # a NaN sample's time is added to the next period: BD over the gap
    t = np.array([0.0, 0.1, 0.2, 0.35, 0.5])
    y = np.array([0.0, 1.0, np.nan, 4.0, 5.0])
    r = homodiff.differentiate(y, t=t, method="bd")
    assert r.velocity[3] == pytest.approx((4.0 - 1.0) / (0.35 - 0.1), rel=1e-14)
    assert r.diagnostics.rejected == 1
    # the rejected sample outputs the prediction z1 + gap*z2 (docs/methods.md, Time convention)
    assert r.position[2] == pytest.approx(1.0 + 0.1 * r.velocity[1], rel=1e-14)


# ---------------------------------------------------------------- states


def split_points(n):
    return [0, 1, 2, 17, n // 2, n - 1, n]


@pytest.mark.parametrize("method", ALL)
@pytest.mark.parametrize("timestamps", [False, True])
def test_chunked_equals_one_pass(method, timestamps):
    n = 400
    y = signal(n, (2,), nan_at=(0, 5, 201))
    rng = np.random.default_rng(11)
    t = np.cumsum(rng.uniform(0.5, 1.5, n)) * H if timestamps else None
    kw = dict(t=t) if timestamps else dict(h=H)
    one = run(method, y, **kw)
    cuts = [0, 1, 3, 150, 151, 399, n]
    state, vel, pos = None, [], []
    for a, b in zip(cuts[:-1], cuts[1:]):
        kk = dict(t=t[a:b]) if timestamps else dict(h=H)
        r = run(method, y[:, a:b], state=state, **kk)
        state = r.state
        vel.append(r.velocity)
        pos.append(r.position)
    assert same(np.concatenate(vel, axis=-1), one.velocity)
    assert same(np.concatenate(pos, axis=-1), one.position)
    assert state == one.state
    assert same(r.diagnostics.share_sd, one.diagnostics.share_sd)


@pytest.mark.parametrize("name", list(CASCADES))
@pytest.mark.parametrize("timestamps", [False, True])
def test_cascade_chunked_equals_one_pass(name, timestamps):
    n = 300
    y = signal(n, (3,), nan_at=(40,))
    t = np.cumsum(np.random.default_rng(5).uniform(0.5, 1.5, n)) * H if timestamps else None
    kw = dict(t=t) if timestamps else dict(h=H)
    one = homodiff.cascade(y, stages=CASCADES[name], **kw)
    state, outs = None, []
    for a, b in [(0, 1), (1, 100), (100, 300)]:
        kk = dict(t=t[a:b]) if timestamps else dict(h=H)
        r = homodiff.cascade(y[:, a:b], stages=CASCADES[name], state=state, **kk)
        state = r.state
        outs.append(r.derivatives)
    for j in range(len(one.derivatives)):
        assert same(np.concatenate([o[j] for o in outs], axis=-1), one.derivatives[j])
    assert state == one.state


@pytest.mark.parametrize("method", ALL)
def test_state_pickles_and_resumes(method):
    y = signal(300)
    one = run(method, y, h=H)
    a = run(method, y[:120], h=H)
    st = pickle.loads(pickle.dumps(a.state))
    assert st == a.state
    assert not st.z1.flags.writeable
    b = run(method, y[120:], h=H, state=st)
    assert same(np.concatenate([a.velocity, b.velocity]), one.velocity)


def test_state_is_inspectable():
    y = signal(200, (2,))
    r = run("sihd2", y, h=H)
    st = r.state
    assert st.kind == "differentiator" and st.method == "sihd2"
    assert st.z1.shape == (2,) and st.started.dtype == np.bool_
    assert np.all(st.started) and np.all(st.steps == 200)
    # the estimates in the state are the last outputs
    assert same(st.z1, r.position[:, -1]) and same(st.z2, r.velocity[:, -1])
    assert math.isnan(st.t_last)
    with pytest.raises(ValueError):
        st.z1[0] = 1.0  # read-only
    c = homodiff.cascade(y, H, stages=CASCADES["mixed3"])
    assert c.state.z2.shape == (3, 2) and c.state.method == ("sidp", "implicit", "bd")
    assert same(c.state.z2[-1], c.derivatives[-1][:, -1])


def test_state_h_may_change_between_chunks():
    y = signal(200)
    a = run("sihd2", y[:100], h=H)
    b = run("sihd2", y[100:], h=2 * H, state=a.state)
    assert b.state.h == 2 * H and np.all(np.isfinite(b.velocity))


def test_t_after_h_chunk_uses_nominal_period():
    y = signal(200)
    one = run("sihd2", y, h=H)
    a = run("sihd2", y[:100], h=H)
    b = run("sihd2", y[100:], t=H * np.arange(100, 200), state=a.state)
    assert same(np.concatenate([a.velocity, b.velocity]), one.velocity)


# ---------------------------------------------------------------- streaming


@pytest.mark.parametrize("method", ALL)
def test_streaming_equals_batch_scalar(method):
    y = signal(300, nan_at=(3, 100))
    r = run(method, y, h=H)
    d = streaming(method, h=H)
    est = [d.update(v) for v in y]
    assert isinstance(est[0].velocity, float)
    assert same(np.array([e.velocity for e in est]), r.velocity)
    assert same(np.array([e.position for e in est]), r.position)
    assert d.state == r.state


@pytest.mark.parametrize("method", ALL)
def test_streaming_equals_batch_channels_and_dt(method):
    n = 200
    y = signal(n, (2, 2), nan_at=(50,))
    t = np.cumsum(np.random.default_rng(8).uniform(0.5, 1.5, n)) * H
    r = run(method, y, t=t)
    d = streaming(method, h=float(np.median(np.diff(t))), channels=(2, 2))
    vel = []
    for k in range(n):
        e = d.update(y[..., k], dt=None if k == 0 else t[k] - t[k - 1])
        assert e.velocity.shape == (2, 2)
        vel.append(e.velocity)
    assert same(np.stack(vel, axis=-1), r.velocity)
    st = d.state
    assert st.stages == r.state.stages and st.steps.tolist() == r.state.steps.tolist()
    assert same(st.z2, r.state.z2)


@pytest.mark.parametrize("method", ALL)
def test_batch_and_streaming_states_interchange(method):
    y = signal(300, (2,))
    one = run(method, y, h=H)
    a = run(method, y[:, :100], h=H)
    d = streaming(method, h=H, channels=2, state=a.state)
    mid = np.stack([d.update(y[:, k]).velocity for k in range(100, 200)], axis=-1)
    c = run(method, y[:, 200:], h=H, state=d.state)
    assert same(np.concatenate([a.velocity, mid, c.velocity], axis=-1), one.velocity)


@pytest.mark.parametrize("name", list(CASCADES))
def test_streaming_cascade_equals_batch(name):
    y = signal(200, nan_at=(10,))
    r = homodiff.cascade(y, H, stages=CASCADES[name])
    c = homodiff.Cascade(h=H, stages=CASCADES[name])
    est = [c.update(v) for v in y]
    for j in range(len(r.derivatives)):
        assert same(np.array([e.derivatives[j] for e in est]), r.derivatives[j])
    assert same(np.array([e.acceleration for e in est]), r.acceleration)
    assert c.state == r.state


@pytest.mark.parametrize("method", ALL)
def test_reset_equals_fresh(method):
    y = signal(100)
    d = streaming(method, h=H)
    fresh = d.state
    for v in y:
        d.update(v)
    assert d.state != fresh
    d.reset()
    assert d.state == fresh
    e = streaming(method, h=H)
    assert same(np.array([d.update(v).velocity for v in y]),
                np.array([e.update(v).velocity for v in y]))


def test_streaming_first_output_and_repr():
    d = homodiff.SIHD2(h=0.01, lambda1=20.0, lambda2=100.0, alpha=0.8)
    assert d.update(np.nan) == (pytest.approx(np.nan, nan_ok=True),
                                pytest.approx(np.nan, nan_ok=True))
    assert d.update(2.5) == (2.5, 0.0)  # default start: z1 = y0, z2 = 0
    assert "SIHD2(h=0.01" in repr(d) and "theta=0.0" in repr(d)
    assert d.diagnostics.rejected == 1 and d.diagnostics.steps == 1


# ---------------------------------------------------------------- diagnostics


def test_diagnostics_lock_up_detected():
    # docs/methods.md: |y' - z2| above k1^(1/(1-a)) (h/(1-theta))^(a/(1-a)) never
    # enters SD: z2 never moves, and only the start step (e = 0) counts inside.
    lam1, alpha, theta, h = 5.0, 0.8, 0.5, 1e-3
    bound = lam1 ** (1 / (1 - alpha)) * (h / (1 - theta)) ** (alpha / (1 - alpha))
    slope = 10.0 * bound
    y = slope * h * np.arange(500)
    r = homodiff.differentiate(y, h, method="sihd2", lambda1=lam1, lambda2=5.0, alpha=alpha,
                               theta=theta)
    assert np.all(r.velocity == 0.0)
    assert r.diagnostics.inside_sd == 1
    assert r.diagnostics.share_sd == pytest.approx(1 / 500)
    assert r.diagnostics.share_sd2 <= r.diagnostics.share_sd
    # the same ramp with adequate gains is tracked and stays in SD
    ok = homodiff.differentiate(y, h, method="sihd2", lambda1=2e4, lambda2=1e4, alpha=alpha,
                                theta=theta)
    assert ok.diagnostics.share_sd > 0.9
    assert ok.velocity[-1] == pytest.approx(slope, rel=1e-6)


def test_diagnostics_values():
    y = signal(100, (2,), nan_at=(5, 6))
    for method in ALL:
        d = run(method, y, h=H).diagnostics
        assert np.all(d.steps == 98) and np.all(d.rejected == 2)
        assert np.all(d.saturated == 0)
        if homodiff.method_info(method)["has_projector"]:
            assert np.all((0 <= d.share_sd2) & (d.share_sd2 <= d.share_sd) & (d.share_sd <= 1))
            assert np.array_equal(d.share_sd, d.inside_sd / d.steps)
        else:
            assert np.all(np.isnan(d.share_sd)) and np.all(np.isnan(d.share_sd2))


def test_diagnostics_saturation_of_diverging_e2d():
    # explicit Euler with h*k1 far above 2 diverges: the core clamps and counts
    y = signal(400)
    r = homodiff.differentiate(y, 0.1, method="e2d", lambda1=1e3, lambda2=1e3, alpha=1.0)
    assert np.all(np.isfinite(r.velocity)) and np.all(np.isfinite(r.position))
    assert r.diagnostics.saturated > 0
    assert np.all(np.isfinite(r.state.z1)) and np.all(np.isfinite(r.state.z2))


def test_cascade_diagnostics_per_stage():
    y = signal(100, (3,))
    r = homodiff.cascade(y, H, stages=CASCADES["mixed3"])
    d = r.diagnostics
    assert d.share_sd.shape == (3, 3)
    assert np.all(np.isfinite(d.share_sd[0]))  # sidp has a projector
    assert np.all(np.isnan(d.share_sd[1:]))  # implicit, bd have none


# ---------------------------------------------------------------- cascades


def test_cascade_outputs_and_parabola():
    # two SIHD-2 stages with theta = 0 inside SD are exact backward
    # differences (docs/methods.md, facts worth a test): acceleration 2 on t^2
    h = 0.1
    t = h * np.arange(12)
    st = [dict(method="sihd2", lambda1=30.0, lambda2=300.0, alpha=0.9)] * 2
    r = homodiff.cascade(t ** 2, h, stages=st)
    # derivatives is one array (order + 1, *y.shape); the named outputs are views of it
    assert np.shares_memory(r.acceleration, r.derivatives) and np.array_equal(r.acceleration, r.derivatives[2])
    assert np.allclose(r.acceleration[3:], 2.0, rtol=0, atol=1e-9)
    assert np.allclose(r.velocity[3:], 2 * t[3:] - h, rtol=0, atol=1e-9)
    one = homodiff.cascade(t ** 2, h, stages=st[:1])
    assert one.acceleration is None and len(one.derivatives) == 2
    single = homodiff.differentiate(t ** 2, h, method="sihd2", lambda1=30.0, lambda2=300.0,
                                    alpha=0.9)
    assert same(one.velocity, single.velocity) and same(one.position, single.position)
    four = homodiff.cascade(t ** 2, h, stages=st * 2)
    assert len(four.derivatives) == 5


def test_cascade_stage_b_reads_stage_a_velocity():
    y = signal(200)
    st = CASCADES["sihd2x2"]
    r = homodiff.cascade(y, H, stages=st)
    a = homodiff.differentiate(y, H, method="sihd2", **GAINS["sihd2"])
    b = homodiff.differentiate(a.velocity, H, method="sihd2", **GAINS["sihd2"])
    assert same(r.velocity, a.velocity) and same(r.acceleration, b.velocity)


def test_cascade_stage_default_method_and_stageparams():
    y = signal(50)
    g = GAINS["sihd2"]
    a = homodiff.cascade(y, H, stages=[dict(g), dict(g)])
    b = homodiff.cascade(y, H, stages=[dict(method="sihd2", **g)] * 2)
    assert same(a.acceleration, b.acceleration)
    c = homodiff.cascade(y, H, stages=list(a.state.stages))
    assert same(c.acceleration, a.acceleration)


# ---------------------------------------------------------------- misc


def test_bd_refuses_gains():
    # issue 13: a parameter the method does not read is refused, not ignored
    y = signal(50)
    with pytest.raises(ValueError, match="method 'bd' does not read lambda1, alpha, theta"):
        homodiff.differentiate(y, H, method="bd", lambda1=-1.0, alpha=7.0, theta=3.0)


def test_theta_refused_by_methods_without_projector():
    y = signal(50)
    with pytest.raises(ValueError, match="method 'e2d' does not read theta"):
        homodiff.differentiate(y, H, method="e2d", theta=0.7, **GAINS["e2d"])


def test_method_name_case_insensitive():
    y = signal(50)
    assert same(homodiff.differentiate(y, H, method="SIHD2", **GAINS["sihd2"]).velocity,
                run("sihd2", y, h=H).velocity)


def test_threads_give_identical_results():
    # the block loop runs without the GIL; each call owns its C states
    y = signal(20000, (4,))
    ref = run("sihd2", y, h=H).velocity
    results = [None] * 4

    def work(i):
        results[i] = run("sihd2", y, h=H).velocity

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert all(same(r, ref) for r in results)


@pytest.mark.parametrize("name", list(CASCADES))
def test_streaming_cascade_with_dt_equals_batch_with_t(name):
    n = 150
    y = signal(n, (2,), nan_at=(30,))
    t = 3.0 + np.cumsum(np.random.default_rng(4).uniform(0.5, 1.5, n)) * H
    r = homodiff.cascade(y, t=t, stages=CASCADES[name])
    c = homodiff.Cascade(h=H, stages=CASCADES[name], channels=2)
    outs = [np.stack(c.update(y[:, k], dt=None if k == 0 else t[k] - t[k - 1]).derivatives)
            for k in range(n)]
    assert same(np.stack(outs, axis=-1), np.stack(r.derivatives))
    assert same(c.state.z2, r.state.z2) and same(c.state.gap, r.state.gap)


# --- per-call overhead (issue 6): the cached setups and packed states must not
# change what a call returns or raises

def test_repeated_parameters_validated_like_the_first_call():
    g = dict(GAINS["sihd2"], lambda1=1.0)
    y = signal(50)
    homodiff.differentiate(y, 1.0, method="sihd2", **g)  # caches this parameter set
    # equal values of other types (True == 1 == 1.0): errors as on a first call
    with pytest.raises(TypeError, match="lambda1 must be a real number"):
        homodiff.differentiate(y, 1.0, method="sihd2", **dict(g, lambda1=True))
    with pytest.raises(TypeError, match="h must be a real number"):
        homodiff.differentiate(y, True, method="sihd2", **g)
    with pytest.raises(TypeError, match="stages\\[0\\]: lambda1 must be a real number"):
        homodiff.cascade(y, 1.0, stages=[dict(g, method="sihd2", lambda1=True)])
    homodiff.cascade(y, 1.0, stages=[dict(g, method="sihd2")])
    with pytest.raises(TypeError, match="stages\\[0\\]: lambda1 must be a real number"):
        homodiff.cascade(y, 1.0, stages=[dict(g, method="sihd2", lambda1=True)])
    g = GAINS["sihd2"]
    # 1 == 1.0: an int gives the same stage as its float
    r_int = homodiff.differentiate(y, H, method="sihd2", **dict(g, lambda1=20000))
    r_flt = homodiff.differentiate(y, H, method="sihd2", **g)
    assert r_int.state.stages == r_flt.state.stages
    assert same(r_int.velocity, r_flt.velocity)


def test_negative_zero_theta_is_kept():
    # -0.0 == 0.0: a cached 0.0 must not stand in for -0.0 (they print differently)
    y = signal(20)

    def theta_of(theta):
        r = homodiff.differentiate(y, H, method="sihd2", **dict(GAINS["sihd2"], theta=theta))
        return r.state.stages[0].theta

    assert math.copysign(1.0, theta_of(0.0)) == 1.0
    assert math.copysign(1.0, theta_of(-0.0)) == -1.0
    assert math.copysign(1.0, theta_of(0.0)) == 1.0


def test_setup_cache_is_bounded():
    from homodiff import differentiators as d

    y = signal(4)
    for k in range(d._SETUP_CACHE_MAX + 10):
        homodiff.differentiate(y, H, method="sihd2", **dict(GAINS["sihd2"], lambda1=1.0 + k))
        assert len(d._SETUP_CACHE) <= d._SETUP_CACHE_MAX


@pytest.mark.parametrize("name", list(CASCADES))
def test_rebuilt_state_resumes_like_the_returned_one(name):
    # a State built field by field (no packed copy) resumes bitwise like result.state
    y = signal(300, (3,), nan_at=(40,))
    a = homodiff.cascade(y[:, :100], H, stages=CASCADES[name])
    fields = {f: getattr(a.state, f) for f in ("kind", "stages", "h", "channel_shape", "t_last",
                                               "z1", "z2", "eps", "gap", "started", "steps",
                                               "inside_sd", "inside_sd2", "rejected",
                                               "saturated")}
    rebuilt = homodiff.State(**fields)
    b1 = homodiff.cascade(y[:, 100:], H, stages=CASCADES[name], state=a.state)
    b2 = homodiff.cascade(y[:, 100:], H, stages=CASCADES[name], state=rebuilt)
    assert all(same(u, v) for u, v in zip(b1.derivatives, b2.derivatives))
    assert b1.state == b2.state
    one = homodiff.cascade(y, H, stages=CASCADES[name])
    assert b1.state == one.state
    # the fields stay read-only and C-contiguous, and pickling keeps only them
    for f in ("z1", "z2", "eps", "gap", "started", "steps", "inside_sd", "inside_sd2",
              "rejected", "saturated"):
        arr = getattr(b1.state, f)
        assert not arr.flags.writeable and arr.flags.c_contiguous
        with pytest.raises(ValueError):
            arr.flags.writeable = True
    assert pickle.loads(pickle.dumps(b1.state)) == b1.state


@pytest.mark.parametrize("channels", [(), (3,), (2, 2)])
def test_returned_state_fields_cannot_be_made_writeable(channels):
    # result.state is resumed from its packed copy: its fields must stay frozen
    st = run("sihd2", signal(30, channels), h=H).state
    for f in ("z1", "z2", "eps", "gap", "started", "steps", "inside_sd", "inside_sd2",
              "rejected", "saturated"):
        arr = getattr(st, f)
        assert arr.shape == channels and not arr.flags.writeable
        with pytest.raises(ValueError):
            arr.flags.writeable = True
