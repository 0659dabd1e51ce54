"""``homodiff demo``: a built-in recording, a comparison table, CSV and PNG."""

from __future__ import annotations

import json
import os
import time as _time

import numpy as np

from ._base import EXIT_OK, UsageError, api, nan_to_none, table
from ._params import CRAFT_DEFAULTS, fmt_params, method_params
from ._pipeline import diag_list, open_output, save_figure


def add_arguments(p):
    p.add_argument("--out", "-o", default="homodiff-demo", metavar="DIR",
                   help="output folder (default ./homodiff-demo)")
    p.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    p.add_argument("--no-plot", action="store_true", help="skip the PNG")
    p.add_argument("--json", action="store_true", help="print the table as JSON")


# Demo recording: CRAFT simulator, motor 4 (the motor of [S]/[M] Table 1),
# long enough to hold the start, the motion and a stop, short enough for seconds.
DEMO_DURATION_S = 12.0
DEMO_MOTOR = 3
DEMO_SKIP_S = 0.5  # start-up transient left out of the metrics
# The acceleration panel spans the exact acceleration's range widened by
# this share of it on each side: the estimates' errors show, their noise
# does not set the scale.
ACC_PAD = 0.35


def _demo_signal(seed: int):
    """(signal of one channel, description): the CRAFT simulator's motor 4 if
    available, else a point-to-point move with encoder quantisation and noise."""
    from .. import signals
    try:
        from ..sim import craft
    except ImportError:
        craft = None
    if craft is not None:
        rec = craft.simulate(DEMO_DURATION_S, seed=seed, tension_every=50)
        m = rec.motors
        sig = signals.Signal(t=m.t, position=m.position[DEMO_MOTOR],
                             velocity=m.velocity[DEMO_MOTOR],
                             acceleration=m.acceleration[DEMO_MOTOR],
                             measured=m.measured[DEMO_MOTOR], h=m.h, name=m.name)
        return sig, (f"simulated CRAFT recording (homodiff.sim.craft), motor {DEMO_MOTOR + 1}, "
                     f"{DEMO_DURATION_S:g} s at h = {m.h * 1e3:g} ms, encoder-quantised")
    sig = signals.point_to_point(1e-3, [0.0, 3.0, 0.5, 2.0], v_max=2.5, a_max=6.0,
                                 dwell=1.0)
    sig = signals.quantize(signals.add_white_noise(sig, 2e-4, seed=seed),
                           counts_per_rev=4096, gear_ratio=8)
    return sig, (f"point-to-point profile (homodiff.signals), {sig.t[-1]:.3g} s at "
                 "h = 1 ms, 4096-count encoder behind an 8:1 gearbox, white noise")


DEMO_METHODS = ("bd", "implicit", "sides", "sidp", "sihd1", "sihd2")


def cmd_demo(args) -> int:
    import pyarrow as pa
    from .. import io as hio
    from .. import metrics as M

    hd = api()
    out_dir = os.path.abspath(args.out)
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise UsageError(f"--out {args.out}: exists and is not a folder")
    started = _time.perf_counter()
    sig, desc = _demo_signal(args.seed)
    t, y, h = sig.t, sig.measured, sig.h
    cols = {"t": t, "measured": y, "position": sig.position, "velocity": sig.velocity,
            "acceleration": sig.acceleration}
    rows = []
    for m in DEMO_METHODS:
        p = method_params(m, {})
        res = hd.differentiate(y, h, **p)
        v = np.asarray(res.velocity)
        cols[f"{m}_velocity"] = v
        d = diag_list(res.diagnostics, 1)[0]
        rows.append({"method": m, "rmse": float(M.rmse(v, sig.velocity, t=t, skip=DEMO_SKIP_S)),
                     "max_error": float(M.max_error(v, sig.velocity, t=t, skip=DEMO_SKIP_S)),
                     "error_std": float(M.noise_std(v - sig.velocity, t=t, skip=DEMO_SKIP_S)),
                     "share_sd": d["share_sd"] if hd.method_info(m)["has_projector"] else None,
                     "params": fmt_params(p) or "-"})
    # Acceleration: backward difference twice against the SIHD-2 cascade ([M] Fig. 3).
    bd2 = hd.differentiate(cols["bd_velocity"], h, method="bd").velocity
    p2 = method_params("sihd2", {})
    casc = hd.cascade(y, h, stages=[p2, p2])
    cols["bd_bd_acceleration"] = np.asarray(bd2)
    cols["sihd2_cascade_acceleration"] = np.asarray(casc.acceleration)
    # ... and the family's order-2 SIHD (z_2 is the acceleration), its gains
    # tuned on the recording (homodiff.tune): one differentiator, readable.
    tuned = hd.tune(y, h, method="sihd", order=2)
    fam = hd.differentiate(y, h, **tuned.params)
    cols["sihd_order2_acceleration"] = np.asarray(fam.derivatives[2])
    acc_rows = []
    for name in ("bd_bd_acceleration", "sihd2_cascade_acceleration",
                 "sihd_order2_acceleration"):
        a = cols[name]
        acc_rows.append({"estimate": name.replace("_acceleration", ""),
                         "rmse": float(M.rmse(a, sig.acceleration, t=t, skip=DEMO_SKIP_S)),
                         "error_std": float(M.noise_std(a - sig.acceleration, t=t,
                                                        skip=DEMO_SKIP_S))})
    try:
        os.makedirs(out_dir, exist_ok=True)
    except OSError as exc:
        raise hio.OutputError.from_os(out_dir, exc) from None
    csv_path = os.path.join(out_dir, "demo.csv")
    png_path = os.path.join(out_dir, "demo.png")
    with open_output(csv_path) as w:
        w.write(pa.RecordBatch.from_pydict({k: np.asarray(v, np.float64) for k, v in cols.items()}))
    if not args.no_plot:
        _plot_demo(png_path, cols, desc)
    elapsed = _time.perf_counter() - started
    if args.json:
        print(json.dumps(nan_to_none({"signal": desc, "out": out_dir, "velocity": rows,
                                       "acceleration": acc_rows, "seconds": elapsed}), indent=2))
        return EXIT_OK
    print(f"homodiff demo: {desc}")
    print(f"velocity against the exact one (rad/s), after the first {DEMO_SKIP_S:g} s:")
    print(table(rows, ["method", "rmse", "max_error", "error_std", "share_sd"]))
    print(f"parameters: the CRAFT set of [S] eq. 16 ({fmt_params(CRAFT_DEFAULTS)}; "
          "sidp: theta=0); share_sd: share of steps inside the sliding domain")
    print(f"acceleration (rad/s^2); sihd_order2: {tuned.summary()}")
    print(table(acc_rows, ["estimate", "rmse", "error_std"]))
    print(f"wrote {csv_path}" + ("" if args.no_plot else f" and {png_path}")
          + f" ({elapsed:.1f} s)")
    print(f"output folder: {out_dir}")
    return EXIT_OK


