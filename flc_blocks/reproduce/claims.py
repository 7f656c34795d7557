"""Each claim of the paper, judged where the paper's statement applies.

A claim is a function of the `Evidence` returning a row (`claim_row`), a
list of rows, or None when a loop it `needs` was not run; its window is
the statement's (docs/reproduction.md, "How it reads the paper").
"""

from dataclasses import dataclass, field
from functools import wraps

import numpy as np

from .. import metrics as m
from .runner import find_row, run_controllers
from .simulation import scenario
from .grid import GRID_DERIVATIVE
from .report import claim_row, tuning_text
from .segments import segment_mask, segment_metrics
from .study import D2_BOUND, LABEL, PAPER_TABLE1, STEP

__all__ = ["Evidence", "evidence", "judge", "CLAIMS", "band_settling",
           "settling_verdicts", "SETTLING_READINGS", "COUNTED_SETTLING"]


@dataclass
class Evidence:
    """What the claims are judged on: ``study``, ``responses`` (kind ->
    response), their ``metrics``, the ``table1`` and ``grid`` rows."""

    study: object
    responses: dict
    metrics: list
    table1: list = field(default_factory=list)
    grid: list = field(default_factory=list)

    def __post_init__(self):
        self.T, self.d = scenario(self.study)
        self.segs = [f"{a:g}-{b:g} s" for a, b in self.study.segments]
        self.late_text = "{:g}-{:g} s".format(*self.study.late)

    def has(self, *kinds):
        """Whether every loop of ``kinds`` was run."""
        return set(kinds) <= set(self.responses)

    def row(self, kind, segment):
        """The metrics row of a loop and a segment (0, 1, 2)."""
        return find_row(self.metrics, controller=LABEL[kind],
                        segment=self.segs[segment])

    def y(self, kind, signal):
        """A signal of a loop's response."""
        return self.responses[kind].outputs[signal]

    def mask(self, segment):
        """The samples of a segment (0, 1, 2)."""
        a, b = self.study.segments[segment]
        return segment_mask(self.T, a, b, last=segment == 2)

    @property
    def late(self):
        """The samples of the late window, after the transients."""
        return segment_mask(self.T, *self.study.late, last=True)

    @property
    def ess(self):
        """FLC's steady-state error under the step, k2 d / k1 (3)."""
        return self.study.value("k2") * STEP / self.study.value("k1")

    def step_end(self, kind):
        """A loop's x1 at the step segment's last sample, and that time."""
        return self.row(kind, 1)["x1_end"], self.T[self.mask(1)][-1]


def evidence(study, progress=None, table1=(), grid=()):
    """Run the study's controllers and build the `Evidence` of the claims."""
    responses = run_controllers(study, progress)
    return Evidence(study, responses, segment_metrics(responses, study),
                    list(table1), list(grid))


def needs(*kinds, name=None, doc=None):
    """A claim judged only when every loop of ``kinds`` was run (else
    None), named ``name`` with docstring ``doc`` if given."""
    def wrap(fn):
        @wraps(fn)
        def claim(ev):
            return fn(ev) if ev.has(*kinds) else None
        if name:
            claim.__name__ = claim.__qualname__ = name
            claim.__doc__ = doc
        return claim
    return wrap


# ------------------------------------------------------------ the claims


@needs("flc")
def flc_steady_state_error(ev):
    """Remark 1: FLC keeps the error k2 d / k1 under the step."""
    e, t = ev.step_end("flc")
    return claim_row(
        "FLC keeps a steady-state error k2 d / k1 under a mismatched step",
        "Remark 1, eq (3); Fig. (a)",
        f"x1 at the step segment's last sample ({t:g} s) within 2 % of "
        "k2 d / k1", f"x1 = {e:.4f}, k2 d / k1 = {ev.ess:.4f}",
        abs(e - ev.ess) < 0.02 * ev.ess, False)


def _removes_step_error(kind, remark):
    @needs(kind, name=f"{kind.replace('-', '_')}_removes_step_error",
           doc=f"{remark}: {LABEL[kind]} removes the step's error.")
    def claim(ev):
        e, t = ev.step_end(kind)
        return claim_row(
            f"{LABEL[kind]} removes the step's steady-state error",
            f"{remark}; Fig. (a)", f"|x1| at the step segment's last sample "
            f"({t:g} s) < 2 % of FLC's error k2 d / k1 "
            f"({0.02 * ev.ess:.3g})", f"|x1| = {abs(e):.2e}",
            abs(e) < 0.02 * ev.ess, kind == "flc-sldo")
    return claim


flc_i_removes_step_error = _removes_step_error("flc-i", "Remark 2, eq (5)")
flc_bndo_removes_step_error = _removes_step_error(
    "flc-bndo", "Remark 3, eqs (13)-(15)")
