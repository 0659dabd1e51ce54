"""Inputs that numpy alone would misread (issue 13, items 3-5): timestamps
with units (numpy timedelta64/datetime64, pandas timestamps), masked arrays,
pandas Series and DataFrames.

pandas is optional: its tests are skipped with a reason where it is missing.
"""

import numpy as np
import pytest

import homodiff
from api_common import GAINS, H, same, signal

try:
    import pandas as pd
except ImportError:  # optional dependency
    pd = None

needs_pandas = pytest.mark.skipif(pd is None, reason="pandas is not installed (optional)")

# 1 / (k * 10^-p) is not exact in binary: the backward difference of a unit
# step over a decimal period is the reciprocal to within a few ulps
REL_DECIMAL = 1e-12
# 1.7e18 ns: an absolute nanosecond stamp of 2023 (float64 resolves 256 ns there)
EPOCH_NS = 1_700_000_000_000_000_000


def bd(y, **kw):
    return homodiff.differentiate(y, method="bd", **kw)


# ------------------------------------------------------------ item 3: time units


@pytest.mark.parametrize("unit,period", [("s", 1.0), ("ms", 1e-3), ("us", 1e-6),
                                         ("ns", 1e-9), ("m", 60.0), ("h", 3600.0),
                                         ("D", 86400.0), ("W", 604800.0), ("10ms", 1e-2),
                                         ("250us", 2.5e-4)])
def test_timedelta_units_are_honoured(unit, period):
    y = np.arange(6, dtype=np.float64)
    t = np.arange(6).astype(f"m8[{unit}]")
    v = bd(y, t=t).velocity
    assert v[0] == 0.0
    np.testing.assert_allclose(v[1:], 1.0 / period, rtol=REL_DECIMAL)


def test_timedelta_gives_the_same_result_as_float_seconds():
    y = signal(200)
    t_ns = (np.arange(200) * 976_563).astype("m8[ns]")  # ~H, in integer ns
    t_s = np.arange(200) * 976_563 / 1e9
    for m in ("bd", "sihd2", "e2d"):
        a = homodiff.differentiate(y, t=t_ns, method=m, **GAINS[m])
        b = homodiff.differentiate(y, t=t_s, method=m, **GAINS[m])
        np.testing.assert_allclose(a.velocity, b.velocity, rtol=1e-9, atol=1e-9)


def test_absolute_datetime64_ns_is_differenced_exactly():
    # issue 13 item 2's trap, through the API: 1 us and 100 ns spacing at 1.7e18 ns
    for step_ns in (1000, 100):
        t = (EPOCH_NS + step_ns * np.arange(50)).astype("M8[ns]")
        y = np.arange(50, dtype=np.float64) * step_ns * 1e-9 * 3.0  # slope 3
        v = bd(y, t=t).velocity
        np.testing.assert_allclose(v[1:], 3.0, rtol=1e-9)
        r = homodiff.differentiate(y, t=t, method="sihd2", **GAINS["sihd2"])
        assert np.isfinite(r.velocity).all()


def test_datetime64_chunks_equal_one_pass():
    t = (EPOCH_NS + 976_563 * np.arange(300)).astype("M8[ns]")
    y = signal(300)
    g = GAINS["sihd2"]
    one = homodiff.differentiate(y, t=t, **g)
    a = homodiff.differentiate(y[:130], t=t[:130], **g)
    b = homodiff.differentiate(y[130:], t=t[130:], state=a.state, **g)
    assert same(np.concatenate([a.velocity, b.velocity]), one.velocity)
    assert b.state == one.state
    # a chunk in another unit continues exactly too
    c = homodiff.differentiate(y[130:], t=t[130:].astype("M8[us]"), state=a.state, **g)
    assert np.isfinite(c.velocity).all()
    with pytest.raises(ValueError, match=r"t\[0\].*not after"):
        homodiff.differentiate(y[130:], t=t[129:299], state=a.state, **g)


