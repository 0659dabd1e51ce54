"""Test signals with exact derivatives, and sensor models.

Every generator returns a :class:`Signal`: the sample times ``t``, the exact
``position``, ``velocity`` and ``acceleration`` at those times, and the
``measured`` signal (initially the exact position). The measurement models
(``add_white_noise``, ``quantize``, ``add_outliers``, ``drop_samples``,
``add_band_limited_noise``, ``add_sinusoidal_noise``) and ``resample`` take a
Signal and return a new one with only ``measured`` (or, for ``resample``, every
array) changed, so they compose::

    s = point_to_point(1e-3, [0.0, 1.0, 0.2], v_max=0.5, a_max=2.0)
    s = quantize(add_white_noise(s, sigma=1e-4, seed=1), counts_per_rev=4096,
                 gear_ratio=8)

Arrays have time on the last axis; several channels (e.g. the eight motors of
the CRAFT simulator) are a leading axis. Every random model takes ``seed``
(an int or a ``numpy.random.Generator``): the same seed gives the same signal.

Where the exact acceleration is a Dirac (a velocity discontinuity), the array
holds the acceleration on either side (0 for the rectangular profile) and the
instant is listed in ``Signal.events``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import numpy as np

from . import _dsp

__all__ = [
    "Signal", "sine", "sum_of_sines", "chirp", "polynomial_segments",
    "point_to_point", "add_white_noise", "quantize", "add_outliers",
    "drop_samples", "add_band_limited_noise", "add_sinusoidal_noise",
    "resample",
]


@dataclasses.dataclass(frozen=True)
class Signal:
    """Sampled signal with its exact derivatives.

    ``t`` has shape ``(n,)``; ``position``, ``velocity``, ``acceleration`` and
    ``measured`` have shape ``(..., n)``. ``h`` is the nominal sampling period,
    ``events`` the times of velocity discontinuities, ``name`` a label.
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    measured: np.ndarray
    h: float
    name: str = ""
    events: tuple = ()

    @property
    def n(self) -> int:
        """Number of samples."""
        return self.t.shape[0]

    def with_measured(self, measured: np.ndarray, suffix: str = "") -> "Signal":
        """A copy with another measurement (same shape as ``position``)."""
        measured = np.asarray(measured, dtype=float)
        if measured.shape != self.position.shape:
            raise ValueError(
                f"measured: shape {measured.shape} must equal the position's "
                f"shape {self.position.shape}")
        name = f"{self.name}+{suffix}" if suffix else self.name
        return dataclasses.replace(self, measured=measured, name=name)


# ---------------------------------------------------------------- validation

