"""End-to-end tests of the command line `homodiff` (src/homodiff/cli/, io.py).

Every command runs in a subprocess (`python -m homodiff ...`) on files written
into tmp_path; outputs are checked against direct calls of the package.
"""

import gzip
import json
import os
import subprocess
import sys

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest
import scipy.io

import homodiff as hd  # a broken build fails collection (issue 17), it is not skipped
from homodiff.cli import CRAFT_DEFAULTS, METHODS, PARAMS  # noqa: E402

# Values written as CSV text and read back: Arrow prints doubles in their
# shortest round-trip form, so the values must come back bit for bit.
CSV_ROUND_TRIP_RTOL = 0.0
N = 3000  # rows of the generated files (3 s at 1 ms)
H = 1e-3
SIHD2 = {"method": "sihd2", **CRAFT_DEFAULTS}
# A metric recomputed with plain numpy sums ~3000 squares in another order
# than homodiff.metrics (and the demo's CSV round trip is exact): a few ulps.
METRIC_SUM_RTOL = 1e-12


def homodiff_many(calls, workers=4):
    """Runs several `homodiff` calls concurrently (each is a subprocess that
    mostly waits on imports); returns their CompletedProcess in order."""
    from concurrent.futures import ThreadPoolExecutor
    with ThreadPoolExecutor(workers) as pool:
        return list(pool.map(lambda c: homodiff(*c[0], cwd=c[1]), calls))


# Without gains `run` tunes them on the data (issue 11, the package's one
# default; tests/test_cli_tune_default.py). The tests of reading, writing,
# time axes and faults pin the CRAFT set instead, so that they test those
# and compare with SIHD2: with_craft_gains adds it to a `run` of a seeds'
# method that gives no gains of its own.
CRAFT_FLAGS = ("--lambda1", "2e4", "--lambda2", "1e4", "--alpha", "0.81", "--theta", "0.9")
_GAIN_FLAGS = {"--lambda1", "--lambda2", "--config", "--gains", "--L", "--omega", "--r"}


def with_craft_gains(args):
    args = [str(a) for a in args]
    if not args or args[0] != "run" or _GAIN_FLAGS & set(args):
        return args
    method = "sihd2"
    for flag in ("-m", "--method"):
        if flag in args[:-1]:
            method = args[args.index(flag) + 1]
    if method in ("sidp", "sidmp", "sihd1", "sihd2"):
        pairs = CRAFT_FLAGS
    elif method in ("e2d", "implicit", "sides", "sidl"):
        pairs = CRAFT_FLAGS[:6]  # (these read no theta)
    else:
        return args  # bd, the family: no gains to pin
    for flag, value in zip(pairs[::2], pairs[1::2]):
        if flag not in args:  # a flag the test gives itself stays its own
            args += [flag, value]
    return args


def homodiff(*args, cwd=None, check=None, tune=False):
    """Runs `python -m homodiff args...`; returns the CompletedProcess. A
    `run` without gains gets the CRAFT set unless ``tune`` (see above)."""
    argv = [str(a) for a in args] if tune else with_craft_gains(args)
    p = subprocess.run([sys.executable, "-m", "homodiff", *argv], cwd=cwd,
                       capture_output=True, text=True, timeout=120)
    if check is not None:
        assert p.returncode == check, (p.returncode, p.stdout, p.stderr)
    return p


def signal(n=N, seed=0):
    rng = np.random.default_rng(seed)
    t = H * np.arange(n)
    x = np.sin(2.0 * t) + 1e-5 * rng.standard_normal(n)
    y = 0.5 * t**2
    return t, x, y


def write_csv(path, cols: dict, text_col=None):
    names = list(cols)
    n = len(next(iter(cols.values())))
    with open(path, "w") as f:
        f.write(",".join(names + ([text_col] if text_col else [])) + "\n")
        for i in range(n):
            cells = ["" if np.isnan(cols[c][i]) else repr(float(cols[c][i])) for c in names]
            if text_col:
                cells.append(f"s{i}")
            f.write(",".join(cells) + "\n")


