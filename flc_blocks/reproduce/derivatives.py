"""The SLDO's derivative realizations against measurement noise.

For each realization of the SLDO's xi1, xi2 and a small grid of its tuning:

* the linear filter, `flc_blocks.differentiator` (wf = 10, 20, 50 rad/s,
  zeta = 0.7): the baseline, whose retuning moves along a curve;
* Levant's robust exact differentiator,
  `flc_blocks.derivatives.levant_differentiator` (its Lipschitz constant L);
* the higher-order disturbance observer as the SLDO's front end,
  `flc_blocks.derivatives.hodo` (its bandwidth wo),

`derivative_study` measures, on the paper's scenario (Section 4) with the
type-2 learner, the noise-free tracking (late max |x1| over the late window
`Study.late`, 45-60 s, peak |x1| over the step's segment [t1, t2), the
noise-free MSE of dhat, its "floor") and Table 1's MSE of dhat at `SNR`
for the type-1 and type-2 learners, with the package's Monte Carlo
(`monte_carlo`: the noise of docs/deviations.md, 'Measurement noise', seed
i the same standard normal sequence for every realization, tuning, learner
and SNR), ``study.study_seeds`` seeds a cell; 95 % Student-t intervals; the
paired improvement of type 2 over type 1; diverged runs counted, never
averaged (docs/deviations.md, 'Derivatives of the BNDO's estimate').

The rule by which a new realization counts: at its noise-free floor,
interpolated on the linear filter's curve (floor against MSE, in log-log),
its 20 dB and 40 dB MSEs are at least 3x lower than the filter's and its
late max |x1| is within 1.2x of the filter's; it must not diverge at any
SNR of ``divergence_snr`` (0 and 120 dB).  `choose_default` names the
realization to make the default: one that counts and whose step peak of
|x1| is also within 1.2x of the filter's at its floor; among those, the one
with the lowest 20 dB MSE; the filter if there is none.  By this rule the
toolbox's default is the observer, wo = 50 (`flc_blocks.sldo`); the
markdown says whether the two agree.

`markdown` and `figure` turn the rows into derivatives.md and
fig_derivatives.png.  `sldo_loop` builds FLC-SLDO with any realization
through `flc_blocks.closed_loop`.

What changed on moving into `flc_blocks.reproduce`: the runs are the
package's (`noise_free`, `monte_carlo`; they already were, through private
names that are gone); the step's peak of |x1| is taken over the half-open
segment [t1, t2) of `segment_mask` (the standalone study closed it at t2);
the cells run ``study.study_seeds`` seeds (the standalone study ran
``study.seeds``, 20 in its published run); the paired improvement columns
are new.
"""

import math

import numpy as np

from .. import metrics as m
from ..derivatives import hodo, levant_differentiator
from ..loops import closed_loop
from ..model import paper_model
from .figures import legend_outside, subtitle
from .progress import null_progress
from .report import claim_row, markdown_table
from .segments import segment_mask
from .simulation import (interval, monte_carlo, noise_free,
                         paired_improvement, scenario)

__all__ = ["sldo_loop", "REALIZATIONS", "derivative_study",
           "choose_default", "derivative_markdown", "markdown", "figure",
           "runs", "FILTER_CURVE", "SNR", "DIVERGENCE_SNR", "NAME", "TITLE",
           "CLAIMS", "beats_the_filter", "table1_by_realization"]

NAME = "derivatives"
TITLE = "The SLDO's derivative realizations against noise"

#: The SNRs of the MSE table (dB), and those at which runs are only
#: counted for divergence (one seed each).
SNR = (20.0, 40.0)
DIVERGENCE_SNR = (0.0, 120.0)

#: The grid: realization -> (tuning parameter, values).
REALIZATIONS = {"filter": ("wf", (10.0, 20.0, 50.0)),
                "levant": ("L", (3.0, 30.0, 300.0)),
                "hodo": ("wo", (10.0, 20.0, 50.0))}

#: The linear filter's points that make the baseline curve.
FILTER_CURVE = (10.0, 20.0, 50.0)


