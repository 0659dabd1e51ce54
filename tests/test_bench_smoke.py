"""Unit tests of the benchmark harness's own logic (bench/): summaries,
JSON cleaning, and that the C verification can fail. The benchmark itself
runs in scripts/test.sh as `python -m bench --smoke` (not here: it builds C
and takes seconds)."""
import json
import math
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bench import cbench  # noqa: E402
from bench.__main__ import _clean  # noqa: E402
from bench.stats import fmt, ratio_summary, summary  # noqa: E402


def test_summary_median_quartiles_extremes():
    # numpy's linear percentiles of 1..5: q1 = 2, median = 3, q3 = 4
    s = summary([5.0, 1.0, 4.0, 2.0, 3.0])
    assert (s["median"], s["q1"], s["q3"], s["min"], s["max"], s["n"]) == (3.0, 2.0, 4.0, 1.0, 5.0, 5)


def test_summary_drops_non_finite_and_handles_empty():
    assert summary([1.0, math.nan, 3.0])["median"] == 2.0
    assert summary([])["n"] == 0 and math.isnan(summary([])["median"])
    assert fmt(summary([])) == "n/a"


def test_ratio_is_per_repetition():
    # the ratios of the pairs are 2, 4, 8: median 4 (the ratio of the sums would be 50/8)
    s = ratio_summary([2.0, 8.0, 40.0], [1.0, 2.0, 5.0])
    assert (s["min"], s["median"], s["max"]) == (2.0, 4.0, 8.0)


def test_clean_makes_strict_json():
    out = _clean({"a": math.inf, "b": [1.0, -math.inf, math.nan], "c": {"d": 2}})
    text = json.dumps(out, allow_nan=False)  # raises if a non-finite float is left
    assert json.loads(text) == {"a": None, "b": [1.0, None, None], "c": {"d": 2}}


def _fake_suite(mismatches):
    lay = {"ns_per_sample": [10.0, 11.0], "mismatches": 0, "max_abs_diff": 0.0}
    bad = dict(lay, mismatches=mismatches, max_abs_diff=1e-3 if mismatches else 0.0)
    floors = [{"floor": f, "dtype": d, "ns_per_sample": [5.0, 5.5]}
              for f in ("pow_dependent", "pow_independent", "stream_r1w2", "bd_process_large")
              for d in ("float64", "float32")]
    return {"compiler": "x", "compiler_version": "x", "flags": "-O2", "homodiff_version": "0",
            "n": 8, "channels": 8, "reps": 2, "n_mem": 8, "floor_exponent": 0.19,
            "methods": [{"method": "sihd2", "dtype": "float64", "signal": "craft", "params": {},
                         "diag": {"steps": 8, "inside_sd": 4},
                         "layouts": {"process_1ch": lay, "step_1ch": lay,
                                     "interleaved_8ch": bad, "planar_8ch": lay}}],
            "floors": floors}


def test_suite_summarises_ratios(monkeypatch):
    monkeypatch.setattr(cbench, "_run_json", lambda cmd, timeout: _fake_suite(0))
    r = cbench.run_suite(Path("bench_core"), 8, 2, 8)
    m = r["methods"][0]
    assert m["share_sd"] == 0.5
    # per-repetition ratios 10/5 = 2 and 11/5.5 = 2
    assert m["ratio_1ch_over_dependent_floor"]["median"] == 2.0
    assert r["verification_failures"] == []


def test_suite_fails_when_a_layout_differs(monkeypatch):
    monkeypatch.setattr(cbench, "_run_json", lambda cmd, timeout: _fake_suite(3))
    with pytest.raises(cbench.BenchError, match="interleaved_8ch: 3 outputs differ"):
        cbench.run_suite(Path("bench_core"), 8, 2, 8)
