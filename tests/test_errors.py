"""Bad input: every error names the parameter (and its allowed range), and
nothing is changed (issue 3). Ranges are the C core's (homodiff.h)."""

import math
import re

import numpy as np
import pytest

import homodiff  # plain import: a missing extension fails collection (not a skip)

H = 1e-3
G = dict(lambda1=2e4, lambda2=1e4, alpha=0.81)
GAIN_METHODS = ["e2d", "implicit", "sides", "sidl", "sidp", "sidmp", "sihd1", "sihd2"]
THETA_METHODS = ["sidp", "sidmp", "sihd1", "sihd2"]
CLASSES = {"bd": "BD", "e2d": "E2D", "implicit": "Implicit", "sides": "SIDES", "sidl": "SIDL",
           "sidp": "SIDP", "sidmp": "SIDMP", "sihd1": "SIHD1", "sihd2": "SIHD2"}

RANGES = {"h": "(0, inf)", "lambda1": "(0, inf)", "lambda2": "(0, inf)", "mu": "(0, inf)",
          "alpha": "[0.5, 1]", "theta": "[0, 1)"}
BAD = {
    "h": [0.0, -1e-3, math.nan, math.inf, -math.inf],
    "lambda1": [0.0, -1.0, math.nan, math.inf],
    "lambda2": [0.0, -2.0, math.nan, math.inf],
    "mu": [0.0, -1.0, math.nan, math.inf],
    "alpha": [0.4999, 1.0001, -1.0, math.nan, math.inf],
    "theta": [-1e-9, 1.0, 2.0, math.nan, math.inf],
}
# values at the edges of the ranges, all valid
EDGES = {"alpha": [0.5, 1.0], "theta": [0.0, 0.999999], "lambda1": [1e-300, 1e300],
         "mu": [1e-10, 1e10], "h": [1e-12, 1e6]}


def message_for(name, value):
    return re.escape(f"{name} must be in {RANGES[name]}, got {value!r}")


def kwargs(method, **over):
    kw = {} if method == "bd" else dict(G)
    if method in THETA_METHODS:
        kw["theta"] = 0.5
    kw.update(over)
    return kw


y = np.sin(np.arange(100) * 0.01)


# ---------------------------------------------------------------- parameters


def _reads(method, name):
    return name == "h" or (method != "bd" and (name != "theta" or method in THETA_METHODS))


@pytest.mark.parametrize("method,name", [(m, p) for m in CLASSES for p in BAD if _reads(m, p)])
def test_every_parameter_out_of_range_names_itself(method, name):
    for value in BAD[name]:
        h = value if name == "h" else H
        over = {} if name == "h" else {name: value}
        with pytest.raises(ValueError, match=message_for(name, value)):
            homodiff.differentiate(y, h, method=method, **kwargs(method, **over))
        cls = getattr(homodiff, CLASSES[method])
        with pytest.raises(ValueError, match=message_for(name, value)):
            cls(h=h, **kwargs(method, **over))
        stage = dict(method=method, **kwargs(method, **over))
        good = dict(method="sihd2", **G)
        if name != "h":
            with pytest.raises(ValueError, match=r"stages\[1\]: " + message_for(name, value)):
                homodiff.cascade(y, H, stages=[good, stage])
            with pytest.raises(ValueError, match=r"stages\[0\]: " + message_for(name, value)):
                homodiff.Cascade(h=H, stages=[stage])
        else:
            with pytest.raises(ValueError, match=message_for("h", value)):
                homodiff.cascade(y, h, stages=[good, stage])


@pytest.mark.parametrize("name", list(EDGES))
def test_range_edges_are_accepted(name):
    for value in EDGES[name]:
        h = value if name == "h" else H
        over = {} if name == "h" else {name: value}
        r = homodiff.differentiate(y, h, method="sihd2", **kwargs("sihd2", **over))
        assert np.all(np.isfinite(r.velocity))


