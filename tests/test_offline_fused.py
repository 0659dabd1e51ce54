"""The offline backward pass fused with the combination in the core
(homodiff.offline.TwoPass._fused_backward, core/src/offline.c): bitwise the
generic path's estimates and health for every kind of method, taken only
where it applies, in place over the forward outputs."""

import numpy as np
import pytest

import homodiff as hd
from homodiff import _core, offline

H = 1e-3
N = 3000
RNG = np.random.default_rng(7)
Y = np.sin(2 * np.pi * 0.7 * np.arange(N) * H) + 1e-3 * RNG.standard_normal(N)

SEEDS = {m: dict(method=m, lambda1=40.0, lambda2=400.0, alpha=0.9)
         for m in ("e2d", "implicit", "sides", "sidl")}
SEEDS.update({m: dict(method=m, lambda1=40.0, lambda2=400.0, alpha=0.9, theta=0.5)
              for m in ("sidp", "sidmp", "sihd1", "sihd2")})
SEEDS["bd"] = dict(method="bd")
FAMILY = {f"{m} n={n}": dict(method=m, order=n, omega=20.0, amplitude=1.0)
          for m in ("euler", "taylor", "implicit") for n in (2, 3)}
FAMILY["sihd n=2"] = dict(method="sihd", order=2, omega=20.0, amplitude=1.0, theta=0.5)
FAMILY["filtering n=2"] = dict(method="filtering", order=2, omega=20.0, amplitude=1.0,
                               n_filter=1)
FAMILY["equivalent n=2"] = dict(method="equivalent", order=2, omega=20.0, amplitude=1.0)
FAMILY["taylor n=7"] = dict(method="taylor", order=7, omega=5.0, amplitude=1.0)
CASES = {**SEEDS, **FAMILY}
CASCADE = [dict(method="sihd2", lambda1=40.0, lambda2=400.0, alpha=0.9, theta=0.5),
           dict(method="implicit", lambda1=40.0, lambda2=400.0, alpha=0.95)]


def _bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def _generic(fn, kw, y2, t=None, chunk=None, channels=()):
    """The generic path: TwoPass with eager health (never fused); channels:
    the API call's channel shape (that of its health fields)."""
    n = y2.shape[1]
    step = offline.stepper(fn, None if t is not None else H, kw, channels)
    store = offline.ArrayStore(None, y2.shape[0], n)
    eng = offline.TwoPass(step, offline.ArraySource(y2, t), store, chunk or n)
    eng.run()
    assert not eng.fused
    return store.a, offline.offline_health(eng)


def _same_health(diag, health):
    for k in offline.HEALTH_FIELDS:
        a, b = np.asarray(getattr(diag, k)), np.asarray(health[k])
        assert a.shape == b.shape, k
        assert np.array_equal(a, b, equal_nan=True), k
        if a.dtype.kind == "f":
            assert np.array_equal(_bits(np.nan_to_num(a)), _bits(np.nan_to_num(b))), k


#: The kinds of one constant map per sample, which the fused pass takes
#: (the adaptive kind mixes per sample: the generic path, below).
CONSTANT_KINDS = [k for k in offline.COMBINATIONS if k != "adaptive"]


@pytest.mark.parametrize("combination", CONSTANT_KINDS + ["adaptive"])
@pytest.mark.parametrize("name", sorted(CASES))
def test_fused_equals_generic_bitwise(name, combination):
    kw = CASES[name]
    with offline.combining(combination):
        res = hd.differentiate(Y, H, causal=False, **kw)
        chain = kw["method"] in offline.CHAIN_SCHEMES and "order" in kw
        assert res.__dict__["_engine"].fused == (combination != "adaptive" or not chain)
        d, health = _generic(hd.differentiate, kw, Y[None, :].copy())
    got = np.asarray(res.derivatives)
    # (the adaptive kind's passes give one row more, not an output)
    assert np.array_equal(_bits(got), _bits(d[:got.shape[0], 0]))
    _same_health(res.diagnostics, health)


def test_fused_cascade_and_channels():
    """A seeds' cascade, and several channels along axis 0 of a 2-D record."""
    res = hd.cascade(Y, H, stages=CASCADE, causal=False)
    assert res.__dict__["_engine"].fused
    d, health = _generic(hd.cascade, {"stages": CASCADE}, Y[None, :].copy())
    assert np.array_equal(_bits(np.stack(res.derivatives)), _bits(d[:, 0]))
    _same_health(res.diagnostics, health)
    y3 = np.stack([Y, 2 * Y[::-1], Y ** 2], axis=1)  # (N, 3): samples along axis 0
    for kw in (CASES["sihd2"], CASES["taylor n=3"]):
        res = hd.differentiate(y3, H, axis=0, causal=False, **kw)
        assert res.__dict__["_engine"].fused
        d, health = _generic(hd.differentiate, kw, np.ascontiguousarray(y3.T), channels=(3,))
        got = np.moveaxis(np.stack(res.derivatives), 1, -1)  # (K, 3, N)
        assert np.array_equal(_bits(got), _bits(d))
        _same_health(res.diagnostics, health)


