"""Discretized homogeneous differentiators: batch and streaming API.

Every recursion runs in the C core (``core/``, through the binding
``homodiff._core``); this module is the policy around it: axes and dtypes,
parameter validation (the C core's ``init`` decides what is valid, this module
words the message), timestamps, saved states and diagnostics.

The continuous differentiator that every method discretizes is ([S] eq. 7)::

    z1' = z2 + k1 |e|^alpha sign(e),   z2' = k2 |e|^(2 alpha - 1) sign(e),
    e = y - z1,   k1 = lambda1 * mu,   k2 = lambda2 * mu**2.

Seeds: [S] slides (SIHD-1/SIHD-2 on the CRAFT robot), [M] Mechanics &
Industry 2024 (SIHD-2 cascaded on CRAFT), [P] pneumatic actuator paper (E2D,
SIDES, SIDL, SIDP, SIDMP). Every step is written out in ``docs/methods.md``.

Conventions shared by every entry point:

* one step consumes the newest sample ``y_k`` and returns the estimate
  available at ``t_k``; the first accepted sample sets ``z1 = y_0``,
  ``z2 = 0`` (default start);
* a NaN or infinite sample is *rejected* (counted in the diagnostics): the
  estimate is left untouched and the output is its prediction
  ``z1 + gap * z2, z2`` (NaN before the first accepted sample);
* computations are in float64 whatever the input dtype (float32 and integer
  inputs are converted; outputs are float64), unless ``dtype=np.float32`` is
  asked: then the C core's float flavour runs the recursion in float32 and
  the outputs are float32 (accuracy: docs/choosing.md, "float32").
"""

from __future__ import annotations

import functools
import math
import numbers
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.lib.array_utils import normalize_axis_index

from . import _core, _inputs

__all__ = [
    "METHODS",
    "PARAMETER_RANGES",
    "StageParams",
    "State",
    "Diagnostics",
    "DiffResult",
    "Estimate",
    "CascadeEstimate",
    "differentiate",
    "cascade",
    "method_info",
    "BD",
    "E2D",
    "Implicit",
    "SIDES",
    "SIDL",
    "SIDP",
    "SIDMP",
    "SIHD1",
    "SIHD2",
    "Cascade",
]

_STATUS = dict(_core.STATUS)

# dtype kinds accepted as real numbers: those of np.floating and np.integer
# (float, signed, unsigned; timedelta64 'm' subclasses np.signedinteger), not
# bool, complex, object, strings or datetime64
_REAL_KINDS = frozenset("fium")

#: Method names accepted by ``method=`` (the C core's ``hd_method_name``).
METHODS: tuple[str, ...] = tuple(_core.method_name(i) for i in range(_core.METHOD_COUNT))
_METHOD_ID = {name: i for i, name in enumerate(METHODS)}

#: Longest cascade the core supports (velocity, acceleration, jerk, snap).
MAX_STAGES: int = int(_core.CASCADE_MAX_STAGES)

_F64 = np.dtype(np.float64)
_F32 = np.dtype(np.float32)


def _check_dtype(dtype: Any) -> np.dtype:
    """``dtype=`` of every entry point: float64 (the default, the core's double
    flavour) or float32 (its float flavour: the recursion runs in float32)."""
    if dtype is None:
        return _F64
    try:
        dt = np.dtype(dtype)
    except TypeError:
        raise TypeError(f"dtype must be np.float64 or np.float32 (or their names), "
                        f"got {dtype!r}") from None
    if dt != _F64 and dt != _F32:
        raise ValueError(f"dtype must be float64 or float32 (the C core's two flavours), "
                         f"got {dt}")
    return dt


def _check_state_dtype(state_dtype: str, dt: np.dtype) -> None:
    if state_dtype != dt.name:
        raise ValueError(f"state was computed in {state_dtype}, this call uses "
                         f"dtype={dt.name} (a state carries over in its own precision)")


def _f32_params_error(exc: ValueError) -> ValueError:
    return ValueError(f"dtype=float32: {exc} once the parameters are rounded to float32 "
                      "(float32 holds magnitudes from about 1.2e-38 to 3.4e38)")

# The C init codes name the first bad parameter (checked in the order method,
# h, lambda1, lambda2, mu, alpha, theta); the ranges are those of homodiff.h.
_PARAM_ERRORS = {
    _STATUS["ERR_H"]: ("h", "(0, inf)"),
    _STATUS["ERR_LAMBDA1"]: ("lambda1", "(0, inf)"),
    _STATUS["ERR_LAMBDA2"]: ("lambda2", "(0, inf)"),
    _STATUS["ERR_MU"]: ("mu", "(0, inf)"),
    _STATUS["ERR_ALPHA"]: ("alpha", "[0.5, 1]"),
    _STATUS["ERR_THETA"]: ("theta", "[0, 1)"),
}

#: Allowed range of each parameter (the C core's init checks; homodiff.h).
PARAMETER_RANGES: dict[str, str] = {name: rng for name, rng in _PARAM_ERRORS.values()}

_STAGE_KEYS = ("method", "lambda1", "lambda2", "alpha", "mu", "theta")
_KIND_DIFF = "differentiator"
_KIND_CASCADE = "cascade"


# --------------------------------------------------------------------------
# parameters


@dataclass(frozen=True)
class StageParams:
    """Validated parameters of one second-order differentiator.

    Parameters a method does not read are ``None`` (``bd`` reads none of the
    gains; only ``sidp``, ``sidmp``, ``sihd1`` and ``sihd2`` read ``theta``).
    The sampling period is not part of it: it belongs to the call (``h`` or
    ``t``) and to the :class:`State`.
    """

    method: str
    lambda1: float | None = None
    lambda2: float | None = None
    alpha: float | None = None
    mu: float | None = None
    theta: float | None = None

    def as_dict(self) -> dict[str, Any]:
        """The parameters the method reads, as a dict (``method`` included)."""
        return {k: getattr(self, k) for k in _STAGE_KEYS if getattr(self, k) is not None}

    def _c_args(self) -> tuple[int, float, float, float, float, float]:
        # unused parameters are not read (nor validated) by the C core
        def v(x: float | None) -> float:
            return 0.0 if x is None else x

        return (_METHOD_ID[self.method], v(self.lambda1), v(self.lambda2), v(self.mu),
                v(self.alpha), v(self.theta))


@functools.lru_cache(maxsize=None)
def _info(name: str) -> tuple[bool, bool, bool]:
    i = _METHOD_ID[name]
    return bool(_core.uses_gains(i)), bool(_core.uses_theta(i)), bool(_core.has_projector(i))


def gains_missing(method: Any, lambda1: Any = None, lambda2: Any = None) -> bool:
    """The package's one rule for "no gains given": a seeds' method that reads
    gains, with neither ``lambda1`` nor ``lambda2``. Then the one default
    applies (homodiff.tune.default_params: tuned on the data), in
    :func:`differentiate`, ``homodiff run``, ``compare`` and ``report``."""
    if not isinstance(method, str):
        return False
    m = method.strip().lower()
    return (m in _METHOD_ID and _info(m)[0] and lambda1 is None and lambda2 is None)


def method_info(method: str, *, family: bool | None = None) -> dict[str, Any]:
    """What a method reads and reports, from the C core.

    Parameters
    ----------
    method : str
        One of :data:`METHODS`, or a scheme of the arbitrary-order family
        (``homodiff.family.SCHEMES``).
    family : bool, optional
        ``implicit`` names both a seeds' method and a family scheme: by
        default it is the seeds'; ``family=True`` describes the family's.

    Returns
    -------
    dict
        ``uses_gains`` (lambda1, lambda2, alpha, mu), ``uses_theta``,
        ``has_projector`` (diagnostics inside SD and SD' are meaningful).
        For a family scheme: ``family`` (True), ``title``, ``source``,
        ``note``, ``uses_gains`` (gains, L or omega with amplitude),
        ``uses_theta``, ``has_projector`` and ``parameters``: for each
        parameter it reads, its ``range``, ``default`` and ``meaning``
        (``homodiff.family.params.describe``).

    Examples
    --------
    >>> method_info("sihd2")
    {'method': 'sihd2', 'uses_gains': True, 'uses_theta': True, 'has_projector': True}
    >>> method_info("bd")["uses_gains"]
    False
    >>> sorted(method_info("taylor")["parameters"])
    ['L', 'alpha', 'amplitude', 'gains', 'omega', 'order']
    """
    from .family import params as _fparams  # (the family imports this module)

    key = method.strip().lower() if isinstance(method, str) else None
    if family or (family is None and key in _fparams.SCHEMES and key not in _METHOD_ID):
        if key not in _fparams.SCHEMES:
            raise ValueError(f"method must be one of {', '.join(_fparams.SCHEMES)} with "
                             f"family=True; got {method!r}")
        return _fparams.describe(key)
    if isinstance(method, str) and key not in _METHOD_ID and family is None:
        raise ValueError(f"method must be one of {', '.join(METHODS)} or of the family "
                         f"{', '.join(_fparams.SCHEMES)}; got {method!r}")
    name = _method_name(method)
    gains, theta, proj = _info(name)
    return {"method": name, "uses_gains": gains, "uses_theta": theta, "has_projector": proj}


def _method_name(method: Any, where: str = "") -> str:
    if not isinstance(method, str):
        raise TypeError(f"{where}method must be a string, one of {', '.join(METHODS)}; "
                        f"got {method!r}")
    name = method.strip().lower()
    if name not in _METHOD_ID:
        raise ValueError(f"{where}method must be one of {', '.join(METHODS)}; got {method!r}")
    return name


def _real(name: str, value: Any, where: str = "") -> float:
    """A real number parameter as a Python float (TypeError otherwise)."""
    if type(value) is float:  # fast path (streaming updates)
        return value
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.ndarray)):
        raise TypeError(f"{where}{name} must be a real number, got {value!r}")
    if isinstance(value, np.ndarray):
        if value.ndim != 0 or not np.issubdtype(value.dtype, np.number) \
                or np.issubdtype(value.dtype, np.complexfloating):
            raise TypeError(f"{where}{name} must be a real number, got an array shaped "
                            f"{value.shape} of {value.dtype}")
        value = value[()]
    try:
        return float(value)
    except OverflowError:
        raise ValueError(f"{where}{name} is too large for a float64: {value!r}") from None


