"""REPORT.md: the paper's claims, this project's findings, every study
(docs/reproduction.md)."""

import csv
import math
from pathlib import Path

from .bandwidth import COLUMNS as BAND_COLUMNS
from .claims import COUNTED_SETTLING, SETTLING_READINGS
from .figures import FIGURES
from .grid import GRID_COLUMNS, headline
from .report import DEVIATIONS, configuration, markdown_table
from .study import D2_BOUND, OTHER_TUNING, PAPER_PARAMETERS, THEORY_ALPHA, \
    Study, format_value
from .table1 import table1_markdown

__all__ = ["report_markdown", "quick_caveat", "full_run_verdicts",
           "CLAIMS_FILE", "COMMITTED"]

#: The claims' machine-readable file in the output folder.
CLAIMS_FILE = "claims.csv"

#: The committed full run's verdicts (docs/reproduction/claims.csv's name,
#: claim and holds).
COMMITTED = Path(__file__).resolve().parent / "full_run_claims.csv"

#: The fields that make a run smaller than the full run, and how REPORT.md
#: says so (this run's value, the full run's).
_SIZE = {"t_end": "horizon {} s instead of {} s",
         "seeds": "{} seeds instead of {} for Table 1",
         "study_seeds": "{} instead of {} for the side studies",
         "bandwidths": "bandwidths {} instead of {}",
         "learner_alphas": "learning rates {} instead of {}"}


def quick_caveat(study):
    """The sentence that begins a smaller run's REPORT.md, or None.

    Examples
    --------
    >>> print(quick_caveat(Study.quick()))    # doctest: +NORMALIZE_WHITESPACE
    This is a shortened run (--quick): horizon 3 s instead of 60 s, 2 seeds
    instead of 20 for Table 1, 2 instead of 5 for the side studies,
    bandwidths 20, 50 instead of 10, 20, 50, 100, learning rates 0.03, 1
    instead of 0.03, 0.1, 0.4, 1, 3; its verdicts are indicative only, and
    a claim whose verdict differs from the committed full run's
    (docs/reproduction/) is marked in the table.
    >>> quick_caveat(Study()) is None
    True
    """
    def g(s, k):
        return format_value(getattr(s, k)).replace(",", ", ")
    full = Study()
    diff = [text.format(g(study, k), g(full, k)) for k, text in _SIZE.items()
            if getattr(study, k) != getattr(full, k)]
    if not diff:
        return None
    return ("This is a shortened run (--quick): " + ", ".join(diff)
            + "; its verdicts are indicative only, and a claim whose verdict "
              "differs from the committed full run's (docs/reproduction/) is "
              "marked in the table.")


def full_run_verdicts(folder=None):
    """A full run's verdicts, (function name, claim) -> "yes" or "no", from
    ``folder``'s claims.csv or `COMMITTED`; empty if the file is absent.

    Examples
    --------
    >>> full_run_verdicts()[("flc_steady_state_error",
    ...                      "FLC keeps a steady-state error k2 d / k1 "
    ...                      "under a mismatched step")]
    'yes'
    """
    path = COMMITTED if folder is None else Path(folder) / CLAIMS_FILE
    if not path.is_file():
        return {}
    with open(path, newline="") as f:
        return {(r["name"], r["claim"]): r["holds"] for r in csv.DictReader(f)}


def _parameters(study):
    """The parameters line: only those the run's loops take."""
    kind = study.value("derivative")
    skip = set(OTHER_TUNING[kind]) | ({"wo"} if kind != "hodo" else set())
    line = "- parameters of the paper's design: " + ", ".join(
        f"{k} = {format_value(study.value(k))}" for k in PAPER_PARAMETERS
        if k not in skip)
    if kind != "hodo":
        line += ("; of the observer designs beyond the paper (ablation, "
                 "grid and derivative studies): wo = "
                 + format_value(study.value("wo")))
    return line + (" (overridden: " + ", ".join(sorted(study.params)) + ")"
                   if study.params else
                   " (the paper's; derivative and its tuning, innovation and "
                   f"the learner's guards are this project's choices, "
                   f"{DEVIATIONS})")


