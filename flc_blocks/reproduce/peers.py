"""The paper's designs beside its cited peer, on the paper's scenario.

Every controller of the toolbox (FLC (2), FLC-I (4), FLC-BNDO (12),
FLC-SLDO (53)), FLC-SLDO at the learning rate alpha = 1 (above Theorem 2's
bound d''* = 0.375, where the learner takes over the estimate; docs/
deviations.md, 'Learning rate and Theorem 2'), and the sliding-mode
controller with the disturbance estimate in its sliding surface (Yang, Li &
Yu 2013, `flc_blocks.smc_do`) with the BNDO (SMC-DO) and with the SLDO
(SMC-SLDO), each on the scenario of Section 4 (`scenario`).

Metrics per controller and segment (the study's segments, `segment_mask`:
half-open [0, 20), [20, 40) and closed [40, 60] at the paper's horizon):

=====================  ====================================================
column                 definition
=====================  ====================================================
``peak_abs_x1``        max |x1| over the segment's samples
``late_max_abs_x1``    max |x1| over the late window (`Study.late`,
                       45-60 s); last segment only
``peak_abs_u``         max |u| over the segment's samples
``effort_u2``          integral of u^2 over the segment (trapezoidal rule
                       on the closed interval)
``snrN_...``           the same (and ``rms_x1``, the RMS of x1 over the
                       segment's samples) under measurement noise of N dB,
                       mean over ``study.study_seeds`` seeds;
                       ``snrN_diverged`` runs that raised
                       `FloatingPointError`, never averaged
=====================  ====================================================

The noise is the package's (`monte_carlo`; docs/deviations.md,
'Measurement noise'); the x1 columns under noise are the plant's true x1,
the regulation error, not the observers' estimates.

What changed on moving into `flc_blocks.reproduce`: the runs are the
package's (`run`, `noise_free`, `monte_carlo`), so the disturbance and the
noise are held over each step (``study.input_hold``, "zoh" by default; the
standalone study interpolated them linearly, docs/deviations.md, 'Inputs
between samples'); the noise runs are ``study.study_seeds`` per controller
and SNR (the standalone study ran ``study.seeds``), after one noise-free
run of the noise loop for the powers (the standalone study ran it once
per SNR: the same powers); ``flc-blocks
reproduce`` writes peers.md, peers.csv and fig_peers_x1.png (the
standalone command is gone).
"""

import numpy as np

from .. import metrics as m
from .figures import legend_outside, subtitle
from .progress import null_progress
from .report import claim_row, configuration, markdown_table
from .segments import segment_mask
from .simulation import monte_carlo, noise_free, run, scenario
from .study import Study

__all__ = ["CONTROLLERS", "SNR", "NAME", "TITLE", "CLAIMS", "peer_metrics",
           "peer_study", "markdown", "figure", "runs",
           "smc_do_against_flc_sldo", "PeerRows"]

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


class PeerRows(list):
    """The rows of `peer_study`, with the noise-free responses by label as
    ``.responses`` (for `figure`; not written to the tables)."""

    responses = {}


def _segment_label(a, b, last):
    return f"[{a:g}, {b:g}" + ("]" if last else ")")


