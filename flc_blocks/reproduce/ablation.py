"""The ablation study: which block produces FLC-SLDO's numbers.

The design taken apart (`DESIGNS`), each noise-free and at `SNR` over
``study.study_seeds`` seeds, measured by `ablation_metrics`; under noise
the mean over the seeds with its 95 % Student-t interval.
"""

from functools import partial

import numpy as np

from .. import metrics as m
from .report import cell, ci_text, configuration, markdown_table
from .runner import Case, Part, find_row, survivors
from .segments import segment_mask
from .simulation import ci, scenario

__all__ = ["PART", "DESIGNS", "SNR", "METRICS", "NAME", "TITLE", "OFF",
           "ablation_metrics", "attribution"]

NAME = "ablation"
TITLE = "Ablation: which block produces FLC-SLDO's numbers"

#: Learning rate that switches the learner off (alpha must be > 0).
OFF = 1e-9

#: (label, kind, parameter overrides) of the designs taken apart.
DESIGNS = (
    ("FLC-BNDO", "flc-bndo", {}),
    ("FLC-SLDO (paper)", "flc-sldo", {}),
    ("FLC-SLDO, learner off", "flc-sldo", {"alpha": OFF}),
    ("FLC-SLDO on the observer", "flc-sldo-hodo", {}),
    ("FLC-HODO", "flc-hodo", {}),
    ("SMC-DO", "smc-do", {}),
)

#: Noise levels, dB (and noise-free).
SNR = (40.0, 20.0)

#: The metrics, with their headings.
METRICS = {"peak_x1_step": "step peak abs x1",
           "late_max_x1": "late max abs x1",
           "peak_u": "peak abs u from the step on",
           "effort": "effort (integral u^2) from the step on",
           "mse_dhat": "MSE of dhat"}


def ablation_metrics(T, r, d, study):
    """The metrics of one response ``r`` on times ``T`` (`METRICS`): step
    peak |x1| over the step's segment, late max |x1| over `Study.late`, peak
    |u| and effort from the step on, the MSE of dhat against ``d``.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from flc_blocks.reproduce import Study
    >>> T = np.linspace(0.0, 3.0, 3001)
    >>> r = SimpleNamespace(outputs={"x1": np.sin(T), "u": 2 + 0 * T,
    ...                              "dhat": 0 * T})
    >>> got = ablation_metrics(T, r, 0.5 + 0 * T, Study(t_end=3.0))
    >>> round(got["peak_x1_step"], 4), round(got["effort"], 3)
    (1.0, 8.0)
    """
    t1, t2 = study.switches
    x1, u = r.outputs["x1"], r.outputs["u"]
    step = segment_mask(T, t1, t2)
    late = segment_mask(T, *study.late, last=True)
    after = T >= t1 - 1e-12
    return {"peak_x1_step": m.peak(x1[step]), "late_max_x1": m.peak(x1[late]),
            "peak_u": m.peak(u[after]),
            "effort": float(np.trapezoid(u[after] ** 2, T[after])),
            "mse_dhat": m.mse(r.outputs["dhat"], d)}


def cases(study):
    """Each design's noise loop: noise-free, then the seeds at `SNR`."""
    T, d = scenario(study)
    return [Case({"design": label, "kind": kind},
                 partial(study.loop, kind, noise=True, **override),
                 snr=SNR, seeds=study.study_seeds,
                 measure=lambda r, _: ablation_metrics(T, r, d, study),
                 stage=f"ablation, {label}")
            for label, kind, override in DESIGNS]


def rows(study, results):
    """One row per design and noise level: ``snr_db`` (inf: noise-free),
    ``seeds``, ``diverged``, each metric's value (noise-free) or
    ``<metric>_mean``, ``_ci_low``, ``_ci_high``."""
    out = []
    for res in results:
        base = dict(res.labels)
        out.append(base | {"snr_db": np.inf, "seeds": 1, "diverged": 0}
                   | res.free)
        for snr in SNR:
            got = res.noisy.get(snr, [])
            ok, bad = survivors(got)
            row = base | {"snr_db": snr, "seeds": len(got), "diverged": bad}
            for key in METRICS:
                row |= ci(key, [o[key] for o in ok])
            out.append(row)
    return out


