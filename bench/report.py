"""Markdown report (docs/benchmarks.md) from the JSON of one run."""
from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path

from .stats import fmt, num

NOTES = Path(__file__).resolve().parent / "notes.md"


def _med(s):
    return s.get("median") if isinstance(s, dict) and s.get("median") is not None else math.nan


def _ok(flag):
    return "yes" if flag else "**no**"


def _table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out) + "\n"


def _header(res):
    m = res["machine"]
    v = m["versions"]
    lines = [
        "# Benchmarks",
        "",
        f"Written by `{res['command']}` on {m['date_utc']} "
        f"({'smoke run: tiny sizes, not meaningful figures' if res['smoke'] else 'full run'}), "
        f"in {res.get('seconds', math.nan):.0f} s.",
        "",
        f"- Machine: {m['cpu']}, {m['cores']} cores, {m['memory_gib']} GiB, {m['os']}"
        " (a shared virtual machine: other jobs may run beside the benchmark; load average "
        f"(1, 5, 15 min) {m.get('load_average_1_5_15min')} at the start, "
        f"{m.get('load_average_at_end')} at the end).",
        f"- Python {m['python']}; homodiff {v.get('homodiff')}, numpy {v.get('numpy')}, "
        f"scipy {v.get('scipy')}, pynumdiff {v.get('pynumdiff') or 'not installed'}, "
        f"derivative {v.get('derivative') or 'not installed'}; commit {m.get('git_commit')}.",
    ]
    if "c" in res:
        c = res["c"]
        lines.append(f"- C: {c['compiler']}, flags `{c['flags'].strip()}` (core and benchmark, "
                     "no -march), clock_gettime(CLOCK_MONOTONIC).")
    pa = res.get("peers_available", {})
    for k, v_ in pa.items():
        if v_ != "ok":
            lines.append(f"- Peer **{k} unavailable**: {v_}")
    lines += ["", "Every figure is the median of the repetitions, with the interquartile range "
              "in brackets (`median [q1–q3]`) unless said otherwise; a ratio is computed per "
              "repetition between figures of the same run, then summarised.", ""]
    return "\n".join(lines) + "\n"


def _targets(res):
    rows = []
    c = res.get("c")
    if c:
        t1 = c["targets"]["1ch_over_dependent_floor"]
        t8 = c["targets"]["8ch_over_independent_floor"]
        for m in c["methods"]:
            # the pow-floor targets concern the methods with one power per step
            # (projectors, E2D, SIDL); implicit and SIDES solve a root instead
            if m["method"] not in ("e2d", "sidl", "sidp", "sidmp", "sihd1", "sihd2"):
                continue
            r1 = _med(m["ratio_1ch_over_dependent_floor"])
            r8 = _med(m["ratio_8ch_over_independent_floor"])
            rows.append([f"C {m['method']} {m['dtype']}: 1 channel / dependent pow floor ≤ {t1}",
                         num(r1), _ok(r1 <= t1)])
            rows.append([f"C {m['method']} {m['dtype']}: 8 channels / independent pow floor ≤ {t8}",
                         num(r8), _ok(r8 <= t8)])
        fam = c.get("family")
        if fam:
            for sch in ("euler", "taylor", "sihd"):
                for dt in ("float64", "float32"):
                    cs = sorted((x for x in fam["cases"] if x["scheme"] == sch and x["dtype"] == dt),
                                key=lambda x: x["order"])
                    if not cs:
                        continue
                    rows.append([f"C family {sch} {dt}, 1 channel process / dependent pow floor, "
                                 "orders " + ", ".join(str(x["order"]) for x in cs) + " ≤ "
                                 + ", ".join(num(x["target"], 2) for x in cs) + " (issue 10)",
                                 ", ".join(num(_med(x["ratio_process_over_floor"])) for x in cs),
                                 _ok(all(x["meets_target"] for x in cs))
                                 + ("" if all(x["meets_target"] for x in cs) else " (order "
                                    + ", ".join(str(x["order"]) for x in cs if not x["meets_target"])
                                    + ")")])
        for dt in ("float64", "float32"):
            r = _med(c["floors"][f"bd_over_stream/{dt}"])
            rows.append([f"C bd {dt}: memory-bound, large n / read-1-write-2 stream floor ≤ 1.5",
                         num(r), _ok(r <= 1.5)])
    for b in res.get("batch", []):
        if "ratio_python_over_c_fresh" in b:
            r = _med(b["ratio_python_over_c_fresh"])
            rows.append([f"Python batch {b['method']} n={b['n']:.0e} / C loop with fresh outputs ≤ 1.10",
                         num(r), _ok(b["meets_target"])])
            if "ratio_python_out_over_c" in b:  # the like-for-like pair of reused outputs
                r = _med(b["ratio_python_out_over_c"])
                rows.append([f"Python batch {b['method']} n={b['n']:.0e} with out= (reused outputs) "
                             "/ C loop with reused outputs ≤ 1.10", num(r), _ok(b["meets_target_out"])])
        else:
            r = _med(b["ratio_python_over_c"])
            rows.append([f"Python batch {b['method']} n={b['n']:.0e} / C loop ≤ 1.10", num(r),
                         _ok(b["meets_target"])])
    for p in res.get("python_loop", []):
        if "speedup" in p:
            rows.append([f"package batch vs pure-Python loop, {p['method']} (n={p['n']}) ≥ 100×",
                         num(_med(p["speedup"])) + "×", _ok(p["meets_target"])])
    g = res.get("accuracy_guard")
    if g and "rel_err_velocity" in g[0]:
        worst = max(max(x["rel_err_position"], x["rel_err_velocity"]) for x in g)
        rows.append(["C core = plain-Python transcription to 1e-12 (normwise, every method)",
                     num(worst), _ok(worst <= 1e-12)])
    if not rows:
        return ""
    return "## Targets of issues 6 and 10\n\n" + _table(["target", "measured (median)", "met"], rows) + "\n"


