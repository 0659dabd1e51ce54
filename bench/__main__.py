"""`python -m bench`: the benchmarks of homodiff (issue 6).

    python -m bench                    full run (about 10 minutes on 2 cores),
                                       writes docs/benchmarks.md and .json
    python -m bench --smoke --out DIR  seconds: every code path, tiny sizes,
                                       one repetition; exit status 1 on error
    python -m bench --large            also batch SIHD-2 over 10^8 samples

Peers (pynumdiff, derivative) are optional: absent ones are reported as such.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _config(args) -> dict:
    if args.smoke:
        return {"c_n": 2048, "c_reps": 1, "c_n_mem": 1 << 16,
                "batch_cases": [("bd", 20000), ("sihd2", 20000)], "batch_reps": 1,
                "batch_reps_large": 1, "batch_inner": 1, "batch_inner_large": 1,
                "stream_n": 2000, "stream_reps": 1, "pyloop_n": [300], "pyloop_reps": 1,
                "guard_n": 300, "peer_sizes": [500, 1000], "peer_reps": 1, "peer_budget": 1.0,
                "accuracy_workers": 1}
    reps = args.reps or 7
    cases = [("bd", 10**6), ("bd", 10**7), ("bd", 10**8), ("sihd2", 10**6), ("sihd2", 10**7)]
    if args.large:
        cases.append(("sihd2", 10**8))
    return {"c_n": 131072, "c_reps": reps, "c_n_mem": 1 << 24,
            # batch: 11 repetitions up to 10^7 samples (a call is milliseconds there,
            # and the cache state left by the other side moves single figures by
            # +-25 %), 5 at 10^8 (seconds per call); the pure-Python loop at 10^5
            # samples (call overhead not amortised) and at 10^6
            "batch_cases": cases, "batch_reps": 5 if reps <= 5 else 11,
            "batch_reps_large": 3 if reps <= 5 else 5,
            # reused outputs: 5 passes per repetition, the median (3 at 10^8)
            "batch_inner": 5, "batch_inner_large": 3,
            "stream_n": 200000, "stream_reps": 5, "pyloop_n": [100000, 1000000], "pyloop_reps": 3,
            "guard_n": 5000, "peer_sizes": [1000, 10000, 100000, 1000000], "peer_reps": 3,
            "peer_budget": 8.0, "accuracy_workers": 2}


def _clean(o):
    """JSON-safe: non-finite floats become None, numpy scalars plain."""
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if hasattr(o, "item") and not isinstance(o, (str, bytes)):
        try:
            o = o.item()
        except (ValueError, TypeError):
            return str(o)
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--smoke", action="store_true", help="tiny sizes, 1 repetition (CI)")
    ap.add_argument("--out", type=Path, default=None,
                    help="output folder for benchmarks.md/.json (default: docs/ for a full run, "
                         "a temporary folder for --smoke)")
    ap.add_argument("--reps", type=int, default=None, help="repetitions of the C suite (default 7)")
    ap.add_argument("--large", action="store_true", help="also SIHD-2 batch over 10^8 samples")
    ap.add_argument("--skip", action="append", default=[],
                    choices=["c", "python", "peers", "accuracy"], help="leave a part out")
    ap.add_argument("--build-dir", type=Path, default=None, help="CMake build folder for bench/c")
    ap.add_argument("--report-only", type=Path, default=None, metavar="JSON",
                    help="rewrite benchmarks.md from a benchmarks.json of an earlier run "
                         "(e.g. after editing bench/notes.md); measures nothing")
    args = ap.parse_args(argv)
    if args.report_only is not None:
        from . import report
        res = json.loads(args.report_only.read_text(encoding="utf-8"))
        md = (args.out or args.report_only.parent) / "benchmarks.md"
        md.parent.mkdir(parents=True, exist_ok=True)
        md.write_text(report.markdown(res), encoding="utf-8")
        print(f"wrote {md}")
        return 0
    if args.reps is not None and args.reps < 1:
        ap.error("--reps must be >= 1")
    out = args.out or (Path(tempfile.mkdtemp(prefix="homodiff-bench-")) if args.smoke else ROOT / "docs")
    out.mkdir(parents=True, exist_ok=True)
    cfg = _config(args)
    t_all = time.perf_counter()

    def log(msg):
        print(msg, flush=True)

    from . import cbench, env, peers, pyspeed, report

    result = {"command": "python -m bench" + (" --smoke" if args.smoke else "")
              + (" --large" if args.large else ""),
              "smoke": args.smoke, "config": cfg, "machine": env.machine(str(ROOT)),
              "peers_available": peers.availability()}
    try:
        import homodiff  # noqa: F401 - the package must be installed
    except ImportError as exc:
        print(f"bench: the homodiff package is not importable ({exc}); install it first "
              "(pip install .)", file=sys.stderr)
        return 1
    try:
        with tempfile.TemporaryDirectory(prefix="homodiff-bench-") as tmp:
            tmp = Path(tmp)
            exe = None
            if "c" not in args.skip or "python" not in args.skip:
                log("== C: build bench/c")
                exe = cbench.build(args.build_dir or tmp / "build", log=log)
            if "c" not in args.skip:
                log(f"== C: suite (n = {cfg['c_n']} per channel, {cfg['c_reps']} repetitions)")
                result["c"] = cbench.run_suite(exe, cfg["c_n"], cfg["c_reps"], cfg["c_n_mem"])
            if "python" not in args.skip:
                log("== Python: accuracy guard, batch vs C loop, streaming, pure-Python loop")
                result["accuracy_guard"] = pyspeed.accuracy_guard(cfg["guard_n"], log=log)
                result["batch"] = []
                for large in (False, True):
                    part = [c for c in cfg["batch_cases"] if (c[1] >= 10**8) == large]
                    if part:
                        result["batch"] += pyspeed.batch_vs_c(
                            exe, part, cfg["batch_reps_large" if large else "batch_reps"], tmp,
                            log=log, inner=cfg["batch_inner_large" if large else "batch_inner"])
                result["streaming"] = pyspeed.streaming(["bd", "sihd2"], cfg["stream_n"],
                                                        cfg["stream_reps"], log=log)
                result["python_loop"] = []
                for n_loop in cfg["pyloop_n"]:
                    result["python_loop"] += pyspeed.python_loop(["bd", "sihd2"], n_loop,
                                                                 cfg["pyloop_reps"], log=log)
            if "peers" not in args.skip:
                log("== Speed as n grows, on the same arrays")
                result["scaling"] = peers.speed_scaling(cfg["peer_sizes"], cfg["peer_reps"],
                                                        cfg["peer_budget"], log=log)
            if "accuracy" not in args.skip:
                from . import accuracy
                log("== Accuracy on the problem set")
                result["accuracy"] = accuracy.run(args.smoke, log=log,
                                                  workers=cfg["accuracy_workers"])
    except Exception as exc:  # noqa: BLE001 - any failure fails the run
        traceback.print_exc()
        print(f"bench: FAILED: {exc}", file=sys.stderr)
        return 1
    result["seconds"] = time.perf_counter() - t_all
    result["machine"]["load_average_at_end"] = env.load_average()
    result = _clean(result)
    (out / "benchmarks.json").write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    (out / "benchmarks.md").write_text(report.markdown(result), encoding="utf-8")
    log(f"== wrote {out / 'benchmarks.md'} and {out / 'benchmarks.json'} "
        f"({result['seconds']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
