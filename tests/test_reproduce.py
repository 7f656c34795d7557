"""`flc-blocks reproduce`: every file written, every number finite, the same
files twice, the runs counted before the first the runs made; the full run
the committed one; half-open segments; figures that agree with the tables;
each claim's criterion shown to flip; the input hold."""

import csv
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import flc_blocks as fb
from flc_blocks import cli
from flc_blocks.reproduce import claims as C
from flc_blocks.reproduce import figures as F
from flc_blocks.reproduce import runner as R
from flc_blocks.reproduce import study as St
from flc_blocks.reproduce import pipeline
from flc_blocks.reproduce import (OUTPUT_FILES, Study, judge,
                                  run_controllers, segment_metrics,
                                  signal_extremes)
from flc_blocks.reproduce.summary import full_run_verdicts

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = ROOT / "docs" / "reproduction"

FIGURES = sorted(F.FIGURES)
#: The side studies' figures (learner, peers, derivatives, real plants,
#: actuation).
STUDY_FIGURES = ["fig_learner.png", "fig_peers_x1.png", "fig_derivatives.png",
                 "plants_supply_vessel.png", "plants_dc_motor.png",
                 "fig_ablation.png", "fig_actuation.png"]
LINEAR = {"input_hold": "linear"}        # runs on simulate before input_hold


def _numbers(path):
    """Every non-empty cell of a CSV that is not a word, as a float."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    assert rows, f"{path.name} has no rows"
    values = []
    for row in rows:
        for key, cell in row.items():
            if key in ("controller", "segment", "realization", "command",
                       "signal", "part", "variant", "late_window", "kind",
                       "parameter", "derivative", "tuning", "plant",
                       "noise", "design", "claim", "evidence", "criterion",
                       "measured", "holds", "source", "name",
                       "at_theory_alpha", "learner_off", "start", "centres",
                       "spreads", "takes_over", "q_adapts", "limit",
                       "learner"):
                continue
            if cell != "":
                values.append((key, float(cell)))
    return rows, values


#: What the quick fixture's `reproduce` returned.
_QUICK = {}


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("quick") / "results"
    real = pipeline.reproduce

    def keep(*args, **kw):
        _QUICK["result"] = real(*args, **kw)
        return _QUICK["result"]
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pipeline, "reproduce", keep)
        assert cli.main(["reproduce", "--quick", "--out", str(out),
                         "--input-hold", "linear", "--no-progress"]) == 0
    return out


def test_quick_runs_planned_are_the_runs_made(quick):
    """The quick selection: the runs counted before the first
    (`planned_runs`, from the plan the runner is given) are the runs made,
    none skipped; the count is not clamped, so one more would show."""
    runs = _QUICK["result"]["runs"]
    assert runs == {"planned": pipeline.planned_runs(Study.quick(**LINEAR)),
                    "made": runs["planned"], "skipped": 0}


@pytest.mark.slow
def test_full_run_is_the_committed_one(tmp_path):
    """The full run (`flc-blocks reproduce --out docs/reproduction`'s
    settings): its runs counted before the first are the runs made, and
    every table it writes is docs/reproduction's, byte for byte (the
    manifest aside, which records the command and the commit)."""
    res = fb.reproduce(tmp_path / "full", Study(), progress=False)
    assert res["runs"] == {"planned": pipeline.planned_runs(Study()),
                           "made": res["runs"]["planned"], "skipped": 0}
    for name in OUTPUT_FILES:
        if name != "manifest.json":
            assert (tmp_path / "full" / name).read_bytes() == \
                (COMMITTED / name).read_bytes(), name


def test_packaged_verdicts_are_the_committed_runs():
    """The verdicts a shorter run compares with, installed with the
    package, are docs/reproduction/claims.csv's (refresh
    flc_blocks/reproduce/full_run_claims.csv from it after a full run)."""
    with open(COMMITTED / "claims.csv", newline="") as f:
        want = {(r["name"], r["claim"]): r["holds"]
                for r in csv.DictReader(f)}
    assert full_run_verdicts() == want == full_run_verdicts(COMMITTED)


@pytest.fixture(scope="module")
def paper():
    """The paper's study (60 s), its four loops and their metrics."""
    s = Study(**LINEAR)
    return C.evidence(s)