def _positive(name: str, value, *, allow_inf: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a number in (0, inf), got {value!r}") from None
    if not (v > 0) or (not allow_inf and not math.isfinite(v)):
        raise ValueError(f"{name}: must be in (0, inf), got {value!r}")
    return v


def _nonneg(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a number in [0, inf), got {value!r}") from None
    if not (v >= 0) or not math.isfinite(v):
        raise ValueError(f"{name}: must be in [0, inf), got {value!r}")
    return v


def _finite(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a finite number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name}: must be finite, got {value!r}")
    return v


def _rate(name: str, value) -> float:
    v = _nonneg(name, value)
    if v > 1:
        raise ValueError(f"{name}: must be in [0, 1], got {value!r}")
    return v


def _times(duration, h, t0=0.0) -> tuple[np.ndarray, float]:
    h = _positive("h", h)
    duration = _positive("duration", duration)
    t0 = _finite("t0", t0)
    if h > duration:
        raise ValueError(f"h: must be in (0, duration={duration}], got {h}")
    n = int(math.floor(duration / h + 1e-9)) + 1
    return t0 + h * np.arange(n), h


def _check_signal(signal) -> Signal:
    if not isinstance(signal, Signal):
        raise ValueError(f"signal: must be a homodiff.signals.Signal, got {type(signal).__name__}")
    return signal


def _rng(seed) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None or isinstance(seed, (bool, float)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed: must be an int >= 0 or a numpy.random.Generator, got {seed!r}")
    return np.random.default_rng(int(seed))


def _make(t, x, v, a, h, name, events=()) -> Signal:
    x = np.asarray(x, dtype=float)
    return Signal(t=t, position=x, velocity=np.asarray(v, dtype=float),
                  acceleration=np.asarray(a, dtype=float), measured=x.copy(),
                  h=float(h), name=name, events=tuple(float(e) for e in events))


# ------------------------------------------------------------- generators

def sum_of_sines(duration: float, h: float, amplitudes: Sequence[float],
                 frequencies: Sequence[float], phases: Sequence[float] | None = None,
                 *, offset: float = 0.0, t0: float = 0.0) -> Signal:
    """``x(t) = offset + sum_i A_i sin(2 pi f_i t + phi_i)`` (f in Hz)."""
    t, h = _times(duration, h, t0)
    amp = np.atleast_1d(np.asarray(amplitudes, dtype=float))
    freq = np.atleast_1d(np.asarray(frequencies, dtype=float))
    ph = np.zeros_like(freq) if phases is None else np.atleast_1d(np.asarray(phases, dtype=float))
    if amp.ndim != 1 or amp.shape != freq.shape or ph.shape != freq.shape or amp.size == 0:
        raise ValueError("amplitudes, frequencies, phases: must be 1-D sequences of the "
                         f"same non-zero length, got {amp.shape}, {freq.shape}, {ph.shape}")
    if not (np.all(np.isfinite(amp)) and np.all(np.isfinite(ph))):
        raise ValueError("amplitudes, phases: must be finite")
    if not np.all(np.isfinite(freq)) or np.any(freq < 0):
        raise ValueError("frequencies: must be in [0, inf) Hz")
    offset = _finite("offset", offset)
    w = 2 * np.pi * freq[:, None]
    arg = w * t[None, :] + ph[:, None]
    x = offset + np.sum(amp[:, None] * np.sin(arg), axis=0)
    v = np.sum(amp[:, None] * w * np.cos(arg), axis=0)
    a = -np.sum(amp[:, None] * w ** 2 * np.sin(arg), axis=0)
    return _make(t, x, v, a, h, "sum_of_sines")


def sine(duration: float, h: float, *, amplitude: float = 1.0, frequency: float = 1.0,
         phase: float = 0.0, offset: float = 0.0, t0: float = 0.0) -> Signal:
    """``x(t) = offset + A sin(2 pi f t + phase)`` (f in Hz)."""
    s = sum_of_sines(duration, h, [amplitude], [frequency], [phase], offset=offset, t0=t0)
    return dataclasses.replace(s, name="sine")


def chirp(duration: float, h: float, *, f0: float, f1: float, amplitude: float = 1.0,
          method: str = "linear", t0: float = 0.0) -> Signal:
    """Swept sine ``A sin(phi(t))``, instantaneous frequency from f0 to f1 (Hz)
    over ``duration``: linear ``f0 + (f1-f0) s/T`` or exponential
    ``f0 (f1/f0)^(s/T)`` with ``s = t - t0``."""
    t, h = _times(duration, h, t0)
    f0 = _positive("f0", f0)
    f1 = _positive("f1", f1)
    amplitude = _finite("amplitude", amplitude)
    T = float(duration)
    s = t - t[0]
    if method == "linear":
        k = (f1 - f0) / T
        phi = 2 * np.pi * (f0 * s + 0.5 * k * s ** 2)
        dphi = 2 * np.pi * (f0 + k * s)
        ddphi = np.full_like(s, 2 * np.pi * k)
    elif method == "exponential":
        if f1 == f0:
            phi, dphi, ddphi = 2 * np.pi * f0 * s, np.full_like(s, 2 * np.pi * f0), np.zeros_like(s)
        else:
            r = math.log(f1 / f0) / T
            f = f0 * np.exp(r * s)
            phi = 2 * np.pi * (f - f0) / r
            dphi = 2 * np.pi * f
            ddphi = 2 * np.pi * r * f
    else:
        raise ValueError(f"method: must be 'linear' or 'exponential', got {method!r}")
    x = amplitude * np.sin(phi)
    v = amplitude * np.cos(phi) * dphi
    a = amplitude * (np.cos(phi) * ddphi - np.sin(phi) * dphi ** 2)
    return _make(t, x, v, a, h, f"chirp_{method}")


def polynomial_segments(h: float, breaks: Sequence[float],
                        coefficients: Sequence[Sequence[float]]) -> Signal:
    """Piecewise polynomial. Segment i covers ``[breaks[i], breaks[i+1])`` and
    is ``sum_j c[i][j] (t - breaks[i])^j`` (increasing powers). Segments need
    not join: a jump in position or velocity is allowed, and the break is then
    listed in ``events``. Sampled from ``breaks[0]`` to ``breaks[-1]``."""
    br = np.asarray(breaks, dtype=float)
    if br.ndim != 1 or br.size < 2 or not np.all(np.isfinite(br)) or np.any(np.diff(br) <= 0):
        raise ValueError("breaks: must be a strictly increasing finite sequence of >= 2 times")
    if len(coefficients) != br.size - 1:
        raise ValueError(f"coefficients: must hold one polynomial per segment "
                         f"({br.size - 1}), got {len(coefficients)}")
    deg = max(len(c) for c in coefficients)
    if deg == 0:
        raise ValueError("coefficients: each polynomial needs at least one coefficient")
    c = np.zeros((deg, br.size - 1))
    for i, ci in enumerate(coefficients):
        ci = np.asarray(ci, dtype=float)
        if ci.ndim != 1 or ci.size == 0 or not np.all(np.isfinite(ci)):
            raise ValueError(f"coefficients[{i}]: must be a non-empty finite 1-D sequence")
        c[deg - ci.size:, i] = ci[::-1]          # PPoly wants decreasing powers
    pp = _dsp.PiecewisePoly(c, br)
    t, h = _times(br[-1] - br[0], h, br[0])
    events = []
    for i in range(1, br.size - 1):
        # segment i-1 at its right end against segment i at its left end
        dt = br[i] - br[i - 1]
        seg = c[:, i - 1]
        lx = np.polyval(seg, dt)
        lv = np.polyval(np.polyder(seg), dt) if deg > 1 else 0.0
        rx, rv = c[-1, i], (c[-2, i] if deg > 1 else 0.0)
        if not (abs(lx - rx) <= 1e-12 * max(1.0, abs(lx))
                and abs(lv - rv) <= 1e-12 * max(1.0, abs(lv))):
            events.append(br[i])
    return _make(t, pp(t), pp(t, 1), pp(t, 2), h, "polynomial_segments", events)


def _move_acceleration(distance: float, v_max: float, a_max: float, j_max: float | None,
                       profile: str) -> tuple[list[float], list[float], list[float]]:
    """One rest-to-rest move of length ``distance`` > 0. Returns segment
    durations, and the acceleration at the start and end of each segment
    (linear in between). ``rectangular`` has no acceleration: the velocity
    jumps to ``v_max`` and back (an event at each end)."""
    if profile == "rectangular":
        return [distance / v_max], [0.0], [0.0]
    if profile == "trapezoidal":
        vp = min(v_max, math.sqrt(distance * a_max))      # triangular if short
        ta = vp / a_max
        tc = distance / vp - ta
        return [ta, tc, ta], [a_max, 0.0, -a_max], [a_max, 0.0, -a_max]
    # S-curve: jerk-limited acceleration ramps; accel phase duration Ta(vp) and
    # distance vp*Ta(vp) for accel+decel (symmetric phases).
    def phase(vp):
        if vp >= a_max ** 2 / j_max:
            tj = a_max / j_max
            return tj, vp / a_max - tj, a_max
        tj = math.sqrt(vp / j_max)
        return tj, 0.0, j_max * tj

    def ta(vp):
        tj, tca, _ = phase(vp)
        return 2 * tj + tca

    vp = v_max
    if vp * ta(vp) > distance:
        vp = _dsp.bisect_root(lambda v: v * ta(v) - distance, 0.0, v_max, 1e-15, 1e-14)
    tj, tca, ap = phase(vp)
    tc = max(distance / vp - ta(vp), 0.0)
    dur = [tj, tca, tj, tc, tj, tca, tj]
    a_start = [0.0, ap, ap, 0.0, 0.0, -ap, -ap]
    a_end = [ap, ap, 0.0, 0.0, -ap, -ap, 0.0]
    return dur, a_start, a_end


def point_to_point(h: float, waypoints: Sequence[float], *, v_max: float, a_max: float = 1.0,
                   j_max: float | None = None, profile: str = "trapezoidal",
                   dwell: float | Sequence[float] = 1.0, t_start: float = 0.5,
                   t_end: float = 0.5) -> Signal:
    """Rest-to-rest moves through ``waypoints``, with a stop after each move.

    The motion rests ``t_start`` at ``waypoints[0]``, then moves to each next
    waypoint and rests there ``dwell`` seconds (one value, or one per move; the
    last move rests ``t_end``). ``profile``: ``"trapezoidal"`` (acceleration
    limited by ``a_max``, velocity by ``v_max``), ``"scurve"`` (also jerk
    limited by ``j_max``: seven-segment profile), ``"rectangular"`` (constant
    velocity ``v_max``: velocity discontinuities at each start and stop,
    listed in ``events``).
    """
    wp = np.asarray(waypoints, dtype=float)
    if wp.ndim != 1 or wp.size < 2 or not np.all(np.isfinite(wp)):
        raise ValueError("waypoints: must be a finite 1-D sequence of >= 2 positions")
    if profile not in ("trapezoidal", "scurve", "rectangular"):
        raise ValueError(f"profile: must be 'trapezoidal', 'scurve' or 'rectangular', got {profile!r}")
    h = _positive("h", h)
    v_max = _positive("v_max", v_max)
    a_max = _positive("a_max", a_max)
    if profile == "scurve":
        if j_max is None:
            raise ValueError("j_max: required in (0, inf) for profile='scurve'")
        j_max = _positive("j_max", j_max)
    n_moves = wp.size - 1
    dw = np.broadcast_to(np.asarray(dwell, dtype=float), (n_moves,)) if np.ndim(dwell) == 0 \
        else np.asarray(dwell, dtype=float)
    if dw.shape != (n_moves,) or not np.all(np.isfinite(dw)) or np.any(dw < 0):
        raise ValueError(f"dwell: must be >= 0, one value or one per move ({n_moves})")
    dw = dw.copy()
    dw[-1] = _nonneg("t_end", t_end)
    t_start = _nonneg("t_start", t_start)

    # Acceleration as a piecewise-linear function of time, then integrated.
    breaks = [0.0]
    a0, a1 = [], []
    events = []
    t = 0.0

    def seg(d, s, e):
        nonlocal t
        if d > 0:
            t += d
            breaks.append(t)
            a0.append(s)
            a1.append(e)

    rests = [(0.0, t_start, wp[0])]
    seg(t_start, 0.0, 0.0)
    directions = []
    for i in range(n_moves):
        dist = wp[i + 1] - wp[i]
        if dist != 0:
            sgn = 1.0 if dist > 0 else -1.0
            durs, s, e = _move_acceleration(abs(dist), v_max, a_max, j_max, profile)
            if profile == "rectangular":
                events.extend([t, t + durs[0]])
                directions.append((t, t + durs[0], sgn * v_max))
            for d, ss, ee in zip(durs, s, e):
                seg(d, sgn * ss, sgn * ee)
        rests.append((t, t + dw[i], wp[i + 1]))
        seg(dw[i], 0.0, 0.0)
    br = np.asarray(breaks)
    a0 = np.asarray(a0)
    a1 = np.asarray(a1)
    slope = (a1 - a0) / np.diff(br)
    acc = _dsp.PiecewisePoly(np.vstack([slope, a0]), br)
    vel = acc.antiderivative(1)
    if profile == "rectangular":
        # Piecewise-constant velocity (the acceleration is Diracs at events).
        c = np.zeros((1, br.size - 1))
        for (s0, s1, v) in directions:
            c[0, (br[:-1] >= s0 - 1e-12) & (br[1:] <= s1 + 1e-12)] = v
        vel = _dsp.PiecewisePoly(c, br)
    pos = vel.antiderivative(1)
    tt, h = _times(br[-1], h, 0.0)
    x = wp[0] + pos(tt)
    v = vel(tt)
    a = np.zeros_like(tt) if profile == "rectangular" else acc(tt)
    # Rests are exact (no accumulated rounding of the integration).
    for (r0, r1, w) in rests:
        at = (tt >= r0 - 1e-12) & (tt <= r1 + 1e-12)
        x[at], v[at], a[at] = w, 0.0, 0.0
    return _make(tt, x, v, a, h, f"point_to_point_{profile}", events)


# ------------------------------------------------------------ measurement

def add_white_noise(signal: Signal, sigma: float | None = None, *, snr_db: float | None = None,
                    seed=0) -> Signal:
    """Adds Gaussian white noise of standard deviation ``sigma``, or of the
    level giving ``snr_db = 10 log10(var(position) / sigma^2)`` (the power of
    the exact position around its mean, per channel). Give exactly one."""
    signal = _check_signal(signal)
    if (sigma is None) == (snr_db is None):
        raise ValueError("sigma, snr_db: give exactly one of them")
    if sigma is not None:
        sig = _nonneg("sigma", sigma)
    else:
        snr = _finite("snr_db", snr_db)
        power = np.var(signal.position, axis=-1, keepdims=True)
        if np.any(power == 0):
            raise ValueError("snr_db: the position is constant (zero power); give sigma instead")
        sig = np.sqrt(power / 10 ** (snr / 10))
    noise = _rng(seed).standard_normal(signal.position.shape) * sig
    return signal.with_measured(signal.measured + noise, "noise")


def quantize(signal: Signal, step: float | None = None, *, counts_per_rev: int | None = None,
             gear_ratio: float = 1.0, mode: str = "round") -> Signal:
    """Quantises the measurement to multiples of ``step``, or models an
    encoder of ``counts_per_rev`` counts per revolution on a motor turning
    ``gear_ratio`` times faster than the measured (output, radian) shaft:
    ``step = 2 pi / (counts_per_rev * gear_ratio)``. ``mode``: ``"round"``
    (nearest level) or ``"floor"`` (an incremental encoder's count). NaNs stay
    NaN."""
    signal = _check_signal(signal)
    if (step is None) == (counts_per_rev is None):
        raise ValueError("step, counts_per_rev: give exactly one of them")
    if step is not None:
        q = _positive("step", step)
    else:
        if isinstance(counts_per_rev, bool) or not isinstance(counts_per_rev, (int, np.integer)) \
                or counts_per_rev < 1:
            raise ValueError(f"counts_per_rev: must be an int >= 1, got {counts_per_rev!r}")
        q = 2 * np.pi / (int(counts_per_rev) * _positive("gear_ratio", gear_ratio))
    if mode == "round":
        m = np.round(signal.measured / q) * q
    elif mode == "floor":
        m = np.floor(signal.measured / q) * q
    else:
        raise ValueError(f"mode: must be 'round' or 'floor', got {mode!r}")
    return signal.with_measured(m, "quantized")


def add_outliers(signal: Signal, rate: float, magnitude: float, *, seed=0) -> Signal:
    """Replaces a share ``rate`` in [0, 1] of the samples (drawn independently)
    by the measurement plus a spike of size ``magnitude`` with a random sign."""
    signal = _check_signal(signal)
    rate = _rate("rate", rate)
    magnitude = _nonneg("magnitude", magnitude)
    rng = _rng(seed)
    hit = rng.random(signal.measured.shape) < rate
    sign = np.where(rng.random(signal.measured.shape) < 0.5, -1.0, 1.0)
    return signal.with_measured(signal.measured + hit * sign * magnitude, "outliers")


def drop_samples(signal: Signal, rate: float, *, burst: int = 1, seed=0) -> Signal:
    """Sets to NaN a share ``rate`` in [0, 1] of the samples, in bursts of
    ``burst`` consecutive samples (burst starts drawn with probability
    ``rate / burst``; the first sample is always kept, so every
    differentiator has a start)."""
    signal = _check_signal(signal)
    rate = _rate("rate", rate)
    if isinstance(burst, bool) or not isinstance(burst, (int, np.integer)) or burst < 1:
        raise ValueError(f"burst: must be an int >= 1, got {burst!r}")
    rng = _rng(seed)
    starts = rng.random(signal.measured.shape) < rate / burst
    mask = starts.copy()
    for k in range(1, int(burst)):
        mask[..., k:] |= starts[..., :-k]
    mask[..., 0] = False
    m = signal.measured.copy()
    m[mask] = np.nan
    return signal.with_measured(m, "dropped")


def add_band_limited_noise(signal: Signal, sigma: float, f_low: float, f_high: float, *,
                           order: int = 4, seed=0) -> Signal:
    """Adds Gaussian noise band-limited to ``[f_low, f_high]`` Hz (white noise
    through a zero-phase Butterworth band-pass of ``order``; ``f_low = 0``
    gives a low-pass), rescaled to standard deviation ``sigma``."""
    signal = _check_signal(signal)
    sigma = _nonneg("sigma", sigma)
    f_low = _nonneg("f_low", f_low)
    nyq = 0.5 / signal.h
    f_high = _positive("f_high", f_high)
    if not f_low < f_high < nyq:
        raise ValueError(f"f_high: must be in (f_low={f_low}, Nyquist={nyq}) Hz, got {f_high}")
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or not 1 <= order <= 10:
        raise ValueError(f"order: must be an int in [1, 10], got {order!r}")
    rng = _rng(seed)
    w = rng.standard_normal(signal.measured.shape)
    if f_low > 0:
        sos = _dsp.butter_sos(order, (f_low, f_high), 1 / signal.h)
    else:
        sos = _dsp.butter_sos(order, f_high, 1 / signal.h)
    nb = _dsp.sosfiltfilt(sos, w)
    sd = np.std(nb, axis=-1, keepdims=True)
    nb = nb * np.where(sd > 0, sigma / np.where(sd > 0, sd, 1.0), 0.0)
    return signal.with_measured(signal.measured + nb, "bandnoise")


def add_sinusoidal_noise(signal: Signal, amplitude: float, frequency: float, *,
                         phase: float = 0.0) -> Signal:
    """Adds ``amplitude sin(2 pi frequency t + phase)`` (e.g. mains pick-up)."""
    signal = _check_signal(signal)
    amplitude = _finite("amplitude", amplitude)
    frequency = _nonneg("frequency", frequency)
    phase = _finite("phase", phase)
    d = amplitude * np.sin(2 * np.pi * frequency * signal.t + phase)
    return signal.with_measured(signal.measured + d, "sinenoise")


def resample(signal: Signal, h_new: float) -> Signal:
    """Keeps every m-th sample, ``m = h_new / h`` (an integer >= 1), from the
    first: a slower sampling of the same record, without anti-alias
    filtering, as a slower acquisition would see it."""
    signal = _check_signal(signal)
    h_new = _positive("h_new", h_new)
    m = h_new / signal.h
    mi = int(round(m))
    if mi < 1 or abs(m - mi) > 1e-9 * max(1.0, m):
        raise ValueError(f"h_new: must be an integer multiple (>= 1) of h={signal.h}, got {h_new}")
    sl = (Ellipsis, slice(None, None, mi))
    return Signal(t=signal.t[::mi].copy(), position=signal.position[sl].copy(),
                  velocity=signal.velocity[sl].copy(), acceleration=signal.acceleration[sl].copy(),
                  measured=signal.measured[sl].copy(), h=signal.h * mi, name=signal.name,
                  events=signal.events)