def write(path, cols: dict):
    """A file of the format given by the extension of path."""
    path = str(path)
    if path.endswith(".csv"):
        write_csv(path, cols)
    elif path.endswith(".csv.gz"):
        write_csv(path[:-3], cols)
        with open(path[:-3], "rb") as f, gzip.open(path, "wb") as g:
            g.write(f.read())
        os.unlink(path[:-3])
    elif path.endswith(".parquet"):
        pq.write_table(pa.table(cols), path, row_group_size=700)
    elif path.endswith(".npz"):
        np.savez(path, **cols)
    elif path.endswith(".mat"):
        scipy.io.savemat(path, {k: v[:, None] for k, v in cols.items()})  # column vectors
    else:
        raise AssertionError(path)


def read(path) -> pa.Table:
    return pq.read_table(path) if str(path).endswith(".parquet") else pacsv.read_csv(path)


def col(table, name):
    return table[name].to_numpy(zero_copy_only=False).astype(float)


def only_files(d):
    return sorted(os.listdir(d))


# ---------------------------------------------------------------- formats

FORMATS = [(".csv", ".parquet"), (".csv.gz", ".csv"), (".parquet", ".csv"),
           (".parquet", ".parquet"), (".npz", ".csv"), (".mat", ".parquet")]


@pytest.fixture(scope="module")
def format_runs(tmp_path_factory):
    t, x, y = signal()
    calls = []
    for ext, out_ext in FORMATS:
        d = tmp_path_factory.mktemp("fmt")
        write(d / f"in{ext}", {"t": t, "x": x, "y": y})
        calls.append((["run", f"in{ext}", "-o", f"out{out_ext}", "-q"], d))
    return (t, x, y), calls, homodiff_many(calls)


@pytest.mark.parametrize("case", range(len(FORMATS)), ids=[f"{a}->{b}" for a, b in FORMATS])
def test_every_format_gives_the_package_result(format_runs, case):
    (t, x, y), calls, runs = format_runs
    assert runs[case].returncode == 0, runs[case].stderr
    assert runs[case].stderr == ""  # no progress bar when stderr is not a terminal
    args, d = calls[case]
    out = d / args[3]
    table = read(out)
    assert table.column_names == ["t", "x", "y", "x_velocity", "y_velocity"]
    for c, v in (("x", x), ("y", y)):
        want = hd.differentiate(v, t=t, **SIHD2).velocity
        np.testing.assert_allclose(col(table, c + "_velocity"), want, rtol=CSV_ROUND_TRIP_RTOL,
                                   atol=0)
        np.testing.assert_array_equal(col(table, c), v)
    assert only_files(d) == sorted([args[1], args[3]])


def test_default_output_name_and_text_columns_pass_through(tmp_path):
    t, x, _ = signal(200)
    write_csv(tmp_path / "log.csv", {"t": t, "x": x}, text_col="label")
    p = homodiff("run", "log.csv", cwd=tmp_path, check=0)
    assert "log_homodiff.csv" in p.stdout
    table = read(tmp_path / "log_homodiff.csv")
    assert table.column_names == ["t", "x", "label", "x_velocity"]
    assert table["label"].to_pylist()[:2] == ["s0", "s1"]


def test_semicolon_delimiter_and_decimal_comma(tmp_path):
    t, x, _ = signal(300)
    (tmp_path / "semi.csv").write_text(
        "t;x\n" + "".join(f"{float(a)!r};{float(b)!r}\n" for a, b in zip(t, x)))
    (tmp_path / "comma.csv").write_text("t;x\n0;0,5\n0,001;0,25\n")
    ok, bad = homodiff_many([(["run", "semi.csv", "-o", "o.parquet", "-q"], tmp_path),
                             (["run", "comma.csv", "-o", "p.csv"], tmp_path)])
    assert ok.returncode == 0, ok.stderr
    np.testing.assert_array_equal(col(read(tmp_path / "o.parquet"), "x_velocity"),
                                  hd.differentiate(x, t=t, **SIHD2).velocity)
    assert bad.returncode == 2 and "comma.csv:2: column 'x'" in bad.stderr and "'0,5'" in bad.stderr
    assert not (tmp_path / "p.csv").exists()


def test_h_instead_of_time_and_column_choice(tmp_path):
    t, x, y = signal()
    write(tmp_path / "a.parquet", {"x": x, "y": y})
    homodiff("run", tmp_path / "a.parquet", "--h", H, "-c", "y", "-m", "bd", "-o",
             tmp_path / "o.parquet", "-q", check=0)
    table = read(tmp_path / "o.parquet")
    assert table.column_names == ["x", "y", "y_velocity"]
    np.testing.assert_array_equal(col(table, "y_velocity"),
                                  hd.differentiate(y, H, method="bd").velocity)


