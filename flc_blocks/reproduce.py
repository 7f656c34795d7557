"""The paper's study, rerun: its figures, metrics, Table 1 and claims.

`reproduce` runs everything and writes one folder; the functions it calls
can be used alone from Python:

====================  =======================================================
function              what it computes
====================  =======================================================
`Study`               the settings: horizon, realization, seeds, parameters
`scenario`            the time grid and the paper's disturbance (Section 4)
`run_controllers`     the four closed loops on the scenario
`segment_metrics`     the metrics table, per controller and segment
`noise_study`         Table 1: MSE of the SLDO's estimate under noise, type-1
                      against type-2 learner, Monte Carlo over seeds
`sldo_grid`           FLC-SLDO's numbers over alpha, derivative realization
                      and loop realization
`bandwidth_study`     the differentiator's bandwidth against the noise level
`claims`              each claim of the paper beside our number
====================  =======================================================

Conventions (stated again in the files written):

* Segments are the paper's three: no disturbance, the step, the multi-sine
  (0-20, 20-40, 40-60 s at the paper's horizon).  The problem is regulation,
  so the final value is 0 in every segment, for every controller; FLC under
  the step goes to k2 d / k1 instead, and its numbers show that (a settling
  time equal to the segment's length means "does not settle to 0").
  The first segment is read as a step from x1(0) (``response="step"``), the
  others as disturbances being rejected (``response="return"``), see
  `flc_blocks.metrics`.
* Noise (NOTES item 10): white Gaussian noise on the measured x1 and x2,
  one sample per simulation step, with
  :math:`\\sigma_k = \\sqrt{P_k / 10^{SNR/10}}`, :math:`P_k` the mean power of
  x_k over a noise-free run of the same loop (MATLAB ``awgn(...,
  'measured')``).  Seed i draws the same standard normal sequence for
  every learner, SNR and bandwidth (common random numbers), so differences
  between learners are paired.  In the continuous realization the noise is
  interpolated linearly between samples, as `simulate` does with any input;
  in the discrete ones it is held over the step.
* A run that diverges (`FloatingPointError`) is counted, never averaged.
"""

import csv
import math
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from . import metrics as m
from .loops import KINDS, closed_loop, initial_state
from .signals import multisine, paper_time, step
from .simulate import simulate, simulate_batch
from .sldo import SLDO_DEFAULTS

__all__ = ["Study", "PAPER_PARAMETERS", "PAPER_TABLE1", "scenario",
           "run_controllers", "segment_metrics", "noise_study",
           "sldo_grid", "bandwidth_study", "claims", "reproduce",
           "Progress", "OUTPUT_FILES"]

#: The paper's parameters (Section 4) and the loops that take each one;
#: ``x0`` is the initial state of the plant.
PAPER_PARAMETERS = {"k1": 3.0, "k2": 5.0, "ki": 3.0, "x0": (1.0, 1.0)} | \
    SLDO_DEFAULTS
_TAKES = {"k1": KINDS, "k2": KINDS, "ki": ("flc-i",),
          "l": ("flc-bndo", "flc-sldo")} | \
    {k: ("flc-sldo",) for k in SLDO_DEFAULTS if k != "l"}

#: Table 1 of the paper: SNR (dB) -> (type-1 MSE, type-2 MSE, the paper's
#: "performance" in percent).
PAPER_TABLE1 = {20.0: (0.6084, 0.5542, 8.90), 40.0: (0.0133, 0.0129, 3.76),
                80.0: (0.0016, 0.0016, 0.0)}

#: Step size of the disturbance (Section 4).
STEP = 0.5

#: Files `reproduce` writes, beside the figures.
OUTPUT_FILES = ["metrics.csv", "metrics.md", "table1.csv", "table1.md",
                "sldo_grid.csv", "sldo_grid.md", "bandwidth_noise.csv",
                "bandwidth_noise.md", "REPORT.md"]

#: Figures: file name -> caption (the paper's panels).
FIGURES = {
    "fig_a_x1.png": "(a) The responses of state x1",
    "fig_b_x2.png": "(b) The responses of state x2",
    "fig_c_control.png": "(c) The control signals",
    "fig_d_disturbance.png": "(d) The true and estimated values of the "
                             "disturbance",
    "fig_e_estimation.png": "(e) The estimation signals",
    "fig_f_q.png": "(f) The parameter q",
    "fig_phase_a.png": "Phase portrait (a), first segment",
    "fig_phase_b.png": "Phase portrait (b), second segment",
    "fig_phase_c.png": "Phase portrait (c), third segment",
}

_LABEL = {"flc": "FLC", "flc-i": "FLC-I", "flc-bndo": "FLC-BNDO",
          "flc-sldo": "FLC-SLDO"}