def _raise_status(status: int, values: dict[str, Any], where: str = "") -> None:
    if status >= 0:
        return
    if status in _PARAM_ERRORS:
        name, rng = _PARAM_ERRORS[status]
        raise ValueError(f"{where}{name} must be in {rng}, got {values.get(name)!r}")
    if status == _STATUS["ERR_STAGES"]:
        raise ValueError(f"stages must be 1 to {MAX_STAGES} stages sharing one h")
    raise ValueError(f"{where}invalid parameters: {_core.strerror(status)}")


def _make_stage(method: Any, lambda1: Any, lambda2: Any, alpha: Any, mu: Any, theta: Any,
                h: float, where: str = "", caller: str = "differentiate") -> StageParams:
    """Validates one stage's parameters (types here, ranges by the C init)."""
    name = _method_name(method, where)
    uses_gains, uses_theta, _ = _info(name)
    _refuse_unread(name, uses_gains, uses_theta, where, lambda1=lambda1, lambda2=lambda2,
                   alpha=alpha, mu=mu, theta=theta)
    kw: dict[str, Any] = {"method": name}
    if uses_gains:
        for key, val in (("lambda1", lambda1), ("lambda2", lambda2), ("alpha", alpha)):
            if val is None:
                raise TypeError(f"{caller}() missing required keyword argument {where}'{key}' "
                                f"for method '{name}'")
            kw[key] = _real(key, val, where)
        kw["mu"] = _real("mu", 1.0 if mu is None else mu, where)
    if uses_theta:
        kw["theta"] = _real("theta", 0.0 if theta is None else theta, where)
    stage = StageParams(**kw)
    status = _core.diff_check(*_with_h(stage._c_args(), h))
    _raise_status(status, {"h": h, **kw}, where)
    return stage


def _refuse_unread(name: str, uses_gains: bool, uses_theta: bool, where: str,
                   **given: Any) -> None:
    """A parameter the method does not read, given (not None): ValueError naming it
    (issue 13: never accepted silently, in every entry point)."""
    unread = [k for k, v in given.items() if v is not None
              and not (uses_theta if k == "theta" else uses_gains)]
    if unread:
        raise ValueError(f"{where}method '{name}' does not read {', '.join(unread)}; "
                         f"leave {'it' if len(unread) == 1 else 'them'} out (or pass None)")


def _stream_unread(cls: str, unread: dict) -> dict:
    """Keywords of a streaming class that its method does not take: stage
    parameters (refused by _make_stage with a ValueError naming them) or
    unknown (TypeError, as Python's own)."""
    for k in unread:
        if k not in _STAGE_KEYS or k == "method":
            raise TypeError(f"{cls}() got an unexpected keyword argument {k!r}")
    return unread


def _with_h(args: tuple, h: float) -> tuple:
    method, l1, l2, mu, alpha, theta = args
    return (method, h, l1, l2, mu, alpha, theta)


def _check_h(h: Any) -> float:
    """h alone, checked by the C init (with bd, which reads nothing else)."""
    hv = _real("h", h)
    _raise_status(_core.diff_check(_METHOD_ID["bd"], hv, 0.0, 0.0, 0.0, 0.0, 0.0), {"h": hv})
    return hv


def _stages_from_dicts(stages: Any, h: float, caller: str) -> tuple[StageParams, ...]:
    if isinstance(stages, dict) or not isinstance(stages, (list, tuple)):
        raise TypeError(f"stages must be a list of 1 to {MAX_STAGES} dicts, got {stages!r}")
    if not 1 <= len(stages) <= MAX_STAGES:
        raise ValueError(f"stages must have 1 to {MAX_STAGES} stages, got {len(stages)}")
    out = []
    for i, st in enumerate(stages):
        where = f"stages[{i}]: "
        if isinstance(st, StageParams):
            st = st.as_dict()
        if not isinstance(st, dict):
            raise TypeError(f"{where}each stage must be a dict, got {st!r}")
        unknown = sorted(set(st) - set(_STAGE_KEYS))
        if unknown:
            raise ValueError(f"{where}unknown key(s) {unknown}; allowed: {list(_STAGE_KEYS)} "
                             "(h is common to all stages and given to the call)")
        out.append(_make_stage(st.get("method", "sihd2"), st.get("lambda1"), st.get("lambda2"),
                               st.get("alpha"), st.get("mu"), st.get("theta"), h, where,
                               caller))
    status = _core.cascade_check([s._c_args() for s in out], h)
    _raise_status(status, {"h": h})
    return tuple(out)


# Validated setups of recent calls, keyed by the raw arguments: a call that
# repeats a parameter set (chunked processing, a streaming-like loop of batch
# calls, a tuning loop) skips the validation and the C checks. Only plain
# floats, ints (not bools), strings and None are keys: they have value
# equality consistent with ``_real`` (1 == 1.0 gives the same float); a
# negative-zero float is never a key (it equals 0.0 but prints as -0.0). Only
# successful validations are stored, so errors are unchanged. Bounded: cleared
# when full (a tuning loop with ever new values must not grow it forever).
_SETUP_CACHE: dict = {}
_SETUP_CACHE_MAX = 512
_KEY_TYPES = frozenset((float, int, str, type(None)))


def _keyable(values: tuple) -> bool:
    if not _KEY_TYPES.issuperset(map(type, values)):
        return False
    if 0.0 in values:  # a zero: a key unless it is a float -0.0
        return not any(type(v) is float and v == 0 and math.copysign(1.0, v) < 0
                       for v in values)
    return True


def _cache_put(key: tuple, value: tuple) -> tuple:
    if len(_SETUP_CACHE) >= _SETUP_CACHE_MAX:
        _SETUP_CACHE.clear()
    _SETUP_CACHE[key] = value
    return value


def _diff_setup(method: Any, lambda1: Any, lambda2: Any, alpha: Any, mu: Any, theta: Any,
                h: Any) -> tuple[float, tuple[StageParams, ...], tuple]:
    """h and one stage validated -> (h, stages, arguments of new_diff_bank but channels)."""
    key = (_KIND_DIFF, method, lambda1, lambda2, alpha, mu, theta, h)
    if _keyable(key):
        hit = _SETUP_CACHE.get(key)
        if hit is not None:
            return hit
    else:
        key = None
    hv = _check_h(h)
    stage = _make_stage(method, lambda1, lambda2, alpha, mu, theta, hv)
    value = (hv, (stage,), _with_h(stage._c_args(), hv))
    return value if key is None else _cache_put(key, value)


def _cascade_key(stages: Any, h: Any) -> tuple | None:
    if type(stages) not in (list, tuple) or type(h) not in _KEY_TYPES:
        return None
    parts = [_KIND_CASCADE, h]
    for st in stages:
        if type(st) is not dict:
            return None
        items = tuple(st.items())
        if not _keyable(tuple(st)) or not _keyable(tuple(st.values())):
            return None
        parts.append(items)
    return tuple(parts)


def _cascade_setup(stages: Any, h: Any, caller: str) -> tuple[float, tuple[StageParams, ...],
                                                              tuple]:
    """h and the stages validated -> (h, stages, arguments of new_cascade_bank but channels)."""
    key = _cascade_key(stages, h)
    if key is not None:
        hit = _SETUP_CACHE.get(key)
        if hit is not None:
            return hit
    hv = _check_h(h)
    out = _stages_from_dicts(stages, hv, caller)
    value = (hv, out, ([s._c_args() for s in out], hv))
    return value if key is None else _cache_put(key, value)


# --------------------------------------------------------------------------
# state


_FLOAT_FIELDS = ("z1", "z2", "eps", "gap")
_COUNT_FIELDS = ("steps", "inside_sd", "inside_sd2", "rejected", "saturated")
_ARRAY_FIELDS = _FLOAT_FIELDS + ("started",) + _COUNT_FIELDS
_INT_FIELDS = ("started",) + _COUNT_FIELDS  # the rows of the binding's counts array


@dataclass(frozen=True, eq=False)
class State:
    """Saved state of a differentiator or a cascade, for every channel.

    Returned by :func:`differentiate` / :func:`cascade` (``result.state``) and
    by the streaming objects (``obj.state``); pass it back as ``state=`` to go
    on where it stopped: processing in chunks with the returned state equals
    one pass, bitwise (with timestamps too: the state remembers the last one).
    A batch state can be given to a streaming object and back.

    Arrays are shaped like the channels (``channel_shape``) for a single
    differentiator and ``(n_stages, *channel_shape)`` for a cascade. They are
    read-only; a state pickles. A state built by hand is checked field by
    field: a bad value (a negative, fractional or too large counter, a
    ``started`` that is not a boolean or 0/1, a non-number) is a
    ``ValueError`` naming the field, never a silent cast.

    Attributes
    ----------
    kind : {'differentiator', 'cascade'}
    stages : tuple of StageParams
        One per stage (one for a differentiator).
    h : float
        Nominal sampling period of the calls without timestamps (``h=`` or a
        streaming object); NaN for a state that has only seen timestamps.
        It gives the first period of a timestamped call that follows a call
        without timestamps.
    channel_shape : tuple of int
        ``()`` for one signal.
    z1, z2 : ndarray of float64
        Position and velocity estimates of each stage.
    eps : ndarray of float64
        SIDL posterior error of the previous step (0 for other methods).
    gap : ndarray of float64
        Time of rejected samples since the last accepted one.
    started : ndarray of bool
        False until the first accepted sample.
    steps, inside_sd, inside_sd2, rejected, saturated : ndarray of uint64
        Counters (see :class:`Diagnostics`).
    t_last : float
        Last timestamp processed by a timestamped call, NaN otherwise.
    dtype : {'float64', 'float32'}
        Precision of the run (``dtype=``); a state carries over only to a
        call of the same precision (its values are exact in the fields'
        float64).
    """

    kind: str
    stages: tuple[StageParams, ...]
    h: float
    channel_shape: tuple[int, ...]
    z1: np.ndarray
    z2: np.ndarray
    eps: np.ndarray
    gap: np.ndarray
    started: np.ndarray
    steps: np.ndarray
    inside_sd: np.ndarray
    inside_sd2: np.ndarray
    rejected: np.ndarray
    saturated: np.ndarray
    t_last: float = math.nan
    dtype: str = "float64"

    def __post_init__(self) -> None:
        if self.kind not in (_KIND_DIFF, _KIND_CASCADE):
            raise ValueError(f"kind must be '{_KIND_DIFF}' or '{_KIND_CASCADE}', "
                             f"got {self.kind!r}")
        stages = tuple(self.stages)
        if not stages or not all(isinstance(s, StageParams) for s in stages):
            raise TypeError("stages must be a non-empty tuple of StageParams")
        if self.kind == _KIND_DIFF and len(stages) != 1:
            raise ValueError("a differentiator state has exactly one stage")
        chan = tuple(int(c) for c in self.channel_shape)
        object.__setattr__(self, "stages", stages)
        object.__setattr__(self, "channel_shape", chan)
        hv = _real("h", self.h)
        if not (math.isnan(hv) or (math.isfinite(hv) and hv > 0.0)):
            raise ValueError(f"state h must be in (0, inf) or NaN, got {self.h!r}")
        object.__setattr__(self, "h", hv)
        object.__setattr__(self, "t_last", _inputs.state_float("t_last", self.t_last))
        if self.dtype not in ("float64", "float32"):
            raise ValueError(f"state dtype must be 'float64' or 'float32', got {self.dtype!r}")
        shape = self.array_shape
        for name in _ARRAY_FIELDS:  # checked: a bad value is a ValueError naming the field
            arr = _inputs.state_array(name, getattr(self, name),
                                      "real" if name in _FLOAT_FIELDS
                                      else "flag" if name == "started" else "count")
            if arr.shape != shape:
                raise ValueError(f"state field {name} must be shaped {shape}, got {arr.shape}")
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)

    def __getstate__(self) -> dict:  # pickling: the fields (not the private packed copy)
        return {k: v for k, v in self.__dict__.items() if k != "_packed"}

    def __setstate__(self, d: dict) -> None:  # unpickling: arrays read-only again
        for name, val in d.items():
            if isinstance(val, np.ndarray):
                val.flags.writeable = False
            object.__setattr__(self, name, val)

    @property
    def array_shape(self) -> tuple[int, ...]:
        """Shape of every field array."""
        if self.kind == _KIND_DIFF:
            return self.channel_shape
        return (len(self.stages),) + self.channel_shape

    @property
    def method(self) -> str | tuple[str, ...]:
        """Method name (a tuple of names for a cascade)."""
        if self.kind == _KIND_DIFF:
            return self.stages[0].method
        return tuple(s.method for s in self.stages)

    def __eq__(self, other: object) -> bool:
        """Bitwise equality of every field (NaN equals NaN)."""
        if not isinstance(other, State):
            return NotImplemented
        if (self.kind, self.stages, self.channel_shape) != (other.kind, other.stages,
                                                            other.channel_shape):
            return False
        if np.float64(self.h).tobytes() != np.float64(other.h).tobytes():
            return False
        if np.float64(self.t_last).tobytes() != np.float64(other.t_last).tobytes():
            return False
        if self.dtype != other.dtype:
            return False
        return all(getattr(self, n).tobytes() == getattr(other, n).tobytes()
                   for n in _ARRAY_FIELDS)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (f"State(kind={self.kind!r}, method={self.method!r}, h={self.h!r}, "
                f"channel_shape={self.channel_shape}, started={int(self.started.sum())}/"
                f"{self.started.size}, t_last={self.t_last!r})")

    @functools.cached_property
    def diagnostics(self) -> "Diagnostics":
        """The counters of this state as :class:`Diagnostics`."""
        return Diagnostics._from_state(self)