def test_unused_parameters_are_refused_by_name():
    # issue 13 (was: ignored, unchecked): bd reads no gain, the methods
    # without projector no theta; the refusal names them (tests/test_api_safety.py)
    with pytest.raises(ValueError, match="does not read lambda1, lambda2, alpha, mu, theta"):
        homodiff.differentiate(y, H, method="bd", lambda1=-1.0, lambda2=0.0, alpha=9.0,
                               mu=-3.0, theta=5.0)
    with pytest.raises(ValueError, match="method 'e2d' does not read theta"):
        homodiff.differentiate(y, H, method="e2d", theta=5.0, **G)
    homodiff.E2D(h=H, **G)  # no theta: fine


@pytest.mark.parametrize("method", GAIN_METHODS)
def test_missing_gains_name_the_keyword(method):
    for missing in ["lambda1", "lambda2", "alpha"]:
        kw = {k: v for k, v in G.items() if k != missing}
        with pytest.raises(TypeError, match=f"'{missing}'.*'{method}'"):
            homodiff.differentiate(y, H, method=method, **kw)
        with pytest.raises(TypeError, match=missing):
            getattr(homodiff, CLASSES[method])(h=H, **kw)
        with pytest.raises(TypeError, match=rf"stages\[0\]: '{missing}'"):
            homodiff.cascade(y, H, stages=[dict(method=method, **kw)])


def test_non_real_parameters():
    with pytest.raises(TypeError, match="alpha must be a real number"):
        homodiff.differentiate(y, H, lambda1=1.0, lambda2=1.0, alpha="0.8")
    with pytest.raises(TypeError, match="lambda1 must be a real number"):
        homodiff.differentiate(y, H, lambda1=[1.0], lambda2=1.0, alpha=0.8)
    with pytest.raises(TypeError, match="h must be a real number"):
        homodiff.differentiate(y, "0.001", method="bd")
    with pytest.raises(TypeError, match="mu must be a real number"):
        homodiff.differentiate(y, H, mu=True, **G)
    # numpy scalars and 0-d arrays are fine
    homodiff.differentiate(y, np.float32(H), lambda1=np.int64(5), lambda2=np.array(3.0),
                           alpha=0.8)


def test_bad_method():
    with pytest.raises(ValueError, match="method must be one of bd, e2d, .*sihd2; got 'foo'"):
        homodiff.differentiate(y, H, method="foo")
    with pytest.raises(TypeError, match="method must be a string"):
        homodiff.differentiate(y, H, method=3)
    with pytest.raises(ValueError, match=r"stages\[0\]: method must be one of"):
        homodiff.cascade(y, H, stages=[dict(method="sihd3", **G)])
    with pytest.raises(ValueError, match="method must be one of"):
        homodiff.method_info("nope")


def test_bad_stages():
    g = dict(method="sihd2", **G)
    with pytest.raises(ValueError, match=r"stages must have 1 to 4 stages, got 0"):
        homodiff.cascade(y, H, stages=[])
    with pytest.raises(ValueError, match=r"stages must have 1 to 4 stages, got 5"):
        homodiff.cascade(y, H, stages=[g] * 5)
    with pytest.raises(TypeError, match="stages must be a list"):
        homodiff.cascade(y, H, stages=g)
    with pytest.raises(TypeError, match=r"stages\[1\]: each stage must be a dict"):
        homodiff.cascade(y, H, stages=[g, "sihd2"])
    with pytest.raises(ValueError, match=r"stages\[0\]: unknown key\(s\) \['h'\]"):
        homodiff.cascade(y, H, stages=[dict(g, h=H)])
    with pytest.raises(TypeError, match="stages"):
        homodiff.cascade(y, H)  # stages is required


# ---------------------------------------------------------------- time


def test_h_and_t_exactly_one():
    with pytest.raises(TypeError, match="needs the sampling period h or the timestamps t"):
        homodiff.differentiate(y, method="bd")
    with pytest.raises(TypeError, match="either h or t, not both"):
        homodiff.differentiate(y, H, t=np.arange(100) * H, method="bd")
    with pytest.raises(TypeError, match="either h or t"):
        homodiff.cascade(y, H, t=np.arange(100) * H, stages=[dict(method="bd")])


