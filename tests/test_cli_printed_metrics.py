"""Issue 17: the figures `homodiff compare` prints, checked against an
independent computation (plain numpy on an explicit sample mask, a
brute-force lag search), not against homodiff.metrics itself.

The estimate is under the test's control: the position column is the
running sum ``q_k = q_{k-1} + h·e_k``, so the backward difference the CLI
computes (method ``bd``) returns ``e_k`` itself. The stamps are exact binary
fractions (100 s + k/1024 s), so the periods are exact and no rounding of
the time axis enters.
"""

import json

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from test_cli import homodiff

import homodiff as _package  # noqa: F401  (a broken build fails collection, issue 17)

H = 1.0 / 1024                   # s, exact in binary
T0 = 100.0                       # s, the file's clock at its first row
N = 3072                         # 3 s
LAG = 5                          # samples: the estimate lags the reference after SKIP
EARLY_LAG = 60                   # samples, before SKIP (left out by --skip)
SKIP = 1.0                       # s
WINDOW = (T0 + 0.5, T0 + 2.5)    # in the file's clock: 0.5 s to 2.5 s from the start
# Sums of ~2000 squares in a different order than numpy's pairwise sum,
# and a square root: a few ulps.
SUM_RTOL = 1e-12
# rms of a sine over 3 periods plus one sample: off the whole-period value
# by about 1/3072 relative.
WHOLE_PERIODS_RTOL = 2e-3
# The table prints 4 significant digits (f"{v:.4g}"): half a unit of the last.
PRINTED_RTOL = 5e-4


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    d = tmp_path_factory.mktemp("cmp")
    k = np.arange(N)
    t_rel = k * H
    w = 2 * np.pi * 2.0                                  # 2 Hz: period 512 samples
    ref = np.sin(w * t_rel)
    # est_k = ref_{k-LAG} after SKIP; before it, a louder copy EARLY_LAG late
    est = np.where(t_rel >= SKIP, np.sin(w * (t_rel - LAG * H)),
                   3.0 * np.sin(w * (t_rel - EARLY_LAG * H)))
    est[0] = 0.0                                          # the backward difference starts at 0
    q = np.concatenate([[0.0], np.cumsum(est[1:] * H)])
    pq.write_table(pa.table({"t": T0 + t_rel, "q": q, "qd": ref}), d / "a.parquet")
    # the estimate as the CLI will see it: the backward difference of the file's column
    t_file = T0 + t_rel
    bd = np.concatenate([[0.0], np.diff(q) / np.diff(t_file)])
    mask = (t_rel >= WINDOW[0] - T0) & (t_rel <= WINDOW[1] - T0) & (t_rel >= SKIP)
    args = ["compare", "a.parquet", "-c", "q", "-r", "qd", "--methods", "bd",
            "--window", *map(str, WINDOW), "--skip", str(SKIP)]
    js = json.loads(homodiff(*args, "--json", cwd=d, check=0).stdout)
    text = homodiff(*args, cwd=d, check=0).stdout
    return dict(bd=bd, ref=ref, mask=mask, json=js, text=text)


def independent(bd, ref, mask):
    e = (bd - ref)[mask]
    x = bd[mask]
    return {
        "rmse": float(np.sqrt(sum(v * v for v in e.tolist()) / e.size)),
        "sse": float(sum(v * v for v in e.tolist()) / e.size),
        "max_error": float(max(abs(v) for v in e.tolist())),
        "error_std": float(np.sqrt(np.mean((e - e.mean()) ** 2))),
        "noise_std": float(np.sqrt(np.mean((x - x.mean()) ** 2))),
        "total_variation": float(np.sum(np.abs(np.diff(x)))),
    }


def brute_force_lag(est, ref, max_lag):
    """Lag (samples) of the largest Pearson correlation of est_k with
    ref_{k-L}, one np.corrcoef per lag; ties to the smallest |L|."""
    best, arg = -np.inf, None
    for L in sorted(range(-max_lag, max_lag + 1), key=abs):
        a, b = (est[L:], ref[:ref.size - L]) if L >= 0 else (est[:L], ref[-L:])
        c = np.corrcoef(a, b)[0, 1]
        if c > best + 1e-12:
            best, arg = c, L
    return arg


