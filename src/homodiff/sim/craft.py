"""Simulator of the CRAFT cable-driven parallel robot ([S] slides, [M] section 2).

What the seeds give: frame 4 m x 3.5 m x 2.7 m; suspended platform 0.28 m x
0.28 m x 0.2 m, 5 kg, 6 DoF, eight cables on eight winches; gearbox ratio 8;
cable tension <= 150 N; cable speed <= 5.9 m/s; sampling 1 kHz; dynamic model
[S] eq. 1 / [M] eq. 1-9. What they do not give (exit points, anchors, drum
radius, encoder resolution, trajectory) is chosen in ``CraftParameters`` and
justified in docs/simulators.md.

Pipeline: prescribed platform trajectory (pose, twist, acceleration, exact)
-> inverse geometric model (cable lengths, exact rates) -> winch angles
``q = (l - l(0)) / r_drum`` (output shaft of the gearbox, as recorded in [M]
§5.1) -> encoder on the motor shaft (``n q``, quantised). The dynamics
give the wrench the cables must exert, ``W tau = I_p pdd + C pd - w_g - w_e``
([M] eq. 1), and a tension distribution inside ``[t_min, t_max]`` is computed
for every sample; the samples where none exists are reported.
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
    raise sim_extra_missing("homodiff.sim.craft") from None

from .. import signals as _signals

__all__ = ["CraftParameters", "CraftRecording", "default_layout", "rotation",
           "angular_rates", "inverse_geometry", "forward_geometry", "wrench_matrix",
           "spatial_inertia", "required_wrench", "distribute_tensions",
           "default_trajectory", "simulate"]

G = 9.81  # m/s^2


def default_layout() -> tuple[np.ndarray, np.ndarray]:
    """Exit points A (8, 3) in the base frame and anchors b (8, 3) in the
    platform frame. Suspended, crossed layout: two pulleys at the top of each
    of the four posts (0.15 m from the corner along each beam, z = 2.7 m);
    the cable leaving along the x-beam goes to the top vertex of the platform
    on the neighbouring x-corner, the one along the y-beam to the bottom
    vertex on the neighbouring y-corner. Crossing gives the orientation
    stiffness a suspended robot needs (checked: every cable >= t_min + 6 N
    over the default workspace, docs/simulators.md)."""
    L, Wd, H = 4.0, 3.5, 2.7
    a, c = 0.14, 0.10                       # platform half length/width, half height
    corners = np.array([[0.0, 0.0], [L, 0.0], [L, Wd], [0.0, Wd]])
    sgn = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)
    A, b = [], []
    for k in range(4):
        cx, cy = corners[k]
        sx, sy = sgn[k]
        A.append([cx - sx * 0.15, cy, H])   # on the x-beam
        A.append([cx, cy - sy * 0.15, H])   # on the y-beam
        b.append([-sx * a, sy * a, c])      # top vertex, x-neighbour corner
        b.append([sx * a, -sy * a, -c])     # bottom vertex, y-neighbour corner
    return np.array(A), np.array(b)


@dataclasses.dataclass(frozen=True)
class CraftParameters:
    """Bench parameters. Seed values: ``mass``, ``size``, ``gear_ratio``,
    ``t_max``, ``h``. Chosen values (docs/simulators.md): the rest."""

    mass: float = 5.0                              # kg            [M] §2.1
    size: tuple = (0.28, 0.28, 0.20)               # m, platform   [M] §2.1
    com: tuple = (0.0, 0.0, -0.02)                 # m, CoM in platform frame (chosen)
    gear_ratio: float = 8.0                        # [S], [M] §5.1
    t_max: float = 150.0                           # N             [M] §2.1
    t_min: float = 5.0                             # N, taut-cable floor (chosen)
    t_ref: float = 20.0                            # N, preferred tension (chosen)
    drum_radius: float = 0.075                     # m (chosen: 5.9 m/s at 6000 rpm / 8)
    counts_per_rev: int = 16384                    # 14-bit resolver-to-digital converter
    jitter_counts: float = 0.5                     # std of R/D noise, in counts
    h: float = 1e-3                                # s             [S], [M] §5.1
    home: tuple = (2.0, 1.75, 1.2)                 # m, platform centre at rest

    def __post_init__(self):
        for name in ("mass", "drum_radius", "gear_ratio", "t_max", "h"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name}: must be in (0, inf), got {v!r}")
        if not (0 <= self.t_min < self.t_ref < self.t_max):
            raise ValueError(f"t_min, t_ref: need 0 <= t_min < t_ref < t_max={self.t_max}, "
                             f"got t_min={self.t_min}, t_ref={self.t_ref}")
        if not (isinstance(self.counts_per_rev, int) and self.counts_per_rev >= 1):
            raise ValueError(f"counts_per_rev: must be an int >= 1, got {self.counts_per_rev!r}")
        if not (self.jitter_counts >= 0 and math.isfinite(self.jitter_counts)):
            raise ValueError(f"jitter_counts: must be in [0, inf), got {self.jitter_counts!r}")

    @property
    def inertia_com(self) -> np.ndarray:
        """Inertia tensor about the CoM, platform frame: uniform box."""
        a, b, c = self.size
        m = self.mass
        return np.diag([m * (b * b + c * c), m * (a * a + c * c), m * (a * a + b * b)]) / 12.0


# ------------------------------------------------------------- kinematics

def _skew(v: np.ndarray) -> np.ndarray:
    """[v]x for v of shape (..., 3) -> (..., 3, 3)."""
    z = np.zeros(v.shape[:-1])
    return np.stack([np.stack([z, -v[..., 2], v[..., 1]], -1),
                     np.stack([v[..., 2], z, -v[..., 0]], -1),
                     np.stack([-v[..., 1], v[..., 0], z], -1)], -2)


def _rx(a):
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def _ry(a):
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def _rz(a):
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def rotation(rpy: np.ndarray) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll); rpy of shape (..., 3) -> (..., 3, 3)."""
    rpy = np.asarray(rpy, dtype=float)
    return _rz(rpy[..., 2]) @ _ry(rpy[..., 1]) @ _rx(rpy[..., 0])