def test_output_file_gets_the_umask_mode_not_the_temporary_0600(tmp_path):
    t, x, y = signal()
    write_csv(tmp_path / "a.csv", {"t": t, "x": x})
    homodiff("run", tmp_path / "a.csv", "--time", "t", "-m", "bd", "-o",
             tmp_path / "o.csv", "-q", check=0)
    umask = os.umask(0)
    os.umask(umask)
    assert (os.stat(tmp_path / "o.csv").st_mode & 0o777) == (0o666 & ~umask)


# ---------------------------------------------------------------- chunks, time, order 2

def test_chunked_run_equals_whole_run(tmp_path):
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, N))  # irregular
    x = np.sin(2 * t)
    x[[10, 11, 500, 2999]] = np.nan  # NaN cells, one at the very end
    write_csv(tmp_path / "in.csv", {"t": t, "x": x, "y": np.cos(t)})
    calls = [(["run", "in.csv", "--order", "2", "--chunk-size", chunk, "-o", f"o{chunk}{ext}",
               "-q"], tmp_path) for chunk in (7, 1000, 100000) for ext in (".csv", ".parquet")]
    for p in homodiff_many(calls):
        assert p.returncode == 0, p.stderr
    whole = (tmp_path / "o100000.csv").read_bytes()
    assert (tmp_path / "o7.csv").read_bytes() == whole
    assert (tmp_path / "o1000.csv").read_bytes() == whole
    ref = read(tmp_path / "o100000.parquet")
    assert read(tmp_path / "o7.parquet").equals(ref)
    # ... and equals one call of the package (irregular time, NaNs, cascade).
    want = hd.cascade(x, t=t, stages=[SIHD2, SIHD2])
    np.testing.assert_array_equal(col(ref, "x_velocity"), want.velocity)
    np.testing.assert_array_equal(col(ref, "x_acceleration"), want.acceleration)


def test_nan_cells_are_counted_in_the_summary(tmp_path):
    t, x, y = signal(500)
    x[[3, 4, 99]] = np.nan
    write_csv(tmp_path / "in.csv", {"t": t, "x": x, "y": y})
    p = homodiff("run", tmp_path / "in.csv", "-o", tmp_path / "o.csv", check=0)
    rows = {ln.split()[0]: ln.split() for ln in p.stdout.splitlines() if ln.split()}
    assert rows["x"][1:3] == ["3", "3"]  # NaN cells, rejected by the core
    assert rows["y"][1:3] == ["0", "0"]


def test_order2_stage2_parameters_and_config(tmp_path):
    t, x, _ = signal()
    write(tmp_path / "in.parquet", {"t": t, "x": x})
    cfg = tmp_path / "c.toml"
    cfg.write_text('method = "sihd2"\nlambda1 = 3e4\norder = 2\ncolumns = ["x"]\n'
                   '[stage2]\ntheta = 0.5\nlambda2 = 2e4\n')
    homodiff("run", tmp_path / "in.parquet", "--config", cfg, "--lambda1", "2.5e4",
             "-o", tmp_path / "o.parquet", "-q", check=0)
    s1 = dict(SIHD2, lambda1=2.5e4)  # the flag overrides the file
    s2 = dict(s1, theta=0.5, lambda2=2e4)
    want = hd.cascade(x, t=t, stages=[s1, s2])
    table = read(tmp_path / "o.parquet")
    np.testing.assert_array_equal(col(table, "x_acceleration"), want.acceleration)


def test_time_units_and_timestamp_columns(tmp_path):
    t, x, _ = signal(500)
    ts = pa.array((t * 1e9).round().astype("int64"), pa.timestamp("ns"))
    pq.write_table(pa.table({"stamp": ts, "x": x}), tmp_path / "a.parquet")
    write(tmp_path / "b.csv", {"ms": t * 1e3, "x": x})
    runs = homodiff_many([(["run", "a.parquet", "--time", "stamp", "-o", "a.csv", "-q"], tmp_path),
                          (["run", "b.csv", "--time", "ms", "--time-unit", "ms", "-o", "b.csv.out.csv",
                            "-q"], tmp_path)])
    for p in runs:
        assert p.returncode == 0, p.stderr
    want = hd.differentiate(x, t=t, **SIHD2).velocity
    # rounding t to whole ns / printing ms shifts each period by < 1e-12 s
    TIME_ROUNDING_RTOL = 1e-6
    for name in ("a.csv", "b.csv.out.csv"):
        np.testing.assert_allclose(col(read(tmp_path / name), "x_velocity"), want,
                                   rtol=TIME_ROUNDING_RTOL, atol=1e-9)


