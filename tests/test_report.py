"""homodiff report and the page builder (issue 16): min/max decimation,
a self-contained page, the command's options and bad input, the size of a
10^7-row report, reproduce --html, the demo's readable acceleration. The
pages in a real browser: tests/test_report_browser.py."""

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest



from homodiff.cli import main
from homodiff.report import Column, Estimate, Page, decimate, differentiation_page, minmax_indices

# The bound for a 10^7-row log's page.
MAX_PAGE_BYTES = 20_000_000
# A resource the page would fetch: src/href attributes, CSS url() and
# @import pointing to the network, in the page's markup and style. The
# inlined plotly.js holds URLs as strings (map tiles, its logo's link) for
# features these pages do not use: the scripts are checked to be exactly
# plotly.js, figure data and the page's own code, and the browser test
# records every request the page really makes.
NETWORK_RESOURCE = re.compile(
    r"""(?:\b(?:src|href)\s*=\s*["']?\s*(?:https?:)?//)|(?:url\(\s*["']?\s*(?:https?:)?//)|"""
    r"""(?:@import\s+["']?(?:https?:)?//)""", re.I)


def make_log(path, n=6000, h=1e-3, seed=0):
    t = np.arange(n) * h
    rng = np.random.default_rng(seed)
    q1 = np.sin(2 * t) + 1e-4 * rng.standard_normal(n)
    q2 = 0.5 * np.cos(3 * t) + 1e-4 * rng.standard_normal(n)
    with open(path, "w") as f:
        f.write("t,q1,q2,v1,v2\n")
        for row in zip(t, q1, q2, 2 * np.cos(2 * t), -1.5 * np.sin(3 * t)):
            f.write(",".join(repr(float(x)) for x in row) + "\n")
    return path


# ------------------------------------------------------------ decimation

