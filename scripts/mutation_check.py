"""Mutation check of the test suite (issue 17): plants known bugs, one at a
time, in a scratch copy of the package, and expects tests to fail on each.

    python scripts/mutation_check.py              # control run, then every mutant
    python scripts/mutation_check.py -k cli       # the mutants whose name or kind contains "cli"
    python scripts/mutation_check.py --list       # the bug list, nothing run

The working tree is never edited. ``src/homodiff`` is copied to a temporary
folder together with the compiled extension(s) of the installed package, the
bug is planted in the copy, and pytest runs that mutant's tests (a targeted
subset of tests/, listed with each bug, so that the whole check takes minutes)
in a subprocess whose ``PYTHONPATH`` starts with the copy. A
``sitecustomize.py`` in the copy removes an editable install's import
redirection, so the test process *and* the ``python -m homodiff``
subprocesses the CLI tests start all import the mutant.

First a control run: every selected test on an unmodified copy must pass
(otherwise a "caught" would mean nothing). Then one line per mutant, and the
figure "caught C / planted P". Exit status 0 when every mutant is caught,
1 when one survives, cannot be planted (its original text is not found
exactly once: update MUTANTS) or gives a pytest error instead of a failing
test. tests/test_mutation_list.py checks that every original snippet is
still present exactly once, so the list cannot rot silently.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "src" / "homodiff"

# Test selections (files or pytest node ids, relative to the repository).
GOLDEN = ("tests/test_reproduce_golden.py", "tests/test_reproduce.py")
METRICS = ("tests/test_metrics.py", "tests/test_metrics_selection.py")
SIM_CRAFT = ("tests/test_sim_craft.py",)
SIM_PNEU = ("tests/test_sim_pneumatic.py",)
CLI_COMPARE = ("tests/test_cli.py::test_compare_json_matches_the_metrics",
               "tests/test_cli_data.py::test_compare_reads_ns_stamps_exactly_and_applies_the_duplicate_policy",
               "tests/test_cli_compare.py", "tests/test_cli_printed_metrics.py")
CLI_RUN = ("tests/test_cli.py::test_every_format_gives_the_package_result",
           "tests/test_cli.py::test_order2_stage2_parameters_and_config")
CLI_DEMO = ("tests/test_cli.py::test_demo", "tests/test_cli_printed_metrics.py")


@dataclass(frozen=True)
class Mutant:
    name: str
    kind: str            # reproduction | metrics | cli | sim
    path: str            # file, relative to the repository (under src/homodiff)
    old: str             # exact original text, present once in the file
    new: str             # its replacement (the planted bug)
    tests: tuple         # the tests expected to fail


MUTANTS = [
    # --- reproduction: the two bugs issue 17 names first, then a window, a
    # reference signal, a normalisation, methods and a period.
    Mutant("CRAFT noise window 29-31 s -> 28-31 s", "reproduction",
           "src/homodiff/reproduce/craft.py",
           "WINDOW = (29.0, 31.0)", "WINDOW = (28.0, 31.0)", GOLDEN),
    Mutant("pneumatic 'true' velocity SSE scored against the reference", "reproduction",
           "src/homodiff/reproduce/pneumatic.py",
           '"sse_ev_true": _sse(v, sig.velocity)', '"sse_ev_true": _sse(v, ref.velocity)', GOLDEN),
    Mutant("CRAFT transient span 3 s -> 2 s (window)", "reproduction",
           "src/homodiff/reproduce/craft.py",
           "TRANSIENT_SPAN = 3.0", "TRANSIENT_SPAN = 2.0", GOLDEN),
    Mutant("CRAFT acceleration error against the velocity truth (reference signal)", "reproduction",
           "src/homodiff/reproduce/craft.py",
           "M.noise_std(v - m.acceleration, t=t", "M.noise_std(v - m.velocity, t=t", GOLDEN),
    Mutant("pneumatic acceleration normalised by E2D's velocity SSE (normalisation)", "reproduction",
           "src/homodiff/reproduce/pneumatic.py",
           'row["norm_ea_ref"] = row["sse_ea_ref"] / e["sse_ea_ref"]',
           'row["norm_ea_ref"] = row["sse_ea_ref"] / e["sse_ev_ref"]', GOLDEN),
    Mutant("SIDMP with theta 0.4 instead of 0.5 (method)", "reproduction",
           "src/homodiff/reproduce/pneumatic.py",
           '"SIDMP": ("sidmp", _G, 0.5),', '"SIDMP": ("sidmp", _G, 0.4),', GOLDEN),
    Mutant("SIHD-1 run as SIHD-2 on CRAFT (method)", "reproduction",
           "src/homodiff/reproduce/craft.py",
           's1 = homodiff.differentiate(y, h, method="sihd1", **GAINS)',
           's1 = homodiff.differentiate(y, h, method="sihd2", **GAINS)', GOLDEN),
    Mutant("pneumatic down-sampled to 0.4 s (period)", "reproduction",
           "src/homodiff/reproduce/pneumatic.py",
           "H1, H2 = 2e-4, 0.2", "H1, H2 = 2e-4, 0.4", GOLDEN),
    Mutant("pneumatic second stage with the first stage's alpha (method)", "reproduction",
           "src/homodiff/reproduce/pneumatic.py",
           'lambda2=g["lambda_b2"], alpha=g["alpha_2"])', 'lambda2=g["lambda_b2"], alpha=g["alpha_1"])',
           GOLDEN),
    # --- metrics
    Mutant("SSE divided by n - 1 instead of n (normalisation)", "metrics",
           "src/homodiff/metrics.py",
           "        return v.mean(axis=-1)\n",
           "        return v.sum(axis=-1) / max(v.shape[-1] - 1, 1)\n", METRICS + GOLDEN[:1]),
    Mutant("RMSE without the square root", "metrics",
           "src/homodiff/metrics.py",
           "return _scalar(np.sqrt(sse(", "return _scalar((sse(", METRICS),
    Mutant("window end excluded (window)", "metrics",
           "src/homodiff/metrics.py",
           "keep &= (tt >= t0 - tol) & (tt <= t1 + tol)", "keep &= (tt >= t0 - tol) & (tt < t1 - tol)",
           METRICS),
    Mutant("skip counted from t = 0 instead of t[0] (window)", "metrics",
           "src/homodiff/metrics.py",
           "keep &= tt >= tt[0] + s - tol", "keep &= tt >= s - tol", METRICS),
    Mutant("max_error of the signed error", "metrics",
           "src/homodiff/metrics.py",
           "    a = np.abs(e)\n", "    a = e\n", METRICS),
    Mutant("noise_std divides by n - ddof - 1 (normalisation)", "metrics",
           "src/homodiff/metrics.py",
           "var = (w * res * res).sum(axis=-1) / (cnt - ddof)",
           "var = (w * res * res).sum(axis=-1) / (cnt - ddof - 1)", METRICS + GOLDEN[:1]),
    Mutant("best_lag sign flipped", "metrics",
           "src/homodiff/metrics.py",
           "lag = lags[j].astype(np.float64)", "lag = -lags[j].astype(np.float64)", METRICS),
    # --- CLI
    Mutant("compare prints the SSE as RMSE", "cli",
           "src/homodiff/cli/compare.py",
           '"rmse": lambda: M.rmse(est, ref, **sel),', '"rmse": lambda: M.sse(est, ref, **sel),',
           CLI_COMPARE),
    Mutant("compare error_std of the estimate, not of the error (reference signal)", "cli",
           "src/homodiff/cli/compare.py",
           '"error_std": lambda: M.noise_std(est - ref, **sel),',
           '"error_std": lambda: M.noise_std(est, **sel),', CLI_COMPARE),
    Mutant("compare --window in the file's clock, not from its start (window)", "cli",
           "src/homodiff/cli/compare.py",
           "window = (window[0] - axis.offset_s, window[1] - axis.offset_s)",
           "window = (window[0], window[1])", CLI_COMPARE),
    Mutant("compare --skip ignored by the lag's selection (window)", "cli",
           "src/homodiff/cli/compare.py",
           "        m &= t >= t[0] + skip\n", "        m &= t >= t[0]\n", CLI_COMPARE),
    Mutant("demo metrics without the start-up skip (window)", "cli",
           "src/homodiff/cli/demo.py",
           "DEMO_SKIP_S = 0.5", "DEMO_SKIP_S = 0.0", CLI_DEMO),
    Mutant("run writes d3 where the acceleration belongs", "cli",
           "src/homodiff/cli/_pipeline.py",
           'return (["_velocity", "_acceleration"] + [f"_d{i}" for i in range(3, count + 1)])[:count]',
           'return (["_velocity", "_d3"] + [f"_d{i}" for i in range(3, count + 1)])[:count]', CLI_RUN),
    # --- simulators
    Mutant("CRAFT motor velocity times the drum radius", "sim",
           "src/homodiff/sim/craft.py",
           "velocity=(l_rate / params.drum_radius)", "velocity=(l_rate * params.drum_radius)", SIM_CRAFT),
    Mutant("CRAFT encoder jitter doubled", "sim",
           "src/homodiff/sim/craft.py",
           "params.jitter_counts * step, seed=seed", "2 * params.jitter_counts * step, seed=seed",
           SIM_CRAFT),
    Mutant("CRAFT constant-speed pass too slow to reach its end pose", "sim",
           "src/homodiff/sim/craft.py",
           "vc = 1.0 / (Tr / 2 + (t2 - t1))", "vc = 1.0 / (Tr + (t2 - t1))", SIM_CRAFT),
    Mutant("pneumatic sensor noise doubled", "sim",
           "src/homodiff/sim/pneumatic.py",
           "add_white_noise(sig, prm.noise_sigma, seed=seed)",
           "add_white_noise(sig, 2 * prm.noise_sigma, seed=seed)", SIM_PNEU),
    Mutant("pneumatic reference acceleration -A w sin (reference signal)", "sim",
           "src/homodiff/sim/pneumatic.py",
           "-A * w * w * np.sin(w * t)", "-A * w * np.sin(w * t)", SIM_PNEU),
    Mutant("pneumatic reference phase: cos instead of sin (reference signal)", "sim",
           "src/homodiff/sim/pneumatic.py",
           "yr, vr, ar, jr = (A * np.sin(w * t),", "yr, vr, ar, jr = (A * np.cos(w * t),", SIM_PNEU),
]

# sitecustomize runs after the .pth files: it removes an editable install's
# redirection (scikit-build-core's finder) so that the copy on PYTHONPATH is
# what "import homodiff" finds, here and in every subprocess.
_SITECUSTOMIZE = """
import sys
sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in type(f).__module__.lower()]
for _m in [m for m in sys.modules if m == "homodiff" or m.startswith("homodiff.")]:
    del sys.modules[_m]