def test_plot_writes_a_png(tmp_path):
    t, x, y = signal()
    write(tmp_path / "in.npz", {"t": t, "x": x, "y": y})
    homodiff("run", tmp_path / "in.npz", "--order", "2", "--plot", tmp_path / "p.png",
             "-o", tmp_path / "o.csv", "-q", check=0)
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------- bad input

def _bad_files(d):
    t, x, y = signal()
    write_csv(d / "ok.csv", {"t": t, "x": x}, text_col="label")
    lines = (d / "ok.csv").read_text().splitlines()
    bad = list(lines)
    bad[1234] = bad[1234].replace(bad[1234].split(",")[1], "1.2.3")
    (d / "cell.csv").write_text("\n".join(bad) + "\n")  # line 1235
    bad = list(lines)
    bad[57] = "0.001," + bad[57].split(",", 1)[1]
    (d / "time.csv").write_text("\n".join(bad) + "\n")  # line 58
    bad = list(lines)
    bad[9] = "," + bad[9].split(",", 1)[1]
    (d / "tnan.csv").write_text("\n".join(bad) + "\n")  # line 10
    # a bad cell far beyond the first block read by pyarrow (1 MiB)
    n = 60000
    tt = H * np.arange(n)
    with open(d / "big.csv", "w") as f:
        f.write("t,x\n")
        for i in range(n):
            f.write(f"{float(tt[i])!r},{'oops' if i == 55000 else repr(float(np.sin(tt[i])))}\n")
    (d / "bad.toml").write_text('method = "sihd2"\nlambda1 = [1,\n')
    (d / "key.toml").write_text('method = "sihd2"\nlamda1 = 3.0\n')
    (d / "range.toml").write_text('alpha = 0.3\n')
    pq.write_table(pa.table({"t": t, "x": x, "s": [f"a{i}" for i in range(N)]}), d / "s.parquet")
    np.savez(d / "m.npz", clock=t, x=x, mat=np.zeros((3, 3)))
    tb = t.copy()
    tb[2100] = tb[2099]  # row 2101 repeats the time of row 2100
    pq.write_table(pa.table({"t": tb, "x": x}), d / "t.parquet", row_group_size=500)
    (d / "ragged.csv").write_text("t,x\n0,1\n0.001,2\n0.002,3,4\n")
    (d / "header.csv").write_text("t,x\n")
    (d / "empty.csv").write_text("")
    write_csv(d / "short.csv", {"v": x[:100]})
    (d / "params.toml").write_text('methods = ["sides"]\n[params.sides]\nalpha = 0.3\n')


