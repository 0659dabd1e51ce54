"""Caller-owned outputs: ``out=`` of homodiff.differentiate and homodiff.cascade
(issue 6, Python speed). The results written into ``out`` must be bitwise
those of the allocating call, for every method, layout, chunking and
timestamps; a bad ``out`` must raise ValueError/TypeError naming ``out``
before anything runs, leaving every array (and the state) untouched."""

import numpy as np
import pytest

import homodiff  # plain import: a missing extension fails collection (not a skip)

from api_common import GAINS, H, same, signal  # noqa: E402  (tests/api_common.py)

ALL = list(GAINS)
STAGES = [dict(method="sihd2", **GAINS["sihd2"]), dict(method="sidp", **GAINS["sidp"]),
          dict(method="bd")]
# A value the kernel never produces on these signals: shows what was written.
SENTINEL = -12345.678


def bufs(shape, k=2):
    return tuple(np.full(shape, SENTINEL) for _ in range(k))


def check_result(res, ref, outs):
    assert len(res.derivatives) == len(outs)
    for got, o, want in zip(res.derivatives, outs, ref.derivatives):
        assert got is o
        assert same(o, want)
    assert res.position is outs[0] and res.velocity is outs[1]
    if len(outs) > 2:
        assert res.acceleration is outs[2]
    assert res.state == ref.state


# ---------------------------------------------------------------- equality


@pytest.mark.parametrize("method", ALL)
@pytest.mark.parametrize("channels", [(), (3,), (2, 3)])
def test_out_bitwise_equal_to_allocating_call(method, channels):
    y = signal(channels=channels, nan_at=(7, 100))
    ref = homodiff.differentiate(y, H, method=method, **GAINS[method])
    outs = bufs(y.shape)
    res = homodiff.differentiate(y, H, method=method, **GAINS[method], out=outs)
    check_result(res, ref, outs)


@pytest.mark.parametrize("method", ALL)
def test_out_with_timestamps(method):
    y = signal(channels=(2,))
    t = 5.0 + 1e-3 * np.cumsum(np.random.default_rng(1).uniform(0.5, 1.5, y.shape[-1]))
    ref = homodiff.differentiate(y, t=t, method=method, **GAINS[method])
    outs = bufs(y.shape)
    res = homodiff.differentiate(y, t=t, method=method, **GAINS[method], out=outs)
    check_result(res, ref, outs)


@pytest.mark.parametrize("method", ALL)
@pytest.mark.parametrize("timestamps", [False, True])
def test_out_chunked_with_state_equals_one_pass(method, timestamps):
    """Blocks written into the same two reused buffers, state carried over."""
    y = signal(n=600, channels=(3,))
    t = H * np.arange(600) if timestamps else None
    kw = dict(t=t) if timestamps else dict(h=H)
    ref = homodiff.differentiate(y, **kw, method=method, **GAINS[method])
    step = 150
    z1, z2 = np.empty((3, step)), np.empty((3, step))
    st = None
    for a in range(0, 600, step):
        ck = dict(t=t[a:a + step]) if timestamps else dict(h=H)
        res = homodiff.differentiate(y[:, a:a + step], **ck, method=method, **GAINS[method],
                                     state=st, out=(z1, z2))
        assert res.velocity is z2
        assert same(z1, ref.position[:, a:a + step])
        assert same(z2, ref.velocity[:, a:a + step])
        st = res.state
    assert st == ref.state


@pytest.mark.parametrize("method", ["bd", "sihd2", "sidl"])
@pytest.mark.parametrize("axis", [0, 1, -2])
def test_out_axis_not_last(method, axis):
    """Samples along another axis: out shaped like y, computed via a temporary."""
    y = np.moveaxis(signal(channels=(2, 3)), -1, axis)
    ref = homodiff.differentiate(y, H, method=method, **GAINS[method], axis=axis)
    outs = bufs(y.shape)
    res = homodiff.differentiate(y, H, method=method, **GAINS[method], axis=axis, out=outs)
    check_result(res, ref, outs)


