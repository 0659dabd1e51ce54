"""Streaming objects of the family: one sample at a time (a control loop),
over the same C step as the batch call."""

from __future__ import annotations

import math
import threading
from typing import Any

import numpy as np

from .. import _core
from ..differentiators import _check_dtype, _check_state_dtype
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
        if isinstance(h, (bool, np.bool_)) or not isinstance(h, (int, float, np.number)):
            raise TypeError(f"h must be a real number in (0, inf), got {h!r}")
        if not (float(h) > 0 and math.isfinite(float(h))):
            raise ValueError(f"h must be finite and in (0, inf), got {h!r}")
        self._h = float(h)
        self._params = resolve(method, order=order, **params)
        if channels is None:
            ch: tuple[int, ...] = ()
        else:
            ch = (int(channels),) if np.ndim(channels) == 0 else tuple(int(c) for c in channels)
            if any(c < 1 for c in ch):
                raise ValueError(f"channels must be positive, got {channels!r}")
        self._channels = ch
        C = math.prod(ch)
        self._bank = new_bank(self._params.row(self._h)[None, :].repeat(C, 0), self._dtype)
        self._out = np.empty((self._bank.rows, C), dtype=self._dtype)
        self._lock = threading.Lock()
        if state is not None:
            self.state = state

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
        """One sample (scalar or shaped ``channels``) -> z_0 ... z_n."""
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
                self._bank.step_dt(yv, float(dt), self._out)
            res = self._out[: self._params.order + 1].copy()
        return res.reshape((self._params.order + 1,) + self._channels)

    def __repr__(self) -> str:
        return (f"Differentiator(h={self._h!r}, channels={self._channels or None}, "
                f"{self._params.as_dict()})")
