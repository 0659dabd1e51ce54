"""CRAFT simulator against physics: geometry round trip, exact rates,
equilibrium at rest, power balance, tension limits and the encoder."""

import numpy as np
import pytest
import scipy.optimize

from homodiff.sim import craft as C

# central differences at h = 1e-4 s on motions of a few tenths of a hertz:
# truncation h^2 |x'''| / 6 ~ 1e-9, rounding 1e-16 / 1e-4; margin x100
FD_TOL = 1e-6
# [M] §2.1: the winches' cable speed limit, 6000 rpm / 8 on a 75 mm drum.
CABLE_SPEED_LIMIT = 5.9          # m/s
# The cable speed is the exact rate l' = u.d' of the trajectory: the central
# difference of the lengths at h = 1 ms may differ from it by its truncation
# h^2 max|l(3)| / 6; max|l(3)| is bounded by the differences of the exact l''
# over one step, times 2 (the jerk of the quintic motions jumps at their ends).
FD_JERK_MARGIN = 2.0
# Over one 1 ms step the motor speed changes by |q''| h, ~1e-6 of |q'| at the
# stop: the position step stays below max |q'| h up to that.
STEP_SPEED_SLACK = 1e-4
# Poses and lengths computed twice by the same float formulas in another
# grouping: a few ulps of metres.
POSE_ATOL = 1e-12


def shifted(t0):
    """The default trajectory seen from t0 on (moving from the start)."""
    return lambda t: C.default_trajectory(np.asarray(t) + t0)


@pytest.fixture(scope="module")
def fine():
    p = C.CraftParameters(h=1e-4)
    return C.simulate(1.0, params=p, trajectory=shifted(14.0), seed=0)


@pytest.fixture(scope="module")
def default_run():
    return C.simulate(70.0, seed=0)


@pytest.fixture(scope="module")
def lengths_of_trajectory(default_run):
    """Cable lengths of the default trajectory by the inverse geometry alone
    (no simulator), at the run's sample times."""
    pose, _, _ = C.default_trajectory(default_run.t)
    A, b = C.default_layout()
    return C.inverse_geometry(pose[:, :3], pose[:, 3:], A, b)


def central(y, h):
    return (y[2:] - y[:-2]) / (2 * h)


def test_inverse_geometry_round_trip_through_forward_model():
    A, b = C.default_layout()
    rng = np.random.default_rng(0)
    for _ in range(5):
        pos = np.array([2.0, 1.75, 1.2]) + rng.uniform(-0.5, 0.5, 3)
        rpy = rng.uniform(-0.1, 0.1, 3)
        L = C.inverse_geometry(pos, rpy, A, b)
        p2, r2 = C.forward_geometry(L, pos + 0.05, rpy + 0.02, A, b)
        # Gauss-Newton converges to machine precision; 1e-9 m / rad margin
        np.testing.assert_allclose(p2, pos, atol=1e-9)
        np.testing.assert_allclose(r2, rpy, atol=1e-9)
        # and the lengths are the distances exit point - anchor
        R = C.rotation(rpy)
        np.testing.assert_allclose(L, np.linalg.norm(A - pos - b @ R.T, axis=1), rtol=1e-14)


def test_exact_rates_match_finite_differences(fine):
    h = fine.params.h
    for x, dx in ((fine.lengths, fine.length_rates), (fine.length_rates, fine.length_accels),
                  (fine.pose[:, :3], fine.twist[:, :3]), (fine.twist[:, :3], fine.accel[:, :3])):
        scale = max(1.0, np.abs(dx).max())
        assert np.max(np.abs(central(x, h) - dx[1:-1])) < FD_TOL * scale
    m = fine.motors
    np.testing.assert_allclose(m.velocity, fine.length_rates.T / fine.params.drum_radius)
    assert np.max(np.abs(central(m.position.T, h) - m.velocity.T[1:-1])) < FD_TOL * np.abs(m.velocity).max()


def test_angular_velocity_and_acceleration_match_rotation_history(fine):
    h = fine.params.h
    R = C.rotation(fine.pose[:, 3:])
    dR = (R[2:] - R[:-2]) / (2 * h)
    Wx = dR @ np.swapaxes(R[1:-1], 1, 2)                 # = [w]x
    w = np.stack([Wx[:, 2, 1], Wx[:, 0, 2], Wx[:, 1, 0]], 1)
    assert np.max(np.abs(w - fine.twist[1:-1, 3:])) < FD_TOL
    assert np.max(np.abs(central(fine.twist[:, 3:], h) - fine.accel[1:-1, 3:])) < FD_TOL
    # cable-length rates are -W^T twist (kinematic dual of the wrench matrix)
    d, L, u, rb = C._geometry(fine.pose[:, :3], R, *C.default_layout())
    W = C.wrench_matrix(u, rb)
    np.testing.assert_allclose(fine.length_rates, -np.einsum("nij,ni->nj", W, fine.twist), atol=1e-12)


