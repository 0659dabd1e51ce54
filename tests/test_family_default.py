"""The family methods without gains take the package's one default (issue 11):
``differentiate(y, h, method=..., order=n)`` tunes on the data exactly as
``homodiff.tune(y, h, method=..., order=n)`` does, a previous chunk's state
carries the tuned parameters, and the offline mode tunes offline estimates."""

import numpy as np
import pytest

import homodiff as hd

H = 1e-3


def _signal(n=3000, seed=0):
    t = np.arange(n) * H
    return np.sin(2 * t) + 1e-4 * np.random.default_rng(seed).standard_normal(n)


@pytest.mark.parametrize("method, order", [("sihd", 2), ("taylor", 1), ("euler", 2),
                                           ("implicit", 3), ("filtering", 2),
                                           ("equivalent", 2)])
def test_no_gains_equals_the_tuned_parameters(method, order):
    y = _signal()
    r = hd.differentiate(y, H, method=method, order=order)
    tuned = hd.tune(y, H, method=method, order=order)
    assert r.tuning.params == tuned.params
    again = hd.differentiate(y, H, **tuned.params)
    assert np.array_equal(r.velocity, again.velocity)


@pytest.mark.parametrize("method", ["sihd", "equivalent"])
def test_a_chunk_continues_with_the_state_parameters(method):
    y = _signal()
    a = hd.differentiate(y[:1000], H, method=method, order=2)
    b = hd.differentiate(y[1000:], H, method=method, order=2, state=a.state)
    assert getattr(b, "tuning", None) is None  # no second tuning on the second chunk
    w = hd.differentiate(y[:1000], H, **a.tuning.params)
    w2 = hd.differentiate(y[1000:], H, **a.tuning.params, state=w.state)
    assert np.array_equal(b.velocity, w2.velocity)


def test_pinned_parameters_are_kept():
    y = _signal()
    r = hd.differentiate(y, H, method="sihd", order=2, theta=0.5)
    assert r.tuning.params["theta"] == 0.5


def test_offline_mode_tunes_offline_estimates():
    y = _signal()
    r = hd.differentiate(y, H, method="sihd", order=2, causal=False)
    assert r.tuning.info["causal"] is False
    assert np.array_equal(r.velocity,
                          hd.differentiate(y, H, **r.tuning.params, causal=False).velocity)


def test_a_cascade_stage_without_gains_is_refused():
    """A stage reads the previous stage's output, not the data: no default."""
    y = _signal()
    with pytest.raises(TypeError, match=r"stages\[0\].*needs its gains"):
        hd.cascade(y, H, stages=[dict(method="sihd", order=2), dict(method="taylor", order=1,
                                                                     L=5.0)])
