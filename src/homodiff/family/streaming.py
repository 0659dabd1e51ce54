"""Streaming objects of the family: one sample at a time (a control loop),
over the same C step as the batch call: :class:`Differentiator` (one
family method) and :class:`MixedCascade` (a cascade mixing family stages of
any order with the seeds' methods; built by ``homodiff.Cascade``)."""

from __future__ import annotations

import math
import numbers
import threading
from typing import Any

import numpy as np

from .. import _core
from ..differentiators.checks import (_channel_shape, _check_dt, _check_dtype,
                                      _check_state_dtype, _real)
from ..differentiators.params import _STAGE_KEYS, _check_h, _make_stage
from ..differentiators.results import CascadeEstimate
from ..differentiators.streaming import Cascade as _Cascade
from ..differentiators.streaming import _Streaming
from .batch import new_bank
from .params import FamilyParams, resolve
from .state import FamilyState, pack, unpack


class Differentiator:
    """An arbitrary-order differentiator fed one sample at a time.

    ``Differentiator(method="taylor", order=2, h=1e-3, L=10.0)``; the
    parameters are those of :func:`homodiff.differentiate` (``gains=``,
    ``L``, ``omega`` with ``amplitude``, ``alpha``, ``theta``, ``flags``,
    ``n_filter``, ``r``). ``update(y)`` consumes one sample (a scalar, or an
    array shaped ``channels``) and returns all derivatives z_0 ... z_n, an
    array shaped ``(order + 1,) + channels``. ``update(y, dt=...)`` gives the
    sample's own period (irregular sampling). Safe to share between threads:
    each update is atomic (a lock), so no thread sees another's estimate.
    ``dtype=np.float32`` runs the core's float flavour (float32 estimates).

    >>> import numpy as np, homodiff
    >>> d = homodiff.Differentiator(method="taylor", order=2, h=0.01, L=1.0)
    >>> for k in range(3):
    ...     z = d.update(0.5 * (0.01 * k) ** 2)
    >>> z.shape
    (3,)
    """

    def __init__(self, method: str = "sihd", *, h: float, order: int = 1,
                 channels: Any = None, state: FamilyState | None = None,
                 dtype: Any = np.float64, **params: Any):
        self._dtype = _check_dtype(dtype)
        # h and channels by the rules of the seeds' streaming classes (one
        # check for both: channels=2.5 is refused, not truncated)
        self._h = _check_h(h)
        self._params = resolve(method, order=order, **params)
        ch = _channel_shape(channels) or ()
        self._channels = ch
        C = math.prod(ch)
        self._bank = new_bank(self._params.row(self._h)[None, :].repeat(C, 0), self._dtype)
        self._out = np.empty((self._bank.rows, C), dtype=self._dtype)
        self._lock = threading.Lock()
        if state is not None:
            self.state = state

    #: :class:`homodiff.tune.TuneResult` of :meth:`from_data`, else None.
    tuning = None

    @classmethod
    def from_data(cls, y: Any, h: float | None = None, *, method: str = "sihd",
                  order: int = 1, t: Any = None, axis: int = -1, channels: Any = None,
                  state: FamilyState | None = None, dtype: Any = np.float64,
                  **options: Any) -> "Differentiator":
        """A streaming differentiator with gains tuned on recorded data ``y``:
        the default of ``differentiate(y, h, method=method, order=order)``
        without gains (:func:`homodiff.tune.default_params` at that order),
        as the seeds' classes' ``from_data``. ``options``: pinned ``alpha``,
        ``theta`` and the tuner's ``objective``, ``cutoff``, ``reference``,
        ``budget``. ``h``: the stream's period (with ``t`` only: the median
        period of ``t``). A ``y`` with channels gives one joint set and,
        unless ``channels`` is given, an object with those channels. The
        choice is in ``obj.tuning``."""
        from ..tune import default_params
        if channels is None and np.ndim(y) > 1:  # one joint set for y's channels
            channels = tuple(np.delete(np.shape(y), axis))
        p, tuned = default_params(y, h, t=t, method=method, order=order, axis=axis,
                                  **options)
        p.pop("order", None)
        obj = cls(method, h=h if h is not None else tuned.info["h"], order=order,
                  channels=channels, state=state, dtype=dtype, **p)
        obj.tuning = tuned
        return obj

    @classmethod
    def from_params(cls, params: FamilyParams, *, h: float, channels: Any = None
                    ) -> "Differentiator":
        """From a FamilyParams (e.g. ``tune(...).params``'s resolved form)."""
        return cls(h=h, channels=channels, **params.as_dict())

    @property
    def params(self) -> FamilyParams:
        return self._params

    @property
    def h(self) -> float:
        return self._h

    @property
    def order(self) -> int:
        return self._params.order

    @property
    def dtype(self) -> np.dtype:
        """Precision of the recursion and the estimates (``dtype=``)."""
        return self._dtype

    def reset(self) -> None:
        """Back to the fresh state (not started, counters cleared)."""
        with self._lock:
            self._bank.reset()

    @property
    def state(self) -> FamilyState:
        C = math.prod(self._channels)
        reals = np.empty((C, int(_core.FAMILY_REALS)))
        counts = np.empty((C, int(_core.FAMILY_COUNTS)), dtype=np.uint64)
        with self._lock:
            self._bank.dump(reals, counts)
        return unpack(reals, counts, self._params, self._channels, self._h, math.nan,
                      self._dtype.name)

    @state.setter
    def state(self, st: FamilyState) -> None:
        if not isinstance(st, FamilyState):
            raise TypeError(f"state must be a FamilyState, got {type(st).__name__}")
        if st.params != self._params or st.channels != self._channels:
            raise ValueError("state: parameters or channels differ from this differentiator's")
        _check_state_dtype(st.dtype, self._dtype)
        with self._lock:
            self._bank.load(*pack(st))

    @property
    def diagnostics(self):
        return self.state.diagnostics

    def update(self, y: Any, dt: float | None = None) -> np.ndarray:
        """One sample (scalar or shaped ``channels``) -> z_0 ... z_n.

        ``dt``: the period since the previous sample, in (0, inf) (irregular
        sampling); default the nominal ``h``; unread for the first sample. A
        bad ``dt`` is refused before anything runs, the first sample's too,
        as in the seeds' streaming classes and as ``differentiate`` refuses a
        bad ``h`` or ``t``: not a real number (a string, a bool, an array of
        several values) is a TypeError, ``<= 0``, NaN or infinite a
        ValueError, both naming ``dt``; the state is left unchanged (the C
        core would count such a period as a rejected sample).
        """
        if dt is not None:
            dt = _check_dt(dt)
        C = math.prod(self._channels)
        yv = np.asarray(y, dtype=self._dtype)
        if yv.shape != self._channels:
            raise ValueError(f"y must be shaped {self._channels} (the channels), got "
                             f"{yv.shape}")
        yv = np.ascontiguousarray(yv.reshape(C))
        with self._lock:
            if dt is None:
                self._bank.step(yv, self._out)
            else:
                self._bank.step_dt(yv, dt, self._out)
            res = self._out[: self._params.order + 1].copy()
        return res.reshape((self._params.order + 1,) + self._channels)

    def __repr__(self) -> str:
        return (f"Differentiator(h={self._h!r}, channels={self._channels or None}, "
                f"{self._params.as_dict()})")