def test_every_file_and_finite_numbers(quick):
    names = {p.name for p in quick.iterdir()}
    assert set(FIGURES + STUDY_FIGURES + OUTPUT_FILES) == names
    for name in FIGURES + STUDY_FIGURES:
        assert (quick / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for name in ("metrics.csv", "table1.csv", "sldo_grid.csv",
                 "bandwidth_noise.csv", "extremes.csv", "learner.csv",
                 "peers.csv", "derivatives.csv", "plants.csv"):
        rows, values = _numbers(quick / name)
        bad = [(k, v) for k, v in values
               if not (math.isfinite(v) or (k == "snr_db" and v == math.inf))]
        assert not bad, f"{name}: non-finite {bad}"
    rows, _ = _numbers(quick / "metrics.csv")
    assert len(rows) == 4 * 3                   # controllers x segments
    assert all(r["rms_est_error"] == "" for r in rows
               if r["controller"] in ("FLC", "FLC-I"))
    assert all(r["rms_est_error"] != "" for r in rows
               if r["controller"] in ("FLC-BNDO", "FLC-SLDO"))
    rows, _ = _numbers(quick / "table1.csv")
    assert [float(r["snr_db"]) for r in rows] == [20.0, 40.0, 80.0]
    assert [float(r["paper_type2"]) for r in rows] == [0.5542, 0.0129, 0.0016]
    assert all(int(r["seeds"]) == 2 for r in rows)
    report = (quick / "REPORT.md").read_text()
    for head in ("## The paper's claims", "## This project's findings",
                 "## What produces FLC-SLDO's results",
                 "## FLC-SLDO's numbers", "## Table 1",
                 "## Derivative bandwidth against noise"):
        assert head in report
    for outside in ("NOTES", "/".join(["..", "shared"])):   # not cited
        assert outside not in report


def test_grid_row_is_the_headline(quick):
    """The grid's row of the study's settings is the main run's FLC-SLDO:
    the same simulation, so the same numbers to the CSV's 8 digits."""
    from flc_blocks.reproduce import grid as G
    grid, _ = _numbers(quick / "sldo_grid.csv")
    assert len(grid) == len(G.GRID_REALIZATION) * len(G.GRID_ALPHA) * \
        len(G.GRID_DERIVATIVE)
    # none diverges (a row whose initial state missed its tuning did)
    assert [r["command"] for r in grid if r["diverged"] != "0"] == []
    own = [r for r in grid
           if r["command"] == "flc-blocks reproduce --input-hold linear"]
    assert len(own) == 1
    metrics, _ = _numbers(quick / "metrics.csv")
    step = [r for r in metrics if r["controller"] == "FLC-SLDO"][1]
    assert float(own[0]["peak_x1_step"]) == pytest.approx(
        float(step["peak_abs_x1"]), rel=1e-7)
    assert float(own[0]["x1_at_t2"]) == pytest.approx(
        float(step["x1_end"]), rel=1e-7)


def test_deterministic(quick, tmp_path):
    """A second run, through `python -m flc_blocks`, writes the same tables
    byte for byte (fixed seeds)."""
    out = tmp_path / "again"
    done = subprocess.run([sys.executable, "-m", "flc_blocks", "reproduce",
                           "--quick", "--input-hold", "linear", "--out",
                           str(out)],
                          capture_output=True, text=True, timeout=1200)
    assert done.returncode == 0, done.stderr
    assert "claims hold" in done.stdout
    for name in OUTPUT_FILES:
        if name != "manifest.json":         # names the command line given
            assert (out / name).read_text() == (quick / name).read_text(), \
                name


def test_no_table_holds_a_nan(quick):
    """Every table written (CSV and Markdown, REPORT.md too): no NaN (inf
    is a sweep's "none": a noise-free SNR, an actuator without a limit)."""
    import re
    tables = sorted(quick.glob("*.csv")) + sorted(quick.glob("*.md"))
    assert [p.name for p in tables] == sorted(
        n for n in OUTPUT_FILES if n.endswith(".csv")) + sorted(
        n for n in OUTPUT_FILES if n.endswith(".md"))
    for path in tables:
        text = path.read_text()
        assert not re.search(r"\bnan\b", text, re.I), path.name
        if path.suffix == ".csv":          # any cell that is a number
            with open(path) as f:
                for row in csv.DictReader(f):
                    for key, cell in row.items():
                        try:
                            v = float(cell)
                        except ValueError:
                            continue
                        assert not math.isnan(v), (path.name, key)


def test_no_nan_at_the_ends_of_the_snr_range():
    """Table 1 at the command line's SNR range, -10 and 300 dB: every cell
    a number (quick horizon)."""
    from flc_blocks.cli import RANGES
    from flc_blocks.reproduce import table1
    s = Study.quick(snr=RANGES["--snr"], **LINEAR)
    rows = table1.noise_study(s)
    cells = [v for r in rows for v in r.values() if isinstance(v, float)]
    assert len(rows) == 2 and all(math.isfinite(v) for v in cells)
    assert "nan" not in table1.markdown(rows, s).lower()


def test_manifest_lists_every_file_with_its_checksum(quick):
    """manifest.json: version, command, configuration, seeds, and each
    other file of the folder with its SHA-256."""
    import hashlib
    import json
    m = json.loads((quick / "manifest.json").read_text())
    assert m["version"] == fb.__version__
    assert m["command"] == ["flc-blocks", "reproduce", "--quick", "--out",
                            str(quick), "--input-hold", "linear",
                            "--no-progress"]
    assert m["configuration"]["t_end"] == 3.0
    assert m["configuration"]["input_hold"] == "linear"
    assert m["parameters"]["alpha"] == 0.03
    assert m["seeds"]["table1"] == 2 and m["seeds"]["base"] == 0
    files = {p.name for p in quick.iterdir()} - {"manifest.json"}
    assert set(m["files"]) == files
    for name, digest in m["files"].items():
        assert hashlib.sha256((quick / name).read_bytes()).hexdigest() == \
            digest
    git = m["git"]                           # a checkout, or not one
    assert git is None or len(git["commit"]) == 40


def test_negative_snr_keeps_its_claims(tmp_path):
    """-5 dB (more noise power than signal) is studied like any SNR: its
    Table 1 claim is judged, not dropped."""
    s = Study.quick(snr=(-5.0,), **LINEAR)
    out = fb.reproduce(tmp_path / "r", s, progress=False)
    rows = [c for c in out["claims"] if c["claim"].startswith("At -5 dB")]
    assert len(rows) == 1 and rows[0]["holds"] in ("yes", "no")
    assert out["table1"][0]["snr_db"] == -5.0


@pytest.mark.slow
def test_filter_study_runs_and_names_its_realization(tmp_path):
    """--set wf=20 (the paper's filter, retuned): every part runs (the
    grid's commands drop the filter's tuning on the observer's rows, and
    name derivative=hodo there), and REPORT.md says what makes Table 1's
    MSE."""
    s = Study.quick(params={"wf": 20.0}, **LINEAR)
    fb.reproduce(tmp_path / "r", s, progress=False)
    report = (tmp_path / "r" / "REPORT.md").read_text()
    assert "differentiated twice by a linear filter (wf = 20 rad/s)" in report
    grid, _ = _numbers(tmp_path / "r" / "sldo_grid.csv")
    for r in grid:                       # each command names its row
        hodo = r["derivative"] == "hodo"
        assert ("wf=" in r["command"]) == (r["tuning"] == "wf = 20, zeta = 2")
        assert ("derivative=hodo" in r["command"]) == hodo


def test_existing_folder_not_a_reproduction(tmp_path):
    (tmp_path / "mine.txt").write_text("keep me")
    assert cli.main(["reproduce", "--quick", "--out", str(tmp_path),
                     "--no-progress"]) == 2
    assert [p.name for p in tmp_path.iterdir()] == ["mine.txt"]


def test_study_checks_and_commands():
    s = Study(dt=1e-3, sampled=True, params={"alpha": 0.4})
    assert s.command() == "flc-blocks reproduce --dt 0.001 --sampled " \
                          "--set alpha=0.4"
    assert s.segments == [(0.0, 20.0), (20.0, 40.0), (40.0, 60.0)]
    assert s.late == (45.0, 60.0)
    for bad, word in (({"params": {"gain": 1.0}}, "unknown parameter"),
                      ({"t_end": 1.0005, "dt": 1e-3}, "whole number"),
                      ({"seed": -1}, "seed"), ({"input_hold": "x"},
                                                "input_hold"),
                      ({"params": {"alpha": -1.0}}, "alpha"),
                      ({"snr": (20.0, math.inf)}, "snr")):
        with pytest.raises(ValueError, match=word):
            Study(**bad)


def test_paper_parameters_are_the_loops_defaults():
    """The reproduction's names take the schema's defaults, which are the
    loops' own values, and its settings' defaults are the blocks' (the T2NFS
    of the paper's structure, the filter front, the SLDO's innovation)."""
    import inspect
    from flc_blocks.parameters import SETTINGS
    assert St.KINDS == fb.KINDS
    loops = [fb.closed_loop(k) for k in ("flc-i", "flc-sldo", "flc-hodo")] \
        + [fb.closed_loop(fb.controller(
            "flc-sldo", front=fb.levant_differentiator()))]
    for k, v in St.PAPER_PARAMETERS.items():
        if k in SETTINGS:
            continue
        owners = [lp for lp in loops if k in lp.params]
        assert owners or k == "wo", k
        assert all(lp.params[k] == v for lp in owners), k
    t2 = inspect.signature(fb.t2nfs).parameters
    assert {k: t2[k].default for k in ("n_mf", "type2", "learn_q")} == \
        {k: St.PAPER_PARAMETERS[k] for k in ("n_mf", "type2", "learn_q")}
    assert inspect.signature(fb.sldo).parameters["innovation"].default == \
        St.PAPER_PARAMETERS["innovation"]
    assert St.PAPER_PARAMETERS["x0"] == (1.0, 1.0)          # Section 4
    assert fb.closed_loop("flc-hodo").params["a0"] == \
        3 * St.PAPER_PARAMETERS["wo"]                       # (s + wo)^3


# ------------------------------------------------------- half-open segments


def test_segments_are_half_open(paper):
    """No segment statistic uses the next segment's first sample.  At t = 0
    FLC's law (2) gives u = -a(x0) - k1 x1 - k2 x2 with a(x) = -x1 - x2 +
    0.3 cos x1 + e^x1 (55): |u(0)| = 8.8804 at x0 = (1, 1); FLC-SLDO starts
    with dhat = 0 and so the same u.  That is the 0-20 s peak of both; the
    sample at t = 20 s, where the step has begun, is the next segment's.
    The check by index below would catch closed segments: a segment's end
    value changes if its end sample is added (asserted)."""
    u0 = abs(-(-2.0 + 0.3 * math.cos(1.0) + math.e) - 3.0 - 5.0)
    assert u0 == pytest.approx(8.8804, abs=1e-4)
    for kind in ("flc", "flc-sldo"):
        row = paper.row(kind, 0)
        assert row["peak_abs_u"] == pytest.approx(u0, rel=1e-9)
        assert row["t_peak_u_s"] == 0.0
    T = paper.T
    discriminating = False
    for k, (a, b) in enumerate(paper.study.segments):
        n = T.size - 1
        lo, hi = k * n // 3, (k + 1) * n // 3 + (k == 2)   # [a, b) by index
        for kind in fb.KINDS:
            row = paper.row(kind, k)
            x1, uu = paper.y(kind, "x1"), paper.y(kind, "u")
            assert row["peak_abs_x1"] == np.max(np.abs(x1[lo:hi]))
            assert row["peak_abs_u"] == np.max(np.abs(uu[lo:hi]))
            assert row["x1_end"] == x1[hi - 1]
            if k < 2:                       # a closed segment's end
                discriminating |= bool(x1[hi] != row["x1_end"])
    assert discriminating


# --------------------------------------------------------- figures vs tables


def test_figures_agree_with_the_tables(paper):
    """Every line of every figure reaches its signal's extremes in the
    tables within 1 % of the signal's range: time series against
    extremes.csv (from every sample), phase portraits' x1 against the
    segment's peak |x1| in metrics.csv; the clipped panels say so and
    carry the true peak in a note beside them, which covers no data."""
    figs = F.draw_figures(paper.study, paper.responses)
    assert sorted(figs) == FIGURES
    ext = {(r["controller"], r["signal"]): r
           for r in signal_extremes(paper.responses, paper.study)}
    checked = 0
    for name, fig in figs.items():
        phase = name.startswith("fig_phase")
        seg = "abc".index(name[-5]) if phase else None
        for ax in fig.axes:
            for line in ax.get_lines():
                gid = line.get_gid()
                if gid is None:
                    continue
                label, signal = gid.split(":")
                if phase:
                    kind = next(k for k, v in St.LABEL.items()
                                if v == label)
                    want = paper.row(kind, seg)["peak_abs_x1"]
                    got = np.max(np.abs(line.get_xdata()))
                    assert got == pytest.approx(want, rel=0.01), (name, gid)
                else:
                    r = ext[label, signal]
                    y = np.asarray(line.get_ydata())
                    span = max(r["max"] - r["min"], 1e-12)
                    assert abs(y.max() - r["max"]) <= 0.01 * span, (name, gid)
                    assert abs(y.min() - r["min"]) <= 0.01 * span, (name, gid)
                checked += 1
    # (a), (b): 4 lines, (f) 1, (c) 4 twice, (d) d and 2 dhat, (e) tau_c and
    # tau_n twice + tau_n alone, portraits 3 x 4
    assert checked == 4 + 4 + 1 + 8 + 3 + 5 + 12
    u_peak = max(abs(r[k]) for (c, s), r in ext.items() if s == "u"
                 for k in ("min", "max"))
    assert u_peak == max(np.max(np.abs(r.outputs["u"]))
                         for r in paper.responses.values())
    for name in ("fig_c_control.png", "fig_e_estimation.png"):
        top = figs[name].axes[0]
        lines = [ln for ln in top.get_lines() if ln.get_gid()]
        peak, t = max((np.max(np.abs(ln.get_ydata())),
                       ln.get_xdata()[np.argmax(np.abs(ln.get_ydata()))])
                      for ln in lines)
        assert top.get_ylim()[1] < 0.5 * peak             # clipped ...
        text = " ".join(" ".join(t_.get_text() for t_ in top.texts).split())
        assert "true peak" in text and f"{t:.3f}" in text  # ... and said
        assert f"{peak:.4g}" in text.replace("-", "")
        assert F.legend_overlaps(figs[name]) == []
    title = figs["fig_phase_b.png"].axes[0].get_title()
    assert "[20, 40)" in title and "start" in title


# ----------------------------------------------- each claim's criterion flips


def _judged(ev, fn):
    rows = judge(ev, [fn])
    assert rows, fn.__name__
    return rows


def _holds(ev, fn):
    return {r["holds"] for r in _judged(ev, fn)}


def _evidence(**kw):
    t_end = kw.pop("t_end", 60.0)
    return C.evidence(Study(t_end=t_end, params=kw, **LINEAR))


@pytest.mark.slow
@pytest.mark.parametrize("fn, flip", [
    (C.flc_steady_state_error, {"t_end": 6.0}),
    (C.flc_i_removes_step_error, {"ki": 0.3}),
    (C.flc_bndo_removes_step_error, {"t_end": 6.0}),
    (C.flc_sldo_removes_step_error, {"t_end": 6.0}),
    (C.sldo_estimates_faster, {"eta": 0.05}),
    (C.only_sldo_rejects, {"eta": 0.05}),
], ids=lambda v: getattr(v, "__name__", str(v)))
def test_claim_holds_at_the_paper_and_fails_at(fn, flip, paper):
    """Holds at the paper's numbers; fails where the parameters say it
    should: a 2 s step segment is too short to settle (t_end = 6), a slow
    integral (ki = 0.3) has not removed the error by 40 s, a small eta
    takes the SLDO's advantage away."""
    assert _holds(paper, fn) == {"yes"}
    assert _holds(_evidence(**flip), fn) == {"no"}


@pytest.mark.slow
@pytest.mark.parametrize("fn, flip", [
    (C.learner_takes_over, {"alpha": 1.0}),
    (C.flc_sldo_less_rise_time, {"eta": 0.05}),
], ids=lambda v: getattr(v, "__name__", str(v)))
def test_claim_fails_at_the_paper_and_holds_at(fn, flip, paper):
    """The takeover, over 45-60 s after the switching transients: RMS tau_c
    0.157 vs RMS tau_n 0.016 at the paper's alpha = 0.03 (fails); 0.016 vs
    0.159 at alpha = 1, above Theorem 2's bound 0.375 (holds).  FLC-SLDO's
    time to peak under the step: 3.28 s at eta = 10 (FLC-BNDO 0.66 s),
    0.54 s at eta = 0.05."""
    assert _holds(paper, fn) == {"no"}
    assert _holds(_evidence(**flip), fn) == {"yes"}


def _perturbed(ev, kind, signal, f):
    """The evidence with ``signal`` of ``kind`` replaced by f(T, y)."""
    import copy
    responses = dict(ev.responses)
    r = copy.copy(responses[kind])
    outs = np.array(r.outputs, dtype=float)
    i = r.output_labels.index(signal)
    outs[i] = f(ev.T, outs[i])
    r.y = outs[:, np.newaxis, :] if np.ndim(r.y) == 3 else outs
    responses[kind] = r
    return C.Evidence(ev.study, responses, segment_metrics(responses,
                                                           ev.study),
                      ev.table1, ev.grid)


def test_perturbed_response_helper(paper):
    ev = _perturbed(paper, "flc-bndo", "x1", lambda T, y: y + 1.0)
    assert ev.y("flc-bndo", "x1")[0] == paper.y("flc-bndo", "x1")[0] + 1.0
    assert paper.y("flc-bndo", "x1")[0] == 1.0            # not changed


@pytest.mark.parametrize("fn, kind, signal, f", [
    # a 0.01 offset in the nominal segment: no longer FLC's response
    (C.flc_bndo_keeps_nominal, "flc-bndo", "x1",
     lambda T, y: y + 0.01 * (T < 20)),
    (C.flc_sldo_keeps_nominal, "flc-sldo", "x1",
     lambda T, y: y + 0.01 * (T < 20)),
    # FLC-BNDO's late error divided by 20: it would reject the multi-sine
    (C.flc_bndo_not_multisine, "flc-bndo", "x1",
     lambda T, y: y / 20 * (T >= 40) + y * (T < 40)),
    # FLC's nominal x1 overshooting 0 by 0.7 at 5 s (FLC-I's is 0.58)
    (C.flc_i_larger_overshoot, "flc", "x1",
     lambda T, y: y - 0.7 * np.exp(-(T - 5.0) ** 2)),
    # FLC's nominal x1 decaying as exp(-t/5): 2 % settling 5 ln 50 = 19.6 s,
    # longer than FLC-I's 16.2 s
    (C.flc_i_larger_settling, "flc", "x1",
     lambda T, y: np.where(T < 20, np.exp(-T / 5), y)),
    # FLC-SLDO's step response scaled up past FLC-BNDO's peak 0.154
    (C.flc_sldo_less_overshoot, "flc-sldo", "x1",
     lambda T, y: np.where((T >= 20) & (T < 40), 20 * y, y)),
], ids=lambda v: getattr(v, "__name__", None))
def test_claim_fails_when_its_evidence_is_changed(fn, kind, signal, f,
                                                  paper):
    """Claims no parameter of the paper's loops can break (a BNDO with
    dhat(0) = 0 and d = 0 estimates 0 exactly) are shown to fail on a
    changed response; the change is stated beside each case."""
    assert _holds(paper, fn) == {"yes"}
    assert _holds(_perturbed(paper, kind, signal, f), fn) == {"no"}


@pytest.mark.parametrize("fn, kind, signal, f", [
    # FLC's nominal x1 falling from 1 to 0 in 0.1 s: its rise time is then
    # shorter than FLC-I's 0.97 s
    (C.flc_i_larger_rise_time, "flc", "x1",
     lambda T, y: np.where(T < 20, np.exp(-30 * T), y)),
    # q moving at every step
    (C.q_adapts, "flc-sldo", "q",
     lambda T, y: 0.5 + 0.4 * np.sin(T)),
], ids=lambda v: getattr(v, "__name__", None))
def test_claim_passes_when_its_evidence_is_changed(fn, kind, signal, f,
                                                   paper):
    """Claims that fail at the paper's numbers (and at alpha = 1) are shown
    to pass on a changed response."""
    assert _holds(paper, fn) == {"no"}
    assert _holds(_perturbed(paper, kind, signal, f), fn) == {"yes"}


def _table1_row(snr, imp, lo, hi, mse2=1.0):
    return {"snr_db": snr, "seeds": 20, "type1_mse_mean": 1.0,
            "type2_mse_mean": mse2, "improvement_pct": imp,
            "improvement_ci_low": lo, "improvement_ci_high": hi,
            "type1_diverged": 0, "type2_diverged": 0}


def test_table1_criteria_flip(paper):
    """On Table 1 rows: an improvement of 5 % with interval 2-8 % holds,
    ours (5e-4 %) does not; at 80 dB the paper's equality holds for 0.5 %
    and not for 3 %; the magnitude within a factor 2 of the paper's 0.5542
    holds at 0.6 and not at 22.8; a run that diverged entirely (NaN) never
    holds."""
    ev = C.Evidence(paper.study, paper.responses, paper.metrics)
    cases = [(_table1_row(20.0, 5.0, 2.0, 8.0), "yes"),
             (_table1_row(20.0, 5e-4, 4e-4, 6e-4), "no"),
             (_table1_row(80.0, 0.5, 0.1, 0.9), "yes"),
             (_table1_row(80.0, 3.0, 2.0, 4.0), "no"),
             (_table1_row(-5.0, math.nan, math.nan, math.nan), "no")]
    for row, want in cases:
        ev.table1 = [row]
        assert _holds(ev, C.table1_type2_better) == {want}, row
    for mse2, want in ((0.6, "yes"), (22.8, "no")):
        ev.table1 = [_table1_row(20.0, 0.0, 0.0, 0.0, mse2=mse2)]
        assert _holds(ev, C.table1_magnitude) == {want}
    ev.table1 = [_table1_row(-5.0, 0.0, 0.0, 0.0)]
    assert judge(ev, [C.table1_magnitude]) == []       # not in the paper


def test_theorem2_criterion_flips(paper):
    """Above the bound smaller late max |x1| holds, larger does not."""
    base = {"realization": "continuous (RK4, 1 ms)", "derivative": "filter",
            "tuning": "wf = 50, zeta = 0.7", "diverged": 0}
    ev = C.Evidence(paper.study, paper.responses, paper.metrics)
    for late_hi, want in ((0.0044, "yes"), (0.009, "no")):
        ev.grid = [base | {"alpha": 0.03, "max_x1_late": 0.0076},
                   base | {"alpha": 0.4, "max_x1_late": late_hi}]
        assert _holds(ev, C.theorem2_alpha) == {want}


def test_settling_claim_flips_by_the_counted_reading(paper):
    """Under the step FLC-SLDO settles first by the counted reading, the
    common band |x1| < 2 % of k2 d / k1 (its peak 0.0119 is inside it at
    once; FLC-BNDO's 0.154 and FLC-I's 0.446 are not); by its own peak it
    does not (20 s: never within 2 % of 0.0119 before 40 s).  A large slow
    step response, 0.3 exp(-(t - 20)/5), fails the counted reading."""
    row, = _judged(paper, C.flc_sldo_less_settling)
    assert row["holds"] == "yes"
    assert "(holds); own peak" in row["measured"]
    assert row["measured"].endswith("(fails)")
    slow = _perturbed(paper, "flc-sldo", "x1", lambda T, y: np.where(
        (T >= 20) & (T < 40), 0.3 * np.exp(-(T - 20) / 5.0), y))
    assert _holds(slow, C.flc_sldo_less_settling) == {"no"}


def test_every_claim_has_a_flip_test():
    """Each claim function appears in one of the flip tests above."""
    import inspect
    source = inspect.getsource(sys.modules[__name__])
    missing = [f.__name__ for f in C.CLAIMS
               if f"C.{f.__name__}" not in source]
    assert not missing


# ------------------------------------------------------------ inputs' hold


def test_zoh_is_the_default_and_equals_the_held_discrete_loop():
    """With input_hold="zoh" (the default) the continuous loop, one RK4 step
    per sample, sees d held over each step: exactly the discrete
    whole-loop realization (RK4 with d held, `sample(loop, dt)`), to
    rounding.  Needs `fb.simulate(..., input_hold=)` (helper i17's
    change): TypeError before it."""
    assert Study().input_hold == "zoh"
    s = Study.quick(controllers=("flc-bndo",))
    cont = run_controllers(s)["flc-bndo"]
    disc = run_controllers(Study.quick(controllers=("flc-bndo",),
                                       dt=1e-3))["flc-bndo"]
    assert np.max(np.abs(cont.outputs - disc.outputs)) < 1e-12
    lin = run_controllers(Study.quick(controllers=("flc-bndo",),
                                      **LINEAR))["flc-bndo"]
    assert np.max(np.abs(cont.outputs - lin.outputs)) > 1e-6


def test_linear_hold_passes_no_keyword():
    """"linear" is fb.simulate's own default: the reproduction passes no
    keyword for it, and the discrete loops none at all."""
    loop = fb.closed_loop("flc")
    assert R._hold(loop, Study(**LINEAR).input_hold) == {}
    assert R._hold(loop, Study().input_hold) == {"input_hold": "zoh"}
    assert R._hold(fb.sample(fb.closed_loop("flc"), 1e-3), "zoh") == {}


def test_progress_modes():
    """A bar (tqdm when installed) counts the runs; lines name each stage;
    "off" writes nothing; the default follows whether the stream is a
    terminal."""
    import io
    from flc_blocks.reproduce.progress import Progress
    out = io.StringIO()
    p = Progress(3, mode="bar", stream=out)
    p.stage("Table 1")
    p.advance(3)
    p.close()
    assert "3/3" in out.getvalue() and "Table 1" in out.getvalue()
    out = io.StringIO()
    p = Progress(3, stream=out)                  # not a terminal: lines
    assert p.mode == "lines"
    p.stage("compiling flc program (once, cached)")
    assert out.getvalue().endswith("compiling flc program (once, "
                                   "cached)\n")
    out = io.StringIO()
    p = Progress(3, mode="off", stream=out)
    p.stage("x")
    p.advance(2)
    p.close()
    assert out.getvalue() == ""
    with pytest.raises(ValueError, match="mode"):
        Progress(1, mode="loud")
