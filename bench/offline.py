"""Offline (zero-lag) estimates against the offline peers (issue 12).

    python -m bench.offline [--smoke] [--out FILE.json] [--md docs/benchmarks-offline.md]

Quality: on the accuracy problem set (bench/accuracy.py: the same signals,
noise seeds, metric window and tuning protocols), every offline estimator
is tuned on the tuning seed and evaluated on the evaluation seeds:
  - homodiff's offline estimates, ``differentiate(..., causal=False)``, of
    the family methods of the accuracy set (FAMILY_SET), tuned on the same
    grid as their causal runs (accuracy.family_grid: omega, alpha, theta);
  - every offline peer of bench/peers.py, tuned by accuracy.tune_other.
Reported: per problem the best homodiff offline RMSE against the best
peer's; per method the geometric mean of its median RMSE over the problems,
the best homodiff method against the best peer (target: ratio <= 1.2);
the homogeneity problems (outliers, slowquant, vjump) against every peer
(target: homodiff better).

Cost: seconds per sample of the offline mode against the causal one for
the same method and parameters (target <= 2.5x), N samples in one call,
in wall and CPU time; for COST_CASES and for the same methods tuned
offline on the cost signal (TUNED_COST_METHODS).

Memory: the peak resident memory of ``homodiff run --offline`` over Parquet
files of increasing length with the default chunk, each run in its own
process (bounded: the peak should not grow with the file).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

from . import accuracy as A
from . import peers as P

OFFLINE_KINDS = ("outliers", "slowquant", "vjump")  # the homogeneity problems
QUALITY_TARGET = 1.2
COST_TARGET = 2.5


#: Offline members beyond the accuracy set's (orders 2-3): order 4, which
#: the two-pass estimate can use (no lag to fear; docs/methods.md).
EXTRA_OFFLINE = (("implicit", 4), ("taylor", 4))
#: Schemes whose passes the Fraser-Potter weights combine (others: equal).
FP_SCHEMES = ("euler", "taylor", "implicit", "sihd")
#: The combinations tuned over for them (homodiff.offline.combining).
COMBINATIONS = ("fraser-potter", "equal", "adaptive", "fraser-potter-discrete")


def _ours(scheme: str, order: int) -> P.Estimator:
    def f(y, h, combination="fraser-potter", **p):
        import homodiff
        from homodiff import offline as O
        with O.combining(combination):
            return np.asarray(homodiff.differentiate(y, h, method=scheme, order=order,
                                                     causal=False, **p).velocity)
    return P.Estimator(f"{P.family_name(scheme, order)} offline", "homodiff", False, f, {})


def offline_grid(name: str, h: float, small: bool) -> list[dict]:
    """The tuning grid of an offline member: the causal grid
    (accuracy.family_grid) with alpha = 1 (linear) added, since an offline
    optimum often sits there (a dense scan, docs/benchmarks-offline.md), and
    each point under every combination (COMBINATIONS) where they differ."""
    g = A.family_grid(name, h, small)
    if " filtering " not in name:
        g = g + [dict(p, alpha=1.0) for p in g if p.get("alpha") == g[0].get("alpha")]
    combos = (COMBINATIONS if name.split()[1] in FP_SCHEMES else ("equal",))
    return [dict(p, combination=c) for c in combos for p in g]


def _peer_rows(path: str | None, problems: list[str]) -> dict:
    """Peer rows of an earlier run's JSON (``--reuse-peers``), by problem."""
    if not path:
        return {}
    with open(path) as f:
        rows = json.load(f)["quality"]["rows"]
    out: dict = {}
    for r in rows:
        if r["problem"] in problems and not r["estimator"].endswith(" offline"):
            out.setdefault(r["problem"], []).append(dict(r, reused=True))
    return out