def peer_metrics(T, x1, u, segments, late):
    """Metrics of one response per segment (see the module's table).

    Parameters
    ----------
    T, x1, u : array_like
        Times and the response's x1 and u at them.
    segments : sequence of (float, float)
        The segments (start, stop); all half-open but the last
        (`segment_mask`).
    late : (float, float)
        The window of ``late_max_abs_x1`` (reported in the last segment,
        None in the others).

    Returns
    -------
    list of dict
        One per segment: ``segment`` and the columns ``rms_x1``,
        ``peak_abs_x1``, ``late_max_abs_x1``, ``peak_abs_u``, ``effort_u2``.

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
            "segment": _segment_label(a, b, last),
            "rms_x1": m.rms(x1[on]), "peak_abs_x1": m.peak(x1[on]),
            "late_max_abs_x1": m.peak(x1[in_late]) if last else None,
            "peak_abs_u": m.peak(u[on]),
            "effort_u2": float(np.trapezoid(u[closed] ** 2, T[closed])),
        })
    return rows


def runs(study):
    """Simulation runs `peer_study` makes.

    Parameters
    ----------
    study : Study
        The reproduction's settings.

    Returns
    -------
    int
        The number.

    Examples
    --------
    >>> from flc_blocks.reproduce import Study
    >>> runs(Study())                      # 7 x (2 + 2 x 5)
    84
    """
    return len(CONTROLLERS) * (2 + len(SNR) * study.study_seeds)


def peer_study(study, progress=None):
    """Every controller and the peer on the scenario, with and without noise.

    Parameters
    ----------
    study : Study
        Horizon, realization, ``study_seeds`` (per SNR and controller),
        ``input_hold`` and parameter overrides.
    progress : Progress, optional
        Where to report runs and stages; silent by default.

    Returns
    -------
    PeerRows
        One row per controller (`CONTROLLERS`) and segment, with the
        columns of the module's table; ``.responses`` the noise-free runs.

    Examples
    --------
    >>> from flc_blocks.reproduce import Study
    >>> rows = peer_study(Study.quick(t_end=0.3))            # doctest: +SKIP
    >>> [r["controller"] for r in rows][::3]            # doctest: +SKIP
    ['FLC', 'FLC-I', 'FLC-BNDO', 'FLC-SLDO', 'FLC-SLDO (alpha = 1)', ...]
    """
    progress = progress or null_progress()
    T, d = scenario(study)
    segments, late = study.segments, study.late
    rows, responses = PeerRows(), {}

    def measure(r):
        return peer_metrics(T, r.outputs["x1"], r.outputs["u"], segments,
                            late)

    for label, kind, override in CONTROLLERS:
        progress.stage(f"peers, {label}")
        loop = study.loop(kind, **override)
        r = run(study, loop, T, d, progress=progress)
        responses[label] = r
        progress.advance(1)
        base = measure(r)
        for row in base:
            del row["rms_x1"]
        noisy_loop = study.loop(kind, noise=True, **override)
        power, _, _ = noise_free(study, noisy_loop, T, d, progress=progress)
        progress.advance(1)
        for snr in SNR:
            res = monte_carlo(study, noisy_loop, T, d, power, snr,
                              study.study_seeds, progress, measure=measure)
            ok = [o for o in res if o is not None]
            tag = f"snr{snr:g}"
            for k, row in enumerate(base):
                for col in _NOISY:
                    vals = [o[k][col] for o in ok if o[k][col] is not None]
                    row[f"{tag}_{col}"] = float(np.mean(vals)) if vals \
                        else None
                row[f"{tag}_diverged"] = len(res) - len(ok)
        rows += [{"controller": label} | row for row in base]
    rows.responses = responses
    return rows


_WHAT = {"peak_abs_x1": "peak |x1|", "late_max_abs_x1": "late max |x1|",
         "peak_abs_u": "peak |u|", "effort_u2": "effort (integral u^2)",
         "rms_x1": "RMS x1"}


def _versus(rows, a="SMC-DO", b="FLC-SLDO", tie=0.01):
    """Comparisons of ``a`` with ``b`` (smaller is better), each a sentence
    with both numbers, sorted into wins, ties (within ``tie``, relative) and
    losses of ``a``; and per metric the count of cells ``a`` wins."""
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
    """The file peers.md: the metric tables and SMC-DO against FLC-SLDO.

    Parameters
    ----------
    rows : list of dict
        As `peer_study` returns them.
    study : Study, optional
        The reproduction's settings; its seeds and realization are named.

    Returns
    -------
    str
        The text.
    """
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


def figure(rows, study):
    """x1 of every controller of the study, noise-free.

    Parameters
    ----------
    rows : PeerRows
        As `peer_study` returns them (their ``.responses``).
    study : Study
        The reproduction's settings (the switches are marked).

    Returns
    -------
    dict
        ``{"fig_peers_x1.png": matplotlib.figure.Figure}``.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 4))
    for label, r in rows.responses.items():
        ax.plot(r.time, r.outputs["x1"], label=label, lw=1,
                gid=f"{label}:x1")
    for t in study.switches:
        ax.axvline(t, color="0.7", lw=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("x1")
    ax.set_title("x1 of the paper's designs and SMC-DO, noise-free\n"
                 + subtitle(study, ("flc-bndo", "flc-sldo", "smc-do"), 100),
                 fontsize=7)
    ax.grid(True)
    legend_outside(ax, fontsize=7)
    fig.tight_layout()
    return {"fig_peers_x1.png": fig}


def smc_do_against_flc_sldo(rows, study=None):
    """Where the cited peer SMC-DO beats FLC-SLDO (smaller by > 1 %).

    Parameters
    ----------
    rows : list of dict
        As `peer_study` returns them.
    study : Study, optional
        The reproduction's settings (unused).

    Returns
    -------
    dict
        A claim row: FLC-SLDO does at least as well as SMC-DO in every
        cell (holds "yes" if SMC-DO wins nowhere); the measured column
        counts SMC-DO's wins per metric (peers.md lists them).
    """
    out, count = _versus(rows)
    return claim_row(
        "FLC-SLDO does at least as well as the sliding-mode design it cites "
        "(SMC-DO, Yang, Li & Yu 2013)",
        "Introduction (the cited peer); this project's peers study",
        "per segment, noise-free and at " + ", ".join(f"{s:g}" for s in SNR)
        + " dB: peak |x1|, late max |x1|, peak |u|, effort, RMS x1; SMC-DO "
        "smaller by > 1 % nowhere",
        "SMC-DO smaller in " + ", ".join(
            f"{won} of {cells} ({what})" for what, (won, cells) in
            count.items()) + " cells (listed in peers.md)",
        not out["wins"], True, "project") | {
        "at_theory_alpha": "the study runs FLC-SLDO at alpha = 1 too "
                           "(peers.md)"}


#: The claims this study decides.
CLAIMS = (smc_do_against_flc_sldo,)