def test_out_axis_not_last_but_kernel_layout():
    """y (n, 1) along axis 0: the kernel's layout all the same (no copy path)."""
    y = signal()[:, None]
    ref = homodiff.differentiate(y, H, **GAINS["sihd2"], axis=0)
    outs = bufs(y.shape)
    check_result(homodiff.differentiate(y, H, **GAINS["sihd2"], axis=0, out=outs), ref, outs)


@pytest.mark.parametrize("layout", ["strided", "fortran", "transposed_view"])
def test_out_non_contiguous_outputs(layout):
    y = signal(channels=(3,))
    ref = homodiff.differentiate(y, H, **GAINS["sihd2"])
    if layout == "strided":
        bases = [np.full((3, 2 * y.shape[1]), SENTINEL) for _ in range(2)]
        outs = tuple(b[:, ::2] for b in bases)
    elif layout == "fortran":
        bases = [np.asfortranarray(np.full(y.shape, SENTINEL)) for _ in range(2)]
        outs = tuple(bases)
    else:
        bases = [np.full(y.shape[::-1], SENTINEL) for _ in range(2)]
        outs = tuple(b.T for b in bases)
    assert not outs[0].flags.c_contiguous
    res = homodiff.differentiate(y, H, **GAINS["sihd2"], out=outs)
    check_result(res, ref, outs)
    if layout == "strided":  # the gaps between the strided elements untouched
        for b in bases:
            assert np.all(b[:, 1::2] == SENTINEL)


def test_out_views_of_one_buffer():
    """Two non-overlapping rows of one caller array (the kernel's own layout)."""
    y = signal(channels=(2,))
    ref = homodiff.differentiate(y, H, **GAINS["sidp"])
    buf = np.full((2,) + y.shape, SENTINEL)
    outs = (buf[0], buf[1])
    check_result(homodiff.differentiate(y, H, **GAINS["sidp"], out=outs), ref, outs)


def test_out_list_and_empty_and_dtype_conversion():
    y = signal(n=40)
    # a list is accepted as the sequence of outputs
    outs = [np.empty(40), np.empty(40)]
    ref = homodiff.differentiate(y, H, method="bd")
    res = homodiff.differentiate(y, H, method="bd", out=outs)
    assert res.velocity is outs[1] and same(outs[1], ref.velocity)
    # float32 input, float64 outputs (as the allocating call), equal to another
    # path: the streaming object fed the exact float64 values of the samples
    y32 = y.astype(np.float32)
    ref = homodiff.differentiate(y32, H, **GAINS["sihd2"])
    outs = bufs(y.shape)
    check_result(homodiff.differentiate(y32, H, **GAINS["sihd2"], out=outs), ref, outs)
    obj = homodiff.SIHD2(H, **GAINS["sihd2"])
    est = np.array([obj.update(float(v)) for v in y32]).T
    assert same(outs[0], est[0]) and same(outs[1], est[1])
    # dtype=float32: float32 outputs, the float flavour of the kernel, bitwise
    # equal to its allocating call; float64 arrays are then refused
    ref32 = homodiff.differentiate(y, H, **GAINS["sihd2"], dtype=np.float32)
    outs32 = tuple(np.full(y.shape, SENTINEL, dtype=np.float32) for _ in range(2))
    check_result(homodiff.differentiate(y, H, **GAINS["sihd2"], out=outs32, dtype=np.float32),
                 ref32, outs32)
    with pytest.raises(ValueError, match="2 float32 arrays.*out.0. has dtype float64"):
        homodiff.differentiate(y, H, **GAINS["sihd2"], out=bufs(y.shape), dtype=np.float32)
    # no samples: nothing to write, state kept
    st = homodiff.differentiate(y, H, **GAINS["sihd2"]).state
    e = (np.empty(0), np.empty(0))
    res = homodiff.differentiate(y[:0], H, **GAINS["sihd2"], state=st, out=e)
    assert res.velocity is e[1] and res.state == st