def _c(res):
    c = res.get("c")
    if not c:
        return ""
    out = [f"## C core\n\nEvery method through the public API (`hd_diff_*_process`, `_process_multi`, or `_step` "
           f"per sample), {c['n']} samples per channel, {c['reps']} repetitions interleaved over "
           "the cases. Each method runs with its seed's parameters on a recording like its seed's "
           "(CRAFT: two sines + noise + 4096-count encoder at 1 ms; pneumatic: 0.04 sin(0.15 t) + "
           "noise at 0.2 ms); *SD* is the share of steps inside the sliding domain (the branch the "
           "projector takes). 8 channels, one `hd_diff_*_process_multi` call (the channel loop inside "
           "the time loop): *interleaved* = samples `y[k*8+c]`, *planar* = `y[c*n+k]`; for "
           "comparison, *8 steps* = 8 states stepped side by side with one `step` call each "
           "(interleaved), *8 process* = one `process` call per channel (planar). ns per sample "
           "and channel. Every layout's outputs were "
           "checked bitwise against one `process` call per channel "
           f"({'all equal' if not c['verification_failures'] else 'FAILURES'}).\n\n"]
    rows = []
    for m in c["methods"]:
        L = m["layouts"]
        sd = f"{m['share_sd']:.2f}" if m["method"] in ("sidp", "sidmp", "sihd1", "sihd2") else "–"
        rows.append([m["method"], m["dtype"].replace("float", "f"), sd,
                     fmt(L["process_1ch"]["ns_per_sample"]), fmt(L["step_1ch"]["ns_per_sample"]),
                     fmt(L["interleaved_8ch"]["ns_per_sample"]), fmt(L["planar_8ch"]["ns_per_sample"]),
                     fmt(L["steps_interleaved_8ch"]["ns_per_sample"]) if "steps_interleaved_8ch" in L else "–",
                     fmt(L["process_planar_8ch"]["ns_per_sample"]) if "process_planar_8ch" in L else "–",
                     num(_med(m["ratio_1ch_over_dependent_floor"])),
                     num(_med(m["ratio_8ch_over_independent_floor"]))])
    out.append(_table(["method", "type", "SD", "1 ch process", "1 ch step", "8 ch interleaved",
                       "8 ch planar", "8 steps", "8 process", "1 ch / dep. floor",
                       "8 ch interleaved / indep. floor"], rows))
    fl = c["floors"]
    rows = []
    names = {"pow_dependent": f"one pow per sample, dependent chain (n = {c['n']})",
             "pow_independent": f"one pow per value, independent values (n = 8 × {c['n']})",
             "stream_r1w2": f"memory: read 1 array, write 2 (n = {c['n_mem']})",
             "bd_process_large": f"bd process, same n = {c['n_mem']}"}
    for key, label in names.items():
        rows.append([label, fmt(fl[f"{key}/float64"]), fmt(fl[f"{key}/float32"])])
    out.append("\nFloors, measured in the same repetitions (ns per sample; pow exponent "
               f"{c['floor_exponent']} = 1 − α of the CRAFT set):\n\n")
    out.append(_table(["floor", "double", "float"], rows))
    return "".join(out) + "\n"


def _family_c(res):
    c = res.get("c")
    fam = (c or {}).get("family")
    if not fam:
        return ""
    out = [f"## C core, the arbitrary-order family (issue 10)\n\nEvery scheme of `hd_ndiff_*` at "
           f"orders 1–5, one channel, through the public API: one `process` call, or one `step` call "
           f"per sample. The CRAFT-like recording of the seeds' table (two sines + noise + "
           f"4096-count encoder) at h = {num(1e3 * fam['h'])} ms, {fam['n']} samples (a quarter of "
           "them for implicit and equivalent), Levant's α = n/(n+1) and gains "
           "k_i = κ_i L^((i+1)/(n+1)) with L twice the bound of the recording's (n+1)-th "
           f"derivative; sihd: θ = {fam['theta']}, flags on; filtering: n_f = {fam['n_filter']} "
           f"(N = n + {fam['n_filter']}); equivalent: r = {num(fam['r'])}. Per repetition "
           f"({fam['reps']}, interleaved over the cases) each case is timed right after its own "
           "dependent-pow floor (the seeds' floor: one `pow` per sample in a dependent chain, "
           f"exponent {fam['floor_exponent']}), each figure the fastest of {fam['inner']} "
           "consecutive passes; the ratio is taken per repetition, then its median and "
           "interquartile range. *min/min*: the fastest process figure over the fastest floor "
           "of the run. *inside all*: share of steps inside every projector (sihd: no power "
           "needed). Every case's `step` outputs and 8 channels through one `process_multi` call "
           "were checked bitwise against `process` "
           f"({'all equal' if not any(x['mismatches_step'] or x['mismatches_multi'] for x in fam['cases']) else 'FAILURES'}).\n\n"]
    rows = []
    for x in fam["cases"]:
        tgt = x.get("target")
        rp = _med(x["ratio_process_over_floor"])
        rows.append([x["scheme"], x["order"], x["dtype"].replace("float", "f"),
                     f"{x['share_inside_all']:.2f}" if x["scheme"] == "sihd" else "–",
                     fmt(x["process_ns"]), fmt(x["step_ns"]), fmt(x["floor_ns"]),
                     fmt(x["ratio_process_over_floor"]), fmt(x["ratio_step_over_floor"]),
                     num(x["ratio_min_process_over_min_floor"]),
                     (f"≤ {num(tgt, 2)}: " + ("yes" if rp <= tgt else "**no**")) if tgt else "reported"])
    if fam.get("correction"):
        out.append("*Correction applied to this run's figures:* " + fam["correction"] + "\n\n")
    out.append(_table(["scheme", "n", "type", "inside all", "process ns", "step ns", "floor ns",
                       "process / floor", "step / floor", "min/min", "target"], rows))
    return "".join(out) + "\n"