BAD = [
    # (args, fragments the one-line message must contain)
    (["run", "missing.csv"], ["missing.csv", "no such file"]),
    (["run", "ok.csv", "-c", "nope"], ["ok.csv", "column 'nope'", "no such column"]),
    (["run", "ok.csv", "-c", "label"], ["ok.csv:2", "column 'label'", "not numeric"]),
    (["run", "cell.csv"], ["cell.csv:1235", "column 'x'", "'1.2.3'"]),
    (["run", "big.csv", "--chunk-size", "5000"], ["big.csv:55002", "column 'x'", "'oops'"]),
    (["run", "time.csv"], ["time.csv:58", "column 't'", "does not increase"]),
    (["run", "tnan.csv"], ["tnan.csv:10", "column 't'", "not finite"]),
    (["run", "ok.csv", "--time", "label"], ["ok.csv:2", "column 'label'", "not numeric"]),
    (["run", "ok.csv", "-m", "sihd3"], ["unknown method 'sihd3'", "sihd2"]),
    (["run", "ok.csv", "--lambda3", "1"], ["unrecognized arguments: --lambda3"]),
    (["run", "ok.csv", "--alpha", "1.5"], ["alpha", "[0.5, 1]"]),
    (["run", "ok.csv", "--theta", "1"], ["theta", "[0, 1)"]),
    (["run", "ok.csv", "--lambda1", "-2"], ["lambda1", "(0, inf)"]),
    (["run", "ok.csv", "--order", "2", "--stage2", "mu=0"], ["mu (stage 2)", "(0, inf)"]),
    (["run", "ok.csv", "--stage2", "mu=2"], ["--order 2"]),
    (["run", "ok.csv", "--config", "bad.toml"], ["bad.toml:2", "malformed TOML"]),
    (["run", "ok.csv", "--config", "key.toml"], ["key.toml", "unknown key 'lamda1'"]),
    (["run", "ok.csv", "--config", "range.toml"], ["alpha", "0.3", "[0.5, 1]"]),
    (["run", "ok.csv", "--config", "none.toml"], ["none.toml", "no such file"]),
    (["run", "ok.csv", "-o", "out.txt"], ["out.txt", ".csv or .parquet"]),
    (["run", "ok.csv", "--h", "0.001", "--time", "t"], ["--time and --h"]),
    (["run", "s.parquet", "-c", "s"], ["s.parquet", "column 's'", "not numeric"]),
    (["run", "t.parquet", "--chunk-size", "64"], ["t.parquet: row 2101", "column 't'",
                                                  "does not increase"]),
    (["run", "m.npz", "-c", "mat", "--h", "0.001"], ["m.npz", "column 'mat'", "not a vector"]),
    (["run", "m.npz", "-c", "x"], ["m.npz", "no time column"]),
    (["run", "ok.xlsx"], ["ok.xlsx", "no such file"]),
    (["run", "ragged.csv"], ["ragged.csv:4", "3 cells, the header has 2"]),
    (["run", "header.csv"], ["header.csv", "no data rows"]),
    (["run", "empty.csv"], ["empty.csv", "Empty CSV file"]),
    (["run", "ok.csv", "--time-unit", "ms", "--h", "0.001"], ["--time-unit", "no time column"]),
    (["compare", "ok.csv", "-r", "nope"], ["ok.csv", "column 'nope'"]),
    (["compare", "ok.csv", "-r", "x", "--methods", "bd,foo"], ["unknown method 'foo'"]),
    (["compare", "ok.csv", "-r", "x", "--config", "params.toml"], ["alpha (sides)", "[0.5, 1]"]),
    (["compare", "ok.csv", "-c", "x", "-r", "v", "--reference-file", "short.csv"],
     ["short.csv", "column 'v'", "has 100 rows"]),
    (["compare", "ok.csv", "-c", "x", "-r", "x", "--window", "50", "60"], ["--window/--skip", "no sample is selected"]),
]


@pytest.fixture(scope="module")
def bad_runs(tmp_path_factory):
    """Every BAD case, run concurrently in one folder: (listing before, results)."""
    d = tmp_path_factory.mktemp("bad")
    _bad_files(d)
    before = only_files(d)
    calls = []
    for args, _ in BAD:
        extra = [] if "-o" in args or args[0] != "run" else ["-o", "result.csv"]
        calls.append(([*args, *extra], d))
    runs = homodiff_many(calls)
    return before, only_files(d), runs


