"""Dask arrays and clusters (the ``homodiff[dask]`` extra; issue 15).

:func:`differentiate` and :func:`cascade` take a ``dask.array`` with the
arguments and the axis convention of :func:`homodiff.differentiate` and
:func:`homodiff.cascade` and return lazy dask arrays. The graph is one task
per block of the input:

* blocks of channels (the axes other than ``axis``) are independent and run
  in parallel;
* blocks along time run in order: the task of time block j takes the
  ``State`` returned by the task of block j - 1 (``state=``, the numpy API's
  way of processing in chunks), so the result equals the numpy result bit for
  bit whatever the chunking (chunked processing with the state carried over
  equals one pass: the C recursion is the same, with the same state).

The parameters are validated when the graph is built (a zero-length call of
the numpy function with the same arguments): a bad parameter raises here,
with the numpy message, not when the graph is computed.

:func:`population_on` runs the tuner's population evaluation
(``homodiff.tune``) on a ``dask.distributed`` cluster; :func:`tune` is
:func:`homodiff.tune.tune` run that way.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
import operator
from typing import Any, Callable, NamedTuple

import numpy as np

try:  # absolute imports: this module is homodiff.dask, these are the real dask
    import dask.array as da
    from dask.base import tokenize
    from dask.highlevelgraph import HighLevelGraph
except ImportError as exc:  # pragma: no cover - the extra is not installed
    raise ImportError("homodiff.dask needs dask, which the package does not install by "
                      "default: pip install 'homodiff[dask]'", name="dask") from exc

from . import _inputs
from .differentiators import State
from .differentiators import cascade as _np_cascade
from .differentiators import differentiate as _np_differentiate
from .family.cascade import CascadeState
from .family.state import FamilyState

__all__ = ["DaskResult", "differentiate", "cascade", "population_on", "tune"]


class DaskResult(NamedTuple):
    """Lazy result of :func:`differentiate` / :func:`cascade`.

    Attributes
    ----------
    derivatives : dask.array.Array
        ``(K,) + x.shape``: position, then the 1st ... (K-1)-th derivative
        (float64), chunked like ``x`` (one block along the first axis).
    position, velocity : dask.array.Array
        ``derivatives[0]``, ``derivatives[1]``.
    acceleration : dask.array.Array or None
        ``derivatives[2]`` when there is one.
    state : dask collection (a 0-d dask array of one object)
        The state after the last sample, for every channel: ``.compute()``
        gives the ``State``, ``FamilyState`` or ``CascadeState`` of the numpy
        API (pass it as ``state=`` to go on). Computing it alone runs the
        whole recursion; ``dask.compute(r.velocity, r.state)`` runs it once.
    """

    derivatives: Any
    position: Any
    velocity: Any
    acceleration: Any
    state: Any


# ------------------------------------------------------------------ states
# A state's arrays hold the channels on some of their axes: a differentiator's
# State its whole shape, a cascade's State after the stage axis, a FamilyState
# before its per-state axis. Splitting a state into channel blocks and joining
# the blocks' states back go through these field lists.

_STATE_FIELDS = ("z1", "z2", "eps", "gap", "started", "steps", "inside_sd", "inside_sd2",
                 "rejected", "saturated")
_FAMILY_FIELDS = ("z", "w", "gap", "started", "steps", "rejected", "saturated", "inside")


def _layout(st: Any) -> tuple[tuple[str, ...], int, str]:
    """(array fields, leading axes before the channels, name of the channel-shape field)."""
    if isinstance(st, State):
        return _STATE_FIELDS, 0 if st.kind == "differentiator" else 1, "channel_shape"
    if isinstance(st, FamilyState):
        return _FAMILY_FIELDS, 0, "channels"
    raise TypeError(f"state must be a homodiff state (result.state), got {type(st).__name__}")


def _rebuild(st: Any, chan: tuple[int, ...], fields: dict) -> Any:
    """A state like ``st`` with other channels (validated by its constructor)."""
    _, _, cname = _layout(st)
    extra = {"_packed": None} if isinstance(st, FamilyState) else {}
    new = dataclasses.replace(st, **{cname: chan}, **fields, **extra)
    _inputs.keep_stamp(new, _inputs.stamp_of(st))  # the exact last stamp, if any
    return new


def _split_state(st: Any, sl: tuple[slice, ...]) -> Any:
    """The state of the channels ``sl`` (one slice per channel axis)."""
    if st is None:
        return None
    if isinstance(st, CascadeState):
        return CascadeState(tuple(_split_state(s, sl) for s in st.stages))
    names, lead, _ = _layout(st)
    idx = (slice(None),) * lead + sl
    fields = {n: np.array(getattr(st, n)[idx]) for n in names}
    chan = tuple(len(range(*s.indices(n))) for s, n in
                 zip(sl, getattr(st, _layout(st)[2])))
    return _rebuild(st, chan, fields)


def _join_states(blocks: list, slices: list, chan: tuple[int, ...]) -> Any:
    """One state from the states of channel blocks ``blocks`` at ``slices``."""
    first = blocks[0]
    if len(blocks) == 1:
        return first
    if isinstance(first, CascadeState):
        return CascadeState(tuple(_join_states([b.stages[i] for b in blocks], slices, chan)
                                  for i in range(len(first.stages))))
    names, lead, _ = _layout(first)
    fields = {}
    for n in names:
        a0 = getattr(first, n)
        nch = len(getattr(first, _layout(first)[2]))
        shape = a0.shape[:lead] + chan + a0.shape[lead + nch:]
        full = np.empty(shape, dtype=a0.dtype)
        for b, sl in zip(blocks, slices):
            full[(slice(None),) * lead + sl] = getattr(b, n)
        fields[n] = full
    return _rebuild(first, chan, fields)


# ------------------------------------------------------------------ the graph


def _block(fn: Callable, kw: dict, y: np.ndarray, t: Any, state: Any, *, h: Any,
           axis: int) -> tuple[np.ndarray, Any]:
    """One block: the numpy function with the previous block's state ->
    (derivatives stacked (K, *y.shape), the new state)."""
    if t is None:
        res = fn(y, h, axis=axis, state=state, **kw)
    else:
        res = fn(y, t=t, axis=axis, state=state, **kw)
    d = res.derivatives
    return (np.asarray(d) if isinstance(d, np.ndarray) else np.stack(d)), res.state


def _time_blocks(t: Any, chunks: tuple[int, ...]) -> tuple[list, list]:
    """t split like the time axis -> (one piece per time block: a numpy slice, or
    the key of a block of a dask t; the dask collections they depend on)."""
    n = sum(chunks)
    if isinstance(t, da.Array):
        if t.ndim != 1 or t.shape[0] != n:
            raise ValueError(f"t must be shaped ({n},), one timestamp per sample along axis; "
                             f"got shape {t.shape}")
        t2 = t.rechunk((chunks,))
        return [(t2.name, j) for j in range(len(chunks))], [t2]
    tt = np.asarray(_inputs.as_timestamps(t))
    if tt.shape != (n,):
        raise ValueError(f"t must be shaped ({n},), one timestamp per sample along axis; "
                         f"got shape {tt.shape}")
    bounds = np.cumsum((0,) + chunks)
    return [tt[a:b] for a, b in zip(bounds[:-1], bounds[1:])], []


def _graph(fn: Callable, name: str, x: Any, h: Any, t: Any, axis: Any, state: Any,
           kw: dict) -> DaskResult:
    if not isinstance(x, da.Array):
        if type(x).__module__.startswith("pandas") or isinstance(x, np.ma.MaskedArray):
            raise TypeError(f"homodiff.dask.{name}: x must be a dask array (for pandas or a "
                            f"masked array use homodiff.{name})")
        x = da.asarray(x)
    if x.ndim == 0:
        raise ValueError("y must have at least one dimension (samples along axis), got a "
                         "scalar")
    if axis is not None and (isinstance(axis, (bool, np.bool_))
                             or not isinstance(axis, (int, np.integer))):
        raise TypeError(f"axis must be an integer, got {axis!r}")
    ax = -1 if axis is None else int(axis)
    if not -x.ndim <= ax < x.ndim:
        raise np.exceptions.AxisError(ax, x.ndim)
    ax %= x.ndim
    if any(math.isnan(c) for cs in x.chunks for c in cs):
        raise ValueError("x has unknown chunk sizes: call x.compute_chunk_sizes() first")
    if np.dtype(x.dtype).kind not in "fium":
        raise TypeError(f"y must hold real numbers (float or integer dtype), got dtype "
                        f"{x.dtype} (shape {x.shape})")
    if h is None and t is None:
        raise TypeError(f"{name}() needs the sampling period h or the timestamps t")
    if h is not None and t is not None:
        raise TypeError(f"{name}() takes either h or t, not both")
    if (name == "differentiate" and state is None and kw.get("lambda1") is None
            and kw.get("lambda2") is None and kw.get("order", 1) == 1
            and kw.get("gains") is None and kw.get("L") is None and kw.get("omega") is None
            and str(kw.get("method", "sihd2")).strip().lower() not in ("bd",)):
        from .differentiators import METHODS, method_info
        m = str(kw.get("method", "sihd2")).strip().lower()
        if m in METHODS and method_info(m)["uses_gains"]:
            raise TypeError("homodiff.dask.differentiate() needs the gains (lambda1, "
                            "lambda2): the numpy function tunes them on the whole signal, "
                            "which a lazy array does not have; tune them with "
                            "homodiff.dask.tune (or homodiff.tune) on the data first")
    chan_axes = [i for i in range(x.ndim) if i != ax]
    chan = tuple(x.shape[i] for i in chan_axes)
    tchunks = x.chunks[ax]
    tb, tdeps = (None, []) if t is None else _time_blocks(t, tchunks)
    # Validation now, by the numpy function on no samples (same arguments): a bad
    # parameter, state or axis raises here; the result tells the outputs' count.
    probe_shape = list(x.shape)
    probe_shape[ax] = 0
    probe_t = None if t is None else (np.asarray(tb[0])[:0] if not isinstance(t, da.Array)
                                      else np.empty(0, dtype=t.dtype))
    probe = _block(fn, kw, np.empty(probe_shape, dtype=x.dtype), probe_t, state, h=h, axis=ax)
    K = probe[0].shape[0]

    # The graph, one layer: per block a step task (the numpy call, from the
    # state of the previous time block: getitem(step, 1)) and the block of the
    # output array (getitem(step, 0)); per channel block, its last state.
    token = tokenize(x.name, name, kw, h, None if t is None else tb, ax, state)
    oname, sname = f"homodiff-{name}-{token}", f"homodiff-{name}-step-{token}"
    func = functools.partial(_block, fn, kw, h=h, axis=ax)  # constants out of the graph
    layer: dict = {}
    cgrid = [x.chunks[i] for i in chan_axes]
    cbounds = [np.cumsum((0,) + c) for c in cgrid]
    finals, slices = [], []
    one_block = math.prod(len(c) for c in cgrid) == 1
    for cidx in np.ndindex(*(len(c) for c in cgrid)):
        sl = tuple(slice(int(b[i]), int(b[i + 1])) for b, i in zip(cbounds, cidx))
        prev: Any = state if one_block else _split_state(state, sl)
        for j in range(len(tchunks)):
            bidx = cidx[:ax] + (j,) + cidx[ax:]
            layer[(sname,) + bidx] = (func, (x.name,) + bidx, None if tb is None else tb[j],
                                      prev)
            layer[(oname, 0) + bidx] = (operator.getitem, (sname,) + bidx, 0)
            prev = (operator.getitem, (sname,) + bidx, 1)
        finals.append(prev)
        slices.append(sl)
    fname = f"homodiff-{name}-state-{token}"
    layer[(fname,)] = (_join_states, finals, slices, chan) if len(finals) > 1 else finals[0]
    graph = HighLevelGraph.from_collections(oname, layer, dependencies=[x] + tdeps)
    derivs = da.Array(graph, oname, chunks=((K,),) + x.chunks, dtype=np.float64)
    # The state as a 0-d dask array of one object: the same kind of collection
    # as the outputs, so dask.compute(r.velocity, r.state) optimizes both in one
    # graph and runs each step once (a Delayed would be optimized apart from the
    # array, its steps renamed by the array's fusion, and every step run twice).
    final = _StateArray(graph, fname, chunks=(), dtype=object)
    return DaskResult(derivs, derivs[0], derivs[1], derivs[2] if K > 2 else None, final)


class _StateArray(da.Array):
    """A 0-d dask array holding one state object: ``.compute()`` returns the
    state itself."""

    __slots__ = ()

    def __dask_postcompute__(self):
        return _unwrap, ()


def _unwrap(results: Any) -> Any:
    while isinstance(results, (list, tuple)) and len(results) == 1:
        results = results[0]
    return results


def differentiate(x: Any, h: float | None = None, *, t: Any = None, axis: int | None = None,
                  state: Any = None, **params: Any) -> DaskResult:
    """:func:`homodiff.differentiate` of a dask array, lazily.

    Parameters
    ----------
    x : dask.array.Array
        Samples along ``axis`` (default the last); the other axes are
        channels. Any chunking: channel blocks run in parallel, time blocks
        in order, each from the previous one's state.
    h, t : as in :func:`homodiff.differentiate` (``t``: a numpy or dask array,
        one stamp per sample along ``axis``).
    state : the ``state`` of a previous result (numpy or computed from this one).
    **params
        ``method`` and its parameters, as in :func:`homodiff.differentiate`
        (``out=`` is not taken). The seeds' methods need their gains here:
        tuning on a lazy array is not done implicitly (:func:`tune`).

    Returns
    -------
    DaskResult
        Lazy ``derivatives``, ``position``, ``velocity``, ``acceleration``
        and ``state``; bitwise equal to the numpy function's.

    Examples
    --------
    >>> import numpy as np, dask.array as da, homodiff, homodiff.dask
    >>> y = np.sin(0.01 * np.arange(1000.0)).reshape(2, 500)
    >>> kw = dict(lambda1=20.0, lambda2=200.0, alpha=0.9)
    >>> r = homodiff.dask.differentiate(da.from_array(y, chunks=(1, 128)), 0.01, **kw)
    >>> bool(np.array_equal(r.velocity.compute(), homodiff.differentiate(y, 0.01, **kw).velocity))
    True
    """
    if "out" in params:
        raise TypeError("homodiff.dask.differentiate() does not take out= (its outputs are "
                        "dask arrays)")
    return _graph(_np_differentiate, "differentiate", x, h, t, axis, state, params)


def cascade(x: Any, h: float | None = None, *, t: Any = None, stages: Any,
            axis: int | None = None, state: Any = None) -> DaskResult:
    """:func:`homodiff.cascade` of a dask array, lazily (see :func:`differentiate`).

    ``derivatives`` is ``(1 + total order,) + x.shape``: position, velocity,
    acceleration, ...
    """
    return _graph(_np_cascade, "cascade", x, h, t, axis, state, {"stages": stages})


# ------------------------------------------------------------------ the tuner


def _cluster_map(client: Any) -> Callable:
    """The hook of homodiff.tune._population: ``run(func, chunks, *shared)``
    -> ``[func(c, *shared) for c in chunks]``, each call a task on ``client``'s
    cluster. The shared arguments (the signal, the objective) are sent to the
    workers once per tuning: the tuner passes the same objects to every
    population, so they are kept (with their data on the cluster) while the
    hook lives."""
    sent: dict[int, tuple] = {}  # id -> (the object, kept alive; its future)

    def ref(s: Any) -> Any:
        if not (isinstance(s, np.ndarray) or callable(s)):
            return s
        hit = sent.get(id(s))
        if hit is None:
            hit = sent[id(s)] = (s, client.scatter(s, broadcast=True, hash=False))
        return hit[1]

    def run(func: Callable, chunks: list, *shared: Any) -> list:
        refs = [ref(s) for s in shared]
        futures = client.map(func, chunks, *[[r] * len(chunks) for r in refs], pure=False)
        return client.gather(futures)

    return run


@contextlib.contextmanager
def population_on(client: Any):
    """Within the block, the tuner's population evaluations (every
    :func:`homodiff.tune` call: grid and polls) run as tasks of ``client``
    (a ``dask.distributed.Client``), one per chunk of parameter sets; the
    losses, hence the choice, are the same as on the local threads.

    Example (needs a running cluster; :func:`tune` is this block around
    :func:`homodiff.tune`, tested in tests/test_dask.py)::

        with homodiff.dask.population_on(client):
            res = homodiff.tune(y, h)
    """
    from .tune import _population
    token = _population.REMOTE.set(_cluster_map(client))
    try:
        yield
    finally:
        _population.REMOTE.reset(token)


def tune(y: Any, h: float | None = None, *, client: Any = None, **kw: Any):
    """:func:`homodiff.tune` with its population evaluation on ``client``'s
    cluster (local threads when ``client`` is None). A dask ``y`` is computed
    first (the tuner reads the whole signal)."""
    from .tune import tune as _tune
    if isinstance(y, da.Array):
        y = y.compute()
    if client is None:
        return _tune(y, h, **kw)
    with population_on(client):
        return _tune(y, h, **kw)
