"""Offline (zero-lag) estimates from a whole record: ``causal=False``.

Every causal differentiator of the package lags: its output at ``t_k`` is,
to first order, the derivative at ``t_k - d`` (``d`` depends on the method,
its gains and the signal; docs/methods.md, "Offline mode"). A record held
as a whole can also be read backwards. The offline estimate is

    D_i(t_k) = ( F_i(t_k) + (-1)^i B_i(t_k) ) / 2,

with ``F`` the causal method run forwards and ``B`` the same method run
over the time-reversed record (``y(-t)``, whose i-th derivative is
``(-1)^i y^(i)``), mapped back to forward time. For a linear method with
frequency response ``H(w)`` the backward pass has ``conj(H(w))``, so the
combination has the real response ``Re H(w)``: zero phase, no lag, and any
constant time offset of the outputs (the predictions at ``t_k + h`` of the
semi-implicit schemes, the ``t_k - h/2`` of a backward difference) cancels
as well. This is the two-filter form of a fixed-interval smoother
(Fraser and Potter 1969) with equal weights. For the family's chain
schemes (euler, taylor, implicit, sihd) the default is the weighted form
of the same paper, ``D = W_f F + W_b B`` over all the outputs at once, the
weights from the error covariances of the linearised discrete scheme at
the record's period (:func:`fraser_potter_weights`,
:mod:`homodiff.offline_weights`), the outputs first moved to ``t_k``
(:class:`Combination`); :func:`combining` selects the equal weights, or
the adaptive kind (those weights mixed per sample towards the pass whose
own residual is the smaller). The measurements behind the choice are in
docs/methods.md ("Offline mode") and docs/benchmarks-offline.md.

The start-up transient of each pass (default start ``z_0 = y_0``, higher
states 0) is run off the record: each pass first runs over
``EDGE_SAMPLES`` samples of the point reflection of the record about its
first sample (``2 y_0 - y_j`` at ``2 t_0 - t_j``, continuous in value and
slope), whose outputs are discarded.

:class:`TwoPass` is the engine. It reads its samples from a *source* by row
ranges (an array, or :class:`Spool`, a temporary file filled chunk by chunk)
and keeps the forward outputs in a *store* (an array, or a temporary file),
so that a record of any length runs in memory bounded by the chunk: the
forward pass over chunks in order, the backward pass over chunks from the
end with each chunk reversed, the combination written in place. Both passes
carry the state over chunks (bitwise the same as one pass), and the
extension and the combination are per sample, so the result does not
depend on the chunk size (tested). For a whole record in memory with one
period, the backward pass runs in the core fused with the combination
(:meth:`TwoPass._fused_backward`, core/src/offline.c), bitwise the same.
"""
from __future__ import annotations

import contextlib
import contextvars
import os
import shutil
import tempfile
import types
from typing import Any, Callable

import numpy as np

#: Samples of the reflected extension run before each pass (fewer for a
#: shorter record: all but one sample). Long enough for the start-up
#: transient of a tuned differentiator to die out (at h = 1 ms, 2 s); a
#: fixed count so that the cost over a long record stays 2 passes.
EDGE_SAMPLES = 2048

_F64 = np.dtype(np.float64)


# ------------------------------------------------------------ sources and stores

class ArraySource:
    """Samples held in memory: ``y`` (C, n) float64, ``t`` (n,) or None."""

    def __init__(self, y: np.ndarray, t: np.ndarray | None):
        self.y, self.t = y, t
        self.rows = y.shape[1]
        self.channels = y.shape[0]

    def read(self, a: int, b: int):
        return self.y[:, a:b], (None if self.t is None else self.t[a:b])


class Spool:
    """A temporary file of rows ``[t,] y_0 ... y_{C-1}`` (float64), written
    in order by :meth:`push` and read back by row ranges (either way), so a
    stream that can be read only once (a pipe) can be run offline. Only the
    rows asked for are in memory. Removed by :meth:`close`."""

    def __init__(self, channels: int, timed: bool, folder: str):
        self.channels = channels
        self.timed = timed
        self.width = channels + (1 if timed else 0)
        self.path = os.path.join(folder, "samples.f64")
        self.f = open(self.path, "w+b")
        self.rows = 0

    def push(self, y: np.ndarray, t: np.ndarray | None) -> None:
        """Append ``y`` (C, m) (and its times ``t`` (m,))."""
        y = np.asarray(y, dtype=np.float64).reshape(self.channels, -1)
        block = np.vstack([t[None, :], y]) if self.timed else y
        self.f.seek(self.rows * self.width * 8)
        np.ascontiguousarray(block.T).tofile(self.f)
        self.rows += y.shape[1]

    def read(self, a: int, b: int):
        self.f.seek(a * self.width * 8)
        block = np.fromfile(self.f, dtype=_F64, count=(b - a) * self.width)
        block = block.reshape(b - a, self.width).T
        if self.timed:
            return np.ascontiguousarray(block[1:]), np.ascontiguousarray(block[0])
        return np.ascontiguousarray(block), None

    def close(self) -> None:
        self.f.close()


class ArrayStore:
    """Outputs held in memory, (K, C, n); ``outputs`` None: K of the first
    block written."""

    def __init__(self, outputs: int | None, channels: int, rows: int):
        self.rows, self.channels = rows, channels
        self.a = None if outputs is None else np.empty((outputs, channels, rows),
                                                       dtype=np.float64)

    def write(self, a: int, d: np.ndarray) -> None:
        if self.a is None:
            self.a = np.empty((d.shape[0], self.channels, self.rows), dtype=np.float64)
        if a == 0 and d.shape == self.a.shape and d.dtype == _F64 and d.flags.writeable:
            self.a = d  # the whole record in one block: kept, not copied
        elif not np.shares_memory(d, self.a):  # (combined in place: already there)
            self.a[:, :, a:a + d.shape[2]] = d

    def read(self, a: int, b: int) -> np.ndarray:
        return self.a[:, :, a:b]


class FileStore:
    """Outputs in a temporary file, row-major (row, output, channel)."""

    def __init__(self, outputs: int, channels: int, folder: str, name: str = "outputs.f64"):
        self.k, self.c = outputs, channels
        self.f = open(os.path.join(folder, name), "w+b")

    def write(self, a: int, d: np.ndarray) -> None:
        self.f.seek(a * self.k * self.c * 8)
        np.ascontiguousarray(np.moveaxis(d, 2, 0)).tofile(self.f)

    def read(self, a: int, b: int) -> np.ndarray:
        self.f.seek(a * self.k * self.c * 8)
        d = np.fromfile(self.f, dtype=_F64, count=(b - a) * self.k * self.c)
        return np.ascontiguousarray(np.moveaxis(d.reshape(b - a, self.k, self.c), 0, 2))

    def close(self) -> None:
        self.f.close()