def angular_rates(rpy, drpy, ddrpy) -> tuple[np.ndarray, np.ndarray]:
    """Angular velocity and acceleration (base frame) of R = Rz Ry Rx:
    ``w = yd ez + pd Rz ey + rd Rz Ry ex`` and its exact time derivative."""
    rpy, drpy, ddrpy = (np.asarray(x, dtype=float) for x in (rpy, drpy, ddrpy))
    Rz = _rz(rpy[..., 2])
    Rzy = Rz @ _ry(rpy[..., 1])
    ez = np.zeros(rpy.shape)
    ez[..., 2] = 1.0
    ey = Rz[..., :, 1]
    ex = Rzy[..., :, 0]
    r, p, y = (drpy[..., i:i + 1] for i in range(3))
    rr, pp, yy = (ddrpy[..., i:i + 1] for i in range(3))
    w_zy = y * ez + p * ey                  # angular velocity of the Rz Ry frame
    omega = w_zy + r * ex
    alpha = (yy * ez + pp * ey + p * np.cross(y * ez, ey)
             + rr * ex + r * np.cross(w_zy, ex))
    return omega, alpha


def _geometry(position, R, A, b):
    """Cable vectors d = A - t - R b (..., 8, 3), lengths, units, Rb."""
    rb = np.einsum("...ij,kj->...ki", R, b)
    d = A - position[..., None, :] - rb
    length = np.linalg.norm(d, axis=-1)
    return d, length, d / length[..., None], rb


def inverse_geometry(position, rpy, A=None, b=None) -> np.ndarray:
    """Cable lengths (..., 8) of the pose (platform centre ``position`` in the
    base frame, orientation ``rpy``)."""
    if A is None or b is None:
        A, b = default_layout()
    return _geometry(np.asarray(position, float), rotation(rpy), A, b)[1]


def forward_geometry(lengths, guess_position, guess_rpy, A=None, b=None) -> tuple[np.ndarray, np.ndarray]:
    """Pose whose cable lengths are ``lengths`` (8,), by Gauss-Newton least
    squares from a guess (the forward geometric model has several
    solutions; the one near the guess is returned)."""
    if A is None or b is None:
        A, b = default_layout()
    lengths = np.asarray(lengths, dtype=float)

    def res(x):
        return inverse_geometry(x[:3], x[3:], A, b) - lengths

    sol = scipy.optimize.least_squares(res, np.r_[guess_position, guess_rpy],
                                       xtol=1e-15, ftol=1e-15, gtol=1e-15)
    return sol.x[:3], sol.x[3:]


