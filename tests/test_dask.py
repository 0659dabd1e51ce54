"""homodiff.dask (issue 15): dask arrays computed on a real dask.distributed
cluster of worker processes equal the numpy API bit for bit, for random
chunkings; parameters are checked when the graph is built; the tuner's
population evaluation runs on the cluster with the same choice."""

import subprocess
import sys

import numpy as np
import pytest

import homodiff
import homodiff.dask as hdd
from dask_cluster import shared_client  # tests/dask_cluster.py

import dask.array as da  # noqa: E402  (the [test] extra installs dask[distributed])

H = 1e-3
GAINS = dict(lambda1=20.0, lambda2=200.0, alpha=0.9)
# Random chunkings per case (seeded): enough to hit one-sample blocks, blocks
# of one channel and uneven splits, few enough to keep the suite short.
CHUNKINGS = 4


@pytest.fixture(scope="module")
def client(pytestconfig):
    return shared_client(pytestconfig)


def _signal(shape, seed=0):
    rng = np.random.default_rng(seed)
    n = shape[-1]
    t = H * np.arange(n)
    y = np.sin(2 * np.pi * 3 * t) + 0.01 * rng.standard_normal(shape)
    y[(rng.random(shape) < 0.003)] = np.nan  # rejected samples cross block edges too
    return y


def _chunks(shape, rng):
    """Random block sizes per axis (1 to the axis length)."""
    out = []
    for n in shape:
        cuts = np.sort(rng.choice(np.arange(1, n), size=min(n - 1, int(rng.integers(0, 5))),
                                  replace=False)) if n > 1 else []
        edges = np.r_[0, cuts, n].astype(int)
        out.append(tuple(int(b - a) for a, b in zip(edges[:-1], edges[1:])))
    return tuple(out)


def _same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype
    assert a.tobytes() == b.tobytes()  # bitwise, NaN included


CASES = {
    "sihd2": (homodiff.differentiate, hdd.differentiate, dict(**GAINS, theta=0.2)),
    "bd": (homodiff.differentiate, hdd.differentiate, dict(method="bd")),
    "family taylor order 3": (homodiff.differentiate, hdd.differentiate,
                              dict(method="taylor", order=3, L=50.0)),
    "cascade sihd2 -> e2d": (homodiff.cascade, hdd.cascade,
                             dict(stages=[GAINS, dict(method="e2d", **GAINS)])),
    "mixed cascade": (homodiff.cascade, hdd.cascade,
                      dict(stages=[dict(method="taylor", order=2, L=50.0), GAINS])),
}


@pytest.mark.parametrize("case", list(CASES))
def test_random_chunkings_equal_numpy_bitwise_on_the_cluster(client, case):
    np_fn, dask_fn, kw = CASES[case]
    y = _signal((3, 2, 700), seed=len(case))
    ref = np_fn(y, H, **kw)
    rng = np.random.default_rng(15)
    for _ in range(CHUNKINGS):
        chunks = _chunks(y.shape, rng)
        r = dask_fn(da.from_array(y, chunks=chunks), H, **kw)
        assert r.derivatives.chunks[1:] == chunks  # lazy, chunked like the input
        d, st = client.compute([r.derivatives, r.state], sync=True)
        _same(d, np.asarray(ref.derivatives))
        _same(r.velocity.compute(scheduler="sync"), ref.velocity)
        assert st == ref.state, chunks


def test_timestamps_axis_and_state_carried_in_and_out(client):
    y = np.moveaxis(_signal((4, 900), seed=3), -1, 0)  # samples along axis 0
    rng = np.random.default_rng(2)
    t = np.datetime64("2025-01-01T00:00:00", "ns") + np.cumsum(
        rng.integers(500_000, 1_500_000, 900)).astype("timedelta64[ns]")
    ref = homodiff.differentiate(y, t=t, axis=0, **GAINS)
    head = homodiff.differentiate(y[:250], t=t[:250], axis=0, **GAINS)
    for _ in range(CHUNKINGS):
        chunks = _chunks((650, 4), rng)
        x = da.from_array(y[250:], chunks=chunks)
        tt = da.from_array(t[250:], chunks=int(rng.integers(1, 650)))  # a dask t, its own chunks
        r = hdd.differentiate(x, t=tt, axis=0, state=head.state, **GAINS)
        v, st = client.compute([r.velocity, r.state], sync=True)
        _same(v, ref.velocity[250:])
        assert st == ref.state
        # the state goes on into numpy (stamps kept exactly)
        more = homodiff.differentiate(y[-1:], t=t[-1:] + np.timedelta64(1, "ms"), axis=0,
                                      state=st, **GAINS)
        assert np.isfinite(more.velocity).all()


def test_bad_arguments_raise_when_the_graph_is_built():
    x = da.from_array(np.ones((2, 50)), chunks=(1, 10))
    with pytest.raises(ValueError, match="lambda1 must be in"):
        hdd.differentiate(x, H, lambda1=-1.0, lambda2=1.0, alpha=0.9)
    with pytest.raises(ValueError, match="does not read theta"):
        hdd.differentiate(x, H, method="e2d", theta=0.1, **GAINS)
    with pytest.raises(TypeError, match="needs the gains"):
        hdd.differentiate(x, H)
    with pytest.raises(TypeError, match="either h or t"):
        hdd.differentiate(x, H, t=np.arange(50.0), **GAINS)
    with pytest.raises(ValueError, match=r"t must be shaped \(50,\)"):
        hdd.differentiate(x, t=np.arange(49.0), **GAINS)
    with pytest.raises(TypeError, match="out="):
        hdd.differentiate(x, H, out=(np.empty((2, 50)),) * 2, **GAINS)
    other = homodiff.differentiate(np.ones((3, 5)), H, **GAINS).state
    with pytest.raises(ValueError, match="channels"):
        hdd.differentiate(x, H, state=other, **GAINS)
    with pytest.raises(ValueError, match="stages"):
        hdd.cascade(x, H, stages=[])


def test_the_tuner_population_runs_on_the_cluster_with_the_same_choice(client):
    from distributed import get_task_stream
    y = _signal((4000,), seed=7)
    y = np.nan_to_num(y)
    local = homodiff.tune(y, H, budget=40)
    with get_task_stream(client) as ts:
        remote = hdd.tune(y, H, client=client, budget=40)
    assert remote.params == local.params
    assert remote.loss == local.loss
    names = {d["key"] if isinstance(d["key"], str) else d["key"][0] for d in ts.data}
    assert any("chunk_losses" in k for k in names), names  # evaluated by the workers


def test_without_dask_the_module_names_the_extra():
    code = ("import sys\nsys.modules['dask'] = None\n"
            "try:\n    import homodiff.dask\nexcept ImportError as e:\n    print(e)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert "pip install 'homodiff[dask]'" in p.stdout, p.stderr