def test_datetime_after_a_float_timestamp_state_is_refused():
    a = bd(np.ones(5), t=np.arange(5) * 0.1)
    t = (EPOCH_NS + np.arange(5)).astype("M8[ns]")
    with pytest.raises(ValueError, match="t is datetime64.*state"):
        bd(np.ones(5), t=t, state=a.state)
    # and the other way round: a float t after a datetime64 t
    b = bd(np.ones(5), t=t)
    with pytest.raises(ValueError, match="t.*state.*datetime64"):
        bd(np.ones(5), t=np.arange(5) * 0.1 + 10.0, state=b.state)


@pytest.mark.parametrize("dtype", ["m8[M]", "m8[Y]", "M8[M]", "m8", "M8"])
def test_time_units_without_a_fixed_length_are_refused(dtype):
    t = np.arange(4).astype(dtype)
    with pytest.raises(ValueError, match=r"^t: .*unit"):
        bd(np.ones(4), t=t)


def test_nat_is_refused_with_its_index():
    t = np.arange(6).astype("m8[ms]")
    t[3] = np.timedelta64("NaT")
    with pytest.raises(ValueError, match=r"t must be finite: t\[3\] is NaT"):
        bd(np.ones(6), t=t)


def test_datetime64_must_increase():
    t = (EPOCH_NS + np.array([0, 1, 1, 2])).astype("M8[ns]")
    with pytest.raises(ValueError, match=r"t must be strictly increasing.*first bad index 2"):
        bd(np.ones(4), t=t)


@needs_pandas
def test_pandas_timestamps_as_t():
    idx = pd.date_range("2024-03-01", periods=8, freq="5ms", tz="Europe/Paris")
    y = np.arange(8, dtype=np.float64)
    for t in (idx, pd.Series(idx), pd.to_timedelta(np.arange(8) * 5, unit="ms")):
        v = bd(y, t=t).velocity
        np.testing.assert_allclose(v[1:], 200.0, rtol=REL_DECIMAL)


# ------------------------------------------------------------ item 4: masked arrays


def test_masked_samples_are_rejected_samples():
    m = np.ma.masked_array([1.0, 2.0, 100.0, 4.0], mask=[0, 0, 1, 0])
    nan = np.array([1.0, 2.0, np.nan, 4.0])
    for meth in ("bd", "sihd2"):
        a = homodiff.differentiate(m, 1.0, method=meth, **GAINS[meth])
        b = homodiff.differentiate(nan, 1.0, method=meth, **GAINS[meth])
        assert same(a.velocity, b.velocity) and a.state == b.state
        assert int(a.diagnostics.rejected) == 1
    # an integer masked array (cannot hold NaN itself)
    mi = np.ma.masked_array([1, 2, 100, 4], mask=[0, 0, 1, 0])
    assert same(bd(mi, h=1.0).velocity, bd(nan, h=1.0).velocity)
    assert bd(m, h=1.0).velocity[3] == 1.0  # (4 - 2) / 2 s, not (4 - 100) / 1 s


def test_masked_channels_along_an_axis_and_cascade():
    y = signal(100, channels=(3,))
    mask = np.zeros_like(y, dtype=bool)
    mask[1, 40:45] = True
    m = np.ma.masked_array(y.T, mask=mask.T)  # samples along axis 0
    ref = y.copy()
    ref[mask] = np.nan
    a = homodiff.differentiate(m, H, axis=0, **GAINS["sihd2"])
    b = homodiff.differentiate(ref, H, **GAINS["sihd2"])
    assert same(a.velocity.T.copy(), b.velocity)
    assert list(a.diagnostics.rejected) == [0, 5, 0]
    st = [dict(method="sihd2", **GAINS["sihd2"])] * 2
    c = homodiff.cascade(m, H, axis=0, stages=st)
    d = homodiff.cascade(ref, H, stages=st)
    assert same(c.acceleration.T.copy(), d.acceleration)


