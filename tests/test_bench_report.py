"""docs/benchmarks.md cannot drift from its run (issue 17).

- The page is exactly what bench/report.py renders from docs/benchmarks.json
  (after editing bench/notes.md: ``python -m bench --report-only
  docs/benchmarks.json``).
- Every {{key}} the notes cite is a figure of the run.
- The notes' figures that are *not* from the run are the reviewed ones
  below, each with its reason (a separate measurement, a target, a setting
  of the benchmark); a new hand-typed figure fails this test until it is
  templated from the run (bench/report.py, note_values) or listed here.
  The settings among them are checked against the code that defines them.
"""

import json
import re
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
NOTES = REPO / "bench" / "notes.md"
PAGE = REPO / "docs" / "benchmarks.md"
JSON = REPO / "docs" / "benchmarks.json"

if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))
from bench import report  # noqa: E402

SEPARATE = "a separate measurement, marked as such in the text"
TARGET = "a target of the issues, not a measurement"
SETTING = "a setting of the benchmark or of the simulator (checked below)"
DOMAIN = "an order or a range of orders, not a figure"

# (figure as typed, reason), in the order of the notes.
HAND_TYPED = [
    ("1–5", DOMAIN), ("1.5", TARGET),
    # the family's misses re-measured alone (23 Dec, the same AMD machine)
    ("23", SEPARATE), ("1.29–1.33", SEPARATE), ("1.38–1.43", SEPARATE), ("1.55–1.68", SEPARATE),
    ("0.9", SETTING), ("1–7", DOMAIN),
    # hot path before / after (micro-benchmarks of 15 Dec, the Intel machine)
    ("15", SEPARATE), ("1.52", SEPARATE), ("1.80", SEPARATE), ("1.55–1.70", SEPARATE),
    ("2–4", DOMAIN), ("1.61–1.93", SEPARATE), ("2–5", DOMAIN), ("1.19", SEPARATE),
    ("1.57", SEPARATE), ("1.65", SEPARATE), ("1.88", SEPARATE), ("1.24", SEPARATE),
    ("1.29", SEPARATE), ("1.25", SEPARATE), ("15", SEPARATE),
    ("0–3", DOMAIN),
    ("1.5", TARGET),
    ("13", SEPARATE), ("13", SEPARATE), ("25.6", SEPARATE), ("18.4", SEPARATE),  # perf; own float power vs powf
    ("1.5", TARGET),
    ("13", SEPARATE), ("25", SEPARATE), ("21", SEPARATE),     # E2D, SIDES in float on 13 Dec
    ("1.5", TARGET),                                          # BD memory-bound (report._targets)
    ("13", SEPARATE), ("1.6", SEPARATE), ("762", SEPARATE), ("2.8–3.5", SEPARATE),
    ("16", SEPARATE), ("33–65", SEPARATE),                    # the 10^8 page-fault study
    ("13", SEPARATE), ("142", SEPARATE),                      # derivative's Kalman trial
    ("50", SETTING),                                          # outliers: 50 sigma
    ("0.04", SETTING), ("0.15", SETTING),                     # the pneumatic reference
    ("16", SETTING),                                          # the family's omega grid
]

# A figure: a decimal, a range, or an integer above 10 (not 10^k); small
# integers (orders, counts of channels) are words here.
_FIGURE = re.compile(r"(?<![\w.^])[−-]?\d+(?:\.\d+)?(?:[–-]\d+(?:\.\d+)?)?(?![\w^])")


def hand_typed_figures(text: str) -> list[str]:
    plain = re.sub(r"\{\{[^{}]+\}\}", "§", text)
    out = []
    for m in _FIGURE.finditer(plain):
        x = m.group(0)
        if "." in x or "–" in x or (x.isdigit() and int(x) > 10):
            out.append(x)
    return out


@pytest.fixture(scope="module")
def run():
    return json.loads(JSON.read_text(encoding="utf-8"))


def test_page_is_rendered_from_its_json(run):
    page = PAGE.read_text(encoding="utf-8")
    assert page == report.markdown(run), (
        "docs/benchmarks.md is not what bench/report.py renders from docs/benchmarks.json: "
        "rerun `python -m bench --report-only docs/benchmarks.json` (or the benchmark)")


def test_notes_cite_only_figures_of_the_run(run):
    keys = re.findall(r"\{\{([^{}]+)\}\}", NOTES.read_text(encoding="utf-8"))
    vals = report.note_values(run)
    assert len(keys) > 100
    missing = sorted({k.strip() for k in keys} - set(vals))
    assert not missing, missing
    assert "}}?" not in report.fill_notes(NOTES.read_text(encoding="utf-8"), run)


def test_hand_typed_figures_are_the_reviewed_ones():
    got = hand_typed_figures(NOTES.read_text(encoding="utf-8"))
    want = [f for f, _ in HAND_TYPED]
    assert got == want, (
        "bench/notes.md types a figure that is not from the run: template it "
        "(bench/report.py, note_values) or list it in HAND_TYPED with its reason; "
        f"new: {sorted(set(got) - set(want))}, gone: {sorted(set(want) - set(got))}")


def test_the_settings_quoted_are_those_of_the_code():
    from homodiff.sim.pneumatic import PneumaticParameters
    from bench import accuracy

    p = PneumaticParameters()
    assert (p.ref_amplitude, p.ref_omega) == (0.04, 0.15)
    assert accuracy.OUTLIER_SIGMAS == 50.0 and accuracy.OUTLIER_RATE == 0.01     # "1 % ... 50 σ"
    text = NOTES.read_text(encoding="utf-8")
    assert "1 % of the samples off by 50 σ" in text
    assert "a grid of 16 values of ω × 2 values of α" in text
    src = (REPO / "bench" / "accuracy.py").read_text(encoding="utf-8")
    assert "k = 4 if small else 16" in src                # the full run's omega grid
    assert "θ = 0.9" in text
    fam = json.loads(JSON.read_text(encoding="utf-8"))["c"]["family"]
    assert fam["theta"] == 0.9                            # the family part's theta


def test_stale_statements_are_gone():
    """Statements found contradicted by the run (issue 17, and this pass:
    SIDES's seed-gain lag is at the search bound *ahead* on some problems,
    not "more than 300 ms late") are not typed back in."""
    text = NOTES.read_text(encoding="utf-8")
    for stale in ("SIDP = SIDMP = E2D to 3 digits", "within 20 %", "< 0.5 % of the velocity range",
                  "more than 300 ms late", "52–72 ns", "on 8 of the 10 problems", "0.5–15 %",
                  # the AMD run of 23 Dec (a quiet C suite)
                  "at its busiest", "a miss of the 1.5× target in this run", "load still about 4.5",
                  "2.4x the best offline", "the same loaded machine", "wins none of the homogeneity"):
        assert stale not in text, stale