def test_power_balance_of_the_dynamic_model(fine):
    """d/dt (kinetic + potential energy) = power of the cables = -tau . l'."""
    p = fine.params
    R = C.rotation(fine.pose[:, 3:])
    Ipp, ms = C.spatial_inertia(R, p)
    kin = 0.5 * np.einsum("ni,nij,nj->n", fine.twist, Ipp, fine.twist)
    pot = p.mass * C.G * fine.pose[:, 2] + C.G * ms[:, 2]
    dE = central(kin + pot, p.h)
    cable_power = -np.sum(fine.tensions * fine.length_rates, 1)[1:-1]
    assert np.all(fine.feasible)
    scale = np.abs(cable_power).max()
    assert scale > 1e-2                                 # the platform really moves
    assert np.max(np.abs(dE - cable_power)) < 1e-5 * max(1.0, scale)


def test_equilibrium_at_rest_and_tension_limits(default_run):
    r = default_run
    p = r.params
    rest = r.t < 1.9                                     # before the motion starts
    assert np.all(r.twist[rest] == 0) and np.all(r.accel[rest] == 0)
    R = C.rotation(r.pose[rest, 3:])
    d, L, u, rb = C._geometry(r.pose[rest, :3], R, *C.default_layout())
    W = C.wrench_matrix(u, rb)
    wt = np.einsum("nij,nj->ni", W, r.tensions[rest])
    g = np.array([0, 0, p.mass * C.G])
    np.testing.assert_allclose(wt[:, :3], np.broadcast_to(g, wt[:, :3].shape), atol=1e-9)
    # moment of the cables balances the weight's moment about the centre
    _, ms = C.spatial_inertia(R, p)
    np.testing.assert_allclose(wt[:, 3:], -np.cross(ms, [0, 0, -C.G]), atol=1e-9)
    assert np.all(r.feasible)
    assert np.nanmin(r.tensions) >= p.t_min - 1e-9 and np.nanmax(r.tensions) <= p.t_max + 1e-9
    assert r.summary()["max_cable_speed"] < CABLE_SPEED_LIMIT


def test_max_cable_speed_is_that_of_the_trajectory(default_run, lengths_of_trajectory):
    """The reported cable speed against central differences of the lengths
    the inverse geometry gives (no rates of the simulator), away from the
    abrupt stop at 60 s."""
    r = default_run
    h = r.params.h
    fd = central(lengths_of_trajectory, h)
    smooth = np.abs(r.t[1:-1] - 60.0) > 1.5 * h
    jerk = np.max(np.abs(np.diff(r.length_accels, axis=0))) / h
    tol = FD_JERK_MARGIN * h * h * jerk / 6
    assert tol < 1e-6                                   # the check is tight: m/s
    assert np.max(np.abs(fd[smooth] - r.length_rates[1:-1][smooth])) < tol
    assert r.summary()["max_cable_speed"] == pytest.approx(np.max(np.abs(fd[smooth])), abs=tol)
    assert r.summary()["max_cable_speed"] == np.max(np.abs(r.length_rates))


def test_default_scenario_stops_at_60s_with_a_velocity_jump(default_run, lengths_of_trajectory):
    r = default_run
    m = r.motors
    h = r.params.h
    assert m.position.shape == (8, 70001) and r.events == (60.0,)
    k = np.searchsorted(m.t, 60.0)
    assert np.all(m.velocity[:, k:] == 0)
    # moving just before: the exact cable rate of the pass
    np.testing.assert_array_equal(m.velocity[:, k - 1], r.length_rates[k - 1] / r.params.drum_radius)
    assert np.all(np.abs(m.velocity[:, k - 1]) > 0)
    # position continuous: no step larger than the speed allows
    steps = np.abs(np.diff(m.position[:, k - 2:k + 2], axis=1))
    assert np.all(steps <= np.abs(m.velocity[:, k - 2:k + 1]).max() * h * (1 + STEP_SPEED_SLACK))
    # the constant-speed pass ends exactly at the scenario's last pose (its
    # path speed integrates to the whole path), and stays there
    after = r.t >= 60.0
    np.testing.assert_allclose(r.pose[after], np.broadcast_to(C._POSES[3], r.pose[after].shape),
                               atol=POSE_ATOL, rtol=0)
    # the platform crosses the seeds' 29-31 s window at constant speed, along the path
    w = (r.t >= 29.0) & (r.t <= 31.0)
    lin = r.twist[w, :3]          # (the angular velocity of constant Euler rates varies)
    assert np.ptp(lin, axis=0).max() == 0 and np.abs(lin).max() > 0
    path = np.subtract(C._POSES[3], C._POSES[2])[:3]
    np.testing.assert_allclose(np.cross(lin[0], path), 0.0, atol=POSE_ATOL)
    # every motor turns by what its cable length spans (suspended crossed layout)
    np.testing.assert_allclose(np.ptp(m.position, axis=1),
                               np.ptp(lengths_of_trajectory, axis=0) / r.params.drum_radius,
                               rtol=POSE_ATOL)
    assert np.all(np.ptp(m.position, axis=1) > 0)