flc_sldo_removes_step_error = _removes_step_error("flc-sldo", "Remark 5")


def _flc_i_larger(name, key, what, unit):
    @needs("flc", "flc-i", name=name, doc=f"Remark 2: FLC-I's nominal "
           f"{what} is larger than FLC's.")
    def claim(ev):
        a, b = ev.row("flc-i", 0)[key], ev.row("flc", 0)[key]
        return claim_row(
            f"FLC-I's nominal response has a larger {what} than FLC's",
            "Remark 2; Section 4 text; Fig. (a)",
            f"{what} of x1 over {ev.segs[0]} (no disturbance): FLC-I's > "
            "FLC's", f"FLC-I {a:.3g} {unit}, FLC {b:.3g} {unit}", a > b,
            False)
    return claim


flc_i_larger_overshoot = _flc_i_larger("flc_i_larger_overshoot",
                                       "overshoot_pct", "overshoot", "%")
flc_i_larger_rise_time = _flc_i_larger("flc_i_larger_rise_time",
                                       "rise_time_s", "rise time", "s")
flc_i_larger_settling = _flc_i_larger("flc_i_larger_settling",
                                      "settling_time_s", "2 % settling time",
                                      "s")


def _keeps_nominal(kind, remark):
    @needs("flc", kind, name=f"{kind.replace('-', '_')}_keeps_nominal",
           doc=f"{remark}: {LABEL[kind]} keeps FLC's nominal response.")
    def claim(ev):
        on = ev.mask(0)
        dev = m.peak(ev.y(kind, "x1")[on] - ev.y("flc", "x1")[on])
        return claim_row(
            f"{LABEL[kind]} keeps FLC's nominal response",
            f"{remark}; Fig. (a)", f"max |x1 - x1_FLC| over {ev.segs[0]} "
            "(no disturbance) < 1e-3", f"{dev:.2e}", dev < 1e-3,
            kind == "flc-sldo")
    return claim


flc_bndo_keeps_nominal = _keeps_nominal("flc-bndo", "Remark 3")
flc_sldo_keeps_nominal = _keeps_nominal("flc-sldo", "Remark 5")


@needs("flc-bndo")
def flc_bndo_not_multisine(ev):
    """Remark 4: FLC-BNDO does not reject the time-varying disturbance."""
    lm = m.peak(ev.y("flc-bndo", "x1")[ev.late])
    return claim_row(
        "FLC-BNDO does not reject the time-varying disturbance",
        "Remark 4; Fig. (a)", f"max |x1| over {ev.late_text} (the "
        "multi-sine, after its transient) > 0.01", f"{lm:.4f}", lm > 0.01,
        False)


def _sldo_less(name, key, what, unit):
    @needs("flc-sldo", "flc-i", "flc-bndo", name=name, doc=f"Section 4: "
           f"under the step FLC-SLDO has the least {what}.")
    def claim(ev):
        v = {k: ev.row(k, 1)[key] for k in ("flc-sldo", "flc-i", "flc-bndo")}
        a, *others = v.values()
        return claim_row(
            f"Under the step FLC-SLDO has less {what} than FLC-I and "
            "FLC-BNDO", "Section 4 text, Conclusion; Fig. (a)",
            f"{what} of x1 over {ev.segs[1]} (the step): FLC-SLDO's the "
            "smallest", ", ".join(f"{LABEL[k]} {x:.3g}{unit}"
                                  for k, x in v.items()),
            all(a < x for x in others), True)
    return claim


flc_sldo_less_overshoot = _sldo_less("flc_sldo_less_overshoot",
                                     "peak_abs_x1", "overshoot (peak |x1|)",
                                     "")
flc_sldo_less_rise_time = _sldo_less("flc_sldo_less_rise_time",
                                     "rise_time_s", "rise time (time to peak)",
                                     " s")


def band_settling(t, y, tol):
    """Seconds from ``t[0]`` after which ``|y| < tol`` for good.

    Examples
    --------
    >>> band_settling([0.0, 1.0, 2.0, 3.0], [0.5, 0.2, 0.01, 0.0], 0.05)
    2.0
    """
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    outside = np.nonzero(np.abs(y) >= tol)[0]
    if outside.size == 0:
        return 0.0
    return float(t[min(outside[-1] + 1, t.size - 1)] - t[0])


#: The readings of "settling time" under the step, and the one counted.
SETTLING_READINGS = ("common band", "own peak")
COUNTED_SETTLING = "common band"


def settling_verdicts(own, common, first="flc-sldo"):
    """reading -> whether ``first`` settles first, from the settling times
    (kind -> s) to each loop's ``own`` peak and to the ``common`` band.

    Examples
    --------
    >>> settling_verdicts({"a": 20.0, "b": 6.6}, {"a": 0.0, "b": 4.2}, "a")
    {'common band': True, 'own peak': False}
    """
    return {name: all(v[first] < t for k, t in v.items() if k != first)
            for name, v in (("common band", common), ("own peak", own))}


