"""The paper's designs beside its cited peer, on the paper's scenario.

Every controller of `CONTROLLERS` (the paper's, FLC-SLDO at alpha = 1,
the sliding-mode controller of Yang, Li & Yu 2013 with the BNDO and with
the SLDO): `peer_metrics` per segment, noise-free and at each of `SNR`
(the mean over ``study.study_seeds`` seeds).
"""

from functools import partial

import numpy as np

from .. import metrics as m
from .figures import design_style, small_multiples
from .report import configuration, markdown_table
from .runner import Case, Part, find, project_claim, survivors
from .segments import segment_mask
from .simulation import scenario
from .study import Study

__all__ = ["PART", "CONTROLLERS", "SNR", "NAME", "TITLE", "CLAIMS",
           "peer_metrics", "smc_do_against_flc_sldo"]

NAME = "peers"
TITLE = "The paper's designs beside SMC-DO (Yang, Li & Yu 2013)"

#: (label, kind, parameter overrides) of the controllers compared.
CONTROLLERS = (
    ("FLC", "flc", {}),
    ("FLC-I", "flc-i", {}),
    ("FLC-BNDO", "flc-bndo", {}),
    ("FLC-SLDO", "flc-sldo", {}),
    ("FLC-SLDO (alpha = 1)", "flc-sldo", {"alpha": 1.0}),
    ("SMC-DO", "smc-do", {}),
    ("SMC-SLDO", "smc-sldo", {}),
)

#: Noise levels of the study, dB.
SNR = (20.0, 40.0)

_METRICS = ("peak_abs_x1", "late_max_abs_x1", "peak_abs_u", "effort_u2")
_NOISY = ("rms_x1",) + _METRICS


def peer_metrics(T, x1, u, segments, late):
    """Metrics of one response per segment of ``segments`` (half-open but
    the last): ``segment``, ``rms_x1``, ``peak_abs_x1``, ``late_max_abs_x1``
    (over ``late``, in the last segment only), ``peak_abs_u``, ``effort_u2``
    (the integral of u^2 on the closed segment).

    Examples
    --------
    x1 = exp(-t): its peak on [1, 2] is e^-1; u = 2 gives 4 per second:

    >>> T = np.linspace(0.0, 2.0, 201)
    >>> rows = peer_metrics(T, np.exp(-T), 2.0 * np.ones_like(T),
    ...                     [(0.0, 1.0), (1.0, 2.0)], (1.5, 2.0))
    >>> [(r["segment"], round(r["peak_abs_x1"], 4), round(r["effort_u2"], 6))
    ...  for r in rows]
    [('[0, 1)', 1.0, 4.0), ('[1, 2]', 0.3679, 4.0)]
    """
    T, x1, u = (np.asarray(v, dtype=float) for v in (T, x1, u))
    in_late = segment_mask(T, *late, last=True)
    rows = []
    for k, (a, b) in enumerate(segments):
        last = k == len(segments) - 1
        on = segment_mask(T, a, b, last=last)
        closed = segment_mask(T, a, b, last=True)
        rows.append({
            "segment": f"[{a:g}, {b:g}" + ("]" if last else ")"),
            "rms_x1": m.rms(x1[on]), "peak_abs_x1": m.peak(x1[on]),
            "late_max_abs_x1": m.peak(x1[in_late]) if last else None,
            "peak_abs_u": m.peak(u[on]),
            "effort_u2": float(np.trapezoid(u[closed] ** 2, T[closed])),
        })
    return rows


def cases(study):
    """Per controller its loop noise-free and its noise loop."""
    def measure(r, _):
        return peer_metrics(r.time, r.outputs["x1"], r.outputs["u"],
                            study.segments, study.late)

    def keep(r, _):
        return measure(r, _), r.outputs["x1"]
    out = []
    for label, kind, override in CONTROLLERS:
        out += [Case({"controller": label, "noise": False},
                     partial(study.loop, kind, **override), measure=keep,
                     stage=f"peers, {label}"),
                Case({"controller": label, "noise": True},
                     partial(study.loop, kind, noise=True, **override),
                     snr=SNR, seeds=study.study_seeds, measure=measure)]
    return out


