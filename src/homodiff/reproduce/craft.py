"""``homodiff reproduce craft``: the CRAFT experiments of [S] and [M] on the
simulated robot (homodiff.sim.craft).

- [S] Table (sigma of the angular velocity over a common window, BD,
  SIHD-1, SIHD-2) for the eight motors, and its acceleration counterpart of
  [M] Table 1 (BD of BD, cascaded SIHD-2);
- [M] Figs. 4-5 (angle, velocity, acceleration of the eight motors by
  SIHD-2), Fig. 6 (motor 4, SIHD-2 against Diop et al.'s centred polynomial
  fit), Fig. 7 (SIHD-2 against the backward difference);
- the transient at the abrupt stop (60 s) for SIHD-1 and SIHD-2, and the
  tensions of the simulated cables.

Gains: [S] eq. 16, lambda1 = 2e4, lambda2 = 1e4, alpha = 0.81, theta = 0.9,
mu = 1, h = 1 ms. [M] eq. 31-32 (Diop's window, the cascade's second-stage
gains) were lost in the seed's text extraction: both stages use [S] eq. 16,
and Diop's fit is chosen below.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from . import common as C

__all__ = ["GAINS", "SEED_TABLE", "run", "add_arguments", "main", "format_text"]

GAINS = dict(lambda1=2e4, lambda2=1e4, alpha=0.81, theta=0.9, mu=1.0)   # [S] eq. 16
SEED_TABLE = {"motor": 4, "bd": 0.032, "sihd1": 0.017, "sihd2": 0.017}  # [S], rad/s
WINDOW = (29.0, 31.0)               # [M] §5.5 common window
STOP = 60.0                         # [M] §5.5 velocity discontinuity
# Diop et al. centred (offline) fit: 0.2 s of data (w = 200 intervals at
# 1 ms), degree 2 -- chosen: [M] eq. 31 is lost; long enough to smooth the
# encoder steps, short against the motions (several seconds).
DIOP = dict(window=200, degree=2)
DURATION, DURATION_SHORT = 70.0, 32.0
# Settled: |velocity error| below this for good (3x SIHD-2's noise sigma in
# the simulation, ~0.007 rad/s; the seed's BD sigma is 0.032).
SETTLE_TOL = 0.02
# ... the error's RMS over this span (s), at 1 ms: 100 samples.
SETTLE_RMS_SPAN = 0.1
# After the stop: a transient is measured over this long.
TRANSIENT_SPAN = 3.0
# [S]: sigma(SIHD)/sigma(BD) = 0.017/0.032 = 0.53 ("about halving").
SEED_RATIO = SEED_TABLE["sihd2"] / SEED_TABLE["bd"]
# Uniform over the motors ([S] "almost uniform"): coefficient of variation of
# the per-motor sigma below this.
UNIFORM_CV = 0.2


def _settle_time(err: np.ndarray, t: np.ndarray, t0: float, tol: float) -> np.ndarray:
    """Per channel: time after t0 from which the RMS of err over a sliding
    SETTLE_RMS_SPAN window stays below tol (NaN if never within the record;
    the RMS, not |err|, so that noise peaks do not count as transient)."""
    try:
        import scipy.ndimage
    except ImportError:  # the [sim] extra
        from .._dsp import sim_extra_missing
        raise sim_extra_missing("homodiff reproduce craft") from None
    k0 = int(np.searchsorted(t, t0))
    w = max(1, int(round(SETTLE_RMS_SPAN / (t[1] - t[0]))))
    ms = scipy.ndimage.uniform_filter1d(np.nan_to_num(err[:, k0:], nan=np.inf) ** 2, w, axis=1,
                                        origin=-(w // 2))      # window [k, k + w)
    bad = ~(np.sqrt(ms) < tol)
    out = np.full(err.shape[0], np.nan)
    for c in range(err.shape[0]):
        idx = np.flatnonzero(bad[c])
        if idx.size == 0:
            out[c] = 0.0
        elif idx[-1] < bad.shape[1] - 1:
            out[c] = t[k0 + idx[-1] + 1] - t0
    return out


def run(*, seed: int = 0, out: str = "reproduce-craft", short: bool = False,
        progress: bool = True) -> dict:
    """Simulates the robot, differentiates the eight motor angles, writes the
    tables (``craft.json``, ``craft.txt``) and figures (PNG) in ``out``;
    returns the tables as a JSON-serialisable dict."""
    import homodiff
    from homodiff import metrics as M
    from homodiff import reference as R
    from ..sim import craft as sim
    seed = C.check_seed(seed)
    outp = C.prepare_out(out)
    t_start = time.perf_counter()
    bar = C.Progress(["simulate", "BD", "SIHD-1", "SIHD-2", "cascade", "Diop", "tables",
                      "figures"], "reproduce craft", progress)
    try:
        duration = DURATION_SHORT if short else DURATION
        rec = sim.simulate(duration, seed=seed, tension_every=10 if short else 1)
        bar.step("simulate")
        m = rec.motors
        y, h, t = m.measured, m.h, m.t
        bd = R.backward_difference(y, h)
        bd2 = R.backward_difference(bd, h)
        bar.step("BD")
        s1 = homodiff.differentiate(y, h, method="sihd1", **GAINS)
        bar.step("SIHD-1")
        s2 = homodiff.differentiate(y, h, method="sihd2", **GAINS)
        bar.step("SIHD-2")
        c2 = homodiff.cascade(y, h, stages=[dict(method="sihd2", **GAINS)] * 2)
        bar.step("cascade")
        dv = R.diop_derivative(y, h, order=1, align=True, **DIOP)
        da = R.diop_derivative(y, h, order=2, align=True, **DIOP)
        bar.step("Diop")

        vel = {"bd": bd, "sihd1": s1.velocity, "sihd2": s2.velocity, "diop": dv}
        acc = {"bd": bd2, "sihd2_cascade": c2.acceleration, "diop": da}
        sigma_v = {k: M.noise_std(v, t=t, window=WINDOW, nan_policy="omit") for k, v in vel.items()}
        sigma_a = {k: M.noise_std(v, t=t, window=WINDOW, nan_policy="omit") for k, v in acc.items()}
        err_v = {k: M.noise_std(v - m.velocity, t=t, window=WINDOW, nan_policy="omit")
                 for k, v in vel.items()}
        err_a = {k: M.noise_std(v - m.acceleration, t=t, window=WINDOW, nan_policy="omit")
                 for k, v in acc.items()}
        true_sigma_v = M.noise_std(m.velocity, t=t, window=WINDOW)
        motors = [f"motor {i + 1}" for i in range(8)]
        table = {
            "sigma_velocity": {k: v.tolist() for k, v in sigma_v.items()},
            "sigma_acceleration": {k: v.tolist() for k, v in sigma_a.items()},
            "sigma_velocity_error": {k: v.tolist() for k, v in err_v.items()},
            "sigma_acceleration_error": {k: v.tolist() for k, v in err_a.items()},
            "sigma_true_velocity": true_sigma_v.tolist(),
        }
        # transients: start of motion 1 (2-5 s) and the abrupt stop (60-63 s)
        trans = {}
        spans = {"start": (2.0, 2.0 + TRANSIENT_SPAN)}
        if t[-1] >= STOP + TRANSIENT_SPAN:
            spans["stop"] = (STOP, STOP + TRANSIENT_SPAN)
        for name, (a, b) in spans.items():
            trans[name] = {}
            for k in ("sihd1", "sihd2", "bd", "diop"):
                trans[name][f"rms_{k}"] = M.rmse(vel[k], m.velocity, t=t, window=(a, b),
                                                 nan_policy="omit").tolist()
                trans[name][f"max_{k}"] = M.max_error(vel[k], m.velocity, t=t, window=(a, b),
                                                      nan_policy="omit").tolist()
        if "stop" in spans:
            for k in ("sihd1", "sihd2"):
                trans["stop"][f"settle_{k}"] = _settle_time(vel[k] - m.velocity, t, STOP,
                                                            SETTLE_TOL).tolist()
            trans["stop"]["settle_acc_sihd2_cascade"] = _settle_time(
                c2.acceleration - m.acceleration, t, STOP, 10 * float(np.median(err_a["sihd2_cascade"]))
            ).tolist()
        ok = np.isfinite(dv) & np.isfinite(da)
        diop_cmp = {
            "rms_velocity_sihd2_minus_diop": np.sqrt(np.nanmean(np.where(ok, s2.velocity - dv, np.nan) ** 2, 1)).tolist(),
            "rms_acceleration_cascade_minus_diop": np.sqrt(np.nanmean(np.where(ok, c2.acceleration - da, np.nan) ** 2, 1)).tolist(),
            "velocity_range": np.ptp(m.velocity, 1).tolist(),
        }
        if "stop" in spans:
            # overshoot: how far the estimate swings past the new velocity (0)
            # to the opposite sign of the velocity before the stop, within 1 s
            k = int(np.searchsorted(t, STOP))
            before = np.sign(m.velocity[:, k - 1:k])
            after = slice(k, int(np.searchsorted(t, STOP + 1.0)))
            for name, v in (("diop", dv), ("sihd2", s2.velocity), ("sihd1", s1.velocity)):
                diop_cmp[f"overshoot_{name}_at_stop"] = np.maximum(
                    np.nanmax(-before * v[:, after], 1), 0.0).tolist()
            diop_cmp["velocity_jump_at_stop"] = np.abs(m.velocity[:, k - 1]).tolist()
        diag = {"share_sd_sihd1": np.ravel(s1.diagnostics.share_sd).tolist(),
                "share_sd_sihd2": np.ravel(s2.diagnostics.share_sd).tolist(),
                "share_sd2_sihd2": np.ravel(s2.diagnostics.share_sd2).tolist(),
                "share_sd_cascade": np.asarray(c2.diagnostics.share_sd).tolist()}
        claims = _claims(table, trans, diop_cmp)
        bar.step("tables")
        files: list = []
        _figures(outp, rec, vel, acc, s2, c2, files, short)
        bar.step("figures")
    finally:
        bar.close()
    result = {
        "experiment": "craft", "seed": seed, "short": bool(short),
        "gains": GAINS, "diop": DIOP, "window": list(WINDOW), "motors": motors,
        "simulation": rec.summary(),
        "seed_table": SEED_TABLE,
        "table": table, "transients": trans, "diop_comparison": diop_cmp,
        "diagnostics": diag, "claims": claims,
        "seconds": time.perf_counter() - t_start,
    }
    C.write_json(outp / "craft.json", result, files)
    txt = outp / "craft.txt"
    txt.write_text(format_text(C.to_jsonable(result)) + "\n")
    files.append(str(txt))
    result["files"] = files
    return C.to_jsonable(result)


def _claims(table, trans, diop_cmp) -> dict:
    sv = {k: np.asarray(v) for k, v in table["sigma_velocity"].items()}
    out = {
        "ratio_sihd1_bd": (sv["sihd1"] / sv["bd"]).tolist(),
        "ratio_sihd2_bd": (sv["sihd2"] / sv["bd"]).tolist(),
        "seed_ratio": SEED_RATIO,
    }
    out["sihd_less_noisy_than_bd"] = bool(np.all(sv["sihd1"] < sv["bd"]) and np.all(sv["sihd2"] < sv["bd"]))
    r2 = float(np.mean(out["ratio_sihd2_bd"]))
    # "about halving": within a factor 1.5 of the seed's 0.53
    out["about_halving"] = bool(SEED_RATIO / 1.5 <= r2 <= SEED_RATIO * 1.5)
    se = {k: np.asarray(v) for k, v in table["sigma_velocity_error"].items()}
    cv = {k: float(np.std(v) / np.mean(v)) for k, v in se.items() if k != "diop"}
    out["cv_over_motors"] = cv
    out["uniform_over_motors"] = bool(all(v < UNIFORM_CV for v in cv.values()))
    for name in trans:
        out[f"sihd2_transient_better_{name}"] = bool(
            np.all(np.asarray(trans[name]["rms_sihd2"]) < np.asarray(trans[name]["rms_sihd1"])))
    if "overshoot_diop_at_stop" in diop_cmp:
        out["diop_overshoots_more_than_sihd2_at_stop"] = bool(
            np.all(np.asarray(diop_cmp["overshoot_diop_at_stop"]) > np.asarray(diop_cmp["overshoot_sihd2_at_stop"])))
    out["sihd2_coherent_with_diop"] = bool(np.all(
        np.asarray(diop_cmp["rms_velocity_sihd2_minus_diop"]) < 0.05 * np.asarray(diop_cmp["velocity_range"])))
    return out


def _figures(outp, rec, vel, acc, s2, c2, files, short=False):
    m = rec.motors
    t = m.t
    for num, rng in ((4, range(0, 4)), (5, range(4, 8))):
        fig, ax = C.new_figure(3, 1, width=10, height=8, sharex=True)
        for i in rng:
            ax[0, 0].plot(t, m.measured[i], lw=0.8, label=f"q{i + 1}")
            ax[1, 0].plot(t, s2.velocity[i], lw=0.7, label=f"motor {i + 1}")
            ax[2, 0].plot(t, c2.acceleration[i], lw=0.7, label=f"motor {i + 1}")
        ax[0, 0].set(ylabel="angle [rad]", title=f"motors {rng.start + 1}-{rng.stop}: recorded angles, "
                     "SIHD-2 velocity, cascaded SIHD-2 acceleration")
        ax[1, 0].set(ylabel="velocity [rad/s]")
        ax[2, 0].set(ylabel="acceleration [rad/s^2]", xlabel="t [s]")
        for i in rng:
            ax[2, 0].plot(t, m.acceleration[i], "k", lw=0.5)
        ax[2, 0].plot([], [], "k", lw=0.5, label="truth")
        lim = max(float(np.max(np.abs(m.acceleration[list(rng)]))),
                  float(np.nanpercentile(np.abs(c2.acceleration[list(rng)]), 99.5)))
        ax[2, 0].set_ylim(-1.1 * lim, 1.1 * lim)
        for a in ax[:, 0]:
            a.legend(loc="upper right", fontsize=7, ncol=4)
        C.save_figure(fig, outp, f"fig{num}_motors_{rng.start + 1}-{rng.stop}.png", files, short=short)
    # Fig. 6: motor 4, SIHD-2 against Diop (and the truth)
    i = 3
    fig, ax = C.new_figure(3, 1, width=10, height=8, sharex=True)
    ax[0, 0].plot(t, m.measured[i], lw=0.8, label="q4 recorded")
    ax[0, 0].plot(t, s2.position[i], "--", lw=0.8, label="SIHD-2 z1")
    ax[1, 0].plot(t, vel["sihd2"][i], lw=0.7, label="SIHD-2")
    ax[1, 0].plot(t, vel["diop"][i], lw=0.8, label="Diop et al. (centred)")
    ax[1, 0].plot(t, m.velocity[i], "k", lw=0.6, label="truth")
    ax[2, 0].plot(t, acc["sihd2_cascade"][i], lw=0.7, label="SIHD-2 cascade")
    ax[2, 0].plot(t, acc["diop"][i], lw=0.8, label="Diop et al. (centred)")
    ax[2, 0].plot(t, m.acceleration[i], "k", lw=0.6, label="truth")
    lim = max(float(np.max(np.abs(m.acceleration[i]))),
              float(np.nanpercentile(np.abs(acc["sihd2_cascade"][i]), 99.5)))
    ax[2, 0].set_ylim(-1.1 * lim, 1.1 * lim)
    for a in ax[:, 0]:
        for x in WINDOW:
            a.axvline(x, color="k", ls="--", lw=0.6)
        a.legend(loc="upper right", fontsize=7)
    ax[0, 0].set(ylabel="angle [rad]", title="motor 4: SIHD-2 and Diop et al. (dashed: 29-31 s window)")
    ax[1, 0].set(ylabel="velocity [rad/s]")
    ax[2, 0].set(ylabel="acceleration [rad/s^2]", xlabel="t [s]")
    C.save_figure(fig, outp, "fig6_motor4_diop.png", files, short=short)
    # Fig. 7: motor 1, SIHD-2 against the backward difference
    i = 0
    fig, ax = C.new_figure(2, 1, width=10, height=6, sharex=True)
    ax[0, 0].plot(t, m.measured[i], lw=0.8)
    ax[0, 0].set(ylabel="q1 [rad]", title="motor 1: backward difference and SIHD-2")
    ax[1, 0].plot(t, vel["bd"][i], lw=0.5, label="backward difference")
    ax[1, 0].plot(t, vel["sihd2"][i], lw=0.7, label="SIHD-2")
    ax[1, 0].set(ylabel="velocity [rad/s]", xlabel="t [s]")
    ax[1, 0].legend(loc="upper right", fontsize=8)
    C.save_figure(fig, outp, "fig7_motor1_bd.png", files, short=short)
    # transient at the stop (or, in a short run, at the first start)
    t0 = STOP if t[-1] > STOP + 1 else 2.0
    sel = (t > t0 - 1.0) & (t < t0 + 4.0)
    fig, ax = C.new_figure(1, 2, width=11, height=3.8)
    for j, i in enumerate((0, 3)):
        ax[0, j].plot(t[sel], vel["sihd1"][i, sel], lw=0.8, label="SIHD-1")
        ax[0, j].plot(t[sel], vel["sihd2"][i, sel], lw=0.8, label="SIHD-2")
        ax[0, j].plot(t[sel], m.velocity[i, sel], "k", lw=0.6, label="truth")
        ax[0, j].set(title=f"motor {i + 1}, transient at {t0:g} s", xlabel="t [s]", ylabel="rad/s")
        ax[0, j].legend(loc="upper right", fontsize=8)
    C.save_figure(fig, outp, "fig_transient_sihd1_sihd2.png", files, short=short)
    # cable tensions of the simulation
    fig, ax = C.new_figure(1, 1, width=10, height=3.5)
    ax[0, 0].plot(rec.t, rec.tensions, lw=0.7)
    ax[0, 0].axhline(rec.params.t_min, color="k", ls="--", lw=0.6)
    ax[0, 0].set(title=f"cable tensions (limits [{rec.params.t_min:g}, {rec.params.t_max:g}] N)",
                 xlabel="t [s]", ylabel="N")
    C.save_figure(fig, outp, "fig_tensions.png", files, short=short)


def format_text(result: dict) -> str:
    """The tables as plain text (what ``homodiff reproduce craft`` prints)."""
    tab = result["table"]
    lines = [f"homodiff reproduce craft (seed {result['seed']}{', short' if result['short'] else ''}); "
             f"gains {result['gains']}; window {result['window']} s"]
    rows = []
    for i, name in enumerate(result["motors"]):
        rows.append([name, tab["sigma_velocity"]["bd"][i], tab["sigma_velocity"]["sihd1"][i],
                     tab["sigma_velocity"]["sihd2"][i], tab["sigma_velocity_error"]["bd"][i],
                     tab["sigma_velocity_error"]["sihd1"][i], tab["sigma_velocity_error"]["sihd2"][i],
                     tab["sigma_true_velocity"][i]])
    s = result["seed_table"]
    rows.append([f"seed, motor {s['motor']}", s["bd"], s["sihd1"], s["sihd2"], None, None, None, None])
    lines.append("\nAngular velocity, sigma over the window [rad/s] (as [S]: sigma of the estimate; "
                 "err: sigma of estimate - truth; true: sigma of the true velocity)")
    lines.append(C.format_table(rows, ["", "BD", "SIHD-1", "SIHD-2", "err BD", "err SIHD-1",
                                       "err SIHD-2", "true"]))
    rows = [[name, tab["sigma_acceleration"]["bd"][i], tab["sigma_acceleration"]["sihd2_cascade"][i],
             tab["sigma_acceleration_error"]["bd"][i], tab["sigma_acceleration_error"]["sihd2_cascade"][i]]
            for i, name in enumerate(result["motors"])]
    lines.append("\nAngular acceleration, sigma over the window [rad/s^2] ([M] Table 1's measure)")
    lines.append(C.format_table(rows, ["", "BD of BD", "SIHD-2 cascade", "err BD", "err SIHD-2"]))
    tr = result["transients"]
    for name, d in tr.items():
        rows = [[mname, d["rms_sihd1"][i], d["rms_sihd2"][i], d["max_sihd1"][i], d["max_sihd2"][i],
                 d.get("settle_sihd1", [None] * 8)[i], d.get("settle_sihd2", [None] * 8)[i]]
                for i, mname in enumerate(result["motors"])]
        lines.append(f"\nTransient ({name}): velocity error over {TRANSIENT_SPAN:g} s [rad/s]; settle = "
                     f"time until the {SETTLE_RMS_SPAN:g} s RMS error < {SETTLE_TOL} for good [s]")
        lines.append(C.format_table(rows, ["", "rms SIHD-1", "rms SIHD-2", "max SIHD-1", "max SIHD-2",
                                           "settle SIHD-1", "settle SIHD-2"]))
    c = result["claims"]
    lines.append("\nClaims of [S]/[M]:")
    lines.append(f"  SIHD less noisy than BD: {C._fmt(c['sihd_less_noisy_than_bd'])}; "
                 f"sigma SIHD-2 / BD = {np.mean(c['ratio_sihd2_bd']):.2f}, SIHD-1 / BD = "
                 f"{np.mean(c['ratio_sihd1_bd']):.2f} (seed {c['seed_ratio']:.2f}); 'about halving' "
                 f"(within x1.5 of the seed): {C._fmt(c['about_halving'])}")
    lines.append(f"  uniform over the motors (CV of the error sigma < {UNIFORM_CV}): "
                 f"{C._fmt(c['uniform_over_motors'])} ({', '.join(f'{k} {v:.2f}' for k, v in c['cv_over_motors'].items())})")
    for k in ("start", "stop"):
        if f"sihd2_transient_better_{k}" in c:
            lines.append(f"  SIHD-2 transient better than SIHD-1 ({k}): "
                         f"{C._fmt(c[f'sihd2_transient_better_{k}'])}")
    if "diop_overshoots_more_than_sihd2_at_stop" in c:
        dc = result["diop_comparison"]
        lines.append(f"  Diop overshoots at the stop more than SIHD-2: "
                     f"{C._fmt(c['diop_overshoots_more_than_sihd2_at_stop'])} (motor 4: Diop "
                     f"{dc['overshoot_diop_at_stop'][3]:.3g}, SIHD-2 {dc['overshoot_sihd2_at_stop'][3]:.3g}, "
                     f"SIHD-1 {dc['overshoot_sihd1_at_stop'][3]:.3g} rad/s, jump "
                     f"{dc['velocity_jump_at_stop'][3]:.3g} rad/s)")
    lines.append(f"  SIHD-2 coherent with Diop (rms difference < 5 % of the velocity range): "
                 f"{C._fmt(c['sihd2_coherent_with_diop'])}")
    d = result["diagnostics"]
    lines.append(f"  share of steps in SD: SIHD-1 {min(d['share_sd_sihd1']):.3f}, SIHD-2 "
                 f"{min(d['share_sd_sihd2']):.3f} (min over motors; no lock-up if ~1)")
    sm = result["simulation"]
    lines.append(f"\nsimulation: {sm['samples']} samples, tensions in [{C._fmt(sm['tension_min'])}, "
                 f"{C._fmt(sm['tension_max'])}] N, infeasible samples {sm['infeasible_samples']}, "
                 f"max cable speed {sm['max_cable_speed']:.3f} m/s")
    if "files" in result:
        lines.append(f"files: {', '.join(result['files'])}")
    return "\n".join(lines)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    C.add_common_arguments(parser, default_out="reproduce-craft", short_help="a short run (32 s, no stop)")


def main(args: argparse.Namespace) -> int:
    return C.run_and_print(run, format_text, args)