@needs("flc-sldo", "flc-i", "flc-bndo")
def flc_sldo_less_settling(ev):
    """Section 4: under the step FLC-SLDO settles first (both readings,
    `COUNTED_SETTLING` counted)."""
    kinds = ("flc-sldo", "flc-i", "flc-bndo")
    on, band = ev.mask(1), 0.02 * ev.ess
    own = {k: ev.row(k, 1)["settling_time_s"] for k in kinds}
    common = {k: band_settling(ev.T[on], ev.y(k, "x1")[on], band)
              for k in kinds}
    verdict = settling_verdicts(own, common)

    def text(v):
        return ", ".join(f"{LABEL[k]} {v[k]:.3g} s" for k in kinds)
    return claim_row(
        "Under the step FLC-SLDO has less settling time than FLC-I and "
        "FLC-BNDO", "Section 4 text, Conclusion; Fig. (a)",
        f"settling of x1 over {ev.segs[1]} (the step): FLC-SLDO's the "
        f"shortest; counted: inside the common band |x1| < 2 % of k2 d / k1 "
        f"({band:.3g}) for good; also judged: within 2 % of each loop's own "
        "peak",
        f"common band: {text(common)} "
        f"({'holds' if verdict['common band'] else 'fails'}); own peak: "
        f"{text(own)} ({'holds' if verdict['own peak'] else 'fails'})",
        verdict[COUNTED_SETTLING], True)


@needs("flc-sldo", "flc-bndo")
def sldo_estimates_faster(ev):
    """Section 4: the SLDO's estimate reaches the step before the BNDO's."""
    on = ev.mask(1)
    ts = {k: m.settling_time(ev.T[on], (ev.y(k, "dhat") - ev.d)[on], 0.0,
                             response="step")
          for k in ("flc-bndo", "flc-sldo")}
    return claim_row(
        "The SLDO reaches the step's value faster than the BNDO",
        "Section 4 text; Fig. (d)", f"over {ev.segs[1]}: time for |dhat - "
        "d| to stay below 2 % of the step; the SLDO's shorter",
        f"SLDO {ts['flc-sldo']:.2f} s, BNDO {ts['flc-bndo']:.2f} s",
        ts["flc-sldo"] < ts["flc-bndo"], True)


@needs("flc-sldo")
def only_sldo_rejects(ev):
    """Section 4, Remark 5: only FLC-SLDO rejects the multi-sine."""
    if len(ev.responses) < 2:
        return None
    lm = {k: m.peak(ev.y(k, "x1")[ev.late]) for k in ev.responses}
    mine = lm.pop("flc-sldo")
    return claim_row(
        "Only FLC-SLDO rejects the time-varying disturbance",
        "Section 4 text, Remark 5; Fig. (a), phase portrait (c)",
        f"max |x1| over {ev.late_text}: FLC-SLDO's the smallest, by a "
        "factor > 5", f"FLC-SLDO {mine:.4f}; " + ", ".join(
            f"{LABEL[k]} {v:.4f}" for k, v in lm.items()),
        all(5 * mine < v for v in lm.values()), True)


@needs("flc-sldo")
def learner_takes_over(ev):
    """Section 4, Fig. (e): tau_c goes to zero while the T2NFS takes over,
    over the late window."""
    tc = m.rms(ev.y("flc-sldo", "tau_c")[ev.late])
    tn = m.rms(ev.y("flc-sldo", "tau_n")[ev.late])
    return claim_row(
        "tau_c goes to zero while the T2NFS takes over the estimation "
        "signal", "Section 4 text; Fig. (e)", f"over {ev.late_text} (after "
        "the switching transients): RMS tau_n > RMS tau_c",
        f"RMS tau_c = {tc:.3g}, RMS tau_n = {tn:.3g}", tn > tc, True)


@needs("flc-sldo")
def q_adapts(ev):
    """Section 4, Fig. (f): q adapts throughout the run."""
    y = ev.responses["flc-sldo"].outputs
    q = y["q"]
    at_bound = float(np.mean((q <= 1e-6) | (q >= 1 - 1e-6)))
    moving = float(np.mean(np.abs(np.diff(q)) > 1e-9))
    return claim_row(
        "q adapts throughout the run", "Section 4 text; Fig. (f)",
        "over the run: q changes in > 50 % of the steps",
        f"q changes in {100 * moving:.1f} % of the steps, is in "
        f"[{q.min():.3f}, {q.max():.3f}], at a bound (0 or 1) "
        f"{100 * at_bound:.0f} % of the run; learner guards acting "
        f"{y['guard_time'][-1]:.1f} s of {ev.study.t_end:g} s",
        moving > 0.5, True)