# --------------------------------------------------------------------------
# streaming cascade whose stages may be family methods of any order

#: differentiate()'s family-only keywords and their defaults (a seeds' stage
#: may repeat a default, as in the batch call).
_FAMILY_ONLY = {"order": 1, "gains": None, "L": None, "omega": None, "amplitude": None,
                "flags": True, "n_filter": 0, "r": None}


def _seeds_stage(s: dict, i: int, h: float, shape: tuple[int, ...] | None,
                 dtype: Any = np.float64):
    """A seeds' two-state stage of a mixed cascade: the seeds' streaming
    object over the C differentiator step (the step of ``differentiate``)."""
    where = f"stages[{i}]: "
    for k, v in s.items():
        if k in _STAGE_KEYS:
            continue
        if k not in _FAMILY_ONLY:
            raise TypeError(f"{where}unexpected parameter {k!r}")
        if v is not _FAMILY_ONLY[k] and v != _FAMILY_ONLY[k]:
            raise ValueError(f"{where}{k} is read by the family methods only; got {k}={v!r} "
                             f"for method {s.get('method', 'sihd2')!r}")
    stage = _make_stage(s.get("method", "sihd2"), s.get("lambda1"), s.get("lambda2"),
                        s.get("alpha"), s.get("mu"), s.get("theta"), h, where, "Cascade")
    obj = object.__new__(_Streaming)
    obj._setup(h, (stage,), shape, None, dtype=dtype)
    return obj


def _stage_of(obj: Any) -> Any:
    return obj.params if isinstance(obj, Differentiator) else obj.stages[0]


