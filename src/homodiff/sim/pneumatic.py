"""Simulator of the electro-pneumatic bench of [P] (section V, eq. 14).

Seed's model, with its hypotheses (perfect gas, homogeneous chambers,
polytropic process of index k, no Coulomb friction, no leakage to the
atmosphere, constant supply/exhaust pressures, static servo-distributor,
u_P = -u_N = u)::

    pP' = k r T / V_P(y) [ phi_P(pP) + psi_P(pP, sgn u) u - S/(rT) pP v ]
    pN' = k r T / V_N(y) [ phi_N(pN) - psi_N(pN, sgn -u) u + S/(rT) pN v ]
    v'  = ( S (pP - pN) - b_v v - F_ext ) / M
    y'  = v

Seed's figures: piston 80 mm, rod 25 mm, 7 bar supply, 2720 N maximum force.
They fix S: the annular area pi (0.04^2 - 0.0125^2) = 4.536e-3 m^2 times
(7 - 1) bar gives 2722 N, so both chambers are annular (a through-rod
cylinder, consistent with one S in eq. 14) and the supply is 7 bar absolute
against a 1 bar exhaust. Everything else (servo-valve flows, volumes, mass,
friction, perturbation, controller gains, sensor) is chosen in
``PneumaticParameters`` and justified in docs/simulators.md.

The closed loop: an explicit sliding-mode position controller ([P] §VI: "the
position of the actuator is controlled by an explicit sliding mode control
law" with the states from fast filters, here the true states) at
h = 0.2 ms, zero-order hold, tracking y_ref = 0.04 sin(0.15 t); the plant is
integrated by RK4 with the control held over each period.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable

import numpy as np
try:
    import scipy.optimize
except ImportError:  # the [sim] extra
    from .._dsp import sim_extra_missing
    raise sim_extra_missing("homodiff.sim.pneumatic") from None

from .. import signals as _signals

__all__ = ["PneumaticParameters", "PneumaticRecording", "flow", "valve_flows",
           "derivatives", "equilibrium", "simulate"]


@dataclasses.dataclass(frozen=True)
class PneumaticParameters:
    """Bench parameters; [P] gives the first four, the rest is chosen."""

    piston_diameter: float = 0.080        # m   [P] §IV
    rod_diameter: float = 0.025           # m   [P] §IV
    p_supply: float = 7.0e5               # Pa absolute  [P] §IV
    p_exhaust: float = 1.0e5              # Pa (atmosphere)
    # chosen (docs/simulators.md)
    stroke: float = 0.5                   # m, y in [-stroke/2, stroke/2]
    dead_volume: float = 5.0e-5           # m^3 per chamber (ports, tubes)
    mass: float = 17.0                    # kg, both pistons, rods, coupling
    b_v: float = 80.0                     # N s/m, viscous friction
    k: float = 1.2                        # polytropic index
    r: float = 287.0                      # J/(kg K), air
    T: float = 293.0                      # K
    conductance: float = 2.0e-8           # kg/(s Pa), servo-valve, fully open
    critical_ratio: float = 0.3           # b of ISO 6358 (real valves < 0.528)
    leak_ratio: float = 0.02              # zero-lap leakage / full opening
    # perturbation actuator: F_ext = sum F_i sin(2 pi f_i t + phase_i) + offset
    f_ext_offset: float = 100.0           # N
    f_ext_amplitudes: tuple = (150.0, 50.0)    # N
    f_ext_frequencies: tuple = (0.25, 1.0)     # Hz
    f_ext_phases: tuple = (0.0, 1.0)           # rad
    # controller: sigma = e'' + 2 lam e' + lam^2 e; u from the model
    lam: float = 25.0                     # rad/s
    k_lin: float = 150.0                  # 1/s
    k_sm: float = 5.0                     # m/s^3, sliding-mode gain
    # reference y_ref = ref_amplitude sin(ref_omega t)  [P] §VI
    ref_amplitude: float = 0.04           # m
    ref_omega: float = 0.15               # rad/s
    # position sensor
    noise_sigma: float = 5.0e-6           # m, white noise
    adc_bits: int = 16                    # quantisation over the stroke
    h: float = 2.0e-4                     # s   [P] §III (h1)

    def __post_init__(self):
        for name in ("piston_diameter", "p_supply", "p_exhaust", "stroke", "dead_volume", "mass",
                     "k", "r", "T", "conductance", "h", "lam"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name}: must be in (0, inf), got {v!r}")
        for name in ("b_v", "leak_ratio", "k_lin", "k_sm", "noise_sigma", "ref_amplitude"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name}: must be in [0, inf), got {v!r}")
        if not 0 <= self.rod_diameter < self.piston_diameter:
            raise ValueError(f"rod_diameter: must be in [0, piston_diameter={self.piston_diameter}), "
                             f"got {self.rod_diameter!r}")
        if not self.p_exhaust < self.p_supply:
            raise ValueError(f"p_exhaust: must be below p_supply={self.p_supply}, got {self.p_exhaust!r}")
        if not 0 <= self.critical_ratio < 1:
            raise ValueError(f"critical_ratio: must be in [0, 1), got {self.critical_ratio!r}")
        if not (isinstance(self.adc_bits, int) and 0 <= self.adc_bits <= 32):
            raise ValueError(f"adc_bits: must be an int in [0, 32] (0: no quantisation), got {self.adc_bits!r}")
        if not 2 * self.ref_amplitude < self.stroke:
            raise ValueError(f"ref_amplitude: must be below stroke/2={self.stroke / 2}, got {self.ref_amplitude!r}")

    @property
    def area(self) -> float:
        """S, annular piston area [m^2]."""
        return math.pi / 4 * (self.piston_diameter ** 2 - self.rod_diameter ** 2)

    @property
    def max_force(self) -> float:
        """S (p_supply - p_exhaust): [P] §IV gives 2720 N."""
        return self.area * (self.p_supply - self.p_exhaust)

    def f_ext(self, t):
        t = np.asarray(t, float)
        out = np.full(t.shape, self.f_ext_offset)
        for a, f, ph in zip(self.f_ext_amplitudes, self.f_ext_frequencies, self.f_ext_phases):
            out = out + a * np.sin(2 * np.pi * f * t + ph)
        return out


def flow(p_up: float, p_down: float, conductance: float, b: float) -> float:
    """Mass flow [kg/s] through an orifice from p_up to p_down (ISO 6358):
    ``C p_up sqrt(1 - ((p_down/p_up - b)/(1 - b))^2)``, choked (``C p_up``)
    below the critical ratio b; negative when the pressures are reversed."""
    if p_up < p_down:
        return -flow(p_down, p_up, conductance, b)
    ratio = p_down / p_up
    if ratio <= b:
        return conductance * p_up
    x = (ratio - b) / (1.0 - b)
    return conductance * p_up * math.sqrt(max(1.0 - x * x, 0.0))


def valve_flows(p: float, prm: PneumaticParameters) -> tuple[float, float, float]:
    """The servo-distributor's static characteristic for one chamber at
    pressure p ([P] eq. 14): ``phi(p)`` (flow at u = 0: zero-lap leakage,
    in from supply minus out to exhaust), ``psi(p, +1)`` (flow per unit
    opening towards supply) and ``psi(p, -1)`` (towards exhaust), both >= 0."""
    ps, pe, C, b = prm.p_supply, prm.p_exhaust, prm.conductance, prm.critical_ratio
    q_in = flow(ps, p, C, b)
    q_out = flow(p, pe, C, b)
    return prm.leak_ratio * (q_in - q_out), q_in, q_out


def derivatives(state, u: float, f_ext: float, prm: PneumaticParameters):
    """Right-hand side of [P] eq. 14 for state (y, v, pP, pN), opening
    u in [-1, 1] held, external force f_ext. Returns (y', v', pP', pN')."""
    y, v, pP, pN = state
    S = prm.area
    krt = prm.k * prm.r * prm.T
    VP = prm.dead_volume + S * (0.5 * prm.stroke + y)
    VN = prm.dead_volume + S * (0.5 * prm.stroke - y)
    phiP, inP, outP = valve_flows(pP, prm)
    phiN, inN, outN = valve_flows(pN, prm)
    # psi_P(pP, sgn u) u: u > 0 connects P to supply, N to exhaust
    if u >= 0:
        qP = phiP + inP * u
        qN = phiN - outN * u
    else:
        qP = phiP + outP * u
        qN = phiN - inN * u
    dpP = krt / VP * (qP - S / (prm.r * prm.T) * pP * v)
    dpN = krt / VN * (qN + S / (prm.r * prm.T) * pN * v)
    dv = (S * (pP - pN) - prm.b_v * v - f_ext) / prm.mass
    return v, dv, dpP, dpN


def equilibrium(prm: PneumaticParameters, y: float = 0.0, f_ext: float | None = None):
    """Rest state at position y: pressures and opening u with zero flows and
    S (pP - pN) = f_ext. Returns (pP, pN, u)."""
    f = float(prm.f_ext(0.0)) if f_ext is None else float(f_ext)
    if abs(f) >= 0.999 * prm.max_force:
        raise ValueError(f"f_ext: |f_ext| must be below the maximum force {prm.max_force:.0f} N, got {f}")
    mid = 0.5 * (prm.p_supply + prm.p_exhaust)

    def res(x):
        pP, pN, u = x[0] * 1e5, x[1] * 1e5, x[2]
        _, _, dpP, dpN = derivatives((y, 0.0, pP, pN), u, f, prm)
        return [dpP / 1e5, dpN / 1e5, (prm.area * (pP - pN) - f) / 100.0]

    sol, info, ier, msg = scipy.optimize.fsolve(
        res, [mid / 1e5 + 0.5 * f / prm.area / 1e5, mid / 1e5 - 0.5 * f / prm.area / 1e5, 0.0],
        xtol=1e-13, full_output=True)
    if ier != 1 or not (prm.p_exhaust < sol[0] * 1e5 < prm.p_supply
                        and prm.p_exhaust < sol[1] * 1e5 < prm.p_supply and abs(sol[2]) <= 1):
        raise RuntimeError(f"equilibrium: no rest state found at y={y}, f_ext={f} ({msg})")
    return sol[0] * 1e5, sol[1] * 1e5, float(sol[2])


def _make_rates(prm: PneumaticParameters):
    """Fast scalar form of ``derivatives``: rates(y, v, pP, pN) ->
    (pP' at u=0, pN' at u=0, dpP'/du for u >= 0, for u < 0,
    dpN'/du for u >= 0, for u < 0): eq. 14 is affine in u on each side."""
    S = prm.area
    krt = prm.k * prm.r * prm.T
    srt = S / (prm.r * prm.T)
    V0, half = prm.dead_volume, 0.5 * prm.stroke
    ps, pe, C, b, lk = prm.p_supply, prm.p_exhaust, prm.conductance, prm.critical_ratio, prm.leak_ratio
    sqrt = math.sqrt
    ib = 1.0 / (1.0 - b)

    def q(pu, pd):                                   # flow() for pu >= pd
        ratio = pd / pu
        if ratio <= b:
            return C * pu
        x = (ratio - b) * ib
        return C * pu * sqrt(1.0 - x * x)

    def rates(y, v, pP, pN):
        gP = krt / (V0 + S * (half + y))
        gN = krt / (V0 + S * (half - y))
        inP = q(ps, pP) if pP <= ps else -q(pP, ps)
        outP = q(pP, pe) if pP >= pe else -q(pe, pP)
        inN = q(ps, pN) if pN <= ps else -q(pN, ps)
        outN = q(pN, pe) if pN >= pe else -q(pe, pN)
        return (gP * (lk * (inP - outP) - srt * pP * v), gN * (lk * (inN - outN) + srt * pN * v),
                gP * inP, gP * outP, -gN * outN, -gN * inN)

    return rates


@dataclasses.dataclass(frozen=True)
class PneumaticRecording:
    """One run. ``signal``: homodiff.signals.Signal of the piston position
    (exact y, v, a; ``measured`` = the sensor). ``reference``: Signal of
    y_ref with its exact derivatives (the paper's reference derivatives)."""

    t: np.ndarray
    signal: _signals.Signal
    reference: _signals.Signal
    p_P: np.ndarray
    p_N: np.ndarray
    u: np.ndarray
    f_ext: np.ndarray
    params: PneumaticParameters

    def downsampled(self, h_new: float = 0.2) -> tuple[_signals.Signal, _signals.Signal]:
        """(signal, reference) every h_new (0.2 s: [P]'s h2)."""
        return _signals.resample(self.signal, h_new), _signals.resample(self.reference, h_new)

    def summary(self) -> dict:
        s = self.signal
        return {
            "samples": int(s.n), "h": s.h,
            "tracking_rms": float(np.sqrt(np.mean((s.position - self.reference.position) ** 2))),
            "velocity_vs_ref_rms": float(np.sqrt(np.mean((s.velocity - self.reference.velocity) ** 2))),
            "acceleration_vs_ref_rms": float(np.sqrt(np.mean((s.acceleration - self.reference.acceleration) ** 2))),
            "u_saturated_share": float(np.mean(np.abs(self.u) >= 1.0)),
            "p_min": float(min(self.p_P.min(), self.p_N.min())),
            "p_max": float(max(self.p_P.max(), self.p_N.max())),
            "noise_sigma": self.params.noise_sigma,
        }


def simulate(n_samples: int = 100_000, *, params: PneumaticParameters | None = None, seed=0,
             control: bool = True, u_open_loop: Callable | None = None,
             initial: tuple | None = None) -> PneumaticRecording:
    """Runs the bench for ``n_samples`` samples at ``params.h`` (default
    100 000 at 0.2 ms = 20 s, as in [P]; every 1000th gives its 100 samples at
    0.2 s). ``control=False`` applies
    ``u_open_loop(t)`` (default 0) instead of the controller. ``initial`` =
    (y, v, pP, pN), default: at rest at y_ref(0) in equilibrium with
    F_ext(0). ``seed`` drives the sensor noise."""
    prm = PneumaticParameters() if params is None else params
    if isinstance(n_samples, bool) or not isinstance(n_samples, (int, np.integer)) or n_samples < 2:
        raise ValueError(f"n_samples: must be an int >= 2, got {n_samples!r}")
    h = prm.h
    n = int(n_samples)
    t = h * np.arange(n)
    A, w = prm.ref_amplitude, prm.ref_omega
    yr, vr, ar, jr = (A * np.sin(w * t), A * w * np.cos(w * t),
                      -A * w * w * np.sin(w * t), -A * w ** 3 * np.cos(w * t))
    # F_ext at sample times and mid-steps (RK4)
    fk = prm.f_ext(t)
    fm = prm.f_ext(t + 0.5 * h)
    if initial is None:
        pP0, pN0, _ = equilibrium(prm, float(yr[0]), float(fk[0]))
        state = (float(yr[0]), 0.0, pP0, pN0)
    else:
        if len(initial) != 4 or not all(math.isfinite(float(x)) for x in initial):
            raise ValueError("initial: must be 4 finite numbers (y, v, pP, pN)")
        state = tuple(float(x) for x in initial)
    Y, V, Acc, PP, PN, U = [], [], [], [], [], []     # Python lists: fast scalar loop
    yr_l, vr_l, ar_l, jr_l = yr.tolist(), vr.tolist(), ar.tolist(), jr.tolist()
    fk_l, fm_l, t_l = fk.tolist(), fm.tolist(), t.tolist()
    rates = _make_rates(prm)          # the RHS of eq. 14, affine in u
    S, M, bv = prm.area, prm.mass, prm.b_v
    lam, k_lin, k_sm = prm.lam, prm.k_lin, prm.k_sm
    half_stroke = 0.5 * prm.stroke
    uol = (lambda tt: 0.0) if u_open_loop is None else u_open_loop
    y, v, pP, pN = state
    for i in range(n):
        if abs(y) >= half_stroke:
            raise RuntimeError(f"piston hit the end of stroke at t={t_l[i]:.4f} s (y={y:.4f} m)")
        f = fk_l[i]
        a = (S * (pP - pN) - bv * v - f) / M
        P0, N0, Pp, Pm, Np, Nm = rates(y, v, pP, pN)
        if control:
            # sliding variable of the tracking error (relative degree 3)
            e0, e1, e2 = y - yr_l[i], v - vr_l[i], a - ar_l[i]
            sigma = e2 + 2 * lam * e1 + lam * lam * e0
            jd = jr_l[i] - 2 * lam * e2 - lam * lam * e1 - k_lin * sigma \
                - k_sm * (1.0 if sigma > 0 else -1.0 if sigma < 0 else 0.0)
            # jerk = f0 + g u; the rate of F_ext is unknown to the controller
            need = jd - (S * (P0 - N0) - bv * a) / M
            g = S / M * ((Pp - Np) if need >= 0 else (Pm - Nm))
            u = need / g if g > 0 else 0.0
            u = 1.0 if u > 1.0 else -1.0 if u < -1.0 else u
        else:
            u = float(uol(t_l[i]))
            if not -1.0 <= u <= 1.0:
                raise ValueError(f"u_open_loop: must return values in [-1, 1], got {u} at t={t_l[i]}")
        Y.append(y)
        V.append(v)
        Acc.append(a)
        PP.append(pP)
        PN.append(pN)
        U.append(u)
        if i == n - 1:
            break
        # RK4 over [t_i, t_i + h], u held; F_ext at t_i, t_i + h/2, t_i + h
        cP, cN = (Pp, Np) if u >= 0 else (Pm, Nm)
        k1y, k1v, k1p, k1n = v, a, P0 + cP * u, N0 + cN * u
        fh = fm_l[i]
        y2, v2, p2, n2 = y + 0.5 * h * k1y, v + 0.5 * h * k1v, pP + 0.5 * h * k1p, pN + 0.5 * h * k1n
        r = rates(y2, v2, p2, n2)
        cP, cN = (r[2], r[4]) if u >= 0 else (r[3], r[5])
        k2y, k2v, k2p, k2n = v2, (S * (p2 - n2) - bv * v2 - fh) / M, r[0] + cP * u, r[1] + cN * u
        y3, v3, p3, n3 = y + 0.5 * h * k2y, v + 0.5 * h * k2v, pP + 0.5 * h * k2p, pN + 0.5 * h * k2n
        r = rates(y3, v3, p3, n3)
        cP, cN = (r[2], r[4]) if u >= 0 else (r[3], r[5])
        k3y, k3v, k3p, k3n = v3, (S * (p3 - n3) - bv * v3 - fh) / M, r[0] + cP * u, r[1] + cN * u
        y4, v4, p4, n4 = y + h * k3y, v + h * k3v, pP + h * k3p, pN + h * k3n
        r = rates(y4, v4, p4, n4)
        cP, cN = (r[2], r[4]) if u >= 0 else (r[3], r[5])
        k4y, k4v, k4p, k4n = v4, (S * (p4 - n4) - bv * v4 - fk_l[i + 1]) / M, r[0] + cP * u, r[1] + cN * u
        h6 = h / 6.0
        y += h6 * (k1y + 2 * k2y + 2 * k3y + k4y)
        v += h6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        pP += h6 * (k1p + 2 * k2p + 2 * k3p + k4p)
        pN += h6 * (k1n + 2 * k2n + 2 * k3n + k4n)
    Y, V, Acc, PP, PN, U = (np.array(x) for x in (Y, V, Acc, PP, PN, U))
    sig = _signals.Signal(t=t, position=Y, velocity=V, acceleration=Acc, measured=Y.copy(),
                          h=h, name="pneumatic_position")
    if prm.noise_sigma > 0:
        sig = _signals.add_white_noise(sig, prm.noise_sigma, seed=seed)
    if prm.adc_bits > 0:
        sig = _signals.quantize(sig, step=prm.stroke / 2 ** prm.adc_bits)
    ref = _signals.Signal(t=t, position=yr, velocity=vr, acceleration=ar, measured=yr.copy(),
                          h=h, name="pneumatic_reference")
    return PneumaticRecording(t=t, signal=sig, reference=ref, p_P=PP, p_N=PN, u=U, f_ext=fk, params=prm)