@dataclass(frozen=True)
class Diagnostics:
    """Counters of a run, per channel (and per stage for a cascade).

    Counted since the state's start, so chunks carried over with ``state=``
    give the same diagnostics as one pass.

    Attributes
    ----------
    share_sd : ndarray of float64
        Share of steps with the error inside the sliding domain SD
        (``inside_1``: ``(1 - theta) |e|^(1 - alpha) < lambda1 mu h``, docs/methods.md,
        [S] eq. 11). NaN for methods without a projector or without steps.
        For SIHD-1/SIHD-2, 0 means the velocity never moved: the lock-up of
        docs/methods.md (``|y' - z2|`` too large for the gains); retune (larger
        ``lambda1`` or ``mu``, smaller ``theta``).
    share_sd2 : ndarray of float64
        Share of steps inside SD and SD' (both projectors unsaturated).
    steps : ndarray of uint64
        Accepted samples.
    rejected : ndarray of uint64
        Rejected samples (NaN or infinite).
    saturated : ndarray of uint64
        Steps where a value overflowed and was clamped to the largest finite
        number (e.g. a diverging explicit Euler); should be 0.
    inside_sd, inside_sd2 : ndarray of uint64
        The raw counts behind the shares.
    variation_ratio : ndarray of float64 or None
        Health of the estimates of one batch call (``result.diagnostics``
        only; None for a state's or a streaming object's), judged over the
        second half of the call's samples (at least 200 in the call, else
        NaN; each chunk of a chunked run is judged on its own): the total
        variation of the derivative estimate over that of the data's own
        backward difference (for stage i > 0 of a cascade, the data are the
        velocity of stage i-1). 1 for the backward difference, below 1 for a
        smoothing differentiator.
    chattering : ndarray of bool or None
        The estimate oscillates far more than the data: ``variation_ratio``
        above 4, turning back in at least a quarter of the steps, by at
        least 5% of the data's steepest slope per step, and not decaying.
        E.g. E2D with ``h k1`` too large (retune: smaller gains or ``h``),
        or the super-twisting SIDES at a coarse ``h``.
    diverged : ndarray of bool or None
        The estimate's magnitude over the second half exceeds 100 times the
        data's steepest backward difference and the estimate the call started
        from, and does not decay: the numbers are not a derivative of the
        data (``saturated`` counts only the overflows). The thresholds and
        their reasons: ``homodiff._inputs`` (``CHATTER_RATIO``,
        ``REVERSAL_SHARE``, ``CHATTER_AMPLITUDE``, ``DIVERGE_FACTOR``).
    """

    share_sd: np.ndarray
    share_sd2: np.ndarray
    steps: np.ndarray
    rejected: np.ndarray
    saturated: np.ndarray
    inside_sd: np.ndarray
    inside_sd2: np.ndarray
    variation_ratio: np.ndarray | None = None
    chattering: np.ndarray | None = None
    diverged: np.ndarray | None = None

    @classmethod
    def _from_state(cls, st: State) -> "Diagnostics":
        # share = inside / steps where the stage has a projector and steps > 0,
        # NaN elsewhere; divided only there (no warnings to silence)
        steps = st.steps.astype(np.float64)
        proj = [_info(s.method)[2] for s in st.stages]
        ok = steps > 0
        if not all(proj):
            proj_a = np.array(proj).reshape((-1,) + (1,) * len(st.channel_shape))
            ok = ok & (proj_a[0] if st.kind == _KIND_DIFF else proj_a)

        def share(inside: np.ndarray) -> np.ndarray:
            a = np.full(st.array_shape, np.nan)
            np.divide(inside, steps, out=a, where=ok)
            a.setflags(write=False)
            return a

        def copy(a: np.ndarray) -> np.ndarray:
            a = a.copy()
            a.setflags(write=False)
            return a

        self = object.__new__(cls)  # frozen dataclass: fields set once, here
        self.__dict__.update(share_sd=share(st.inside_sd), share_sd2=share(st.inside_sd2),
                             steps=copy(st.steps), rejected=copy(st.rejected),
                             saturated=copy(st.saturated), inside_sd=copy(st.inside_sd),
                             inside_sd2=copy(st.inside_sd2))
        return self


# --------------------------------------------------------------------------
# the C banks (one C state per channel)


_BANK_MAKERS = {(_KIND_DIFF, False): _core.new_diff_bank,
                 (_KIND_CASCADE, False): _core.new_cascade_bank,
                 (_KIND_DIFF, True): _core.new_diff_bank_f32,
                 (_KIND_CASCADE, True): _core.new_cascade_bank_f32}


def _make_bank(kind: str, dt: np.dtype, bank_args: tuple, channels: int):
    """A bank of the flavour of ``dt`` (float32: parameters rounded to float)."""
    if dt == _F64:
        return _BANK_MAKERS[kind, False](*bank_args, channels)
    try:
        return _BANK_MAKERS[kind, True](*bank_args, channels)
    except ValueError as exc:
        raise _f32_params_error(exc) from None


def _new_bank(kind: str, stages: tuple[StageParams, ...], h: float, channels: int,
              dt: np.dtype = _F64):
    if kind == _KIND_DIFF:
        return _make_bank(kind, dt, _with_h(stages[0]._c_args(), h), channels)
    return _make_bank(kind, dt, ([s._c_args() for s in stages], h), channels)


def _to_flat(arr: np.ndarray, kind: str, channels: int, n_stages: int, dtype) -> np.ndarray:
    """State field (stages first) -> bank layout, index channel * K + stage."""
    a = np.asarray(arr, dtype=dtype)
    if kind == _KIND_DIFF:
        return np.ascontiguousarray(a.reshape(channels))
    return np.ascontiguousarray(a.reshape(n_stages, channels).T).reshape(-1)


def _packed(st: State) -> tuple[np.ndarray, np.ndarray]:
    """The state in the binding's layout: reals (4, C*K), counts (6, C*K).

    A state from ``_dump`` carries the arrays the bank filled (its fields are
    views of them that cannot be made writeable), so passing it back as
    ``state=`` costs no repacking. Other states (built by ``State(...)`` or
    unpickled) own their fields and are packed on every load.
    """
    packed = st.__dict__.get("_packed")
    if packed is not None:
        return packed
    C = math.prod(st.channel_shape)
    K = len(st.stages)
    reals = np.empty((4, C * K), dtype=np.float64)
    counts = np.empty((6, C * K), dtype=np.uint64)
    for j, name in enumerate(_FLOAT_FIELDS):
        reals[j] = _to_flat(getattr(st, name), st.kind, C, K, np.float64)
    for j, name in enumerate(_INT_FIELDS):
        counts[j] = _to_flat(getattr(st, name), st.kind, C, K, np.uint64)
    return reals, counts


def _load(bank, st: State) -> None:
    msg = bank.load(*_packed(st))
    if msg:
        raise ValueError(f"state: {msg}")