def test_bad_timestamps_name_t_and_index():
    t = np.arange(100) * H
    t_dup = t.copy()
    t_dup[37] = t_dup[36]
    with pytest.raises(ValueError, match=r"t must be strictly increasing: t\[37\].*first bad index 37"):
        homodiff.differentiate(y, t=t_dup, method="bd")
    t_back = t.copy()
    t_back[60] = 0.0
    with pytest.raises(ValueError, match=r"first bad index 60"):
        homodiff.differentiate(y, t=t_back, method="bd")
    t_nan = t.copy()
    t_nan[5] = np.nan
    with pytest.raises(ValueError, match=r"t must be finite: t\[5\] = nan"):
        homodiff.differentiate(y, t=t_nan, method="bd")
    with pytest.raises(ValueError, match=r"t must be shaped \(100,\).*got shape \(99,\)"):
        homodiff.differentiate(y, t=t[:99], method="bd")
    with pytest.raises(ValueError, match=r"t must be shaped"):
        homodiff.differentiate(np.ones((2, 100)), t=np.ones((2, 100)), method="bd")
    with pytest.raises(TypeError, match="t must hold real numbers"):
        homodiff.differentiate(y, t=t.astype(complex), method="bd")


def test_timestamps_must_continue_after_state():
    t = np.arange(100) * H
    a = homodiff.differentiate(y[:50], t=t[:50], **G)
    with pytest.raises(ValueError, match=r"t\[0\] = .* not after the state's last timestamp"):
        homodiff.differentiate(y[50:], t=t[49:99], state=a.state, **G)
    homodiff.differentiate(y[50:], t=t[50:], state=a.state, **G)


def test_streaming_bad_dt_changes_nothing():
    d = homodiff.SIHD2(h=H, **G)
    for v in y[:10]:
        d.update(v)
    before = d.state
    for dt in [0.0, -H, math.nan, math.inf]:
        with pytest.raises(ValueError, match=re.escape(f"dt must be in (0, inf), got {dt!r}")):
            d.update(1.0, dt=dt)
    with pytest.raises(TypeError, match="dt must be a real number"):
        d.update(1.0, dt="1")
    assert d.state == before


# ---------------------------------------------------------------- shapes, dtypes


def test_bad_signals():
    with pytest.raises(TypeError, match="complex128"):
        homodiff.differentiate(y + 1j, H, method="bd")
    with pytest.raises(TypeError, match="y must hold real numbers"):
        homodiff.differentiate(np.array(["a", "b"]), H, method="bd")
    with pytest.raises(TypeError, match="y must hold real numbers"):
        homodiff.differentiate([1.0, None], H, method="bd")
    with pytest.raises(TypeError, match="bool"):
        homodiff.differentiate(np.array([True, False]), H, method="bd")
    with pytest.raises(ValueError, match="at least one dimension"):
        homodiff.differentiate(3.0, H, method="bd")
    with pytest.raises(ValueError, match="axis 2 is out of bounds"):
        homodiff.differentiate(np.ones((2, 3)), H, method="bd", axis=2)
    with pytest.raises(TypeError, match="axis must be an integer"):
        homodiff.differentiate(y, H, method="bd", axis=0.5)


def test_streaming_bad_samples_change_nothing():
    d = homodiff.SIHD2(h=H, channels=3, **G)
    d.update(np.ones(3))
    before = d.state
    with pytest.raises(ValueError, match=r"y must be shaped \(3,\) \(channels\), got \(2,\)"):
        d.update(np.ones(2))
    with pytest.raises(ValueError, match=r"got \(\)"):
        d.update(1.0)
    with pytest.raises(TypeError, match="y must hold real numbers"):
        d.update(np.array(["a", "b", "c"]))
    assert d.state == before
    s = homodiff.SIHD2(h=H, **G)
    with pytest.raises(ValueError, match=r"y must be a scalar \(channels=None\), got shape \(2,\)"):
        s.update(np.ones(2))
    with pytest.raises(TypeError, match="y must be a real number"):
        s.update("1.0")
    with pytest.raises(TypeError, match="y must be a real number"):
        s.update([1.0])
    assert s.state.steps == 0