def sldo_loop(kind="hodo", value=50.0, *, noise=False, dt=0,
              sampled=False, type2=True, zeta=0.7, h=0.01, tau_lag=None):
    """FLC-SLDO with the derivative realization ``kind`` tuned to ``value``.

    ``closed_loop("flc-sldo", derivative=...)`` with the paper's gains and
    learner, named ``flc-sldo-<kind>``, so every tool that takes that loop
    takes this one.

    Parameters
    ----------
    kind : {"filter", "levant", "hodo"}
        The linear filter (value = wf), Levant's differentiator (value =
        L), or the higher-order observer in front (value = wo).
    value : float
        The realization's tuning parameter.
    noise, dt, sampled : optional
        As for `flc_blocks.closed_loop`.
    type2 : bool
        The learner's structure.
    zeta : float
        The filter's damping.
    h : float
        Levant's boundary-layer step (`levant_differentiator`).
    tau_lag : float, optional
        The observer's rate lag (`hodo`; 0.01 s by default).

    Returns
    -------
    control.InterconnectedSystem
        The loop (for ``dt > 0`` without ``sampled``, its discretization).

    Examples
    --------
    >>> loop = sldo_loop("hodo", 5.0)
    >>> loop.output_labels[:4]
    ['x1', 'x2', 'u', 'dhat']
    """
    if kind not in REALIZATIONS:
        raise ValueError(f"kind: must be one of {sorted(REALIZATIONS)}, got "
                         f"{kind!r}")
    if kind == "filter":
        how = {"derivative": "filter", "wf": value, "zeta": zeta}
    elif kind == "levant":
        how = {"derivative": levant_differentiator(value, h=h)}
    elif tau_lag is None:
        how = {"derivative": "hodo", "wo": value}
    else:
        how = {"front": hodo(paper_model(), value, tau_lag=tau_lag)}
    return closed_loop("flc-sldo", noise=noise, dt=dt, sampled=sampled,
                       type2=type2, name=f"flc-sldo-{kind}", **how)


def _tracking(r, study, d):
    T, x1 = r.time, r.outputs["x1"]
    t1, t2 = study.switches
    on2 = segment_mask(T, t1, t2)
    late = segment_mask(T, *study.late, last=True)
    return {"max_x1_late": m.peak(x1[late]), "peak_x1_step": m.peak(x1[on2]),
            "mse_floor": m.mse(r.outputs["dhat"], d)}


def runs(study, realizations=None, snr=SNR, divergence_snr=DIVERGENCE_SNR,
         divergence_seeds=1):
    """Simulation runs `derivative_study` makes (none diverging).

    Parameters
    ----------
    study : Study
        The reproduction's settings.
    realizations, snr, divergence_snr, divergence_seeds : optional
        As for `derivative_study`.

    Returns
    -------
    int
        The number.

    Examples
    --------
    >>> from flc_blocks.reproduce import Study
    >>> runs(Study())                # 9 x (2 x (1 + 2 x 5) + 2 x 1)
    216
    """
    cells = sum(len(v) for _, v in (realizations or REALIZATIONS).values())
    return cells * (2 * (1 + len(snr) * study.study_seeds)
                    + len(divergence_snr) * divergence_seeds)