def _dump(bank, kind: str, stages: tuple[StageParams, ...], h: float,
          chan: tuple[int, ...], t_last: float, dtype: str = "float64") -> State:
    K = bank.stages
    m = bank.channels * K
    reals = np.empty((4, m), dtype=np.float64)
    counts = np.empty((6, m), dtype=np.uint64)
    bank.dump(reals, counts)
    reals.setflags(write=False)
    counts.setflags(write=False)
    # The fields are views of read-only arrays (the dumped ones for a
    # differentiator, a stage-major copy for a cascade), so they cannot be made
    # writeable again: the packed arrays kept for _load stay equal to them.
    if kind == _KIND_DIFF:
        r = reals.reshape((4,) + chan)
        q = counts.reshape((6,) + chan)
    else:
        C = m // K
        r = np.ascontiguousarray(reals.reshape(4, C, K).transpose(0, 2, 1))
        q = np.ascontiguousarray(counts.reshape(6, C, K).transpose(0, 2, 1))
        r.setflags(write=False)
        q.setflags(write=False)
        r = r.reshape((4, K) + chan)
        q = q.reshape((6, K) + chan)
    # r[j, ...]: an array (0-d for one channel), not a numpy scalar
    started = q[0, ...].astype(np.bool_)
    started.setflags(write=False)
    started = started[...]
    self = object.__new__(State)  # trusted: validated, typed and shaped by the binding
    self.__dict__.update(kind=kind, stages=stages, h=float(h), channel_shape=chan,
                         z1=r[0, ...], z2=r[1, ...], eps=r[2, ...], gap=r[3, ...],
                         started=started, steps=q[1, ...], inside_sd=q[2, ...],
                         inside_sd2=q[3, ...], rejected=q[4, ...], saturated=q[5, ...],
                         t_last=float(t_last), dtype=dtype, _packed=(reals, counts))
    return self


def _check_state(state: Any, kind: str, stages: tuple[StageParams, ...],
                 chan: tuple[int, ...], dt: np.dtype = _F64) -> State | None:
    if state is None:
        return None
    if not isinstance(state, State):
        raise TypeError(f"state must be a homodiff State (result.state or obj.state), "
                        f"got {type(state).__name__}")
    if state.kind != kind:
        raise ValueError(f"state is a {state.kind} state, this call needs a {kind} state")
    if state.stages is not stages and state.stages != stages:
        raise ValueError(f"state was made with {_describe(state.stages)}, "
                         f"this call uses {_describe(stages)}")
    if state.channel_shape != chan:
        raise ValueError(f"state has channels shaped {state.channel_shape}, "
                         f"the input has channels shaped {chan}")
    _check_state_dtype(state.dtype, dt)
    return state


def _describe(stages: tuple[StageParams, ...]) -> str:
    return " -> ".join(str(s.as_dict()) for s in stages)


# --------------------------------------------------------------------------
# batch


@dataclass(frozen=True)
class DiffResult:
    """Result of :func:`differentiate` or :func:`cascade`.

    Attributes
    ----------
    position : ndarray
        Filtered position ``z1`` (stage 0), shaped like ``y``.
    velocity : ndarray
        First derivative, shaped like ``y``.
    acceleration : ndarray or None
        Second derivative (cascades of 2 or more stages), else None.
    derivatives : tuple of ndarray
        All outputs: position, 1st, 2nd, ... derivative.
    state : State
        Pass as ``state=`` to process the next chunk.
    diagnostics : Diagnostics
        Counters of the state (since its start), per channel, and the health
        of this call's estimates (``variation_ratio``, ``chattering``,
        ``diverged``). The health is computed when first read, from ``y``
        and the outputs as they are then (the arrays of ``out=`` too): read
        it before changing or reusing them.
    """

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray | None
    derivatives: tuple[np.ndarray, ...]
    state: State
    #: :class:`homodiff.tune.TuneResult` when :func:`differentiate` tuned the
    #: gains (none given), else None.
    tuning: Any = None

    @property
    def diagnostics(self) -> Diagnostics:
        """Counters of the state (since its start), per channel, and the health
        of this call's estimates (computed once, when first read)."""
        d = self.__dict__.get("_diagnostics")
        if d is None:
            src = self.__dict__.get("_health_src")
            d = self.state.diagnostics if src is None else _inputs.result_health(
                self.state.diagnostics, src, self.state.kind == _KIND_CASCADE,
                self.state.channel_shape)
            self.__dict__["_diagnostics"] = d
            self.__dict__.pop("_health_src", None)  # the data are no longer needed
        return d


def _as_signal(y: Any, axis: int, dt: np.dtype = _F64
               ) -> tuple[np.ndarray, np.ndarray, int, tuple[int, ...], int]:
    """y -> (y as an array, C-contiguous (channels, n) of dtype dt, normalized
    axis, channel shape, n)."""
    arr = np.asarray(y)
    if axis is None:  # the default: the last axis (a pandas y: its index, _inputs.prepare)
        axis = -1
    if arr.dtype.kind not in _REAL_KINDS:
        raise TypeError(f"y must hold real numbers (float or integer dtype), got dtype "
                        f"{arr.dtype} (shape {arr.shape})")
    if arr.ndim == 0:
        raise ValueError("y must have at least one dimension (samples along axis), "
                         "got a scalar; use a streaming object for one sample")
    if type(axis) is not int and (isinstance(axis, (bool, np.bool_))
                                  or not isinstance(axis, numbers.Integral)):
        raise TypeError(f"axis must be an integer, got {axis!r}")
    ax = normalize_axis_index(int(axis), arr.ndim)
    moved = arr if ax == arr.ndim - 1 else np.moveaxis(arr, ax, -1)
    chan = moved.shape[:-1]
    n = moved.shape[-1]
    y2 = moved.reshape(math.prod(chan), n)  # a view when it can be (1-D: always)
    if y2.dtype != dt or not y2.flags.c_contiguous:
        y2 = np.ascontiguousarray(y2, dtype=dt)
    return arr, y2, ax, chan, n


# Bound on the work of np.shares_memory for the overlap checks of out= (exact
# for the usual layouts, whose address ranges settle it at once); beyond it the
# arrays are reported as possibly overlapping.
_OVERLAP_MAX_WORK = 1 << 20


def _overlap(a: np.ndarray, b: np.ndarray) -> bool:
    try:
        return bool(np.shares_memory(a, b, max_work=_OVERLAP_MAX_WORK))
    except np.exceptions.TooHardError:
        return True


def _check_out(out: Any, arr: np.ndarray, ax: int, chan: tuple[int, ...], n: int,
               n_out: int, caller: str, dt: np.dtype = _F64
               ) -> tuple[tuple[np.ndarray, ...], list | None]:
    """Validates ``out=`` (nothing is written here) -> (the arrays, the kernel's
    (channels, n) C-contiguous views of them, or None to compute into a
    temporary and copy)."""
    what = (f"out must be a tuple of {n_out} {dt.name} arrays shaped like y {arr.shape} "
            f"({'position, velocity' if n_out == 2 else 'position and one per derivative'})")
    if not isinstance(out, (tuple, list)):
        raise TypeError(f"{caller}(): {what}, got {type(out).__name__}")
    if len(out) != n_out:
        raise ValueError(f"{caller}(): {what}, got {len(out)} array(s)")
    outs = tuple(out)
    for j, o in enumerate(outs):
        if not isinstance(o, np.ndarray):
            raise TypeError(f"{caller}(): {what}; out[{j}] is a {type(o).__name__}")
        if o.dtype != dt:
            raise ValueError(f"{caller}(): {what}; out[{j}] has dtype {o.dtype}")
        if o.shape != arr.shape:
            raise ValueError(f"{caller}(): {what}; out[{j}] is shaped {o.shape}")
        if not o.flags.writeable:
            raise ValueError(f"{caller}(): {what}; out[{j}] is read-only")
        if _overlap(o, arr):
            raise ValueError(f"{caller}(): {what}; out[{j}] shares memory with y "
                             "(in-place processing is not supported here)")
        for i in range(j):
            if _overlap(o, outs[i]):
                raise ValueError(f"{caller}(): {what}; out[{i}] and out[{j}] share memory")
    # the kernel writes (channels, n) C-contiguous blocks: a view of each out
    # when its layout allows, else a temporary (copied into out afterwards)
    views = []
    C = math.prod(chan)
    for o in outs:
        m = o if ax == o.ndim - 1 else np.moveaxis(o, ax, -1)
        try:
            v = m.reshape((C, n), copy=False)
        except ValueError:
            return outs, None
        if not v.flags.c_contiguous:  # (strides of length-1 axes never read)
            return outs, None
        views.append(v)
    return outs, views


# The C init needs a valid h; with timestamps the only step that reads it is
# the start step of a fresh channel, where e = 0 makes it a no-op (homodiff.h:
# the period of the first sample is ignored).
_H_UNREAD = 1.0


def _periods(t: Any, n: int, state: State | None) -> tuple[np.ndarray, float, float, float,
                                                            Any]:
    """Timestamps -> (period of each sample, state h, h for the C init, last timestamp,
    exact last stamp or None); stamps with units: ``_inputs.stamp_periods``."""
    tt = _inputs.as_timestamps(t)
    if _inputs.is_stamps(tt):
        return _inputs.stamp_periods(np.ascontiguousarray(tt), n, state, _H_UNREAD)
    _inputs.check_float_after_stamps(state)
    tt = np.asarray(tt)
    if tt.dtype.kind not in _REAL_KINDS:
        raise TypeError(f"t must hold real numbers, got dtype {tt.dtype}")
    tt = np.ascontiguousarray(tt, dtype=np.float64)  # (a 0-d t becomes shape (1,))
    if tt.shape != (n,):
        raise ValueError(f"t must be shaped ({n},), one timestamp per sample along axis; "
                         f"got shape {tt.shape}")
    ok = np.isfinite(tt)
    if not ok.all():
        i = int(np.flatnonzero(~ok)[0])
        raise ValueError(f"t must be finite: t[{i}] = {float(tt[i])!r} (first bad index {i})")
    d = tt[1:] - tt[:-1]  # np.diff
    ok = d > 0
    if not ok.all():
        i = int(np.flatnonzero(~ok)[0]) + 1
        raise ValueError(f"t must be strictly increasing: t[{i}] = {float(tt[i])!r} <= "
                         f"t[{i - 1}] = {float(tt[i - 1])!r} (first bad index {i})")
    h_state = state.h if state is not None else math.nan
    h_c = h_state if math.isfinite(h_state) else _H_UNREAD
    dt = np.empty(n, dtype=np.float64)
    dt[1:] = d
    if n:
        if state is not None and math.isfinite(state.t_last):
            first = tt[0] - state.t_last
            if not first > 0:
                raise ValueError(f"t must be strictly increasing: t[0] = {float(tt[0])!r} is not "
                                 f"after the state's last timestamp {state.t_last!r} "
                                 "(first bad index 0)")
            dt[0] = first
        else:
            dt[0] = _inputs.first_period_without_stamp(state, h_c)
    t_last = float(tt[-1]) if n else (state.t_last if state is not None else math.nan)
    return dt, h_state, h_c, t_last, None