@pytest.mark.parametrize("case", range(len(BAD)), ids=[" ".join(a) for a, _ in BAD])
def test_bad_input_one_line_exit_2_no_output(bad_runs, case):
    before, after, runs = bad_runs
    p = runs[case]
    assert p.returncode == 2, (p.stdout, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("homodiff: error: "), p.stderr
    for frag in BAD[case][1]:
        assert frag in lines[0], (frag, lines[0])
    # nothing written by any case: no output, no temporary file left behind
    assert after == before


def test_unknown_file_type(tmp_path):
    (tmp_path / "a.xlsx").write_bytes(b"PK")
    p = homodiff("run", "a.xlsx", cwd=tmp_path, check=2)
    assert "unknown file type '.xlsx'" in p.stderr


# ---------------------------------------------------------------- compare, methods

def test_compare_json_matches_the_metrics(tmp_path):
    t, x, _ = signal()
    v = 2.0 * np.cos(2.0 * t)
    write(tmp_path / "a.parquet", {"t": t, "q": x, "qd": v})
    write(tmp_path / "ref.csv", {"qd": v})
    p = homodiff("compare", tmp_path / "a.parquet", "-r", "qd", "--methods", "bd,sihd2",
                 "--skip", "0.5", "--json", check=0)
    res = json.loads(p.stdout)
    assert res["column"] == "q" and [r["method"] for r in res["results"]] == ["bd", "sihd2"]
    for r in res["results"]:
        params = dict(r["params"], method=r["method"])
        est = hd.differentiate(x, t=t, **params).velocity
        # independent of homodiff.metrics: plain numpy on the samples t >= t[0] + 0.5 s
        e = (est - v)[t >= t[0] + 0.5]
        assert r["rmse"] == pytest.approx(np.sqrt(np.mean(e * e)), rel=METRIC_SUM_RTOL)
        assert r["max_error"] == np.max(np.abs(e))
    # the reference from a second file gives the same numbers
    p2 = homodiff("compare", tmp_path / "a.parquet", "-c", "q", "-r", "qd", "--reference-file",
                  tmp_path / "ref.csv", "--methods", "bd,sihd2", "--skip", "0.5", "--json",
                  check=0)
    assert json.loads(p2.stdout)["results"] == res["results"]
    # and the text table names every method
    p3 = homodiff("compare", tmp_path / "a.parquet", "-r", "qd", "--window", "1", "2", check=0)
    for m in METHODS:
        assert any(ln.split()[0] == m for ln in p3.stdout.splitlines()[1:]), m


def test_methods_lists_all_nine_consistently_with_the_core():
    p = homodiff("methods", "--json", check=0)
    listed = [m for m in json.loads(p.stdout) if not m["family"]]  # the family: test_cli_family
    assert [m["name"] for m in listed] == list(hd.METHODS)
    assert len(listed) == 9
    for m in listed:
        info = hd.method_info(m["name"])
        names = {q["name"] for q in m["parameters"]}
        assert ("lambda1" in names) == info["uses_gains"]
        assert ("theta" in names) == info["uses_theta"]
        assert m["seed"]
    for name, info in PARAMS.items():
        assert info.range == hd.PARAMETER_RANGES[name], name
    text = homodiff("methods", check=0).stdout
    assert "[S] eq. 12-13, 15; [M] eq. 23-27" in text and "[P] eq. 10-12" in text


# ---------------------------------------------------------------- demo, reproduce

def test_demo(tmp_path):
    p, p2 = homodiff_many([(["demo", "--out", tmp_path / "d", "--json"], None),
                           (["demo", "--out", tmp_path / "e", "--no-plot"], None)])
    assert p.returncode == 0 and p2.returncode == 0, (p.stderr, p2.stderr)
    res = json.loads(p.stdout)
    names = [r["method"] for r in res["velocity"]]
    assert {"bd", "sihd1", "sihd2"} <= set(names)
    assert only_files(tmp_path / "d") == ["demo.csv", "demo.png"]
    table = read(tmp_path / "d" / "demo.csv")
    for m in names:
        est = col(table, f"{m}_velocity")
        row = res["velocity"][names.index(m)]
        tt = col(table, "t")
        e = (est - col(table, "velocity"))[tt >= tt[0] + 0.5]   # the demo skips 0.5 s
        # the printed figure is the RMSE of the written columns (plain numpy,
        # not homodiff.metrics)
        assert row["rmse"] == pytest.approx(np.sqrt(np.mean(e * e)), rel=METRIC_SUM_RTOL)
    assert str(tmp_path / "e") in p2.stdout and "sihd2" in p2.stdout
    assert only_files(tmp_path / "e") == ["demo.csv"]


def test_demo_falls_back_to_the_test_signals(tmp_path, monkeypatch, capsys):
    # In-process: without the simulator the demo uses homodiff.signals.
    from homodiff.cli import main
    monkeypatch.setitem(sys.modules, "homodiff.sim", None)
    assert main(["demo", "--out", str(tmp_path / "d"), "--no-plot", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["signal"].startswith("point-to-point profile")
    assert only_files(tmp_path / "d") == ["demo.csv"]


def test_reproduce_dispatches_to_the_reproduce_modules(tmp_path):
    runs = homodiff_many([(["reproduce", exp, "--help"], tmp_path) for exp in ("pneumatic", "craft")]
                         + [(["reproduce", "craft", "--seed", "-1", "--out", "r"], tmp_path),
                            (["reproduce", "nothing"], tmp_path)])
    for p in runs[:2]:  # the modules' own options are wired
        assert p.returncode == 0 and "--short" in p.stdout and "--json" in p.stdout, p.stderr
    assert runs[2].returncode == 2 and "seed" in runs[2].stderr  # their ValueError: bad input
    assert runs[3].returncode == 2 and "invalid choice: 'nothing'" in runs[3].stderr


def test_no_command_prints_help():
    p = homodiff()
    assert p.returncode == 2 and "run" in p.stdout
