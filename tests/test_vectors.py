"""The shared reference vectors: reproducible, well-formed, complete.

tests/vectors/reference.txt is read by the C tests (core/tests) and by
tests/test_transcription.py; this file checks the file itself.
"""

import math
import subprocess
import sys

import numpy as np
import pytest

import generate
import reference_impl as R
from conftest import VECTORS_DIR, VECTORS_FILE

# Seed parameter sets that must appear (docs/methods.md, "Parameters used in the seeds").
CRAFT = dict(h=1e-3, lambda1=2e4, lambda2=1e4, alpha=0.81, mu=1.0)
PNEU_TABLE_I = [  # (method, lambda1, lambda2, alpha, theta or None)
    ("e2d", 1.5, 0.625, 0.75, None), ("sidl", 1.5, 0.625, 0.75, None),
    ("sidp", 1.5, 0.625, 0.75, 0.0), ("sidmp", 1.5, 0.625, 0.75, 0.5),
    ("sides", 0.25, 0.025, 0.5, None),
]


def test_regenerates_byte_for_byte(tmp_path):
    out = tmp_path / "reference.txt"
    subprocess.run([sys.executable, str(VECTORS_DIR / "generate.py"), str(out)],
                   check=True, capture_output=True, text=True)
    new, old = out.read_bytes(), VECTORS_FILE.read_bytes()
    if new != old:
        a, b = new.decode().splitlines(), old.decode().splitlines()
        first = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))
        pytest.fail(f"regenerated file differs from the committed one at line {first + 1} "
                    f"({len(a)} vs {len(b)} lines); rerun tests/vectors/generate.py and "
                    "commit, or find the non-determinism")


def test_parses_and_is_modest(vectors):
    assert len(vectors) >= 50
    names = [c["name"] for c in vectors]
    assert len(set(names)) == len(names)
    assert 100_000 < VECTORS_FILE.stat().st_size < 3_000_000
    for c in vectors:
        assert 10 <= len(c["y"]) <= 400, c["name"]
        assert all(len(col) == len(c["y"]) for col in c["out"])
        assert len({s["h"] for s in c["stages"]}) == 1, "stages share h"
        if not c["timestamps"]:
            assert all(dt == c["stages"][0]["h"] for dt in c["dt"]), c["name"]


def test_parser_rejects_malformed():
    good = "case a stages 1 samples 1 timestamps 0\nstage bd 0.1 0 0 0 0 0\n0.1 1.0 1.0 0.0\nend\n"
    assert generate.parse(good)[0]["out"] == [[1.0], [0.0]]
    for bad in (good.replace("end\n", ""), good.replace("samples 1", "samples 2"),
                good.replace("stage bd", "stage xx"), good.replace("1.0 0.0", "1.0"),
                good.replace("stages 1", "stages 2")):
        with pytest.raises(ValueError):
            generate.parse(bad)


def test_file_is_the_transcription(vectors):
    """Rerunning every parsed case through reference_impl gives the file's
    numbers bitwise (repr round-trips), so the file is what it claims."""
    for c in vectors:
        stages = [{k: v for k, v in s.items()} for s in c["stages"]]
        outs = R.run_cascade(stages, c["y"], c["dt"] if c["timestamps"] else None)
        for j, (col, ref) in enumerate(zip(outs, c["out"])):
            for i, (a, b) in enumerate(zip(col, ref)):
                assert a == b or (math.isnan(a) and math.isnan(b)), (c["name"], j, i, a, b)


def test_coverage(vectors):
    singles = [c for c in vectors if len(c["stages"]) == 1]
    # every method, alone
    assert {c["stages"][0]["method"] for c in singles} == set(R.METHODS)
    # alpha at 0.5, strictly between, and 1 for every method with gains
    for m in R.GAIN_METHODS:
        alphas = {c["stages"][0]["alpha"] for c in singles if c["stages"][0]["method"] == m}
        assert 0.5 in alphas and 1.0 in alphas and any(0.5 < a < 1.0 for a in alphas), m
    # h*k1 >> 1 and << 1
    hk1 = [s["h"] * s["lambda1"] * s["mu"] for c in vectors for s in c["stages"]
           if s["method"] in R.GAIN_METHODS]
    assert max(hk1) >= 10 and min(hk1) <= 1e-3
    # the seeds' sets
    st = [s for c in vectors for s in c["stages"]]
    assert any(s["method"] in ("sihd1", "sihd2") and s["theta"] == 0.9
               and all(s[k] == v for k, v in CRAFT.items()) for s in st)
    for h in (2e-4, 0.2):
        for m, l1, l2, a, th in PNEU_TABLE_I:
            assert any(s["method"] == m and s["h"] == h and (s["lambda1"], s["lambda2"], s["alpha"])
                       == (l1, l2, a) and (th is None or s["theta"] == th) for s in st), (m, h)
    # cascades of 2 and 3 stages, mixed methods
    ks = {len(c["stages"]) for c in vectors}
    assert {2, 3, R.MAX_STAGES} <= ks
    assert any(len({s["method"] for s in c["stages"]}) > 1 for c in vectors if len(c["stages"]) > 1)
    # timestamps, rejections: bad samples (also first), bad periods, both in cascades
    assert any(c["timestamps"] for c in vectors) and any(not c["timestamps"] for c in vectors)
    assert any(not math.isfinite(c["y"][0]) for c in vectors)
    assert any(any(math.isinf(v) for v in c["y"]) for c in vectors)
    assert any(c["timestamps"] and any(not (math.isfinite(d) and d > 0) for d in c["dt"][1:])
               for c in vectors)
    assert any(len(c["stages"]) > 1 and c["timestamps"]
               and any(not math.isfinite(v) for v in c["y"]) for c in vectors)
    # NaN outputs only before the first accepted sample
    for c in vectors:
        first = next(i for i, v in enumerate(c["y"]) if math.isfinite(v))
        for col in c["out"]:
            assert all(math.isnan(v) for v in col[:first]), c["name"]
            assert all(math.isfinite(v) for v in col[first:]), c["name"]