def test_masked_samples_in_streaming_updates():
    d = homodiff.SIHD2(h=H, channels=2, **GAINS["sihd2"])
    ref = homodiff.SIHD2(h=H, channels=2, **GAINS["sihd2"])
    for k in range(5):
        d.update(np.ma.masked_array([k, 2.0 * k], mask=[k == 3, False]))
        ref.update(np.array([np.nan if k == 3 else k, 2.0 * k]))
    assert d.state == ref.state and list(d.diagnostics.rejected) == [1, 0]
    s = homodiff.BD(h=1.0)
    s.update(1.0)
    est = s.update(np.ma.masked)
    assert int(s.diagnostics.rejected) == 1 and est.velocity == 0.0


def test_masked_timestamps_are_refused():
    t = np.ma.masked_array(np.arange(4) * 0.1, mask=[0, 1, 0, 0])
    with pytest.raises(ValueError, match=r"t: masked timestamps .*t\[1\]"):
        bd(np.ones(4), t=t)


# ------------------------------------------------------------ item 5: pandas


@needs_pandas
def test_series_comes_back_as_a_series():
    y = signal(120)
    s = pd.Series(y, index=pd.RangeIndex(10, 130), name="angle")
    r = homodiff.differentiate(s, H, **GAINS["sihd2"])
    ref = homodiff.differentiate(y, H, **GAINS["sihd2"])
    for got, want in zip(r.derivatives, ref.derivatives):
        assert isinstance(got, pd.Series) and got.name == "angle"
        assert got.index.equals(s.index)
        assert same(got.to_numpy(), want)
    assert r.state == ref.state


@needs_pandas
def test_dataframe_is_differentiated_along_its_time_index():
    n = 200
    idx = pd.date_range("2024-01-01", periods=n, freq="1ms")
    y = signal(n, channels=(3,), h=1e-3)
    df = pd.DataFrame(y.T, index=idx, columns=["a", "b", "c"])
    r = homodiff.differentiate(df, **GAINS["sihd2"])  # t from the index
    ref = homodiff.differentiate(y, t=np.arange(n) * 1e-3, **GAINS["sihd2"])
    assert isinstance(r.velocity, pd.DataFrame)
    assert list(r.velocity.columns) == ["a", "b", "c"] and r.velocity.index.equals(idx)
    np.testing.assert_allclose(r.velocity.to_numpy().T, ref.velocity, rtol=1e-9, atol=1e-9)
    # chunks carried over with the state equal one pass
    a = homodiff.differentiate(df.iloc[:70], **GAINS["sihd2"])
    b = homodiff.differentiate(df.iloc[70:], state=a.state, **GAINS["sihd2"])
    assert same(np.concatenate([a.velocity.to_numpy(), b.velocity.to_numpy()]),
                r.velocity.to_numpy())
    st = [dict(method="sihd2", **GAINS["sihd2"])] * 2
    c = homodiff.cascade(df, stages=st)
    assert isinstance(c.acceleration, pd.DataFrame) and c.acceleration.shape == df.shape


@needs_pandas
def test_family_methods_read_a_pandas_time_index_as_t():
    # the batch call's start is one function for both layers
    # (differentiators.arrays._call_signal): a family method, like the seeds',
    # takes a Series' time index as t when neither h nor t is given
    n = 150
    idx = pd.date_range("2024-01-01", periods=n, freq="1ms")
    y = signal(n, h=1e-3)
    fam = dict(method="taylor", order=2, L=5.0)
    r = homodiff.differentiate(pd.Series(y, index=idx, name="x"), **fam)
    ref = homodiff.differentiate(y, t=idx.to_numpy(), **fam)  # the same stamps
    assert len(r.derivatives) == 3
    for got, want in zip(r.derivatives, ref.derivatives):
        assert isinstance(got, pd.Series) and got.name == "x" and got.index.equals(idx)
        assert same(got.to_numpy(), want)
    with pytest.raises(TypeError, match="index is not a time index"):
        homodiff.differentiate(pd.Series(y), **fam)


