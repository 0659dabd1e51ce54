"""The page of ``homodiff report``: measured signals, each method's
velocity and acceleration, their errors against a reference, spectra,
diagnostics, metrics and parameters, from arrays (no file, no command line).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import numpy as np

from .decimate import decimate
from .page import Page

__all__ = ["Column", "Estimate", "differentiation_page", "DISPLAY_BUCKETS",
           "SPECTRUM_SEGMENT", "initial_range"]

# Buckets per trace when a trace is decimated for display: 2 points (min and
# max) each, so at most 4000 points a trace, about the pixel width of two
# screens: every extreme stays visible and the page stays light (a 10^7-row
# log: ~10 MB, most of it plotly.js itself).
DISPLAY_BUCKETS = 2000
# Samples per Welch segment: 4096 gives 2049 frequencies, fine enough for a
# log-log plot, and ~2 * n / 4096 averaged segments on long logs.
SPECTRUM_SEGMENT = 4096
# The initial y range of the velocity and acceleration rows: these
# percentiles of the reference (or of the smoothest estimate), widened by
# RANGE_PAD of their span, so one noisy or diverging trace does not squash
# the others (a double click shows everything).
RANGE_PERCENTILES = (0.1, 99.9)
RANGE_PAD = 0.15
REFERENCE_COLOR = "#111111"
MEASURED_COLOR = "#555555"


@dataclasses.dataclass
class Column:
    """A measured column, and its reference velocity (or None)."""

    name: str
    y: np.ndarray
    reference: np.ndarray | None = None


@dataclasses.dataclass
class Estimate:
    """One method's estimates of one column.

    ``params``: the parameters used, as text; ``tuned``: how they were
    chosen (e.g. the tuner's summary) or ''. ``diagnostics``: one dict per
    stage (steps, rejected, saturated, share_sd, share_sd2, chattering,
    diverged; what homodiff.cli._pipeline.diag_list gives). ``warnings``:
    lines shown above the plots (lock-up, divergence, chattering)."""

    method: str
    column: str
    velocity: np.ndarray
    acceleration: np.ndarray | None
    params: str = ""
    tuned: str = ""
    diagnostics: list = dataclasses.field(default_factory=list)
    warnings: list = dataclasses.field(default_factory=list)


def _palette() -> list[str]:
    from plotly.colors import qualitative
    return list(qualitative.Plotly)


def initial_range(arrays: Sequence[np.ndarray]) -> list[float] | None:
    """[lo, hi] covering RANGE_PERCENTILES of the finite values of
    ``arrays``, widened by RANGE_PAD; None if there is none."""
    vals = [a[np.isfinite(a)] for a in arrays if a is not None]
    vals = [v for v in vals if v.size]
    if not vals:
        return None
    v = np.concatenate(vals)
    lo, hi = (float(x) for x in np.percentile(v, RANGE_PERCENTILES))
    span = hi - lo
    if not span > 0:
        span = max(abs(hi), 1.0)
    return [lo - RANGE_PAD * span, hi + RANGE_PAD * span]


def _smoothest(arrays: Sequence[np.ndarray]) -> np.ndarray | None:
    """The array of smallest mean absolute increment (the least noisy)."""
    arrays = [a for a in arrays if a is not None and math.isfinite(_roughness(a))]
    return min(arrays, key=_roughness) if arrays else None


def _roughness(a: np.ndarray | None) -> float:
    """Mean absolute increment of the finite samples (inf if none)."""
    if a is None:
        return math.inf
    d = np.abs(np.diff(a))
    d = d[np.isfinite(d)]
    return float(d.mean()) if d.size else math.inf


def _noisiest_first(est: list, key) -> list:
    """``est`` sorted so that the roughest trace is drawn first (underneath)
    and the smoothest last (on top), where it stays readable."""
    return sorted(est, key=lambda e: -_roughness(key(e)))


def _filled(y: np.ndarray) -> np.ndarray | None:
    """``y`` with NaNs linearly interpolated (None if < 8 finite samples)."""
    ok = np.isfinite(y)
    if ok.sum() < 8:
        return None
    if ok.all():
        return y
    idx = np.arange(y.size)
    return np.interp(idx, idx[ok], y[ok])


def _psd(y: np.ndarray, fs: float):
    from scipy.signal import welch
    f = _filled(np.asarray(y, dtype=np.float64))
    if f is None:
        return None
    freq, p = welch(f, fs=fs, nperseg=min(f.size, SPECTRUM_SEGMENT))
    return freq[1:], p[1:]  # the mean (0 Hz) has no place on a log axis


def differentiation_page(title: str, t: np.ndarray, columns: Sequence[Column],
                         estimates: Sequence[Estimate], *, metrics: Sequence[dict] = (),
                         info: Sequence[str] = (), time_label: str = "t [s]",
                         buckets: int = DISPLAY_BUCKETS) -> Page:
    """The report page.

    ``t``: the time of every sample in seconds; ``columns``: the measured
    signals (and references); ``estimates``: every (method, column); the
    ``metrics`` rows (dicts with method, column, derivative and the
    metrics) are tabulated as given; ``info``: lines about the input."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    t = np.asarray(t, dtype=np.float64)
    n = t.size
    page = Page(title)
    for line in info:
        page.text(line)
    methods = list(dict.fromkeys(e.method for e in estimates))
    pal = _palette()
    color = {m: pal[i % len(pal)] for i, m in enumerate(methods)}
    decimated = False

    def trace(y, name, col, *, width=1.0, group=None, show=True, dash=None):
        nonlocal decimated
        d = decimate(t, y, buckets)
        decimated |= d.decimated
        return go.Scatter(x=d.x, y=d.y.astype(np.float32), name=name, mode="lines",
                          line=dict(color=col, width=width, dash=dash),
                          legendgroup=group or name, showlegend=show)

    warns = [w for e in estimates for w in e.warnings]
    page.heading("Diagnostics at a glance")
    if warns:
        for w in warns:
            page.warning(w)
    else:
        page.ok("No estimate diverged, chattered or locked up (see the diagnostics below).")
    decimation_note = page.reserve()  # filled in once the traces are built

    for c in columns:
        est = [e for e in estimates if e.column == c.name]
        has_acc = any(e.acceleration is not None for e in est)
        rows = ["measured"]
        rows.append("velocity")
        if has_acc:
            rows.append("acceleration")
        if c.reference is not None:
            rows.append("velocity - reference")
        fig = make_subplots(rows=len(rows), cols=1, shared_xaxes=True, vertical_spacing=0.04,
                            subplot_titles=[f"{c.name}: {r}" for r in rows])
        r = 1
        fig.add_trace(trace(c.y, f"{c.name} measured", MEASURED_COLOR, group="measured"),
                      row=r, col=1)
        r += 1
        for e in _noisiest_first(est, lambda e: e.velocity):
            fig.add_trace(trace(e.velocity, e.method, color[e.method], group=e.method),
                          row=r, col=1)
        if c.reference is not None:  # on top, dashed: the estimates show through
            fig.add_trace(trace(c.reference, "reference", REFERENCE_COLOR, width=1.4,
                                group="reference", dash="dash"), row=r, col=1)
        rng = initial_range([c.reference] if c.reference is not None else
                            [_smoothest([e.velocity for e in est])])
        if rng:
            fig.update_yaxes(range=rng, row=r, col=1)
        if has_acc:
            r += 1
            accs = [e for e in est if e.acceleration is not None]
            for e in _noisiest_first(accs, lambda e: e.acceleration):
                fig.add_trace(trace(e.acceleration, e.method, color[e.method], group=e.method,
                                    show=False), row=r, col=1)
            rng = initial_range([_smoothest([e.acceleration for e in accs])])
            if rng:
                fig.update_yaxes(range=rng, row=r, col=1)
        if c.reference is not None:
            r += 1
            errs = [e.velocity - c.reference for e in est]
            order = sorted(range(len(est)), key=lambda i: -_roughness(errs[i]))
            for e, err in ((est[i], errs[i]) for i in order):
                fig.add_trace(trace(err, e.method, color[e.method], group=e.method,
                                    show=False), row=r, col=1)
            rng = initial_range([_smoothest(errs)])
            if rng:
                fig.update_yaxes(range=rng, row=r, col=1)
        fig.update_xaxes(title_text=time_label, row=len(rows), col=1)
        fig.update_layout(template="plotly_white", height=220 * len(rows) + 120,
                          margin=dict(l=60, r=20, t=50, b=50), hovermode="x unified",
                          legend=dict(orientation="h", y=1.02 + 0.08 / len(rows),
                                      x=0, yanchor="bottom"))
        page.heading(f"Column {c.name}")
        page.note("Drag to zoom (every time plot follows), double-click to show "
                  "everything; the velocity and acceleration rows open on the range of "
                  + ("the reference" if c.reference is not None else "the smoothest estimate")
                  + ", so a noisy trace does not squash the others.")
        page.figure(fig, time_axis=True)

    # spectra: Welch's averaged periodogram, at the median period
    h = float(np.median(np.diff(t))) if n > 1 else 1.0
    spec_figs = []
    for c in columns:
        est = [e for e in estimates if e.column == c.name]
        fig = make_subplots(rows=2, cols=1, vertical_spacing=0.2,
                            subplot_titles=[f"{c.name}: spectrum of the measured signal",
                                            f"{c.name}: spectrum of the velocity estimates"])
        p = _psd(c.y, 1.0 / h)
        if p is not None:
            fig.add_trace(go.Scatter(x=p[0], y=p[1], name=f"{c.name} measured", mode="lines",
                                     line=dict(color=MEASURED_COLOR, width=1)), row=1, col=1)
        if c.reference is not None:
            p = _psd(c.reference, 1.0 / h)
            if p is not None:
                fig.add_trace(go.Scatter(x=p[0], y=p[1], name="reference", mode="lines",
                                         line=dict(color=REFERENCE_COLOR, width=1.4)),
                              row=2, col=1)
        for e in _noisiest_first(est, lambda e: e.velocity):
            p = _psd(e.velocity, 1.0 / h)
            if p is not None:
                fig.add_trace(go.Scatter(x=p[0], y=p[1], name=e.method, mode="lines",
                                         line=dict(color=color[e.method], width=1)),
                              row=2, col=1)
        fig.update_xaxes(type="log", title_text="frequency [Hz]")
        fig.update_yaxes(type="log", exponentformat="power")
        fig.update_yaxes(title_text="PSD [unit^2/Hz]", row=1, col=1)
        fig.update_yaxes(title_text="PSD [(unit/s)^2/Hz]", row=2, col=1)
        fig.update_layout(template="plotly_white", height=620,
                          margin=dict(l=70, r=20, t=50, b=50))
        spec_figs.append(fig)
    page.heading("Spectra")
    page.note(f"Welch's averaged periodogram (segments of {min(n, SPECTRUM_SEGMENT)} samples) "
              f"of every sample, at the median period {h:.6g} s. Noise shows as the flat "
              "or rising tail at high frequency; a lagging or over-smoothing estimate falls "
              "below the reference's spectrum early.")
    for fig in spec_figs:
        page.figure(fig)

    page.heading("Diagnostics")
    labels, sd, sd2 = [], [], []
    diag_rows = []
    for e in estimates:
        for i, d in enumerate(e.diagnostics or [{}]):
            stage = f" stage {i + 1}" if len(e.diagnostics) > 1 else ""
            labels.append(f"{e.method}{stage} / {e.column}")
            s1, s2 = d.get("share_sd", math.nan), d.get("share_sd2", math.nan)
            sd.append(100 * s1 if s1 is not None and math.isfinite(s1) else None)
            sd2.append(100 * s2 if s2 is not None and math.isfinite(s2) else None)
            diag_rows.append([e.method + stage, e.column, d.get("steps"), d.get("rejected"),
                              d.get("saturated"), sd[-1], sd2[-1], d.get("chattering"),
                              d.get("diverged")])
    if any(v is not None for v in sd + sd2):
        fig = go.Figure([go.Bar(x=labels, y=sd, name="steps inside SD [%]"),
                         go.Bar(x=labels, y=sd2, name="steps inside SD' [%]")])
        fig.update_layout(template="plotly_white", barmode="group", height=340,
                          yaxis=dict(title="share of steps [%]", range=[0, 105]),
                          margin=dict(l=60, r=20, t=40, b=60),
                          title="Share of steps inside the sliding domains (projector methods)")
        page.figure(fig)
    page.note("Inside SD / SD': the share of steps where the error was inside the sliding "
              "domain of the first / second projector (methods without projector: -); "
              "a low share on sihd1/sihd2 means the derivative may be locked up. "
              "Saturated: steps that overflowed (divergence). Chattering and diverged: "
              "the health of the estimates judged from the data.")
    page.table(["method", "column", "steps", "rejected", "saturated", "inside SD [%]",
                "inside SD' [%]", "chattering", "diverged"], diag_rows)

    page.heading("Metrics")
    if metrics:
        keys = [k for k in ("rmse", "max_error", "lag_s", "noise_std", "total_variation")
                if any(k in m for m in metrics)]
        page.table(["method", "column", "derivative"] + keys,
                   [[m.get("method"), m.get("column"), m.get("derivative")]
                    + [m.get(k) for k in keys] for m in metrics])
        page.note("rmse, max_error: against the reference; lag_s: the delay that best "
                  "aligns the estimate with the reference (positive: the estimate lags); "
                  "noise_std: the standard deviation of the estimate's high-frequency part; "
                  "total_variation: the sum of |increments| (chattering makes it large). "
                  "Computed on every sample (homodiff.metrics).")
    else:
        page.note("No metric was computed.")

    page.heading("Parameters")
    page.table(["method", "column", "parameters", "how chosen"],
               [[e.method, e.column, e.params or "-", e.tuned or "given"] for e in estimates],
               wrap=True)

    note = (f"The log has {n} samples; each plotted trace shows the smallest and the largest "
            f"sample of each of {buckets} consecutive runs ({2 * buckets} points), so no peak "
            "or spike is hidden, but zooming in shows no finer detail. Metrics, spectra and "
            "diagnostics use every sample." if decimated else
            f"Every one of the {n} samples is plotted (no decimation).")
    page.fill_note(decimation_note, note, "hd-decimation")
    page.decimated = decimated
    return page