def test_projector_branches_are_exercised(vectors):
    """The SIHD/SIDP cases visit both sides of SD (and of SD' for SIHD-2),
    and some case is locked up (never inside SD)."""
    inside_both = inside_none = outside_sd2 = locked = 0
    for c in vectors:
        if len(c["stages"]) != 1 or c["stages"][0]["method"] not in R.PROJECTOR_METHODS:
            continue
        s = c["stages"][0]
        d = R.run_diag(s["method"], {k: v for k, v in s.items() if k != "method"}, c["y"],
                       c["dt"] if c["timestamps"] else None)
        if 0 < d.inside_sd < d.steps:
            inside_both += 1
        if d.inside_sd <= 1:  # the first step (e = 0) is inside
            inside_none += 1
            locked += s["method"] in ("sihd1", "sihd2")
        if s["method"] == "sihd2" and 0 < d.inside_sd2 < d.inside_sd:
            outside_sd2 += 1
    assert inside_both >= 5 and inside_none >= 2 and outside_sd2 >= 2 and locked >= 2


# ------------------------------------------------------------ hand-derived
# A few cases computed by hand from the equations of docs/methods.md, not by
# tests/vectors/generate.py or reference_impl: a shared mistake of the
# generator and the core would pass every test above, not these. Inputs are
# chosen so that every intermediate is a short binary fraction (exact in
# double), except where a power is taken.

# The core's own exp/log power (docs/methods.md, "Powers") is a few 1e-16
# relative from the exact value: a power of 16 or 1/16 is not bit-exact.
POW_RTOL = 1e-15