"""

# Run in the test subprocess: check that homodiff comes from the copy.
_RUNNER = """
import sys
import homodiff
assert homodiff.__file__.startswith(sys.argv[1]), ("not the scratch copy", homodiff.__file__)
import pytest
sys.exit(pytest.main(["-q", "-x", "-p", "no:cacheprovider", "--rootdir", sys.argv[2],
                      "-c", sys.argv[2] + "/pyproject.toml", *sys.argv[3:]]))
"""


def _scratch(root: Path) -> Path:
    """A copy of src/homodiff with the installed compiled extension(s)."""
    import homodiff._core as core

    dst = root / "homodiff"
    shutil.copytree(PACKAGE, dst, ignore=shutil.ignore_patterns("__pycache__"))
    for pattern in ("_*.so", "_*.pyd"):
        for so in Path(core.__file__).parent.glob(pattern):
            shutil.copy2(so, dst / so.name)
    (root / "sitecustomize.py").write_text(_SITECUSTOMIZE)
    return root


def plant(m: Mutant, root: Path) -> bool:
    """Plants ``m`` in the copy at ``root``; False if its text is not there once."""
    f = root / Path(m.path).relative_to("src")
    text = f.read_text(encoding="utf-8")
    if text.count(m.old) != 1:
        return False
    f.write_text(text.replace(m.old, m.new), encoding="utf-8")
    return True


def run_tests(root: Path, tests) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(root)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    env.pop("PYTHONNOUSERSITE", None)
    return subprocess.run([sys.executable, "-c", _RUNNER, str(root), str(REPO),
                           *[str(REPO / t) for t in tests]],
                          cwd=root, env=env, capture_output=True, text=True)


def _last(r) -> str:
    return (r.stdout.strip().splitlines() or [""])[-1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-k", default="", help="only the mutants whose name or kind contains this")
    ap.add_argument("--no-control", action="store_true",
                    help="skip the control run on an unmodified copy")
    ap.add_argument("--list", action="store_true", help="print the bug list and exit")
    args = ap.parse_args(argv)
    chosen = [m for m in MUTANTS if args.k.lower() in (m.name + " " + m.kind).lower()]
    if args.list:
        for m in chosen:
            print(f"[{m.kind}] {m.name}: {m.path}\n    - {m.old.strip()}\n    + {m.new.strip()}")
        return 0
    if not chosen:
        print(f"no mutant matches -k {args.k!r}")
        return 1
    t0 = time.perf_counter()
    if not args.no_control:
        tests = sorted({t for m in chosen for t in m.tests})
        with tempfile.TemporaryDirectory() as tmp:
            r = run_tests(_scratch(Path(tmp)), tests)
        print(f"control (no bug), {len(tests)} test selections: {_last(r)}", flush=True)
        if r.returncode != 0:
            print(r.stdout[-4000:], r.stderr[-2000:])
            print("control run fails: fix the tests first")
            return 1
    caught, bad = 0, []
    for m in chosen:
        with tempfile.TemporaryDirectory() as tmp:
            root = _scratch(Path(tmp))
            if not plant(m, root):
                print(f"[{m.kind}] {m.name}: CANNOT BE PLANTED (text not found once in {m.path})")
                bad.append(m.name)
                continue
            r = run_tests(root, m.tests)
        if r.returncode == 1:
            caught += 1
            verdict = "caught"
        elif r.returncode == 0:
            verdict = "SURVIVED"
            bad.append(m.name)
        else:
            verdict = f"ERROR (pytest status {r.returncode})"
            bad.append(m.name)
            print(r.stdout[-3000:], r.stderr[-2000:])
        print(f"[{m.kind}] {m.name}: {verdict}  ({_last(r)})", flush=True)
    kinds = sorted({m.kind for m in chosen})
    per_kind = ", ".join(f"{k} {sum(1 for m in chosen if m.kind == k and m.name not in bad)}"
                         f"/{sum(1 for m in chosen if m.kind == k)}" for k in kinds)
    print(f"caught {caught} / planted {len(chosen)} ({per_kind}) in {time.perf_counter() - t0:.0f} s")
    return 0 if caught == len(chosen) else 1


if __name__ == "__main__":
    sys.exit(main())