def wrench_matrix(units: np.ndarray, rb: np.ndarray) -> np.ndarray:
    """W (..., 6, 8): column i = [u_i; (R b_i) x u_i], u_i the unit vector
    from the anchor to the exit point ([M] eq. 1: the wrench of the cables is
    W tau)."""
    return np.concatenate([np.swapaxes(units, -1, -2),
                           np.swapaxes(np.cross(rb, units), -1, -2)], axis=-2)


def spatial_inertia(R, params: CraftParameters) -> tuple[np.ndarray, np.ndarray]:
    """I_p (..., 6, 6) ([M] eq. 7-8) and the first moment MS_p = M R S_p."""
    m = params.mass
    ms = m * np.einsum("...ij,j->...i", R, np.asarray(params.com, float))
    S = _skew(ms)
    Ip = R @ params.inertia_com @ np.swapaxes(R, -1, -2) - S @ S / m   # Huygens-Steiner, eq. 8
    eye = np.broadcast_to(m * np.eye(3), S.shape)
    top = np.concatenate([eye, -S], -1)
    bot = np.concatenate([S, Ip], -1)
    return np.concatenate([top, bot], -2), ms


def required_wrench(R, twist, accel, params: CraftParameters, external=None) -> np.ndarray:
    """Wrench (..., 6) the cables must exert: ``I_p pdd + C pd - w_g - w_e``
    ([M] eq. 1), with C pd = [-[w]x[MS]x w ; [w]x I_p w] (eq. 9) and
    w_g = [M g ; MS x g] (eq. 6), g = (0, 0, -9.81)."""
    Ipp, ms = spatial_inertia(R, params)
    w = twist[..., 3:]
    Ip = Ipp[..., 3:, 3:]
    c_top = -np.cross(w, np.cross(ms, w))          # -[w]x [MS]x w
    c_bot = np.cross(w, np.einsum("...ij,...j->...i", Ip, w))
    g = np.array([0.0, 0.0, -G])
    wg = np.concatenate([np.broadcast_to(params.mass * g, ms.shape), np.cross(ms, g)], -1)
    out = np.einsum("...ij,...j->...i", Ipp, accel) + np.concatenate([c_top, c_bot], -1) - wg
    if external is not None:
        out = out - external
    return out