def _run(y: Any, h: Any, t: Any, axis: int, state: Any, kind: str, setup,
         caller: str, out: Any = None, dtype: Any = None) -> DiffResult:
    dtp = _check_dtype(dtype)
    if h is None and t is None and not _inputs._is_pandas(y):
        raise TypeError(f"{caller}() needs the sampling period h or the timestamps t")
    if h is not None and t is not None:
        raise TypeError(f"{caller}() takes either h or t, not both")
    y, t, axis, wrap = _inputs.prepare(y, h, t, axis, out, caller)  # masks, pandas
    arr, y2, ax, chan, n = _as_signal(y, axis, dtp)
    if t is None:
        # setup(h): (h checked, stages, bank arguments); cached per parameter set
        hv, stages, bank_args = setup(h)
        st = _check_state(state, kind, stages, chan, dtp)
        dt = None
        t_last = (st.t_last if n == 0 else math.nan) if st is not None else math.nan
        stamp = _inputs.stamp_of(st) if n == 0 else None
    else:
        st0 = state if isinstance(state, State) else None
        dt, h_state, hv, t_last, stamp = _periods(t, n, st0)
        hv, stages, bank_args = setup(hv)
        st = _check_state(state, kind, stages, chan, dtp)
        if dtp != _F64:  # the periods in the flavour's precision (as h is)
            dt = dt.astype(dtp)
    C = y2.shape[0]
    if out is not None:  # checked before anything runs: an error writes nothing
        outs, views = _check_out(out, arr, ax, chan, n, len(stages) + 1, caller, dtp)
    bank = _make_bank(kind, dtp, bank_args, C)
    if st is not None:
        _load(bank, st)
    if out is not None and views is not None:
        # caller-owned outputs written in place by the kernel
        if dt is None:
            bank.process_into(y2, views)
        else:
            bank.process_dt_into(y2, dt, views)
        derivs = outs
    else:
        buf = np.empty((bank.outputs, C, n), dtype=dtp)
        if dt is None:
            bank.process(y2, buf)
        else:
            bank.process_dt(y2, dt, buf)
        views = buf  # (outputs, channels, n): the health of the estimates reads these
        # (outputs, channels, n) -> one array per output shaped like y (views of buf)
        buf = buf.reshape((buf.shape[0],) + chan + (n,))
        if ax != len(chan):
            buf = np.moveaxis(buf, -1, ax + 1)
        if out is None:
            derivs = (buf[0], buf[1]) if len(buf) == 2 else tuple(buf)
        else:  # a layout the kernel cannot write: computed in buf, copied
            for o, b in zip(outs, buf):
                np.copyto(o, b)
            derivs = outs
    new_state = _dump(bank, kind, stages, hv if t is None else h_state, chan, t_last,
                      dtp.name)
    _inputs.keep_stamp(new_state, stamp)
    res = object.__new__(DiffResult)  # frozen dataclass: fields set once, here
    res.__dict__.update(position=derivs[0], velocity=derivs[1],
                        acceleration=derivs[2] if len(derivs) > 2 else None,
                        derivatives=buf if out is None else derivs, state=new_state,
                        _health_src=(y2, hv if dt is None else dt, views))
    return _inputs.wrap_result(res, wrap)


def _causal(causal: Any) -> bool:
    """The ``causal`` keyword checked (a bool)."""
    if not isinstance(causal, (bool, np.bool_)):
        raise TypeError(f"causal must be True (real time) or False (offline), got {causal!r}")
    return bool(causal)


def _offline_call(fn, y, h, t, axis, state, out, kwargs: dict, caller: str,
                  dtype: Any = np.float64) -> DiffResult:
    """``fn(..., causal=False)``: the two passes of homodiff.offline (float64)."""
    from . import offline as _offline
    if _check_dtype(dtype) != _F64:
        raise ValueError(f"dtype: {caller}(causal=False) computes in float64 only (the "
                         "offline passes and their combination); got dtype="
                         f"{np.dtype(dtype).name}. Use causal=True for the float32 core")
    return _offline.run_offline(fn, y, h, t, axis, state, out, kwargs, caller)


def _family_default(y, h, t, axis, method, order, alpha, theta, causal) -> tuple[dict, Any]:
    """A family method called without gains (none of gains, L, omega,
    amplitude, r) and without a previous chunk's state: the package's one
    default, homodiff.tune.default_params at the given order, ``alpha`` /
    ``theta`` pinned when given. Returns (the tuned keywords of
    differentiate, the TuneResult)."""
    from .tune import default_params

    pins = {k: v for k, v in (("alpha", alpha), ("theta", theta)) if v is not None}
    if not _causal(causal):
        pins["causal"] = False
    p, res = default_params(y, h, t=t, method=method, order=order,
                            axis=-1 if axis is None else axis, **pins)
    p.pop("order", None)
    return p, res