@dataclass(frozen=True)
class Study:
    """Settings of a reproduction; the paper's by default.

    Parameters
    ----------
    t_end : float
        Horizon, s (the paper: 60).  The disturbance switches at
        ``t_end / 3`` and ``2 t_end / 3``.
    dt : float
        0 for the continuous loops, simulated by RK4 on a 1 ms grid; > 0 for
        the discrete realization at that step (`closed_loop` ``dt``).
    sampled : bool
        With ``dt > 0``, discretize every block separately (sampled data).
    controllers : tuple of str
        The loops of the figures and the metrics table.
    snr : tuple of float
        Noise levels of Table 1, dB.
    seeds : int
        Monte Carlo runs per learner and SNR (>= 2), seeds 0..seeds-1.
    study_seeds : int
        Runs per cell of the bandwidth study (>= 2).
    bandwidths : tuple of float
        Differentiator bandwidths wf (rad/s) of the bandwidth study.
    seed : int
        Base of the random streams (`numpy.random.SeedSequence`).
    params : dict
        Overrides of `PAPER_PARAMETERS`.
    """

    t_end: float = 60.0
    dt: float = 0.0
    sampled: bool = False
    controllers: tuple = KINDS
    snr: tuple = (20.0, 40.0, 80.0)
    seeds: int = 20
    study_seeds: int = 5
    bandwidths: tuple = (10.0, 20.0, 50.0, 100.0)
    seed: int = 0
    params: dict = field(default_factory=dict)

    @classmethod
    def quick(cls, **kw):
        """A short study for CI: 3 s horizon, 2 seeds, two bandwidths."""
        return cls(**({"t_end": 3.0, "seeds": 2, "study_seeds": 2,
                       "bandwidths": (20.0, 50.0)} | kw))

    def __post_init__(self):
        unknown = set(self.params) - set(PAPER_PARAMETERS)
        if unknown:
            raise ValueError(f"params: unknown parameter(s) {sorted(unknown)};"
                             f" known: {sorted(PAPER_PARAMETERS)}")
        bad = set(self.controllers) - set(KINDS)
        if bad or not self.controllers:
            raise ValueError(f"controllers: choose from {KINDS}, got "
                             f"{list(self.controllers)}")
        if self.seeds < 2 or self.study_seeds < 2:
            raise ValueError("seeds: need at least 2 runs for an interval")
        if not self.snr or not all(np.isfinite(self.snr)):
            raise ValueError(f"snr: expected finite dB values, got "
                             f"{self.snr}")
        if self.sampled and not self.dt:
            raise ValueError("sampled: needs a discrete realization, dt > 0")
        if self.dt < 0 or self.t_end <= 0:
            raise ValueError("dt >= 0 and t_end > 0 required")
        paper_time(self.t_end, self.step)        # a whole number of steps

    @property
    def step(self):
        """Simulation step: dt, or 1 ms (the paper's) for continuous loops."""
        return self.dt or 1e-3

    @property
    def switches(self):
        """Times the disturbance switches: the step, then the multi-sine."""
        return self.t_end / 3, 2 * self.t_end / 3

    @property
    def segments(self):
        """The three segments (start, stop)."""
        t1, t2 = self.switches
        return [(0.0, t1), (t1, t2), (t2, self.t_end)]

    @property
    def late(self):
        """The multi-sine's window after its first quarter (45-60 s)."""
        t2 = self.switches[1]
        return t2 + (self.t_end - t2) / 4, self.t_end

    def value(self, name):
        """A parameter's value in this study."""
        return self.params.get(name, PAPER_PARAMETERS[name])

    def loop(self, kind, *, noise=False, **override):
        """The closed loop of ``kind`` with this study's parameters."""
        p = {k: v for k, v in (self.params | override).items()
             if k != "x0" and kind in _TAKES[k]}
        return closed_loop(kind, noise=noise, dt=self.dt,
                           sampled=self.sampled, **p)

    def x0(self, loop):
        """Initial state of a loop: the plant at ``x0``."""
        return initial_state(loop, *self.value("x0"))

    def realization(self):
        """A short name of the loop realization."""
        if not self.dt:
            return "continuous (RK4, 1 ms)"
        return f"dt = {self.dt:g} s " + ("sampled (per block)" if self.sampled
                                         else "whole loop (RK4)")

    def command(self, **changes):
        """The command line that runs this study (with ``changes``)."""
        s = replace(self, **changes)
        args = ["flc-blocks reproduce"]
        if s.dt:
            args.append(f"--dt {s.dt:g}" + (" --sampled" if s.sampled else ""))
        for k, v in sorted(s.params.items()):
            args.append(f"--set {k}={_fmt_value(v)}")
        return " ".join(args)


def _fmt_value(v):
    if isinstance(v, tuple):
        return ",".join(f"{x:g}" for x in v)
    return f"{v:g}" if isinstance(v, float) else str(v)


class Progress:
    """A dependency-free progress line on stderr.

    Parameters
    ----------
    total : int
        Number of simulation runs expected.
    enabled : bool, optional
        Draw the line; by default only when stderr is a terminal.
    """

    def __init__(self, total, enabled=None, stream=None):
        self.stream = sys.stderr if stream is None else stream
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.total, self.done, self.start = max(int(total), 1), 0, time.time()

    def advance(self, n=1, what=""):
        """Count ``n`` more runs done, labelled ``what``."""
        self.done = min(self.done + n, self.total)
        if self.enabled:
            k = int(30 * self.done / self.total)
            self.stream.write(f"\r[{'#' * k}{'.' * (30 - k)}] "
                              f"{self.done}/{self.total} runs "
                              f"{time.time() - self.start:5.0f} s {what:<24}")
            self.stream.flush()

    def close(self):
        """End the line."""
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


def _null_progress():
    return Progress(1, enabled=False)


# ------------------------------------------------------------- simulations


def scenario(study):
    """Time grid and disturbance of Section 4 on the study's horizon.

    d = 0, then the step 0.5 from ``t_end/3``, then the multi-sine
    0.25 + 0.15 (sin 0.5t + sin 1.5t) from ``2 t_end/3``.
    """
    T = paper_time(study.t_end, study.step)
    t1, t2 = study.switches
    return T, step(T, t1, STEP, until=t2) + multisine(T, start=t2)


def run_controllers(study, progress=None):
    """Simulate the study's controllers on the scenario.

    Returns
    -------
    dict
        kind -> `control.TimeResponseData` (the loop's outputs).
    """
    progress = progress or _null_progress()
    T, d = scenario(study)
    out = {}
    for kind in study.controllers:
        loop = study.loop(kind)
        out[kind] = simulate(loop, T, d, study.x0(loop))
        progress.advance(1, kind)
    return out


def _noise_free(loop, study, T, d, **params):
    """Noise-free run of a noise loop: the powers P1, P2 and the MSE."""
    r = simulate(loop, T, [d, 0.0, 0.0], study.x0(loop), params=params)
    x1, x2 = r.outputs["x1"], r.outputs["x2"]
    return (m.mse(x1), m.mse(x2)), m.mse(r.outputs["dhat"], d), r


def _normal(study, i, n):
    """Seed i's standard normal noise, shape (2, n), the same for all
    learners, SNRs and bandwidths."""
    rng = np.random.default_rng(np.random.SeedSequence([study.seed, i]))
    return rng.standard_normal((2, n))