def attribution(rows):
    """What produces FLC-SLDO's result, from the noise-free rows: each
    sentence with its numbers (none if a design is missing)."""
    got = {label: find_row(rows, design=label, snr_db=np.inf)
           for label, _, _ in DESIGNS}
    if any(v is None for v in got.values()):
        return []
    late = {k: v["late_max_x1"] for k, v in got.items()}
    step = {k: v["peak_x1_step"] for k, v in got.items()}
    paper, off = late["FLC-SLDO (paper)"], late["FLC-SLDO, learner off"]
    hodo, obs = late["FLC-HODO"], late["FLC-SLDO on the observer"]
    change = (off - paper) / paper
    learner = ("the T2NFS does not produce the result" if abs(change) < 0.05
               else "the learner changes it")
    around = "worse" if obs > hodo else "better"
    return [
        f"The learner: switching it off (alpha = {OFF:g}) changes the "
        f"paper's FLC-SLDO's late max |x1| from {paper:.3g} to {off:.3g} "
        f"({100 * change:+.1f} %) and its step peak from "
        f"{step['FLC-SLDO (paper)']:.3g} to "
        f"{step['FLC-SLDO, learner off']:.3g}: {learner}.",
        f"The SLDO's conventional law (17): with the learner off FLC-SLDO's "
        f"late max |x1| is {late['FLC-BNDO'] / off:.3g}x below FLC-BNDO's "
        f"({late['FLC-BNDO']:.3g}) and its step peak "
        f"{step['FLC-BNDO'] / step['FLC-SLDO, learner off']:.3g}x below: "
        "what the SLDO adds to the BNDO without its learner (eta l1 = "
        "50 in (17)).",
        f"The observer: the higher-order observer's estimates of d, d' "
        f"straight into (53) (FLC-HODO) give a late max |x1| of {hodo:.3g}, "
        f"{paper / hodo:.3g}x below the paper's FLC-SLDO; the SLDO on the "
        f"observer gives {obs:.3g}: the SLDO and its learner around the "
        f"observer make it {around}.",
    ]


def markdown(rows, study):
    """The file ablation.md."""
    table = [{"design": r["design"], "noise": "noise-free" if not
              np.isfinite(r["snr_db"]) else f"{r['snr_db']:g} dB "
              f"({r['seeds'] - r['diverged']} of {r['seeds']} seeds)"}
             | {h: cell(r[k], 3) if k in r else ci_text(r, k, 3)
                for k, h in METRICS.items()} for r in rows]
    t1, t2 = study.switches
    la, lb = study.late
    return "\n".join([
        f"# {TITLE}", "",
        configuration(study, [k for _, k, _ in DESIGNS]), "",
        "Each design is its own loop of `fb.closed_loop`; FLC-SLDO, learner "
        f"off is FLC-SLDO (paper) at alpha = {OFF:g}.  Step peak |x1| over "
        f"[{t1:g}, {t2:g}) s, late max |x1| over {la:g}-{lb:g} s, peak |u| "
        f"and effort from {t1:g} s on, MSE of dhat against d over the run.  "
        "Under noise: mean over the seeds (the same seeds for every design) "
        "and its 95 % Student-t interval.", "",
        markdown_table(table, ["design", "noise"] + list(METRICS.values())),
        "What produces the result (noise-free):", "",
        *[f"- {s}" for s in attribution(rows)], ""])


def figure(rows, study, results=None):
    """Late max |x1| and the MSE of dhat per design and noise level."""
    import matplotlib.pyplot as plt
    from .figures import subtitle
    designs = [label for label, _, _ in DESIGNS]
    levels = [np.inf] + list(SNR)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.4))
    width = 0.8 / len(levels)
    x = np.arange(len(designs))
    for j, snr in enumerate(levels):
        name = "noise-free" if not np.isfinite(snr) else f"{snr:g} dB"
        for ax, key in zip(axes, ("late_max_x1", "mse_dhat")):
            vals = [np.nan if r is None else r.get(key, r.get(f"{key}_mean"))
                    for r in (find_row(rows, design=dsg, snr_db=snr)
                              for dsg in designs)]
            ax.bar(x + (j - (len(levels) - 1) / 2) * width, vals, width,
                   label=name, color=("0.35", "C0", "C1")[j])
    la, lb = study.late
    axes[0].set_ylabel(f"max |x1| over {la:g}-{lb:g} s")
    axes[1].set_ylabel("MSE of dhat over the run")
    for ax in axes:
        ax.set_yscale("log")
        ax.set_xticks(x)
        ax.set_xticklabels(designs, rotation=30, ha="right", fontsize=9)
        ax.get_xticklabels()[1].set_fontweight("bold")    # the paper's
        ax.grid(True, axis="y", which="both", alpha=0.3)
    axes[1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                   title="noise", title_fontsize=8)
    fig.suptitle("Ablation: which block produces FLC-SLDO's numbers\n"
                 + subtitle(study, [k for _, k, _ in DESIGNS], 170),
                 fontsize=9)
    fig.tight_layout()
    return {"fig_ablation.png": fig}


PART = Part(NAME, cases, rows, markdown, figure, title=TITLE)