def _python(res):
    out = []
    if res.get("batch"):
        out.append("## Python package\n\n**Batch** `homodiff.differentiate` against the C loop "
                   "(`hd_diff_f64_process`, one subprocess per repetition, alternated with the "
                   "Python call) on the same array. The Python figure includes allocating its "
                   "outputs, so the fair C figure is the one with *fresh* outputs: allocated "
                   "like numpy (malloc, then the huge-page advice from the next page on when "
                   "numpy gives it) and first touched inside the timed region, each side after "
                   "two same-size allocate/touch/free rounds. The *reused* figure (outputs "
                   "touched before) is the kernel alone; its Python counterpart is "
                   "`differentiate(..., out=(z1, z2))` into touched buffers; both are the median "
                   "of 5 passes per repetition (3 at 10^8). Velocities compared "
                   "bitwise at 8 probe points. "
                   "(SIHD-2 over 10^8 samples: `python -m bench --large`.)\n\n")
        rows = [[b["method"], f"{b['n']:.0e}",
                 fmt(b["c_fresh_ns_per_sample"]) if "c_fresh_ns_per_sample" in b else "–",
                 fmt(b["c_ns_per_sample"]), fmt(b["python_ns_per_sample"]),
                 fmt(b["ratio_python_over_c_fresh"]) if "ratio_python_over_c_fresh" in b else "–",
                 fmt(b["ratio_python_over_c"]),
                 fmt(b["python_out_ns_per_sample"]) if "python_out_ns_per_sample" in b else "–",
                 fmt(b["ratio_python_out_over_c"]) if "ratio_python_out_over_c" in b else "–",
                 "yes" if b["outputs_equal_at_probes"] else "**no**"]
                for b in res["batch"]]
        out.append(_table(["method", "n", "C fresh ns/sample", "C reused ns/sample",
                           "Python ns/sample", "Python / C fresh", "Python / C reused",
                           "Python out= ns/sample", "Python out= / C reused",
                           "same outputs"], rows))
    if res.get("streaming"):
        c_step = {}
        for m in res.get("c", {}).get("methods", []):
            if m["dtype"] == "float64":
                c_step[m["method"]] = m["layouts"]["step_1ch"]["ns_per_sample"]
        out.append("\n**Streaming**: per-call cost of `update(y)` with a Python float, one channel, "
                   "against the C `hd_diff_f64_step` per sample:\n\n")
        rows = [[s["method"], s["n"], fmt(s["ns_per_call"]), fmt(c_step.get(s["method"], {})),
                 num(_med(s["ns_per_call"]) / _med(c_step[s["method"]])) if s["method"] in c_step else "n/a"]
                for s in res["streaming"]]
        out.append(_table(["method", "calls", "update() ns/call", "C step ns", "ratio"], rows))
    if res.get("python_loop"):
        out.append("\n**Pure-Python loop** of the same recursion (tests/reference_impl.py, the "
                   "test-only transcription with the literal powers) against the package's batch "
                   "call on the same samples (allocating its outputs, after the same warm-up as "
                   "the fresh batch figures; the package figure of a repetition is the median "
                   "of 5 consecutive calls):\n\n")
        rows = []
        for p in res["python_loop"]:
            if "speedup" not in p:
                rows.append([p["method"], "–", "–", p.get("skipped", ""), ""])
                continue
            rows.append([p["method"], p["n"], fmt(p["python_loop_ns_per_sample"]),
                         fmt(p["package_ns_per_sample"]), fmt(p["speedup"])])
        out.append(_table(["method", "n", "Python loop ns/sample", "package ns/sample", "speed-up"], rows))
        big = {b["method"]: b for b in res.get("batch", []) if b["n"] == 10**6}
        per = [f"{p['method']} {num(_med(p['python_loop_ns_per_sample']) / _med(big[p['method']]['python_ns_per_sample']))}×"
               for p in res["python_loop"]
               if "speedup" in p and p["method"] in big and p["n"] < 10**6]
        if per:
            out.append("\nPer sample against the batch call at 10^6 samples (call overhead "
                       "amortised): " + ", ".join(per) + ".\n")
    g = res.get("accuracy_guard")
    if g and "rel_err_velocity" in g[0]:
        out.append("\n**Accuracy guard**: largest |C − transcription| / largest |transcription| over "
                   f"{g[0]['n']} samples of each method's benchmark signal: "
                   + ", ".join(f"{x['method']} {num(max(x['rel_err_position'], x['rel_err_velocity']), 2)}"
                               for x in g) + ".\n")
    return "".join(out) + ("\n" if out else "")


def _scaling(res):
    sc = res.get("scaling")
    if not sc:
        return ""
    sizes = sorted({int(n) for r in sc for n in r["seconds"]} | {int(n) for r in sc for n in r["skipped_sizes"]})
    out = ["## Cost as n grows (same arrays, one channel)\n\nSeconds per call (median of up to "
           f"{res.get('config', {}).get('peer_reps', '?')} calls; spreads in benchmarks.json); *slope* is "
           "the log-log slope over up to two decades ending at the largest size measured "
           "(1 = linear; above 1.3, in bold, is called faster than linear; linear numpy code "
           "reaches ~1.2 when its arrays leave the caches). A size is skipped when the previous one predicts "
           "more than the per-call budget. Parameters are fixed (not tuned) here.\n\n"]
    rows = []
    for r in sc:
        cells = []
        for n in sizes:
            s = r["seconds"].get(str(n))
            cells.append(num(s["median"]) if s else ("skipped" if n in r["skipped_sizes"] else "–"))
        slope = r["loglog_slope"]
        lower = r.get("loglog_slope_lower_bound")
        if lower is not None and (slope is None or lower > slope):
            stext = "> " + num(lower, 2)
        else:
            stext = num(slope, 2) if slope is not None else "–"
        rows.append([r["name"], "yes" if r["causal"] else "no", *cells,
                     ("**" + stext + "**" if r["superlinear"] else stext),
                     (r["error"] or "") + (" " + r["note"] if r["note"] else "")])
    out.append(_table(["estimator", "causal", *[f"n={n:.0e}" for n in sizes], "slope", "note"], rows))
    return "".join(out) + "\n"