# ------------------------------------------------------------ the combination

from .offline_weights import (  # noqa: E402  (re-exported: the combination's algebra)
    adaptive_mix, fraser_potter_weights, nominal_period, pass_residual_energy,
    polynomial_map, residual_decay, signs, taylor_matrix)


class Combination:
    """How the two passes are combined, per sample:
    ``D = W_f T(-d_f) F + W_b T(d_b) S R`` with ``F`` the forward outputs,
    ``R`` the backward pass's own (reversed-time) outputs in forward order,
    ``S = diag((-1)^i)``, and ``T(tau)`` the Taylor matrix
    (``T_ij = tau^(j-i)/(j-i)!``) that moves a scheme's outputs from the
    instant they describe (``t_k + d``: ``d`` = the step's period for the
    predicting schemes, 0 for the implicit one; docs/methods.md, "Time
    convention") to ``t_k``.

    ``weights`` None: the equal weights ``W_f = W_b = I/2``, where the
    offsets cancel by symmetry and no shift is needed (:func:`combine`);
    else (W_f, W_b) of :func:`fraser_potter_weights` and ``predicts``.
    ``model(tau)``: the weights at a period, for a record whose period is
    known only from its timestamps (:meth:`for_record`). ``decay``
    (adaptive kind, not None): the per-sample decay of each pass's residual
    average (:func:`pass_residual_energy`); the passes then give one row
    more, that average, and the outputs are mixed by
    :func:`adaptive_mix` around the constant combination."""

    def __init__(self, weights: tuple[np.ndarray, np.ndarray] | None = None,
                 predicts: bool = False, model: Callable | None = None,
                 decay: Any = None, unbias: np.ndarray | None = None):
        self.weights, self.predicts = weights, bool(predicts)
        self.model, self.decay = model, decay
        #: ``M^-1`` of :func:`~homodiff.offline_weights.polynomial_map` at the
        #: record's period, applied to each pass (in its own time) after the
        #: shift: None where the shifted outputs are already exact on
        #: polynomials (taylor, sihd)
        self.unbias = unbias

    @property
    def equal(self) -> bool:
        return self.weights is None

    @property
    def adaptive(self) -> bool:
        """The weights vary per sample (no constant-matrix form)."""
        return self.decay is not None

    @property
    def extra_rows(self) -> int:
        """Rows the passes give beyond the outputs (the adaptive residual)."""
        return 1 if self.adaptive else 0

    def for_record(self, t: Any) -> "Combination":
        """This combination for a record with timestamps ``t`` (its first
        ones, which every chunking reads alike): the weights (and the
        residual decay) at their median period; itself where they do not
        depend on it."""
        if self.model is None or t is None:
            return self
        t = np.asarray(t)
        return self.model(nominal_period(np.diff(t)) if t.size > 1 else None)

    def constant_matrices(self, k: int, tau_f: Any = None, tau_b: Any = None
                          ) -> tuple[np.ndarray, np.ndarray] | None:
        """(M_f, M_b) (K x K) when this combination is, at every sample of a
        block whose periods are ``tau_f``/``tau_b`` (scalars), the same
        linear map ``D = M_f F + M_b R`` of the forward outputs and of the
        backward pass's own ones (its signs, shifts and polynomial map folded
        in); None when it is not (per-sample periods, the adaptive kind).
        :meth:`__call__` and :class:`TwoPass`'s fused backward pass read it:
        a kind that is not such a map must return None."""
        if self.adaptive or np.ndim(tau_f) != 0 or np.ndim(tau_b) != 0:
            return None
        if self.weights is None:
            return _equal_matrices(k)
        wf, wb = self.weights
        sd = np.diag(signs(k))
        u = np.eye(k) if self.unbias is None else self.unbias
        if self.predicts:
            u_f = u @ taylor_matrix(k, -float(tau_f or 0.0))
            u_b = u @ taylor_matrix(k, -float(tau_b or 0.0))
        else:
            u_f = u_b = u
        return wf @ u_f, wb @ sd @ u_b

    def __call__(self, fwd: np.ndarray, bwd: np.ndarray, out: np.ndarray | None = None,
                 finite: bool = False, tau_f: Any = None, tau_b: Any = None) -> np.ndarray:
        """The combination of a block (K, C, m) (``out`` may be ``fwd``);
        ``tau_f``/``tau_b``: the forward and backward periods of its samples
        (scalars or (m,)), read by a predicting scheme only."""
        if self.adaptive:
            return self._adaptive(fwd, bwd, out, tau_f, tau_b)
        if self.weights is None:
            return combine(fwd, bwd, out=out, finite=finite)
        wf, wb = self.weights
        k = fwd.shape[0]
        if np.ndim(tau_f) == 0 and np.ndim(tau_b) == 0:
            # one period throughout: shift and signs folded into two constant
            # matrices, D = M_f F + M_b R (no temporaries of the passes)
            mf, mb = self.constant_matrices(k, tau_f, tau_b)
            # in place only when no sample needs the fill below (it reads F)
            res = (out if finite and out is not None and out.flags.c_contiguous
                   and not np.shares_memory(out, bwd) else np.empty(fwd.shape))
            _native_combine(mf, mb, fwd, bwd, res)  # one native pass (may be in place)
        if finite and np.ndim(tau_f) == 0 and np.ndim(tau_b) == 0:
            if out is None:
                return res
            out[...] = res
            return out
        f, b = self._at_tk(fwd, bwd, tau_f, tau_b)
        if np.ndim(tau_f) != 0 or np.ndim(tau_b) != 0:
            res = _matmul(wf, f, _matmul(wb, b))
        return _fill(res, f, b, finite, out)

    def _at_tk(self, fwd: np.ndarray, bwd: np.ndarray, tau_f: Any, tau_b: Any):
        """The two passes' outputs at t_k, in forward time: T(-d_f) F, T(d_b) S R."""
        s = signs(fwd.shape[0]).reshape(-1, 1, 1)
        f = _shift(fwd, -tau_f) if self.predicts else fwd
        if self.unbias is None:
            b = _shift(s * bwd, tau_b) if self.predicts else s * bwd
            return f, b
        b = _shift(bwd, -tau_b) if self.predicts else bwd
        return _matmul(self.unbias, f), s * _matmul(self.unbias, b)

    def _adaptive(self, fwd, bwd, out, tau_f, tau_b) -> np.ndarray:
        """The adaptive kind: the passes' last rows are their residual
        averages (docs/methods.md, Offline mode, adaptive combination)."""
        k = fwd.shape[0] - 1
        f, b = self._at_tk(fwd[:k], bwd[:k], tau_f, tau_b)
        wf, wb = self.weights
        base = _matmul(wf, f, _matmul(wb, b))
        rho_f, rho_b = fwd[k], bwd[k]
        res = np.empty(fwd.shape)
        res[:k] = adaptive_mix(base, f, b, rho_f, rho_b)
        res[k] = np.fmin(rho_f, rho_b)  # (not an output: the row the passes gave)
        res[:k] = _fill(res[:k], f, b, False, None)
        if out is None:
            return res
        out[...] = res
        return out