class MixedCascade(_Cascade):
    """Streaming cascade whose stages may be family methods of any order,
    mixed with the seeds' two-state methods: what ``homodiff.Cascade(h,
    stages=...)`` builds when a stage is a family stage (cascade.is_mixed).

    The rules of the batch :func:`homodiff.cascade` with such stages
    (family/cascade.py): stage 0 reads ``y``, stage i > 0 the highest
    derivative of stage i-1; a sample stage 0 rejects (NaN, infinite,
    masked) is rejected by every stage. Each stage steps with its own
    streaming object (:class:`Differentiator` for a family stage, the seeds'
    streaming step for the others), so every recursion is the C step the
    batch pass runs: ``update`` sample by sample equals the batch cascade
    bit for bit. A seeds' stage needs its gains (no tuning on a stream).

    ``update(y, dt=None)`` returns a :class:`homodiff.CascadeEstimate`:
    ``derivatives`` are stage 0's z_0 ... z_{n_0}, then stage i's z_1 ...
    z_{n_i} (floats for a scalar object, arrays shaped ``channels`` else).
    ``state`` is a :class:`homodiff.family.cascade.CascadeState`, the type of
    the batch result's state (either continues the other).

    >>> import homodiff
    >>> c = homodiff.Cascade(h=0.01, stages=[dict(method="taylor", order=2, L=5.0),
    ...                                      dict(method="sihd2", lambda1=30.0,
    ...                                           lambda2=300.0, alpha=0.9)])
    >>> len(c.update(1.0).derivatives)
    4
    """

    def __init__(self, h: float, *, stages: Any, channels: Any = None,
                 state: Any = None, dtype: Any = np.float64):
        from .cascade import check_stages, stage_is_family

        check_stages(stages, None)
        dt = _check_dtype(dtype)
        hv = _check_h(h)
        shape = _channel_shape(channels)
        self._h = hv
        self._scalar = shape is None
        self._chan = () if shape is None else shape
        runners = []
        for i, s in enumerate(stages):
            if stage_is_family(s) or "order" in s:
                kw = dict(s)
                method = kw.pop("method", "sihd2")
                try:
                    runners.append(Differentiator(method, h=hv, channels=shape, dtype=dt,
                                                  **kw))
                except (TypeError, ValueError) as exc:
                    raise type(exc)(f"stages[{i}]: {exc}") from None
            else:
                runners.append(_seeds_stage(s, i, hv, shape, dt))
        self._runners = tuple(runners)
        self._family = tuple(isinstance(r, Differentiator) for r in runners)
        self._stages = tuple(_stage_of(r) for r in runners)
        self._mlock = threading.Lock()
        if state is not None:
            self.state = state

    @property
    def order(self) -> int:
        """The highest derivative (the sum of the stages' orders)."""
        return sum(r.order if f else 1 for r, f in zip(self._runners, self._family))

    def reset(self) -> None:
        """Every stage back to its fresh state."""
        with self._mlock:
            for r in self._runners:
                r.reset()

    @property
    def state(self):
        from .cascade import CascadeState

        with self._mlock:
            return CascadeState(tuple(r.state for r in self._runners))

    @state.setter
    def state(self, st: Any) -> None:
        from .cascade import CascadeState, check_stages

        if not isinstance(st, CascadeState):
            raise TypeError(f"state must be the CascadeState of a mixed cascade "
                            f"(result.state or obj.state), got {type(st).__name__}")
        check_stages([{}] * len(self._runners), st)
        with self._mlock:
            old = [r.state for r in self._runners]
            for i, (r, s) in enumerate(zip(self._runners, st.stages)):
                try:
                    r.state = s
                except (TypeError, ValueError) as exc:
                    for rr, o in zip(self._runners[:i], old):  # nothing half-loaded
                        rr.state = o
                    raise type(exc)(f"state.stages[{i}]: {exc}") from None

    @property
    def diagnostics(self) -> tuple:
        """Per stage: that stage's counters since the start."""
        return self.state.diagnostics

    def update(self, y: Any, dt: float | None = None):
        """One sample (a real number, or an array shaped ``channels``) ->
        CascadeEstimate; ``dt`` the period since the previous sample, in
        (0, inf), given to every stage (default the nominal ``h``)."""
        from .. import _inputs
        from .cascade import derivatives_of

        if dt is not None:
            dt = _check_dt(dt)
        y = _inputs.unmask(y)
        if self._scalar:
            if isinstance(y, (bool, np.bool_)) or not isinstance(y, (numbers.Real, np.ndarray)):
                raise TypeError(f"y must be a real number for a scalar Cascade, got {y!r}")
            if isinstance(y, np.ndarray) and y.shape != ():
                raise ValueError(f"y must be a scalar (channels=None), got shape {y.shape}")
            inp: Any = _real("y", y)
            rejected: Any = not math.isfinite(inp)
        else:
            inp = np.asarray(y)
            if inp.dtype.kind not in "fiu":
                raise TypeError(f"y must hold real numbers, got dtype {inp.dtype}")
            if inp.shape != self._chan:
                raise ValueError(f"y must be shaped {self._chan} (channels), got {inp.shape}")
            inp = np.asarray(inp, dtype=np.float64)
            rejected = ~np.isfinite(inp)
        outs = []
        with self._mlock:
            for r, fam in zip(self._runners, self._family):
                z = r.update(inp, dt)
                if self._scalar:
                    z = [float(v) for v in z]
                    inp = math.nan if rejected else z[-1]
                else:
                    z = list(z)
                    inp = np.where(rejected, np.nan, z[-1])
                outs.append(z)
        d = tuple(derivatives_of(outs))
        return CascadeEstimate(d[0], d[1], d[2] if len(d) > 2 else None, d)

    def __repr__(self) -> str:
        return (f"Cascade(h={self._h!r}, stages={[s.as_dict() for s in self._stages]!r}, "
                f"channels={self.channels!r})")
