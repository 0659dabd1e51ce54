"""The CLI's half of issue 13 item 10: estimates that the package's
diagnostics judge chattering or diverged are warned about in the summary of
`run` (like the lock-up warning) and listed by `compare`. Skipped where the
installed package does not judge them yet (Diagnostics without `diverged`)."""

import dataclasses
import json

import numpy as np
import pytest

from test_cli import CRAFT_FLAGS, homodiff, write_csv

import homodiff as hd  # a broken build fails collection (issue 17), it is not skipped
if "diverged" not in {f.name for f in dataclasses.fields(hd.Diagnostics)}:
    pytest.skip("this homodiff's diagnostics do not judge chattering/divergence",
                allow_module_level=True)

N = 3000
H = 1e-3


def test_run_and_compare_flag_a_diverging_explicit_euler(tmp_path):
    t = H * np.arange(N)
    q = np.sin(2 * t)
    write_csv(tmp_path / "a.csv", {"t": t, "q": q, "qd": 2 * np.cos(2 * t)})
    # E2D with the CRAFT gains at 1 ms: h*k1 = 20, far beyond its stability.
    p = homodiff("run", "a.csv", "-c", "q", "-m", "e2d", "-o", "o.csv", cwd=tmp_path, check=0)
    assert "column 'q': the estimate" in p.stderr, p.stderr
    assert "diverged" in p.stderr or "chatters" in p.stderr, p.stderr
    ok = homodiff("run", "a.csv", "-c", "q", "-m", "sihd2", "-o", "s.csv", cwd=tmp_path, check=0)
    assert "the estimate" not in ok.stderr, ok.stderr
    # compare without gains tunes them (the package's default): the CRAFT set pinned
    p = homodiff("compare", "a.csv", "-c", "q", "-r", "qd", "--methods", "e2d,sihd2", "--json",
                 *CRAFT_FLAGS, cwd=tmp_path, check=0)
    rows = {r["method"]: r for r in json.loads(p.stdout)["results"]}
    assert rows["e2d"]["diverged"] or rows["e2d"]["chattering"]
    assert not rows["sihd2"]["diverged"] and not rows["sihd2"]["chattering"]
