"""The SLDO's derivative realizations against measurement noise.

FLC-SLDO with each realization of its xi1, xi2 (`REALIZATIONS`) at a few
tunings, on the paper's scenario: the noise-free tracking and MSE floor,
Table 1's MSE at `SNR` for both learners with the paired improvement, and
divergence counted at `DIVERGENCE_SNR`; each row judged against the linear
filter's curve (`choose_default`).
"""

import math
from functools import partial

import numpy as np

from .. import metrics as m
from ..derivatives import hodo, levant_differentiator
from ..loops import controller
from ..model import paper_model
from ..sldo import differentiator
from ..t2nfs import t2nfs
from .figures import design_style, legend_outside
from .report import cell, table
from .runner import Case, Part, find, improvement, mse_dhat, \
    project_claim, spread, survivors, windows
from .study import PAPER_TABLE1, build_loop

__all__ = ["PART", "sldo_loop", "REALIZATIONS", "choose_default",
           "derivative_markdown", "FILTER_CURVE", "SNR", "DIVERGENCE_SNR",
           "NAME", "TITLE", "CLAIMS", "beats_the_filter",
           "table1_by_realization"]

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
    """FLC-SLDO with the derivative realization ``kind`` ("filter": value
    = wf, "levant": L, "hodo": wo), named ``flc-sldo-<kind>``; ``zeta`` the
    filter's damping, ``h`` Levant's boundary-layer step, ``tau_lag`` the
    observer's rate lag.

    Examples
    --------
    >>> sldo_loop("hodo", 5.0).output_labels[:4]
    ['x1', 'x2', 'u', 'dhat']
    """
    if kind not in REALIZATIONS:
        raise ValueError(f"kind: must be one of {sorted(REALIZATIONS)}, got "
                         f"{kind!r}")
    if kind == "filter":
        front = differentiator(params={"wf": value, "zeta": zeta})
    elif kind == "levant":
        front = levant_differentiator(params={"L": value, "h": h})
    else:
        front = hodo(paper_model(), value, params=None if tau_lag is None
                     else {"tau_lag": tau_lag})
    ctrl = controller("flc-sldo", front=front, learner=t2nfs(type2=type2))
    return build_loop(ctrl, noise=noise, dt=dt, sampled=sampled,
                      name=f"flc-sldo-{kind}")


def cases(study, realizations=None, snr=SNR, divergence_snr=DIVERGENCE_SNR):
    """Per realization and tuning: type 2 (noise-free, then the seeds at
    ``snr``; one seed at each ``divergence_snr``) and type 1."""
    _, _, on2, late = windows(study)
    mse = mse_dhat(study)

    def tracking(r, _):
        x1 = r.outputs["x1"]
        return {"max_x1_late": m.peak(x1[late]),
                "peak_x1_step": m.peak(x1[on2]), "mse_floor": mse(r, _)}
    out = []
    for kind, (name, values) in (realizations or REALIZATIONS).items():
        for value in values:
            head = {"kind": kind, "parameter": name, "value": value}
            loops = {t: partial(sldo_loop, kind, value, noise=True,
                                dt=study.dt, sampled=study.sampled, type2=t)
                     for t in (True, False)}
            out += [Case(head | {"type": "type2"}, loops[True], snr=snr,
                         seeds=study.study_seeds, measure=tracking,
                         noise_measure=mse,
                         stage=f"derivatives, {kind} {name} = {value:g}"),
                    Case(head | {"type": "divergence"}, loops[True],
                         free=False, snr=divergence_snr, seeds=1,
                         power=head | {"type": "type2"}, measure=mse),
                    Case(head | {"type": "type1"}, loops[False], snr=snr,
                         seeds=study.study_seeds, measure=mse)]
    return out