def differentiate(y: Any, h: float | None = None, *, t: Any = None, method: str = "sihd2",
                  lambda1: float | None = None, lambda2: float | None = None,
                  alpha: float | None = None, mu: float | None = None,
                  theta: float | None = None, axis: int | None = None, state: State | None = None,
                  out: tuple[np.ndarray, ...] | None = None, order: int = 1,
                  gains: Any = None, L: float | None = None, omega: float | None = None,
                  amplitude: float | None = None, flags: bool = True, n_filter: int = 0,
                  r: float | None = None, causal: bool = True,
                  dtype: Any = np.float64) -> DiffResult:
    r"""Derivatives of sampled signals by a discretized differentiator.

    Two families of methods share this entry point:

    * the arbitrary-order family (``method`` in ``euler, taylor, implicit,
      sihd, filtering, equivalent``; docs/methods.md, "Arbitrary order"):
      states ``z_0 ... z_n`` of order ``n = order``, gains given by
      ``gains=[k_0, ..., k_n]``, ``L`` (Levant) or ``omega`` with
      ``amplitude`` (scale-free), ``alpha`` in ``[n/(n+1), 1]`` (default
      ``n/(n+1)``), ``theta`` and ``flags`` (sihd), ``n_filter`` (filtering),
      ``r`` (equivalent). The result's ``derivatives`` is an array shaped
      ``(order + 1,) + y.shape``; ``acceleration`` is set from order 2 on.
      ``implicit`` with ``lambda1``/``lambda2`` at order 1 is the seeds'
      method below (the family's order-1 member equals it bit for bit).
    * the seeds' two-state methods, described next.

    Each step (``e = y_k - z1``, ``k1 = lambda1 mu``, ``k2 = lambda2 mu^2``;
    docs/methods.md, "Each method"):

    * ``bd``: backward difference ``(y_k - y_{k-1}) / h``;
    * ``e2d``: explicit Euler of [S] eq. 7 ([P] eq. 3, [M] eq. 17);
    * ``implicit``: implicit Euler ([S] eq. 9, [M] eq. 19), the reference
      that the semi-implicit schemes improve on;
    * ``sides``: semi-implicit with explicit sign ([P] eq. 4-9);
    * ``sidl``: semi-implicit pseudo-linearisation ([P] eq. 10-12); its error
      memory ``eps = 0`` is a fixed point where it equals the backward
      difference, hence its noise sensitivity at fast sampling;
    * ``sidp`` / ``sidmp``: one projector ``N_1``, no flag ([P] eq. 13;
      ``sidmp`` with ``theta``)::

          z2+ = z2 + h k2 |e|^(2 alpha - 1) N_1,   z1+ = z1 + h (z2+ + k1 |e|^alpha N_1)

    * ``sihd1``: one projector with the convergence flag ``E`` ([S] eq. 10-11,
      14): ``z2+ = z2 + E h k2 |e|^(2 alpha - 1) N_1``;
    * ``sihd2`` (default): two projectors with the flag ([S] eq. 12-13, 15;
      [M] eq. 23-27): ``z2+ = z2 + E h k2 |e|^(2 alpha - 1) N_2``,
      ``z1+ = z1 + h (z2+ + k1 |e|^alpha N_1)``,

    with the projector (order q, ``p = q (1 - alpha)``, ``l_q = lambda_q (mu h)^q``)
    ``N_q = (1 - theta) sign(e)|e|^p / l_q`` if ``(1 - theta)|e|^p < l_q``,
    ``sign(e)`` otherwise, and ``E = 1`` inside SD (``q = 1`` unsaturated).

    Parameters
    ----------
    y : array_like, real
        Samples along ``axis``; any other axes are independent channels.
        Computed in float64 (float32 and integer inputs are converted).
        NaN or infinite samples are rejected (see the module notes) and
        counted in ``diagnostics.rejected``; so are the masked samples of a
        masked array. A pandas Series or DataFrame is differentiated along
        its index (a DataFrame's columns are channels; missing values are
        rejected samples), with its index as ``t`` when it is a
        ``DatetimeIndex`` or ``TimedeltaIndex`` and neither ``h`` nor ``t`` is
        given; the outputs are then Series or DataFrames with its index
        (``out=`` is refused). pandas is optional (``homodiff._inputs``).
    h : float, optional
        Sampling period in (0, inf). Exactly one of ``h`` and ``t``.
    t : array_like, shape (n,), optional
        Timestamps of the samples along ``axis`` (irregular sampling), finite
        and strictly increasing; sample k then uses ``h_k = t_k - t_{k-1}``.
        Real numbers are seconds. ``timedelta64``/``datetime64`` (and pandas
        timestamps, tz-aware ones in UTC) are read in their own unit: they
        are differenced as integers, then converted to seconds, so absolute
        nanosecond stamps keep their resolution; units without a fixed
        length (months, years, no unit), ``NaT`` and masked stamps are
        refused. Chunks carried over with ``state=`` must keep the kind of
        ``t`` (stamps after stamps, seconds after seconds).
    method : str
        One of ``bd, e2d, implicit, sides, sidl, sidp, sidmp, sihd1, sihd2``.
    lambda1, lambda2 : float, optional
        Gains in (0, inf), read by every method but ``bd``; without both,
        tuned on the data (below).
    alpha : float
        Homogeneity degree in [0.5, 1] (0.5 super-twisting, 1 linear);
        required by every method but ``bd``.
    mu : float, optional
        Gain scale in (0, inf), default 1; read by every method but ``bd``.
    theta : float, optional
        Noise attenuation of the projectors in [0, 1), default 0; read by
        ``sidp, sidmp, sihd1, sihd2`` only.

        A parameter the method does not read (any gain, ``mu`` or ``theta``
        for ``bd``; ``theta`` for ``e2d, implicit, sides, sidl``) is refused
        with a ``ValueError`` naming it, here, in :func:`cascade` stages and
        in the streaming classes (``method_info`` tells what a method reads);
        ``None`` means not given.

        Without ``lambda1`` and ``lambda2`` (a seeds' method with gains), the
        gains are tuned on ``y`` by :func:`homodiff.tune` (the given
        ``alpha``, ``theta``, ``mu`` pinned, the others searched;
        docs/tuning.md) and the choice is in ``result.tuning``
        (``.params``); with ``state=`` the state's parameters are used
        instead. The same holds for a family method given none of
        ``gains``, ``L``, ``omega``, ``amplitude`` (nor ``r``), at its
        ``order`` with ``flags`` and ``n_filter`` at their defaults (other
        settings need their gains). A :func:`cascade`'s stages are not
        tuned (each reads the previous stage's output).
    axis : int, optional
        Axis of the samples, default the last (the index for pandas input,
        where any other axis is refused).
    state : State, optional
        ``result.state`` of the previous chunk (same method, parameters and
        channels; the sampling period may differ). Default: fresh start.
    out : tuple of 2 ndarray, optional
        Caller-owned ``(position, velocity)`` arrays to write the result into,
        like numpy's ``out=``: float64, shaped like ``y``, writeable, sharing
        no memory with ``y`` nor with each other. They are returned in the
        result (``result.velocity is out[1]``). Reusing them over many blocks
        saves allocating and first touching fresh pages on every call. When
        their layout is not the kernel's (C-contiguous with ``axis`` last
        once the channels are flattened, e.g. ``axis=0`` of a 2-D array or a
        strided view), the result is computed into a temporary and copied:
        still correct, but slower than not passing ``out``. A bad ``out``
        raises before anything is computed and writes nothing.
    causal : bool, optional
        True (default): each estimate uses the samples up to its own only
        (real time; it lags). False: the offline, zero-lag estimate from the
        whole record (homodiff.offline; docs/methods.md, "Offline mode"):
        the method run forwards and over the time-reversed record, combined
        so that the lags cancel, every output at its own sample's time.
        Same NaN and timestamp rules; ``state=`` is refused (no chunks);
        ``result.state`` is the forward pass's final state. Without gains,
        the seeds' methods are tuned on offline estimates.
    dtype : np.float64 or np.float32, optional
        Precision of the computation and of the outputs, default float64.
        ``np.float32`` (or ``"float32"``) runs the C core's float flavour:
        ``y`` (and the periods) are rounded to float32, every step is
        computed in float32, the outputs (and ``out=``) are float32, and the
        state carries over in float32 (chunked equals one pass, bitwise).
        Half the memory traffic; the accuracy it costs: docs/choosing.md
        ("float32"). The parameters are checked as given, then rounded.

    Returns
    -------
    DiffResult
        ``position``, ``velocity`` shaped like ``y`` (the arrays of ``out``
        if given); ``state``;
        ``diagnostics`` (share of steps inside SD and SD', rejected and
        saturated steps, per channel).

    Raises
    ------
    TypeError
        Missing gain, ``h``/``t`` both or neither given, non-real input.
    ValueError
        A parameter out of range (the message names it and its range) or not
        read by the method (named), bad
        ``t``, a ``state`` from another method or shape, or a bad ``out``
        (wrong number of arrays, dtype, shape, read-only, overlapping).

    Examples
    --------
    A ramp of slope 2 sampled at 10 ms: the backward difference is exact, and
    SIHD-2 with ``theta = 0`` equals it once inside SD (docs/methods.md):

    >>> import numpy as np
    >>> import homodiff
    >>> h = 0.1
    >>> y = 2.0 * h * np.arange(6)
    >>> homodiff.differentiate(y, h, method="bd").velocity.round(12)
    array([0., 2., 2., 2., 2., 2.])
    >>> r = homodiff.differentiate(y, h, lambda1=20.0, lambda2=200.0, alpha=0.9)
    >>> r.velocity.round(12)
    array([0., 2., 2., 2., 2., 2.])
    >>> float(r.diagnostics.share_sd)
    1.0

    Chunks carried over with the state give the same result as one pass:

    >>> a = homodiff.differentiate(y[:3], h, lambda1=20.0, lambda2=200.0, alpha=0.9)
    >>> b = homodiff.differentiate(y[3:], h, lambda1=20.0, lambda2=200.0, alpha=0.9,
    ...                            state=a.state)
    >>> bool(np.array_equal(np.concatenate([a.velocity, b.velocity]), r.velocity))
    True

    Blocks written into reused buffers (``out=``), the state carried over:

    >>> z1, z2 = np.empty(3), np.empty(3)
    >>> st = None
    >>> for blk in (y[:3], y[3:]):
    ...     res = homodiff.differentiate(blk, h, lambda1=20.0, lambda2=200.0, alpha=0.9,
    ...                                  state=st, out=(z1, z2))
    ...     st = res.state
    >>> res.velocity is z2, bool(np.array_equal(z2, r.velocity[3:]))
    (True, True)
    """

    from .family import params as _fparams  # (the family imports this module)

    if _fparams.is_family_call(method, order, gains, L, omega):
        for name, v in (("lambda1", lambda1), ("lambda2", lambda2)):
            if v is not None:
                raise ValueError(f"{name} is read by the seeds' two-state methods only; "
                                 f"method {method!r} of order {order} takes gains=, L or "
                                 "omega with amplitude")
        if mu is not None:
            raise ValueError(f"mu is read by the seeds' two-state methods only; got mu={mu!r}"
                             f" for method {method!r}")
        ftuned = None
        from .family.state import FamilyState

        if (gains is None and L is None and omega is None and amplitude is None
                and r is None and (flags is True or state is not None)
                and (n_filter == 0 or state is not None)):
            # no gains: the package's one default, as for the seeds' methods
            # (the tuner searches the gains at flags=True, n_filter=0; other
            # settings need their gains given); a previous chunk's state
            # carries its parameters (chunks continue with them)
            if isinstance(state, FamilyState):
                # (the discrete-time equivalent is set by its r, not by gains)
                gains = None if state.params.method == "equivalent" else state.params.gains
                alpha = state.params.alpha if alpha is None else alpha
                theta = state.params.theta if theta is None else theta
                r = state.params.r if r is None else r
            else:
                p, ftuned = _family_default(y, h, t, axis, method, order, alpha, theta,
                                            causal)
                gains, L, omega = p.get("gains"), p.get("L"), p.get("omega")
                amplitude, r = p.get("amplitude"), p.get("r", r)
                alpha, theta = p.get("alpha", alpha), p.get("theta", theta)
        fp = _fparams.resolve(method, order=order, alpha=alpha, gains=gains, L=L,
                              omega=omega, amplitude=amplitude, theta=theta, flags=flags,
                              n_filter=n_filter, r=r)
        if not _causal(causal):
            fres = _offline_call(differentiate, y, h, t, axis, state, out, dict(
                method=method, alpha=alpha, theta=theta, order=order, gains=gains, L=L,
                omega=omega, amplitude=amplitude, flags=flags, n_filter=n_filter, r=r),
                "differentiate", dtype)
        else:
            from .family.batch import run as _family_run

            fres = _family_run(y, h, t, axis, state, fp, out, dtype=dtype)
        if ftuned is not None:
            fres.__dict__["tuning"] = ftuned
        return fres
    for name, v, default in (("order", order, 1), ("gains", gains, None), ("L", L, None),
                             ("omega", omega, None), ("amplitude", amplitude, None),
                             ("flags", flags, True), ("n_filter", n_filter, 0),
                             ("r", r, None)):
        if v is not default and v != default:
            raise ValueError(f"{name} is read by the family methods ("
                             f"{', '.join(_fparams.SCHEMES)}) only; got {name}={v!r} for "
                             f"method {method!r}")

    tuned = None
    if gains_missing(method, lambda1, lambda2):
        # no gains: the package's one default (homodiff.tune.default_params)
        from .tune import default_params
        p, tuned = default_params(y, h, t=t, method=method.strip().lower(),
                                  axis=-1 if axis is None else axis, state=state,
                                  alpha=alpha, theta=theta, mu=mu,
                                  **({} if _causal(causal) else {"causal": False}))
        lambda1, lambda2, alpha, mu = p["lambda1"], p["lambda2"], p["alpha"], p["mu"]
        theta = p.get("theta", theta)
    if not _causal(causal):
        res = _offline_call(differentiate, y, h, t, axis, state, out, dict(
            method=method, lambda1=lambda1, lambda2=lambda2, alpha=alpha, mu=mu,
            theta=theta), "differentiate", dtype)
        if tuned is not None:
            res.__dict__["tuning"] = tuned
        return res

    def setup(hv: Any) -> tuple:
        return _diff_setup(method, lambda1, lambda2, alpha, mu, theta, hv)

    res = _run(y, h, t, axis, state, _KIND_DIFF, setup, "differentiate", out, dtype)
    if tuned is not None:
        res.__dict__["tuning"] = tuned
    return res


