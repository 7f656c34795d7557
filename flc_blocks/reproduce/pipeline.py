"""`reproduce`: run every study, judge the claims, write one folder; the
whole run is one `plan`, counted by `planned_runs`.
"""

import time

from . import ablation, actuation, bandwidth, derivatives, \
    grid as sldo_grid, learner, peers, plants, table1
from .claims import CLAIMS, Evidence, judge, judged
from .figures import draw_figures, save_figures
from .folder import check_out, staged
from .manifest import MANIFEST, provenance, write_manifest
from .progress import Progress
from .report import extremes_markdown, metrics_markdown, write_csv
from .runner import _SEEN, controller_cases, count, program_key, run_cases
from .segments import segment_metrics, signal_extremes
from .study import D2_BOUND, THEORY_ALPHA, Study
from .summary import CLAIMS_FILE, full_run_verdicts, report_markdown

__all__ = ["PARTS", "plan", "planned_runs", "reproduce", "output_files",
           "check_out", "theory_check", "learner_off_check"]

#: The studies run after the controllers, in order.
PARTS = [table1.PART, sldo_grid.PART, bandwidth.PART, learner.PART,
         peers.PART, derivatives.PART, plants.PART, ablation.PART,
         actuation.PART]


def output_files(parts=None):
    """The table files `reproduce` writes, beside the figures."""
    names = ["metrics", "extremes"] + [p.name for p in (parts or PARTS)]
    return [f"{n}.{ext}" for n in names for ext in ("csv", "md")] + \
        [CLAIMS_FILE, "REPORT.md", MANIFEST]


def plan(study):
    """Every case `reproduce` runs, by stage: ``controllers``, each part's,
    ``theory`` (at alpha = 1, if alpha is below Theorem 2's bound),
    ``learner_off``."""
    out = {"controllers": controller_cases(
        study, stage="the four controllers on the paper's scenario")}
    out |= {p.name: p.cases(study) for p in PARTS}
    out["theory"] = []
    if study.value("alpha") <= D2_BOUND:
        s2 = study.with_params(alpha=THEORY_ALPHA)
        out["theory"] = controller_cases(
            s2, ("flc-sldo",), f"claims again at alpha = {THEORY_ALPHA:g}") \
            + table1.cases(s2)
    out["learner_off"] = controller_cases(
        study.with_params(alpha=ablation.OFF), ("flc-sldo",),
        "the paper's claims with the learner off") \
        if "flc-sldo" in study.controllers else []
    return out


def planned_runs(study):
    """The runs `reproduce` makes, counted before the first (`plan`)."""
    return sum(count(cases) for cases in plan(study).values())


def _again(study, ev, names, responses, table1=(), grid=()):
    """The claims ``names`` judged again on ``study`` with ``responses``
    (kind -> response) in place of the run's: (name, claim) -> verdict."""
    if not (names and responses):
        return {}
    both = dict(ev.responses) | responses
    again = Evidence(study, both, segment_metrics(both, study), list(table1),
                     list(grid))
    return {(r["name"], r["claim"]): ("holds" if r["holds"] == "yes" else
                                      "does not hold") + f": {r['measured']}"
            for r in judge(again, [f for f in CLAIMS if f.__name__ in names])}


def theory_check(study, ev, rows, responses, table1_rows):
    """The claims ``rows`` with ``at_theory_alpha``: each failing claim on
    the learner judged again on ``responses`` and ``table1_rows`` at alpha
    = `THEORY_ALPHA`, else why not."""
    alpha = study.value("alpha")
    names = {r["name"] for r in rows if r["holds"] == "no" and r["learner"]
             and "at_theory_alpha" not in r}
    again = _again(study.with_params(alpha=THEORY_ALPHA), ev, names,
                   responses, table1_rows, ev.grid)

    def note(r):
        if r["holds"] != "no":
            return ""
        if "at_theory_alpha" in r:          # a study's own note
            return r["at_theory_alpha"]
        if not r["learner"]:
            return "no learner involved: alpha does not change it"
        if alpha > D2_BOUND:
            return f"alpha = {alpha:g} is already above the bound"
        return again.get((r["name"], r["claim"]), "")
    return [r | {"at_theory_alpha": note(r)} for r in rows]


#: The paper's claims that compare the two learners themselves: the
#: learner-off check leaves them out.
_OWN_LEARNER_CLAIMS = ("table1_type2_better", "table1_magnitude")