def quality(smoke: bool, log=print, reuse_peers: str | None = None) -> dict:
    budget = {"smoke": smoke, "pnd_maxiter": 2 if smoke else 4,
              "peer_seconds": 10.0 if smoke else 60.0}
    A._SMOKE["on"] = smoke
    ours = [(_ours(m, n), P.family_name(m, n)) for m, n in P.FAMILY_SET + EXTRA_OFFLINE]
    if smoke:
        ours = ours[:2]
    peers = [e for e in P.estimators() if not e.causal and e.name != "pynumdiff polydiff"]
    if smoke:
        peers = [e for e in peers if e.name in ("scipy savgol_filter", "pynumdiff rtsdiff")]
    rows = []
    reused = _peer_rows(reuse_peers, [p.name for p in A.problem_set(smoke)])
    for prob in A.problem_set(smoke):
        tsig = prob.make(A.TUNE_SEED)
        t0 = time.perf_counter()
        for e, grid_name in ours:
            g = offline_grid(grid_name, prob.h, smoke)
            vp = A._grid(lambda **p: e.velocity(tsig.measured, tsig.h, **p), g,
                         lambda v: A.vel_metrics_fast(tsig, v))
            r = {"problem": prob.name, "kind": prob.kind, "estimator": e.name,
                 "package": "homodiff", "params": vp}
            if vp is not None:
                r.update(A.evaluate(e, prob, vp, None))
            rows.append(r)
        if prob.name in reused:
            rows += reused[prob.name]
        for e in (peers if prob.name not in reused else []):
            r = {"problem": prob.name, "kind": prob.kind, "estimator": e.name,
                 "package": e.package}
            try:
                with P.time_limit(budget["peer_seconds"]):
                    vp, _, how = A.tune_other(e, tsig, prob, budget)
                    r["params"], r["tuning"] = vp, how
                    if vp is not None:
                        r.update(A.evaluate(e, prob, vp, None))
            except P.CallTimeout:
                r["error"] = f"timed out (> {budget['peer_seconds']:g} s)"
            except Exception as exc:  # noqa: BLE001 - a failing peer is reported
                r["error"] = f"{type(exc).__name__}: {exc}"
            rows.append(r)
        log(f"  offline quality {prob.name}: {time.perf_counter() - t0:.0f} s")
    return {"rows": rows, **summarise(rows)}


def _rmse(r) -> float:
    x = (r.get("rmse") or {}).get("median")
    return x if x is not None and math.isfinite(x) else math.inf


def summarise(rows: list[dict]) -> dict:
    probs = sorted({r["problem"] for r in rows}, key=[r["problem"] for r in rows].index)
    per = []
    for p in probs:
        rs = [r for r in rows if r["problem"] == p]
        ours = min((r for r in rs if r["estimator"].endswith(" offline")), key=_rmse)
        peer = min((r for r in rs if not r["estimator"].endswith(" offline")), key=_rmse)
        per.append({"problem": p, "kind": ours["kind"], "ours": ours["estimator"],
                    "ours_combination": (ours.get("params") or {}).get("combination"),
                    "ours_rmse": _rmse(ours), "peer": peer["estimator"],
                    "peer_rmse": _rmse(peer), "ratio": _rmse(ours) / _rmse(peer)})
    gm = {}
    for name in sorted({r["estimator"] for r in rows}):
        v = [_rmse(r) for r in rows if r["estimator"] == name]
        if len(v) == len(probs) and all(math.isfinite(x) and x > 0 for x in v):
            gm[name] = float(np.exp(np.mean(np.log(v))))
    ours_gm = {k: v for k, v in gm.items() if k.endswith(" offline")}
    peer_gm = {k: v for k, v in gm.items() if not k.endswith(" offline")}
    best_ours = min(ours_gm, key=ours_gm.get) if ours_gm else None
    best_peer = min(peer_gm, key=peer_gm.get) if peer_gm else None
    ratio = (ours_gm[best_ours] / peer_gm[best_peer]) if best_ours and best_peer else math.nan
    hom = [x for x in per if x["kind"] in OFFLINE_KINDS]
    return {"per_problem": per, "geomean": gm, "best_ours": best_ours, "best_peer": best_peer,
            "geomean_ratio": ratio,
            "geomean_ratio_per_problem_best": float(np.exp(np.mean(np.log(
                [x["ratio"] for x in per if math.isfinite(x["ratio"]) and x["ratio"] > 0])))),
            "homogeneity_wins": sum(x["ratio"] < 1 for x in hom), "homogeneity_problems": len(hom)}


# ---- cost --------------------------------------------------------------------

COST_CASES = (
    ("sihd2 (seeds)", dict(method="sihd2", lambda1=2e4, lambda2=1e4, alpha=0.81, theta=0.9)),
    ("e2d (seeds)", dict(method="e2d", lambda1=2e4, lambda2=1e4, alpha=0.81)),
    ("family sihd n=2", dict(method="sihd", order=2, omega=50.0, amplitude=1.0, theta=0.5)),
    ("family taylor n=3", dict(method="taylor", order=3, omega=50.0, amplitude=1.0)),
    ("family filtering n=2", dict(method="filtering", order=2, omega=50.0, amplitude=1.0,
                                  n_filter=1)),
)