def _label(r):
    k = r.get("params_kind")
    if r["estimator"].startswith("homodiff "):
        return f"{r['estimator']} ({k})"
    return r["estimator"]


def _accuracy(res):
    acc = res.get("accuracy")
    if not acc:
        return ""
    rows = [r for r in acc["rows"] if "rmse" in r]
    out = [f"## Accuracy\n\nProblem set: {len(acc['problems'])} problems ({', '.join(acc['problems'])}); "
           f"measurement through an encoder ({acc['encoder']['counts_per_rev']} counts/rev, gear "
           f"ratio {acc['encoder']['gear_ratio']}) after white noise of the given sigma (rad). "
           f"Tuned parameters come from noise seed {acc['tune_seed']}; figures are medians over "
           f"seeds {acc['eval_seeds']} (spread min–max in the JSON). Metrics over "
           f"[t0 + {acc['skip_start_s']} s, t_end − {acc['skip_end_s']} s]. *Lag*: the delay "
           "maximising the correlation with the true velocity; *noise*: standard deviation of the "
           "velocity error once that lag is removed (lags are searched up to "
           f"{num(1e3 * acc.get('max_lag_s', math.nan))} ms: '≥' marks an estimate later than that). Ours run twice: with the seeds' parameters and "
           "tuned (differential evolution on the velocity RMSE, then the cascade's second stage on "
           "the acceleration RMSE). The family's order-2 and order-3 methods (`family SCHEME n=N`, "
           "one differentiator giving z_0 … z_n) are tuned by a grid over the scale-free gains "
           "(ω from 1 to 0.5/h rad/s, 16 values, amplitude 1 rad), α at Levant's n/(n+1) and halfway "
           "to 1, θ for sihd (0–0.99), n_f ∈ {0, 1} for filtering, on the velocity RMSE and "
           "separately on the acceleration RMSE, like the linear peers' grids. Peers use their own tuning helper where they have one "
           "(pynumdiff.optimize with the true derivative, bounded search), otherwise a small grid "
           "search by the bench with the same objective.\n\n"]
    # summary: ratio to the backward difference on the same problem
    bd = {r["problem"]: r for r in rows if r["estimator"] == "homodiff bd"}
    by_est = defaultdict(list)
    for r in rows:
        by_est[(r["causal"], _label(r))].append(r)
    wins = defaultdict(int)
    for causal in (True, False):
        for prob in acc["problems"]:
            cand = [r for r in rows if r["problem"] == prob and r["causal"] == causal
                    and _med(r["rmse"]) == _med(r["rmse"])]
            if cand:
                wins[(causal, _label(min(cand, key=lambda r: _med(r["rmse"]))))] += 1
    for causal in (True, False):
        title = "Causal estimators (usable in a control loop)" if causal else \
            "Offline estimators (use future samples)"
        tab = []
        for (c_, lab), rs in by_est.items():
            if c_ != causal:
                continue
            rv = [_med(r["rmse"]) / _med(bd[r["problem"]]["rmse"]) for r in rs if r["problem"] in bd]
            ra = [_med(r["acc_rmse"]) / _med(bd[r["problem"]]["acc_rmse"]) for r in rs
                  if r["problem"] in bd and r["acc_rmse"].get("n")]
            lag = [_med(r["lag"]) for r in rs]
            div = sum(1 for r in rs if r.get("diverged"))
            tab.append((_gmean(rv), [lab, num(_gmean(rv)), num(_gmean(ra)) if ra else "n/a",
                                     _lag_ms(_nanmedian(lag), acc.get("max_lag_s", math.inf)), wins[(causal, lab)], div, len(rs)]))
        tab.sort(key=lambda x: (x[0] if x[0] == x[0] else math.inf))
        out.append(f"### {title}\n\nVelocity and acceleration RMSE relative to the backward "
                   "difference on the same problem (geometric mean over problems; < 1 is better "
                   "than BD), median lag, number of problems where it has the lowest velocity RMSE "
                   "of its class, number of problems where it diverged (non-finite estimate).\n\n")
        out.append(_table(["estimator", "velocity RMSE / BD", "acceleration RMSE / BD", "lag (ms)",
                           "best on", "diverged", "problems"], [t[1] for t in tab]))
        out.append("\n")
    out.append(_order_matched(res))
    # per problem
    out.append("### Per problem\n\nBest three of each class by velocity RMSE (rad/s); acceleration "
               "RMSE (rad/s²) where the estimator gives one.\n\n")
    tab = []
    for prob in acc["problems"]:
        for causal in (True, False):
            cand = sorted((r for r in rows if r["problem"] == prob and r["causal"] == causal),
                          key=lambda r: (_med(r["rmse"]) if _med(r["rmse"]) == _med(r["rmse"]) else math.inf))
            for r in cand[:3]:
                tab.append([prob, "causal" if causal else "offline", _label(r), num(_med(r["rmse"])),
                            num(_med(r["acc_rmse"])), _lag_ms(_med(r["lag"]), acc.get("max_lag_s", math.inf)),
                            num(_med(r["noise"]))])
    out.append(_table(["problem", "class", "estimator", "velocity RMSE", "acc. RMSE", "lag (ms)",
                       "noise"], tab))
    skipped = defaultdict(list)
    for r in acc["rows"]:
        if "rmse" not in r:
            skipped[(r["estimator"], r.get("skipped") or r.get("error"))].append(r["problem"])
    if skipped:
        out.append("\nNot run or failed: " + "; ".join(
            f"{est}: {why} ({'all problems' if len(p) == len(acc['problems']) else ', '.join(p)})"
            for (est, why), p in skipped.items()) + ".\n")
    out.append("\n<details><summary>All estimators, all problems</summary>\n\n")
    tab = [[r["problem"], "causal" if r["causal"] else "offline", _label(r), fmt(r["rmse"], spread="minmax"),
            num(_med(r["acc_rmse"])), _lag_ms(_med(r["lag"]), acc.get("max_lag_s", math.inf)),
            num(_med(r["noise"])), r.get("tuning", "")] for r in rows]
    out.append(_table(["problem", "class", "estimator", "velocity RMSE [min–max]", "acc. RMSE",
                       "lag (ms)", "noise", "tuning"], tab))
    out.append("\n</details>\n\n")
    return "".join(out)