HAND_CASES = [
    # E2D at alpha = 1 (both powers are e itself), h = 0.5, k1 = 2, k2 = 1:
    #   z1+ = z1 + h (z2 + k1 e),  z2+ = z2 + h k2 e
    #   y0 = 1: start z = (1, 0), e = 0
    #   y1 = 3: e = 2:    z1 = 1 + .5 (0 + 4) = 3,       z2 = 0 + .5 * 2 = 1
    #   y2 = 4: e = 1:    z1 = 3 + .5 (1 + 2) = 4.5,     z2 = 1 + .5 * 1 = 1.5
    #   y3 = 4: e = -.5:  z1 = 4.5 + .5 (1.5 - 1) = 4.75, z2 = 1.5 - .25 = 1.25
    ("e2d alpha=1", dict(method="e2d", h=0.5, lambda1=2.0, lambda2=1.0, alpha=1.0),
     [1.0, 3.0, 4.0, 4.0], [1.0, 3.0, 4.5, 4.75], [0.0, 1.0, 1.5, 1.25], 0.0),
    # E2D at alpha = 0.75, h = 0.25, k1 = 1, k2 = 2: |e|^.75 and |e|^.5 of 16 and 1/16
    #   y0 = 0: z = (0, 0)
    #   y1 = 16: e = 16, [e]^.75 = 8, [e]^.5 = 4:  z1 = .25 (0 + 8) = 2,  z2 = .25 * 2 * 4 = 2
    #   y2 = 2 - 1/16: e = -1/16, [e]^.75 = -1/8, [e]^.5 = -1/4:
    #       z1 = 2 + .25 (2 - 1/8) = 2.46875,  z2 = 2 + .25 * 2 * (-1/4) = 1.875
    ("e2d alpha=0.75", dict(method="e2d", h=0.25, lambda1=1.0, lambda2=2.0, alpha=0.75),
     [0.0, 16.0, 2.0 - 1 / 16], [0.0, 2.0, 2.46875], [0.0, 2.0, 1.875], POW_RTOL),
    # SIHD-2 at alpha = 0.5, theta = 0, h = 1, k1 = 2, k2 = 1: l1 = k1 h = 2, l2 = k2 h^2 = 1,
    # inside_1 <=> |e|^.5 < 2 <=> |e| < 4;  inside_2 <=> |e| < 1;  E = 1 inside_1.
    #   z2+ = z2 + E h k2 |e|^0 N2,  z1+ = z1 + h (z2+ + k1 |e|^.5 N1)
    #   y0 = 0: z = (0, 0) (inside both: e = 0)
    #   y1 = .25: inside both: N2 = e / l2 = .25, N1 = [e]^.5 / l1 = .25:
    #       z2 = .25,  z1 = 0 + (.25 + 2 * .5 * .25) = .5
    #   y2 = 2.5: e = 2, inside_1 only: N2 = sign = 1, N1 = sqrt2 / 2 (k1 |e|^.5 N1 = e = 2):
    #       z2 = .25 + 1 = 1.25,  z1 = .5 + (1.25 + 2) = 3.75
    #   y3 = 12.75: e = 9, outside SD: E = 0, N1 = 1, k1 |e|^.5 = 6:
    #       z2 = 1.25,  z1 = 3.75 + (1.25 + 6) = 11
    ("sihd2 theta=0", dict(method="sihd2", h=1.0, lambda1=2.0, lambda2=1.0, alpha=0.5, theta=0.0),
     [0.0, 0.25, 2.5, 12.75], [0.0, 0.5, 3.75, 11.0], [0.0, 0.25, 1.25, 1.25], POW_RTOL),
    # SIHD-2 with theta = .5 (same gains): inside_1 <=> .5 |e|^.5 < 2 <=> |e| < 16,
    # inside_2 <=> .5 |e| < 1 <=> |e| < 2; inside, the products are (1-theta) e and (1-theta) e / h.
    #   y1 = 1: inside both: z2 = 0 + .5,  z1 = 0 + (.5 + .5) = 1
    #   y2 = 5: e = 4, inside_1 only: N2 = 1: z2 = .5 + 1 = 1.5;
    #       N1 = .5 * 2 / 2 = .5, k1 |e|^.5 N1 = 2 = (1-theta) e:  z1 = 1 + (1.5 + 2) = 4.5
    ("sihd2 theta=0.5", dict(method="sihd2", h=1.0, lambda1=2.0, lambda2=1.0, alpha=0.5, theta=0.5),
     [0.0, 1.0, 5.0], [0.0, 1.0, 4.5], [0.0, 0.5, 1.5], POW_RTOL),
    # BD, h = .5: v = (y_k - y_{k-1}) / h, first velocity 0; outputs (y_k, v_k)
    ("bd", dict(method="bd", h=0.5), [1.0, 4.0, 2.0, 2.0], [1.0, 4.0, 2.0, 2.0],
     [0.0, 6.0, -4.0, 0.0], 0.0),
]


@pytest.mark.parametrize("name, params, y, z1, z2, rtol", HAND_CASES, ids=[c[0] for c in HAND_CASES])
def test_hand_derived_cases(hd, name, params, y, z1, z2, rtol):
    p = dict(params)
    method, h = p.pop("method"), p.pop("h")
    r = hd.differentiate(y, h, method=method, **p)
    np.testing.assert_allclose(r.position, z1, rtol=rtol, atol=0)
    np.testing.assert_allclose(r.velocity, z2, rtol=rtol, atol=0)
    # and the transcription the generator uses agrees with the hand
    stage = dict(dict(lambda1=1.0, lambda2=1.0, alpha=1.0, mu=1.0, theta=0.0), **params)
    outs = R.run_cascade([stage], y)
    np.testing.assert_allclose(outs[0], z1, rtol=rtol, atol=0)
    np.testing.assert_allclose(outs[1], z2, rtol=rtol, atol=0)


def test_hand_derived_sihd2_counts_the_projector_steps(hd):
    # the "sihd2 theta=0" case: e = 0, .25 inside SD and SD'; e = 2 inside SD only; e = 9 outside
    r = hd.differentiate([0.0, 0.25, 2.5, 12.75], 1.0, method="sihd2", lambda1=2.0, lambda2=1.0,
                         alpha=0.5, theta=0.0)
    assert int(r.diagnostics.inside_sd) == 3 and int(r.diagnostics.inside_sd2) == 2


def test_hand_derived_bd_over_a_rejected_sample(hd):
    # t = 0, .5, 1, 1.5; the NaN at t = 1 is rejected: its output is the
    # prediction over the gap (z1 + gap z2, z2) = (4 + .5 * 6, 6); the next
    # sample steps over h + gap = 1 s: v = (2 - 4) / 1 = -2.
    r = hd.differentiate([1.0, 4.0, np.nan, 2.0], t=[0.0, 0.5, 1.0, 1.5], method="bd")
    np.testing.assert_array_equal(r.position, [1.0, 4.0, 7.0, 2.0])
    np.testing.assert_array_equal(r.velocity, [0.0, 6.0, 6.0, -2.0])