def test_decimation_keeps_every_bucket_extreme_and_bounds_the_points():
    rng = np.random.default_rng(3)
    y = rng.standard_normal(1_000_003)
    y[777_777] = 50.0   # a spike a stride would miss
    y[123_456] = -40.0
    buckets = 500
    idx = minmax_indices(y, buckets)
    assert idx.size <= 2 * buckets
    assert np.all(np.diff(idx) > 0)  # in time order
    assert 777_777 in idx and 123_456 in idx
    size = -(-y.size // buckets)
    for b in (0, 17, buckets - 1):
        seg = slice(b * size, min((b + 1) * size, y.size))
        kept = y[idx[(idx >= seg.start) & (idx < seg.stop)]]
        assert kept.max() == y[seg].max() and kept.min() == y[seg].min()


def test_decimation_leaves_short_traces_whole_and_marks_gaps():
    y = np.arange(10.0)
    d = decimate(np.arange(10.0), y, 5)
    assert not d.decimated and np.array_equal(d.y, y)
    y = np.r_[np.ones(500), np.full(500, np.nan), np.zeros(500)]
    d = decimate(np.arange(y.size, dtype=float), y, 15)
    assert d.decimated and np.isnan(d.y).any()  # the gap stays a gap
    with pytest.raises(ValueError, match="buckets"):
        minmax_indices(y, 0)


# ------------------------------------------------------------ the page

def _page(n=3000, estimates=2, **kw):
    t = np.arange(n) * 1e-3
    y = np.sin(t)
    est = [Estimate(f"m{i}", "x", np.cos(t) + 1e-3 * i, -np.sin(t), params=f"p={i}",
                    diagnostics=[{"steps": n, "share_sd": 0.9, "share_sd2": 0.8}])
           for i in range(estimates)]
    return differentiation_page("test page", t, [Column("x", y, np.cos(t))], est, **kw)


SCRIPT = re.compile(r"<script([^>]*)>(.*?)</script>", re.S | re.I)


def assert_self_contained(text: str):
    from plotly.offline import get_plotlyjs
    scripts = SCRIPT.findall(text)
    assert scripts[0] == ("", get_plotlyjs())  # the library, inlined whole
    for attrs, body in scripts[1:]:
        assert "src" not in attrs
        if 'type="application/json"' in attrs:
            json.loads(body.replace("<\\/", "</"))  # figure data: JSON only
        else:
            assert not re.search(r"https?:|fetch|XMLHttpRequest|import\(", body)
    markup = SCRIPT.sub("", text)
    found = NETWORK_RESOURCE.findall(markup)
    assert not found, f"network resources in the page: {found[:3]}"
    assert not re.search(r"<link\b|<iframe\b|<img\b", markup, re.I)


def test_page_is_one_self_contained_file(tmp_path):
    page = _page()
    path = tmp_path / "p.html"
    size = page.write(path)
    text = path.read_text()
    assert size == os.path.getsize(path)
    assert_self_contained(text)
    assert "Plotly.newPlot" in text and "plotly.js" in text  # the library is inlined
    assert text.count('class="hd-figure"') == page.figures == 3  # time, spectra, diagnostics
    assert [p.name for p in tmp_path.iterdir()] == ["p.html"]  # no temporary left
    assert "no decimation" in text


def test_a_figure_cannot_close_its_script_element():
    import plotly.graph_objects as go
    p = Page("x")
    p.figure(go.Figure(go.Scatter(x=[0, 1], y=[0, 1], name="</script><b>")))
    html = p.to_html()
    assert "</script><b>" not in html


def test_a_10e7_row_log_gives_a_page_under_the_limit(tmp_path):
    n = 10_000_000
    t = np.arange(n) * 1e-3
    rng = np.random.default_rng(0)
    y = np.sin(0.5 * t) + 1e-3 * rng.standard_normal(n)
    ref = 0.5 * np.cos(0.5 * t)
    est = [Estimate(m, "q", ref + s * rng.standard_normal(n), s * rng.standard_normal(n),
                    diagnostics=[{"steps": n}]) for m, s in (("a", 0.01), ("b", 0.1))]
    est[0].velocity[4_321_987] = 9.0  # a divergence spike must reach the page
    page = differentiation_page("big", t, [Column("q", y, ref)], est)
    size = page.write(tmp_path / "big.html")
    assert size < MAX_PAGE_BYTES
    assert page.decimated
    text = (tmp_path / "big.html").read_text()
    assert "smallest and the largest sample" in text and "10000000 samples" in text
    assert_self_contained(text)


# ------------------------------------------------------------ the command

def test_report_command_writes_the_page(tmp_path, capsys):
    log = make_log(tmp_path / "log.csv")
    out = tmp_path / "r.html"
    rc = main(["report", str(log), "--time", "t", "--columns", "q1,q2", "--reference",
               "v1,v2", "--methods", "sihd2,bd,taylor@2", "--L", "20", "--out", str(out)])
    assert rc == 0
    msg = capsys.readouterr().out
    assert "sihd2 / q1: tuned on the data" in msg  # no gains given: tuned, as run
    text = out.read_text()
    assert_self_contained(text)
    # per column: the time figure and the spectra, then the diagnostics
    assert text.count('class="hd-figure"') == 5
    for what in ("q1: acceleration", "q2: velocity - reference", "rmse", "lag_s",
                 "noise_std", "total_variation", "inside SD", "lambda1="):
        assert what in text, what


def test_report_given_gains_are_not_tuned(tmp_path, capsys):
    log = make_log(tmp_path / "log.csv")
    out = tmp_path / "r.html"
    assert main(["report", str(log), "--columns", "q1", "--methods", "sihd2",
                 "--lambda1", "30", "--lambda2", "200", "--out", str(out)]) == 0
    assert "tuned" not in capsys.readouterr().out
    assert "lambda1=30, lambda2=200" in out.read_text()


def test_report_offline_runs_the_zero_lag_mode(tmp_path, capsys, monkeypatch):
    """--offline: every differentiation call (and the tuner) in causal=False,
    the page says which mode ran."""
    import homodiff as hd
    log = make_log(tmp_path / "log.csv")
    seen = []
    real = hd.differentiate

    def spy(*a, **kw):
        seen.append(kw.get("causal", True))
        return real(*a, **kw)

    monkeypatch.setattr(hd, "differentiate", spy)
    pages = {}
    for mode, extra in (("causal", []), ("offline", ["--offline"])):
        seen.clear()
        out = tmp_path / f"{mode}.html"
        assert main(["report", str(log), "--columns", "q1", "--methods", "sihd2",
                     "--lambda1", "30", "--lambda2", "200", *extra, "--out", str(out)]) == 0
        assert seen and all(c is (mode == "causal") for c in seen), (mode, seen)
        pages[mode] = out.read_text()
        assert f"mode {mode}" in pages[mode]
    capsys.readouterr()


@pytest.mark.parametrize("argv, needle", [
    (["--columns", "q1,q2", "--reference", "v1"], "--reference: give one reference"),
    (["--columns", "q1", "--reference", "nope"], "nope"),
    (["--columns", "zz"], "zz"),
    (["--columns", "q1", "--reference", "q1"], "also a measured column"),
    (["--methods", "nosuch"], "unknown method 'nosuch'"),
])
def test_report_bad_input_names_it_and_writes_nothing(tmp_path, capsys, argv, needle):
    log = make_log(tmp_path / "log.csv", n=300)
    out = tmp_path / "r.html"
    assert main(["report", str(log), *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.csv"]


def test_report_output_must_be_html(tmp_path, capsys):
    log = make_log(tmp_path / "log.csv", n=300)
    assert main(["report", str(log), "--out", str(tmp_path / "r.png")]) == 2
    assert "--out" in capsys.readouterr().err


def test_report_without_plotly_names_the_extra(tmp_path):
    log = make_log(tmp_path / "log.csv", n=300)
    code = ("import sys\nsys.modules['plotly'] = None\n"
            "from homodiff.cli import main\n"
            f"sys.exit(main(['report', {str(log)!r}, '--methods', 'bd', '--out', 'r.html']))\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=tmp_path)
    assert p.returncode == 1
    assert "pip install 'homodiff[report]'" in p.stderr and "Traceback" not in p.stderr
    assert not (tmp_path / "r.html").exists()


def test_reproduce_html_writes_figures_and_tables(tmp_path, capsys):
    out = tmp_path / "rp"
    assert main(["reproduce", "pneumatic", "--short", "--html", "--out", str(out)]) == 0
    text = (out / "pneumatic.html").read_text()
    assert_self_contained(text)
    pngs = [p for p in os.listdir(out) if p.endswith(".png")]
    assert text.count('class="hd-figure"') == len(pngs) == 6  # every figure, interactive
    assert text.count("<table") >= 3  # Table I and Table II at both periods
    assert "Table II, h = 0.2ms" in text and "\x00" not in text
    assert (out / "pneumatic.txt").read_text().count("\x00") == 0  # the text file unchanged


# ------------------------------------------------------------ the demo's PNG

# "Readable": the acceleration estimate drawn on the demo's PNG errs by less
# than this share of the exact acceleration's spread (the issue: the old
# panel's noise was about six times the signal).
READABLE_ERROR_SHARE = 0.2


def test_demo_acceleration_panel_estimate_is_readable(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    rows = {r["estimate"]: r for r in res["acceleration"]}
    import pandas as pd
    d = pd.read_csv(tmp_path / "demo.csv")
    spread = float(d["acceleration"].std())
    assert rows["sihd_order2"]["error_std"] < READABLE_ERROR_SHARE * spread
    assert rows["bd_bd"]["error_std"] > spread  # why bd twice is not drawn
    assert (tmp_path / "demo.png").stat().st_size > 0


def test_matplotlib_figures_become_interactive_ones():
    from homodiff.report.mpl import figure_from_matplotlib
    from homodiff.reproduce.common import new_figure
    mfig, ax = new_figure(2, 1, sharex=True)
    t = np.linspace(0, 1, 50_000)
    ax[0, 0].plot(t, np.sin(t), "k--", label="truth")
    ax[0, 0].plot(t, np.cos(t), lw=0.5, label="_hidden")
    ax[0, 0].axvline(0.5, color="r", ls=":")
    ax[0, 0].set_ylim(-2, 2)
    ax[0, 0].set(title="top", ylabel="rad")
    ax[1, 0].bar([0, 1], [1e-3, 10.0], label="SSE")
    ax[1, 0].set_yscale("log")
    fig, decimated = figure_from_matplotlib(mfig)
    assert decimated  # 50 000 points > 2 * DISPLAY_BUCKETS
    kinds = [tr.type for tr in fig.data]
    assert kinds == ["scatter", "scatter", "bar"]  # axes in order, then their artists
    truth, hidden, bar = fig.data
    assert truth.name == "truth" and truth.line.dash == "dash" and truth.showlegend
    assert not hidden.showlegend
    assert len(truth.x) <= 4000 and np.isclose(np.max(truth.y), np.sin(1.0), rtol=1e-6)
    assert list(fig.layout.yaxis.range) == [-2, 2] and fig.layout.yaxis.title.text == "rad"
    assert fig.layout.yaxis2.type == "log"
    assert [s.x0 for s in fig.layout.shapes] == [0.5]  # the axvline
    assert fig.layout.annotations[0].text == "top"