#: Order-matched linear peers of the family's order-n methods (causal).
LINEAR_PEERS = {2: ("reference.kalman_derivative (CA)",
                    "reference.alpha_beta_derivative (alpha-beta-gamma)"),
                3: ("reference.kalman_derivative (CJ)",)}
HOMOGENEITY_KINDS = ("outliers", "slowquant", "vjump", "astep")


def _best(rows, key):
    ok = [r for r in rows if _med(r.get(key, {})) == _med(r.get(key, {}))
          and math.isfinite(_med(r.get(key, {})))]
    return min(ok, key=lambda r: _med(r[key])) if ok else None


def order_matched(acc) -> list[dict]:
    """Per problem and order n = 2, 3: the best family method of order n
    (lowest velocity RMSE; separately, lowest acceleration RMSE) against the
    best of the order-matched linear peers (LINEAR_PEERS)."""
    rows = [r for r in acc["rows"] if "rmse" in r]
    out = []
    for prob in acc["problems"]:
        pr = [r for r in rows if r["problem"] == prob]
        for n, peers in LINEAR_PEERS.items():
            fam = [r for r in pr if r["estimator"].startswith("family ") and r["estimator"].endswith(f"n={n}")]
            lin = [r for r in pr if r["estimator"] in peers]
            if not fam or not lin:
                continue
            fv, lv = _best(fam, "rmse"), _best(lin, "rmse")
            fa, la = _best(fam, "acc_rmse"), _best(lin, "acc_rmse")
            out.append({"problem": prob, "kind": pr[0]["kind"], "h": pr[0]["h"], "order": n,
                        "fam_v": fv, "lin_v": lv, "fam_a": fa, "lin_a": la,
                        "ratio_v": _med(fv["rmse"]) / _med(lv["rmse"]) if fv and lv else math.nan,
                        "ratio_a": (_med(fa["acc_rmse"]) / _med(la["acc_rmse"])) if fa and la else math.nan})
    return out


def _order_matched(res):
    acc = res.get("accuracy")
    if not acc:
        return ""
    om = order_matched(acc)
    if not om:
        return ""
    out = ["### Order-n homogeneous against order-matched linear filters\n\n"
           "Per problem, the best family method of order n (taylor, implicit, sihd, filtering; "
           "grid-tuned on the truth) against the best order-matched linear peer, both causal and "
           "tuned on the same seed: order 2 against the constant-acceleration Kalman filter and "
           "the α-β-γ observer, order 3 against the constant-jerk Kalman filter. Ratio < 1: "
           "the homogeneous method is better. Velocity and acceleration are ranked separately "
           "(the best of each may be a different method). Lags are those of the benchmark's "
           "lag search (the delay maximising the correlation with the true velocity, a "
           "negative lag is an estimate ahead of the truth); the semi-implicit scheme's "
           "outputs are one-step-ahead predictions (the derivatives at t_k + h), the "
           "explicit schemes' estimates at t_k; no lag is removed before the RMSE.\n\n"]
    tab = []
    for x in om:
        fv, lv, fa, la = x["fam_v"], x["lin_v"], x["fam_a"], x["lin_a"]
        tab.append([x["problem"], x["order"],
                    f"{fv['estimator'].replace('family ', '')} {num(_med(fv['rmse']))}" if fv else "n/a",
                    f"{_short(lv['estimator'])} {num(_med(lv['rmse']))}" if lv else "n/a",
                    ("**" + num(x["ratio_v"]) + "**") if x["ratio_v"] < 1 else num(x["ratio_v"]),
                    f"{_lag_ms(_med(fv['lag']), acc.get('max_lag_s', math.inf))} / "
                    f"{_lag_ms(_med(lv['lag']), acc.get('max_lag_s', math.inf))}" if fv and lv else "n/a",
                    f"{fa['estimator'].replace('family ', '')} {num(_med(fa['acc_rmse']))}" if fa else "n/a",
                    f"{_short(la['estimator'])} {num(_med(la['acc_rmse']))}" if la else "n/a",
                    ("**" + num(x["ratio_a"]) + "**") if x["ratio_a"] < 1 else num(x["ratio_a"])])
    out.append(_table(["problem", "n", "best homogeneous (vel. RMSE)", "best linear (vel. RMSE)",
                       "vel. ratio", "lag ms (hom. / lin.)", "best homogeneous (acc. RMSE)",
                       "best linear (acc. RMSE)", "acc. ratio"], tab))
    out.append("\n" + order_matched_summary(om) + "\n\n")
    return "".join(out)