#: The cost cases' methods again with parameters from ``homodiff.tune(...,
#: causal=False)`` on the first TUNE_ROWS samples of the cost signal (the
#: cases above are the seeds' figures or the issue's first choices: E2D
#: diverges with them and SIHD-2 sits in its cheapest path).
TUNED_COST_METHODS = (("sihd2", {}), ("e2d", {}), ("sihd", {"order": 2}),
                      ("taylor", {"order": 3}), ("filtering", {"order": 2}))
TUNE_ROWS = 20_000


def cost_signal(n: int) -> tuple[np.ndarray, float]:
    rng = np.random.default_rng(0)
    h = 1e-3
    return np.sin(np.arange(n) * h) + 1e-3 * rng.standard_normal(n), h


def tuned_cost_cases(smoke: bool) -> list[tuple[str, dict]]:
    import homodiff
    y, h = cost_signal(min(TUNE_ROWS, 2_000 if smoke else TUNE_ROWS))
    out = []
    for method, extra in TUNED_COST_METHODS:
        p = dict(homodiff.tune(y, h, method=method, causal=False, **extra).params)
        name = f"family {method} n={extra['order']}" if extra else f"{method} (seeds)"
        out.append((f"{name}, tuned", p))
    return out


def cost(n: int, reps: int, cases=COST_CASES) -> list[dict]:
    """Per case: the best of ``reps`` calls, causal and offline alternately,
    in wall time and in the thread's CPU time (the latter moves less with
    the other processes of a shared machine)."""
    import homodiff
    y, h = cost_signal(n)
    out = []
    for name, kw in cases:
        best, cpu = {}, {}
        homodiff.differentiate(y[:1000], h, causal=True, **kw)  # warm-up
        homodiff.differentiate(y[:1000], h, causal=False, **kw)
        for _ in range(reps):
            for causal in (True, False):
                t0, c0 = time.perf_counter(), time.thread_time()
                homodiff.differentiate(y, h, causal=causal, **kw)
                c1, t1 = time.thread_time(), time.perf_counter()
                best[causal] = min(best.get(causal, math.inf), t1 - t0)
                cpu[causal] = min(cpu.get(causal, math.inf), c1 - c0)
        out.append({"method": name, "n": n, "params": kw,
                    "causal_ns_per_sample": 1e9 * best[True] / n,
                    "offline_ns_per_sample": 1e9 * best[False] / n,
                    "ratio": best[False] / best[True],
                    "causal_cpu_ns_per_sample": 1e9 * cpu[True] / n,
                    "offline_cpu_ns_per_sample": 1e9 * cpu[False] / n,
                    "cpu_ratio": cpu[False] / cpu[True]})
    return out


# ---- memory ------------------------------------------------------------------

MEMORY_PROBE = r"""
import resource, sys
from homodiff.cli import main
rc = main(sys.argv[1:])
print("MAXRSS_KB", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr)
sys.exit(rc)
"""


def _write_parquet(path: str, rows: int, group: int = 1_000_000) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq
    h = 1e-3
    schema = pa.schema([("t", pa.float64()), ("x", pa.float64())])
    with pq.ParquetWriter(path, schema) as w:
        for a in range(0, rows, group):
            k = np.arange(a, min(rows, a + group))
            t = k * h
            w.write_table(pa.table({"t": t, "x": np.sin(t) + 1e-4 * np.cos(37 * t)},
                                   schema=schema))


def memory(sizes, folder: str, log=print) -> list[dict]:
    out = []
    for n in sizes:
        src = os.path.join(folder, f"rec{n}.parquet")
        _write_parquet(src, n)
        for mode in ("causal", "offline"):
            dst = os.path.join(folder, f"out{n}_{mode}.parquet")
            cmd = [sys.executable, "-c", MEMORY_PROBE, "run", src, "-o", dst, "-q",
                   "--method", "sihd", "--order", "2", "--omega", "50", "--amplitude", "1"]
            if mode == "offline":
                cmd.append("--offline")
            t0 = time.perf_counter()
            p = subprocess.run(cmd, capture_output=True, text=True)
            dt = time.perf_counter() - t0
            kb = [int(line.split()[1]) for line in p.stderr.splitlines()
                  if line.startswith("MAXRSS_KB")]
            out.append({"rows": n, "mode": mode, "exit": p.returncode,
                        "peak_rss_mb": kb[0] / 1024 if kb else None, "seconds": dt,
                        "stderr": p.stderr[-300:] if p.returncode else ""})
            log(f"  memory {n} rows {mode}: {out[-1]['peak_rss_mb']} MB, {dt:.1f} s")
            os.remove(dst) if os.path.exists(dst) else None
        os.remove(src)
    return out


