"""The family's saved state and diagnostics: what carries a pass over to the
next chunk (chunked processing equals one pass), its validation and
pickling."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import _core
from .params import MAX_STATES, FamilyParams

_REALS = int(_core.FAMILY_REALS)
_COUNTS = int(_core.FAMILY_COUNTS)
_U64_MAX = np.iinfo(np.uint64).max


def _ro(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class FamilyState:
    """State of a family differentiator over channels shaped ``channels``.

    ``z`` (``channels + (order + 1,)``): the estimates z_0 ... z_n;
    ``w`` (``channels + (n_filter,)``): the filtering states; ``gap``: time of
    rejected samples not yet added to a period; ``started``; the counters
    ``steps``, ``rejected``, ``saturated`` and ``inside``
    (``channels + (order + 1,)``, steps inside projectors 1 ... q at once).
    ``h`` is the nominal period of the pass (NaN with timestamps) and
    ``t_last`` its last timestamp (NaN without). ``dtype`` is the precision
    of the pass ('float64' or 'float32', ``dtype=``; the values are exact in
    the float64 fields); a state carries over to a pass of the same
    precision only. Arrays are read-only.
    """

    params: FamilyParams
    channels: tuple[int, ...]
    h: float
    t_last: float
    z: np.ndarray
    w: np.ndarray
    gap: np.ndarray
    started: np.ndarray
    steps: np.ndarray
    rejected: np.ndarray
    saturated: np.ndarray
    inside: np.ndarray
    dtype: str = "float64"
    _packed: Any = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        p = self.params
        if not isinstance(p, FamilyParams):
            raise TypeError(f"state: params must be FamilyParams, got {type(p).__name__}")
        ch = tuple(int(c) for c in self.channels)
        object.__setattr__(self, "channels", ch)
        if self.dtype not in ("float64", "float32"):
            raise ValueError(f"state: dtype must be 'float64' or 'float32', got {self.dtype!r}")
        want = {"z": ch + (p.order + 1,), "w": ch + (p.n_filter,), "gap": ch,
                "started": ch, "steps": ch, "rejected": ch, "saturated": ch,
                "inside": ch + (p.order + 1,)}
        for name, shape in want.items():
            v = np.asarray(getattr(self, name))
            if v.shape != shape:
                raise ValueError(f"state: {name} must be shaped {shape}, got {v.shape}")
            if name in ("z", "w", "gap"):
                v = np.array(v, dtype=np.float64)
                if not np.isfinite(v).all():
                    raise ValueError(f"state: {name} must be finite")
                if name == "gap" and (v < 0).any():
                    raise ValueError("state: gap must be >= 0")
            elif name == "started":
                if v.dtype != np.bool_:
                    raise ValueError(f"state: started must be a bool array, got dtype "
                                     f"{v.dtype}")
                v = np.array(v)
            else:
                if v.dtype.kind not in "iu" or (v.size and (v.min() < 0)):
                    raise ValueError(f"state: {name} must hold non-negative integers")
                v = np.array(v, dtype=np.uint64)
            object.__setattr__(self, name, _ro(v))

    def __getstate__(self) -> dict:
        d = dict(self.__dict__)
        d["_packed"] = None
        return d

    def __setstate__(self, d: dict) -> None:
        self.__dict__.update(d)
        for k in ("z", "w", "gap", "started", "steps", "rejected", "saturated", "inside"):
            a = np.array(self.__dict__[k])
            self.__dict__[k] = _ro(a)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, FamilyState):
            return NotImplemented
        same_f = lambda a, b: (a == b) or (math.isnan(a) and math.isnan(b))  # noqa: E731
        return (self.params == other.params and self.channels == other.channels
                and self.dtype == other.dtype and same_f(self.h, other.h) and same_f(self.t_last, other.t_last)
                and all(np.array_equal(getattr(self, k), getattr(other, k))
                        for k in ("z", "w", "gap", "started", "steps", "rejected",
                                  "saturated", "inside")))

    @property
    def array_shape(self) -> tuple[int, ...]:
        return self.channels

    @property
    def channel_shape(self) -> tuple[int, ...]:
        return self.channels

    kind = "family"  # (the seeds' State has "differentiator" or "cascade")

    @property
    def method(self) -> str:
        return self.params.method

    @property
    def diagnostics(self) -> "FamilyDiagnostics":
        return FamilyDiagnostics(self.steps, self.rejected, self.saturated, self.inside,
                                 self.params.method == "sihd")


@dataclass(frozen=True)
class FamilyDiagnostics:
    """Counters per channel since the state's start: ``steps`` (accepted
    samples), ``rejected``, ``saturated``, ``inside`` (channels +
    (order + 1,): steps with e inside projectors 1 ... q at once; sihd
    only, else zeros); ``share_inside`` = inside / steps (NaN before any
    step or for a scheme without projectors)."""

    steps: np.ndarray
    rejected: np.ndarray
    saturated: np.ndarray
    inside: np.ndarray
    has_projector: bool
    #: Health of a batch call's velocity (homodiff._inputs.health, as for the
    #: seeds' Diagnostics): set on ``result.diagnostics``, None on a state's.
    variation_ratio: np.ndarray | None = None
    chattering: np.ndarray | None = None
    diverged: np.ndarray | None = None

    @property
    def share_inside(self) -> np.ndarray:
        s = np.asarray(self.steps, dtype=float)[..., None]
        with np.errstate(invalid="ignore", divide="ignore"):
            r = np.asarray(self.inside, dtype=float) / s
        if not self.has_projector:
            r = np.full_like(r, np.nan)
        return r


def pack(st: FamilyState) -> tuple[np.ndarray, np.ndarray]:
    """State -> the binding's (reals, counts) arrays, (channels, ...)."""
    C = math.prod(st.channels)
    n1 = st.params.order + 1
    nf = st.params.n_filter
    reals = np.zeros((C, _REALS))
    counts = np.zeros((C, _COUNTS), dtype=np.uint64)
    reals[:, :n1] = st.z.reshape(C, n1)
    reals[:, MAX_STATES:MAX_STATES + nf] = st.w.reshape(C, nf)
    reals[:, 2 * MAX_STATES] = st.gap.reshape(C)
    counts[:, 0] = st.started.reshape(C)
    counts[:, 1] = st.steps.reshape(C)
    counts[:, 2] = st.rejected.reshape(C)
    counts[:, 3] = st.saturated.reshape(C)
    counts[:, 4:4 + n1] = st.inside.reshape(C, n1)
    return reals, counts


def unpack(reals: np.ndarray, counts: np.ndarray, params: FamilyParams,
           channels: tuple[int, ...], h: float, t_last: float,
           dtype: str = "float64") -> FamilyState:
    n1 = params.order + 1
    nf = params.n_filter
    ch = tuple(channels)
    return FamilyState(
        params=params, channels=ch, h=h, t_last=t_last, dtype=dtype,
        z=reals[:, :n1].reshape(ch + (n1,)),
        w=reals[:, MAX_STATES:MAX_STATES + nf].reshape(ch + (nf,)),
        gap=reals[:, 2 * MAX_STATES].reshape(ch),
        started=counts[:, 0].astype(bool).reshape(ch),
        steps=counts[:, 1].reshape(ch), rejected=counts[:, 2].reshape(ch),
        saturated=counts[:, 3].reshape(ch), inside=counts[:, 4:4 + n1].reshape(ch + (n1,)))