def test_the_estimate_is_the_planted_one(case):
    # the construction itself: BD of the running sum gives back est, lag LAG after SKIP
    bd, ref, m = case["bd"], case["ref"], case["mask"]
    assert m.sum() == round((WINDOW[1] - T0 - SKIP) / H) + 1
    np.testing.assert_allclose(bd[m][LAG:], ref[m][:-LAG], atol=1e-9)


def test_json_metrics_equal_an_independent_computation(case):
    row = case["json"]["results"][0]
    assert row["method"] == "bd"
    want = independent(case["bd"], case["ref"], case["mask"])
    for k, v in want.items():
        assert row[k] == pytest.approx(v, rel=SUM_RTOL), k
    # and the closed form: sin(w(t - tau)) - sin(wt) has amplitude 2 sin(w tau / 2),
    # rms amplitude/sqrt(2) over the 3 whole periods selected (plus one sample)
    amp = 2 * np.sin(2 * np.pi * 2.0 * LAG * H / 2)
    assert want["rmse"] == pytest.approx(amp / np.sqrt(2), rel=WHOLE_PERIODS_RTOL)


def test_lag_is_measured_on_the_selected_samples_only(case):
    res = case["json"]
    m = case["mask"]
    max_lag = int(round(res["max_lag_s"] / H))
    assert max_lag > EARLY_LAG                             # the early lag would be within reach
    assert brute_force_lag(case["bd"][m], case["ref"][m], max_lag) == LAG
    assert res["results"][0]["lag_s"] == pytest.approx(LAG * H, abs=1e-12)


def test_printed_table_shows_the_same_figures(case):
    lines = case["text"].splitlines()
    head = next(i for i, ln in enumerate(lines) if ln.split()[:2] == ["method", "order"]
                or ln.split()[:2] == ["method", "rmse"])
    keys = lines[head].split()
    cells = lines[head + 1].split()
    assert cells[0] == "bd"
    row = dict(zip(keys, cells))
    want = independent(case["bd"], case["ref"], case["mask"])
    for k in ("rmse", "max_error", "sse", "error_std", "noise_std"):
        assert float(row[k]) == pytest.approx(want[k], rel=PRINTED_RTOL), k
    assert float(row["lag_s"]) == pytest.approx(LAG * H, rel=PRINTED_RTOL)
    n_sel = int(case["mask"].sum())
    assert f"metrics on {n_sel} of {N} samples" in case["text"]


def test_window_on_integer_stamps_is_in_the_file_clock(tmp_path):
    # integer millisecond stamps from 100 000 ms: --window 100.5 101.5 is in
    # seconds of that clock, i.e. 0.5 s to 1.5 s after the first row
    n = 2000
    ms = 100_000 + np.arange(n, dtype=np.int64)
    t_rel = 1e-3 * np.arange(n)
    est = np.cos(3.0 * t_rel)
    est[0] = 0.0
    q = np.concatenate([[0.0], np.cumsum(est[1:] * 1e-3)])
    ref = np.zeros(n)
    pq.write_table(pa.table({"t": ms, "q": q, "qd": ref}), tmp_path / "s.parquet")
    p = homodiff("compare", "s.parquet", "-c", "q", "-r", "qd", "--methods", "bd",
                 "--time-unit", "ms", "--window", "100.5", "101.5", "--json", cwd=tmp_path, check=0)
    row = json.loads(p.stdout)["results"][0]
    bd = np.concatenate([[0.0], np.diff(q) / 1e-3])
    mask = (ms >= 100_500) & (ms <= 101_500)              # 1001 rows
    assert mask.sum() == 1001
    assert row["rmse"] == pytest.approx(np.sqrt(np.mean(bd[mask] ** 2)), rel=SUM_RTOL)
    assert row["max_error"] == pytest.approx(np.max(np.abs(bd[mask])), rel=SUM_RTOL)
