"""Writing: CSV and Markdown tables, and the rows every study shares;
every value goes through `cell`.  This module imports no study.
"""

import csv
import math

import numpy as np

__all__ = ["markdown_table", "table", "write_csv", "cell", "ci_text",
           "metrics_markdown", "extremes_markdown", "claim_row",
           "tuning_text", "configuration", "SOURCES"]

DEVIATIONS = "docs/deviations.md"

#: Who makes a claim: the paper (its sentence) or this project.
SOURCES = ("paper", "project")


def claim_row(claim, evidence, criterion, measured, holds, learner,
              source="paper"):
    """A judged claim's row: the statement, where it is made, the
    criterion, the numbers, whether it holds ("yes"/"no"), whether the
    SLDO's learner is involved, its `SOURCES`."""
    if source not in SOURCES:
        raise ValueError(f"source: must be one of {SOURCES}, got {source!r}")
    return {"claim": claim, "evidence": evidence, "criterion": criterion,
            "measured": measured, "holds": "yes" if holds else "no",
            "learner": learner, "source": source}


def tuning_text(entry):
    """A derivative realization's tuning as text, e.g. ``wf = 50, zeta =
    0.7`` (every key of ``entry`` but ``derivative``)."""
    return ", ".join(f"{k} = {v:g}" for k, v in entry.items()
                     if k != "derivative")


def configuration(study, kinds=("flc-sldo",)):
    """The line that names what a table or figure shows: the loops'
    realization and each design of ``kinds``.

    Examples
    --------
    >>> from flc_blocks.reproduce.study import Study
    >>> print(configuration(Study()))   # doctest: +NORMALIZE_WHITESPACE
    Configuration: continuous (RK4, 1 ms); FLC-SLDO = the paper's design,
    the BNDO (7) (l1 = 5) and the filter of its estimate (wf = 50,
    zeta = 0.7), type-2 T2NFS, alpha = 0.03, eta = 10.
    """
    v = study.value
    learner = f"{'type-2' if v('type2') else 'type-1'} T2NFS, alpha = " \
              f"{v('alpha'):g}, eta = {v('eta'):g}"
    if v("derivative") == "filter":
        front = (f"the paper's design, the BNDO (7) (l1 = {v('l1'):g}) and "
                 f"the filter of its estimate (wf = {v('wf'):g}, zeta = "
                 f"{v('zeta'):g})")
    else:
        front = (f"the SLDO on the higher-order observer (wo = "
                 f"{v('wo'):g}; --set derivative={v('derivative')})")
    hodo = f"the higher-order observer (wo = {v('wo'):g})"
    bndo = f"the BNDO (7), l1 = {v('l1'):g}"
    text = {"flc-sldo": f"FLC-SLDO = {front}, {learner}",
            "smc-sldo": f"SMC-SLDO = {front}, {learner}",
            "flc-sldo-hodo": f"FLC-SLDO-HODO = the SLDO on {hodo}, {learner}",
            "flc-hodo": f"FLC-HODO = {hodo} in (53), no SLDO, no learner",
            "flc-bndo": f"FLC-BNDO = {bndo}", "smc-do": f"SMC-DO = {bndo}"}
    return "Configuration: " + "; ".join(
        [study.realization()] + [text[k] for k in dict.fromkeys(kinds)
                                 if k in text]) + "."


def cell(v, digits=4, missing="–"):
    """A value as every table shows it: ``digits`` significant digits,
    booleans 1/0, infinity "inf", ``missing`` for None or NaN."""
    if isinstance(v, (bool, np.bool_)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return missing if math.isnan(v) else "inf" if v == math.inf else \
            f"{v:.{digits}g}"
    return missing if v is None else str(v)


def ci_text(r, key, digits=4, ci_digits=None, mean=None):
    """A mean and its interval, ``"m (low to high)"``, from a row's `ci`
    columns; "–" without the mean."""
    m = r.get(mean or f"{key}_mean")
    if cell(m) == "–":
        return "–"
    c = ci_digits or digits
    return (f"{cell(m, digits)} ({cell(r.get(key + '_ci_low'), c)} to "
            f"{cell(r.get(key + '_ci_high'), c)})")


def write_csv(path, rows):
    """Rows as CSV, 8 significant digits (`cell`, a missing value empty),
    the columns every row's keys in the order they first appear."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        columns = list(dict.fromkeys(k for r in rows for k in r))
        w.writerow(columns)
        for r in rows:
            w.writerow([cell(r.get(k), 8, "") for k in columns])


def markdown_table(rows, columns=None):
    """Rows as a Markdown table of ``columns`` (the first row's by
    default), by `cell`, "|" in a cell escaped."""
    columns = columns or list(rows[0])

    def line(cells):
        return "| " + " | ".join(cells) + " |\n"
    return line(columns) + line("---" for _ in columns) + "".join(
        line((cell(r.get(c)) or "–").replace("|", "\\|") for c in columns)
        for r in rows)


def table(rows, spec):
    """Rows as a Markdown table by ``spec``: (heading, key[, digits]) a
    row's value (`cell`), (heading, function) the function's of the row."""
    return markdown_table(
        [{h: k(r) if callable(k) else cell(r.get(k), *d) for h, k, *d in spec}
         for r in rows], [s[0] for s in spec])


def _page(title, rows, study, text):
    """A Markdown file of its own: a title, the configuration of FLC-BNDO
    and FLC-SLDO, ``text``, the table."""
    return (f"# {title}\n\n" + ("" if study is None else configuration(
        study, ("flc-bndo", "flc-sldo")) + "\n\n") + text + "\n\n"
            + markdown_table(rows))


def metrics_markdown(rows, study=None):
    """The file metrics.md: the metrics table and its definitions."""
    from .segments import METRIC_NOTES
    return _page(
        "Metrics of x1 per controller and segment", rows, study,
        "Segments are half-open, [a, b): the sample at b, where d has "
        "switched, belongs to the next segment (the last segment keeps "
        "the run's last sample).  Final value 0 for every controller and "
        "segment: the problem is regulation to the equilibrium x1 = 0.  "
        "FLC under the step goes to k2 d / k1 instead; its settling time "
        "equal to the segment's length says it does not settle to 0.\n\n"
        + "\n".join(f"- `{k}`: {v}" for k, v in METRIC_NOTES.items()))


def extremes_markdown(rows, study=None):
    """The file extremes.md: every plotted signal's min and max."""
    return _page("Extremes of the plotted signals", rows, study,
                 "Over the whole run, from every sample; the figures are "
                 "drawn from every sample and reach these values.")