def derivative_study(study, progress=None, realizations=None, *, snr=SNR,
                     divergence_snr=DIVERGENCE_SNR, divergence_seeds=1):
    """Noise-free tracking and Table 1's MSE for each realization and tuning.

    Parameters
    ----------
    study : Study
        Horizon, realization (dt, sampled), ``study_seeds`` (runs a cell),
        ``input_hold`` and base seed.
    progress : Progress, optional
        Where to report runs and stages; silent by default.
    realizations : dict, optional
        kind -> (parameter name, values); `REALIZATIONS` by default.
    snr : tuple of float
        The SNRs of the MSE table (dB).
    divergence_snr : tuple of float
        Further SNRs at which runs are only counted for divergence.
    divergence_seeds : int
        Runs per SNR of that count.

    Returns
    -------
    list of dict
        One row per realization and tuning: ``kind``, ``parameter``,
        ``value``, the noise-free ``max_x1_late``, ``peak_x1_step``,
        ``mse_floor``; per SNR and learner ``mse_{snr}_{type}`` with
        ``_low``, ``_high`` (95 % interval) and ``_diverged``; per SNR the
        paired improvement of type 2 ``improvement_{snr}`` (%) with
        ``_low``, ``_high``; the divergence count ``diverged_total`` over
        all runs (the table's and ``divergence_snr``'s);
        ``diverged_noise_free`` (0 or 1); the comparison with the filter's
        curve (module notes).

    Examples
    --------
    Hundreds of 60 s runs at the default settings; on the quick study:

    >>> from flc_blocks.reproduce import Study
    >>> rows = derivative_study(Study.quick())   # doctest: +SKIP
    """
    realizations = REALIZATIONS if realizations is None else realizations
    progress = progress or null_progress()
    n = study.study_seeds
    T, d = scenario(study)
    rows = []
    for kind, (name, values) in realizations.items():
        for value in values:
            progress.stage(f"derivatives, {kind} {name} = {value:g}")
            row = {"kind": kind, "parameter": name, "value": value,
                   "diverged_noise_free": 0, "diverged_total": 0}
            per_seed = {}
            for type2, tag in ((True, "type2"), (False, "type1")):
                loop = sldo_loop(kind, value, noise=True, dt=study.dt,
                                 sampled=study.sampled, type2=type2)
                try:
                    power, mse0, r0 = noise_free(study, loop, T, d,
                                                 progress=progress)
                except FloatingPointError:
                    row["diverged_noise_free"] = 1
                    row["diverged_total"] += 1
                    break
                finally:
                    progress.advance(1)
                if type2:
                    row |= _tracking(r0, study, d)
                for s in snr:
                    res = monte_carlo(study, loop, T, d, power, s, n,
                                      progress)
                    per_seed[s, tag] = [None if r is None else r[0]
                                        for r in res]
                    ok = [r[0] for r in res if r is not None]
                    mean, lo, hi = interval(ok)
                    row |= {f"mse_{s:g}_{tag}": mean,
                            f"mse_{s:g}_{tag}_low": lo,
                            f"mse_{s:g}_{tag}_high": hi,
                            f"mse_{s:g}_{tag}_diverged": len(res) - len(ok)}
                    row["diverged_total"] += len(res) - len(ok)
                if type2:
                    for s in divergence_snr:
                        res = monte_carlo(study, loop, T, d, power, s,
                                          divergence_seeds, progress)
                        row["diverged_total"] += sum(r is None for r in res)
            for s in snr:
                if (s, "type1") in per_seed:
                    imp = paired_improvement(
                        per_seed[s, "type1"], per_seed[s, "type2"],
                        row[f"mse_{s:g}_type1"])
                    row |= dict(zip((f"improvement_{s:g}{x}" for x in (
                        "", "_low", "_high")), imp))
            rows.append(row)
    return _against_curve(rows, snr)


def _loglog(x, xs, ys):
    """Interpolate y(x) in log-log on the points (xs, ys), extrapolating
    linearly in log-log beyond the ends."""
    lx, ly = np.log(np.asarray(xs, float)), np.log(np.asarray(ys, float))
    order = np.argsort(lx)
    lx, ly = lx[order], ly[order]
    i = int(np.clip(np.searchsorted(lx, math.log(x)) - 1, 0, lx.size - 2))
    slope = (ly[i + 1] - ly[i]) / (lx[i + 1] - lx[i])
    return float(math.exp(ly[i] + slope * (math.log(x) - lx[i])))