_FAMILY = dict(method="euler", order=2, omega=10.0, amplitude=1.0)


@pytest.mark.parametrize("make", [lambda **kw: homodiff.SIHD2(h=H, **G, **kw),
                                  lambda **kw: homodiff.Differentiator(h=H, **_FAMILY, **kw)],
                         ids=["seeds", "family"])
def test_bad_channels(make):
    # one rule for the seeds' and the family's streaming classes: a
    # non-integer count is refused, never truncated (2.5 used to give 2)
    with pytest.raises(ValueError, match="channels must be positive"):
        make(channels=0)
    with pytest.raises(ValueError, match="channels must be positive"):
        make(channels=(2, 0))
    for bad in (2.0, 2.5, True, "2", (2, 1.5)):
        with pytest.raises(TypeError, match="channels must be None, an int or a tuple"):
            make(channels=bad)
    out = make(channels=[2, 3]).update(np.ones((2, 3)))
    velocity = out[1] if isinstance(out, np.ndarray) else out.velocity  # family: z_0 ... z_n
    assert np.shape(velocity) == (2, 3)


@pytest.mark.parametrize("bad, exc", [(0.0, ValueError), (-1e-3, ValueError),
                                      (math.nan, ValueError), (math.inf, ValueError),
                                      ("1e-3", TypeError), (True, TypeError)])
def test_family_streaming_bad_h(bad, exc):
    with pytest.raises(exc, match="h must be"):
        homodiff.Differentiator(h=bad, **_FAMILY)


# ---------------------------------------------------------------- states


def test_state_from_another_method_or_shape():
    a = homodiff.differentiate(y, H, method="sihd2", **G)
    with pytest.raises(ValueError, match="state was made with .*sihd2.*this call uses .*sihd1"):
        homodiff.differentiate(y, H, method="sihd1", state=a.state, **G)
    with pytest.raises(ValueError, match="state was made with .*0.81.*0.8"):
        homodiff.differentiate(y, H, method="sihd2", state=a.state, **dict(G, alpha=0.8))
    with pytest.raises(ValueError, match=r"state has channels shaped \(\), the input has "
                                         r"channels shaped \(2,\)"):
        homodiff.differentiate(np.ones((2, 10)), H, state=a.state, **G)
    with pytest.raises(ValueError, match="state is a differentiator state, this call needs a cascade"):
        homodiff.cascade(y, H, stages=[dict(method="sihd2", **G)], state=a.state)
    c = homodiff.cascade(y, H, stages=[dict(method="sihd2", **G)] * 2)
    with pytest.raises(ValueError, match="state is a cascade state"):
        homodiff.differentiate(y, H, state=c.state, **G)
    with pytest.raises(TypeError, match="state must be a homodiff State"):
        homodiff.differentiate(y, H, state={"z1": 0.0}, **G)
    with pytest.raises(TypeError, match="state must be a homodiff State"):
        homodiff.differentiate(y, t=np.arange(100.0), state=[1, 2], **G)
    d = homodiff.SIHD1(h=H, **G)
    with pytest.raises(ValueError, match="state was made with"):
        d.state = a.state
    with pytest.raises(ValueError, match="state was made with"):
        homodiff.SIHD1(h=H, state=a.state, **G)