def rows(study, results):
    """One row per controller and segment: the noise-free metrics, and per
    SNR the mean over the seeds (``snrN_...``) and the diverged runs."""
    out = []
    for label, _, _ in CONTROLLERS:
        base = [{k: v for k, v in row.items() if k != "rms_x1"}
                for row in find(results, controller=label,
                                noise=False).free[0]]
        noisy = find(results, controller=label, noise=True)
        for snr in SNR:
            ok, bad = survivors(noisy.noisy.get(snr, []))
            for k, row in enumerate(base):
                for col in _NOISY:
                    vals = [o[k][col] for o in ok if o[k][col] is not None]
                    row[f"snr{snr:g}_{col}"] = float(np.mean(vals)) \
                        if vals else None
                row[f"snr{snr:g}_diverged"] = bad
        out += [{"controller": label} | row for row in base]
    return out


_WHAT = {"peak_abs_x1": "peak |x1|", "late_max_abs_x1": "late max |x1|",
         "peak_abs_u": "peak |u|", "effort_u2": "effort (integral u^2)",
         "rms_x1": "RMS x1"}


def _versus(rows, a="SMC-DO", b="FLC-SLDO", tie=0.01):
    """Comparisons of ``a`` with ``b`` (smaller is better) as sentences
    sorted into wins, ties (within ``tie``, relative) and losses of ``a``;
    and per metric the cells ``a`` wins and all."""
    by = {(r["controller"], r["segment"]): r for r in rows}
    segments = [r["segment"] for r in rows if r["controller"] == a]
    out = {"wins": [], "ties": [], "losses": []}
    count = {}
    cols = [("", c) for c in _METRICS] + [
        (f"snr{s:g}_", c) for s in SNR for c in _NOISY]
    for seg in segments:
        ra, rb = by.get((a, seg)), by.get((b, seg))
        if ra is None or rb is None:
            continue
        for prefix, col in cols:
            va, vb = ra.get(prefix + col), rb.get(prefix + col)
            if va is None or vb is None:
                continue
            where = f"{_WHAT[col]}, {seg}" + (
                f", {prefix[3:-1]} dB noise" if prefix else "")
            text = f"{where}: {a} {va:.4g}, {b} {vb:.4g}"
            won, cells = count.get(_WHAT[col], (0, 0))
            if abs(va - vb) <= tie * max(abs(va), abs(vb)):
                out["ties"].append(text)
            elif va < vb:
                out["wins"].append(f"{text} ({vb / va:.3g}x smaller)"
                                   if va > 0 else text)
                won += 1
            else:
                out["losses"].append(f"{text} ({va / vb:.3g}x larger)"
                                     if vb > 0 else text)
            count[_WHAT[col]] = (won, cells + 1)
    return out, count


def markdown(rows, study=None):
    """The file peers.md: the metric tables and SMC-DO against FLC-SLDO."""
    from ..parameters import defaults
    c, k, phi = defaults("c_s", "k_s", "phi_s").values()
    lam = k / phi
    clean = ["controller", "segment"] + list(_METRICS)
    parts = [f"# {TITLE}", "",
             configuration(study or Study(),
                           ("flc-bndo", "flc-sldo", "smc-do")), "",
             "SMC-DO: surface s = x2 + c x1 + dhat (BNDO, l1 = 5), "
             f"c = {c:g}, switching gain k = {k:g}, boundary layer phi = "
             f"{phi:g}; inside the layer it is FLC-BNDO (12) with "
             f"k1 = c k/phi = {c * lam:g}, k2 = c + k/phi = {c + lam:g} "
             "(the paper's FLC gains are 3, 5). "
             "SMC-SLDO is the same law with the SLDO's estimate and its rate. "
             "FLC-SLDO (alpha = 1) runs the learner above Theorem 2's bound "
             "d''* = 0.375 (docs/deviations.md, 'Learning rate and "
             "Theorem 2')."
             + (f"  {study.realization()}, {study.t_end:g} s, "
                f"{study.study_seeds} noise seeds per controller and SNR."
                if study is not None else ""), "",
             "Noise-free, on the paper's scenario:", "",
             markdown_table(rows, clean)]
    for snr in SNR:
        tag = f"snr{snr:g}"
        cols = ["controller", "segment"] + [f"{tag}_{c}" for c in _NOISY] \
            + [f"{tag}_diverged"]
        parts += [f"Measurement noise {snr:g} dB (mean over seeds; x1 "
                  "is the plant's, the regulation error):", "",
                  markdown_table(rows, cols)]
    out, count = _versus(rows)
    parts += ["## SMC-DO against FLC-SLDO", "",
              "Cells (segment x noise level) in which SMC-DO's value is "
              "smaller by more than 1 %, per metric:", ""]
    parts += [f"- {what}: {won} of {cells}"
              for what, (won, cells) in count.items()]
    for head, key in (("Where SMC-DO beats FLC-SLDO", "wins"),
                      ("Where they are within 1 %", "ties"),
                      ("Where it does not", "losses")):
        parts += ["", f"### {head}", ""]
        parts += [f"- {w}" for w in out[key]] or ["- nowhere"]
    return "\n".join(parts) + "\n"