def _against_curve(rows, snr):
    """Add to each row the filter's curve at its floor and whether it
    counts (module notes)."""
    curve = [r for r in rows if r["kind"] == "filter"
             and r["value"] in FILTER_CURVE and not r["diverged_noise_free"]]
    if len(curve) < 2:
        return rows
    floors = [r["mse_floor"] for r in curve]
    for r in rows:
        if r["diverged_noise_free"]:
            r["counts"] = False
            continue
        f = r["mse_floor"]
        r["curve_extrapolated"] = not min(floors) <= f <= max(floors)
        r["curve_max_x1_late"] = _loglog(
            f, floors, [c["max_x1_late"] for c in curve])
        ok = r["diverged_total"] == 0
        for s in snr:
            at = _loglog(f, floors, [c[f"mse_{s:g}_type2"] for c in curve])
            r[f"curve_mse_{s:g}"] = at
            r[f"gain_{s:g}"] = at / r[f"mse_{s:g}_type2"]
            ok = ok and r[f"gain_{s:g}"] >= 3.0
        r["late_ratio"] = r["max_x1_late"] / r["curve_max_x1_late"]
        r["step_ratio"] = r["peak_x1_step"] / _loglog(
            f, floors, [c["peak_x1_step"] for c in curve])
        r["counts"] = bool(ok and r["late_ratio"] <= 1.2
                           and r["kind"] != "filter")
    return rows


def choose_default(rows, snr=20.0):
    """The realization to make the default: among the rows that count and
    whose step peak of |x1| is within 1.2x of the filter's at the same floor
    (noise-free tracking no worse, there too), the lowest type-2 MSE at
    ``snr``; the filter at wf = 50 if there is none.

    Returns
    -------
    (kind, value, reason)
    """
    counting = [r for r in rows if r.get("counts")
                and r.get("step_ratio", math.inf) <= 1.2]
    if not counting:
        return "filter", 50.0, ("no realization lies 3x below the linear "
                                "filter's curve at 20 and 40 dB with late "
                                "max |x1| and step peak within 1.2x and no "
                                "divergence")
    best = min(counting, key=lambda r: r[f"mse_{snr:g}_type2"])
    return best["kind"], best["value"], (
        f"lowest {snr:g} dB MSE among the {len(counting)} that count with "
        "the step peak within 1.2x")


def _g(v, digits=3):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(v)
    return f"{v:.{digits}g}"


def derivative_markdown(rows, snr=SNR):
    """The rows as a Markdown table.

    Parameters
    ----------
    rows : list of dict
        As `derivative_study` returns them.
    snr : tuple of float
        The SNRs of the MSE columns.

    Returns
    -------
    str
        The table, without a final newline.

    Examples
    --------
    >>> row = {"kind": "filter", "parameter": "wf", "value": 50.0,
    ...        "max_x1_late": 0.0076, "peak_x1_step": 0.012,
    ...        "mse_floor": 4.4e-5, "diverged_total": 0}
    >>> print(derivative_markdown([row], snr=()).splitlines()[2])
    | filter | wf = 50 | 0.0076 | 0.012 | 4.4e-05 | 0 | – | – | – |
    """
    head = ["realization", "tuning", "late max abs x1", "step peak abs x1",
            "MSE floor"]
    for s in snr:
        head += [f"MSE {s:g} dB type-2 [95 %]", f"MSE {s:g} dB type-1",
                 f"type-2 improvement {s:g} dB % [95 %]",
                 f"filter at floor, {s:g} dB", f"gain {s:g} dB"]
    head += ["diverged", "late / filter", "step / filter", "counts"]
    table = []
    for r in rows:
        cells = [r["kind"], f"{r['parameter']} = {r['value']:g}",
                 _g(r.get("max_x1_late")), _g(r.get("peak_x1_step")),
                 _g(r.get("mse_floor"))]
        for s in snr:
            k, i = f"mse_{s:g}_type2", f"improvement_{s:g}"
            cells += [f"{_g(r.get(k))} [{_g(r.get(k + '_low'))}, "
                      f"{_g(r.get(k + '_high'))}]" if k in r else "",
                      _g(r.get(f"mse_{s:g}_type1")),
                      f"{_g(r.get(i))} [{_g(r.get(i + '_low'))}, "
                      f"{_g(r.get(i + '_high'))}]" if i in r else "",
                      _g(r.get(f"curve_mse_{s:g}"))
                      + (" (extrapolated)" if r.get("curve_extrapolated")
                         else ""),
                      _g(r.get(f"gain_{s:g}"))]
        cells += [_g(r.get("diverged_total")), _g(r.get("late_ratio")),
                  _g(r.get("step_ratio")), _g(r.get("counts"))]
        table.append(dict(zip(head, cells)))
    return markdown_table(table, head).rstrip("\n")