def _fill(res: np.ndarray, f: np.ndarray, b: np.ndarray, finite: bool,
          out: np.ndarray | None) -> np.ndarray:
    """``res`` where both passes have an estimate, else the one that has
    (``finite``: the caller knows both have), into ``out``."""
    if not finite:
        okf = np.all(np.isfinite(f), axis=0)
        okb = np.all(np.isfinite(b), axis=0)
        res = np.where(okf & okb, res, np.where(okf, f, b))
    if out is None:
        return res
    out[...] = res
    return out


def _matmul(w: np.ndarray, d: np.ndarray, acc: np.ndarray | None = None) -> np.ndarray:
    """``acc + w @ d`` over axis 0 of d (K, C, m), one element-wise product
    and sum per term in a fixed order, so that every sample's result is the
    same bits whatever the block (a BLAS product sums in block-dependent
    order). ``acc`` (if given) is updated in place."""
    out = np.zeros(d.shape, dtype=np.float64) if acc is None else acc
    tmp = np.empty(d.shape[1:], dtype=np.float64)
    for i in range(w.shape[0]):
        for j in range(w.shape[1]):
            if w[i, j] != 0.0:
                np.multiply(d[j], w[i, j], out=tmp)
                out[i] += tmp
    return out


def _shift(d: np.ndarray, tau: Any) -> np.ndarray:
    """``T(tau) d``: outputs (K, C, m) describing t moved to t + tau
    (``z_i + sum_j tau^j / j! z_(i+j)``, the Taylor polynomial of the
    states, exact for polynomials of degree < K); ``tau`` scalar or (m,)."""
    out = d.copy()
    k = d.shape[0]
    tau = np.asarray(tau, dtype=np.float64)
    c = np.ones_like(tau)
    for j in range(1, k):
        c = c * tau / j
        out[:k - j] += c * d[j:]
    return out


EQUAL = Combination()


#: The combinations :func:`combining` selects.
COMBINATIONS = ("fraser-potter", "equal", "adaptive", "fraser-potter-discrete")
_COMBINING = contextvars.ContextVar("homodiff_offline_combining", default="fraser-potter")


@contextlib.contextmanager
def combining(kind: str):
    """Within the block, offline estimates combine their passes with
    ``kind``:

    - "fraser-potter" (the default): :func:`fraser_potter_weights` of the
      continuous observer where they apply (the chain schemes), else equal;
    - "equal" (every method): ``(F + B)/2``;
    - "fraser-potter-discrete": the weights from the covariances of the
      discrete scheme at the record's period
      (:func:`~homodiff.offline_weights.discrete_covariances`);
    - "adaptive" (the chain schemes): the default combination mixed per
      sample towards the pass whose own residual is the smaller
      (:func:`~homodiff.offline_weights.adaptive_mix`; others: equal).

    The implicit and Euler schemes' passes are first made exact on
    polynomials (:func:`~homodiff.offline_weights.polynomial_map`). All are
    zero-phase for a linear member (the adaptive one: symmetric in the two
    directions); none is best on every signal (docs/methods.md, "Offline
    mode"; docs/benchmarks-offline.md), so a tuner may try each.
    ``tune(..., causal=False)`` takes every kind but "adaptive"."""
    if kind not in COMBINATIONS:
        raise ValueError(f"kind must be one of {', '.join(COMBINATIONS)}; got {kind!r}")
    token = _COMBINING.set(kind)
    try:
        yield
    finally:
        _COMBINING.reset(token)


def combination_for(fn: Callable, kwargs: dict, h: Any = None) -> Combination:
    """The combination of ``fn(**kwargs)``'s passes at the sampling period
    ``h`` (None: the record's, from its timestamps, :meth:`Combination.for_record`):
    Fraser-Potter weights for a family member that is one chain of
    integrators with gains (schemes euler, taylor, implicit, sihd); equal
    weights for the others (the seeds' methods, whose outputs at different
    instants per output do not fit one Taylor shift; the filtering and
    equivalent schemes, whose linear model is not the chain; cascades). A
    homogeneous member (alpha < 1) gets the weights of its linearisation at
    ``|e| = amplitude`` (1 when the gains are given directly):
    ``k_i amplitude^(p_i - 1)``, the gains ``kappa_i omega^(i+1)`` of the
    scale-free form."""
    from .family import params as FP
    if _COMBINING.get() == "equal" or getattr(fn, "__name__", "") != "differentiate":
        return EQUAL
    method = kwargs.get("method")
    if not FP.is_family_call(method, kwargs.get("order"), kwargs.get("gains"),
                             kwargs.get("L"), kwargs.get("omega")):
        return EQUAL
    keys = ("order", "alpha", "gains", "L", "omega", "amplitude", "theta", "flags",
            "n_filter", "r")
    try:
        p = FP.resolve(method, **{k: kwargs[k] for k in keys if k in kwargs})
    except (TypeError, ValueError):
        return EQUAL  # the call itself names the bad parameter
    return combination_of(p.method, p.order, p.alpha, p.gains, kwargs.get("amplitude"),
                          theta=p.theta, h=h)


#: The family's schemes that are one chain of integrators with gains.
CHAIN_SCHEMES = ("euler", "taylor", "implicit", "sihd")
#: Those whose outputs, moved to t_k, are not exact on polynomials of degree
#: <= n: each pass is mapped by M^-1 (offline_weights.polynomial_map) first.
UNBIASED_SCHEMES = ("euler", "implicit")