def _monte_carlo(loop, study, T, d, power, snr, n, progress, what,
                 params=None):
    """MSE of dhat and late max |x1| for each seed; None where diverged."""
    sig = [math.sqrt(p / 10 ** (snr / 10)) for p in power]
    x0 = study.x0(loop)
    late = (T >= study.late[0] - 1e-12)
    results = []
    chunk = 8
    for start in range(0, n, chunk):
        seeds = range(start, min(start + chunk, n))
        Us = []
        for i in seeds:
            z = _normal(study, i, T.size)
            Us.append(np.vstack([d, sig[0] * z[0], sig[1] * z[1]]))
        try:
            runs = simulate_batch(loop, T, Us, x0, params)
        except FloatingPointError:           # find which run diverged
            runs = []
            for U in Us:
                try:
                    runs.append(simulate(loop, T, U, x0, params=params))
                except FloatingPointError:
                    runs.append(None)
        for r in runs:
            results.append(None if r is None else (
                m.mse(r.outputs["dhat"], d),
                m.peak(r.outputs["x1"][late])))
        progress.advance(len(Us), what)
    return results


def _interval(values):
    """Mean and 95 % Student-t interval of the mean (NaN with < 2 values)."""
    from scipy import stats
    v = np.asarray(values, dtype=float)
    if v.size < 2:
        return (float(v.mean()) if v.size else math.nan), math.nan, math.nan
    h = stats.t.ppf(0.975, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size)
    return float(v.mean()), float(v.mean() - h), float(v.mean() + h)


def noise_study(study, progress=None):
    """Table 1: MSE of the SLDO's estimate, type-1 against type-2 learner.

    Returns
    -------
    list of dict
        One row per SNR: for each learner the noise-free MSE, mean MSE and
        its 95 % interval, runs and diverged runs; the relative improvement
        of type-2 (paired over seeds) and the paper's numbers.
    """
    progress = progress or _null_progress()
    T, d = scenario(study)
    per_type = {}
    for type2 in (False, True):
        loop = study.loop("flc-sldo", noise=True, type2=type2)
        power, mse0, _ = _noise_free(loop, study, T, d)
        progress.advance(1, "Table 1 noise-free")
        per_type[type2] = (power, mse0, {
            snr: _monte_carlo(loop, study, T, d, power, snr, study.seeds,
                              progress, "Table 1") for snr in study.snr})
    rows = []
    for snr in study.snr:
        row = {"snr_db": snr, "seeds": study.seeds}
        runs = {}
        for type2, tag in ((False, "type1"), (True, "type2")):
            power, mse0, cells = per_type[type2]
            runs[tag] = [None if r is None else r[0] for r in cells[snr]]
            ok = [v for v in runs[tag] if v is not None]
            mean, lo, hi = _interval(ok)
            row |= {f"{tag}_sigma_x1": math.sqrt(power[0] / 10 ** (snr / 10)),
                    f"{tag}_sigma_x2": math.sqrt(power[1] / 10 ** (snr / 10)),
                    f"{tag}_mse_noise_free": mse0, f"{tag}_mse_mean": mean,
                    f"{tag}_mse_ci_low": lo, f"{tag}_mse_ci_high": hi,
                    f"{tag}_diverged": len(runs[tag]) - len(ok)}
        pairs = [(a, b) for a, b in zip(runs["type1"], runs["type2"])
                 if a is not None and b is not None]
        base = row["type1_mse_mean"]
        diff, lo, hi = _interval([a - b for a, b in pairs])
        row |= {"improvement_pct": 100 * diff / base,
                "improvement_ci_low": 100 * lo / base,
                "improvement_ci_high": 100 * hi / base}
        paper = PAPER_TABLE1.get(float(snr))
        row |= {"paper_type1": paper[0] if paper else None,
                "paper_type2": paper[1] if paper else None,
                "paper_improvement_pct": paper[2] if paper else None,
                "paper_improvement_from_its_table": 100 * (
                    paper[0] - paper[1]) / paper[0] if paper else None}
        rows.append(row)
    return rows


#: Factors of `sldo_grid`.
GRID_ALPHA = (0.03, 0.4)
GRID_FILTER = ((50.0, 0.7), (50.0, 5.0), (20.0, 2.0))
GRID_REALIZATION = ((0.0, False), (1e-3, False), (1e-3, True))


def _sldo_numbers(r, ref, study, d):
    """FLC-SLDO's headline numbers from its response and FLC-BNDO's."""
    T = r.time
    t1, t2 = study.switches
    on2 = (T >= t1 - 1e-12) & (T <= t2 + 1e-12)
    late = T >= study.late[0] - 1e-12
    y = r.outputs
    peak_step, peak_ref = m.peak(y["x1"][on2]), m.peak(ref.outputs["x1"][on2])
    late_s, late_ref = m.peak(y["x1"][late]), m.peak(ref.outputs["x1"][late])
    on3 = T >= t2 - 1e-12
    tau = y["tau_c"] - y["tau_n"]
    return {"peak_x1_step": peak_step, "peak_x1_step_bndo": peak_ref,
            "peak_step_ratio": peak_step / peak_ref,
            "max_x1_late": late_s, "max_x1_late_bndo": late_ref,
            "late_ratio": late_s / late_ref,
            "x1_at_t2": float(y["x1"][np.argmin(abs(T - t2))]),
            "guard_time": float(y["guard_time"][-1]),
            "tau_n_min": float(y["tau_n"].min()),
            "tau_n_max": float(y["tau_n"].max()),
            "tau_n_share_late": m.rms(y["tau_n"][on3]) / m.rms(tau[on3]),
            "q_min": float(y["q"].min()), "q_max": float(y["q"].max()),
            "mse_dhat": m.mse(y["dhat"], d)}


