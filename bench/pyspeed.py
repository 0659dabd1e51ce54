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


def _numpy_hugepage() -> int:
    """numpy's huge-page advice for large allocations (1 on, 0 off): the C
    loop's fresh outputs are allocated the same way."""
    try:
        from numpy._core import multiarray
        return int(bool(multiarray._get_madvise_hugepage()))
    except (ImportError, AttributeError):  # not Linux / another numpy layout
        return 0


def _warm_fresh(n: int) -> None:
    """Allocates, touches and frees two blocks the size of the outputs (2 n
    float64), as bench_core's loop does before its timed fresh allocation,
    so that the timed allocation sees the steady state of repeated calls
    whatever ran before: glibc's mmap threshold raised by the first free
    (below 32 MiB the next blocks come from the resident heap), and recently
    freed pages (on a VM that reports free pages to the host, memory freed
    seconds ago costs a host fault at its next first touch)."""
    for _ in range(2):
        w = np.empty(2 * n)
        w.fill(0.0)
        del w


def batch_vs_c(exe: Path, cases: list[tuple[str, int]], reps: int, tmpdir: Path,
               log=print, warm: bool = True, inner: int = 1) -> list[dict]:
    """For each (method, n): per repetition, the C loop (hd_diff_f64_process,
    one subprocess, one rep) then homodiff.differentiate on the same array,
    allocating its outputs, then with caller-owned outputs (``out=``).

    Two like-for-like pairs, each ratio taken within one repetition:
    * fresh: the Python call allocates its outputs (numpy) and touches their
      pages for the first time; the C loop does the same (allocated like
      numpy, with numpy's huge-page advice, first touch timed);
    * reused: ``differentiate(..., out=(z1, z2))`` into preallocated, already
      touched arrays against the C loop into reused, touched outputs; each
      side runs ``inner`` such calls per repetition and reports their median
      (the steady state of repeated calls, less dependent on what the other
      side left in the caches).
    With ``warm`` (default), both fresh allocations are preceded by touching
    and freeing a block of the same size (see _warm_fresh), so that neither
    side's figure depends on the order of the runs. The target is judged on
    both pairs; the velocities are compared with the C loop's at probe
    points (bitwise)."""
    import homodiff

    hugepage = _numpy_hugepage()
    rows = []
    for method, n in cases:
        params = seed_params(method)
        h = seed_h(method)
        y = bench_signal(method, n)
        path = tmpdir / f"batch_{method}_{n}.f64"
        y.tofile(path)
        # caller-owned outputs, touched once before the repetitions
        z1 = np.empty(n)
        z2 = np.empty(n)
        z1.fill(0.0)
        z2.fill(0.0)
        c_ns, c_fresh_ns, py_ns, py_out_ns, probe_ok = [], [], [], [], True
        vm_thp, vm_compact = [], []
        try:
            for r in range(reps):
                res = cbench._run_json(
                    [str(exe), "loop", method, str(path), str(n), "1", repr(h),
                     *(repr(float(params.get(k, d))) for k, d in
                       (("lambda1", 0.0), ("lambda2", 0.0), ("mu", 1.0), ("alpha", 1.0),
                        ("theta", 0.0))), str(hugepage), str(int(warm)), str(inner)], timeout=3600)
                c_ns.append(res["ns_per_sample"][0])
                c_fresh_ns.append(res["ns_per_sample_fresh"][0])
                vm_thp.append(res["fresh_vmstat"]["thp_fault_alloc"][0])
                vm_compact.append(res["fresh_vmstat"]["compact_stall"][0])
                idx = np.asarray(res["probe_index"], dtype=np.int64)
                probe = np.asarray(res["probe_velocity"])
                if warm:
                    _warm_fresh(n)
                dt, out = _time(homodiff.differentiate, y, h, method=method, **params)
                py_ns.append(dt * 1e9 / n)
                if not np.array_equal(np.asarray(out.velocity)[idx], probe):
                    probe_ok = False
                del out
                inner_ns = []
                for _ in range(inner):
                    dt, out = _time(homodiff.differentiate, y, h, method=method, **params,
                                    out=(z1, z2))
                    inner_ns.append(dt * 1e9 / n)
                py_out_ns.append(float(np.median(inner_ns)))
                if out.velocity is not z2 or not np.array_equal(z2[idx], probe):
                    probe_ok = False
                del out
        finally:
            path.unlink(missing_ok=True)
        del z1, z2
        row = {"method": method, "n": n, "c_ns_per_sample": summary(c_ns),
               "c_fresh_ns_per_sample": summary(c_fresh_ns),
               "python_ns_per_sample": summary(py_ns),
               "python_out_ns_per_sample": summary(py_out_ns),
               "ratio_python_over_c": ratio_summary(py_ns, c_ns),
               "ratio_python_over_c_fresh": ratio_summary(py_ns, c_fresh_ns),
               "ratio_python_out_over_c": ratio_summary(py_out_ns, c_ns),
               "outputs_equal_at_probes": probe_ok, "hugepage_advice": hugepage,
               "warm_fresh": bool(warm), "c_fresh_thp_fault_alloc": vm_thp,
               "c_fresh_compact_stall": vm_compact, "raw_c": c_ns,
               "raw_c_fresh": c_fresh_ns, "raw_python": py_ns, "raw_python_out": py_out_ns}
        row["meets_target"] = row["ratio_python_over_c_fresh"]["median"] <= TARGET_BATCH_OVER_C
        row["meets_target_out"] = row["ratio_python_out_over_c"]["median"] <= TARGET_BATCH_OVER_C
        log(f"  batch {method} n={n:.0e}: C {row['c_fresh_ns_per_sample']['median']:.3g} ns fresh "
            f"/ {row['c_ns_per_sample']['median']:.3g} reused; Python "
            f"{row['python_ns_per_sample']['median']:.3g} allocating / "
            f"{row['python_out_ns_per_sample']['median']:.3g} out= ns/sample; ratios "
            f"fresh {row['ratio_python_over_c_fresh']['median']:.3f}, "
            f"out=/reused {row['ratio_python_out_over_c']['median']:.3f}")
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


def python_loop(methods: list[str], n: int, reps: int, log=print, inner: int = 5) -> list[dict]:
    """The plain-Python transcription (tests/reference_impl.py) against the
    package's batch call on the same n samples, per repetition. The package
    call allocates its outputs after the same warm-up as in batch_vs_c
    (_warm_fresh): right after the loop, which runs for seconds, its first
    touch would otherwise land on memory the VM has handed back to the host
    (see bench/notes.md), a cost of the machine, not of either side. The
    package figure of a repetition is the median of ``inner`` consecutive
    calls: one call over 10^5 samples lasts well under a millisecond and the
    first one after the loop starts with the loop's data in the caches (the
    loop, tens of milliseconds to seconds, is its own steady state)."""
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
            _warm_fresh(n)
            inner_ns = []
            for _ in range(inner):
                dt, _ = _time(homodiff.differentiate, y, h, method=method, **params)
                inner_ns.append(dt * 1e9 / n)
            pkg_ns.append(float(np.median(inner_ns)))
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