def markdown(res: dict) -> str:
    """docs/benchmarks-offline.md from the JSON of one run."""
    o = [f"# Benchmarks: offline mode (issue 12)\n\nWritten by `python -m bench.offline` "
         f"({'smoke' if res.get('smoke') else 'full'} run, {res.get('seconds', 0):.0f} s) on "
         f"a machine of {res.get('machine')}: timings moved with the load, so every ratio "
         "below is between figures of the same run. What the offline mode computes: "
         "docs/methods.md, \"Offline mode\".\n"]
    if res.get("note"):
        o.append(f"Note: {res['note']}.\n")
    if "quality" in res:
        q = summarise(res["quality"]["rows"])
        ok = q["geomean_ratio"] <= QUALITY_TARGET
        o.append("## Quality against the offline peers\n")
        o.append("The accuracy problem set of `bench/accuracy.py` (signals, encoder, noise "
                 "seeds, metric window, tuning on seed 100 against the truth and evaluation "
                 "on seeds 1-3): homodiff's offline estimates of the family methods of the "
                 "accuracy set and of implicit and Taylor at order 4, each tuned on "
                 "`bench.offline.offline_grid` (the grid of its causal runs, "
                 "`accuracy.family_grid`, with alpha = 1 added, and each point under every "
                 "combination of the passes where they differ: "
                 f"{', '.join(COMBINATIONS)}; `homodiff.offline.combining`), against every "
                 "offline peer tuned by `accuracy.tune_other`. "
                 "Velocity RMSE (rad/s), medians over the evaluation seeds.\n")
        src = res["quality"].get("peers_reused_from")
        if src:
            o.append(f"The peers' rows were taken from the previous full run (`{src}`, "
                     "the JSON committed before this one): their tuning and evaluation "
                     "are deterministic (fixed seeds and grids) and their protocol did "
                     "not change, so only homodiff's side was recomputed. The 60 s time "
                     "limit of a peer (its timeouts below) applied in that run.\n")
        o.append(f"Target: the best homodiff offline method within {QUALITY_TARGET}x the "
                 f"best offline peer (geometric mean over the problems): measured "
                 f"{q['geomean_ratio']:.2f}x ({q['best_ours']} against {q['best_peer']}): "
                 f"{'met' if ok else '**not met**'}. Homogeneity problems (outliers, "
                 f"low-speed quantisation, velocity jumps) where homodiff beats every "
                 f"peer: {q['homogeneity_wins']} of {q['homogeneity_problems']}.\n")
        o.append("| problem | best homodiff offline | combination | RMSE | best offline peer "
                 "| RMSE | ratio |\n|---|---|---|---|---|---|---|")
        for x in q["per_problem"]:
            o.append(f"| {x['problem']} | {x['ours'].replace(' offline', '')} | "
                     f"{x.get('ours_combination') or ''} | "
                     f"{x['ours_rmse']:.3g} | {x['peer']} | {x['peer_rmse']:.3g} | "
                     f"{x['ratio']:.2f} |")
        o.append("\n| offline estimator | geometric mean of the median velocity RMSE |"
                 "\n|---|---|")
        for k, v in sorted(q["geomean"].items(), key=lambda kv: kv[1]):
            o.append(f"| {k} | {v:.4g} |")
        bad = [f"{r['estimator']} on {r['problem']}: {r.get('error', 'no parameter set')}"
               for r in res["quality"]["rows"] if "error" in r or r.get("params") is None]
        o.append("\nPeers missing from the geometric mean failed or timed out on at least "
                 "one problem" + (": " + "; ".join(bad) if bad else " (none did)") + ".\n")
    if "cost" in res:
        o.append(f"## Cost per sample, offline against causal (target <= {COST_TARGET}x)\n")
        la = res.get("cost_loadavg") or res.get("loadavg_start")
        la_end = res.get("cost_loadavg_end")
        o.append("One call of `differentiate` on 10^6 samples (10^4 in a smoke run) of a "
                 "noisy sine at h = 1 ms (`bench.offline.cost_signal`), best of the "
                 "repetitions, causal and offline alternately, in wall time and in the "
                 "thread's CPU time (which the other processes of a shared machine move "
                 "less)" + (f"; load average {la[0]:.2f} when it started" if la else "")
                 + (f", {la_end[0]:.2f} when it ended" if la_end else "") + ".\n")
        rows = [("", res["cost"])]
        if res.get("cost_tuned"):
            rows.append((f"The same methods with parameters from `homodiff.tune(..., "
                         f"causal=False)` on the first {TUNE_ROWS} samples "
                         "(`bench.offline.TUNED_COST_METHODS`):\n", res["cost_tuned"]))
        for intro, table in rows:
            if intro:
                o.append("\n" + intro)
            o.append("| method | causal ns/sample | offline ns/sample | ratio | CPU ratio | met |"
                     "\n|---|---|---|---|---|---|")
            for r in table:
                cr = r.get("cpu_ratio")
                o.append(f"| {r['method']} | {r['causal_ns_per_sample']:.1f} | "
                         f"{r['offline_ns_per_sample']:.1f} | {r['ratio']:.2f} | "
                         + (f"{cr:.2f}" if cr is not None else "-") + " | "
                         f"{'yes' if r['ratio'] <= COST_TARGET else '**no**'} |")
    if "memory" in res:
        o.append("\n## Memory of `homodiff run --offline` on long files\n")
        o.append("Peak resident memory (ru_maxrss) of one `homodiff run` process over a "
                 "Parquet file (t, x), family sihd order 2, default chunk (100 000 rows).\n")
        o.append("| rows | mode | peak RSS (MB) | seconds |\n|---|---|---|---|")
        for r in res["memory"]:
            o.append(f"| {r['rows']} | {r['mode']} | {r['peak_rss_mb']:.0f} | "
                     f"{r['seconds']:.1f} |")
    return "\n".join(o) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--out", default=None)
    ap.add_argument("--only", choices=("quality", "cost", "memory"), action="append")
    ap.add_argument("--memory-rows", type=int, nargs="+", default=None)
    ap.add_argument("--md", default=None, help="write the markdown report here")
    ap.add_argument("--reuse-peers", default=None, metavar="JSON",
                    help="take the offline peers' rows from an earlier run's JSON (their "
                         "protocol and RMSEs are deterministic); homodiff's are recomputed")
    ap.add_argument("--report-only", default=None, metavar="JSON",
                    help="only write --md from the JSON of an earlier run")
    args = ap.parse_args(argv)
    if args.report_only:
        with open(args.report_only) as f:
            res = json.load(f)
        with open(args.md or "docs/benchmarks-offline.md", "w") as f:
            f.write(markdown(res))
        return 0
    parts = args.only or ["quality", "cost", "memory"]
    res: dict = {"smoke": args.smoke, "machine": "2 cores shared with other developers",
                 "loadavg_start": list(os.getloadavg())}
    t0 = time.perf_counter()
    if "cost" in parts:
        res["cost_loadavg"] = list(os.getloadavg())
        size, reps = (10_000, 2) if args.smoke else (1_000_000, 5)
        res["cost"] = cost(size, reps)
        res["cost_tuned"] = cost(size, reps, tuned_cost_cases(args.smoke))
        for r in res["cost"] + res["cost_tuned"]:
            print(f"cost {r['method']}: causal {r['causal_ns_per_sample']:.1f} ns/sample, "
                  f"offline {r['offline_ns_per_sample']:.1f} ns/sample, ratio {r['ratio']:.2f}"
                  f" (CPU time: {r['cpu_ratio']:.2f})")
        res["cost_loadavg_end"] = list(os.getloadavg())
    if "memory" in parts:
        sizes = args.memory_rows or ([20_000, 200_000] if args.smoke
                                     else [1_000_000, 10_000_000])
        with tempfile.TemporaryDirectory(prefix="homodiff-bench-") as d:
            res["memory"] = memory(sizes, d)
    if "quality" in parts:
        res["quality"] = quality(args.smoke, reuse_peers=args.reuse_peers)
        res["quality"]["peers_reused_from"] = args.reuse_peers
        q = res["quality"]
        for x in q["per_problem"]:
            print(f"{x['problem']}: ours {x['ours']} {x['ours_rmse']:.3g}, best peer "
                  f"{x['peer']} {x['peer_rmse']:.3g}, ratio {x['ratio']:.2f}")
        print(f"geomean: best ours {q['best_ours']}, best peer {q['best_peer']}, ratio "
              f"{q['geomean_ratio']:.2f} (target <= {QUALITY_TARGET}); homogeneity problems "
              f"won {q['homogeneity_wins']}/{q['homogeneity_problems']}")
    res["seconds"] = time.perf_counter() - t0
    if args.out:
        with open(args.out, "w") as f:
            json.dump(res, f, indent=1, default=str)
    if args.md:
        with open(args.md, "w") as f:
            f.write(markdown(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
