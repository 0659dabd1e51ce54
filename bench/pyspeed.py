"""Speed of the Python package: batch `homodiff.differentiate` against the C
loop on the same array, the per-call cost of the streaming `update`, and a
pure-Python loop of the same recursion (tests/reference_impl.py, the
test-only transcription) -- plus a guard that the C results match that
transcription to 1e-12 relative on the benchmark signals."""
from __future__ import annotations

import importlib.util
import math
import sys
import time
from pathlib import Path

import numpy as np

from . import cbench
from .params import METHODS, seed_h, seed_params
from .stats import ratio_summary, summary

ROOT = Path(__file__).resolve().parent.parent

# Issue 6 targets.
TARGET_BATCH_OVER_C = 1.10      # batch within 10 % of the C loop at >= 1e6 samples
TARGET_PY_LOOP_SPEEDUP = 100.0  # package at least 100x faster than a Python loop
# The C core may use a faster power identity but must match the literal
# transcription to this relative (normwise) tolerance (issue 6, task brief).
ACCURACY_RTOL = 1e-12

STREAM_CLASS = {"bd": "BD", "e2d": "E2D", "implicit": "Implicit", "sides": "SIDES",
                "sidl": "SIDL", "sidp": "SIDP", "sidmp": "SIDMP", "sihd1": "SIHD1",
                "sihd2": "SIHD2"}


def bench_signal(method: str, n: int, seed: int = 0) -> np.ndarray:
    """The recording a method is timed on (the same kinds bench_core.c
    synthesises): CRAFT-like motor angle (two sines, 1e-3 rad noise, 4096
    count encoder) at 1 ms, or the pneumatic seed's 0.04 sin(0.15 t) m with
    1e-5 m noise at 0.2 ms."""
    rng = np.random.default_rng(seed)
    h = seed_h(method)
    t = np.arange(n, dtype=np.float64) * h
    if h == 1e-3:
        y = 10.0 * np.sin(2 * np.pi * 0.2 * t) + np.sin(2 * np.pi * 1.3 * t)
        y += 1e-3 * rng.standard_normal(n)
        q = 2 * np.pi / 4096
        np.round(y / q, out=y)
        y *= q
    else:
        y = 0.04 * np.sin(0.15 * t) + 1e-5 * rng.standard_normal(n)
    return y