@pytest.mark.parametrize("timestamps", [False, True])
def test_cascade_out(timestamps):
    y = signal(channels=(2,), nan_at=(50,))
    kw = dict(t=H * np.arange(y.shape[-1])) if timestamps else dict(h=H)
    ref = homodiff.cascade(y, **kw, stages=STAGES)
    outs = bufs(y.shape, len(STAGES) + 1)
    res = homodiff.cascade(y, **kw, stages=STAGES, out=outs)
    check_result(res, ref, outs)
    # chunked with state into reused buffers
    half = y.shape[-1] // 2
    outs = bufs((2, half), len(STAGES) + 1)
    st = None
    for a in (0, half):
        ck = dict(t=kw["t"][a:a + half]) if timestamps else dict(h=H)
        st = homodiff.cascade(y[:, a:a + half], **ck, stages=STAGES, state=st, out=outs).state
        for o, want in zip(outs, ref.derivatives):
            assert same(o, want[:, a:a + half])
    assert st == ref.state


def test_cascade_out_axis_not_last():
    y = signal(channels=(2,)).T.copy()
    ref = homodiff.cascade(y, H, stages=STAGES[:2], axis=0)
    outs = bufs(y.shape, 3)
    check_result(homodiff.cascade(y, H, stages=STAGES[:2], axis=0, out=outs), ref, outs)


# ---------------------------------------------------------------- bad out


def bad_outs(y):
    """(out, exception, words the message must contain) for y."""
    shape = y.shape
    ro = np.zeros(shape)
    ro.setflags(write=False)
    one = np.zeros(shape)
    big = np.zeros((2,) + shape)
    return [
        (np.zeros(shape), TypeError, "tuple"),
        ((np.zeros(shape),), ValueError, "got 1 array"),
        ((np.zeros(shape),) * 3, ValueError, "got 3 array"),
        ((np.zeros(shape), [0.0] * shape[-1]), TypeError, "out[1] is a list"),
        ((np.zeros(shape), None), TypeError, "out[1] is a NoneType"),
        ((np.zeros(shape, np.float32), np.zeros(shape)), ValueError, "out[0] has dtype float32"),
        ((np.zeros(shape), np.zeros(shape, ">f8")), ValueError, "out[1] has dtype >f8"),
        ((np.zeros(shape), np.zeros(shape, np.complex128)), ValueError, "dtype complex128"),
        ((np.zeros(shape), np.zeros(shape[:-1] + (shape[-1] + 1,))), ValueError,
         "out[1] is shaped"),
        ((np.zeros(shape)[None], np.zeros(shape)), ValueError, "out[0] is shaped"),
        ((np.zeros(shape), ro), ValueError, "out[1] is read-only"),
        ((y, np.zeros(shape)), ValueError, "out[0] shares memory with y"),
        ((np.zeros(shape), y[...]), ValueError, "out[1] shares memory with y"),
        ((one, one), ValueError, "out[0] and out[1] share memory"),
        ((big[0], big.reshape(-1)[1:1 + y.size].reshape(shape)), ValueError,
         "out[0] and out[1] share memory"),
    ]


@pytest.mark.parametrize("case", range(15))
@pytest.mark.parametrize("timestamps", [False, True])
def test_bad_out_raises_and_writes_nothing(case, timestamps):
    y = signal(n=64, channels=(2,))
    y_before = y.copy()
    st = homodiff.differentiate(y, H, **GAINS["sihd2"]).state
    out, exc, words = bad_outs(y)[case]
    arrays = [o for o in (out if isinstance(out, tuple) else (out,)) if isinstance(o, np.ndarray)]
    before = [a.copy() for a in arrays]
    kw = dict(t=H * np.arange(64, 128)) if timestamps else dict(h=H)
    with pytest.raises(exc, match="out") as info:
        homodiff.differentiate(y, **kw, **GAINS["sihd2"], state=st, out=out)
    assert words in str(info.value)
    assert "differentiate()" in str(info.value)
    for a, b in zip(arrays, before):
        assert same(a, b)
    assert same(y, y_before)
    # the state is immutable and still continues as before
    again = homodiff.differentiate(y, H, **GAINS["sihd2"], state=st)
    assert again.state == homodiff.differentiate(y, H, **GAINS["sihd2"], state=st).state