def distribute_tensions(W: np.ndarray, wrench: np.ndarray, t_min: float, t_max: float,
                        t_ref: float, chunk: int = 4000) -> tuple[np.ndarray, np.ndarray]:
    """Tensions tau (n, 8) with ``W tau = wrench`` and ``t_min <= tau <= t_max``
    closest to ``t_ref`` (Euclidean norm), for n samples, vectorised.

    With W (6 x 8) of full rank, tau = tau0 + N lam, tau0 = W^+ wrench and N
    an orthonormal basis (8 x 2) of the null space: the feasible lam form a
    polygon (16 half-planes) and the minimiser of |lam - lam*|,
    lam* = N^T (t_ref - tau0), is lam* itself, or its projection on one edge,
    or a vertex: every candidate is tried and the cheapest feasible one kept.
    Returns (tau, feasible); tau is NaN where no distribution exists.
    """
    W = np.asarray(W, float)
    wrench = np.asarray(wrench, float)
    n = W.shape[0]
    tau = np.full((n, W.shape[-1]), np.nan)
    ok = np.zeros(n, bool)
    m = W.shape[-1]
    pairs = np.array([(i, j) for i in range(2 * m) for j in range(i + 1, 2 * m)])
    tol = 1e-9 * max(1.0, t_max)
    for s in range(0, n, chunk):
        Wc, wc = W[s:s + chunk], wrench[s:s + chunk]
        U, sv, Vt = np.linalg.svd(Wc)                     # Vt (c, 8, 8)
        full = sv[:, -1] > 1e-9 * sv[:, 0]
        tau0 = np.einsum("cji,cj->ci", Vt[:, :6], np.einsum("cji,cj->ci", U, wc) / sv)
        N = np.swapaxes(Vt[:, 6:], 1, 2)                  # (c, 8, 2)
        lam_star = np.einsum("cik,ci->ck", N, t_ref - tau0)
        # half-planes a_j . lam <= b_j:  N lam <= t_max - tau0,  -N lam <= tau0 - t_min
        a = np.concatenate([N, -N], 1)                    # (c, 16, 2)
        bb = np.concatenate([t_max - tau0, tau0 - t_min], 1)
        lam = lam_star.copy()
        good = full & np.all(np.einsum("cjk,ck->cj", a, lam_star) - bb <= tol, -1)
        hard = np.flatnonzero(full & ~good)              # lam* outside the polygon
        if hard.size:
            ah, bh, lh = a[hard], bb[hard], lam_star[hard]
            an2 = np.sum(ah * ah, -1)
            an2 = np.where(an2 > 0, an2, np.inf)
            cand = [lh[:, None, :] - ((np.einsum("cjk,ck->cj", ah, lh) - bh) / an2)[..., None] * ah]
            a1, a2 = ah[:, pairs[:, 0]], ah[:, pairs[:, 1]]   # (c, P, 2)
            det = a1[..., 0] * a2[..., 1] - a1[..., 1] * a2[..., 0]
            b1, b2 = bh[:, pairs[:, 0]], bh[:, pairs[:, 1]]
            with np.errstate(divide="ignore", invalid="ignore"):
                vx = (b1 * a2[..., 1] - b2 * a1[..., 1]) / det
                vy = (a1[..., 0] * b2 - a2[..., 0] * b1) / det
            cand.append(np.stack([vx, vy], -1))
            cand = np.concatenate(cand, 1)                # (c, K, 2)
            viol = np.einsum("cjk,cqk->cqj", ah, cand) - bh[:, None, :]
            feas = np.all(viol <= tol, -1) & np.all(np.isfinite(cand), -1)
            cost = np.where(feas, np.sum((cand - lh[:, None, :]) ** 2, -1), np.inf)
            best = np.argmin(cost, 1)
            r = np.arange(hard.size)
            good[hard] = np.isfinite(cost[r, best])
            lam[hard] = cand[r, best]
        tc = tau0 + np.einsum("cik,ck->ci", N, lam)
        tc = np.clip(tc, t_min, t_max)                    # remove rounding only (<= tol)
        tau[s:s + chunk][good] = tc[good]
        ok[s:s + chunk] = good
    return tau, ok


# ------------------------------------------------------------- trajectory

# Default scenario ([M] §5.5: several motions, common window 29-31 s, "the
# velocity discontinuity at 60 s", the motion being polynomial before and
# constant after). Poses (x, y, z [m], roll, pitch, yaw [rad]):
_POSES = (
    (2.0, 1.75, 1.2, 0.0, 0.0, 0.0),        # home
    (2.8, 1.75, 1.2, 0.0, 0.0, 0.0),        # motion 1: along x
    (2.4, 2.4, 0.9, 0.05, -0.04, 0.12),     # motion 2: all six DoF
    (1.4, 1.3, 1.4, -0.03, 0.03, -0.05),    # motion 3: slow pass, abrupt stop
)
# (start, end) of the rest-to-rest motions 1 and 2 (quintic, minimum jerk);
# motion 3 ramps its speed up over [22, 25] s (quintic), cruises, and stops
# at once at 60 s (velocity jump, acceleration a Dirac: an event).
_MOVES = ((2.0, 10.0), (12.0, 20.0))
_PASS = (22.0, 25.0, 60.0)


def _quintic(u):
    """s, ds/du, d2s/du2 of s = 10u^3 - 15u^4 + 6u^5 on [0, 1] (clipped)."""
    u = np.clip(u, 0.0, 1.0)
    return (u ** 3 * (10 - 15 * u + 6 * u * u), 30 * u * u * (1 - u) ** 2,
            60 * u * (1 - u) * (1 - 2 * u))


