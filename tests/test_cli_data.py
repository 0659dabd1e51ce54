"""Issue 13, command line: data comes out as it went in (items 1, 2, 9, 12, 14).

Every test runs `python -m homodiff` in a subprocess (helpers of test_cli.py).
"""

import json

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from test_cli import METRIC_SUM_RTOL, SIHD2, col, homodiff, read, write_csv

import homodiff as hd  # a broken build fails collection (issue 17), it is not skipped

# 1.7e18 ns: an absolute stamp of 2023 (the figure).
EPOCH_NS = 1_700_000_000_000_000_000
# A ramp of slope 1 differentiated by the backward difference: with exact
# periods the only error is the rounding of x_k - x_{k-1} (x <= 1e-2 here,
# periods 1e-6): about 1e-18 / 1e-6 = 1e-12 relative; 1e-9 leaves room and is
# 8 orders of magnitude below the 0.84 .. 1.40 of the float64 conversion.
RAMP_SLOPE_RTOL = 1e-9


# ---------------------------------------------------------------- item 1

def test_csv_pass_through_cells_are_byte_identical(tmp_path):
    # The file, plus cells that float64 or a CSV writer would change.
    rows = ["t,id,q,label,code",
            "0,9007199254740993,1,plain,007",
            "0.001,12345678901234567891,2,\"a,b\",1e3",
            "0.002,3,3, spaced ,+5",
            "0.003,-0,4,\"say \"\"hi\"\"\",0x1F",
            "0.0040,18446744073709551615,5,,1.50"]
    (tmp_path / "ids.csv").write_text("\n".join(rows) + "\n")
    homodiff("run", "ids.csv", "-c", "q", "-o", "o.csv", "-q", cwd=tmp_path, check=0)
    out = (tmp_path / "o.csv").read_text().splitlines()
    assert out[0] == rows[0] + ",q_velocity"
    assert len(out) == len(rows)
    for given, got in zip(rows[1:], out[1:]):
        # the input line, cell for cell (quoting included), then the velocity
        assert got.startswith(given + ","), (given, got)
        float(got[len(given) + 1:])


def test_parquet_pass_through_columns_keep_their_type(tmp_path):
    n = 50
    t = 1e-3 * np.arange(n)
    table = pa.table({
        "t": t,
        "id": pa.array(np.arange(n, dtype=np.int64) + 2**62, pa.int64()),
        "u8": pa.array(np.arange(n) % 200, pa.uint8()),
        "f32": pa.array(np.sin(t).astype(np.float32), pa.float32()),
        "flag": pa.array([i % 2 == 0 for i in range(n)]),
        "stamp": pa.array(np.arange(n) * 1000 + EPOCH_NS, pa.timestamp("ns")),
        "name": pa.array([f"n{i}" for i in range(n)]),
        "x": np.cos(t),
    })
    pq.write_table(table, tmp_path / "in.parquet")
    homodiff("run", "in.parquet", "-c", "x", "-o", "o.parquet", "-q", cwd=tmp_path, check=0)
    out = pq.read_table(tmp_path / "o.parquet")
    for name in table.column_names:
        assert out.schema.field(name).type == table.schema.field(name).type, name
        assert out[name].equals(table[name]), name


def test_npz_integer_column_is_written_exactly(tmp_path):
    n = 20
    big = np.arange(n, dtype=np.int64) + 2**53 + 1  # not representable as float64
    np.savez(tmp_path / "a.npz", t=1e-3 * np.arange(n), id=big, x=np.arange(n) * 1e-3)
    homodiff("run", "a.npz", "-c", "x", "-o", "o.csv", "-q", cwd=tmp_path, check=0)
    lines = (tmp_path / "o.csv").read_text().splitlines()
    ids = [ln.split(",")[1] for ln in lines[1:]]
    assert ids == [str(v) for v in big]


# ---------------------------------------------------------------- item 2