def test_bad_out_reported_after_other_parameters():
    """A bad parameter is still named first; nothing written either way."""
    y = signal(n=32)
    outs = bufs(y.shape)
    with pytest.raises(ValueError, match="alpha must be in"):
        homodiff.differentiate(y, H, lambda1=1.0, lambda2=1.0, alpha=2.0, out=outs)
    with pytest.raises(ValueError, match="t must be strictly increasing"):
        homodiff.differentiate(y, t=np.zeros(32), method="bd", out=outs)
    assert all(np.all(o == SENTINEL) for o in outs)


def test_bad_state_with_out_writes_nothing():
    y = signal(n=32)
    outs = bufs(y.shape)
    other = homodiff.differentiate(y, H, method="bd").state
    with pytest.raises(ValueError, match="state"):
        homodiff.differentiate(y, H, **GAINS["sihd2"], state=other, out=outs)
    assert all(np.all(o == SENTINEL) for o in outs)


def test_cascade_bad_out():
    y = signal(n=32)
    # a cascade of 3 stages needs 4 arrays: 2 (as for differentiate) is an error
    outs = bufs(y.shape)
    with pytest.raises(ValueError, match=r"cascade\(\): out must be a tuple of 4") as info:
        homodiff.cascade(y, H, stages=STAGES, out=outs)
    assert "got 2 array" in str(info.value)
    outs = bufs(y.shape, 4)
    with pytest.raises(ValueError, match="out\\[1\\] and out\\[3\\] share memory"):
        homodiff.cascade(y, H, stages=STAGES, out=(outs[0], outs[1], outs[2], outs[1]))
    with pytest.raises(ValueError, match="out\\[2\\] shares memory with y"):
        homodiff.cascade(y, H, stages=STAGES, out=(outs[0], outs[1], y, outs[3]))
    assert all(np.all(o == SENTINEL) for o in outs)


# ---------------------------------------------------------------- no temporary


# numpy reports its data allocations to tracemalloc. An output temporary would
# be 2 * 8 * N bytes; the call's own small objects (state, result) stay far
# below a quarter of one output array.
N_TRACE = 200_000
MAX_TRACED_BYTES = 8 * N_TRACE // 4


@pytest.mark.parametrize("kind", ["differentiate", "cascade"])
def test_out_in_kernel_layout_allocates_no_temporary(kind):
    import tracemalloc

    y = signal(n=N_TRACE, channels=(2,))
    k = 2 if kind == "differentiate" else len(STAGES) + 1

    def call(outs):
        if kind == "differentiate":
            return homodiff.differentiate(y, H, **GAINS["sihd2"], out=outs)
        return homodiff.cascade(y, H, stages=STAGES, out=outs)

    outs = bufs(y.shape, k)
    call(outs)  # warm-up: caches, lazy imports
    tracemalloc.start()
    try:
        call(outs)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < MAX_TRACED_BYTES
    # and the copy path (axis 0 of the transposed signal) does allocate one
    yt = y.T.copy()
    outs_t = bufs(yt.shape, k)
    tracemalloc.start()
    try:
        if kind == "differentiate":
            homodiff.differentiate(yt, H, **GAINS["sihd2"], axis=0, out=outs_t)
        else:
            homodiff.cascade(yt, H, stages=STAGES, axis=0, out=outs_t)
        _, peak_t = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak_t >= k * 8 * y.size