def _settings(study):
    hold = {"zoh": "held over each step (zero-order hold)",
            "linear": "interpolated linearly between samples"}
    return "\n".join([
        f"- realization: {study.realization()}; inputs (d, noise) "
        f"{hold[study.input_hold]} ({DEVIATIONS}, 'Inputs between samples')",
        f"- horizon {study.t_end:g} s, step {study.step:g} s, segments "
        + ", ".join(f"[{a:g}, {b:g})" for a, b in study.segments[:-1])
        + f", [{study.segments[-1][0]:g}, {study.segments[-1][1]:g}] s; "
          f"late window {study.late[0]:g}-{study.late[1]:g} s",
        f"- Table 1: {study.seeds} seeds per learner and SNR, SNR "
        + ", ".join(f"{v:g}" for v in study.snr) + " dB, base seed "
        f"{study.seed}",
        f"- side studies (bandwidth, learner, peers, derivatives, "
        f"ablation): {study.study_seeds} seeds a cell; the learner sweep's "
        "alpha in " + ", ".join(f"{a:g}" for a in study.learner_alphas),
        _parameters(study),
        "- provenance (package version, git commit, command line, the full "
        "configuration, seeds, every file with its SHA-256): "
        "[manifest.json](manifest.json)"])


def _derivative_text(study):
    """What Table 1's MSE owes to the study's derivative realization."""
    if study.value("derivative") == "hodo":
        return ("here a higher-order disturbance observer (wo = "
                f"{study.value('wo'):g} rad/s) estimates d and d' and no "
                "signal is differentiated; with the paper's BNDO and a "
                "linear filter of its estimate instead, the noise enters "
                "twice differentiated (eta xi2) and the MSE scales with the "
                "filter's bandwidth (next section), hundreds of times "
                "higher.")
    return ("here, as in the paper's design, the BNDO's estimate is "
            f"differentiated twice by a linear filter (wf = "
            f"{study.value('wf'):g} rad/s), so the noise enters through "
            "eta xi2 and its share of the MSE scales with the filter's "
            "bandwidth (next section).")


def _marked(rows, study, full=None):
    """A smaller run's claims with the column ``full_run``, comparing with
    ``full`` (`full_run_verdicts` by default)."""
    if quick_caveat(study) is None:
        return rows, []
    full = full_run_verdicts() if full is None else full
    out = []
    for r in rows:
        v = full.get((r["name"], r["claim"]))
        note = "not in the full run" if v is None else (
            "same" if v == r["holds"] else f"**differs: {v}**")
        out.append(r | {"full_run": note})
    return out, ["full_run"]


def _findings_table(rows, results):
    """The project's findings: the judged ones, then the searches."""
    text = [markdown_table(rows, ["claim", "evidence", "criterion",
                                  "measured", "holds"]) if rows else ""]
    search = results.get("table1_by_realization") or []
    if search:
        text += [
            "Table 1's numbers against every derivative realization of the "
            "derivative study: a search, so a table, not a claim that "
            "holds.", "",
            markdown_table(search)]
    return text