def test_absolute_ns_timestamps_keep_their_resolution(tmp_path):
    n = 2000
    ticks = EPOCH_NS + 1000 * np.arange(n, dtype=np.int64)  # exactly 1 us apart
    x = 1e-6 * np.arange(n)  # ramp of slope 1
    pq.write_table(pa.table({"stamp": pa.array(ticks, pa.timestamp("ns")), "x": x}),
                   tmp_path / "a.parquet")
    pq.write_table(pa.table({"t": pa.array(ticks, pa.int64()), "x": x}), tmp_path / "b.parquet")
    for name, extra in (("a", []), ("b", ["--time-unit", "ns"])):
        p = homodiff("run", f"{name}.parquet", "--time", "stamp" if name == "a" else "t", *extra,
                     "-m", "bd", "-o", f"{name}.csv", cwd=tmp_path, check=0)
        assert "irregular" not in p.stdout, p.stdout
        v = col(read(tmp_path / f"{name}.csv"), "x_velocity")[1:]
        np.testing.assert_allclose(v, 1.0, rtol=RAMP_SLOPE_RTOL)


def test_100ns_spacing_is_not_refused(tmp_path):
    n = 500
    ticks = EPOCH_NS + 100 * np.arange(n, dtype=np.int64)
    x = np.sin(1e4 * 1e-7 * np.arange(n))
    write = "t,x\n" + "".join(f"{a},{float(b)!r}\n" for a, b in zip(ticks, x))
    (tmp_path / "a.csv").write_text(write)
    homodiff("run", "a.csv", "--time-unit", "ns", "-m", "bd", "-o", "o.csv", "-q",
             cwd=tmp_path, check=0)
    want = hd.differentiate(x, h=1e-7, method="bd").velocity
    # h = 100 ns exactly in both; only the seconds' rounding of 100e-9 differs
    np.testing.assert_allclose(col(read(tmp_path / "o.csv"), "x_velocity"), want,
                               rtol=RAMP_SLOPE_RTOL)


# ---------------------------------------------------------------- item 9 (CLI half)

def test_utf8_bom_keeps_the_line_of_a_bad_first_column_cell(tmp_path):
    lines = ["t,x"] + [f"{i * 1e-3!r},{i}" for i in range(10)]
    lines[6] = "oops,5"
    (tmp_path / "bom.csv").write_bytes(b"\xef\xbb\xbf" + ("\n".join(lines) + "\n").encode())
    p = homodiff("run", "bom.csv", "-o", "o.csv", cwd=tmp_path, check=2)
    assert "bom.csv:7: column 't'" in p.stderr and "'oops'" in p.stderr, p.stderr


def test_npz_column_of_another_length_is_named(tmp_path):
    np.savez(tmp_path / "a.npz", t=1e-3 * np.arange(10), x=np.arange(7.0))
    p = homodiff("run", "a.npz", "-o", "o.csv", cwd=tmp_path, check=2)
    assert "column 'x'" in p.stderr and "7 rows" in p.stderr and "10" in p.stderr, p.stderr


# ---------------------------------------------------------------- item 12

def test_milliseconds_declared_as_seconds_are_flagged(tmp_path):
    n = 300
    write_csv(tmp_path / "ms.csv", {"t": np.arange(n) * 1.0, "x": np.sin(1e-3 * np.arange(n))})
    p = homodiff("run", "ms.csv", "-o", "o.csv", cwd=tmp_path, check=0)
    assert "warning" in p.stderr and "--time-unit" in p.stderr, p.stderr
    assert "implausible" in p.stdout, p.stdout  # and the summary says so
    # with the unit given, no warning
    p = homodiff("run", "ms.csv", "--time-unit", "ms", "-o", "o2.csv", cwd=tmp_path, check=0)
    assert "warning" not in p.stderr and "implausible" not in p.stdout, (p.stdout, p.stderr)


# ---------------------------------------------------------------- item 14

def _dup_file(path, n=400, dups=(50, 51, 199, 200, 201, 399)):
    """Rows whose stamp repeats that of the row before (groups across chunks)."""
    t = 1e-3 * np.arange(n)
    for i in dups:
        t[i] = t[i - 1]
    rng = np.random.default_rng(5)
    x = np.sin(3 * t) + 1e-3 * rng.standard_normal(n)
    write_csv(path, {"t": t, "x": x})
    return t, x


