"""FLC-SLDO's numbers over alpha, the derivative realization and the loop
realization, each row against FLC-BNDO in the same realization.

alpha = 0.4 is above Theorem 2's bound d''* = 0.375 (docs/deviations.md,
"Learning rate and Theorem 2").
"""

from dataclasses import replace
from functools import partial

from .. import metrics as m
from .report import configuration, markdown_table, tuning_text
from .runner import Case, Part, find, windows
from .study import OTHER_TUNING, PAPER_PARAMETERS

__all__ = ["PART", "NAME", "GRID_ALPHA", "GRID_DERIVATIVE",
           "GRID_REALIZATION", "GRID_COLUMNS", "headline"]

NAME = "sldo_grid"

#: Factors of the grid: alpha, the derivative realizations (the default
#: first; ``derivative`` and ``wo`` build the loop, ``wf`` and ``zeta`` are
#: run-time parameters), the loop realizations (dt, sampled).
GRID_ALPHA = (0.03, 0.4)
GRID_DERIVATIVE = ({"derivative": "filter", "wf": 50.0, "zeta": 0.7},
                   {"derivative": "filter", "wf": 20.0, "zeta": 2.0},
                   {"derivative": "hodo", "wo": 50.0},
                   {"derivative": "hodo", "wo": 20.0})
GRID_REALIZATION = ((0.0, False), (1e-3, False), (1e-3, True))

#: Columns shown in the Markdown tables.
GRID_COLUMNS = ["realization", "alpha", "derivative", "tuning",
                "peak_x1_step",
                "peak_step_ratio", "max_x1_late", "late_ratio", "x1_at_t2",
                "guard_time", "tau_n_min", "tau_n_max", "tau_n_share_late",
                "q_min", "q_max", "mse_dhat", "diverged"]


def _numbers(study):
    """The measure: peak |x1| over the step's segment [t1, t2), max |x1|
    over the late window, and FLC-SLDO's x1 at the segment's last sample,
    guard time, tau_n's and q's range, tau_n's share of the estimation signal
    late, MSE of dhat.
    """
    _, d, on2, late = windows(study)

    def measure(r, _):
        y = r.outputs
        out = {"peak_x1_step": m.peak(y["x1"][on2]),
               "max_x1_late": m.peak(y["x1"][late])}
        if "tau_n" not in r.output_labels:
            return out
        tau = y["tau_c"] - y["tau_n"]
        return out | {
            "x1_at_t2": float(y["x1"][on2][-1]),
            "guard_time": float(y["guard_time"][-1]),
            "tau_n_min": float(y["tau_n"].min()),
            "tau_n_max": float(y["tau_n"].max()),
            "tau_n_share_late": m.rms(y["tau_n"][late]) / m.rms(tau[late]),
            "q_min": float(y["q"].min()), "q_max": float(y["q"].max()),
            "mse_dhat": m.mse(y["dhat"], d)}
    return measure


def cases(study):
    """Per loop realization FLC-BNDO, then FLC-SLDO at each alpha and
    derivative realization (one loop per realization and entry)."""
    measure, out = _numbers(study), []
    for dt, sampled in GRID_REALIZATION:
        s = replace(study, dt=dt, sampled=sampled,
                    controllers=("flc-bndo", "flc-sldo"))
        where = {"realization": s.realization(), "dt": dt,
                 "sampled": sampled}
        out.append(Case(where | {"kind": "flc-bndo"},
                        partial(s.loop, "flc-bndo"), measure=measure,
                        stage=f"FLC-SLDO grid, {s.realization()}"))
        loops = [partial(s.loop, "flc-sldo", **{
            k: v for k, v in e.items() if k in ("derivative", "wo")})
            for e in GRID_DERIVATIVE]
        out += [Case(where | {"kind": "flc-sldo", "alpha": a, "entry": i},
                     loops[i], {"alpha": a} | {
                         k: v for k, v in e.items() if k in ("wf", "zeta")},
                     measure=measure)
                for a in GRID_ALPHA for i, e in enumerate(GRID_DERIVATIVE)]
    return out


def rows(study, results):
    """One row per combination, against FLC-BNDO, with the command whose
    REPORT.md headline gives the same numbers."""
    out = []
    for res in results:
        lab = res.labels
        if lab["kind"] != "flc-sldo":
            continue
        ref = find(results, realization=lab["realization"],
                   kind="flc-bndo").free
        entry, nums = GRID_DERIVATIVE[lab["entry"]], res.free or {}
        kind = entry["derivative"]
        if nums:
            head = {}
            for k, ratio in (("peak_x1_step", "peak_step_ratio"),
                             ("max_x1_late", "late_ratio")):
                head |= {k: nums[k], f"{k}_bndo": ref[k],
                         ratio: nums[k] / ref[k]}
            nums = head | {k: v for k, v in nums.items() if k not in head}
        given = {k: v for k, v in (study.params | entry |
                                   {"alpha": lab["alpha"]}).items()
                 if v != PAPER_PARAMETERS[k] and k not in OTHER_TUNING[kind]}
        out.append({"realization": lab["realization"], "alpha": lab["alpha"],
                    "derivative": kind, "tuning": tuning_text(entry),
                    "diverged": int(not nums)} | nums |
                   {"command": study.command(dt=lab["dt"],
                                             sampled=lab["sampled"],
                                             params=given)})
    return out


def markdown(rows, study):
    """The file sldo_grid.md."""
    return ("# FLC-SLDO's numbers over alpha, the derivative realization and "
            "the loop's realization\n\n" + configuration(study)
            + "  Each row changes what its columns say (alpha, derivative "
            "and tuning, realization) and gives the command that runs it.\n\n"
            + markdown_table(rows, GRID_COLUMNS + ["command"]))


def headline(rows, study):
    """The grid's row of the study's own settings, or None."""
    return next((r for r in rows if r["command"] == study.command()), None)


PART = Part(NAME, cases, rows, markdown)
