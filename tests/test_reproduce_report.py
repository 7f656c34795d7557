"""What REPORT.md says and how the reproduction is built: the paper's
claims apart from the project's findings, both readings of settling, the
shortened run's caveat, configurations on every table and figure, legends
that cover no data, the learner's starts, an acyclic reproduce package.
"""

import ast
import csv
from pathlib import Path

import numpy as np
import pytest

import flc_blocks as fb
from flc_blocks.reproduce import Study, ablation, claims as C, figures, \
    learner, summary
from flc_blocks.reproduce.pipeline import PARTS

PACKAGE = Path(fb.__file__).parent / "reproduce"


def _imports(path):
    """The reproduce modules a module imports, at any depth of its code."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                out.add(node.module.split(".")[0])
            else:
                out |= {a.name for a in node.names}
    return out & {p.stem for p in PACKAGE.glob("*.py")}


def test_reproduce_import_graph_has_no_cycle():
    """Every import among flc_blocks/reproduce's modules, function-level
    ones included, forms a graph without a cycle (depth-first search)."""
    graph = {p.stem: _imports(p) - {p.stem} for p in PACKAGE.glob("*.py")}
    state = {}

    def visit(node, path):
        state[node] = "open"
        for nxt in graph[node]:
            assert state.get(nxt) != "open", \
                f"import cycle: {' -> '.join(path + [nxt])}"
            if nxt not in state:
                visit(nxt, path + [nxt])
        state[node] = "done"
    for node in graph:
        if node not in state:
            visit(node, [node])
    assert not graph["report"] - {"segments", "study"}   # imports no study


# -------------------------------------------------------- settling time

T = np.linspace(0.0, 20.0, 20001)


def _settle(peak, tau):
    """x1 = peak exp(-t/tau): own-peak 2 % settling tau ln 50, inside the
    band b after tau ln(peak / b)."""
    return peak * np.exp(-T / tau)


def test_settling_common_band_reading():
    """The common band |x1| < b: a small slow response is inside at once
    (0 s) when its peak is below b; a large fast one after tau ln(peak/b);
    so the small one settles first by this reading (the one counted)."""
    b = 0.0167
    small, large = _settle(0.0119, 10.0), _settle(0.446, 2.0)
    common = {"a": C.band_settling(T, small, b),
              "b": C.band_settling(T, large, b)}
    assert common["a"] == 0.0
    assert common["b"] == pytest.approx(2.0 * np.log(0.446 / b), abs=2e-3)
    assert C.settling_verdicts({"a": 1.0, "b": 0.5}, common, "a") == \
        {"common band": True, "own peak": False}
    assert C.COUNTED_SETTLING == "common band"


def test_settling_own_peak_reading():
    """2 % of its own peak: exp(-t/tau) settles at tau ln 50, so the slow
    small response (tau = 10: 39.1 s, beyond the segment) loses to the
    fast large one (tau = 2: 7.82 s) by this reading."""
    from flc_blocks.metrics import settling_time
    own = {"a": settling_time(T, _settle(0.0119, 10.0), 0.0,
                              response="return"),
           "b": settling_time(T, _settle(0.446, 2.0), 0.0,
                              response="return")}
    assert own["a"] == pytest.approx(20.0)          # never inside: the span
    assert own["b"] == pytest.approx(2.0 * np.log(50.0), abs=2e-3)
    assert C.settling_verdicts(own, {"a": 0.0, "b": 0.0}, "a") == \
        {"common band": False, "own peak": False}
    assert C.settling_verdicts(own, {"a": 0.0, "b": 7.0}, "a")["own peak"] \
        is False


# ------------------------------------------------------ shortened runs

def test_quick_caveat_and_marks(tmp_path):
    """A shortened run's REPORT begins with a sentence that says how; a
    claim whose verdict differs from the full run's claims.csv is marked."""
    text = summary.quick_caveat(Study.quick())
    assert text.startswith("This is a shortened run (--quick): horizon 3 s "
                           "instead of 60 s")
    assert summary.quick_caveat(Study()) is None
    with open(tmp_path / summary.CLAIMS_FILE, "w", newline="") as f:
        w = csv.DictWriter(f, ["name", "claim", "holds"])
        w.writeheader()
        w.writerow({"name": "x", "claim": "X", "holds": "yes"})
        w.writerow({"name": "y", "claim": "Y", "holds": "no"})
    full = summary.full_run_verdicts(tmp_path)
    assert full == {("x", "X"): "yes", ("y", "Y"): "no"}
    rows = [{"name": "x", "claim": "X", "holds": "no"},
            {"name": "y", "claim": "Y", "holds": "no"},
            {"name": "z", "claim": "Z", "holds": "no"}]
    marked, extra = summary._marked(rows, Study.quick(), full)
    assert extra == ["full_run"]
    assert [r["full_run"] for r in marked] == [
        "**differs: yes**", "same", "not in the full run"]
    assert summary._marked(rows, Study(), full) == (rows, [])