def learner_off_check(study, ev, rows, responses):
    """The claims ``rows`` with ``learner_off``: the paper's claims on
    the learner judged again on ``responses``, the learner off."""
    wanted = {r["name"] for r in rows if r["learner"]
              and r["source"] == "paper"
              and r["name"] not in _OWN_LEARNER_CLAIMS}
    again = _again(study.with_params(alpha=ablation.OFF), ev, wanted,
                   responses)
    return [r | {"learner_off": again.get((r["name"], r["claim"]), "")}
            for r in rows]


def reproduce(out, study=None, progress=None, command=None, full_run=None):
    """Run the whole study and write its files into the folder ``out``,
    staged beside it and moved into place at the end (`folder.staged`).

    Parameters
    ----------
    out : path-like
        The folder to write: missing, empty, or an earlier reproduction's
        (`check_out`).
    study : Study, optional
        The paper's by default.
    progress : {"bar", "lines", "off"} or bool, optional
        Progress on stderr (True "bar", False "off"); by default a bar on
        a terminal, a line per stage otherwise.
    command : list of str, optional
        The command line that asked for the run, for the manifest.
    full_run : path-like, optional
        A full run's folder, whose verdicts a shorter run's REPORT.md
        compares with; the committed full run's by default.

    Returns
    -------
    dict
        ``files`` (names written), ``claims``, each table's rows under its
        name, ``folder``, ``seconds`` (wall time) and ``runs``
        (``planned``, ``made``, ``skipped``: left unmade by a diverged
        noise-free run).

    Raises
    ------
    ValueError
        If ``out`` cannot be the output folder (`check_out`).

    Examples
    --------
    ``fb.reproduce("/tmp/q", fb.Study.quick())`` checks the pipeline on a
    3 s horizon.
    """
    start = time.time()
    study = study or Study()
    out = check_out(out)
    full = full_run_verdicts(full_run)
    stages = plan(study)
    loops = {c.loop: None for cases in stages.values() for c in cases}
    loops = {make: make() for make in loops}       # each loop built once
    bar = Progress(sum(count(c) for c in stages.values()),
                   mode={True: "bar", False: "off"}.get(progress, progress),
                   programs={program_key(lp) for lp in loops.values()}
                   - _SEEN)
    res = {name: run_cases(study.with_params(alpha=THEORY_ALPHA)
                           if name == "theory" else study, cases, bar, loops)
           for name, cases in stages.items()}
    responses = {r.labels["kind"]: r.free for r in res["controllers"]}
    ev = Evidence(study, responses, segment_metrics(responses, study))
    results = {"metrics": ev.metrics,
               "extremes": signal_extremes(responses, study)}
    for part in PARTS:
        results[part.name] = part.rows(study, res[part.name])
    ev.table1, ev.grid = results["table1"], results["sldo_grid"]
    claim_rows = judge(ev)
    for part in PARTS:
        for fn in part.claims:
            claim_rows += judged(fn, fn(results[part.name], study))
    theory = res["theory"][:1]
    claim_rows = theory_check(
        study, ev, claim_rows, {"flc-sldo": theory[0].free} if theory else {},
        table1.rows(study.with_params(alpha=THEORY_ALPHA), res["theory"][1:])
        if theory else [])
    claim_rows = learner_off_check(
        study, ev, claim_rows, {"flc-sldo": r.free
                                for r in res["learner_off"]})
    results["table1_by_realization"] = derivatives.table1_by_realization(
        results[derivatives.NAME])
    bar.stage("writing figures and tables")
    bar.close()

    with staged(out) as tmp:
        figures, sections = save_figures(
            tmp, draw_figures(study, ev.responses)), {}
        for part in PARTS:
            own = {} if part.figure is None else \
                part.figure(results[part.name], study, res[part.name])
            figures += save_figures(tmp, own)
            if part.title:
                sections[part.name] = (part.title, list(own)) + (
                    (part.summary(results[part.name], study),)
                    if part.summary else ())
        writers = {"metrics": metrics_markdown,
                   "extremes": extremes_markdown} | \
            {p.name: p.markdown for p in PARTS}
        for name, write in writers.items():
            write_csv(tmp / f"{name}.csv", results[name])
            (tmp / f"{name}.md").write_text(write(results[name], study))
        write_csv(tmp / CLAIMS_FILE, claim_rows)
        part_claims = {p.name: {fn.__name__ for fn in p.claims}
                       for p in PARTS}
        (tmp / "REPORT.md").write_text(report_markdown(
            study, claim_rows, results, figures, sections, part_claims,
            full))
        write_manifest(tmp, provenance(study, command))
    return {"files": figures + output_files(), "claims": claim_rows,
            "folder": out, "seconds": time.time() - start,
            "runs": {"planned": bar.total, "made": bar.done,
                     "skipped": bar.skipped}} | results