def test_duplicated_stamps_refused_by_default_with_the_way_out(tmp_path):
    _dup_file(tmp_path / "d.csv")
    p = homodiff("run", "d.csv", "-o", "o.csv", cwd=tmp_path, check=2)
    assert "d.csv:52: column 't'" in p.stderr and "--duplicates" in p.stderr, p.stderr


@pytest.mark.parametrize("policy", ["drop", "average"])
def test_duplicated_stamps_drop_or_average(tmp_path, policy):
    t, x = _dup_file(tmp_path / "d.csv")
    first = np.r_[True, np.diff(t) > 0]
    group = np.cumsum(first) - 1
    if policy == "drop":
        fed = x[first]
    else:
        fed = np.bincount(group, weights=x) / np.bincount(group)
    want = hd.differentiate(fed, t=t[first], **SIHD2).velocity[group]
    for chunk in (7, 200, 100000):  # a group may straddle two chunks
        name = f"o{chunk}.csv"
        p = homodiff("run", "d.csv", "--duplicates", policy, "--chunk-size", chunk, "-o", name,
                     cwd=tmp_path, check=0)
        out = read(tmp_path / name)
        assert out.num_rows == len(t)  # every row kept
        np.testing.assert_array_equal(col(out, "x_velocity"), want)
        np.testing.assert_array_equal(col(out, "x"), x)
        assert "6 duplicated" in p.stdout, p.stdout


def test_run_config_works_in_compare(tmp_path):
    t = 1e-3 * np.arange(1000)
    write_csv(tmp_path / "a.csv", {"t": t, "q": np.sin(t), "qd": np.cos(t)})
    (tmp_path / "run.toml").write_text(
        'method = "sidmp"\nlambda1 = 3e4\ntheta = 0.5\ncolumns = ["q"]\norder = 2\n'
        'chunk_size = 500\nduplicates = "refuse"\n[stage2]\ntheta = 0.2\n')
    homodiff("run", "a.csv", "--config", "run.toml", "-o", "o.csv", "-q", cwd=tmp_path, check=0)
    p = homodiff("compare", "a.csv", "-r", "qd", "--config", "run.toml", "--json",
                 cwd=tmp_path, check=0)
    res = json.loads(p.stdout)
    assert res["column"] == "q"
    sidmp = [r for r in res["results"] if r["method"] == "sidmp"][0]
    assert sidmp["params"]["lambda1"] == 3e4 and sidmp["params"]["theta"] == 0.5
    # ... and a compare config in run: its [params.<method>] applies to the method run
    (tmp_path / "cmp.toml").write_text(
        'methods = ["sides", "sidmp"]\ncolumn = "q"\nmax_lag = 0.01\nlambda1 = 1.5\n'
        'lambda2 = 0.625\nalpha = 0.75\n[params.sides]\nlambda1 = 0.25\n')
    homodiff("run", "a.csv", "--config", "cmp.toml", "-m", "sides", "-c", "q", "-o", "c.csv",
             "-q", cwd=tmp_path, check=0)
    want = hd.differentiate(np.sin(t), t=t, method="sides", lambda1=0.25, lambda2=0.625,
                            alpha=0.75, mu=1.0).velocity
    np.testing.assert_array_equal(col(read(tmp_path / "c.csv"), "q_velocity"), want)


def test_parquet_output_records_method_and_parameters(tmp_path):
    t = 1e-3 * np.arange(300)
    pq.write_table(pa.table({"t": t, "x": np.sin(t)}), tmp_path / "a.parquet")
    homodiff("run", "a.parquet", "-m", "sidmp", "--theta", "0.3", "--order", "2",
             "--stage2", "theta=0.1", "-o", "o.parquet", "-q", cwd=tmp_path, check=0)
    meta = pq.read_schema(tmp_path / "o.parquet").metadata
    rec = json.loads(meta[b"homodiff"])
    assert rec["stages"][0] == {**{k: v for k, v in SIHD2.items() if k != "method"},
                                "method": "sidmp", "theta": 0.3}
    assert rec["stages"][1]["theta"] == 0.1
    assert rec["columns"] == ["x"] and rec["time"] == "t" and rec["version"]