def sldo_grid(study, progress=None):
    """FLC-SLDO against FLC-BNDO over alpha, (wf, zeta) and realization.

    Every combination of `GRID_ALPHA`, `GRID_FILTER` and `GRID_REALIZATION`;
    the other parameters are the study's.  Each row carries the command
    whose REPORT.md headline gives the same numbers.
    """
    progress = progress or _null_progress()
    rows = []
    for dt, sampled in GRID_REALIZATION:
        s = replace(study, dt=dt, sampled=sampled,
                    controllers=("flc-bndo", "flc-sldo"))
        T, d = scenario(s)
        bl = s.loop("flc-bndo")
        ref = simulate(bl, T, d, s.x0(bl))
        loop = s.loop("flc-sldo")
        for alpha in GRID_ALPHA:
            for wf, zeta in GRID_FILTER:
                p = {"alpha": alpha, "wf": wf, "zeta": zeta}
                try:
                    r = simulate(loop, T, d, s.x0(loop), params=p)
                    nums = _sldo_numbers(r, ref, s, d)
                except FloatingPointError:
                    nums = {}
                given = {k: v for k, v in (study.params | p).items()
                         if v != PAPER_PARAMETERS[k]}
                cmd = s.command(params=given)
                rows.append({"realization": s.realization(), "alpha": alpha,
                             "wf": wf, "zeta": zeta,
                             "diverged": int(not nums)} | nums |
                            {"command": cmd})
                progress.advance(1, "FLC-SLDO grid")
    return rows


def bandwidth_study(study, progress=None):
    """The differentiator's bandwidth wf against the noise level.

    Type-2 FLC-SLDO, zeta as in the study, wf over ``study.bandwidths``;
    per SNR the noise of each seed, scaled as for Table 1 from that wf's own
    noise-free run.  Rows: wf, SNR (``inf`` for noise-free), mean MSE of
    dhat and its interval, mean late max |x1|, diverged runs.
    """
    progress = progress or _null_progress()
    T, d = scenario(study)
    loop = study.loop("flc-sldo", noise=True)
    n = study.study_seeds
    rows = []
    for wf in study.bandwidths:
        p = {"wf": wf}
        try:
            power, mse0, r0 = _noise_free(loop, study, T, d, **p)
            late0 = m.peak(r0.outputs["x1"][T >= study.late[0] - 1e-12])
            rows.append({"wf": wf, "snr_db": math.inf, "runs": 1,
                         "mse_mean": mse0, "mse_ci_low": mse0,
                         "mse_ci_high": mse0, "max_x1_late_mean": late0,
                         "diverged": 0})
        except FloatingPointError:
            rows.append({"wf": wf, "snr_db": math.inf, "runs": 1,
                         "diverged": 1})
            progress.advance(1 + len(study.snr) * n, "bandwidth")
            continue
        progress.advance(1, "bandwidth")
        for snr in study.snr:
            res = _monte_carlo(loop, study, T, d, power, snr, n, progress,
                               "bandwidth", params=p)
            ok = [r for r in res if r is not None]
            mean, lo, hi = _interval([r[0] for r in ok])
            rows.append({"wf": wf, "snr_db": snr, "runs": len(res),
                         "mse_mean": mean, "mse_ci_low": lo,
                         "mse_ci_high": hi,
                         "max_x1_late_mean": float(np.mean([r[1] for r in ok]))
                         if ok else None,
                         "diverged": len(res) - len(ok)})
    return rows


# ----------------------------------------------------------------- metrics


#: Columns of the metrics table, with their meaning (written as notes).
METRIC_NOTES = {
    "overshoot_pct": "segment 1: % of x1(0) by which x1 passes 0; segments "
                     "2-3: the excursion opposite to the peak, % of the peak",
    "rise_time_s": "segment 1: 10-90 % of the move from x1(0) to 0; "
                   "segments 2-3: time from the segment's start to the peak",
    "settling_time_s": "last time |x1| > 2 % of the reference amplitude "
                       "(x1(0), or the segment's peak |x1|), from the "
                       "segment's start; the segment's length = does not "
                       "settle",
    "peak_abs_x1": "max |x1| in the segment",
    "iae_x1": "integral of |x1| over the segment",
    "ise_x1": "integral of x1^2 over the segment",
    "peak_abs_u": "max |u| in the segment",
    "rms_est_error": "observers only: RMS of dhat - d over the segment "
                     "(without its end sample, where d jumps)",
    "x1_end": "x1 at the segment's end",
}


def segment_metrics(responses, study):
    """The metrics table: one row per controller and segment.

    Final value 0 (regulation) everywhere; segment 1 read as a step from
    x1(0), segments 2 and 3 as disturbances being rejected (`METRIC_NOTES`).
    """
    T, d = scenario(study)
    rows = []
    for kind, r in responses.items():
        for k, (a, b) in enumerate(study.segments):
            on = (T >= a - 1e-12) & (T <= b + 1e-12)
            # d jumps at b: its estimate is judged on [a, b) (all of the
            # last segment)
            est = on & ((T < b - 1e-12) | (k == 2))
            t, x1, u = T[on], r.outputs["x1"][on], r.outputs["u"][on]
            how = "step" if k == 0 else "return"
            row = {"controller": _LABEL[kind], "segment": f"{a:g}-{b:g} s",
                   "overshoot_pct": m.overshoot(t, x1, 0.0, response=how),
                   "rise_time_s": m.rise_time(t, x1, 0.0, response=how),
                   "settling_time_s": m.settling_time(t, x1, 0.0,
                                                      response=how),
                   "peak_abs_x1": m.peak(x1), "iae_x1": m.iae(t, x1),
                   "ise_x1": m.ise(t, x1), "peak_abs_u": m.peak(u),
                   "rms_est_error": m.rms(r.outputs["dhat"][est], d[est])
                   if "dhat" in r.output_labels else None,
                   "x1_end": float(x1[-1])}
            rows.append(row)
    return rows


def _row(rows, controller, segment):
    for r in rows:
        if r["controller"] == _LABEL[controller] and \
                r["segment"] == segment:
            return r
    return None


# ------------------------------------------------------------------ claims