def rows(study, results, snr=SNR):
    """A row per realization and tuning: the noise-free tracking and floor;
    per SNR and learner ``mse_<snr>_<type>`` with its interval, the paired
    ``improvement_<snr>``; ``diverged_total``; the filter's curve there.
    """
    out = []
    for res in results:
        head = {k: res.labels[k] for k in ("kind", "parameter", "value")}
        if res.labels["type"] != "type2":
            continue
        row = head | {"diverged_noise_free": int(res.free is None),
                      "diverged_total": int(res.free is None)}
        if res.free is None:
            out.append(row)
            continue
        row |= res.free
        per = {"type2": res, "type1": find(results, **head, type="type1")}
        for tag, r in per.items():
            for s in snr:
                vals = r.noisy.get(s, [])
                row |= spread(f"mse_{s:g}_{tag}", vals, f"mse_{s:g}_{tag}")
                row["diverged_total"] += survivors(vals)[1]
        spare = find(results, **head, type="divergence")
        row["diverged_total"] += sum(survivors(vals)[1]
                                     for vals in spare.noisy.values())
        for s in snr:
            name = f"improvement_{s:g}"
            row |= improvement(per["type1"].noisy[s], per["type2"].noisy[s],
                               row[f"mse_{s:g}_type1"], name, name)
        out.append(row)
    return _against_curve(out, snr)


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
    counts: at its floor its MSEs at every SNR >= 3x below the curve, its
    late max |x1| within 1.2x of the curve's, no run diverged."""
    curve = [r for r in rows if r["kind"] == "filter"
             and r["value"] in FILTER_CURVE and not r["diverged_noise_free"]]
    if len(curve) < 2:
        return rows
    floors = [r["mse_floor"] for r in curve]

    def at(f, key):
        return _loglog(f, floors, [c[key] for c in curve])
    for r in rows:
        if r["diverged_noise_free"]:
            r["counts"] = False
            continue
        f = r["mse_floor"]
        r["curve_extrapolated"] = not min(floors) <= f <= max(floors)
        r["curve_max_x1_late"] = at(f, "max_x1_late")
        ok = r["diverged_total"] == 0
        for s in snr:
            r[f"curve_mse_{s:g}"] = at(f, f"mse_{s:g}_type2")
            r[f"gain_{s:g}"] = r[f"curve_mse_{s:g}"] / r[f"mse_{s:g}_type2"]
            ok = ok and r[f"gain_{s:g}"] >= 3.0
        r["late_ratio"] = r["max_x1_late"] / r["curve_max_x1_late"]
        r["step_ratio"] = r["peak_x1_step"] / at(f, "peak_x1_step")
        r["counts"] = bool(ok and r["late_ratio"] <= 1.2
                           and r["kind"] != "filter")
    return rows


def choose_default(rows, snr=20.0):
    """(kind, value, reason) of the realization to make the default: the
    lowest type-2 MSE at ``snr`` among the rows that count with the step
    peak within 1.2x of the filter's, else the filter at wf = 50.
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


def _interval(r, key):
    """``m [low, high]`` of a row's interval columns, "" without them."""
    if key not in r:
        return ""
    return (f"{cell(r[key], 3)} [{cell(r.get(key + '_ci_low'), 3)}, "
            f"{cell(r.get(key + '_ci_high'), 3)}]")


def derivative_markdown(rows, snr=SNR):
    """The rows as a Markdown table (without a final newline)."""
    spec = [("realization", "kind"),
            ("tuning", lambda r: f"{r['parameter']} = {r['value']:g}"),
            ("late max abs x1", "max_x1_late", 3),
            ("step peak abs x1", "peak_x1_step", 3),
            ("MSE floor", "mse_floor", 3)]
    for s in snr:
        spec += [(f"MSE {s:g} dB type-2 [95 %]",
                  partial(_interval, key=f"mse_{s:g}_type2")),
                 (f"MSE {s:g} dB type-1", f"mse_{s:g}_type1", 3),
                 (f"type-2 improvement {s:g} dB % [95 %]",
                  partial(_interval, key=f"improvement_{s:g}")),
                 (f"filter at floor, {s:g} dB",
                  lambda r, k=f"curve_mse_{s:g}": cell(r.get(k), 3) + (
                      " (extrapolated)" if r.get("curve_extrapolated")
                      else "")),
                 (f"gain {s:g} dB", f"gain_{s:g}", 3)]
    return table(rows, spec + [
        ("diverged", "diverged_total", 3), ("late / filter", "late_ratio", 3),
        ("step / filter", "step_ratio", 3),
        ("counts", lambda r: "–" if r.get("counts") is None
         else "yes" if r["counts"] else "no")]).rstrip("\n")