def test_corrupt_state_rejected_and_streaming_unchanged():
    a = homodiff.differentiate(y, H, **G)
    st = a.state
    fields = {f: getattr(st, f) for f in ("z1", "z2", "eps", "gap", "started", "steps",
                                          "inside_sd", "inside_sd2", "rejected", "saturated")}
    d = homodiff.SIHD2(h=H, state=st, **G)
    before = d.state
    for name, bad in [("z1", np.inf), ("z2", np.nan), ("eps", -np.inf), ("gap", -1.0),
                      ("gap", np.nan)]:
        f = dict(fields, **{name: np.array(bad)})
        broken = homodiff.State(kind=st.kind, stages=st.stages, h=st.h,
                                channel_shape=st.channel_shape, t_last=st.t_last, **f)
        with pytest.raises(ValueError, match=f"state: {name} must be finite"):
            d.state = broken
        with pytest.raises(ValueError, match=f"state: {name} must be finite"):
            homodiff.differentiate(y, H, state=broken, **G)
        assert d.state == before
    with pytest.raises(ValueError, match=r"state field z1 must be shaped \(\), got \(2,\)"):
        homodiff.State(kind=st.kind, stages=st.stages, h=st.h, channel_shape=(),
                       **dict(fields, z1=np.zeros(2)))
    with pytest.raises(ValueError, match="state h must be in"):
        homodiff.State(kind=st.kind, stages=st.stages, h=-1.0, channel_shape=(), **fields)
    with pytest.raises(ValueError, match="kind must be"):
        homodiff.State(kind="other", stages=st.stages, h=H, channel_shape=(), **fields)


def test_hand_made_state_starts_from_given_estimate():
    # a not-started template with z1, z2 set and started=True: the estimate
    # the next sample corrects (set_state semantics of homodiff.h)
    a = homodiff.differentiate(y[:0], H, method="bd")
    st = a.state
    f = {k: getattr(st, k) for k in ("eps", "gap", "steps", "inside_sd", "inside_sd2",
                                     "rejected", "saturated")}
    s = homodiff.State(kind=st.kind, stages=st.stages, h=H, channel_shape=(), z1=1.0, z2=0.0,
                       started=True, **f)
    r = homodiff.differentiate(np.array([1.5]), H, method="bd", state=s)
    assert r.velocity[0] == pytest.approx(0.5 / H, rel=1e-14)


# ---------------------------------------------------------------- bad samples


@pytest.mark.parametrize("method", list(CLASSES))
def test_nan_samples_counted_state_finite(method):
    yy = np.sin(np.arange(300) * 0.01)
    bad = [0, 1, 50, 51, 52, 299]
    yy[bad] = np.nan
    yy[100] = np.inf
    yy[101] = -np.inf
    kw = kwargs(method)
    r = homodiff.differentiate(yy, H, method=method, **kw)
    d = r.diagnostics
    assert d.rejected == len(bad) + 2 and d.steps == 300 - len(bad) - 2
    assert np.all(np.isnan(r.velocity[:2]))  # no estimate before the first accepted sample
    assert np.all(np.isfinite(r.velocity[2:])) and np.all(np.isfinite(r.position[2:]))
    assert np.isfinite(r.state.z1) and np.isfinite(r.state.z2) and np.isfinite(r.state.eps)
    # a rejected sample outputs the prediction and leaves the velocity alone
    assert r.velocity[50] == r.velocity[49] == r.velocity[52]
    assert r.position[51] == pytest.approx(r.position[49] + 2 * H * r.velocity[49], rel=1e-12)


def test_all_nan_input_never_starts():
    r = homodiff.differentiate(np.full((2, 20), np.nan), H, **G)
    assert np.all(np.isnan(r.velocity)) and not np.any(r.state.started)
    assert np.all(r.diagnostics.rejected == 20) and np.all(r.diagnostics.steps == 0)
    assert np.all(np.isnan(r.diagnostics.share_sd))


def test_huge_samples_stay_finite():
    yy = np.array([0.0, 1e308, -1e308, 1e308, 0.0, 1e-308, 5e-324])
    for method in CLASSES:
        r = homodiff.differentiate(yy, H, method=method, **kwargs(method))
        assert np.all(np.isfinite(r.velocity)), method
        assert np.all(np.isfinite(r.position)), method