def test_csv_to_parquet_keeps_integers_exact_and_names_a_later_decimal(tmp_path):
    n = 40_000  # > 1 MiB: the types come from the first block only
    rows = ["t,id,x"] + [f"{i * 1e-3!r},{2**62 + i},{i * 0.5!r}" for i in range(n)]
    (tmp_path / "a.csv").write_text("\n".join(rows) + "\n")
    homodiff("run", "a.csv", "-c", "x", "-o", "o.parquet", "-q", cwd=tmp_path, check=0)
    out = pq.read_table(tmp_path / "o.parquet")
    assert out.schema.field("id").type == pa.int64()
    assert out["id"].to_pylist() == [2**62 + i for i in range(n)]
    late = 30_001  # a decimal far beyond the first block: line 30 002
    rows[late] = rows[late].replace(f",{2**62 + late - 1},", ",2.5,")
    (tmp_path / "b.csv").write_text("\n".join(rows) + "\n")
    p = homodiff("run", "b.csv", "-c", "x", "-o", "b.parquet", cwd=tmp_path, check=2)
    assert "b.csv:30002: column 'id'" in p.stderr and "'2.5'" in p.stderr, p.stderr
    assert not (tmp_path / "b.parquet").exists()
    # ... while a CSV output passes the cell through
    homodiff("run", "b.csv", "-c", "x", "-o", "b.csv.out.csv", "-q", cwd=tmp_path, check=0)
    got = (tmp_path / "b.csv.out.csv").read_text().splitlines()[late]
    assert got.startswith(rows[late] + ",")
    # the file: beyond int64 (pyarrow infers double) -> uint64, exact
    (tmp_path / "ids.csv").write_text("t,id,q\n0,9007199254740993,1\n"
                                      "0.001,12345678901234567891,2\n0.002,3,3\n")
    homodiff("run", "ids.csv", "-c", "q", "-o", "ids.parquet", "-q", cwd=tmp_path, check=0)
    ids = pq.read_table(tmp_path / "ids.parquet")["id"]
    assert ids.type == pa.uint64()
    assert ids.to_pylist() == [9007199254740993, 12345678901234567891, 3]


def test_compare_reads_ns_stamps_exactly_and_applies_the_duplicate_policy(tmp_path):
    n = 4000
    ticks = EPOCH_NS + 100_000 * np.arange(n, dtype=np.int64)  # 100 us
    t = 1e-4 * np.arange(n)
    q, qd = np.sin(5 * t), 5 * np.cos(5 * t)
    ticks[[100, 2000]] = ticks[[99, 1999]]  # two repeated stamps
    pq.write_table(pa.table({"t": ticks, "q": q, "qd": qd}), tmp_path / "a.parquet")
    p = homodiff("compare", "a.parquet", "-r", "qd", "--time-unit", "ns", "--methods", "bd",
                 cwd=tmp_path, check=2)
    assert "row 101" in p.stderr and "--duplicates" in p.stderr, p.stderr
    p = homodiff("compare", "a.parquet", "-r", "qd", "--time-unit", "ns", "--methods", "bd",
                 "--duplicates", "drop", "--json", cwd=tmp_path, check=0)
    res = json.loads(p.stdout)
    first = np.ones(n, bool)
    first[[100, 2000]] = False
    tt = (ticks[first] - ticks[0]) / 1e9
    want = hd.differentiate(q[first], t=tt, method="bd").velocity
    # independent of homodiff.metrics: plain numpy over the samples with an estimate
    e = want - qd[first]
    e = e[np.isfinite(e)]
    assert res["results"][0]["rmse"] == pytest.approx(np.sqrt(np.mean(e * e)), rel=METRIC_SUM_RTOL)
    assert "2 duplicated" in res["time"]