# ------------------------------------------------ one short reproduction

#: The tests below share one shortened reproduction (about 40 s): slow.
pytestmark_short = pytest.mark.slow


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    """A shortened reproduction (1.5 s, 2 seeds) and the folder it wrote."""
    study = Study.quick(t_end=1.5, input_hold="linear")
    out = tmp_path_factory.mktemp("short") / "r"
    return study, fb.reproduce(out, study, progress=False), out


@pytestmark_short
def test_report_counts_only_the_papers_claims(short):
    study, res, out = short
    text = (out / "REPORT.md").read_text()
    assert text.startswith("# Reproduction of Kayacan & Fossen (2019)\n\n"
                           "This is a shortened run (--quick)")
    paper = [r for r in res["claims"] if r["source"] == "paper"]
    own = [r for r in res["claims"] if r["source"] == "project"]
    held = sum(r["holds"] == "yes" for r in paper)
    assert f"**{held} of {len(paper)} of the paper's claims hold**" in text
    first = text.split("## The paper's claims")[1].split("\n## ")[0]
    for r in own:
        assert r["claim"].replace("|", "\\|") not in first
    assert "## This project's findings" in text
    assert "with some derivative realization" not in text   # no search claim
    assert {r["name"] for r in own} >= {"theorem2_alpha", "beats_the_filter"}


@pytestmark_short
def test_every_table_names_its_configuration(short):
    study, res, out = short
    for md in out.glob("*.md"):
        assert "Configuration:" in md.read_text(), md.name
    for md in ("metrics.md", "table1.md", "learner.md", "sldo_grid.md"):
        assert "the BNDO (7) (l1 = 5) and the filter of its estimate (wf = " \
               "50, zeta = 0.7)" in (out / md).read_text(), md
    text = (out / "REPORT.md").read_text()
    assert "wo = 50" not in text.split("of the paper's design:")[1].split(
        ";")[0]                      # the observer's tuning: not the paper's


@pytestmark_short
def test_ablation_table(short):
    study, res, out = short
    rows = res["ablation"]
    assert {r["design"] for r in rows} == {d for d, _, _ in ablation.DESIGNS}
    assert {r["snr_db"] for r in rows} == {np.inf, 20.0, 40.0}
    text = (out / "ablation.md").read_text()
    assert "FLC-HODO" in text and "learner off" in text


@pytestmark_short
def test_learner_starts_in_learner_md(short):
    study, res, out = short
    starts = [r for r in res["learner"] if r["part"] == "starts"]
    assert [r["start"] for r in starts] == list(learner.STARTS)
    text = (out / "learner.md").read_text()
    assert "## The learner's unstated start" in text
    for name in learner.STARTS:
        assert f"| {name} |" in text


@pytestmark_short
def test_no_legend_covers_data_in_any_saved_figure(short):
    """Every figure the reproduction saves, drawn again from its rows: no
    plotted point inside a legend's or a note's box
    (`figures.legend_overlaps`)."""
    study, res, out = short
    from flc_blocks.reproduce.runner import run_cases, run_controllers
    figs = figures.draw_figures(study, run_controllers(study))
    for part in PARTS:
        if part.figure is not None:
            results = run_cases(study, part.cases(study))
            figs |= part.figure(part.rows(study, results), study, results)
    saved = {p.name for p in out.glob("*.png")}
    assert set(figs) == saved
    import matplotlib.pyplot as plt
    try:
        for name, fig in figs.items():
            assert figures.legend_overlaps(fig) == [], name
    finally:
        for fig in figs.values():
            plt.close(fig)


def test_every_public_name_of_the_package_resolves():
    """Each name of ``flc_blocks.reproduce.__all__`` imports from the
    module the lazy table names."""
    import importlib
    package = importlib.import_module("flc_blocks.reproduce")
    for name in package.__all__:
        assert getattr(package, name) is not None, name