def markdown(rows, study):
    """The file derivatives.md: the table and the default by the rule.

    Parameters
    ----------
    rows : list of dict
        As `derivative_study` returns them.
    study : Study
        The reproduction's settings.

    Returns
    -------
    str
        The text.
    """
    kind, value, why = choose_default(rows, SNR[0])
    toolbox = _toolbox_default()
    return "\n".join([
        f"# {TITLE}", "",
        "Configuration: type-2 and type-1 FLC-SLDO (the paper's SLDO, "
        "the T2NFS at alpha = "
        f"{study.value('alpha'):g}, eta = {study.value('eta'):g}) with each "
        f"row's derivative realization, on the paper's scenario "
        f"({study.t_end:g} s, {study.realization()}), {study.study_seeds} "
        "seeds per cell "
        f"(base seed {study.seed}, the same noise for every realization), "
        "95 % Student-t intervals; the type-2 improvement is paired over "
        "seeds.  Divergence also counted at "
        f"{', '.join(f'{s:g}' for s in DIVERGENCE_SNR)} dB (1 run each).  "
        "'filter at floor': the linear filter's curve (wf = 10, 20, 50) "
        "interpolated in log-log at the row's noise-free MSE floor; 'gain': "
        "that over the row's MSE; a row counts if both gains are >= 3, "
        "late / filter <= 1.2 and no run diverged.", "",
        derivative_markdown(rows, SNR), "",
        f"This project's pick by the rule (`choose_default`: lowest "
        f"{SNR[0]:g} dB MSE among those that count with the step peak "
        f"within 1.2x, else the filter): **{kind} {value:g}** ({why}).  "
        "A search over realizations is this project's finding, not the "
        "paper's design: the toolbox's default (`fb.sldo`, "
        f"`fb.closed_loop(\"flc-sldo\")`) stays the paper's, {toolbox}; "
        "the observer is the design `\"flc-sldo-hodo\"` "
        "(ablation.md).", ""])


def _toolbox_default():
    """The toolbox's default realization and tuning, as `choose_default`
    names them."""
    from ..parameters import PARAMETERS
    kind = "filter"                    # sldo's front by default
    key = REALIZATIONS[kind][0]
    return f"{kind} {PARAMETERS[key].default:g}"