def _short(name):
    return (name.replace("reference.kalman_derivative ", "Kalman ")
            .replace("reference.alpha_beta_derivative (alpha-beta-gamma)", "α-β-γ"))


def order_matched_summary(om) -> str:
    """Counts and geometric means of the ratios, computed from the run."""
    parts = []
    for n in sorted({x["order"] for x in om}):
        for label, sel in (("all problems", lambda x: True),
                           ("the classic problems (sine, sines, p2p)", lambda x: x["kind"] not in HOMOGENEITY_KINDS),
                           ("the homogeneity problems (outliers, slowquant, vjump, astep)",
                            lambda x: x["kind"] in HOMOGENEITY_KINDS),
                           ("h = 1 ms", lambda x: x.get("h") == 1e-3),
                           ("h = 10 ms", lambda x: x.get("h") == 1e-2)):
            xs = [x for x in om if x["order"] == n and sel(x)]
            rv = [x["ratio_v"] for x in xs if x["ratio_v"] == x["ratio_v"]]
            ra = [x["ratio_a"] for x in xs if x["ratio_a"] == x["ratio_a"]]
            if not rv:
                continue
            parts.append(f"order {n}, {label}: velocity better on {sum(r < 1 for r in rv)} of "
                         f"{len(rv)} (geometric mean ratio {num(_gmean(rv))})"
                         + (f", acceleration better on {sum(r < 1 for r in ra)} of {len(ra)} "
                            f"({num(_gmean(ra))})" if ra else ""))
    return "Summary (homogeneous / linear): " + "; ".join(parts) + "."


def _lag_ms(x, bound_s):
    if x != x:
        return "n/a"
    return f"≥ {num(1e3 * bound_s)}" if x >= bound_s * (1 - 1e-9) else num(1e3 * x)


def _gmean(v):
    v = [x for x in v if x == x and x > 0 and math.isfinite(x)]
    return math.exp(sum(math.log(x) for x in v) / len(v)) if v else math.nan


def _nanmedian(v):
    v = sorted(x for x in v if x == x)
    if not v:
        return math.nan
    k = len(v) // 2
    return v[k] if len(v) % 2 else 0.5 * (v[k - 1] + v[k])