def default_trajectory(t: np.ndarray, home=None):
    """Pose (n, 6) = (x, y, z, roll, pitch, yaw), and its exact first and
    second time derivatives, of the default scenario at times ``t``: rest;
    motion 1 (2-10 s, along x); rest; motion 2 (12-20 s, all DoF); rest;
    motion 3 (from 22 s: speed ramp to 25 s, constant-speed pass through the
    29-31 s window, abrupt stop at 60 s); rest. ``home`` shifts the
    translations (default the first pose)."""
    t = np.asarray(t, float)
    P = np.array(_POSES)
    if home is not None:
        P[:, :3] += np.asarray(home, float) - P[0, :3]
    pos = np.broadcast_to(P[0], (t.size, 6)).copy()
    vel = np.zeros((t.size, 6))
    acc = np.zeros((t.size, 6))
    for k, (t0, t1) in enumerate(_MOVES):
        T = t1 - t0
        s, ds, dds = _quintic((t - t0) / T)
        on = t > t0
        D = P[k + 1] - P[k]
        pos[on] = P[k] + s[on, None] * D
        mv = on & (t < t1)
        vel[mv] = (ds[mv] / T)[:, None] * D
        acc[mv] = (dds[mv] / T ** 2)[:, None] * D
    t0, t1, t2 = _PASS
    Tr = t1 - t0
    vc = 1.0 / (Tr / 2 + (t2 - t1))               # path speed: s(t2) = 1
    u = np.clip((t - t0) / Tr, 0.0, 1.0)
    ramp_int = Tr * (2.5 * u ** 4 - 3 * u ** 5 + u ** 6)     # integral of the quintic
    s = vc * np.where(t < t1, ramp_int, Tr / 2 + np.minimum(t, t2) - t1)
    q, dq, _ = _quintic(u)
    ds = np.where(t < t2, vc * q, 0.0)
    dds = np.where(t < t1, vc * dq / Tr, 0.0)
    on = t > t0
    D = P[3] - P[2]
    pos[on] = P[2] + s[on, None] * D
    vel[on] = ds[on, None] * D
    acc[on] = dds[on, None] * D
    return pos, vel, acc


# ------------------------------------------------------------- simulation

@dataclasses.dataclass(frozen=True)
class CraftRecording:
    """One simulated run. Arrays have time first except ``motors``.

    ``motors``: homodiff.signals.Signal, shape (8, n): output-shaft winch
    angles [rad] (exact position/velocity/acceleration, ``measured`` = the
    encoder reading divided by the gear ratio, as in [M] §5.1).
    """

    t: np.ndarray
    pose: np.ndarray          # (n, 6) x, y, z [m], roll, pitch, yaw [rad]
    twist: np.ndarray         # (n, 6) linear velocity, angular velocity (base frame)
    accel: np.ndarray         # (n, 6) linear and angular acceleration
    lengths: np.ndarray       # (n, 8) cable lengths [m]
    length_rates: np.ndarray  # (n, 8)
    length_accels: np.ndarray  # (n, 8)
    wrench: np.ndarray        # (n, 6) wrench the cables exert, W tau
    tensions: np.ndarray      # (n, 8) [N], NaN where infeasible
    feasible: np.ndarray      # (n,) bool
    motors: _signals.Signal
    params: CraftParameters
    events: tuple = ()

    @property
    def infeasible_times(self) -> np.ndarray:
        """Times at which no tension distribution within limits exists."""
        return self.t[~self.feasible]

    def summary(self) -> dict:
        tn = self.tensions[self.feasible]
        tn = tn[np.all(np.isfinite(tn), 1)]           # rows not computed (tension_every > 1)
        return {
            "samples": int(self.t.size), "h": self.params.h,
            "feasible_share": float(np.mean(self.feasible)),
            "infeasible_samples": int(np.sum(~self.feasible)),
            "tension_min": float(np.min(tn)) if tn.size else None,
            "tension_max": float(np.max(tn)) if tn.size else None,
            "max_cable_speed": float(np.max(np.abs(self.length_rates))),
            "events": list(self.events),
        }