def cascade(y: Any, h: float | None = None, *, t: Any = None, stages: Any,
            axis: int | None = None, state: State | None = None,
            out: tuple[np.ndarray, ...] | None = None, causal: bool = True,
            dtype: Any = np.float64) -> DiffResult:
    """Higher derivatives by a cascade of second-order differentiators.

    Stages may also be family methods of any order (``dict(method="taylor",
    order=2, L=...)``), mixed with the seeds' methods: then stage i > 0 reads
    the highest derivative of stage i-1 and the result holds every
    derivative up to the sum of the orders (homodiff.family.cascade).

    Stage 0 reads ``y`` and gives the position and the velocity; stage i > 0
    reads the velocity ``z2`` of stage i-1 and gives the (i+1)-th derivative
    (docs/methods.md, Cascade; [P] Fig. 1, [M] Fig. 3). With two stages, stage a
    gives ``za1`` (position) and ``za2``, stage b reads ``za2`` and gives
    ``zb1`` (velocity, filtered) and ``zb2`` (acceleration); the outputs are
    ``za1`` (position), ``za2`` (velocity, as in the seeds' figures) and
    ``zb2`` (acceleration).

    Parameters
    ----------
    y, h, t, axis, state
        As in :func:`differentiate`.
    out : tuple of ndarray, optional
        Caller-owned arrays for ``derivatives`` (position, then one per
        stage: velocity, acceleration, ...), as in :func:`differentiate`
        (float64, shaped like ``y``, writeable, no overlap; returned in the
        result; a layout other than the kernel's is computed into a
        temporary and copied).
    dtype : np.float64 or np.float32, optional
        As in :func:`differentiate`: float32 runs every stage in the core's
        float flavour and returns float32 arrays.
    stages : list of dict
        1 to 4 stages, each a dict with ``method`` (default ``'sihd2'``) and the
        parameters it uses (``lambda1, lambda2, alpha, mu, theta``, as in
        :func:`differentiate`; one it does not read is refused, named with
        its stage). The sampling period is common.
    causal : bool, optional
        False: the offline, zero-lag estimate of every derivative from the
        whole record, as in :func:`differentiate`.

    Returns
    -------
    DiffResult
        ``position``, ``velocity``, ``acceleration`` (None with one stage),
        ``derivatives`` (position, 1st, ..., K-th derivative), ``state``,
        ``diagnostics`` (arrays shaped ``(n_stages, *channels)``).

    Examples
    --------
    A parabola ``y = t^2`` through two SIHD-2 stages (``theta = 0``): once
    inside SD both stages are exact backward differences, so the velocity is
    ``2 t - h`` and the acceleration 2:

    >>> import numpy as np
    >>> import homodiff
    >>> h = 0.1
    >>> tt = h * np.arange(8)
    >>> st = [dict(method="sihd2", lambda1=30.0, lambda2=300.0, alpha=0.9)] * 2
    >>> r = homodiff.cascade(tt**2, h, stages=st)
    >>> r.acceleration[-3:].round(9)
    array([2., 2., 2.])
    >>> len(r.derivatives)
    3
    >>> bufs = tuple(np.empty(8) for _ in range(3))
    >>> homodiff.cascade(tt**2, h, stages=st, out=bufs).acceleration is bufs[2]
    True
    """

    from .family import cascade as _fcascade  # (the family imports this module)

    if not _causal(causal):
        return _offline_call(cascade, y, h, t, axis, state, out, {"stages": stages}, "cascade",
                             dtype)
    if _fcascade.is_mixed(stages):  # family stages of any order (family/cascade.py)
        if out is not None:
            raise ValueError("out= is not supported by a cascade with family stages")
        return _fcascade.run(y, h, t, axis, state, stages, dtype=dtype)

    def setup(hv: Any) -> tuple:
        return _cascade_setup(stages, hv, "cascade")

    return _run(y, h, t, axis, state, _KIND_CASCADE, setup, "cascade", out, dtype)


# --------------------------------------------------------------------------
# streaming


_tuple_new = tuple.__new__


class Estimate(NamedTuple):
    """Estimates after one sample: ``position`` (z1) and ``velocity`` (z2)."""

    position: Any
    velocity: Any


class CascadeEstimate(NamedTuple):
    """Estimates of a cascade after one sample."""

    position: Any
    velocity: Any
    acceleration: Any
    derivatives: tuple


def _channel_shape(channels: Any) -> tuple[int, ...] | None:
    if channels is None:
        return None
    if isinstance(channels, (numbers.Integral, np.integer)) and not isinstance(channels, bool):
        channels = (int(channels),)
    if not isinstance(channels, (tuple, list)) or not all(
            isinstance(c, (numbers.Integral, np.integer)) and not isinstance(c, bool)
            for c in channels):
        raise TypeError(f"channels must be None, an int or a tuple of ints, got {channels!r}")
    shape = tuple(int(c) for c in channels)
    if not shape or any(c < 1 for c in shape):
        raise ValueError(f"channels must be positive, got {channels!r}")
    return shape


class _Streaming:
    """Sample-by-sample processing over the C step (shared by all methods)."""

    _kind = _KIND_DIFF

    def _setup(self, h: Any, stages: tuple[StageParams, ...] | None, channels: Any,
               state: Any, stage_args: dict | None = None, dtype: Any = None) -> None:
        self._dtype = _check_dtype(dtype)
        hv = _check_h(h)
        if stages is None:
            stages = (_make_stage(h=hv, caller=type(self).__name__, **stage_args),)
        shape = _channel_shape(channels)
        self._h = hv
        self._stages = stages
        self._scalar = shape is None
        self._chan: tuple[int, ...] = () if shape is None else shape
        self._C = math.prod(self._chan)
        self._bank = _new_bank(self._kind, stages, hv, self._C, self._dtype)
        self._t_last = math.nan
        self._out = np.empty((self._bank.outputs, self._C), dtype=self._dtype)
        self._out_shape = (self._bank.outputs,) + self._chan
        if state is not None:
            self.state = state

    # public API -------------------------------------------------------------

    #: :class:`homodiff.tune.TuneResult` of :meth:`from_data`, else None.
    tuning = None

    @classmethod
    def from_data(cls, y: Any, h: float | None = None, *, t: Any = None, axis: int = -1,
                  channels: Any = None, state: "State | None" = None,
                  dtype: Any = np.float64, **options: Any):
        """A streaming differentiator with gains tuned on recorded data ``y``.

        The default of :func:`differentiate` without gains
        (:func:`homodiff.tune.default_params`): ``options`` are pinned
        ``alpha``, ``theta``, ``mu`` and the tuner's ``objective``,
        ``cutoff``, ``reference``, ``budget``. ``h`` is the period of the
        stream (with ``t`` only: the median period of ``t``). A ``y`` with
        channels gives one joint set and, unless ``channels`` is given, an
        object with those channels. The choice is in ``obj.tuning``. ``BD``
        has no gains: it is built as is. ``dtype`` is the object's (the
        tuning itself runs in float64).
        """
        method = getattr(cls, "_method", "")
        if cls._kind != _KIND_DIFF:
            raise TypeError(f"{cls.__name__}.from_data: tune each stage with homodiff.tune")
        if not method or not _info(method)[0]:
            return cls(h=h if h is not None else float(np.median(np.diff(np.asarray(t)))),
                       channels=channels, state=state, dtype=dtype)
        if channels is None and np.ndim(y) > 1:  # one joint set for y's channels
            shape = np.shape(y)
            channels = shape[:normalize_axis_index(axis, len(shape))] + \
                shape[normalize_axis_index(axis, len(shape)) + 1:]
        from .tune import default_params
        p, tuned = default_params(y, h, t=t, method=method, axis=axis, **options)
        if not _info(method)[1]:
            p.pop("theta", None)
        hv = h if h is not None else tuned.info["h"]
        obj = cls(h=hv, channels=channels, state=state, dtype=dtype, **p)
        obj.tuning = tuned
        return obj

    @property
    def h(self) -> float:
        """Nominal sampling period."""
        return self._h

    @property
    def channels(self) -> tuple[int, ...] | None:
        """Channel shape, None for one scalar signal."""
        return None if self._scalar else self._chan

    @property
    def stages(self) -> tuple[StageParams, ...]:
        """Validated parameters (one per stage)."""
        return self._stages

    @property
    def dtype(self) -> np.dtype:
        """Precision of the recursion and of the estimates (``dtype=``)."""
        return self._dtype

    def reset(self) -> None:
        """Back to the fresh state (not started, counters cleared)."""
        self._bank.reset()
        self._t_last = math.nan

    @property
    def state(self) -> State:
        """A copy of the current state (the same type as ``result.state``)."""
        return _dump(self._bank, self._kind, self._stages, self._h, self._chan, self._t_last,
                     self._dtype.name)

    @state.setter
    def state(self, st: State) -> None:
        st = _check_state(st, self._kind, self._stages, self._chan, self._dtype)
        if st is None:
            raise TypeError("state must be a homodiff State, got None (use reset())")
        _load(self._bank, st)  # atomic: raises before changing anything
        self._t_last = st.t_last

    @property
    def diagnostics(self) -> Diagnostics:
        """Counters since the start, per channel."""
        return self.state.diagnostics

    def update(self, y: Any, dt: float | None = None):
        """Consumes one sample (one per channel) and returns the new estimates.

        Parameters
        ----------
        y : float or array_like
            The sample: a real number, or an array shaped like ``channels``.
            NaN or infinite: rejected (estimates unchanged, prediction
            returned, counted).
        dt : float, optional
            Period since the previous sample, in (0, inf) (irregular
            sampling); default the nominal ``h``. Ignored for the first sample.

        Returns
        -------
        Estimate or CascadeEstimate
            Floats for a scalar object, arrays shaped like ``channels`` else
            (new arrays on every call); with ``dtype=np.float32``, float32
            arrays, and for a scalar object Python floats that hold the
            float32 results exactly (a numpy scalar would cost several times
            the step).

        Notes
        -----
        Safe to call from several threads on one object: each C step runs
        under the GIL, and every call returns its own estimate (never one
        computed for another thread's sample). The order in which the
        threads' samples enter the one recursion is theirs to arrange.
        """
        if dt is None and type(y) is float and self._scalar:  # fast path
            self._t_last = math.nan
            vals = self._bank.step1(y)
            return _tuple_new(Estimate, vals) if self._kind is _KIND_DIFF else self._pack1(vals)
        if isinstance(y, np.ma.MaskedArray):  # masked samples are rejected samples (NaN)
            y = _inputs.unmask(y)
        if dt is not None:
            dtv = _real("dt", dt)
            if not (math.isfinite(dtv) and dtv > 0.0):
                raise ValueError(f"dt must be in (0, inf), got {dt!r}")
        if self._scalar:
            if type(y) is float:
                return self._pack(self._bank.step1(y) if dt is None
                                  else self._bank.step1_dt(y, dtv))
            if isinstance(y, (bool, np.bool_)) or not isinstance(y, (numbers.Real, np.ndarray)):
                raise TypeError(f"y must be a real number for a scalar "
                                f"{type(self).__name__}, got {y!r}")
            if isinstance(y, np.ndarray):
                if y.shape != ():
                    raise ValueError(f"y must be a scalar (channels=None), got shape {y.shape}")
            yv = _real("y", y)
            vals = self._bank.step1(yv) if dt is None else self._bank.step1_dt(yv, dtv)
            return self._pack(vals)
        arr = np.asarray(y)
        if arr.dtype.kind not in _REAL_KINDS:
            raise TypeError(f"y must hold real numbers, got dtype {arr.dtype}")
        if arr.shape != self._chan:
            raise ValueError(f"y must be shaped {self._chan} (channels), got {arr.shape}")
        yv = arr if arr.ndim == 1 else arr.reshape(self._C)
        if yv.dtype != self._dtype or not yv.flags.c_contiguous:
            yv = np.ascontiguousarray(yv, dtype=self._dtype)
        # a buffer of this call's own (a shared one could hand this thread's
        # estimate to another thread updating the same object), split into
        # arrays shaped like the channels
        out = np.empty(self._out.shape, dtype=self._dtype)
        if dt is None:
            self._bank.step(yv, out)
        else:
            self._bank.step_dt(yv, dtv, out)
        o = out if arr.ndim == 1 else out.reshape(self._out_shape)
        return self._pack((o[0], o[1]) if self._kind is _KIND_DIFF else tuple(o))

    def _pack(self, vals: tuple):
        self._t_last = math.nan
        return self._pack1(vals)

    def _pack1(self, vals: tuple):
        # (position, velocity) from the binding: tuple.__new__ skips NamedTuple.__new__
        return _tuple_new(Estimate, vals)

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in self._stages[0].as_dict().items()
                           if k != "method")
        sep = ", " if params else ""
        return f"{type(self).__name__}(h={self._h!r}{sep}{params}, channels={self.channels!r})"