def claims(study, responses, metric_rows, table1, grid):
    """Each claim of the paper (NOTES, "Claims to reproduce") beside ours.

    Returns
    -------
    list of dict
        ``claim``, ``evidence`` (the paper's), ``measured`` (ours, with the
        criterion) and ``holds`` ("yes", "no", or "n/a" where a needed
        controller was not run).
    """
    T, d = scenario(study)
    segs = [f"{a:g}-{b:g} s" for a, b in study.segments]
    t1, t2 = study.switches
    out = []

    def add(claim, evidence, measured, holds):
        out.append({"claim": claim, "evidence": evidence,
                    "measured": measured,
                    "holds": "n/a" if holds is None else
                    ("yes" if holds else "no")})

    have = set(responses)
    R = {k: _row(metric_rows, k, s) for k in have for s in segs[:1]}
    S2 = {k: _row(metric_rows, k, segs[1]) for k in have}
    on1 = T <= t1 + 1e-12
    late = T >= study.late[0] - 1e-12
    x1 = {k: r.outputs["x1"] for k, r in responses.items()}
    ess = study.value("k2") * STEP / study.value("k1")

    if "flc" in have:
        e = S2["flc"]["x1_end"]
        add("FLC keeps a steady-state error k2 d / k1 under a mismatched step",
            "Remark 1, eq (3); Fig. (a)",
            f"x1({t2:g} s) = {e:.4f}, k2 d / k1 = {ess:.4f} "
            f"(criterion: within 2 %)", abs(e - ess) < 0.02 * ess)
    if {"flc", "flc-i"} <= have:
        e = S2["flc-i"]["x1_end"]
        add("FLC-I removes the step's steady-state error",
            "Remark 2, eq (5); Fig. (a)",
            f"|x1({t2:g} s)| = {abs(e):.2e} (criterion: < 2 % of "
            f"k2 d / k1 = {0.02 * ess:.3f})", abs(e) < 0.02 * ess)
        a, b = R["flc-i"], R["flc"]
        for key, what in (("overshoot_pct", "overshoot (%)"),
                          ("rise_time_s", "rise time (s)"),
                          ("settling_time_s", "2 % settling time (s)")):
            add(f"FLC-I's nominal response has a larger {what.split(' (')[0]}"
                f" than FLC's",
                "Remark 2; Section 4 text; Fig. (a)",
                f"{segs[0]}: FLC-I {a[key]:.3g} vs FLC {b[key]:.3g} {what}",
                a[key] > b[key])
    for kind, remark in (("flc-bndo", "Remark 3"), ("flc-sldo", "Remark 5")):
        if {"flc", kind} <= have:
            dev = m.peak(x1[kind][on1] - x1["flc"][on1])
            add(f"{_LABEL[kind]} keeps FLC's nominal response",
                f"{remark}; Fig. (a)",
                f"max |x1 - x1_FLC| over {segs[0]} = {dev:.2e} "
                f"(criterion: < 1e-3)", dev < 1e-3)
    if "flc-bndo" in have:
        e = S2["flc-bndo"]["x1_end"]
        add("FLC-BNDO removes the step's steady-state error",
            "Remark 3, eqs (13)-(15); Fig. (a)",
            f"|x1({t2:g} s)| = {abs(e):.2e} (criterion: < {0.02 * ess:.3f})",
            abs(e) < 0.02 * ess)
        lm = m.peak(x1["flc-bndo"][late])
        add("FLC-BNDO does not reject the time-varying disturbance",
            "Remark 4; Fig. (a)",
            f"max |x1| over {study.late[0]:g}-{study.late[1]:g} s = "
            f"{lm:.4f} (criterion: > 0.01)", lm > 0.01)
    if "flc-sldo" in have:
        e = S2["flc-sldo"]["x1_end"]
        add("FLC-SLDO removes the step's steady-state error",
            "Remark 5; Fig. (a)",
            f"|x1({t2:g} s)| = {abs(e):.2e} (criterion: < {0.02 * ess:.3f})",
            abs(e) < 0.02 * ess)
    if {"flc-sldo", "flc-i", "flc-bndo"} <= have:
        a = S2["flc-sldo"]
        for key, what in (("peak_abs_x1", "overshoot (peak |x1|)"),
                          ("rise_time_s", "rise time (time to peak, s)"),
                          ("settling_time_s", "2 % settling time (s)")):
            others = {k: S2[k][key] for k in ("flc-i", "flc-bndo")}
            add(f"Under the step FLC-SLDO has less {what.split(' (')[0]} "
                f"than FLC-I and FLC-BNDO",
                "Section 4 text, Conclusion; Fig. (a)",
                f"{segs[1]}, {what}: FLC-SLDO {a[key]:.3g}, FLC-I "
                f"{others['flc-i']:.3g}, FLC-BNDO {others['flc-bndo']:.3g}",
                all(a[key] < v for v in others.values()))
    if {"flc-sldo", "flc-bndo"} <= have:
        err = {k: responses[k].outputs["dhat"] - d for k in
               ("flc-bndo", "flc-sldo")}
        on2 = (T >= t1 - 1e-12) & (T < t2 - 1e-12)
        ts = {k: m.settling_time(T[on2], e[on2], 0.0, response="step")
              for k, e in err.items()}
        add("The SLDO reaches the step's value faster than the BNDO",
            "Section 4 text; Fig. (d)",
            f"time for |dhat - d| to stay below 2 % of the step: SLDO "
            f"{ts['flc-sldo']:.2f} s, BNDO {ts['flc-bndo']:.2f} s",
            ts["flc-sldo"] < ts["flc-bndo"])
    if "flc-sldo" in have:
        lm = {k: m.peak(v[late]) for k, v in x1.items()}
        others = ", ".join(f"{_LABEL[k]} {v:.4f}" for k, v in lm.items()
                           if k != "flc-sldo")
        add("Only FLC-SLDO rejects the time-varying disturbance",
            "Section 4 text, Remark 5; Fig. (a), phase portrait (c)",
            f"max |x1| over {study.late[0]:g}-{study.late[1]:g} s: FLC-SLDO "
            f"{lm['flc-sldo']:.4f}; {others} (criterion: the smallest, by a "
            f"factor > 5)",
            all(5 * lm["flc-sldo"] < v for k, v in lm.items()
                if k != "flc-sldo") if len(lm) > 1 else None)
        y = responses["flc-sldo"].outputs
        on3 = T >= t1 - 1e-12
        tc, tn = m.rms(y["tau_c"][on3]), m.rms(y["tau_n"][on3])
        add("tau_c goes to zero while the T2NFS takes over the estimation "
            "signal",
            "Section 4 text; Fig. (e)",
            f"from {t1:g} s: RMS tau_c = {tc:.3g}, RMS tau_n = {tn:.3g}; "
            f"|tau_n| <= {np.abs(y['tau_n']).max():.3g} "
            f"(criterion: RMS tau_n > RMS tau_c)", tn > tc)
        q = y["q"]
        at_bound = float(np.mean((q <= 1e-6) | (q >= 1 - 1e-6)))
        moving = float(np.mean(np.abs(np.diff(q)) > 1e-9))
        add("q adapts throughout the run",
            "Section 4 text; Fig. (f)",
            f"q changes in {100 * moving:.1f} % of the steps, is in "
            f"[{q.min():.3f}, {q.max():.3f}], at a bound (0 or 1) "
            f"{100 * at_bound:.0f} % of the run; learner guards acting "
            f"{y['guard_time'][-1]:.1f} s of {study.t_end:g} s (criterion: "
            f"q changes in > 50 % of the steps)", moving > 0.5)
    for row in table1:
        snr = row["snr_db"]
        a, b = row["type1_mse_mean"], row["type2_mse_mean"]
        lo, hi = row["improvement_ci_low"], row["improvement_ci_high"]
        paper = PAPER_TABLE1.get(float(snr))
        pe = (f"Table 1: {paper[0]} vs {paper[1]} ({paper[2]} %)" if paper
              else "Table 1 (not at this SNR)")
        same = paper is not None and paper[2] == 0
        claim = (f"At {snr:g} dB SNR the two learners' MSEs are equal" if same
                 else f"At {snr:g} dB SNR the type-2 learner's MSE is "
                      f"smaller than type-1's")
        crit = ("|improvement| < 1 %" if same else
                "interval > 0 and improvement >= 1 %")
        ok = (abs(row["improvement_pct"]) < 1 if same else
              bool(lo > 0 and row["improvement_pct"] >= 1))
        add(claim, pe,
            f"type-1 {a:.4g}, type-2 {b:.4g}; improvement "
            f"{row['improvement_pct']:.3g} % (95 % interval {lo:.3g} to "
            f"{hi:.3g} %, {row['seeds']} seeds; criterion: {crit})",
            ok if np.isfinite(lo) else False)
        if paper:
            add(f"Table 1's MSE at {snr:g} dB (type-2)",
                f"Table 1: {paper[1]}",
                f"{b:.4g} (criterion: within a factor 2 of the paper's)",
                0.5 < b / paper[1] < 2)
    base = [g for g in grid if g["realization"] == grid[0]["realization"]
            and (g["wf"], g["zeta"]) == GRID_FILTER[0] and not g["diverged"]]
    if len(base) == 2:
        lo_a, hi_a = base
        add("Theorem 2: stability of the SLDO needs alpha > d''* "
            "(0.375 for the multi-sine); the paper uses alpha = 0.03",
            "Theorem 2, eq (52); Section 4 (NOTES item 8)",
            f"max |x1| over {study.late[0]:g}-{study.late[1]:g} s: "
            f"{lo_a['max_x1_late']:.4f} at alpha = {lo_a['alpha']:g}, "
            f"{hi_a['max_x1_late']:.4f} at alpha = {hi_a['alpha']:g} "
            f"(criterion: above the bound does better)",
            hi_a["max_x1_late"] < lo_a["max_x1_late"])
    return out