def table1_type2_better(ev):
    """Table 1: the type-2 learner's MSE is smaller (equal where the
    paper's are), at every SNR studied."""
    out = []
    for row in ev.table1:
        snr = row["snr_db"]
        paper = PAPER_TABLE1.get(float(snr))
        same = paper is not None and paper[2] == 0
        a, b = row["type1_mse_mean"], row["type2_mse_mean"]
        lo, hi = row["improvement_ci_low"], row["improvement_ci_high"]
        imp = row["improvement_pct"]
        runs = f"{row['seeds']} seeds"
        if row["type1_diverged"] or row["type2_diverged"]:
            runs += (f", diverged {row['type1_diverged']}/"
                     f"{row['type2_diverged']}")
        finite = bool(np.isfinite(imp) and np.isfinite(lo))
        if same:
            crit, ok = "|improvement| < 1 %", finite and abs(imp) < 1
        else:
            crit = "95 % interval of the improvement > 0 and improvement " \
                   ">= 1 %"
            ok = finite and lo > 0 and imp >= 1
        out.append(claim_row(
            f"At {snr:g} dB SNR the two learners' MSEs are equal" if same
            else f"At {snr:g} dB SNR the type-2 learner's MSE is smaller "
                 "than type-1's",
            f"Table 1: {paper[0]} vs {paper[1]} ({paper[2]} %)" if paper
            else "Table 1's trend (this SNR is not in the paper)",
            f"MSE of dhat over the run, paired over seeds: {crit}",
            f"type-1 {a:.4g}, type-2 {b:.4g}; improvement {imp:.3g} % "
            f"(95 % interval {lo:.3g} to {hi:.3g} %, {runs})", ok, True))
    return out


def table1_magnitude(ev):
    """Table 1: the type-2 MSE's magnitude, at the paper's SNRs."""
    out = []
    for row in ev.table1:
        paper = PAPER_TABLE1.get(float(row["snr_db"]))
        if paper:
            b = row["type2_mse_mean"]
            out.append(claim_row(
                f"Table 1's MSE at {row['snr_db']:g} dB (type-2)",
                f"Table 1: {paper[1]}", "mean MSE within a factor 2 of the "
                "paper's", f"{b:.4g}", bool(0.5 < b / paper[1] < 2), True))
    return out


def theorem2_alpha(ev):
    """Theorem 2: above alpha > d''* the SLDO does better."""
    first = GRID_DERIVATIVE[0]
    base = [g for g in ev.grid if g["realization"] == ev.grid[0][
        "realization"] and g["tuning"] == tuning_text(first)
        and g["derivative"] == first["derivative"] and not g["diverged"]]
    if len(base) != 2:
        return None
    lo_a, hi_a = sorted(base, key=lambda g: g["alpha"])
    return claim_row(
        f"Theorem 2: stability of the SLDO needs alpha > d''* ({D2_BOUND:g} "
        "for the multi-sine); the paper uses alpha = 0.03",
        "Theorem 2, eq (52); Section 4", f"max |x1| over {ev.late_text}: "
        f"smaller above the bound (alpha = {hi_a['alpha']:g}) than at "
        f"{lo_a['alpha']:g}", f"{lo_a['max_x1_late']:.4f} at alpha = "
        f"{lo_a['alpha']:g}, {hi_a['max_x1_late']:.4f} at alpha = "
        f"{hi_a['alpha']:g}", hi_a["max_x1_late"] < lo_a["max_x1_late"],
        False, "project")


#: The claims, in the report's order.
CLAIMS = [flc_steady_state_error, flc_i_removes_step_error,
          flc_i_larger_overshoot, flc_i_larger_rise_time,
          flc_i_larger_settling, flc_bndo_keeps_nominal,
          flc_sldo_keeps_nominal, flc_bndo_removes_step_error,
          flc_bndo_not_multisine, flc_sldo_removes_step_error,
          flc_sldo_less_overshoot, flc_sldo_less_rise_time,
          flc_sldo_less_settling, sldo_estimates_faster, only_sldo_rejects,
          learner_takes_over, q_adapts, table1_type2_better,
          table1_magnitude, theorem2_alpha]


def judged(fn, got):
    """A claim's result (a row, rows or None) as rows named ``fn``'s."""
    rows = [] if got is None else got if isinstance(got, list) else [got]
    return [r | {"name": fn.__name__} for r in rows]


def judge(ev, claims=None):
    """Judge ``claims`` (`CLAIMS` by default) on the evidence: a row per
    judged claim with ``name`` its function's."""
    return [r for fn in claims or CLAIMS for r in judged(fn, fn(ev))]