def combination_of(method: str, order: int, alpha: float, gains, amplitude: Any = None,
                   theta: float = 0.0, h: Any = None) -> Combination:
    """The combination of a family member (:func:`combination_for`), from
    its resolved parameters; ``amplitude`` None: 1 (in the units of y); the
    weights are those of the discrete scheme at the period ``h`` (None:
    the continuous observer's until :meth:`Combination.for_record` gives
    the record's period). Where the linear member is not stable at that
    period (no covariance): the equal weights."""
    kind = _COMBINING.get()
    if kind == "equal" or method not in CHAIN_SCHEMES:
        return EQUAL
    amp = float(amplitude or 1.0)
    lin = [float(g) * amp ** (((i + 1) * alpha - i) - 1.0)
           for i, g in enumerate(list(gains)[:order + 1])]

    adaptive = kind == "adaptive"

    def at(tau):
        # the linear member not stable at this period (no covariance, no
        # polynomial map): the equal weights (the adaptive kind keeps its
        # form, so that its passes' extra row does not depend on the period)
        half = (0.5 * np.eye(order + 1), 0.5 * np.eye(order + 1))
        w = fraser_potter_weights(lin, method, tau if kind == "fraser-potter-discrete"
                                  else None, theta)
        u = None
        if w is not None and method in UNBIASED_SCHEMES and tau is not None:
            mp = polynomial_map(method, lin, tau, theta)
            w, u = (None, None) if mp is None else (w, np.linalg.inv(mp))
        if w is None and not adaptive:
            return EQUAL
        return Combination(half if w is None else w, predicts=method != "implicit",
                           decay=residual_decay(lin, tau) if adaptive else None, unbias=u)

    if h is not None:
        return at(float(h))
    comb = at(None)
    if comb is EQUAL:  # (the shared instance stays without a model)
        comb = Combination()
    comb.model = at
    return comb


def combine(fwd: np.ndarray, bwd: np.ndarray, out: np.ndarray | None = None,
            finite: bool = False) -> np.ndarray:
    """(F + (-1)^i B) / 2 per output i (axis 0), ``bwd`` already in forward
    time order, into ``out`` (may be ``fwd`` itself); where one pass has no
    estimate (NaN: before its first accepted sample) the other one's.
    ``finite``: the caller knows both are finite (every sample of the block
    was accepted: the core's outputs are then finite, docs/methods.md,
    Saturation); else a sum (one pass, no temporary) decides, and a NaN
    sends the block to the careful path, which keeps F for the fill."""
    if not finite and not (np.isfinite(fwd.sum()) and np.isfinite(bwd.sum())):
        s = signs(fwd.shape[0]).reshape((-1,) + (1,) * (fwd.ndim - 1))
        b = s * bwd
        nf, nb = np.isnan(fwd), np.isnan(b)
        res = np.where(nf, b, np.where(nb, fwd, 0.5 * (fwd + b)))
        if out is None:
            return res
        out[...] = res
        return out
    k = fwd.shape[0]
    if k > NATIVE_MAX_OUTPUTS:  # a long cascade: per output, in numpy
        res = np.empty(fwd.shape, dtype=np.float64) if out is None else out
        for i in range(k):
            (np.subtract if i % 2 else np.add)(fwd[i], bwd[i], out=res[i])
        res *= 0.5
        return res
    if out is None or not out.flags.c_contiguous or np.shares_memory(out, bwd):
        res = np.empty(fwd.shape, dtype=np.float64)
    else:
        res = out
    # one native pass, 0.5 F_i + (+-0.5) R_i: the same bits as (F_i +- R_i) / 2
    # (scaling by 1/2 is exact), as the careful path above computes them
    _native_combine(*_equal_matrices(k), fwd, bwd, res)
    if out is not None and res is not out:
        out[...] = res
        return out
    return res


#: Outputs the binding's combination takes (the family's order 7 + 1).
NATIVE_MAX_OUTPUTS = 8


def _equal_matrices(k: int) -> tuple[np.ndarray, np.ndarray]:
    """(M_f, M_b) of the equal weights, ``D_i = 0.5 F_i + (+-0.5) R_i``."""
    return 0.5 * np.eye(k), 0.5 * np.diag(signs(k))


def _native_combine(mf: np.ndarray, mb: np.ndarray, fwd: np.ndarray, bwd: np.ndarray,
                    res: np.ndarray) -> None:
    """``res = mf F + mb B`` per sample (K, ..., m) by the binding's
    ``offline_combine`` (bwd in forward order; read in its own reversed
    order, no copy when it is a reversed view)."""
    from . import _core
    k, m = fwd.shape[0], fwd.shape[-1]
    f = np.ascontiguousarray(fwd).reshape(k, -1, m)
    r = np.ascontiguousarray(bwd[..., ::-1]).reshape(k, -1, m)
    _core.offline_combine(np.ascontiguousarray(mf), np.ascontiguousarray(mb), f, r,
                          res.reshape(k, -1, m))


def _beyond_end(d_end: np.ndarray, yb: np.ndarray, tb: Any, h: Any):
    """The backward pass's warm-up, in its own (reversed) time: the forward
    pass's estimates at the record's end ``d_end`` (K, C) (position and
    derivatives) as a Taylor polynomial, sampled after the end on the mirror
    image of the last m periods (``yb`` (C, m+1), ``tb``: the last m+1
    samples and times), the farthest sample first. A channel whose estimate
    is not finite (no accepted sample) gets the point reflection about its
    last sample instead."""
    m = yb.shape[1] - 1
    if tb is None:
        tau = h * np.arange(m, 0, -1, dtype=np.float64)
        t_rev = None
    else:
        gap = tb[-1] - tb[:-1]                    # t_end - t_(end-j), j = m ... 1
        t_rev = -(tb[-1] + gap)                   # reversed time, increasing
        tau = (gap / np.timedelta64(1, "s") if np.asarray(gap).dtype.kind == "m"
               else gap).astype(np.float64)
    # the constant term is the last sample itself where it is finite (the
    # position output of a predicting scheme describes t_end + h)
    y = np.where(np.isfinite(yb[:, -1:]), yb[:, -1:], d_end[0][:, None]) * np.ones((1, m))
    fact = 1.0
    for i in range(1, d_end.shape[0]):
        fact *= max(i, 1)
        y += d_end[i][:, None] * tau[None, :] ** i / fact
    bad = ~np.all(np.isfinite(d_end), axis=0)
    if bad.any():
        y[bad] = (2.0 * yb[:, -1:] - yb[:, :-1])[bad]
    return y, t_rev