def markdown(rows, study):
    """The file derivatives.md: the table and the default by the rule."""
    from ..parameters import PARAMETERS, SETTINGS
    kind, value, why = choose_default(rows, SNR[0])
    front = SETTINGS["derivative"].default      # sldo's front by default
    toolbox = f"{front} {PARAMETERS[REALIZATIONS[front][0]].default:g}"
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


def figure(rows, study=None, results=None, snr=SNR):
    """MSE against SNR, and the floor against the 20 dB MSE with the
    filter's curve."""
    import matplotlib.pyplot as plt
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.8))
    family = {k: i for i, k in enumerate(REALIZATIONS)}
    seen = {}
    for r in rows:
        if r.get("diverged_noise_free"):
            continue
        k = seen[r["kind"]] = seen.get(r["kind"], -1) + 1
        style = design_style(family.get(r["kind"], 9)) | {
            "marker": "os^vD"[k % 5], "ls": ("-", "--", ":")[k % 3]}
        label = f"{r['kind']} {r['parameter']} = {r['value']:g}"
        ax1.semilogy(snr, [r.get(f"mse_{s:g}_type2", math.nan) for s in snr],
                     label=label, **style)
        ax2.loglog(r["mse_floor"], r[f"mse_{snr[0]:g}_type2"],
                   **style | {"ls": ""}, label=label)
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
                     f"{study.realization()}", fontsize=9)
    fig.tight_layout()
    return {"fig_derivatives.png": fig}


def beats_the_filter(rows, study=None):
    """Whether any realization beats the linear filter's curve: a claim
    row, None without the curve."""
    judged = [r for r in rows if "counts" in r and r["kind"] != "filter"]
    if not any("gain_20" in r for r in rows):
        return None
    kind, value, _ = choose_default(rows, SNR[0])
    return project_claim(
        "A derivative realization beats the linear filter's noise against "
        "tracking curve", "docs/deviations.md, 'Derivatives of the BNDO's "
        "estimate'; Table 1",
        "at its noise-free MSE floor: 20 and 40 dB MSE >= 3x below the "
        "filter's curve (log-log), late max |x1| within 1.2x, no divergence "
        "(0-120 dB)",
        "; ".join(f"{r['kind']} {r['parameter']} = {r['value']:g}: gain "
                  f"{cell(r.get('gain_20'), 3)} / {cell(r.get('gain_40'), 3)}"
                  f", late {cell(r.get('late_ratio'), 3)}x, diverged "
                  f"{r['diverged_total']}" for r in judged)
        + f"; default by the rule: {kind} {value:g}",
        any(r["counts"] for r in judged),
        "not run: the study is at the paper's alpha = 0.03")


def table1_by_realization(rows, study=None):
    """Per SNR of Table 1: the paper's type-2 MSE, the realizations within
    a factor 2 of it, those whose type-2 learner is better (paired
    improvement's interval > 0 and >= 1 %).
    """
    out = []
    ok = [r for r in rows if not r["diverged_noise_free"]]
    for s in SNR:
        paper = PAPER_TABLE1.get(float(s))
        if paper is None or not ok:
            continue
        key = f"mse_{s:g}_type2"
        mag = [r for r in ok if 0.5 < r[key] / paper[1] < 2]
        better = [r for r in ok if f"improvement_{s:g}" in r
                  and r[f"improvement_{s:g}_ci_low"] > 0
                  and r[f"improvement_{s:g}"] >= 1]

        def names(rs, k):
            return ", ".join(f"{r['kind']} {r['parameter']} = "
                             f"{r['value']:g} ({cell(r.get(k), 3)})"
                             for r in rs) or "none"
        out.append({"snr_db": s, "paper_type2_mse": paper[1],
                    "within_2x_of_the_paper": names(mag, key),
                    "type2_better": names(better, f"improvement_{s:g}"),
                    "every_realization_type2_mse": names(ok, key)})
    return out


#: The claims this study decides.
CLAIMS = (beats_the_filter,)

PART = Part(NAME, cases, rows, markdown, figure, CLAIMS, TITLE)