def note_values(res: dict) -> dict:
    """Figures of this run that bench/notes.md may cite as {{key}} (so that
    the prose quotes the run instead of an earlier one). Keys:
      c.METHOD.DTYPE.r1 / .r8 / .ns1 / .ns8 / .sd   seeds' methods (ratios to the
                                                 dependent / independent floor)
      floor.NAME.DTYPE                           floors, ns
      fam.SCHEME.N.DTYPE.r / .ns / .step         family, ratio process / floor
      fam.SCHEME.DTYPE.rmax / .rmin              over orders 1-5
      fam.target.met / .total                    issue-10 targets met
      batch.METHOD.N.fresh / .out                Python / C ratios
      stream.METHOD / stream.METHOD.x            update() ns, ratio to C step
      pyloop.METHOD.N.ns / .speedup              pure-Python loop
      scale.NAME.N                               seconds per call
      acc.best.LABEL.causal / .offline           problems where best
      acc.gm.LABEL                               velocity RMSE / BD, geometric mean
      om.N.KIND.wins / .total / .gm / .awins / .atotal / .agm   order-matched
            (KIND: all, classic, homog)
    """
    v: dict[str, str] = {}
    c = res.get("c") or {}
    for m in c.get("methods", []):
        k = f"c.{m['method']}.{m['dtype']}"
        v[k + ".r1"] = num(_med(m["ratio_1ch_over_dependent_floor"]))
        v[k + ".r8"] = num(_med(m["ratio_8ch_over_independent_floor"]))
        v[k + ".ns1"] = num(_med(m["layouts"]["process_1ch"]["ns_per_sample"]))
        v[k + ".ns8"] = num(_med(m["layouts"]["interleaved_8ch"]["ns_per_sample"]))
        v[k + ".step8"] = num(_med(m["layouts"]["steps_interleaved_8ch"]["ns_per_sample"]))
        v[k + ".planar8"] = num(_med(m["layouts"]["planar_8ch"]["ns_per_sample"]))
        v[k + ".sd"] = f"{m['share_sd']:.2f}"
    for key, f in (c.get("floors") or {}).items():
        name, dt = key.split("/")
        v[f"floor.{name}.{dt}"] = num(_med(f))
    fam = c.get("family") or {}
    met = total = 0
    for x in fam.get("cases", []):
        k = f"fam.{x['scheme']}.{x['order']}.{x['dtype']}"
        v[k + ".r"] = num(_med(x["ratio_process_over_floor"]))
        v[k + ".ns"] = num(_med(x["process_ns"]))
        v[k + ".step"] = num(_med(x["ratio_step_over_floor"]))
        v[k + ".minmin"] = num(x["ratio_min_process_over_min_floor"])
        if "target" in x:
            total += 1
            met += bool(x["meets_target"])
    for sch in ("euler", "taylor", "implicit", "sihd", "filtering", "equivalent"):
        for dt in ("float64", "float32"):
            rs = [_med(x["ratio_process_over_floor"]) for x in fam.get("cases", [])
                  if x["scheme"] == sch and x["dtype"] == dt]
            if rs:
                v[f"fam.{sch}.{dt}.rmax"] = num(max(rs))
                v[f"fam.{sch}.{dt}.rmin"] = num(min(rs))
    v["fam.target.met"], v["fam.target.total"] = str(met), str(total)
    for b in res.get("batch", []):
        k = f"batch.{b['method']}.{b['n']:.0e}".replace("+0", "")
        if "ratio_python_over_c_fresh" in b:
            v[k + ".fresh"] = num(_med(b["ratio_python_over_c_fresh"]))
        if "ratio_python_out_over_c" in b:
            v[k + ".out"] = num(_med(b["ratio_python_out_over_c"]))
        v[k + ".cfresh"] = num(_med(b.get("c_fresh_ns_per_sample", {})))
        v[k + ".creused"] = num(_med(b.get("c_ns_per_sample", {})))
    c_step = {m["method"]: _med(m["layouts"]["step_1ch"]["ns_per_sample"])
              for m in c.get("methods", []) if m["dtype"] == "float64"}
    for st_ in res.get("streaming", []):
        v[f"stream.{st_['method']}"] = num(_med(st_["ns_per_call"]))
        if st_["method"] in c_step:
            v[f"stream.{st_['method']}.x"] = num(_med(st_["ns_per_call"]) / c_step[st_["method"]], 2)
    for p_ in res.get("python_loop", []):
        if "speedup" in p_:
            k = f"pyloop.{p_['method']}.{p_['n']:.0e}".replace("+0", "")
            v[k + ".ns"] = num(_med(p_["python_loop_ns_per_sample"]))
            v[k + ".speedup"] = num(_med(p_["speedup"]))
    for r in res.get("scaling", []):
        for n, t in r["seconds"].items():
            v[f"scale.{r['name']}.{int(n):.0e}".replace("+0", "")] = num(_med(t), 2)
        if r["loglog_slope"] is not None:
            v[f"scale.{r['name']}.slope"] = num(r["loglog_slope"], 2)
    acc = res.get("accuracy")
    if acc:
        rows = [r for r in acc["rows"] if "rmse" in r]
        bd = {r["problem"]: r for r in rows if r["estimator"] == "homodiff bd"}
        labels = {_label(r) for r in rows}
        for lab in labels:
            for causal, cl in ((True, "causal"), (False, "offline")):
                v[f"acc.best.{lab}.{cl}"] = "0"
            rv = [_med(r["rmse"]) / _med(bd[r["problem"]]["rmse"]) for r in rows
                  if _label(r) == lab and r["problem"] in bd]
            v[f"acc.gm.{lab}"] = num(_gmean(rv))
            ra = [_med(r["acc_rmse"]) / _med(bd[r["problem"]]["acc_rmse"]) for r in rows
                  if _label(r) == lab and r["problem"] in bd and r["acc_rmse"].get("n")]
            v[f"acc.agm.{lab}"] = num(_gmean(ra)) if ra else "n/a"
        for causal, cl in ((True, "causal"), (False, "offline")):
            for prob in acc["problems"]:
                cand = [r for r in rows if r["problem"] == prob and r["causal"] == causal
                        and _med(r["rmse"]) == _med(r["rmse"])]
                if cand:
                    lab = _label(min(cand, key=lambda r: _med(r["rmse"])))
                    v[f"acc.best.{lab}.{cl}"] = str(int(v[f"acc.best.{lab}.{cl}"]) + 1)
        om = order_matched(acc)
        for n in (2, 3):
            for kind, sel in (("all", lambda x: True),
                              ("classic", lambda x: x["kind"] not in HOMOGENEITY_KINDS),
                              ("homog", lambda x: x["kind"] in HOMOGENEITY_KINDS),
                              ("h1", lambda x: x["h"] == 1e-3), ("h10", lambda x: x["h"] == 1e-2),
                              ("classic.h1", lambda x: x["kind"] not in HOMOGENEITY_KINDS and x["h"] == 1e-3),
                              ("classic.h10", lambda x: x["kind"] not in HOMOGENEITY_KINDS and x["h"] == 1e-2)):
                xs = [x for x in om if x["order"] == n and sel(x)]
                rv = [x["ratio_v"] for x in xs if x["ratio_v"] == x["ratio_v"]]
                ra = [x["ratio_a"] for x in xs if x["ratio_a"] == x["ratio_a"]]
                k = f"om.{n}.{kind}"
                v[k + ".wins"], v[k + ".total"] = str(sum(r < 1 for r in rv)), str(len(rv))
                v[k + ".gm"] = num(_gmean(rv))
                v[k + ".awins"], v[k + ".atotal"] = str(sum(r < 1 for r in ra)), str(len(ra))
                v[k + ".agm"] = num(_gmean(ra))
                v[k + ".vmin"] = num(min(rv)) if rv else "n/a"
                v[k + ".vmax"] = num(max(rv)) if rv else "n/a"
                v[k + ".amin"] = num(min(ra)) if ra else "n/a"
                v[k + ".amax"] = num(max(ra)) if ra else "n/a"
            for x in om:
                if x["order"] == n:
                    v[f"om.{n}.{x['problem']}.v"] = num(x["ratio_v"])
                    v[f"om.{n}.{x['problem']}.a"] = num(x["ratio_a"])
            for kind in HOMOGENEITY_KINDS:
                for hh, hl in ((1e-3, "h1"), (1e-2, "h10")):
                    xs = [x for x in om if x["order"] == n and x["kind"] == kind and x["h"] == hh]
                    if xs:
                        v[f"om.{n}.{kind}.{hl}.v"] = num(xs[0]["ratio_v"])
                        v[f"om.{n}.{kind}.{hl}.a"] = num(xs[0]["ratio_a"])
    _more_note_values(v, res)
    v["seconds"] = f"{res.get('seconds', math.nan):.0f}"
    la = res.get("machine", {}).get("load_average_1_5_15min")
    le = res.get("machine", {}).get("load_average_at_end")
    v["load.start"] = num(la[0], 2) if la else "n/a"
    v["load.end"] = num(le[0], 2) if le else "n/a"
    return v