# ----------------------------------------------------------------- writing


def _cell(v, digits):
    if v is None:
        return ""
    if isinstance(v, (bool, np.bool_)):
        return str(int(v))
    if isinstance(v, (int, np.integer)):
        return str(v)
    if isinstance(v, (float, np.floating)):
        return "inf" if v == math.inf else f"{v:.{digits}g}"
    return str(v)


def write_csv(path, rows):
    """Rows (dicts with the same keys) as CSV; None as an empty cell."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(list(rows[0]))
        for r in rows:
            w.writerow([_cell(v, 8) for v in r.values()])


def markdown_table(rows, columns=None):
    """Rows as a Markdown table (4 significant digits, "–" for None, "|" in
    a cell escaped)."""
    columns = columns or list(rows[0])
    lines = ["| " + " | ".join(columns) + " |",
             "| " + " | ".join("---" for _ in columns) + " |"]
    for r in rows:
        lines.append("| " + " | ".join(
            (_cell(r.get(c), 4) or "–").replace("|", "\\|")
            for c in columns) + " |")
    return "\n".join(lines) + "\n"


def _figures(folder, study, responses):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    T, d = scenario(study)
    k = max(1, int(round(0.01 / study.step)))       # plot every 10 ms
    t = T[::k]
    written = []

    def save(name, ax, ylabel):
        ax.set_xlabel("time [s]" if ylabel != "dx1/dt" else "x1")
        ax.set_ylabel(ylabel)
        ax.grid(True, lw=0.5)
        if ylabel != "dx1/dt":
            for ts in study.switches:
                ax.axvline(ts, color="0.6", lw=0.8)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="best")
        ax.set_title(FIGURES[name], fontsize=10)
        ax.figure.tight_layout()
        ax.figure.savefig(folder / name, dpi=100)
        plt.close(ax.figure)
        written.append(name)

    def new():
        return plt.subplots(figsize=(6.4, 3.4))[1]

    for name, sig in (("fig_a_x1.png", "x1"), ("fig_b_x2.png", "x2"),
                      ("fig_c_control.png", "u")):
        ax = new()
        for kind, r in responses.items():
            ax.plot(t, r.outputs[sig][::k], lw=1, label=_LABEL[kind])
        save(name, ax, sig)
    obs = [kind for kind in ("flc-bndo", "flc-sldo") if kind in responses]
    if obs:
        ax = new()
        ax.plot(t, d[::k], "k", lw=2, label="d")
        for kind in obs:
            ax.plot(t, responses[kind].outputs["dhat"][::k], lw=1,
                    label=f"dhat, {kind[4:].upper()} ({_LABEL[kind]})")
        save("fig_d_disturbance.png", ax, "disturbance")
    if "flc-sldo" in responses:
        y = responses["flc-sldo"].outputs
        ax = new()
        ax.plot(t, y["tau_c"][::k], lw=1, label="tau_c (17)")
        ax.plot(t, y["tau_n"][::k], lw=1, label="tau_n (24)")
        save("fig_e_estimation.png", ax, "estimation signals")
        ax = new()
        ax.plot(t, y["q"][::k], lw=1)
        save("fig_f_q.png", ax, "q")
    for name, (a, b) in zip(("fig_phase_a.png", "fig_phase_b.png",
                             "fig_phase_c.png"), study.segments):
        on = (T >= a - 1e-12) & (T <= b + 1e-12)
        ax = plt.subplots(figsize=(4.2, 3.8))[1]
        for kind, r in responses.items():
            x1, x2 = r.outputs["x1"][on], r.outputs["x2"][on]
            ax.plot(x1[::k], (x2 + d[on])[::k], lw=1, label=_LABEL[kind])
        ax.plot(0, 0, "k+", ms=10)
        save(name, ax, "dx1/dt")
        ax = None
    return written


def _rename(rows, names):
    return [{names.get(k, k): v for k, v in r.items()} for r in rows]


def _table1_md(rows):
    cols = ["SNR (dB)", "type-1 MSE (95 % CI)", "type-2 MSE (95 % CI)",
            "diverged (t1/t2)", "ours: improvement % (95 % CI)",
            "paper type-1", "paper type-2", "paper: improvement %"]
    out = []
    for r in rows:
        def ci(tag):
            return (f"{r[tag + '_mse_mean']:.4g} "
                    f"({r[tag + '_mse_ci_low']:.4g} to "
                    f"{r[tag + '_mse_ci_high']:.4g})")
        out.append({cols[0]: r["snr_db"], cols[1]: ci("type1"),
                    cols[2]: ci("type2"),
                    cols[3]: f"{r['type1_diverged']}/{r['type2_diverged']} "
                             f"of {r['seeds']}",
                    cols[4]: f"{r['improvement_pct']:.3g} "
                             f"({r['improvement_ci_low']:.3g} to "
                             f"{r['improvement_ci_high']:.3g})",
                    cols[5]: r["paper_type1"], cols[6]: r["paper_type2"],
                    cols[7]: r["paper_improvement_pct"]})
    return markdown_table(out, cols)


_GRID_COLUMNS = ["realization", "alpha", "wf", "zeta", "peak_x1_step",
                 "peak_step_ratio", "max_x1_late", "late_ratio", "x1_at_t2",
                 "guard_time", "tau_n_min", "tau_n_max", "tau_n_share_late",
                 "q_min", "q_max", "mse_dhat", "diverged"]


def _headline(rows, study):
    """The grid row of the study's own settings, if it is on the grid."""
    for r in rows:
        if r["command"] == study.command():
            return r
    return None


