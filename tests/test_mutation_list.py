"""The bug list of scripts/mutation_check.py still applies to the source
(issue 17): every original snippet is present exactly once, so a refactoring
that moves a line makes this test fail instead of silently dropping a
planted bug; every mutant names existing tests; the list covers the kinds
the issue asks for."""

import ast
import importlib.util
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SCRIPT = REPO / "scripts" / "mutation_check.py"


def _load():
    spec = importlib.util.spec_from_file_location("_mutation_check", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


MC = _load()
MUTANTS = MC.MUTANTS


@pytest.mark.parametrize("m", MUTANTS, ids=[m.name for m in MUTANTS])
def test_original_snippet_is_present_exactly_once(m):
    path = REPO / m.path
    assert path.is_file(), m.path
    assert m.path.startswith("src/homodiff/"), m.path       # only the package is copied
    text = path.read_text(encoding="utf-8")
    assert text.count(m.old) == 1, (
        f"{m.name}: the original text occurs {text.count(m.old)} times in {m.path}; "
        "update MUTANTS in scripts/mutation_check.py")
    assert m.new != m.old
    planted = text.replace(m.old, m.new)
    if m.path.endswith(".py"):
        ast.parse(planted)           # a planted bug is a wrong program, not a syntax error


@pytest.mark.parametrize("m", MUTANTS, ids=[m.name for m in MUTANTS])
def test_each_mutant_names_existing_tests(m):
    assert m.tests, m.name
    for sel in m.tests:
        file, _, node = sel.partition("::")
        f = REPO / file
        assert f.is_file() and f.name.startswith("test_"), sel
        if node:
            names = {n.name for n in ast.walk(ast.parse(f.read_text(encoding="utf-8")))
                     if isinstance(n, ast.FunctionDef)}
            assert node.split("[")[0] in names, sel


def test_names_unique_and_every_kind_covered():
    names = [m.name for m in MUTANTS]
    assert len(set(names)) == len(names)
    kinds = {m.kind for m in MUTANTS}
    assert kinds == {"reproduction", "metrics", "cli", "sim"}
    for kind in kinds:
        assert sum(m.kind == kind for m in MUTANTS) >= 5, kind
    # the two bugs issue 17 names
    olds = {(m.path, m.old, m.new) for m in MUTANTS}
    assert ("src/homodiff/reproduce/craft.py", "WINDOW = (29.0, 31.0)", "WINDOW = (28.0, 31.0)") in olds
    assert ("src/homodiff/reproduce/pneumatic.py", '"sse_ev_true": _sse(v, sig.velocity)',
            '"sse_ev_true": _sse(v, ref.velocity)') in olds
    # and one planted change of each kind the issue lists
    text = " ".join(names)
    for what in ("(window)", "(reference signal)", "(normalisation)", "(method)"):
        assert what in text, what


def test_plant_edits_the_copy_only(tmp_path):
    """plant() changes the scratch copy and refuses a snippet not found once."""
    m = MUTANTS[0]
    dst = tmp_path / Path(m.path).relative_to("src")
    dst.parent.mkdir(parents=True)
    original = (REPO / m.path).read_text(encoding="utf-8")
    dst.write_text(original, encoding="utf-8")
    assert MC.plant(m, tmp_path)
    assert m.new in dst.read_text(encoding="utf-8")
    assert (REPO / m.path).read_text(encoding="utf-8") == original
    assert not MC.plant(m, tmp_path)           # the original is gone from the copy now
