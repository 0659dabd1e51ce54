"""Streaming cascades mixing family stages of any order with the seeds'
methods (homodiff.Cascade over homodiff/family/streaming.py): sample by
sample they equal the batch cascade bit for bit (the same C steps), reset is
a fresh object, and states pass between batch and streaming."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import homodiff
from homodiff.family.cascade import CascadeState
from homodiff.family.streaming import MixedCascade

H = 1e-2
SIHD2 = dict(method="sihd2", lambda1=30.0, lambda2=300.0, alpha=0.9)
E2D = dict(method="e2d", lambda1=20.0, lambda2=100.0, alpha=0.8)

# Mixed-order and mixed-scheme stage lists: every family scheme appears, at
# orders 1 to 3, before and after the seeds' two-state methods.
STAGE_LISTS = [
    [dict(method="taylor", order=2, L=5.0), SIHD2],
    [SIHD2, dict(method="implicit", order=2, L=50.0)],
    [dict(method="euler", order=1, L=3.0), dict(method="sihd", order=3, L=80.0, theta=0.2),
     E2D],
    [dict(method="filtering", order=2, L=5.0, n_filter=1),
     dict(method="equivalent", order=1, r=20.0, alpha=0.8)],
    [dict(method="implicit", gains=[30.0, 100.0], alpha=0.9), SIHD2,
     dict(method="taylor", order=1, L=4.0)],
]


def _signal(n: int, seed: int = 0, shape: tuple[int, ...] = ()) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = H * np.arange(n)
    y = np.sin(2.0 * t) + 0.2 * t + 1e-4 * rng.standard_normal(shape + (n,))
    y[..., [7, 8, n // 2]] = np.nan  # rejected samples (a run of two, one alone)
    y[..., n // 3] = np.inf
    return y


def _stream(c, y: np.ndarray, dts=None) -> np.ndarray:
    """Feeds y sample by sample (samples last), returns (derivatives, ..., n)."""
    outs = []
    for k in range(y.shape[-1]):
        v = y[..., k]
        e = c.update(float(v) if v.ndim == 0 else v, None if dts is None or k == 0
                     else float(dts[k]))
        outs.append(np.array(e.derivatives))
    return np.stack(outs, axis=-1)


@pytest.mark.parametrize("stages", STAGE_LISTS)
def test_update_equals_the_batch_cascade_bitwise(stages):
    y = _signal(400)
    r = homodiff.cascade(y, H, stages=stages)
    c = homodiff.Cascade(H, stages=stages)
    assert isinstance(c, homodiff.Cascade) and isinstance(c, MixedCascade)
    z = _stream(c, y)
    assert z.shape == r.derivatives.shape == (c.order + 1, 400)
    assert np.array_equal(z, r.derivatives, equal_nan=True)
    assert c.state == r.state  # counters, estimates, filtering states of every stage


def test_channels_and_irregular_periods_equal_the_batch_cascade_bitwise():
    stages = STAGE_LISTS[2]
    y = _signal(300, seed=3, shape=(2, 3))
    t = np.cumsum(np.random.default_rng(4).uniform(0.5 * H, 1.5 * H, 300))
    r = homodiff.cascade(y, t=t, stages=stages)
    c = homodiff.Cascade(H, stages=stages, channels=(2, 3))
    est = c.update(y[..., 0])
    assert est.position.shape == (2, 3) and len(est.derivatives) == c.order + 1
    c.reset()
    z = _stream(c, y, np.diff(t, prepend=np.nan))
    assert z.shape == r.derivatives.shape == (c.order + 1, 2, 3, 300)
    assert np.array_equal(z, r.derivatives, equal_nan=True)


def test_states_pass_between_batch_and_streaming():
    stages = STAGE_LISTS[0]
    y = _signal(500, seed=5)
    full = homodiff.cascade(y, H, stages=stages).derivatives
    a = homodiff.cascade(y[:200], H, stages=stages)
    c = homodiff.Cascade(H, stages=stages, state=a.state)  # batch -> streaming
    z = _stream(c, y[200:350])
    assert np.array_equal(z, full[:, 200:350], equal_nan=True)
    b = homodiff.cascade(y[350:], H, stages=stages, state=c.state)  # streaming -> batch
    assert np.array_equal(b.derivatives, full[:, 350:], equal_nan=True)
    saved = pickle.loads(pickle.dumps(c.state))  # round trip through a pickle
    c2 = homodiff.Cascade(H, stages=stages)
    c2.state = saved
    assert c2.state == c.state
    assert np.array_equal(_stream(c2, y[350:]), full[:, 350:], equal_nan=True)


def test_reset_is_a_fresh_object():
    stages = STAGE_LISTS[3]
    y = _signal(200, seed=6)
    c = homodiff.Cascade(H, stages=stages)
    _stream(c, y)
    c.reset()
    fresh = homodiff.Cascade(H, stages=stages)
    assert c.state == fresh.state
    assert all(int(d.steps) == 0 and int(d.rejected) == 0 for d in c.diagnostics)
    assert np.array_equal(_stream(c, y), _stream(fresh, y), equal_nan=True)


def test_a_stage_rejected_by_stage_0_is_rejected_by_every_stage():
    c = homodiff.Cascade(H, stages=STAGE_LISTS[1])
    for v in (0.0, 0.01, np.nan, np.ma.masked_array([0.03], mask=[True])[0:1].reshape(())):
        c.update(v)
    assert [int(d.rejected) for d in c.diagnostics] == [2, 2]
    assert [int(d.steps) for d in c.diagnostics] == [2, 2]


def test_bad_input_names_itself_and_changes_nothing():
    stages = STAGE_LISTS[0]
    c = homodiff.Cascade(H, stages=stages, channels=2)
    c.update(np.array([1.0, 2.0]))
    before = c.state
    with pytest.raises(ValueError, match="shaped"):
        c.update(np.zeros(3))
    with pytest.raises(ValueError, match="dt must be"):
        c.update(np.zeros(2), dt=-1.0)
    with pytest.raises(TypeError, match="real numbers"):
        c.update(np.array(["a", "b"]))
    assert c.state == before
    other = homodiff.cascade(np.zeros((3, 5)), H, stages=stages).state  # 3 channels
    with pytest.raises(ValueError, match=r"state.stages\[0\]"):
        c.state = other
    assert c.state == before  # nothing half-loaded
    with pytest.raises(TypeError, match="CascadeState"):
        c.state = before.stages[0]
    with pytest.raises(ValueError, match="same 2 stages"):
        c.state = CascadeState(before.stages[:1])
    assert c.state == before


@pytest.mark.parametrize("stages, exc, msg", [
    ([dict(method="taylor", order=2), SIHD2], TypeError, r"stages\[0\].*exactly one of gains"),
    ([dict(method="taylor", order=2, L=1.0), dict(method="sihd2", alpha=0.9)], TypeError,
     r"stages\[1\].*lambda1"),
    ([dict(method="taylor", order=2, L=1.0), dict(SIHD2, n_filter=2)], ValueError,
     r"stages\[1\]: n_filter is read by the family"),
    ([dict(method="taylor", order=2, L=1.0), dict(SIHD2, bogus=1)], TypeError,
     r"stages\[1\]: unexpected parameter 'bogus'"),
    ([dict(method="taylor", order=2, L=1.0, h=0.1)], ValueError, "belong to the call"),
    ([dict(method="taylor", order=2, L=1.0)] * 9, ValueError, "1 to 8"),
])
def test_bad_stages_name_themselves(stages, exc, msg):
    with pytest.raises(exc, match=msg):
        homodiff.Cascade(H, stages=stages)


def test_seeds_only_stages_keep_the_c_cascade():
    c = homodiff.Cascade(H, stages=[SIHD2, SIHD2])
    assert type(c) is homodiff.Cascade
    m = homodiff.Cascade(H, stages=[dict(method="sihd", gains=[30.0, 300.0], alpha=0.9),
                                    SIHD2])
    y = _signal(300, seed=8)
    assert np.array_equal(_stream(c, y), _stream(m, y), equal_nan=True)  # sihd(1) = SIHD-2


def test_mixed_cascade_float32_streaming_equals_batch_bitwise():
    """dtype=float32: every stage runs the core's float flavour, sample by
    sample as in the batch cascade (bitwise)."""
    y = np.sin(np.arange(400) * 1e-2).astype(np.float32)
    st = [dict(method="taylor", order=2, L=5.0),
          dict(method="sihd2", lambda1=30.0, lambda2=300.0, alpha=0.9)]
    b = homodiff.cascade(y, 1e-2, stages=st, dtype=np.float32)
    c = homodiff.Cascade(h=1e-2, stages=st, dtype=np.float32)
    s = np.array([c.update(v).velocity for v in y], dtype=np.float64)
    assert b.velocity.dtype == np.float32
    assert np.array_equal(s.astype(np.float32), b.velocity)
    assert np.array_equal(s, b.velocity.astype(np.float64))  # nothing rounded twice