def report_markdown(study, claim_rows, results, figures, sections=None,
                    part_claims=None, full=None):
    """The text of REPORT.md from the judged claims, every study's rows
    (``results``), the figure files, the studies' ``sections`` (name ->
    (title, figures[, summary])) and claim names, the full run's verdicts
    ``full`` (`full_run_verdicts` by default)."""
    from . import ablation, learner
    grid, table1 = results["sldo_grid"], results["table1"]
    band = results["bandwidth_noise"]
    head = headline(grid, study)
    g = head if head and not head["diverged"] else None
    t1, t2 = study.switches
    la, lb = study.late
    paper = [r for r in claim_rows if r["source"] == "paper"]
    own = [r for r in claim_rows if r["source"] == "project"]
    held = sum(c["holds"] == "yes" for c in paper)
    l1, eta = study.value("l1"), study.value("eta")
    caveat = quick_caveat(study)
    paper, extra = _marked(paper, study, full)
    design = "the paper's" if study.value("derivative") == "filter" else \
        "the observer's (--set derivative=hodo, not the paper's)"
    text = ["# Reproduction of Kayacan & Fossen (2019)", ""]
    if caveat:
        text += [caveat, ""]
    text += [
        f"Made by `{study.command()} --out <folder>`"
        + (" with `--quick`" if caveat else "") + ".", "",
        _settings(study), "", configuration(study), "",
        "## The paper's claims", "",
        f"**{held} of {len(paper)} of the paper's claims hold** on {design} "
        "design.  Only the paper's own sentences are in this table and in "
        "this count; the project's inferences and results are in \"This "
        "project's findings\" below.  Each criterion is judged where the "
        "paper's statement applies (the window is in the criterion).  A "
        "claim that does not hold is not tuned away: the numbers say by how "
        "much, and two columns say what the result owes to the learner: "
        f"learner_off, the claim judged again with the T2NFS switched off "
        f"(alpha = {ablation.OFF:g}; the same verdict means the learner does "
        f"not produce it), and at_theory_alpha, whether alpha = "
        f"{THEORY_ALPHA:g}, above Theorem 2's bound d''* = {D2_BOUND:g}, "
        "makes a failing claim hold (the other parameters unchanged; "
        f"{DEVIATIONS}, 'Learning rate and Theorem 2').  Settling time has "
        f"two fair readings ({', '.join(SETTLING_READINGS)}): both verdicts "
        f"are in its row, and the {COUNTED_SETTLING} (one tolerance for "
        "every loop, 2 % of k2 d / k1) is the one counted.", "",
        markdown_table(paper, ["claim", "evidence", "criterion", "measured",
                               "holds", "learner_off", "at_theory_alpha"]
                       + extra)]
    sentences = ablation.attribution(results.get("ablation") or [])
    if sentences:
        text += [
            "## What produces FLC-SLDO's results", "",
            "The paper credits the SLDO and its T2NFS.  The ablation study "
            "([ablation.md](ablation.md)) takes the design apart, "
            "noise-free:", ""] + [f"- {s}" for s in sentences] + [""]
    text += [
        "## This project's findings", "",
        "Not the paper's sentences: inferences from its theorems and the "
        "results of this project's studies, each judged on its own stated "
        "criterion.", ""]
    text += _findings_table(own, results)
    starts = learner.start_dependence(results.get("learner") or [])

    def by_start(claim):
        v = starts[claim]
        return ", ".join(f"{k} {x}" for k, x in v.items()) + " (it " + (
            "depends" if len(set(v.values())) > 1 else "does not depend"
        ) + " on the start)"
    if starts["takes_over"]:
        text += [
            "", "The learner's unstated start: the paper gives only q(0).  "
            "From three documented starts of the T2NFS (learner.md), the "
            f"takeover verdict is {by_start('takes_over')}; \"q adapts\" "
            f"is {by_start('q_adapts')}."]
    text += [
        "", "## Why the SLDO's settling under the step depends on the reading",
        "",
        "The SLDO's estimation error obeys eq (43), whose slow pole is "
        f"-l1 / (1 + eta l1) = {-l1 / (1 + eta * l1):.3f} rad/s (time "
        f"constant {(1 + eta * l1) / l1:.1f} s): the error after the step is "
        "small (the peak of |x1| is small) but decays slowly.  Measured "
        "against its own small peak, the 2 % settling time of x1 is long; "
        "inside the band common to every loop it is short.", "",
        "## FLC-SLDO's numbers", "",
        configuration(study) + "  Each row's derivative realization is in "
        "its columns.", "",
        f"Peak |x1| in [{t1:g}, {t2:g}) s (the step) and max |x1| in "
        f"{la:g}-{lb:g} s, each with its ratio to FLC-BNDO's in the same "
        f"realization; x1 at the step segment's last sample; guard_time = "
        "how long any guard of the learner acted (s); tau_n's and q's range "
        "over the run; tau_n_share_late = RMS tau_n / RMS tau over "
        f"{la:g}-{lb:g} s; mse_dhat = MSE of dhat over the run, noise-free.  "
        f"alpha = 0.4 is above Theorem 2's bound d''* = {D2_BOUND:g} "
        f"({DEVIATIONS}, 'Learning rate and Theorem 2').  Every row is the "
        "headline of the command beside it (the row of this run's own "
        "settings is marked).", "",
    ]
    marked = [r | {"realization": r["realization"] + (
        " **(this run)**" if r is head else "")} for r in grid]
    text += [markdown_table(marked, GRID_COLUMNS), "", "Commands:", ""]
    text += [f"{i + 1}. `{r['command']} --out <folder>`"
             for i, r in enumerate(grid)]
    text += [
        "", "## Table 1", "",
        configuration(study), "",
        "MSE of the SLDO's dhat against d over the run, under white "
        "Gaussian noise on the measured x1, x2 "
        f"({DEVIATIONS}, 'Measurement noise'; sigma from each learner's own "
        "noise-free run).  Mean over the seeds and its 95 % Student-t "
        "interval; diverged runs are counted, not averaged.  The "
        "improvement is 100 (MSE1 - MSE2) / MSE1, its interval from the "
        "paired differences (the same noise for both learners).  The "
        "paper's 3.76 % at 40 dB does not follow from its own table: "
        "(0.0133 - 0.0129) / 0.0133 = 3.01 %.", "",
        table1_markdown(table1),
        "Noise-free MSE (the floor the noise adds to): type-1 "
        f"{table1[0]['type1_mse_noise_free']:.4g}, type-2 "
        f"{table1[0]['type2_mse_noise_free']:.4g}.", "",
        "Why ours differ from the paper's: (i) the two learners give the "
        "same MSE to a fraction of a percent because the learner's output "
        "is small (|tau_n| <= "
        f"{max(abs(g['tau_n_min']), g['tau_n_max']) if g else math.nan:.3g}"
        " at this alpha, RMS tau_n / RMS tau = "
        f"{g['tau_n_share_late'] if g else math.nan:.3g} over "
        f"{la:g}-{lb:g} s, table above): the conventional law (17) carries "
        "the estimate, whatever the learner; (ii) the MSE grows as the "
        "noise power, about x100 for 20 dB less SNR, and its level is set "
        "by how the SLDO makes dhat_BN's derivatives, which the paper does "
        f"not say ({DEVIATIONS}, 'Derivatives of the BNDO's estimate'): "
        + _derivative_text(study) + "  So the paper's numbers cannot be "
        "matched without choosing a realization to fit them, which this "
        "report does not do; the search over realizations is a table "
        "among this project's findings.", "",
        "## Derivative bandwidth against noise", "",
        "Configuration: type-2 FLC-SLDO, the paper's BNDO and the linear "
        "filter (derivative = filter) at each row's wf, zeta = "
        f"{study.value('zeta'):g}, alpha = {study.value('alpha'):g}; "
        f"{study.study_seeds} seeds a cell (SNR inf = noise-free).  "
        "A wider differentiator follows dhat_BN's derivatives better "
        "without noise and passes more noise with it.", "",
        markdown_table(band, BAND_COLUMNS),
        "## Metrics", "",
        configuration(study, ("flc-bndo", "flc-sldo")), "",
        "Per controller and segment [a, b); see metrics.md for the "
        "definitions.  Final value 0 in every segment (a regulation "
        "problem).", "",
        markdown_table(results["metrics"]),
        "## Figures", "",
        configuration(study, ("flc-bndo", "flc-sldo")), "",
        "Drawn from every sample; the extremes of every plotted signal are "
        "in extremes.md.  Panels (c) and (e) are clipped to the signals' "
        "ordinary range, with the true peak written on them and a second "
        "panel at full scale.", "",
    ]
    text += [f"- `{f}`: {FIGURES[f]}" for f in figures if f in FIGURES]
    sections = sections or {}
    owned = {n for _, files, *_ in sections.values() for n in files}
    text += [f"- `{f}`" for f in figures if f not in FIGURES
             and f not in owned]
    skip = ("metrics", "table1", "sldo_grid", "bandwidth_noise", "extremes",
            "table1_by_realization")
    for name in [k for k in results if k not in skip]:
        title, files, *summary = sections.get(name, (name, []))
        text += ["", f"## {title}", "",
                 f"Tables: [{name}.md]({name}.md), [{name}.csv]({name}.csv)"
                 + "".join(f", figure [{f}]({f})" for f in files
                           if f in figures) + "."] + \
            [line for s in summary for line in ("", s)]
        mine = (part_claims or {}).get(name, set())
        claims = [c for c in claim_rows if c["name"] in mine]
        if claims:
            text += ["", "Its findings (also in the table above):", ""]
            text += [f"- {c['claim']}: **{c['holds']}**; {c['measured']}"
                     for c in claims]
    return "\n".join(text) + "\n"