def _reflect(yb: np.ndarray, tb: Any):
    """Point reflection about the first sample of ``yb`` (C, m+1) (and
    ``tb``): the m samples ``2 y_0 - y_j`` at ``2 t_0 - t_j``, j = m ... 1
    (in increasing time). A channel whose first sample is not finite pivots
    on its first finite one (its NaN samples stay rejected)."""
    piv = yb[:, :1]
    bad = ~np.isfinite(piv[:, 0])
    if bad.any():
        piv = piv.copy()
        for c in np.flatnonzero(bad):
            ok = np.flatnonzero(np.isfinite(yb[c]))
            if ok.size:
                piv[c, 0] = yb[c, ok[0]]
    y_ext = 2.0 * piv - yb[:, :0:-1]
    t_ext = None if tb is None else (tb[0] + tb[0]) - tb[:0:-1]
    return y_ext, t_ext


# ------------------------------------------------------------ the engine

class _PassAgain:
    """A record pass of a :class:`TwoPass` with lazy health: its result is
    not kept (the combination overwrites the forward outputs in place; the
    fused backward pass stores none), so the pass is run again from its
    start state when its health is first read. The core is deterministic:
    the same samples from the same state give the same outputs bit for bit,
    hence the pass's own health (tested against the eager health)."""

    def __init__(self, step: Callable, y: np.ndarray, t: Any, state: Any):
        self.step, self.y, self.t, self.state = step, y, t, state

    @property
    def diagnostics(self):
        self.step(self.y, self.t, self.state)
        return self.step.last["result"].diagnostics


def _backward_bank(st: Any, channels: int):
    """A native bank of ``channels`` channels holding the state ``st`` of a
    pass with a nominal period (homodiff._core; the one :func:`stepper`'s
    calls make and load), or None for a kind without one here (a cascade of
    family stages, a float32 state)."""
    from .differentiators.state import State
    from .family.state import FamilyState
    if getattr(st, "dtype", None) != "float64":
        return None
    if isinstance(st, State):
        from .differentiators.bank import _load, _new_bank
        bank = _new_bank(st.kind, st.stages, st.h, channels)
        _load(bank, st)
        return bank
    if isinstance(st, FamilyState):
        from .family.batch import new_bank
        from .family.state import pack
        bank = new_bank(st.params.row(st.h)[None, :].repeat(channels, axis=0), _F64)
        bank.load(*pack(st))
        return bank
    return None


class TwoPass:
    """The offline estimate of one causal method over a source of samples.

    ``step(y (C, m), t (m,) or None, state) -> (outputs (K, C, m), state)``
    runs the causal method over a block from ``state`` (None: the default
    start); :func:`stepper` builds it from ``differentiate``/``cascade``
    keywords. ``store`` receives the forward outputs and then the combined
    ones. ``chunk`` rows are in memory at a time."""

    def __init__(self, step: Callable, source, store, chunk: int, lazy_health: bool = False):
        if chunk < 1:
            raise ValueError(f"chunk must be an integer >= 1, got {chunk!r}")
        self.step, self.src, self.store, self.chunk = step, source, store, int(chunk)
        self.last_state = None  # the forward pass's final state (diagnostics)
        self.warm_state = None  # its state after the extension (None: none run)
        #: per pass ("forward", "backward"): the health of its record chunks
        #: (HEALTH_FIELDS, merged over chunks by :func:`merge_health`)
        self.health: dict[str, dict | None] = {"forward": None, "backward": None}
        #: ``lazy_health``: the health is computed only when asked
        #: (:func:`offline_health`), as a causal result's: ``results`` keeps
        #: the warm-ups' results and, for each record pass, what runs it again
        #: (:class:`_PassAgain`: its outputs are overwritten by the
        #: combination or, fused, never stored). For one chunk only.
        self.lazy = bool(lazy_health)
        self.results: list = []
        #: True once the backward pass ran fused with the combination in the
        #: core (:meth:`_fused_backward`), False for the generic path.
        self.fused = False

    def _note_health(self, which: str, again: tuple | None = None) -> None:
        """The health of the step just run (``which`` pass); ``again``: the
        (samples, times, start state) of a record pass, which a lazy health
        runs again instead of keeping its result."""
        if self.lazy and again is not None:
            self.results.append((which, _PassAgain(self.step, *again)))
            return
        res = getattr(self.step, "last", {}).get("result")
        if res is None:
            return
        if self.lazy:
            self.results.append((which, res))
        else:
            self.health[which] = merge_health(self.health[which], res.diagnostics)

    def _warm(self, yb: np.ndarray, tb: Any, which: str = "forward"):
        """The state after the reflected extension of ``(yb, tb)``'s start."""
        if yb.shape[1] < 2:
            return None
        y_ext, t_ext = _reflect(yb, tb)
        _, st = self.step(y_ext, t_ext, None)
        self._note_health(which)  # a pass diverging in its warm-up diverged
        return st

    def run(self) -> None:
        n, c = self.src.rows, self.chunk
        if n == 0:
            return
        m = min(n - 1, EDGE_SAMPLES)
        # forward
        yb, tb = self.src.read(0, m + 1)
        comb = record_combination(self.step, tb)
        st = self.warm_state = self._warm(yb, tb)
        for a in range(0, n, c):
            b = min(n, a + c)
            y, t = self.src.read(a, b)
            d, st_next = self.step(y, t, st)
            self._note_health("forward", (y, t, st))
            st = st_next
            self.store.write(a, d)
        self.last_state = st
        # backward: the record reversed in time (t -> -t), chunks from the end
        st = None
        if m >= 1:
            yb, tb = self.src.read(n - 1 - m, n)
            d_end = np.asarray(self.store.read(n - 1, n))[:, :, 0]
            d_end = d_end[:d_end.shape[0] - comb.extra_rows]
            y_ext, t_ext = _beyond_end(d_end, yb, tb, getattr(self.step, "h", None))
            _, st = self.step(y_ext, t_ext, None)
            self._note_health("backward")
        if self._fused_backward(comb, st):
            return
        for b in range(n, 0, -c):
            a = max(0, b - c)
            y, t = self.src.read(a, b)
            y_rev, t_rev = y[:, ::-1], None if t is None else -t[::-1]
            d, st_next = self.step(y_rev, t_rev, st)
            self._note_health("backward", (y_rev, t_rev, st))
            st = st_next
            fwd = self.store.read(a, b)
            self.store.write(a, comb(fwd, d[:, :, ::-1], out=fwd,
                                     finite=bool(np.isfinite(y.sum())),
                                     **self._taus(comb, a, b)))

    def _taus(self, comb: Any, a: int, b: int) -> dict:
        """The periods ``comb`` reads for samples a ... b-1 (a predicting
        scheme's shift: :meth:`_periods`), as its keywords."""
        if comb.equal or not getattr(comb, "predicts", False):
            return {}
        return self._periods(a, b, getattr(self.step, "h", None))

    def _fused_backward(self, comb: Any, st: Any) -> bool:
        """The backward pass over the whole record fused with the
        combination, in the core (homodiff/offline.h): the record read from
        its last sample in place (no reversed copy), the combination written
        over the forward outputs sample by sample (no backward outputs
        stored), bitwise the generic path's (tested). Where it applies: one
        chunk with the lazy health (which runs the pass again), a uniform
        period, every sample finite (the generic path fills a pass's missing
        estimates from the other), a combination that is one constant
        linear map (``constant_matrices``), the store's outputs one float64
        array and a native bank for the state (``_backward_bank``). Returns
        False, having done nothing, where it does not."""
        n = self.src.rows
        matrices = getattr(comb, "constant_matrices", None)
        if not self.lazy or self.chunk < n or st is None or matrices is None:
            return False
        y, t = self.src.read(0, n)
        fwd = self.store.read(0, n)
        if (t is not None or not isinstance(fwd, np.ndarray) or fwd.dtype != _F64
                or not fwd.flags.c_contiguous or not fwd.flags.writeable
                or fwd.shape[0] > NATIVE_MAX_OUTPUTS or np.shares_memory(fwd, y)):
            return False
        mats = matrices(fwd.shape[0], **self._taus(comb, 0, n))
        if mats is None or not np.isfinite(y.sum()):
            return False
        bank = _backward_bank(st, y.shape[0])
        if bank is None:
            return False
        mf, mb = (np.ascontiguousarray(x, dtype=_F64) for x in mats)
        bank.offline_backward(np.ascontiguousarray(y, dtype=_F64), mf, mb, fwd)
        self._note_health("backward", (y[:, ::-1], None, st))
        self.fused = True
        return True

    def _periods(self, a: int, b: int, h: Any) -> dict:
        """The periods of samples a ... b-1 in each pass: forwards
        ``t_k - t_(k-1)`` (the first sample: ``t_1 - t_0``, the period of the
        reflected extension before it), backwards ``t_(k+1) - t_k`` (the
        last: ``t_(n-1) - t_(n-2)``); ``h`` for a uniform record."""
        n = self.src.rows
        lo, hi = max(a - 1, 0), min(b + 1, n)
        _, t = self.src.read(lo, hi)
        if t is None or n < 2:
            tau = float(h) if (t is None and n >= 2) else 0.0
            return {"tau_f": tau, "tau_b": tau}
        dt = np.diff(t)
        dt = (dt / np.timedelta64(1, "s") if dt.dtype.kind == "m" else dt).astype(np.float64)
        # dt[j] = t_(lo+j+1) - t_(lo+j)
        full = np.concatenate((dt[:1], dt, dt[-1:]))  # full[j] = period before sample lo+j
        tau_f = full[a - lo:b - lo]
        tau_b = full[a - lo + 1:b - lo + 1]
        return {"tau_f": tau_f, "tau_b": tau_b}


