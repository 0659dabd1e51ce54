"""The weights of the offline combination (docs/methods.md, "Offline mode").

- :func:`fraser_potter_weights`: the maximum-likelihood combination of the
  forward and the backward estimates [FP69], from the error covariances of
  the DISCRETE scheme actually run (:func:`discrete_model`, a discrete
  Lyapunov equation); without a scheme and a period, of the continuous
  observer (the limit h -> 0).
- :func:`pass_residual_energy` and :func:`adaptive_mix`: the
  residual-adaptive combination (kind "adaptive"): each pass's own error
  ``e`` (the one its corrections use), squared and averaged in the pass's
  running direction, says where that pass has converged; the passes are
  weighted by it per sample, the constant combination where both are alike.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import linalg, signal


def signs(outputs: int) -> np.ndarray:
    """(-1)^i for the outputs z_0 ... z_{K-1}: the i-th derivative of y(-t)."""
    return np.array([(-1.0) ** i for i in range(outputs)])


def taylor_matrix(k: int, tau: float) -> np.ndarray:
    """T(tau), ``T_ij = tau^(j-i)/(j-i)!`` (j >= i): moves the states of a
    polynomial of degree < k by tau (docs/methods.md, Notation of the family)."""
    t = np.zeros((k, k))
    for i in range(k):
        c = 1.0
        for j in range(i, k):
            t[i, j] = c
            c *= tau / (j - i + 1)
    return t


# ------------------------------------------------------------ continuous model

def _lyapunov(a: np.ndarray, q: np.ndarray) -> np.ndarray:
    """P with ``a P + P a^T + q = 0`` (a Hurwitz), by the Kronecker form
    (at most 8 x 8 here: a 64 x 64 solve)."""
    k = a.shape[0]
    eye = np.eye(k)
    p = np.linalg.solve(np.kron(eye, a) + np.kron(a, eye), -q.reshape(-1))
    p = p.reshape(k, k)
    return 0.5 * (p + p.T)


def continuous_covariance(gains) -> np.ndarray:
    """The error covariance of the continuous linear observer
    ``z_i' = z_{i+1} + k_i e``: ``eps' = (A - k c) eps + g w - k v``, ``v``
    of intensity 1, ``w = y^(n+1)`` white of intensity ``k_n^2`` (the model
    in which the last gain is the Kalman-Bucy one)."""
    k = np.asarray(gains, dtype=np.float64).reshape(-1, 1)
    n1 = k.shape[0]
    a = np.diag(np.ones(n1 - 1), 1)
    a[:, 0] -= k[:, 0]
    g = np.zeros((n1, 1))
    g[-1, 0] = 1.0
    return _lyapunov(a, k @ k.T + (k[-1, 0] ** 2) * (g @ g.T))


# ------------------------------------------------------------ discrete model

#: Schemes whose outputs describe ``t_k + tau`` (docs/methods.md, "Time
#: convention"); implicit: ``t_k``.
PREDICTING = ("euler", "taylor", "sihd")


def discrete_model(scheme: str, gains, tau: float, theta: float = 0.0
                   ) -> tuple[np.ndarray, np.ndarray]:
    """(Phi, Gamma) of the linear (alpha = 1) member of ``scheme`` with
    ``gains`` at the period ``tau``, written for its outputs moved to the
    sample's own instant ``t_k`` (``T(-tau) z+`` for the predicting
    schemes): ``zhat_k = Phi zhat_(k-1) + Gamma y_k``. From the schemes'
    equations (docs/methods.md; N the shift matrix, c = e_0^T,
    Phi_tau = T(tau)):

    - euler     ``z+ = (I + tau N - tau k c) z + tau k y``
    - taylor    ``z+ = (Phi_tau - tau k c) z + tau k y``            [LL14]
    - implicit  ``(I - tau N + tau k c) z+ = z + tau k y``     [CR], [MBA21]
    - sihd      ``z+ = Phi_tau (z + g (y - z_0))``, ``g_i = c_i(theta)/tau^i``
      inside projector i+1, ``tau k_i`` outside; at alpha = 1 the test
      ``c_i < k_i tau^(i+1)`` does not depend on e, so
      ``g_i = min(c_i/tau^i, tau k_i)``; the flags' lock (``g_i = 0`` above
      the first projector left) is not modelled: it makes the higher states
      unobservable, a transient of the homogeneous member (its tests at
      small |e|).

    ``tests/test_offline_discrete.py`` checks each against the core's
    alpha = 1 member."""
    k = np.asarray(gains, dtype=np.float64).reshape(-1, 1)
    n1 = k.shape[0]
    c = np.zeros((1, n1))
    c[0, 0] = 1.0
    nil = np.diag(np.ones(n1 - 1), 1)
    eye = np.eye(n1)
    ph = taylor_matrix(n1, tau)
    if scheme == "euler":
        a, b = eye + tau * nil - tau * k @ c, tau * k
    elif scheme == "taylor":
        a, b = ph - tau * k @ c, tau * k
    elif scheme == "implicit":
        m = np.linalg.inv(eye - tau * nil + tau * k @ c)
        return m, m @ (tau * k)
    elif scheme == "sihd":
        from .family.params import sihd_weights
        cw = np.asarray(sihd_weights(n1 - 1, theta))
        g = np.minimum(cw / tau ** np.arange(n1), tau * k[:, 0]).reshape(-1, 1)
        a, b = ph @ (eye - g @ c), ph @ g
    else:
        raise ValueError(f"scheme must be one of euler, taylor, implicit, sihd; got {scheme!r}")
    back = taylor_matrix(n1, -tau)
    return back @ a @ ph, back @ b


def polynomial_map(scheme: str, gains, tau: float, theta: float = 0.0) -> np.ndarray | None:
    """M with ``zhat_k = M x_k`` once the linear member of
    :func:`discrete_model` has converged on a polynomial of degree <= n
    (``x_k`` its exact states at t_k): the solution of the Stein equation
    ``M = Phi M T(-tau) + Gamma c`` (unique where Phi is stable; None
    else). The identity for taylor and sihd (their outputs moved to t_k are
    exact on these polynomials); for implicit the backward differences of
    its recursion (``z_1 = y' - tau/2 y'' + ...``, gain-free), for euler a
    map of the gains: ``M^-1 zhat`` is then exact on them, the bias the
    combination's other-parity terms would otherwise carry (docs/methods.md,
    Offline mode)."""
    phi, gam = discrete_model(scheme, gains, tau, theta)
    if not (np.all(np.isfinite(phi)) and np.max(np.abs(np.linalg.eigvals(phi))) < 1.0):
        return None
    n1 = phi.shape[0]
    c = np.zeros((1, n1))
    c[0, 0] = 1.0
    back = taylor_matrix(n1, -tau)
    # vec(Phi M B) = (B^T kron Phi) vec(M), column-major vec
    lhs = np.eye(n1 * n1) - np.kron(back.T, phi)
    m = np.linalg.solve(lhs, (gam @ c).reshape(-1, order="F"))
    return m.reshape(n1, n1, order="F")


def discrete_covariances(scheme: str, gains, tau: float, theta: float = 0.0
                         ) -> tuple[np.ndarray, np.ndarray] | None:
    """(P, C): the error covariance of the forward estimate ``zhat_k`` of
    :func:`discrete_model` and its cross-covariance with the backward one
    (in forward time), or None where the linear member is not stable.

    Signal: ``x_k = Phi_tau x_(k-1) + w_k``, ``w_k`` the (n+1)-th
    derivative white of intensity ``q`` integrated over the period
    (``Q_ij = q tau^(2n-i-j+1) / ((2n-i-j+1) (n-i)! (n-j)!)``), ``y_k = x_(k,0)
    + v_k``, ``var v = 1``; ``q = k_n^2 tau``, the continuous model's ratio
    with the measurement intensity ``var v * tau`` (so that the weights
    tend to the continuous ones as tau -> 0). The error obeys
    ``eps_k = Phi eps_(k-1) + (I - Gamma c) w_k - Gamma v_k`` (plus, for
    euler and implicit, a bias on polynomials of degree >= 2, not a noise
    term): P solves the discrete Lyapunov equation
    ``P = Phi P Phi^T + (I - Gamma c) Q (I - Gamma c)^T + Gamma Gamma^T``.
    The backward pass is the same scheme in reversed time: its error is
    ``S eps`` with ``S = diag((-1)^i)``, covariance ``S P S``; the two share
    only the sample ``y_k`` itself (both read it), so
    ``C = E[eps_f eps_b^T] = Gamma Gamma^T S``."""
    phi, gam = discrete_model(scheme, gains, tau, theta)
    if not (np.all(np.isfinite(phi)) and np.max(np.abs(np.linalg.eigvals(phi))) < 1.0):
        return None
    n1 = phi.shape[0]
    n = n1 - 1
    q = float(np.asarray(gains, dtype=np.float64)[n]) ** 2 * tau
    qd = np.empty((n1, n1))
    for i in range(n1):
        for j in range(n1):
            e = 2 * n - i - j + 1
            qd[i, j] = q * tau ** e / (e * math.factorial(n - i) * math.factorial(n - j))
    c = np.zeros((1, n1))
    c[0, 0] = 1.0
    g = np.eye(n1) - gam @ c
    # solved in the states scaled by the bandwidth, sigma^-i z_i with
    # sigma = k_n^(1/(n+1)) (the states' sizes differ by its powers)
    sig = float(np.asarray(gains, dtype=np.float64)[n]) ** (1.0 / n1)
    dm = np.diag(sig ** -np.arange(n1, dtype=np.float64))
    di = np.diag(sig ** np.arange(n1, dtype=np.float64))
    p = linalg.solve_discrete_lyapunov(dm @ phi @ di,
                                       dm @ (g @ qd @ g.T + gam @ gam.T) @ dm)
    p = di @ (0.5 * (p + p.T)) @ di
    s = np.diag(signs(n1))
    return p, gam @ gam.T @ s


def _combine_covariances(pf: np.ndarray, pb: np.ndarray, cfb: np.ndarray) -> np.ndarray:
    """W_f of the best combination ``W_f F + (I - W_f) B`` of two unbiased
    estimates with error covariances pf, pb and cross-covariance
    ``cfb = E[eps_f eps_b^T]``: ``W_f = (P_b - C_bf)(P_f + P_b - C_fb - C_bf)^-1``
    (the trace of the combined covariance minimised; [FP69] for C = 0).
    Solved in the scaled coordinates ``diag(P_f)^-1/2`` (the states' scales
    differ by powers of the bandwidth)."""
    d = 1.0 / np.sqrt(np.diag(pf))
    dm, di = np.diag(d), np.diag(1.0 / d)
    sf, sb, sc = dm @ pf @ dm, dm @ pb @ dm, dm @ cfb @ dm
    w = np.linalg.solve((sf + sb - sc - sc.T).T, (sb - sc.T).T).T
    return di @ w @ dm


def fraser_potter_weights(gains, scheme: str | None = None, tau: float | None = None,
                          theta: float = 0.0) -> tuple[np.ndarray, np.ndarray] | None:
    """(W_f, W_b): the combination ``D = W_f F + W_b B`` of the forward and
    the backward estimates of the states z_0 ... z_n at t_k (B in forward
    time, ``B_i = (-1)^i R_i``), ``W_f + W_b = I``, from their error
    covariances: those of the discrete scheme ``scheme`` run at the period
    ``tau`` (:func:`discrete_covariances`), or, without them, of the
    continuous observer with these gains (:func:`continuous_covariance`:
    the limit tau -> 0, the two errors independent [FP69]). None: the
    linear member is not stable at this period (no covariance).

    ``P_b = S P_f S`` and ``C_bf = S C_fb S`` give ``W_b = S W_f S``, so
    ``W_f,ij = delta_ij / 2`` where i + j is even (set exactly: rounding
    would leave 1e-16 terms): the combination is zero phase."""
    if scheme is None or tau is None or not tau > 0:
        p = continuous_covariance(gains)
        n1 = p.shape[0]
        cfb = np.zeros((n1, n1))
    else:
        cov = discrete_covariances(scheme, gains, float(tau), theta)
        if cov is None:
            return None
        p, cfb = cov
        n1 = p.shape[0]
    s = np.diag(signs(n1))
    wf = _combine_covariances(p, s @ p @ s, cfb)
    even = (np.add.outer(np.arange(n1), np.arange(n1)) % 2) == 0
    wf[even] = 0.5 * np.eye(n1)[even]
    if not np.all(np.isfinite(wf)):
        return None
    return wf, s @ wf @ s


def nominal_period(periods) -> float | None:
    """The period the weights of a timed record are computed at: the median
    of ``periods`` (float seconds or timedelta64; the first ones of the
    record, which every chunking reads alike). None: no period."""
    p = np.asarray(periods)
    if p.size == 0:
        return None
    if p.dtype.kind == "m":
        p = p / np.timedelta64(1, "s")
    p = p.astype(np.float64)
    p = p[np.isfinite(p) & (p > 0)]
    return float(np.median(p)) if p.size else None


# ------------------------------------------------------------ adaptive kind

#: The memory of each pass's residual average, in units of the linearised
#: observer's time constant 1/k_0 (its first gain: the rate at which the
#: position error is corrected), and the exponent of the energies in the
#: pass weight rho_b^p / (rho_f^p + rho_b^p): the best of memories 0.5, 2,
#: 8 and exponents 1, 2 on the benchmark's velocity-jump problems (the
#: kind's purpose; docs/methods.md, "Offline mode", adaptive combination).
ADAPTIVE_MEMORY = 0.5
ADAPTIVE_POWER = 2.0


def residual_decay(gains, tau: float | None, memory: float | None = None) -> float:
    """The per-sample decay ``a = exp(-1/N)`` of the residual average,
    ``N = memory / (k_0 tau)`` samples (at least 1)."""
    memory = ADAPTIVE_MEMORY if memory is None else memory
    k0 = float(np.asarray(gains, dtype=np.float64)[0])
    if tau is None or not tau > 0 or not k0 > 0:
        return 0.0
    return math.exp(-1.0 / max(1.0, memory / (k0 * tau)))


def pass_residual_energy(y: np.ndarray, z0: np.ndarray, predicts: bool, decay: float,
                         carry: dict | None = None) -> tuple[np.ndarray, dict]:
    """(rho (C, m), carry): the pass's error ``e_k`` squared and averaged in
    its running direction, ``rho_k = sum_j a^(k-j) e_j^2 / sum_j a^(k-j)``
    over its accepted samples (a rejected sample, or one before the first
    accepted, adds nothing; no accepted sample yet: +inf). ``e_k`` is the
    error the scheme corrects with: ``y_k - z_0`` of the state before the
    step (the previous output, for the predicting schemes) or, for the
    implicit scheme, ``e+ = y_k - z_0+``. ``y`` and ``z0`` are the block's
    samples and position outputs in the pass's order; ``carry``: the
    previous block's (None: the default start, where e = 0). The average
    runs by ``scipy.signal.lfilter`` with its state carried, so blocks give
    the bits of one pass."""
    if predicts:
        prev = y[:, :1] if carry is None else carry["z0"]
        prior = np.concatenate([prev, z0[:, :-1]], axis=1)
    else:
        prior = z0
    with np.errstate(invalid="ignore", over="ignore"):
        r = y - prior
        ok = np.isfinite(r)
        x = np.stack([np.where(ok, r * r, 0.0), ok.astype(np.float64)])
    zi = np.zeros(x.shape[:2] + (1,)) if carry is None else carry["zi"]
    s, zf = signal.lfilter([1.0 - decay], [1.0, -decay], x, axis=-1, zi=zi)
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = np.where(s[1] > 0, s[0] / np.where(s[1] > 0, s[1], 1.0), np.inf)
    return rho, {"zi": zf, "z0": z0[:, -1:].copy()}


def adaptive_mix(base: np.ndarray, f: np.ndarray, b: np.ndarray, rho_f: np.ndarray,
                 rho_b: np.ndarray, power: float | None = None) -> np.ndarray:
    """The adaptive combination per sample, (K, ..., m): with the pass
    weight ``lam = rho_b^p / (rho_f^p + rho_b^p)`` (1/2 where the two are
    alike, or both 0 or infinite),

        D = (2 - 2 lam) D_c + (2 lam - 1) F     (lam >= 1/2)
        D = 2 lam D_c + (1 - 2 lam) B           (lam <  1/2),

    ``D_c`` the constant combination ``base``, F and B the passes at t_k.
    A convex combination of estimates exact on polynomials is exact on them;
    the time-reversed record swaps F and S B, rho_f and rho_b, lam and
    1 - lam, so the construction is symmetric in the two directions."""
    power = ADAPTIVE_POWER if power is None else power
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        pf, pb = rho_f ** power, rho_b ** power
        lam = pb / (pf + pb)
    lam = np.where(np.isfinite(lam), lam, 0.5)
    hi = lam >= 0.5
    u = np.where(hi, 2.0 * lam - 1.0, 1.0 - 2.0 * lam)
    other = np.where(hi, f, b)
    return (1.0 - u) * base + u * other