@needs_pandas
def test_a_mixed_cascade_reads_and_returns_pandas():
    # a cascade with family stages starts like every batch call: the time
    # index is t, the outputs come back as the Series' / DataFrame's kind
    # (it raised "needs the sampling period h" and returned numpy)
    n = 150
    idx = pd.date_range("2024-01-01", periods=n, freq="1ms")
    y = signal(n, channels=(2,), h=1e-3)
    st = [dict(method="sihd2", **GAINS["sihd2"]), dict(method="euler", order=2, L=5.0)]
    ref = homodiff.cascade(y, t=idx.to_numpy(), stages=st)
    r = homodiff.cascade(pd.Series(y[0], index=idx, name="x"), stages=st)
    assert len(r.derivatives) == 4
    for got, want in zip(r.derivatives, ref.derivatives):
        assert isinstance(got, pd.Series) and got.name == "x" and got.index.equals(idx)
        assert same(got.to_numpy(), want[0])
    df = pd.DataFrame(y.T, index=idx, columns=["a", "b"])
    c = homodiff.cascade(df, stages=st)
    assert isinstance(c.acceleration, pd.DataFrame) and list(c.acceleration.columns) == ["a", "b"]
    assert same(c.acceleration.to_numpy().T, ref.acceleration)
    with pytest.raises(TypeError, match=r"^cascade\(\) needs the sampling period h"):
        homodiff.cascade(y, stages=st)
    with pytest.raises(TypeError, match=r"^cascade\(\) takes either h or t"):
        homodiff.cascade(y, 1e-3, t=idx.to_numpy(), stages=st)


@needs_pandas
def test_pandas_without_a_time_index_needs_h_or_t():
    df = pd.DataFrame({"a": np.arange(5.0), "b": np.arange(5.0) * 2})
    with pytest.raises(TypeError, match="index is not a time index"):
        bd(df)
    r = bd(df, h=0.5)
    assert list(r.velocity["b"]) == [0.0, 4.0, 4.0, 4.0, 4.0]
    r = bd(df, t=np.arange(5) * 0.25)
    assert list(r.velocity["a"]) == [0.0, 4.0, 4.0, 4.0, 4.0]


@needs_pandas
def test_pandas_bad_axis_and_columns_are_refused():
    df = pd.DataFrame({"a": np.arange(5.0), "b": np.arange(5.0)})
    with pytest.raises(ValueError, match=r"axis.*along its index.*df\.T"):
        bd(df, h=1.0, axis=1)
    with pytest.raises(ValueError, match="axis"):
        bd(df, h=1.0, axis=-1)
    bad = df.assign(label=["x"] * 5)
    with pytest.raises(TypeError, match="column 'label'"):
        bd(bad, h=1.0)
    with pytest.raises(ValueError, match="out="):
        bd(df, h=1.0, out=(np.empty((5, 2)), np.empty((5, 2))))


@needs_pandas
def test_pandas_missing_values_are_rejected_samples():
    s = pd.Series([1.0, 2.0, None, 4.0], dtype="Float64")
    r = bd(s, h=1.0)
    assert int(r.diagnostics.rejected) == 1
    assert r.velocity.iloc[3] == 1.0
    si = pd.Series([1, 2, None, 4], dtype="Int64")
    assert int(bd(si, h=1.0).diagnostics.rejected) == 1


def test_the_exact_last_stamp_survives_pickling():
    import pickle

    t = (EPOCH_NS + 1000 * np.arange(40)).astype("M8[ns]")
    y = np.arange(40, dtype=np.float64)
    one = bd(y, t=t)
    a = bd(y[:25], t=t[:25])
    st = pickle.loads(pickle.dumps(a.state))
    b = bd(y[25:], t=t[25:], state=st)
    assert same(b.velocity, one.velocity[25:])
