"""The differentiator's bandwidth wf against the noise level.

Type-2 FLC-SLDO with the linear filter (``derivative="filter"``), zeta as
in the study, wf over ``study.bandwidths``; per SNR the noise of each seed
scaled as for Table 1 from that wf's own noise-free run (docs/deviations.md,
"Derivatives of the BNDO's estimate").
"""

import math
from functools import partial

import numpy as np

from .. import metrics as m
from .report import markdown_table
from .runner import Case, Part, survivors, windows
from .simulation import ci
from .study import format_value

__all__ = ["PART", "NAME", "COLUMNS"]

NAME = "bandwidth_noise"

#: Columns shown in REPORT.md.
COLUMNS = ["wf", "snr_db", "runs", "mse_mean", "mse_ci_low", "mse_ci_high",
           "max_x1_late_mean", "diverged"]


def cases(study):
    """One loop, wf a run-time parameter: noise-free and
    ``study.study_seeds`` seeds at each SNR per wf."""
    _, d, _, late = windows(study)
    loop = partial(study.loop, "flc-sldo", noise=True, derivative="filter")

    def measure(r, _):
        return m.mse(r.outputs["dhat"], d), m.peak(r.outputs["x1"][late])
    return [Case({"wf": wf}, loop, {"wf": wf}, snr=study.snr,
                 seeds=study.study_seeds, measure=measure,
                 stage=f"bandwidth, wf = {wf:g} rad/s")
            for wf in study.bandwidths]


def rows(study, results):
    """Rows per wf and SNR (``inf``: noise-free): runs, mean MSE of dhat
    and its interval, mean late max |x1|, diverged runs."""
    out = []
    for res in results:
        head = {"wf": res.labels["wf"], "snr_db": math.inf, "runs": 1}
        if res.free is None:
            out.append(head | {"diverged": 1})
            continue
        mse0, late0 = res.free
        out.append(head | {"mse_mean": mse0, "mse_ci_low": mse0,
                           "mse_ci_high": mse0, "max_x1_late_mean": late0,
                           "diverged": 0})
        for snr, got in res.noisy.items():
            ok, bad = survivors(got)
            out.append(head | {"snr_db": snr, "runs": len(got)}
                       | ci("mse", [v[0] for v in ok]) |
                       {"max_x1_late_mean": float(np.mean([v[1] for v in ok]))
                        if ok else None, "diverged": bad})
    return out


def markdown(rows, study):
    """The file bandwidth_noise.md."""
    v = study.value
    return ("# Differentiator bandwidth against noise\n\n"
            "Configuration: type-2 FLC-SLDO, the paper's BNDO (7) (l1 = "
            f"{format_value(v('l1'))}) and the linear filter of its estimate "
            f"at each row's wf, zeta = {format_value(v('zeta'))}; the T2NFS "
            f"at alpha = {format_value(v('alpha'))}, eta = "
            f"{format_value(v('eta'))}; {study.realization()}.\n\n"
            + markdown_table(rows))


PART = Part(NAME, cases, rows, markdown)