def test_encoder_model(default_run):
    p = default_run.params
    m = default_run.motors
    step = 2 * np.pi / (p.counts_per_rev * p.gear_ratio)
    counts = m.measured / step
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    # quantisation (step/2) + R/D jitter (6 sigma over 560 000 samples)
    assert np.max(np.abs(m.measured - m.position)) <= step * (0.5 + 6 * p.jitter_counts)
    again = C.simulate(3.0, seed=0).motors.measured
    np.testing.assert_array_equal(again, C.simulate(3.0, seed=0).motors.measured)
    assert not np.array_equal(C.simulate(3.0, seed=1).motors.measured, again)


def test_tension_distribution_is_the_constrained_optimum():
    rng = np.random.default_rng(3)
    A, b = C.default_layout()
    t_min, t_max, t_ref = 5.0, 150.0, 6.0
    for k in range(6):
        pos = np.array([2.0, 1.75, 1.2]) + rng.uniform(-0.8, 0.8, 3)
        rpy = rng.uniform(-0.1, 0.1, 3)
        R = C.rotation(rpy)
        d, L, u, rb = C._geometry(pos, R, A, b)
        W = C.wrench_matrix(u, rb)
        w = np.r_[0, 0, 5 * C.G * rng.uniform(1, 6), rng.normal(0, 2, 3)]
        tau, ok = C.distribute_tensions(W[None], w[None], t_min, t_max, t_ref)
        ref = scipy.optimize.minimize(
            lambda x: np.sum((x - t_ref) ** 2), np.full(8, 40.0), jac=lambda x: 2 * (x - t_ref),
            method="SLSQP", bounds=[(t_min, t_max)] * 8,
            constraints=[{"type": "eq", "fun": lambda x: W @ x - w, "jac": lambda x: W}],
            options={"ftol": 1e-14, "maxiter": 500})
        assert ok[0] == ref.success
        if ok[0]:
            np.testing.assert_allclose(W @ tau[0], w, atol=1e-8)
            assert np.all(tau[0] >= t_min - 1e-9) and np.all(tau[0] <= t_max + 1e-9)
            # SLSQP is accurate to ~1e-6 N here
            np.testing.assert_allclose(tau[0], ref.x, atol=1e-4)


def test_pose_that_cannot_be_held_is_reported():
    heavy = C.CraftParameters(mass=60.0)            # 589 N on eight 150 N cables, badly spread
    r = C.simulate(8.0, params=heavy)
    assert 0 < r.summary()["infeasible_samples"] < r.t.size
    assert np.all(np.isnan(r.tensions[~r.feasible]))
    assert r.infeasible_times.size == r.summary()["infeasible_samples"]
    assert np.nanmax(r.tensions) <= 150.0 + 1e-9


@pytest.mark.parametrize("kw, name", [
    (dict(mass=-1.0), "mass"), (dict(t_min=30.0), "t_min"), (dict(h=0.0), "h"),
    (dict(counts_per_rev=0), "counts_per_rev"), (dict(jitter_counts=-1.0), "jitter_counts"),
])
def test_bad_parameters_are_named(kw, name):
    with pytest.raises(ValueError, match=name):
        C.CraftParameters(**kw)


def test_bad_simulate_arguments_are_named():
    with pytest.raises(ValueError, match="duration"):
        C.simulate(0.0)
    with pytest.raises(ValueError, match="tension_every"):
        C.simulate(1.0, tension_every=0)
    with pytest.raises(ValueError, match="trajectory"):
        C.simulate(1.0, trajectory=lambda t: (np.zeros((3, 6)),) * 3)
