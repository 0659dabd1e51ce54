"""Cascades whose stages may be family methods of any order, mixed with the
seeds' two-state methods (docs/methods.md, "Cascade").

Stage 0 reads ``y``; stage i > 0 reads the highest derivative of stage i-1
(the seeds' rule, stage i reads stage i-1's velocity, is the case where
every stage has order 1). The outputs are stage 0's z_0 ... z_{n_0}, then
stage i's z_1 ... z_{n_i}: derivatives 0 ... n_0 + ... + n_{K-1}. A sample
rejected by stage 0 (NaN, infinite, masked) is rejected by every stage, as
in the C cascade. Each stage is one native pass (the stages' recursions are
the same C steps as ``differentiate``); the state is the tuple of the
stages' states, so chunked processing equals one pass.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _inputs
from .params import is_family_call

#: Stages of a cascade with family stages (batch and streaming).
MAX_STAGES = 8


def stage_is_family(s: dict) -> bool:
    """True when stage ``s`` (a dict of differentiate() parameters) is a
    family stage: the rule ``differentiate`` decides by (params.is_family_call)."""
    return is_family_call(s.get("method", "sihd2"), s.get("order"), s.get("gains"),
                          s.get("L"), s.get("omega"))


def is_mixed(stages: Any) -> bool:
    """True when a stage list needs this module: a stage that ``differentiate``
    would send to the family (stage_is_family), or one with an order."""
    if not isinstance(stages, (list, tuple)):
        return False
    return any(isinstance(s, dict) and ("order" in s or stage_is_family(s)) for s in stages)


def _gains_missing(stage: dict) -> bool:
    """A stage given without its gains (the rule of differentiate's default)."""
    from ..differentiators.params import gains_missing

    return gains_missing(stage.get("method", "sihd2"), stage.get("lambda1"),
                         stage.get("lambda2"),
                         **{k: stage.get(k) for k in ("order", "gains", "L", "omega",
                                                      "amplitude", "r")})


def check_stages(stages: Any, state: Any) -> None:
    """The stage list (1 to 8 dicts, none holding a call's own argument) and
    a state (None or the CascadeState of as many stages): TypeError /
    ValueError naming the stage. Shared by the batch run and the streaming
    MixedCascade (family/streaming.py)."""
    if not isinstance(stages, (list, tuple)) or not 1 <= len(stages) <= MAX_STAGES:
        raise ValueError(f"stages must be a list of 1 to {MAX_STAGES} dicts")
    for i, s in enumerate(stages):
        if not isinstance(s, dict):
            raise TypeError(f"stages[{i}] must be a dict of differentiate() parameters, "
                            f"got {type(s).__name__}")
        if any(k in s for k in ("y", "h", "t", "axis", "state", "out", "dtype")):
            raise ValueError(f"stages[{i}]: y, h, t, axis, state, out and dtype belong to the "
                             "call")
    if state is not None and (not isinstance(state, CascadeState)
                              or len(state.stages) != len(stages)):
        raise ValueError(f"state must be the CascadeState of a previous call with the same "
                         f"{len(stages)} stages")


def derivatives_of(stage_outputs: list) -> list:
    """The cascade's derivatives from its stages' outputs (each z_0 ... z_n
    of one stage): stage 0's all, then stage i's z_1 ... z_{n_i}."""
    out: list = []
    for i, d in enumerate(stage_outputs):
        out.extend(list(d) if i == 0 else list(d[1:]))
    return out


@dataclass(frozen=True, eq=False)
class CascadeState:
    """The states of a mixed cascade's stages (``stages``), in order."""

    stages: tuple

    def __eq__(self, other: object) -> bool:
        return isinstance(other, CascadeState) and len(self.stages) == len(other.stages) \
            and all(a == b for a, b in zip(self.stages, other.stages))

    @property
    def diagnostics(self) -> tuple:
        return tuple(s.diagnostics for s in self.stages)


@dataclass(frozen=True)
class CascadeResult:
    """Result of a mixed cascade: ``derivatives`` (total order + 1,
    *y.shape), ``position``, ``velocity``, ``acceleration`` (None below
    order 2), ``state`` (:class:`CascadeState`), ``stage_results``."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray | None
    derivatives: np.ndarray
    state: CascadeState
    stage_results: tuple

    @property
    def diagnostics(self) -> tuple:
        """Per stage: that stage's diagnostics."""
        return tuple(r.diagnostics for r in self.stage_results)


def run(y: Any, h: Any, t: Any, axis: Any, state: Any, stages: Any,
        dtype: Any = None) -> CascadeResult:
    from ..differentiators.batch import differentiate

    check_stages(stages, state)
    # masks and pandas as every batch call reads them (a time index is t;
    # the outputs go back into y's pandas kind)
    y, t, axis, wrap = _inputs.prepare(y, h, t, axis, None, "cascade")
    if (h is None) == (t is None):
        raise TypeError("cascade() needs the sampling period h or the timestamps t"
                        if h is None else "cascade() takes either h or t, not both")
    arr = np.asarray(y, dtype=np.float64)
    ax = -1 if axis is None else axis
    rejected = ~np.isfinite(arr)
    results, outs = [], []
    inp = arr
    for i, s in enumerate(stages):
        kw = dict(s)
        kw.setdefault("method", "sihd2")
        if _gains_missing(kw) and (state is None or state.stages[i] is None):
            # as the seeds' cascade: a stage's input is the previous stage's
            # output, not the data, so stages are not tuned (homodiff.tune)
            raise TypeError(f"stages[{i}]: method {kw['method']!r} needs its gains in a "
                            "cascade (exactly one of gains=, L, or omega with amplitude for "
                            "a family method; lambda1 and lambda2 for a seeds' method)")
        try:
            r = differentiate(inp, h, t=t, axis=ax,
                              state=None if state is None else state.stages[i], dtype=dtype,
                              **kw)
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"stages[{i}]: {exc}") from None
        results.append(r)
        d = np.asarray(r.derivatives)
        outs.append(d)
        inp = np.where(rejected, np.nan, d[-1])  # rejected by stage 0: by every stage
    derivs = np.stack(derivatives_of(outs))
    return _inputs.wrap_result(CascadeResult(position=derivs[0], velocity=derivs[1],
                         acceleration=derivs[2] if len(derivs) > 2 else None,
                         derivatives=derivs,
                         state=CascadeState(tuple(r.state for r in results)),
                         stage_results=tuple(results)), wrap)