#: The health fields of a result's diagnostics (docs/methods.md, Offline
#: mode: an offline result carries them from both passes).
HEALTH_FIELDS = ("variation_ratio", "chattering", "diverged")


def merge_health(acc: dict | None, diag: Any) -> dict | None:
    """``acc`` with the health of ``diag`` (a Diagnostics) folded in: the
    largest variation ratio, chattering or diverged where either is."""
    new = {k: getattr(diag, k, None) for k in HEALTH_FIELDS}
    if any(v is None for v in new.values()):
        return acc
    if acc is None:
        return {k: np.asarray(v) for k, v in new.items()}
    with np.errstate(invalid="ignore"):
        return {"variation_ratio": np.fmax(acc["variation_ratio"], new["variation_ratio"]),
                "chattering": acc["chattering"] | new["chattering"],
                "diverged": acc["diverged"] | new["diverged"]}


def offline_health(eng: "TwoPass") -> dict | None:
    """The health of an offline run: both passes' merged (None: none known)."""
    for which, res in eng.results:  # lazy: computed now, once
        eng.health[which] = merge_health(eng.health[which], res.diagnostics)
    eng.results = []
    f, b = eng.health["forward"], eng.health["backward"]
    if f is None or b is None:
        return f if b is None else b
    return merge_health(f, types.SimpleNamespace(**b))


def stepper(fn: Callable, h: Any, kwargs: dict, channels: tuple | None = None) -> Callable:
    """The block step of ``fn`` (``homodiff.differentiate`` or ``cascade``,
    causal) with ``kwargs``: samples last, timestamps ``t`` or period ``h``.
    ``channels``: the caller's channel shape (the states carry it; default:
    the blocks' (C,)). ``step.last["result"]``: the last call's result (a
    dict, not an attribute set inside ``step``: that would make the function
    a reference cycle, its buffers freed only by the garbage collector)."""
    last: dict = {}
    comb = combination_for(fn, kwargs, h)
    record = {"combination": comb}  # the record's (TwoPass: for_record)

    def step(y, t, state):
        kw = dict(kwargs)
        if t is None:
            kw["h"] = h
        else:
            kw["t"] = t
        c, m = y.shape
        yy = np.ascontiguousarray(y).reshape((channels if channels is not None else (c,)) + (m,))
        res = fn(yy, axis=-1, state=state, **kw)
        last["result"] = res  # its health: TwoPass
        d = res.derivatives
        d = np.asarray(d) if isinstance(d, np.ndarray) else np.stack(d)
        d = d.reshape(d.shape[0], c, m)
        rc = record["combination"]
        if rc.adaptive:  # one row more: this pass's residual average, carried
            carry = None if state is None else state.__dict__.get(_RESIDUAL_CARRY)
            rho, carry = pass_residual_energy(np.asarray(y, dtype=np.float64), d[0],
                                              rc.predicts, rc.decay, carry)
            d = np.concatenate([d, rho[None]])
            object.__setattr__(res.state, _RESIDUAL_CARRY, carry)
        return d, res.state
    step.h = h  # type: ignore[attr-defined]  (the backward warm-up's period)
    step.last = last  # type: ignore[attr-defined]
    step.combination = comb  # type: ignore[attr-defined]
    step.record = record  # type: ignore[attr-defined]
    return step