def _settings_md(study):
    lines = [f"- realization: {study.realization()}",
             f"- horizon {study.t_end:g} s, step {study.step:g} s, "
             f"segments " + ", ".join(f"{a:g}-{b:g} s"
                                      for a, b in study.segments),
             f"- Table 1: {study.seeds} seeds per learner and SNR, SNR "
             + ", ".join(f"{v:g}" for v in study.snr) + " dB, base seed "
             f"{study.seed}",
             "- parameters: " + ", ".join(
                 f"{k} = {_fmt_value(study.value(k))}"
                 for k in PAPER_PARAMETERS)
             + (" (overridden: " + ", ".join(sorted(study.params)) + ")"
                if study.params else " (the paper's; wf, zeta, innovation "
                                     "and the learner's guards are this "
                                     "project's choices, NOTES items 1-6)")]
    return "\n".join(lines)


def _report(study, claim_rows, metric_rows, table1, grid, band, figures):
    head = _headline(grid, study)
    g = head if head and not head["diverged"] else None
    t1, t2 = study.switches
    la, lb = study.late
    held = sum(c["holds"] == "yes" for c in claim_rows)
    text = [
        "# Reproduction of Kayacan & Fossen (2019)", "",
        f"Made by `{study.command()} --out <folder>`"
        + (" with `--quick`" if study.t_end != 60.0 else "") + ".", "",
        _settings_md(study), "",
        "## Claims", "",
        f"{held} of {len(claim_rows)} claims hold in this realization.  "
        "A claim that does not hold is not tuned away: the numbers say by "
        "how much, and the sections below say why.", "",
        markdown_table(claim_rows, ["claim", "evidence", "measured",
                                    "holds"]),
        "## Why the SLDO's settling under the step is long", "",
        "The SLDO's estimation error obeys eq (43), whose slow pole is "
        "-l1 / (1 + eta l1) = "
        f"{-study.value('l')[0] / (1 + study.value('eta') * study.value('l')[0]):.3f}"
        " rad/s (time constant "
        f"{(1 + study.value('eta') * study.value('l')[0]) / study.value('l')[0]:.1f}"
        " s): the error after the step is small (the peak of |x1| is small) "
        "but decays slowly, so the 2 % settling time of x1, measured against "
        "its own small peak, is long.  Remark 5's \"less settling time\" "
        "does not follow from (43).", "",
        "## FLC-SLDO's numbers (issue 3)", "",
        f"Peak |x1| in {t1:g}-{t2:g} s (the step) and max |x1| in "
        f"{la:g}-{lb:g} s, each with its ratio to FLC-BNDO's in the same "
        f"realization; x1 at {t2:g} s; guard_time = how long any guard of "
        "the learner acted (s); tau_n's and q's range over the run; "
        "tau_n_share_late = RMS tau_n / RMS tau over the multi-sine; "
        "mse_dhat = MSE of dhat over the run, noise-free.  alpha = 0.4 is "
        "above Theorem 2's bound d''* = 0.375 (NOTES item 8).  Every row is "
        "the headline of the command beside it (the row of this run's own "
        "settings is marked).", "",
    ]
    marked = [r | {"realization": r["realization"] + (
        " **(this run)**" if r is head else "")} for r in grid]
    text += [markdown_table(marked, _GRID_COLUMNS), "",
             "Commands:", ""]
    text += [f"{i + 1}. `{r['command']} --out <folder>`"
             for i, r in enumerate(grid)]
    text += [
        "", "## Table 1", "",
        "MSE of the SLDO's dhat against d over the run, under white "
        "Gaussian noise on the measured x1, x2 (NOTES item 10; sigma from "
        "each learner's own noise-free run).  Mean over the seeds and its "
        "95 % Student-t interval; diverged runs are counted, not averaged.  "
        "The improvement is 100 (MSE1 - MSE2) / MSE1, its interval from the "
        "paired differences (the same noise for both learners).  The "
        "paper's 3.76 % at 40 dB does not follow from its own table: "
        "(0.0133 - 0.0129) / 0.0133 = 3.01 %.", "",
        _table1_md(table1),
        "Noise-free MSE (the floor the noise adds to): type-1 "
        f"{table1[0]['type1_mse_noise_free']:.4g}, type-2 "
        f"{table1[0]['type2_mse_noise_free']:.4g}.", "",
        "Why ours differ from the paper's: (i) the two learners give the "
        "same MSE to a fraction of a percent because the learner's output "
        "is small (|tau_n| <= "
        f"{max(abs(g['tau_n_min']), g['tau_n_max']) if g else math.nan:.3g}"
        " at this alpha, RMS tau_n / RMS tau = "
        f"{g['tau_n_share_late'] if g else math.nan:.3g} over the "
        "multi-sine, table above): the conventional law (17) carries the "
        "estimate, whatever the learner; (ii) the MSE grows as the noise "
        "power, about x100 for 20 dB less SNR, because the SLDO "
        "differentiates the BNDO's estimate twice (eta xi2): the noise's "
        "share of the MSE scales with the derivative filter's bandwidth, "
        "see the next section.  The paper names no differentiator (NOTES "
        "item 2), so its numbers cannot be matched without choosing one "
        "to fit them, which this report does not do.", "",
        "## Derivative bandwidth against noise", "",
        "Type-2 FLC-SLDO, zeta = " + f"{study.value('zeta'):g}"
        + f", {study.study_seeds} seeds a cell (SNR inf = noise-free).  "
        "A wider differentiator follows dhat_BN's derivatives better "
        "without noise and passes more noise with it.", "",
        markdown_table(band, ["wf", "snr_db", "runs", "mse_mean",
                              "mse_ci_low", "mse_ci_high",
                              "max_x1_late_mean", "diverged"]),
        "## Metrics", "",
        "Per controller and segment; see metrics.md for the definitions.  "
        "Final value 0 in every segment (a regulation problem).", "",
        markdown_table(metric_rows),
        "## Figures", "",
    ]
    text += [f"- `{f}`: {FIGURES[f]}" for f in figures]
    return "\n".join(text) + "\n"