def figure(rows, study, results):
    """|x1| of every controller, noise-free, one panel each with FLC-SLDO
    in grey behind: ``{"fig_peers_x1.png": fig}``."""
    time = scenario(study)[0]
    lines = {label: find(results, controller=label, noise=False).free[1]
             for label, _, _ in CONTROLLERS}
    fig, axes = small_multiples(len(lines), 2, (5.2, 1.9))
    floor = 1e-6
    for i, (ax, (label, x1)) in enumerate(zip(axes, lines.items())):
        if label != "FLC-SLDO":
            ax.semilogy(time, np.maximum(np.abs(lines["FLC-SLDO"]), floor),
                        color="0.75", lw=1.0, label="FLC-SLDO")
        ax.semilogy(time, np.maximum(np.abs(x1), floor), label=label,
                    gid=f"{label}:x1", **(design_style(
                        i, headline=label == "FLC-SLDO") | {"marker": ""}))
        ax.set_title(label, fontsize=9)
        ax.set_ylim(floor, 2.0)
        for t in study.switches:
            ax.axvline(t, color="0.6", lw=0.8)
        ax.grid(True, which="major", lw=0.4)
    for ax in axes[-2:]:
        ax.set_xlabel("time [s]")
    for ax in axes[::2]:
        ax.set_ylabel(f"|x1| (floor {floor:g})")
    fig.suptitle("|x1| of the paper's designs and SMC-DO, noise-free (grey: "
                 "the paper's FLC-SLDO)", fontsize=11, fontweight="bold")
    fig.text(0.5, 0.005, configuration(study, ("flc-bndo", "flc-sldo",
                                               "smc-do")),
             ha="center", va="bottom", fontsize=8, wrap=True)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return {"fig_peers_x1.png": fig}


def smc_do_against_flc_sldo(rows, study=None):
    """A claim row holding if SMC-DO beats FLC-SLDO (smaller by > 1 %)
    nowhere."""
    out, count = _versus(rows)
    return project_claim(
        "FLC-SLDO does at least as well as the sliding-mode design it cites "
        "(SMC-DO, Yang, Li & Yu 2013)",
        "Introduction (the cited peer); this project's peers study",
        "per segment, noise-free and at " + ", ".join(f"{s:g}" for s in SNR)
        + " dB: peak |x1|, late max |x1|, peak |u|, effort, RMS x1; SMC-DO "
        "smaller by > 1 % nowhere",
        "SMC-DO smaller in " + ", ".join(
            f"{won} of {cells} ({what})" for what, (won, cells) in
            count.items()) + " cells (listed in peers.md)",
        not out["wins"], "the study runs FLC-SLDO at alpha = 1 too "
        "(peers.md)")


#: The claims this study decides.
CLAIMS = (smc_do_against_flc_sldo,)

PART = Part(NAME, cases, rows, markdown, figure, CLAIMS, TITLE)