#: The attribute of a pass's state that carries its residual average
#: (adaptive kind) to the next block.
_RESIDUAL_CARRY = "_offline_residual"


def record_combination(step: Callable, t: Any) -> Combination:
    """The combination of ``step`` for the record whose first timestamps
    are ``t`` (None: uniform), set for its passes (:func:`stepper`)."""
    comb = getattr(step, "combination", EQUAL).for_record(t)
    rec = getattr(step, "record", None)
    if rec is not None:
        rec["combination"] = comb
    return comb


class TempFolder:
    """A temporary folder removed on close (also after an error)."""

    def __init__(self, prefix: str = "homodiff-offline-", folder: str | None = None):
        self.path = tempfile.mkdtemp(prefix=prefix, dir=folder)

    def close(self) -> None:
        shutil.rmtree(self.path, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# ------------------------------------------------------------ the API path

def _relative_time(t: Any, n: int):
    """``t`` for the passes: float seconds as given, timestamps as
    timedelta64 since the first one (exact integers, negatable)."""
    from . import _inputs
    t = _inputs.as_timestamps(t)
    arr = np.asarray(t)
    if arr.ndim != 1 or arr.shape[0] != n:
        raise ValueError(f"t must be one-dimensional with one time per sample ({n}), "
                         f"got shape {arr.shape}")
    if arr.dtype.kind in "mM":
        return arr - arr[0] if n else arr
    if arr.dtype.kind not in "iuf" or arr.dtype == np.bool_:
        raise ValueError(f"t must hold real numbers or timestamps, got dtype {arr.dtype}")
    return arr.astype(np.float64)


def run_offline(fn: Callable, y: Any, h: Any, t: Any, axis: Any, state: Any, out: Any,
                kwargs: dict, caller: str):
    """``fn(y, ..., causal=False)``: the whole record in memory, one chunk."""
    from . import _inputs
    if state is not None:
        raise ValueError(f"state: {caller}(causal=False) reads the whole record (forwards "
                         "and backwards) and takes no state; carry a state over chunks "
                         "with causal=True, or run a long file with homodiff.offline.TwoPass "
                         "(the CLI's `homodiff run --offline`)")
    if h is None and t is None and not _inputs._is_pandas(y):
        raise TypeError(f"{caller}() needs the sampling period h or the timestamps t")
    if h is not None and t is not None:
        raise TypeError(f"{caller}() takes either h or t, not both")
    y, t, axis, wrap = _inputs.prepare(y, h, t, axis, out, caller)
    arr = np.asarray(y)
    if arr.dtype.kind not in "biuf":
        raise TypeError(f"y must hold real numbers, got dtype {arr.dtype}")
    ax = -1 if axis is None else int(axis)
    if not -arr.ndim <= ax < max(arr.ndim, 1):
        raise ValueError(f"axis {axis} is out of range for y of {arr.ndim} dimensions")
    moved = np.moveaxis(np.asarray(arr, dtype=np.float64), ax, -1)
    chan, n = moved.shape[:-1], moved.shape[-1]
    if n == 0 or moved.size == 0:  # nothing to read twice: the causal call's answer
        res = fn(y, axis=axis, out=out, **({"h": h} if t is None else {"t": t}), **kwargs)
        return _inputs.wrap_result(res, wrap)
    y2 = np.ascontiguousarray(moved.reshape(-1, n))
    tt = None if t is None else _relative_time(t, n)
    step = stepper(fn, h, kwargs, tuple(chan))
    src = ArraySource(y2, tt)
    store = ArrayStore(None, y2.shape[0], n)  # K: the forward pass's
    eng = TwoPass(step, src, store, n, lazy_health=True)
    eng.run()
    k = store.a.shape[0] - step.combination.extra_rows  # (the adaptive residual: not an output)
    d = store.a[:k].reshape((k,) + chan + (n,))
    d = np.moveaxis(d, -1, ax % max(arr.ndim, 1) + 1) if arr.ndim > 1 else d
    derivs = tuple(d)
    if out is not None:
        outs = tuple(out)
        if len(outs) != len(derivs):
            raise ValueError(f"out must hold {len(derivs)} arrays (one per output), "
                             f"got {len(outs)}")
        for o, v in zip(outs, derivs):
            if not isinstance(o, np.ndarray) or o.shape != v.shape or o.dtype != np.float64:
                raise ValueError(f"out: each array must be float64 shaped {v.shape}")
        for o, v in zip(outs, derivs):
            np.copyto(o, v)
        derivs = outs
    res = object.__new__(OfflineResult)
    res.__dict__.update(position=derivs[0], velocity=derivs[1],
                        acceleration=derivs[2] if len(derivs) > 2 else None,
                        derivatives=d if out is None else derivs, state=eng.last_state)
    res.__dict__["causal"] = False
    res.__dict__["_engine"] = eng
    return _inputs.wrap_result(res, wrap)


from .differentiators import DiffResult  # noqa: E402  (homodiff's __init__ loaded it)


class OfflineResult(DiffResult):
    """The result of ``differentiate(..., causal=False)``: a DiffResult
    whose diagnostics carry the health of both passes, computed when first
    read (as a causal result's)."""

    @property
    def diagnostics(self):
        d = self.__dict__.get("_diagnostics")
        if d is None:
            eng = self.__dict__.pop("_engine")
            d = eng.last_state.diagnostics
            hl = offline_health(eng)
            if hl is not None:
                new = object.__new__(type(d))  # frozen dataclass: fields set once
                new.__dict__.update(d.__dict__, **{k: _ro(v) for k, v in hl.items()})
                d = new
            self.__dict__["_diagnostics"] = d
        return d

    def __getstate__(self):
        self.diagnostics  # the passes' results are not kept in a copy
        return {k: v for k, v in self.__dict__.items() if k != "_engine"}


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.array(a)
    a.setflags(write=False)
    return a


# ------------------------------------------------------------ populations (tuner)

def _backward_per_set(evaluate_set: Callable, fwd: np.ndarray, y2: np.ndarray,
                      h_k: Any, hk_rev: Any, combos: list | None, h: Any, m: int
                      ) -> np.ndarray:
    """The backward passes of a population, each set warmed up as
    :class:`TwoPass` warms it: on its own forward estimates at the record's
    end (:func:`_beyond_end`), then the reversed record; returned in forward
    time order, shaped like ``fwd`` (K, P, C, n)."""
    n = y2.shape[1]
    yb = y2[:, n - 1 - m:]
    tb = None
    if h_k is not None:  # the last m+1 times, relative (only their gaps are read)
        tb = np.concatenate(([0.0], np.cumsum(h_k[n - m:])))
    y_rev = y2[:, ::-1]
    rev = np.full(fwd.shape, np.nan)
    for p in range(fwd.shape[1]):
        k = fwd.shape[0] if combos is None or combos[p].equal else combos[p].weights[0].shape[0]
        y_ext, t_ext = _beyond_end(fwd[:k, p, :, -1], yb, tb, h)
        full = np.ascontiguousarray(np.concatenate([y_ext, y_rev], axis=1))
        hkf = None
        if hk_rev is not None:
            pe = np.concatenate(([hk_rev[0]], np.diff(t_ext)))
            hkf = np.ascontiguousarray(np.concatenate([pe, hk_rev]))
            hkf[m] = hk_rev[0]
        out = np.stack([np.asarray(z) for z in evaluate_set(p, full, hkf)])
        rev[:k, p] = out[:k, ..., m:][..., ::-1].reshape(rev[:k, p].shape)
    return rev


def population(evaluate: Callable, y2: np.ndarray, h_k: np.ndarray | None,
               combos: list | None = None, h: Any = None,
               evaluate_set: Callable | None = None) -> tuple:
    """Offline estimates of a population evaluation (the tuner's), equal to
    those of ``differentiate(..., causal=False)`` for each set (tested).

    ``evaluate(y (C, m), h_k (m,) or None)`` runs many parameter sets from
    the default start and returns its outputs z_0 ... z_(K-1), each shaped
    (P, C, m) (or (..., C, m) when ``combos`` is None). The forward pass
    warms up on the point reflection of the start, as in :class:`TwoPass`;
    the extension is prepended to the record (one fresh run over both is
    the same as the extension, then the record with its state).
    ``evaluate_set(p, y, h_k)``: the same for set p alone; with it each
    set's backward pass warms up on its own forward end estimates, as in
    :class:`TwoPass`, and the estimates are the API's bit for bit (uniform
    sampling; with periods, to the rounding of the times rebuilt from
    them); without it, on the reflection about the end. ``combos``:
    the :class:`Combination` of each set p (its outputs: the first
    ``len(combos[p].weights[0])`` of the K, or all for equal weights), with
    ``h`` the nominal period; None: equal weights for every set. Returns
    the combined outputs (K arrays)."""
    if combos is not None and any(c.adaptive for c in combos):
        raise ValueError("combining('adaptive'): tune(..., causal=False) combines its "
                         "sets with 'fraser-potter' or 'equal' only; tune under one of "
                         "those and run the tuned parameters under 'adaptive'")
    y2 = np.atleast_2d(np.asarray(y2, dtype=np.float64))
    n = y2.shape[1]
    m = min(max(n - 1, 0), EDGE_SAMPLES)

    def one(y, hk):
        ext, _ = _reflect(y[:, :m + 1], None)
        full = np.ascontiguousarray(np.concatenate([ext, y], axis=1))
        hkf = None
        if hk is not None:
            # extension sample i (i = 0 .. m-1) mirrors sample j = m - i; its
            # period is the one after j in forward order, hk[j + 1]
            pe = np.concatenate((hk[m:m + 1], hk[m:1:-1])) if m else hk[:0]
            hkf = np.ascontiguousarray(np.concatenate([pe, hk]))
            hkf[m] = hk[1] if n > 1 else hkf[m]
        return np.stack([np.asarray(z)[..., m:] for z in evaluate(full, hkf)])

    fwd = one(y2, h_k)
    hk_rev = None
    if h_k is not None:
        hk_rev = np.empty_like(h_k)
        hk_rev[0] = h_k[-1]
        hk_rev[1:] = h_k[:0:-1]  # reversed: sample j's period is the one after it
    if evaluate_set is None or m < 1:
        rev = one(np.ascontiguousarray(y2[:, ::-1]), hk_rev)[..., ::-1]
    else:
        rev = _backward_per_set(evaluate_set, fwd, y2, h_k, hk_rev, combos, h, m)
    if combos is None:
        return tuple(combine(fwd, rev))
    if h_k is None or n < 2:
        taus = {"tau_f": float(h) if n >= 2 else 0.0, "tau_b": float(h) if n >= 2 else 0.0}
    else:  # the periods of TwoPass._periods: h_k[j] = t_j - t_(j-1)
        taus = {"tau_f": np.concatenate((h_k[1:2], h_k[1:])),
                "tau_b": np.concatenate((h_k[1:], h_k[-1:]))}
    out = np.full(fwd.shape, np.nan)
    for p, comb in enumerate(combos):
        k = fwd.shape[0] if comb.equal else comb.weights[0].shape[0]
        f = np.ascontiguousarray(fwd[:k, p])
        out[:k, p] = comb(f, rev[:k, p], out=f, finite=bool(np.isfinite(y2.sum())), **taus)
    return tuple(out)


def population_family(rows: np.ndarray, y2: np.ndarray, h_k: np.ndarray | None,
                      evaluate: Callable, amplitude: Any = None) -> tuple:
    """:func:`population` for family parameter rows (``FamilyParams.row``:
    scheme, order, n_filter, h, alpha, theta, flags, r, gains), each set
    combined as ``differentiate(..., causal=False)`` combines it (the
    tuner's sets are scale-free: ``amplitude`` is theirs). ``evaluate(rows,
    y, h_k)`` gives every output of ``rows`` on y (C, m)."""
    from .family.params import SCHEMES
    h = float(rows[0, 3]) if len(rows) else None
    # the period of the weights: the call's, or with periods the record's
    # (as Combination.for_record takes it from the first EDGE_SAMPLES + 1 times)
    m = min(max(np.shape(y2)[-1] - 1, 0), EDGE_SAMPLES)
    hc = h if h_k is None else nominal_period(np.asarray(h_k)[1:m + 1])
    combos = [combination_of(SCHEMES[int(r[0])], int(r[1]), float(r[4]),
                             r[8:8 + int(r[1]) + 1], amplitude, theta=float(r[5]), h=hc)
              for r in rows]
    return population(lambda y, hk: evaluate(rows, y, hk), y2, h_k, combos, h,
                      lambda p, y, hk: evaluate(rows[p:p + 1], y, hk))