def figure(rows, study=None, snr=SNR):
    """MSE against SNR (one line per realization and tuning) and the
    floor-against-20-dB-MSE plane with the filter's curve.

    Parameters
    ----------
    rows : list of dict
        As `derivative_study` returns them.
    study : Study, optional
        The reproduction's settings (unused).
    snr : tuple of float
        The SNRs of the rows' MSE columns.

    Returns
    -------
    dict
        ``{"fig_derivatives.png": matplotlib.figure.Figure}``.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    colors = {"filter": "C0", "levant": "C3", "hodo": "C2"}
    marks = ["o", "s", "^", "v", "D"]
    seen = {}
    for r in rows:
        if r.get("diverged_noise_free"):
            continue
        k = seen.setdefault(r["kind"], 0)
        seen[r["kind"]] += 1
        y = [r.get(f"mse_{s:g}_type2", math.nan) for s in snr]
        label = f"{r['kind']} {r['parameter']} = {r['value']:g}"
        ax1.semilogy(snr, y, marker=marks[k % 5], color=colors.get(
            r["kind"], "k"), alpha=0.5 + 0.5 * k / 3, label=label)
        ax2.loglog(r["mse_floor"], r[f"mse_{snr[0]:g}_type2"],
                   marks[k % 5], color=colors.get(r["kind"], "k"),
                   label=label)
    curve = sorted((r["mse_floor"], r[f"mse_{snr[0]:g}_type2"]) for r in rows
                   if r["kind"] == "filter" and r["value"] in FILTER_CURVE
                   and not r.get("diverged_noise_free"))
    if curve:
        ax2.loglog(*zip(*curve), "-", color="C0", lw=1,
                   label="linear filter's curve")
        ax2.loglog([c[0] for c in curve], [c[1] / 3 for c in curve], ":",
                   color="C0", lw=1, label="curve / 3 (the target)")
    ax1.set(xlabel="SNR, dB", ylabel="MSE of dhat (type-2)",
            title="MSE against SNR")
    ax2.set(xlabel="noise-free MSE floor",
            ylabel=f"MSE at {snr[0]:g} dB (type-2)",
            title="floor against noise")
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
    legend_outside(ax2, fontsize=7)
    if study is not None:
        fig.suptitle("The SLDO's derivative realizations against noise.  "
                     "Configuration: type-2 FLC-SLDO, the T2NFS at alpha = "
                     f"{study.value('alpha'):g}, eta = "
                     f"{study.value('eta'):g}, each line's realization; "
                     f"{study.realization()}", fontsize=8)
    fig.tight_layout()
    return {"fig_derivatives.png": fig}


def _claim(claim, evidence, criterion, measured, holds):
    return claim_row(claim, evidence, criterion, measured, holds, True,
                     "project") | {
        "at_theory_alpha": "not run: the study is at the paper's "
                           "alpha = 0.03"}


def beats_the_filter(rows, study=None):
    """Whether any realization beats the linear filter's curve (the rule of
    the module notes).

    Parameters
    ----------
    rows : list of dict
        As `derivative_study` returns them.
    study : Study, optional
        The reproduction's settings (unused).

    Returns
    -------
    dict or None
        A claim row; None without the filter's curve.
    """
    judged = [r for r in rows if "counts" in r and r["kind"] != "filter"]
    if not any("gain_20" in r for r in rows):
        return None
    counting = [r for r in judged if r["counts"]]
    kind, value, _ = choose_default(rows, SNR[0])
    return _claim(
        "A derivative realization beats the linear filter's noise against "
        "tracking curve", "docs/deviations.md, 'Derivatives of the BNDO's "
        "estimate'; Table 1",
        "at its noise-free MSE floor: 20 and 40 dB MSE >= 3x below the "
        "filter's curve (log-log), late max |x1| within 1.2x, no divergence "
        "(0-120 dB)",
        "; ".join(f"{r['kind']} {r['parameter']} = {r['value']:g}: gain "
                  f"{_g(r.get('gain_20'))} / {_g(r.get('gain_40'))}, late "
                  f"{_g(r.get('late_ratio'))}x, diverged "
                  f"{r['diverged_total']}" for r in judged)
        + f"; default by the rule: {kind} {value:g}", bool(counting))


def table1_by_realization(rows, study=None):
    """Table 1's numbers against every realization: a search, shown as a
    table, never judged as a claim that holds.

    Parameters
    ----------
    rows : list of dict
        As `derivative_study` returns them.
    study : Study, optional
        The reproduction's settings (unused).

    Returns
    -------
    list of dict
        One row per SNR of `SNR` in the paper's table: ``snr_db``, the
        paper's type-2 MSE, the realizations whose type-2 MSE is within a
        factor 2 of it, those whose type-2 learner is better (paired
        improvement's 95 % interval > 0 and >= 1 %), each with its number.
    """
    from .study import PAPER_TABLE1
    out = []
    ok = [r for r in rows if not r["diverged_noise_free"]]
    for s in SNR:
        paper = PAPER_TABLE1.get(float(s))
        if paper is None or not ok:
            continue
        key = f"mse_{s:g}_type2"
        mag = [r for r in ok if 0.5 < r[key] / paper[1] < 2]
        better = [r for r in ok if f"improvement_{s:g}" in r
                  and r[f"improvement_{s:g}_low"] > 0
                  and r[f"improvement_{s:g}"] >= 1]

        def names(rs, k):
            return ", ".join(f"{r['kind']} {r['parameter']} = "
                             f"{r['value']:g} ({_g(r.get(k))})"
                             for r in rs) or "none"
        out.append({"snr_db": s, "paper_type2_mse": paper[1],
                    "within_2x_of_the_paper": names(mag, key),
                    "type2_better": names(better, f"improvement_{s:g}"),
                    "every_realization_type2_mse": names(ok, key)})
    return out


#: The claims this study decides.
CLAIMS = (beats_the_filter,)
