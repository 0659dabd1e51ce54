"""Benchmark of the tuner (issue 11): time and quality.

    python -m bench.tune_bench [--quick] [--classic] [--quality-only] [--json out.json]
                               [--no-pynumdiff]

Time: ``homodiff.tune`` on one channel of 10^5 samples (sum of sines + white
noise + encoder at 1 ms), median of REPEATS runs, per method and objective,
and with one thread against two (HOMODIFF_TUNE_THREADS).

Quality: the problem set of bench/accuracy.py (the 12 classic problems: sine,
sum of sines, point-to-point; h = 1 ms, 10 ms; sigma = 1e-4, 1e-3 rad;
4096-count encoder; and its 8 homogeneity problems: outliers, slow quantised
motion, velocity jumps, acceleration steps; --classic: the 12 only). The
seeds' methods with gains and the family's sihd and taylor at orders 1-3
(FAMILY_SPECS, what method="auto" also tries). Each method is tuned on the tuning seed (accuracy.TUNE_SEED) three ways:
  truth     objective="reference" on the true velocity inside the metric
            window (NaN outside), the same scale-free search;
  no truth  homodiff.tune's default (objective="auto": no reference);
  seeds     the seeds' fixed gains (bench/params.py);
and evaluated on the evaluation seeds (accuracy.EVAL_SEEDS): velocity RMSE
over the metric window, median over the seeds. Reported: per method the
geometric mean over the problems of RMSE(no truth) / RMSE(truth) (issue
target <= 1.15), and method="auto" against the seeds' fixed gains on every
problem. If pynumdiff is installed: pynumdiff.optimize (no ground truth,
bandlimit = the same spectrum estimate of the cutoff) on savgoldiff and
butterdiff, time and RMSE on the same signals.

Timings on a shared machine are noisy (other processes compete for the two
cores): the figures are medians, read them as such.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import time
import warnings

import numpy as np

from .accuracy import EVAL_SEEDS, TUNE_SEED, _window, problem_set, vel_metrics_fast
from .params import METHODS, seed_params

REPEATS = 3
N_TIMING = 100_000
GAIN_METHODS = tuple(m for m in METHODS if m != "bd")
# The arbitrary-order family, as (method, order): what method="auto" tries
# (homodiff.tune.AUTO_FAMILY at AUTO_ORDERS).
FAMILY_SPECS = tuple((m, n) for m in ("sihd", "taylor") for n in (1, 2, 3))
# bench/accuracy.py's classic problems (sine, sums of sines, point-to-point):
# the set of the first measurements (docs/tuning.md), reported apart.
CLASSIC_KINDS = ("sine", "sines", "p2p")


def _spec(m):
    """A method spec -> (label, tune keywords)."""
    if isinstance(m, tuple):
        return f"{m[0]}@{m[1]}", {"method": m[0], "order": m[1]}
    return m, {"method": m}


def _geo(xs) -> float:
    xs = [x for x in xs if math.isfinite(x) and x > 0]
    return float(math.exp(statistics.fmean(math.log(x) for x in xs))) if xs else math.nan


def _timing_signal():
    from homodiff import signals as S
    h = 1e-3
    s = S.sum_of_sines(N_TIMING * h, h, [1.0, 0.3, 0.1], [0.3, 1.1, 3.7], [0.0, 1.0, 2.0])
    s = S.quantize(S.add_white_noise(s, sigma=1e-3, seed=1), counts_per_rev=4096, gear_ratio=8)
    return s.measured[:N_TIMING], s.velocity[:N_TIMING], h


def timing(methods, log) -> list[dict]:
    import homodiff
    y, v, h = _timing_signal()
    rows = []
    for m in methods:
        label, kw = _spec(m)
        objs = ("auto", "vbkb", "reference") if label == "sihd2" else ("auto", "reference")
        for obj in objs:
            for threads in ("1", "2"):
                if threads == "1" and (label != "sihd2" or obj != "auto"):
                    continue
                os.environ["HOMODIFF_TUNE_THREADS"] = threads
                ts, res = [], None
                for _ in range(REPEATS):
                    t0 = time.perf_counter()
                    res = homodiff.tune(y, h, **kw, objective=obj,
                                        reference=v if obj == "reference" else None)
                    ts.append(time.perf_counter() - t0)
                rows.append({"method": label, "objective": res.objective,
                             "threads": int(threads), "n": N_TIMING,
                             "evaluations": res.evaluations,
                             "seconds_median": statistics.median(ts), "seconds_min": min(ts),
                             "load_average": os.getloadavg()[0]})
                log(f"  time {label:9s} {res.objective:10s} threads={threads}: "
                    f"{statistics.median(ts):.3f} s (min {min(ts):.3f}), {res.evaluations} sets, "
                    f"load {os.getloadavg()[0]:.1f}")
    os.environ.pop("HOMODIFF_TUNE_THREADS", None)
    return rows


def _eval(prob, params) -> float:
    import homodiff
    out = []
    for seed in EVAL_SEEDS:
        sig = prob.make(seed)
        with np.errstate(all="ignore"):
            v = homodiff.differentiate(sig.measured, sig.h, **params).velocity
        out.append(vel_metrics_fast(sig, v))
    return float(statistics.median(out))


def _windowed_truth(sig):
    w0, w1 = _window(sig)
    return np.where((sig.t >= w0) & (sig.t <= w1), sig.velocity, np.nan)


def quality(methods, probs, log) -> dict:
    import homodiff
    rows = []
    for prob in probs:
        sig = prob.make(TUNE_SEED)
        y, h = sig.measured, sig.h
        ref = _windowed_truth(sig)
        for m in methods:
            label, kw = _spec(m)
            t0 = time.perf_counter()
            truth = homodiff.tune(y, h, **kw, objective="reference", reference=ref)
            t1 = time.perf_counter()
            blind = homodiff.tune(y, h, **kw)
            t2 = time.perf_counter()
            seeds = (_eval(prob, {"method": m, **seed_params(m)}) if isinstance(m, str)
                     else math.nan)  # the family has no seeds' gains
            row = {"problem": prob.name, "kind": prob.kind, "method": label,
                   "truth": _eval(prob, truth.params), "no_truth": _eval(prob, blind.params),
                   "seeds": seeds,
                   "objective": blind.objective, "truth_params": truth.params,
                   "no_truth_params": blind.params, "no_truth_scale_free": blind.scale_free,
                   "seconds_truth": t1 - t0, "seconds_no_truth": t2 - t1}
            row["ratio"] = row["no_truth"] / row["truth"]
            rows.append(row)
            log(f"  {prob.name:28s} {label:9s} truth {row['truth']:.4g} no-truth "
                f"{row['no_truth']:.4g} ({row['ratio']:.2f}x) seeds {row['seeds']:.4g}")
        t0 = time.perf_counter()
        auto = homodiff.tune(y, h, method="auto")
        el = time.perf_counter() - t0
        mine = [r for r in rows if r["problem"] == prob.name]
        seeds_best = min(r["seeds"] for r in mine if math.isfinite(r["seeds"]))
        seeds_which = next(r["method"] for r in mine if r["seeds"] == seeds_best)
        seeds_craft = next((r["seeds"] for r in mine if r["method"] == "sihd2"), math.nan)
        a = _eval(prob, auto.params)
        chosen = auto.method + (f"@{auto.params['order']}" if "order" in auto.params else "")
        rows.append({"problem": prob.name, "kind": prob.kind, "method": "auto",
                     "chosen": chosen, "no_truth": a, "seeds_best": seeds_best,
                     "seeds_best_method": seeds_which, "seeds_sihd2": seeds_craft,
                     "best_truth_tuned": min(r["truth"] for r in mine),
                     "seconds_no_truth": el, "no_truth_params": auto.params})
        log(f"  {prob.name:28s} auto -> {chosen}: {a:.4g} (seeds best {seeds_best:.4g} "
            f"{seeds_which}, seeds sihd2 {seeds_craft:.4g}, best truth-tuned "
            f"{rows[-1]['best_truth_tuned']:.4g}), {el:.2f} s")
    geo, geo_classic = {}, {}
    for m in methods:
        label, _ = _spec(m)
        geo[label] = _geo(r["ratio"] for r in rows if r["method"] == label)
        geo_classic[label] = _geo(r["ratio"] for r in rows if r["method"] == label
                                  and r["kind"] in CLASSIC_KINDS)
    autos = [r for r in rows if r["method"] == "auto"]
    return {"rows": rows, "geomean_ratio": geo, "geomean_ratio_classic": geo_classic,
            "auto_beats_seeds_best": sum(r["no_truth"] < r["seeds_best"] for r in autos),
            "auto_beats_seeds_sihd2": sum(r["no_truth"] < r["seeds_sihd2"] for r in autos),
            "problems": len(autos)}


def objective_comparison(probs, methods, log) -> dict:
    """RMSE(objective) / RMSE(truth-tuned) of each no-truth objective: the
    measurement behind objective="auto" (AUTO_NO_REFERENCE)."""
    import homodiff
    out = {}
    for m in methods:
        ratios = {"smoother": [], "vbkb": [], "prediction": []}
        for prob in probs:
            sig = prob.make(TUNE_SEED)
            y, h = sig.measured, sig.h
            truth = _eval(prob, homodiff.tune(y, h, method=m, objective="reference",
                                              reference=_windowed_truth(sig)).params)
            for obj in ratios:
                ratios[obj].append(_eval(prob, homodiff.tune(y, h, method=m,
                                                             objective=obj).params) / truth)
        out[m] = {obj: {"geomean": _geo(r), "worst": float(max(r)), "per_problem": r}
                  for obj, r in ratios.items()}
        log(f"  {m}: " + ", ".join(f"{o} geomean {v['geomean']:.3f} worst {v['worst']:.2f}"
                                   for o, v in out[m].items()))
    return out


def outlier_check(probs, log) -> list[dict]:
    """Gains tuned on data with outliers (0.2 % of the samples, 0.05 rad =
    500 sigma), evaluated on the clean signal: RMSE over that of the gains
    tuned on the clean data, with the Huber fidelity and with a plain RMS."""
    import homodiff
    from homodiff import signals as S
    from homodiff.tune import objectives as O
    rows = []
    keep = O.HUBER_M
    try:
        for prob in probs:
            sig = prob.make(TUNE_SEED)
            so = S.add_outliers(sig, rate=0.002, magnitude=0.05, seed=5)
            for m, obj in (("implicit", "prediction"), ("sihd2", "vbkb")):
                row = {"problem": prob.name, "method": m, "objective": obj}
                for label, M in (("huber", keep), ("rms", math.inf)):
                    O.HUBER_M = M
                    p = homodiff.tune(so.measured, sig.h, method=m, objective=obj).params
                    p0 = homodiff.tune(sig.measured, sig.h, method=m, objective=obj).params
                    q = [vel_metrics_fast(sig, homodiff.differentiate(sig.measured, sig.h,
                                                                      **pp).velocity)
                         for pp in (p, p0)]
                    row[label] = q[0] / q[1]
                rows.append(row)
                log(f"  {prob.name:28s} {m} {obj}: huber {row['huber']:.2f}, "
                    f"rms {row['rms']:.2f}")
    finally:
        O.HUBER_M = keep
    return rows


def pynumdiff_compare(probs, log) -> list[dict] | None:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import pynumdiff.optimize as pndo
    except Exception as exc:  # noqa: BLE001 - optional peer
        log(f"  pynumdiff not available: {exc}")
        return None
    import homodiff
    from homodiff.tune.objectives import estimate_cutoff
    funcs = {"savgoldiff": pndo.savgoldiff, "butterdiff": pndo.butterdiff}
    rows = []
    for prob in probs:
        sig = prob.make(TUNE_SEED)
        y, h = sig.measured, sig.h
        fc = estimate_cutoff(y, h)
        t0 = time.perf_counter()
        ours = homodiff.tune(y, h)
        el = time.perf_counter() - t0
        rows.append({"problem": prob.name, "estimator": "homodiff sihd2 (tune, no truth)",
                     "seconds": el, "rmse": _eval(prob, ours.params), "causal": True})
        t0 = time.perf_counter()
        auto = homodiff.tune(y, h, method="auto")
        el = time.perf_counter() - t0
        rows.append({"problem": prob.name, "estimator": f"homodiff auto -> {auto.method}"
                     + (f"@{auto.params['order']}" if "order" in auto.params else ""),
                     "seconds": el, "rmse": _eval(prob, auto.params), "causal": True})
        for name, f in funcs.items():
            t0 = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                params, _ = pndo.optimize(f, y, h, bandlimit=fc, parallel=False,
                                          padding="auto")
            el = time.perf_counter() - t0
            errs = []
            for seed in EVAL_SEEDS:
                s = prob.make(seed)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    _, v = f(s.measured, s.h, **params)
                errs.append(vel_metrics_fast(s, v))
            rows.append({"problem": prob.name, "estimator": f"pynumdiff {name} (optimize, "
                         "no truth)", "seconds": el, "rmse": float(statistics.median(errs)),
                         "causal": False, "params": {k: (v.item() if hasattr(v, "item") else v)
                                                     for k, v in params.items()}})
            log(f"  {prob.name:28s} pynumdiff {name}: {rows[-1]['rmse']:.4g} in {el:.2f} s")
        log(f"  {prob.name:28s} " + "; ".join(f"{r['estimator']} {r['rmse']:.4g} "
                                              f"({r['seconds']:.2f} s)"
                                              for r in rows if r["problem"] == prob.name))
    return rows


def _write_json(args, out: dict) -> int:
    """The run's figures to --json (when given); the exit status."""
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1, default=str)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="sihd2 and implicit only, 4 problems")
    ap.add_argument("--json", metavar="FILE", help="write the figures as JSON")
    ap.add_argument("--no-pynumdiff", action="store_true")
    ap.add_argument("--classic", action="store_true",
                    help="the 12 classic problems only (sine, sums of sines, point-to-point)")
    ap.add_argument("--quality-only", action="store_true", help="no timing, no pynumdiff")
    ap.add_argument("--timing-only", action="store_true", help="the timing only")
    ap.add_argument("--pynumdiff-only", action="store_true",
                    help="only the pynumdiff.optimize comparison (with --quick: 4 problems)")
    ap.add_argument("--outliers-only", action="store_true",
                    help="only the check of the robust fidelity against outliers")
    ap.add_argument("--objectives-only", action="store_true",
                    help="only the comparison of the no-truth objectives")
    args = ap.parse_args(argv)
    log = lambda s: print(s, flush=True)  # noqa: E731
    probs = problem_set(False)
    if args.classic:
        probs = [p for p in probs if p.kind in CLASSIC_KINDS]
    methods = GAIN_METHODS + FAMILY_SPECS
    if args.quick:
        probs = probs[::3]
        methods = ("sihd2", "implicit", ("sihd", 2))
    out = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
           "machine": f"{platform.machine()}, {os.cpu_count()} cores, {platform.processor()}",
           "python": sys.version.split()[0]}
    if args.outliers_only:
        log("outliers: RMSE(tuned with outliers) / RMSE(tuned clean), on the clean signal:")
        out["outliers"] = outlier_check(probs[::2], log)
        return _write_json(args, out)
    if args.objectives_only:
        log("no-truth objectives, RMSE / RMSE(truth-tuned):")
        ms = tuple(os.environ.get("TUNE_BENCH_METHODS", "sihd2,implicit,sihd1").split(","))
        out["objectives"] = objective_comparison(probs, ms, log)
        return _write_json(args, out)
    if args.pynumdiff_only:
        log("pynumdiff.optimize:")
        out["pynumdiff"] = pynumdiff_compare(probs, log)
        return _write_json(args, out)
    if not args.quality_only:
        log("timing (one channel, 1e5 samples):")
        out["timing"] = timing(("sihd2", "implicit", "sides", "e2d", ("sihd", 2))
                               if not args.quick else ("sihd2",), log)
    if args.timing_only:
        return _write_json(args, out)
    log("quality:")
    out["quality"] = quality(methods, probs, log)
    log(f"  geometric mean RMSE(no truth) / RMSE(truth): {out['quality']['geomean_ratio']}")
    log(f"  the same over the classic problems: {out['quality']['geomean_ratio_classic']}")
    q = out["quality"]
    log(f"  method=auto beats the best seeds' fixed gains on {q['auto_beats_seeds_best']}"
        f"/{q['problems']} problems, the seeds' sihd2 (CRAFT) on "
        f"{q['auto_beats_seeds_sihd2']}/{q['problems']}")
    if not (args.no_pynumdiff or args.quality_only):
        log("pynumdiff.optimize:")
        out["pynumdiff"] = pynumdiff_compare(probs, log)
    return _write_json(args, out)


if __name__ == "__main__":
    sys.exit(main())