def _metrics_md(rows):
    notes = "\n".join(f"- `{k}`: {v}" for k, v in METRIC_NOTES.items())
    return ("# Metrics of x1 per controller and segment\n\n"
            "Final value 0 for every controller and segment: the problem is "
            "regulation to the equilibrium x1 = 0.  FLC under the step goes "
            "to k2 d / k1 instead; its settling time equal to the segment's "
            "length says it does not settle to 0.\n\n" + notes + "\n\n"
            + markdown_table(rows))


def _budget(study):
    n = len(study.controllers) + 2 + 2 * len(study.snr) * study.seeds
    n += len(GRID_REALIZATION) * len(GRID_ALPHA) * len(GRID_FILTER)
    n += len(study.bandwidths) * (1 + len(study.snr) * study.study_seeds)
    return n


def reproduce(out, study=None, progress=None):
    """Run the whole study and write its files into the folder ``out``.

    Everything is written into a temporary folder beside ``out``, moved
    into place at the end, so a failed run leaves no half-written folder.
    An existing ``out`` is replaced only if it holds a previous
    reproduction (a REPORT.md) or is empty.

    Parameters
    ----------
    out : path-like
    study : Study, optional
        The paper's by default.
    progress : bool, optional
        Draw a progress line on stderr (default: when it is a terminal).

    Returns
    -------
    dict
        ``files`` (names written), ``claims``, ``table1``, ``metrics``,
        ``grid``, ``bandwidth`` (the rows) and ``seconds`` (wall time).
    """
    start = time.time()
    study = study or Study()
    out = Path(out)
    if out.exists() and (not out.is_dir() or (
            any(out.iterdir()) and not (out / "REPORT.md").exists())):
        raise FileExistsError(f"out: {out} exists and is not a previous "
                              f"reproduction (no REPORT.md); choose another")
    bar = Progress(_budget(study), enabled=progress)
    responses = run_controllers(study, bar)
    rows = segment_metrics(responses, study)
    table1 = noise_study(study, bar)
    grid = sldo_grid(study, bar)
    band = bandwidth_study(study, bar)
    claim_rows = claims(study, responses, rows, table1, grid)
    bar.close()

    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        figures = _figures(tmp, study, responses)
        write_csv(tmp / "metrics.csv", rows)
        (tmp / "metrics.md").write_text(_metrics_md(rows))
        write_csv(tmp / "table1.csv", table1)
        (tmp / "table1.md").write_text("# Table 1: MSE of the SLDO's "
                                       "disturbance estimate\n\n"
                                       + _table1_md(table1))
        write_csv(tmp / "sldo_grid.csv", grid)
        (tmp / "sldo_grid.md").write_text(
            "# FLC-SLDO's numbers over alpha, (wf, zeta) and realization\n\n"
            + markdown_table(grid, _GRID_COLUMNS + ["command"]))
        write_csv(tmp / "bandwidth_noise.csv", band)
        (tmp / "bandwidth_noise.md").write_text(
            "# Differentiator bandwidth against noise\n\n"
            + markdown_table(band))
        (tmp / "REPORT.md").write_text(_report(study, claim_rows, rows,
                                               table1, grid, band, figures))
        if out.exists():
            old = out.with_name(f".{out.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            out.rename(old)
            tmp.rename(out)
            shutil.rmtree(old)
        else:
            tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return {"files": figures + OUTPUT_FILES, "claims": claim_rows,
            "table1": table1, "metrics": rows, "grid": grid,
            "bandwidth": band, "seconds": time.time() - start}