def simulate(duration: float = 70.0, *, params: CraftParameters | None = None, seed=0,
             trajectory: Callable | None = None, external: Callable | None = None,
             layout: tuple | None = None, tension_every: int = 1) -> CraftRecording:
    """Runs the bench: ``trajectory(t) -> (pose, pose_dot, pose_ddot)`` with
    pose = (x, y, z, roll, pitch, yaw) of shape (n, 6) (default:
    ``default_trajectory``: three motions, abrupt stop at 60 s); ``external(t) -> w_e`` (n, 6),
    default none. Tensions are distributed every ``tension_every`` samples
    (the motor angles do not depend on them): the samples in between have
    NaN tensions and take the feasibility verdict of the computed sample
    before them. ``seed`` drives the encoder noise."""
    params = CraftParameters() if params is None else params
    duration = float(duration)
    if not (duration > params.h and math.isfinite(duration)):
        raise ValueError(f"duration: must be in (h={params.h}, inf) s, got {duration!r}")
    if isinstance(tension_every, bool) or not isinstance(tension_every, int) or tension_every < 1:
        raise ValueError(f"tension_every: must be an int >= 1, got {tension_every!r}")
    A, b = default_layout() if layout is None else (np.asarray(layout[0], float), np.asarray(layout[1], float))
    if A.shape != (8, 3) or b.shape != (8, 3):
        raise ValueError("layout: must be (A, b), two arrays of shape (8, 3)")
    n = int(math.floor(duration / params.h + 1e-9)) + 1
    t = params.h * np.arange(n)
    if trajectory is None:
        pose, dpose, ddpose = default_trajectory(t, params.home)
        events = (_PASS[2],) if duration >= _PASS[2] else ()
    else:
        pose, dpose, ddpose = (np.asarray(x, float) for x in trajectory(t))
        events = ()
        if pose.shape != (n, 6) or dpose.shape != (n, 6) or ddpose.shape != (n, 6):
            raise ValueError(f"trajectory: must return three arrays of shape ({n}, 6)")
    R = rotation(pose[:, 3:])
    omega, alpha = angular_rates(pose[:, 3:], dpose[:, 3:], ddpose[:, 3:])
    twist = np.concatenate([dpose[:, :3], omega], 1)
    accel = np.concatenate([ddpose[:, :3], alpha], 1)
    d, length, u, rb = _geometry(pose[:, :3], R, A, b)
    # exact rates: d' = -(v + w x Rb),  l' = u.d',  l'' = (|d'|^2 - l'^2)/l + u.d''
    dd = -(twist[:, None, :3] + np.cross(omega[:, None, :], rb))
    w_rb = np.cross(omega[:, None, :], rb)
    ddd = -(accel[:, None, :3] + np.cross(alpha[:, None, :], rb) + np.cross(omega[:, None, :], w_rb))
    l_rate = np.sum(u * dd, -1)
    l_acc = (np.sum(dd * dd, -1) - l_rate ** 2) / length + np.sum(u * ddd, -1)
    # dynamics and tensions
    W = wrench_matrix(u, rb)
    w_e = None if external is None else np.asarray(external(t), float)
    wrench = required_wrench(R, twist, accel, params, w_e)
    tau = np.full((n, 8), np.nan)
    feas = np.zeros(n, bool)
    idx = np.arange(0, n, tension_every)
    tau_s, ok_s = distribute_tensions(W[idx], wrench[idx], params.t_min, params.t_max, params.t_ref)
    tau[idx], feas[idx] = tau_s, ok_s
    if tension_every > 1:
        # samples not computed inherit their nearest computed neighbour's verdict
        feas = np.repeat(ok_s, tension_every)[:n]
    # winch (output shaft) angles and the encoder on the motor shaft
    q = (length - length[0]) / params.drum_radius
    sig = _signals.Signal(t=t, position=q.T.copy(), velocity=(l_rate / params.drum_radius).T.copy(),
                          acceleration=(l_acc / params.drum_radius).T.copy(), measured=q.T.copy(),
                          h=params.h, name="craft_winch_angles", events=events)
    step = 2 * np.pi / (params.counts_per_rev * params.gear_ratio)
    if params.jitter_counts > 0:
        sig = _signals.add_white_noise(sig, params.jitter_counts * step, seed=seed)
    sig = _signals.quantize(sig, step=step)
    return CraftRecording(t=t, pose=pose, twist=twist, accel=accel, lengths=length,
                          length_rates=l_rate, length_accels=l_acc, wrench=wrench,
                          tensions=tau, feasible=feas, motors=sig, params=params, events=events)
