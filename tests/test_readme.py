"""The README's and the docs' Python examples run as written, and no
document points outside the repository."""

import re
import warnings
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


#: pages whose examples take over 20 s (they run with the slow tests)
SLOW = {"blocks.md"}


def _blocks(path):
    return BLOCK.findall(path.read_text())


#: pages whose examples still spell the 0.1 API, for the lead (each runs,
#: then fails on the deprecated calls it made)
OLD = set()
_OLD = pytest.mark.xfail(strict=True, raises=AssertionError,
                         reason="the page's examples use 0.1 spellings")


def _marks(p):
    return ([pytest.mark.slow] if p.name in SLOW else []) + (
        [_OLD] if p.name in OLD else [])


@pytest.mark.parametrize("path", [pytest.param(p, marks=_marks(p))
                                  for p in DOCS if _blocks(p)],
                         ids=lambda p: p.name)
def test_examples_run(path, capsys, tmp_path, monkeypatch):
    """Each file's ```python blocks, in order, in one namespace (a later
    block may use an earlier one's names, as a reader would), in a folder
    of their own (what they write stays out of the checkout), in the 0.2
    API: the toolbox's DeprecationWarnings they raise are collected and
    none is allowed."""
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": f"doc_{path.stem}"}
    with warnings.catch_warnings(record=True) as caught:
        warnings.filterwarnings("always", ".*goes in flc_blocks 0.3",
                                DeprecationWarning)
        for i, code in enumerate(_blocks(path)):
            exec(compile(code, f"{path.name}[block {i}]", "exec"), namespace)
    old = sorted({f"{w.filename}:{w.lineno}: {w.message}" for w in caught
                  if "goes in flc_blocks 0.3" in str(w.message)})
    assert not old, old


def test_readme_names_its_pages():
    """The README's tour points to a page for each part, and each exists."""
    text = (ROOT / "README.md").read_text()
    for page in ("blocks", "analysis", "simulation", "reproduction",
                 "deviations"):
        assert f"docs/{page}.md" in text
        assert (ROOT / "docs" / f"{page}.md").exists()
    for line in ('pip install ".[fast,test]"',
                 "flc-blocks reproduce --out results/", "python -m pytest"):
        assert line in text


DEVIATIONS = ["The BNDO inside the SLDO", "Derivatives of the BNDO's estimate",
              "Learner states: centre offsets", "Learner initial values",
              "The learning rules' invariants",
              "Guards on the singular rules", "The FLC-I closed loop",
              "Learning rate and Theorem 2", "BNDO initial state",
              "Measurement noise", "Inputs between samples", "The ideal loop",
              "Real plants", "The learner's units"]


def test_deviations_sections():
    """docs/deviations.md has one section per title the code cites, each
    saying what the paper says, what the toolbox does, why, and the other
    reading; every cross-reference anchor resolves."""
    text = (ROOT / "docs" / "deviations.md").read_text()
    heads = re.findall(r"^## (.+)$", text, re.M)
    assert heads == DEVIATIONS
    for part in text.split("\n## ")[1:]:
        for key in ("**The paper.**", "**Here.**", "**Why.**",
                    "**The other reading.**"):
            assert key in part, (part.splitlines()[0], key)
    anchors = {re.sub(r"[^a-z0-9 -]", "", h.lower()).replace(" ", "-")
               for h in heads}
    for doc in DOCS:
        for ref in re.findall(r"deviations\.md#([a-z0-9-]+)",
                              doc.read_text()):
            assert ref in anchors, (doc.name, ref)


OWN = ["README.md", "docs", "flc_blocks/reproduce", "flc_blocks/cli.py",
       "flc_blocks/__init__.py", "flc_blocks/__main__.py",
       "flc_blocks/metrics.py", "examples/paper_scenario.py",
       "examples/sldo_scenario.py", "examples/interactive_design.py",
       "tests/test_reproduce.py", "tests/test_cli.py", "tests/test_readme.py"]


def test_no_reference_outside_the_repository():
    """No document or module of the reproduction sends a reader to a
    folder beside the repository or to an outside notes file by item
    number: the project's own docs/deviations.md says it."""
    files = []
    for name in OWN:
        p = ROOT / name
        files += sorted(p.rglob("*.*")) if p.is_dir() else [p]
    bad = re.compile(r"\.\./shared|NOTES(\.md| item)")
    hits = [f"{f.relative_to(ROOT)}:{i + 1}"
            for f in files if f.suffix in (".md", ".py")
            for i, line in enumerate(f.read_text().splitlines())
            if bad.search(line) and f.name != "test_readme.py"]
    assert not hits


#: phrases that tell the code's history rather than what it is (history
#: goes to CHANGELOG.md and to the dated files of benchmarks/results/)
HISTORY = re.compile(r"this stop|the (last|previous) stop|previous "
                     r"benchmark|what changed on moving", re.I)


def test_docs_in_the_present_tense():
    """No page of docs/, the README, an example, a benchmark (its dated
    results too) or a module of the package narrates the code's history
    in the words of its development sessions."""
    files = [ROOT / "README.md"] + [
        f for d in ("docs", "examples", "benchmarks", "flc_blocks")
        for f in sorted((ROOT / d).rglob("*")) if f.suffix in (".md", ".py")]
    hits = [f"{f.relative_to(ROOT)}:{i + 1}" for f in files
            for i, line in enumerate(f.read_text().splitlines())
            if HISTORY.search(line)]
    assert not hits


def test_files_named_in_the_docs_exist():
    """Every path of the repository a page or the changelog names (a
    ``docs/``, ``benchmarks/``, ``examples/``, ``tests/`` or
    ``flc_blocks/`` file) is there."""
    path = re.compile(r"\b(?:docs|benchmarks|examples|tests|flc_blocks)/"
                      r"[\w./-]+\.(?:md|py|png|csv|json|ipynb)")
    pages = DOCS + [ROOT / "CHANGELOG.md"]
    missing = sorted({(p.name, ref) for p in pages
                      for ref in path.findall(p.read_text())
                      if not (ROOT / ref).exists()})
    assert not missing