def load_transcription():
    """tests/reference_impl.py (plain-Python transcription), or None."""
    path = ROOT / "tests" / "reference_impl.py"
    if not path.exists():
        return None
    spec = importlib.util.spec_from_file_location("_bench_reference_impl", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def _time(fn, *args, **kw) -> tuple[float, object]:
    t0 = time.perf_counter()
    out = fn(*args, **kw)
    return time.perf_counter() - t0, out


def batch_vs_c(exe: Path, cases: list[tuple[str, int]], reps: int, tmpdir: Path,
               log=print) -> list[dict]:
    """For each (method, n): per repetition, the C loop (hd_diff_f64_process,
    one subprocess, one rep) then homodiff.differentiate on the same array.
    The C loop is timed twice: with fresh output buffers (malloc + first
    touch of the pages timed, as the Python call must allocate its outputs:
    the fair comparison) and with reused, already touched ones (the kernel
    alone). Both ratios are reported; the target is judged on the fair one.
    The outputs are compared at probe points (bitwise)."""
    import homodiff

    rows = []
    for method, n in cases:
        params = seed_params(method)
        h = seed_h(method)
        y = bench_signal(method, n)
        path = tmpdir / f"batch_{method}_{n}.f64"
        y.tofile(path)
        c_ns, c_fresh_ns, py_ns, probe_ok = [], [], [], True
        try:
            for r in range(reps):
                res = cbench._run_json(
                    [str(exe), "loop", method, str(path), str(n), "1", repr(h),
                     *(repr(float(params.get(k, d))) for k, d in
                       (("lambda1", 0.0), ("lambda2", 0.0), ("mu", 1.0), ("alpha", 1.0),
                        ("theta", 0.0)))], timeout=3600)
                c_ns.append(res["ns_per_sample"][0])
                c_fresh_ns.append(res["ns_per_sample_fresh"][0])
                dt, out = _time(homodiff.differentiate, y, h, method=method, **params)
                py_ns.append(dt * 1e9 / n)
                v = np.asarray(out.velocity)
                idx = np.asarray(res["probe_index"], dtype=np.int64)
                if not np.array_equal(v[idx], np.asarray(res["probe_velocity"])):
                    probe_ok = False
                del out, v
        finally:
            path.unlink(missing_ok=True)
        row = {"method": method, "n": n, "c_ns_per_sample": summary(c_ns),
               "c_fresh_ns_per_sample": summary(c_fresh_ns),
               "python_ns_per_sample": summary(py_ns),
               "ratio_python_over_c": ratio_summary(py_ns, c_ns),
               "ratio_python_over_c_fresh": ratio_summary(py_ns, c_fresh_ns),
               "outputs_equal_at_probes": probe_ok, "raw_c": c_ns, "raw_c_fresh": c_fresh_ns,
               "raw_python": py_ns}
        row["meets_target"] = row["ratio_python_over_c_fresh"]["median"] <= TARGET_BATCH_OVER_C
        row["meets_target_reused"] = row["ratio_python_over_c"]["median"] <= TARGET_BATCH_OVER_C
        log(f"  batch {method} n={n:.0e}: C {row['c_fresh_ns_per_sample']['median']:.3g} ns fresh "
            f"/ {row['c_ns_per_sample']['median']:.3g} reused, "
            f"Python {row['python_ns_per_sample']['median']:.3g} ns/sample, "
            f"ratio {row['ratio_python_over_c_fresh']['median']:.3f} / "
            f"{row['ratio_python_over_c']['median']:.3f}")
        if not probe_ok:
            raise cbench.BenchError(f"batch {method} n={n}: Python outputs differ from the C loop")
        rows.append(row)
    return rows


def streaming(methods: list[str], n: int, reps: int, log=print) -> list[dict]:
    """Per-call cost of `update(y)` with a Python float (one channel)."""
    import homodiff

    rows = []
    for method in methods:
        params = seed_params(method)
        h = seed_h(method)
        ys = bench_signal(method, n).tolist()
        cls = getattr(homodiff, STREAM_CLASS[method])
        ns = []
        for _ in range(reps):
            obj = cls(h=h, **params)
            upd = obj.update
            t0 = time.perf_counter()
            for v in ys:
                upd(v)
            ns.append((time.perf_counter() - t0) * 1e9 / n)
        rows.append({"method": method, "n": n, "ns_per_call": summary(ns), "raw": ns})
        log(f"  streaming {method}: {rows[-1]['ns_per_call']['median']:.0f} ns/call")
    return rows


def python_loop(methods: list[str], n: int, reps: int, log=print) -> list[dict]:
    """The plain-Python transcription (tests/reference_impl.py) against the
    package's batch call on the same n samples, per repetition."""
    import homodiff

    ref = load_transcription()
    if ref is None:
        return [{"method": m, "skipped": "tests/reference_impl.py not found"} for m in methods]
    rows = []
    for method in methods:
        params = seed_params(method)
        h = seed_h(method)
        y = bench_signal(method, n)
        yl = y.tolist()
        rp = {"h": h, **params}
        py_ns, pkg_ns = [], []
        for _ in range(reps):
            dt, _ = _time(ref.run, method, rp, yl)
            py_ns.append(dt * 1e9 / n)
            dt, _ = _time(homodiff.differentiate, y, h, method=method, **params)
            pkg_ns.append(dt * 1e9 / n)
        row = {"method": method, "n": n, "python_loop_ns_per_sample": summary(py_ns),
               "package_ns_per_sample": summary(pkg_ns),
               "speedup": ratio_summary(py_ns, pkg_ns)}
        row["meets_target"] = row["speedup"]["median"] >= TARGET_PY_LOOP_SPEEDUP
        rows.append(row)
        log(f"  pure-Python {method}: {row['python_loop_ns_per_sample']['median']:.0f} ns/sample, "
            f"package {row['package_ns_per_sample']['median']:.1f}, speedup {row['speedup']['median']:.0f}x")
    return rows


def accuracy_guard(n: int, log=print) -> list[dict]:
    """Every method with its seed parameters on its benchmark signal: the
    largest |C - transcription| relative to the largest |transcription|, for
    position and velocity. Fails the run above ACCURACY_RTOL."""
    import homodiff

    ref = load_transcription()
    if ref is None:
        return [{"skipped": "tests/reference_impl.py not found"}]
    rows, bad = [], []
    for method in METHODS:
        params = seed_params(method)
        h = seed_h(method)
        y = bench_signal(method, n, seed=7)
        z1r, z2r = (np.asarray(a) for a in ref.run(method, {"h": h, **params}, y.tolist()))
        out = homodiff.differentiate(y, h, method=method, **params)
        e1 = float(np.max(np.abs(np.asarray(out.position) - z1r)) / max(np.max(np.abs(z1r)), 1e-300))
        e2 = float(np.max(np.abs(np.asarray(out.velocity) - z2r)) / max(np.max(np.abs(z2r)), 1e-300))
        ok = e1 <= ACCURACY_RTOL and e2 <= ACCURACY_RTOL
        rows.append({"method": method, "n": n, "rel_err_position": e1, "rel_err_velocity": e2,
                     "within_1e-12": ok})
        if not ok:
            bad.append(f"{method}: position {e1:.2e}, velocity {e2:.2e}")
    log("  accuracy guard (C vs transcription): " + ("all within 1e-12" if not bad else "; ".join(bad)))
    if bad:
        raise cbench.BenchError("C core differs from the transcription by more than 1e-12: " + "; ".join(bad))
    return rows