def _plot_demo(path, cols, desc):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = cols["t"]
    fig, axes = plt.subplots(4, 1, figsize=(9, 10))
    ax = axes[0]
    ax.plot(t, cols["measured"], lw=0.8, label="measured (encoder)")
    ax.set_ylabel("position [rad]")
    ax.legend(fontsize=8)
    ax.set_title(desc, fontsize=9)
    styles = {"bd": ("C7", 0.6), "sihd1": ("C1", 0.9), "sihd2": ("C3", 1.1)}
    for ax, zoom in ((axes[1], False), (axes[2], True)):
        ax.plot(t, cols["velocity"], "k", lw=1.2, label="exact")
        for m, (c, lw) in styles.items():
            ax.plot(t, cols[f"{m}_velocity"], color=c, lw=lw, label=m)
        ax.set_ylabel("velocity [rad/s]")
        if zoom:
            # One second around the fastest motion: chattering and noise show.
            k = int(np.nanargmax(np.abs(cols["velocity"])))
            t0 = max(t[0], t[k] - 0.5)
            ax.set_xlim(t0, t0 + 1.0)
            sel = (t >= t0) & (t <= t0 + 1.0)
            v = np.concatenate([cols[f"{m}_velocity"][sel] for m in styles] + [cols["velocity"][sel]])
            lo, hi = np.nanpercentile(v, [0.5, 99.5])
            ax.set_ylim(lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo))
            ax.set_title("zoom: 1 s around the fastest motion", fontsize=8)
        ax.legend(fontsize=8, ncol=4)
    ax = axes[3]
    # The scale is the truth's (an estimate's noise must not set it); the
    # twice-differenced trace and the cascade with the CRAFT gains (their noise
    # is several times the signal) would fill the panel: in the table only.
    ax.plot(t, cols["sihd_order2_acceleration"], color="C3", lw=1.1,
            label="sihd order 2 (tuned)")
    ax.plot(t, cols["acceleration"], "k", lw=1.0, label="exact")
    lo, hi = float(np.nanmin(cols["acceleration"])), float(np.nanmax(cols["acceleration"]))
    pad = ACC_PAD * max(hi - lo, 1e-9)
    ax.set_ylim(lo - pad, hi + pad)
    ax.set_title("acceleration: the family's order-2 SIHD, tuned (bd twice and the sihd2 "
                 "cascade with the CRAFT gains are off this scale: see the table)", fontsize=8)
    ax.set_ylabel("acceleration [rad/s^2]")
    ax.set_xlabel("t [s]")
    ax.legend(fontsize=8, ncol=3)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path, dpi=100, format="png")
    plt.close(fig)



COMMAND = dict(name="demo", help="differentiate a built-in recording, print a comparison, "
               "write CSV and PNG", add_arguments=add_arguments, handler=cmd_demo)