class BD(_Streaming):
    """Streaming backward difference ``v_k = (y_k - y_{k-1}) / h`` (docs/methods.md).

    The baseline of the seeds ([S] std table, [P] figures). The first sample
    gives velocity 0.

    Parameters
    ----------
    h : float
        Sampling period in (0, inf).
    channels : None, int or tuple of int
        None: ``update`` takes and returns floats; else arrays of this shape.
    state : State, optional
        Start from a saved state (batch or streaming).

    BD reads no gain: ``lambda1, lambda2, alpha, mu, theta`` are refused with
    a ``ValueError`` naming them (as in :func:`differentiate`).

    Examples
    --------
    >>> import homodiff
    >>> d = homodiff.BD(h=0.5)
    >>> [d.update(v).velocity for v in (1.0, 2.0, 4.0)]
    [0.0, 2.0, 4.0]
    """

    def __init__(self, h: float, *, channels: Any = None, state: State | None = None,
                 dtype: Any = np.float64, **unread: Any):
        self._setup(h, None, channels, state, {**dict(method="bd", lambda1=None, lambda2=None,
                                                      alpha=None, mu=None, theta=None),
                                               **_stream_unread("BD", unread)}, dtype)


class _GainsNoTheta(_Streaming):
    _method = ""

    def __init__(self, h: float, *, lambda1: float, lambda2: float, alpha: float,
                 mu: float = 1.0, channels: Any = None, state: State | None = None,
                 theta: None = None, dtype: Any = np.float64):
        self._setup(h, None, channels, state, dict(method=self._method, lambda1=lambda1,
                                                   lambda2=lambda2, alpha=alpha, mu=mu,
                                                   theta=theta), dtype)


class _GainsTheta(_Streaming):
    _method = ""

    def __init__(self, h: float, *, lambda1: float, lambda2: float, alpha: float,
                 mu: float = 1.0, theta: float = 0.0, channels: Any = None,
                 state: State | None = None, dtype: Any = np.float64):
        self._setup(h, None, channels, state, dict(method=self._method, lambda1=lambda1,
                                                   lambda2=lambda2, alpha=alpha, mu=mu,
                                                   theta=theta), dtype)


_STREAM_PARAMS = """
    Parameters
    ----------
    h : float
        Sampling period in (0, inf).
    lambda1, lambda2 : float
        Gains in (0, inf); ``k1 = lambda1 mu``, ``k2 = lambda2 mu^2``.
    alpha : float
        Homogeneity degree in [0.5, 1].
    mu : float
        Gain scale in (0, inf), default 1.{theta}
        A parameter the method does not read (``theta`` here unless listed
        above) is refused with a ``ValueError`` naming it, as in
        :func:`differentiate`.
    channels : None, int or tuple of int
        None: ``update`` takes and returns floats; else arrays of this shape.
    state : State, optional
        Start from a saved state (batch or streaming).
    dtype : np.float64 or np.float32, optional
        Precision of the recursion and the estimates (as in
        :func:`differentiate`), default float64.
"""
_THETA_DOC = """
    theta : float
        Noise attenuation of the projectors in [0, 1), default 0."""


class E2D(_GainsNoTheta):
    __doc__ = ("""Streaming explicit Euler differentiator (E2D; [P] eq. 3, [M] eq. 17).

    ``z1+ = z1 + h (z2 + k1 |e|^alpha sign(e))``, ``z2+ = z2 + h k2 |e|^(2 alpha - 1) sign(e)``.
    Diverges for a large ``h k1``: the core then clamps and counts
    ``diagnostics.saturated``.
""" + _STREAM_PARAMS.format(theta=""))
    _method = "e2d"


class Implicit(_GainsNoTheta):
    __doc__ = ("""Streaming implicit Euler differentiator ([S] eq. 9, [M] eq. 19).

    With ``b = y_k - z1 - h z2``, ``e+ = sign(b) r`` where ``r >= 0`` solves
    ``r + h k1 r^alpha + h^2 k2 r^(2 alpha - 1) = |b|``; then
    ``z2+ = z2 + h k2 |e+|^(2 alpha - 1) sign(e+)``, ``z1+ = y_k - e+``.
""" + _STREAM_PARAMS.format(theta=""))
    _method = "implicit"


class SIDES(_GainsNoTheta):
    __doc__ = ("""Streaming semi-implicit differentiator with explicit sign ([P] eq. 4-9).

    ``r >= 0`` solves ``r + h k1 r^alpha = |e|``;
    ``z2+ = z2 + h k2 r^(2 alpha - 1) sign(e)``,
    ``z1+ = z1 + h (k1 r^alpha sign(e) + z2+)``.
""" + _STREAM_PARAMS.format(theta=""))
    _method = "sides"


class SIDL(_GainsNoTheta):
    __doc__ = ("""Streaming semi-implicit pseudo-linearised differentiator ([P] eq. 10-12).

    The gains are frozen at the previous posterior error ``eps``: with
    ``b = y_k - z1 - h z2``, ``m = |eps|^(2 (1 - alpha))``,
    ``D = m + h k1 |eps|^(1 - alpha) + h^2 k2``: ``z2+ = z2 + h k2 b / D``,
    ``e+ = b m / D``, ``z1+ = y_k - e+``, ``eps <- e+``. ``eps = 0`` is a fixed
    point where SIDL equals the backward difference (docs/methods.md): from the
    default start it stays there, which is the method's behaviour.
""" + _STREAM_PARAMS.format(theta=""))
    _method = "sidl"


class SIDP(_GainsTheta):
    __doc__ = ("""Streaming semi-implicit differentiator, one projector, no flag ([P] eq. 13).

    ``z2+ = z2 + h k2 |e|^(2 alpha - 1) N_1``, ``z1+ = z1 + h (z2+ + k1 |e|^alpha N_1)``,
    ``N_1`` the projector of :func:`differentiate` (``theta = 0`` in [P]).
""" + _STREAM_PARAMS.format(theta=_THETA_DOC))
    _method = "sidp"


class SIDMP(_GainsTheta):
    __doc__ = ("""Streaming SIDMP: SIDP with the noise attenuation ``theta`` ([P] eq. 13).

    The recursion of :class:`SIDP`; [P] Table I uses ``theta = 0.5``.
""" + _STREAM_PARAMS.format(theta=_THETA_DOC))
    _method = "sidmp"


class SIHD1(_GainsTheta):
    __doc__ = ("""Streaming SIHD-1: one projector with the convergence flag ([S] eq. 10-11, 14).

    ``z2+ = z2 + E h k2 |e|^(2 alpha - 1) N_1``, ``z1+ = z1 + h (z2+ + k1 |e|^alpha N_1)``,
    ``E = 1`` inside SD, else 0 (the velocity is then frozen).
""" + _STREAM_PARAMS.format(theta=_THETA_DOC))
    _method = "sihd1"


class SIHD2(_GainsTheta):
    __doc__ = ("""Streaming SIHD-2: two projectors with the flag ([S] eq. 12-13, 15; [M] eq. 23-27).

    ``z2+ = z2 + E h k2 |e|^(2 alpha - 1) N_2``, ``z1+ = z1 + h (z2+ + k1 |e|^alpha N_1)``.
    Check ``diagnostics.share_sd``: 0 means the error never entered SD and
    the velocity never moved (lock-up, docs/methods.md).
""" + _STREAM_PARAMS.format(theta=_THETA_DOC) + """
    Examples
    --------
    >>> import homodiff
    >>> d = homodiff.SIHD2(h=0.1, lambda1=20.0, lambda2=200.0, alpha=0.9)
    >>> for k in range(4):
    ...     est = d.update(0.3 * k)
    >>> round(est.velocity, 9)
    3.0
    >>> d.reset(); d.update(1.0)
    Estimate(position=1.0, velocity=0.0)
""")
    _method = "sihd2"


class Cascade(_Streaming):
    """Streaming cascade of second-order differentiators (docs/methods.md, Cascade).

    Stage 0 reads ``y``, stage i > 0 reads the velocity of stage i-1 ([P]
    Fig. 1, [M] Fig. 3); see :func:`cascade`.

    Parameters
    ----------
    h : float
        Sampling period in (0, inf), common to all stages.
    stages : list of dict
        1 to 4 stages, as in :func:`cascade`.
    channels : None, int or tuple of int
        None: ``update`` takes and returns floats; else arrays of this shape.
    state : State, optional
        Start from a saved cascade state.
    dtype : np.float64 or np.float32, optional
        Precision of the recursion and the estimates, default float64.

    Examples
    --------
    >>> import homodiff
    >>> st = [dict(method="sihd2", lambda1=30.0, lambda2=300.0, alpha=0.9)] * 2
    >>> c = homodiff.Cascade(h=0.1, stages=st)
    >>> for k in range(8):
    ...     est = c.update((0.1 * k) ** 2)
    >>> round(est.acceleration, 6)
    2.0
    """

    _kind = _KIND_CASCADE

    def __new__(cls, *args: Any, **kwargs: Any) -> "Cascade":
        # family stages of any order (as in cascade()): the streaming mixed
        # cascade of homodiff/family/streaming.py, a subclass
        if cls is Cascade:
            from .family import cascade as _fcascade  # (the family imports this module)

            if _fcascade.is_mixed(kwargs.get("stages")):
                from .family.streaming import MixedCascade

                return object.__new__(MixedCascade)
        return object.__new__(cls)

    def __init__(self, h: float, *, stages: Any, channels: Any = None,
                 state: State | None = None, dtype: Any = np.float64):
        hv = _check_h(h)
        self._setup(hv, _stages_from_dicts(stages, hv, "Cascade"), channels, state,
                    dtype=dtype)

    def _pack1(self, vals: tuple):
        vals = tuple(vals)
        return _tuple_new(CascadeEstimate,
                          (vals[0], vals[1], vals[2] if len(vals) > 2 else None, vals))

    def __repr__(self) -> str:
        return (f"Cascade(h={self._h!r}, stages={[s.as_dict() for s in self._stages]!r}, "
                f"channels={self.channels!r})")