def test_generic_path_where_fused_does_not_apply():
    """NaN samples, irregular timestamps, a short record and a combination
    kind that is not one constant map take the generic path (the estimates
    are the chunked generic run's, which tests/test_offline.py checks)."""
    y = Y.copy()
    y[[0, 400, N - 1]] = np.nan
    kw = CASES["taylor n=2"]
    res = hd.differentiate(y, H, causal=False, **kw)
    assert not res.__dict__["_engine"].fused
    t = np.cumsum(H * (1 + 0.3 * RNG.uniform(-1, 1, N)))
    assert not hd.differentiate(Y, t=t, causal=False, **kw).__dict__["_engine"].fused
    assert not hd.differentiate(Y[:1], H, causal=False, **kw).__dict__["_engine"].fused


class _OtherKind:
    """A combination kind the fused pass does not know (no
    ``constant_matrices``, as a per-sample kind would be): otherwise the
    Fraser-Potter one it wraps."""

    def __init__(self, inner):
        self.inner = inner

    def __getattr__(self, name):
        if name == "constant_matrices":
            raise AttributeError(name)
        return getattr(self.inner, name)

    def for_record(self, t):
        return _OtherKind(self.inner.for_record(t))

    def __call__(self, *args, **kwargs):
        return self.inner(*args, **kwargs)


def test_unknown_kind_takes_the_generic_path():
    kw = CASES["taylor n=2"]
    step = offline.stepper(hd.differentiate, H, kw)
    ref = offline.ArrayStore(None, 1, N)
    eng = offline.TwoPass(step, offline.ArraySource(Y[None, :].copy(), None), ref, N,
                          lazy_health=True)
    eng.run()
    assert eng.fused
    step.combination = _OtherKind(step.combination)
    store = offline.ArrayStore(None, 1, N)
    eng = offline.TwoPass(step, offline.ArraySource(Y[None, :].copy(), None), store, N,
                          lazy_health=True)
    eng.run()
    assert not eng.fused
    assert np.array_equal(_bits(store.a), _bits(ref.a))


def test_fused_pass_is_in_place():
    """The combination is written over the forward pass's own output array,
    and the record is stepped through ``step`` once (forwards): the backward
    pass runs in the core, with no backward outputs."""
    kw = CASES["sihd2"]
    inner = offline.stepper(hd.differentiate, H, kw)
    seen = []

    def step(y, t, state):
        d, st = inner(y, t, state)
        seen.append((y.shape[1], d))
        return d, st
    step.h, step.last, step.combination = inner.h, inner.last, inner.combination
    store = offline.ArrayStore(None, 1, N)
    eng = offline.TwoPass(step, offline.ArraySource(Y[None, :].copy(), None), store, N,
                          lazy_health=True)
    eng.run()
    assert eng.fused
    record = [d for m, d in seen if m == N]
    assert len(record) == 1 and store.a is record[0]
    want = hd.differentiate(Y, H, causal=False, **kw)
    assert np.array_equal(_bits(store.a[:, 0]), _bits(np.stack(want.derivatives)))
    # the lazy health runs the record passes again: both, once each
    seen.clear()
    offline.offline_health(eng)
    assert [m for m, _ in seen].count(N) == 2


def test_binding_checks_shapes():
    bank = _core.new_diff_bank(8, H, 40.0, 400.0, 1.0, 0.9, 0.5, 1)
    y = np.ascontiguousarray(Y[None, :100])
    fwd = np.zeros((2, 1, 100))
    eye = np.eye(2)
    with pytest.raises(ValueError, match="mf and mb"):
        bank.offline_backward(y, np.eye(3), eye, fwd)
    with pytest.raises(ValueError, match="out must be shaped"):
        bank.offline_backward(y, eye, eye, np.zeros((2, 1, 99)))
    from homodiff.family import params as FP
    row = FP.resolve("taylor", order=2, omega=20.0, amplitude=1.0).row(H)
    fb = _core.new_family_bank(row[None, :])
    with pytest.raises(ValueError, match="mf and mb"):
        fb.offline_backward(y, eye, eye, np.zeros((3, 1, 100)))
    with pytest.raises(ValueError, match="out: shape"):
        fb.offline_backward(y, np.eye(3), np.eye(3), fwd)