def _more_note_values(v: dict, res: dict) -> None:
    """The figures the notes used to type by hand (issue 17). Keys:
      run.commit                                  commit the run measured
      c.METHOD.DTYPE.ns1min / .ns1max             one channel, range over repetitions, ns
      fam.floor.DTYPE.min / .max                  family part's floor medians, ns
      fam.sihd.inside_all.o2pct                   largest share inside all projectors
                                                  at orders >= 2, in %
      acc.problems                                number of accuracy problems
      acc.maxlag                                  the lag search's bound, ms
      acc.seedlag.late / .ahead / .total          E2D, SIDES, SIDP, SIDMP with the seeds'
                                                  gains: (method, problem) pairs at the
                                                  bound, late or ahead, of all
      acc.lag.GROUP.min / .max                    per-estimator median lags, ms (GROUP:
                                                  famahead = family taylor, filtering,
                                                  sihd; famimplicit; linear = the
                                                  order-matched peers)
      om.vjump.margin.min / .max                  1 - ratio on vjump, orders 2-3, both h, %
      om.2.h10.lagged / .lag.fam / .lag.lin       order 2 at 10 ms: problems where the
                                                  homogeneous lag exceeds the linear one,
                                                  and their median lags, ms
    """
    commit = (res.get("machine") or {}).get("git_commit")
    if commit:
        v["run.commit"] = str(commit)[:7]
    c = res.get("c") or {}
    for m in c.get("methods", []):
        s = m["layouts"]["process_1ch"]["ns_per_sample"]
        if isinstance(s, dict) and "min" in s:
            v[f"c.{m['method']}.{m['dtype']}.ns1min"] = num(s["min"])
            v[f"c.{m['method']}.{m['dtype']}.ns1max"] = num(s["max"])
    fam = c.get("family") or {}
    for dt in ("float64", "float32"):
        fl = [_med(x["floor_ns"]) for x in fam.get("cases", []) if x["dtype"] == dt]
        if fl:
            v[f"fam.floor.{dt}.min"], v[f"fam.floor.{dt}.max"] = num(min(fl)), num(max(fl))
    sh = [x["share_inside_all"] for x in fam.get("cases", [])
          if x["scheme"] == "sihd" and x["order"] >= 2 and x.get("share_inside_all") is not None]
    if sh:
        v["fam.sihd.inside_all.o2pct"] = num(100 * max(sh), 2)
    acc = res.get("accuracy")
    if not acc:
        return
    rows = [r for r in acc["rows"] if "rmse" in r]
    v["acc.problems"] = str(len(acc["problems"]))
    bound = acc.get("max_lag_s")
    seed = [_med(r["lag"]) for r in rows if r.get("params_kind") == "seed"
            and r["estimator"] in ("homodiff e2d", "homodiff sides", "homodiff sidp", "homodiff sidmp")]
    seed = [x for x in seed if x == x]
    if seed and bound:
        v["acc.maxlag"] = num(1e3 * bound)
        v["acc.seedlag.late"] = str(sum(x >= bound * (1 - 1e-9) for x in seed))
        v["acc.seedlag.ahead"] = str(sum(x <= -bound * (1 - 1e-9) for x in seed))
        v["acc.seedlag.total"] = str(len(seed))
    groups = {"famahead": lambda e: e.startswith("family ") and not e.startswith("family implicit"),
              "famimplicit": lambda e: e.startswith("family implicit"),
              "linear": lambda e: e in {p for ps in LINEAR_PEERS.values() for p in ps}}
    for g, sel in groups.items():
        meds = [_nanmedian([_med(r["lag"]) for r in rows if r["estimator"] == e])
                for e in sorted({r["estimator"] for r in rows if sel(r["estimator"])})]
        meds = [x for x in meds if x == x]
        if meds:
            v[f"acc.lag.{g}.min"], v[f"acc.lag.{g}.max"] = num(1e3 * min(meds)), num(1e3 * max(meds))
    om = order_matched(acc)
    vj = [100 * (1 - x["ratio_v"]) for x in om if x["kind"] == "vjump" and x["ratio_v"] == x["ratio_v"]]
    if vj:
        v["om.vjump.margin.min"], v["om.vjump.margin.max"] = num(min(vj), 2), num(max(vj), 2)
    xs = [x for x in om if x["order"] == 2 and x["h"] == 1e-2 and x["fam_v"] and x["lin_v"]]
    if xs:
        v["om.2.h10.lagged"] = str(sum(_med(x["fam_v"]["lag"]) > _med(x["lin_v"]["lag"]) for x in xs))
        v["om.2.h10.lag.fam"] = num(1e3 * _nanmedian([_med(x["fam_v"]["lag"]) for x in xs]))
        v["om.2.h10.lag.lin"] = num(1e3 * _nanmedian([_med(x["lin_v"]["lag"]) for x in xs]))


def fill_notes(text: str, res: dict) -> str:
    """Replaces every {{key}} of the notes by the run's figure (note_values);
    an unknown key is shown as '{{key}}?' so that it is seen, not hidden."""
    import re
    vals = note_values(res)
    return re.sub(r"\{\{([^{}]+)\}\}",
                  lambda m: vals.get(m.group(1).strip(), "{{" + m.group(1) + "}}?"), text)


def _findings(res):
    out = ["## What we found\n\n"]
    if NOTES.exists() and not res["smoke"]:
        out.append(fill_notes(NOTES.read_text(encoding="utf-8").strip(), res) + "\n\n")
    else:
        out.append("(Smoke run: figures too small to interpret.)\n\n")
    return "".join(out)


def markdown(res: dict) -> str:
    parts = [_header(res), _findings(res), _targets(res), _c(res), _family_c(res), _python(res), _scaling(res),
             _accuracy(res),
             "\nRaw figures of every repetition: benchmarks.json. Reproduce: `python -m bench` "
             "from the repository root (the package installed; pynumdiff and derivative optional).\n"]
    return "\n".join(p for p in parts if p)
