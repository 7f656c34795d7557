"""The learner study: where the SLDO's learner claims hold.

Two parts, both FLC-SLDO on the paper's scenario (`scenario`; continuous
loops only), the learner swapped by `flc_blocks.learner_loop`:

``"sweep"``
    The learning rate across Theorem 2's bound :math:`\\alpha > \\ddot d^*`
    (docs/deviations.md, 'Learning rate and Theorem 2'), over
    ``study.learner_alphas``.  For the multi-sine
    :math:`d = 0.25 + 0.15(\\sin 0.5t + \\sin 1.5t)`,
    :math:`\\ddot d^* = 0.15(0.5^2 + 1.5^2) = 0.375` (`DDOT_BOUND`, the
    bound by the triangle inequality, as the project states it; the two
    terms never peak together and the maximum of :math:`|\\ddot d|` is
    0.356).  Per learner variant and alpha: RMS tau_c and RMS tau_n over
    the late window (`Study.late`, 45-60 s) and their ratio (takeover, the
    feedback-error-learning claim: tau_c -> 0 while the learner takes over,
    when the ratio is < 1), late max |x1|, peak |u| (whole run and late),
    and the mean MSE of dhat (over the whole run, as Table 1) with 40 dB
    measurement noise over ``study.study_seeds`` seeds, the noise scaled
    from the variant's own noise-free channel powers, as Table 1 scales it
    for its type-2 learner.
``"types"``
    Type 2 against type 1, Table-1 style: for each variant of
    `TYPE_VARIANTS` and alpha in `TYPE_ALPHA`, the MSE of dhat at
    `TYPE_SNR` over ``study.study_seeds`` seeds, mean and 95 % Student-t
    interval, and the paired improvement of type 2 (its interval from the
    per-seed differences).  Both types see the same noise: seed i's
    sequence of `monte_carlo`, scaled for both by the type-1 loop's
    noise-free channel powers (docs/deviations.md, 'Measurement noise').

Variants (`VARIANTS`): ``"t2nfs"`` the paper's T2NFS (type 2 with q free,
or type 1); ``"integrator"`` its reduction `sign_integrator` (q held,
rate alpha); ``"consequent"`` `consequent_learner` with the normalized q
rule; ``"consequent-q-fixed"`` the same with q = 0.5 held (type 2 differs
from type 1 only through the footprint); ``"adaptive"``
`adaptive_integrator` starting at alpha(0) = alpha.  No variant is tuned
to any result: each uses the documented defaults of its block.

What changed on moving into `flc_blocks.reproduce`: the runs are the
package's (`run`, `noise_free`, `monte_carlo`), so the disturbance and the
noise are held over each step (``study.input_hold``, "zoh" by default;
the standalone study interpolated them linearly, docs/deviations.md,
'Inputs between samples'); the sweep's noise-free numbers come from the
noise loop's noise-free run (the same response, one run fewer); the types
part runs ``study.study_seeds`` seeds (the standalone study ran
``study.seeds``).
"""

import math

import numpy as np

from .. import metrics as m
from ..learners import (adaptive_integrator, consequent_learner,
                        sign_integrator)
from ..loops import learner_loop
from ..sldo_options import DERIVATIVES as _TUNING
from ..t2nfs import t2nfs
from .figures import legend_outside, subtitle
from .progress import null_progress
from .report import claim_row, configuration, markdown_table
from .segments import segment_mask
from .simulation import (interval, monte_carlo, noise_free,
                         paired_improvement, run, scenario)
from .study import D2_BOUND, Study

__all__ = ["learner_study", "markdown", "figure", "runs", "NAME", "TITLE",
           "CLAIMS", "TYPE_ALPHA", "TYPE_SNR", "DDOT_BOUND", "VARIANTS",
           "TYPE_VARIANTS", "make_learner", "takeover_from",
           "type2_beats_type1", "STARTS", "start_learner",
           "start_dependence"]

NAME = "learner"
TITLE = "The learner across Theorem 2's bound, type 2 against type 1"

#: Learning rates of the type-2-against-type-1 part: the paper's, and one
#: above the bound.
TYPE_ALPHA = (0.03, 1.0)
#: Noise levels (dB) of the type-2-against-type-1 part; the sweep uses 40.
TYPE_SNR = (20.0, 40.0)
_SWEEP_SNR = 40.0
#: Theorem 2's bound for the paper's multi-sine, 0.15 (0.5^2 + 1.5^2)
#: (max |d''| itself is 0.356); the same number as `D2_BOUND`.
DDOT_BOUND = D2_BOUND
#: Learner variants, in the order of the tables.
VARIANTS = ("t2nfs", "integrator", "consequent", "consequent-q-fixed",
            "adaptive")
#: Variants of the types part: those with a type (the reduced learners
#: ``integrator`` and ``adaptive`` hold q, so their type 2 is their type 1).
TYPE_VARIANTS = ("t2nfs", "consequent", "consequent-q-fixed")

#: Documented starts of the T2NFS's premises (the paper gives only q(0) =
#: 0.5): name -> (centres, lower spreads, upper spreads) of each input's
#: three membership functions; consequents 0 and q(0) = 0.5 in all.
#: "toolbox" is `flc_blocks.t2nfs`'s default (docs/deviations.md, 'Learner
#: initial values'); "symmetric" centres the sets on 0 (offset 0.05 off the
#: rules' singular point xi = c), spreads 0.8 / 1.2; "narrow" is the
#: toolbox's rule at half the spacing.
STARTS = {"toolbox": ((-0.5, 0.5, 1.5), (0.8, 0.8, 0.8), (1.0, 1.0, 1.0)),
          "symmetric": ((-0.95, 0.05, 1.05), (0.8, 0.8, 0.8),
                        (1.2, 1.2, 1.2)),
          "narrow": ((-0.45, 0.05, 0.55), (0.4, 0.4, 0.4),
                     (0.5, 0.5, 0.5))}


def make_learner(variant, alpha, type2=True):
    """The learner block of a study variant at rate ``alpha``.

    Parameters
    ----------
    variant : str
        One of `VARIANTS`.
    alpha : float
        The learning rate (the adaptive variant's alpha(0)).
    type2 : bool
        The learner's structure.

    Returns
    -------
    control.NonlinearIOSystem
        The learner block.

    Examples
    --------
    >>> make_learner("integrator", 0.1).state_labels
    ['tau_n', 'guard_time']
    """
    if variant == "t2nfs":
        return t2nfs(alpha, type2=type2)
    if variant == "integrator":
        return sign_integrator(alpha, type2=type2, learn_q=False)
    if variant == "consequent":
        return consequent_learner(alpha, type2=type2)
    if variant == "consequent-q-fixed":
        return consequent_learner(alpha, type2=type2, q_rule="fixed")
    if variant == "adaptive":
        return adaptive_integrator(alpha, type2=type2, learn_q=False)
    raise ValueError(f"variant: must be one of {VARIANTS}, got {variant!r}")


def _loop(study, variant, alpha, type2=True):
    """The noise loop (inputs d, n1, n2) of a variant, with the study's
    gains."""
    v = study.value
    kind = v("derivative")
    tuning = {k: v(k) for k in _TUNING[kind]}
    return learner_loop(make_learner(variant, alpha, type2), noise=True,
                        k1=v("k1"), k2=v("k2"), l1=v("l1"), eta=v("eta"),
                        innovation=v("innovation"), derivative=kind,
                        **tuning)


def _variants(study, variants, type_variants, type_alphas):
    """The variants and rates to run, checked."""
    if study.dt:
        raise ValueError("study: the learner study runs continuous loops; "
                         f"got dt = {study.dt}")
    bad = (set(variants) | set(type_variants)) - set(VARIANTS)
    if bad:
        raise ValueError(f"variants: choose from {VARIANTS}, got "
                         f"{sorted(bad)}")
    return variants, type_variants, type_alphas


def runs(study, variants=VARIANTS, type_variants=TYPE_VARIANTS,
         type_alphas=TYPE_ALPHA):
    """Simulation runs `learner_study` makes.

    Parameters
    ----------
    study : Study
        The reproduction's settings.
    variants, type_variants, type_alphas : tuple, optional
        As for `learner_study`.

    Returns
    -------
    int
        The number.

    Examples
    --------
    >>> from flc_blocks.reproduce import Study
    >>> runs(Study())    # 5 x 5 x (1 + 5) + 3 x 2 x 2 x (1 + 2 x 5) + 3
    285
    """
    n = study.study_seeds
    return (len(variants) * len(study.learner_alphas) * (1 + n)
            + len(type_variants) * len(type_alphas) * len(TYPE_SNR)
            * (1 + 2 * n) + len(STARTS))


def _sweep_row(study, variant, alpha, T, d, late, progress):
    n = study.study_seeds
    row = {"part": "sweep", "variant": variant, "alpha": alpha,
           "above_bound": int(alpha > DDOT_BOUND),
           "late_window": f"{study.late[0]:g}-{study.late[1]:g} s"}
    loop = _loop(study, variant, alpha)
    try:
        power, mse0, r = noise_free(study, loop, T, d, progress=progress,
                                    return_states=variant == "adaptive")
    except FloatingPointError:
        progress.advance(1 + n)
        return row | {"diverged": 1}
    progress.advance(1)
    y = r.outputs
    rc, rn = m.rms(y["tau_c"][late]), m.rms(y["tau_n"][late])
    row |= {"rms_tau_c_late": rc, "rms_tau_n_late": rn,
            "takeover_ratio": rc / rn if rn > 0 else math.inf,
            "max_x1_late": m.peak(y["x1"][late]), "peak_u": m.peak(y["u"]),
            "peak_u_late": m.peak(y["u"][late]), "mse_dhat": mse0,
            "guard_time": float(y["guard_time"][-1]), "alpha_end": None}
    if variant == "adaptive":
        row["alpha_end"] = float(r.states[loop.state_labels.index(
            "obs_learner_alpha")][-1])
    res = monte_carlo(study, loop, T, d, power, _SWEEP_SNR, n, progress)
    ok = [v[0] for v in res if v is not None]
    mean, lo, hi = interval(ok)
    return row | {"mse_40db_mean": mean, "mse_40db_ci_low": lo,
                  "mse_40db_ci_high": hi, "noise_seeds": n,
                  "noise_diverged": len(res) - len(ok), "diverged": 0}


def _types_rows(study, variant, alpha, T, d, progress):
    n = study.study_seeds
    loops = {tag: _loop(study, variant, alpha, type2)
             for type2, tag in ((False, "type1"), (True, "type2"))}
    rows = []
    for snr in TYPE_SNR:
        head = {"part": "types", "variant": variant, "alpha": alpha,
                "snr_db": snr, "seeds": n}
        try:
            power, _, _ = noise_free(study, loops["type1"], T, d,
                                     progress=progress)
        except FloatingPointError:
            progress.advance(1 + 2 * n)
            rows.append(head | {"diverged": 1})
            continue
        progress.advance(1)
        res = {tag: [None if v is None else v[0] for v in monte_carlo(
            study, loop, T, d, power, snr, n, progress)]
            for tag, loop in loops.items()}
        row = head | {"sigma_x1": math.sqrt(power[0] / 10 ** (snr / 10)),
                      "sigma_x2": math.sqrt(power[1] / 10 ** (snr / 10))}
        for tag in ("type1", "type2"):
            ok = [v for v in res[tag] if v is not None]
            mean, lo, hi = interval(ok)
            row |= {f"{tag}_mse_mean": mean, f"{tag}_mse_ci_low": lo,
                    f"{tag}_mse_ci_high": hi,
                    f"{tag}_diverged": len(res[tag]) - len(ok)}
        imp = paired_improvement(res["type1"], res["type2"],
                                 row["type1_mse_mean"])
        row |= dict(zip(("improvement_pct", "improvement_ci_low",
                         "improvement_ci_high"), imp)) | {"diverged": 0}
        rows.append(row)
    return rows


def learner_study(study, progress=None, *, variants=VARIANTS,
                  type_variants=TYPE_VARIANTS, type_alphas=TYPE_ALPHA):
    """Run the learner study (module notes) for a reproduction's settings.

    Parameters
    ----------
    study : Study
        Horizon ``t_end``, ``learner_alphas`` (the sweep), ``study_seeds``
        (the noise runs of both parts), ``seed``, ``input_hold`` and the
        loop's gains (``study.value``); continuous loops only
        (``study.dt == 0``).
    progress : Progress, optional
        Where to report runs and stages; silent by default.
    variants, type_variants, type_alphas : tuple, optional
        The sweep's variants, the types part's variants and rates (the
        module constants by default; fewer for tests).

    Returns
    -------
    list of dict
        Rows with ``part`` "sweep" (one per variant and alpha) and "types"
        (one per variant, alpha and SNR); ``diverged`` 1 where the
        noise-free run stopped at a non-finite value.

    Raises
    ------
    ValueError
        For a discrete study or an unknown variant.

    Examples
    --------
    Hundreds of 60 s runs at the default settings; on the quick study:

    >>> from flc_blocks.reproduce import Study
    >>> rows = learner_study(Study.quick())   # doctest: +SKIP
    """
    variants, type_variants, type_alphas = _variants(
        study, variants, type_variants, type_alphas)
    progress = progress or null_progress()
    T, d = scenario(study)
    late = segment_mask(T, *study.late, last=True)
    rows = []
    for v in variants:
        progress.stage(f"learner sweep, {v}")
        rows += [_sweep_row(study, v, a, T, d, late, progress)
                 for a in study.learner_alphas]
    for v in type_variants:
        progress.stage(f"learner, type 2 against type 1, {v}")
        for a in type_alphas:
            rows += _types_rows(study, v, a, T, d, progress)
    progress.stage("learner, its unstated start")
    rows += [_start_row(study, name, T, d, late, progress)
             for name in STARTS]
    return rows


def start_learner(name, alpha, type2=True):
    """The T2NFS from one of the documented `STARTS`.

    Examples
    --------
    >>> nf = start_learner("symmetric", 0.03)
    >>> nf.name
    't2nfs'
    """
    c, lo, up = (np.asarray(v, dtype=float) for v in STARTS[name])
    return t2nfs(alpha, type2=type2, centres=(c, c), sigma_lower=(lo, lo),
                 sigma_upper=(up, up))


def _start_row(study, name, T, d, late, progress):
    """FLC-SLDO noise-free from one start: the takeover and "q adapts"
    criteria of `flc_blocks.reproduce.claims`, and where x1 ends."""
    v = study.value
    kind = v("derivative")
    loop = learner_loop(start_learner(name, v("alpha"), v("type2")),
                        k1=v("k1"), k2=v("k2"), l1=v("l1"), eta=v("eta"),
                        innovation=v("innovation"), derivative=kind,
                        **{k: v(k) for k in _TUNING[kind]})
    r = run(study, loop, T, d, progress=progress)
    progress.advance(1)
    y = r.outputs
    tc, tn = m.rms(y["tau_c"][late]), m.rms(y["tau_n"][late])
    moving = float(np.mean(np.abs(np.diff(y["q"])) > 1e-9))
    c, lo, up = STARTS[name]
    return {"part": "starts", "start": name,
            "centres": ", ".join(f"{x:g}" for x in c),
            "spreads": f"{lo[0]:g} / {up[0]:g}", "alpha": v("alpha"),
            "rms_tau_c_late": tc, "rms_tau_n_late": tn,
            "takes_over": "yes" if tn > tc else "no",
            "q_moving_pct": 100 * moving,
            "q_adapts": "yes" if moving > 0.5 else "no",
            "tau_n_min": float(y["tau_n"].min()),
            "tau_n_max": float(y["tau_n"].max()),
            "x1_end": float(y["x1"][-1]),
            "max_x1_late": m.peak(y["x1"][late]),
            "late_window": f"{study.late[0]:g}-{study.late[1]:g} s"}


def start_dependence(rows):
    """Whether the takeover and "q adapts" verdicts depend on the start.

    Parameters
    ----------
    rows : list of dict
        `learner_study`'s rows (its "starts" part).

    Returns
    -------
    dict
        criterion ("takes_over", "q_adapts") -> {start: verdict}.

    Examples
    --------
    >>> start_dependence([{"part": "starts", "start": "a",
    ...                    "takes_over": "no", "q_adapts": "no"}])
    {'takes_over': {'a': 'no'}, 'q_adapts': {'a': 'no'}}
    """
    starts = [r for r in rows if r["part"] == "starts"]
    return {k: {r["start"]: r[k] for r in starts}
            for k in ("takes_over", "q_adapts")}


def _fmt(v, digits=4):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def _table(rows, columns):
    """``columns``: (heading, row -> text) pairs."""
    return markdown_table([{h: f(r) for h, f in columns} for r in rows],
                          [h for h, _ in columns])


def _ci(r, key, digits=4):
    if key + "_mean" not in r:
        return "diverged"
    return (f"{_fmt(r[key + '_mean'], digits)} ({_fmt(r[key + '_ci_low'], 3)}"
            f" to {_fmt(r[key + '_ci_high'], 3)})")


def markdown(rows, study=None):
    """The file learner.md: the two parts of `learner_study` as tables.

    Parameters
    ----------
    rows : list of dict
        As `learner_study` returns them.
    study : Study, optional
        The reproduction's settings (unused: the rows carry their window).

    Returns
    -------
    str
        The text.

    Examples
    --------
    >>> print(markdown([{"part": "sweep", "variant": "t2nfs",
    ...                  "alpha": 0.03, "late_window": "45-60 s",
    ...                  "diverged": 1}]))
    ... # doctest: +ELLIPSIS
    # The learner...| t2nfs | 0.03 | no | diverged |...
    """
    get = (lambda k: lambda r: _fmt(r.get(k)))
    sweep = [r for r in rows if r["part"] == "sweep"]
    types = [r for r in rows if r["part"] == "types"]
    starts = [r for r in rows if r["part"] == "starts"]
    out = [f"# {TITLE}\n",
           (configuration(study) + "\n") if study is not None else "",
           f"## Learning rate across Theorem 2's bound (d''* = "
           f"{DDOT_BOUND:g})\n",
           f"Late window {sweep[0]['late_window'] if sweep else ''} (the "
           "multi-sine's last three quarters); takeover when RMS tau_c / "
           "RMS tau_n < 1.\n"]
    cols = [("variant", get("variant")), ("alpha", get("alpha")),
            ("alpha > d''*", lambda r: "yes" if r["alpha"] > DDOT_BOUND
             else "no"),
            ("RMS tau_c", lambda r: "diverged" if r.get("diverged")
             else _fmt(r["rms_tau_c_late"], 3)),
            ("RMS tau_n", get("rms_tau_n_late")),
            ("ratio", get("takeover_ratio")),
            ("max abs x1 (late)", get("max_x1_late")),
            ("peak abs u", get("peak_u")),
            ("peak abs u (late)", get("peak_u_late")),
            ("MSE dhat 40 dB (95 % CI)", lambda r: _ci(r, "mse_40db")),
            ("guard time [s]", get("guard_time")),
            ("alpha at end", get("alpha_end"))]
    out.append(_table(sweep, cols))
    if types:
        out.append("\n## Type 2 against type 1 (same noise for both; "
                   "improvement = (type 1 - type 2) / type 1, paired over "
                   "seeds)\n")
        cols = [("variant", get("variant")), ("alpha", get("alpha")),
                ("SNR (dB)", get("snr_db")), ("seeds", get("seeds")),
                ("type-1 MSE (95 % CI)", lambda r: _ci(r, "type1_mse")),
                ("type-2 MSE (95 % CI)", lambda r: _ci(r, "type2_mse")),
                ("improvement % (95 % CI)",
                 lambda r: "diverged" if r.get("diverged") else
                 f"{_fmt(r['improvement_pct'], 3)} "
                 f"({_fmt(r['improvement_ci_low'], 3)} to "
                 f"{_fmt(r['improvement_ci_high'], 3)})"),
                ("diverged (t1/t2)",
                 lambda r: f"{r.get('type1_diverged', '–')}"
                           f"/{r.get('type2_diverged', '–')}")]
        out.append(_table(types, cols))
    if starts:
        dep = start_dependence(rows)
        same = {k: len(set(v.values())) == 1 for k, v in dep.items()}
        out.append("\n## The learner's unstated start\n")
        out.append(
            "The paper gives only q(0) = 0.5.  FLC-SLDO noise-free at alpha "
            f"= {starts[0]['alpha']:g} from three documented starts of the "
            "T2NFS's centres and spreads (`STARTS`; the same for both "
            "inputs, consequents 0): the takeover criterion (RMS tau_n > "
            f"RMS tau_c over {starts[0]['late_window']}) and \"q adapts\" "
            "(q changes in > 50 % of the steps) of REPORT.md's claims.  "
            "The takeover verdict "
            + ("is the same from every start" if same["takes_over"] else
               "depends on the start")
            + "; the \"q adapts\" verdict "
            + ("is the same from every start." if same["q_adapts"] else
               "depends on the start.") + "\n")
        cols = [("start", get("start")), ("centres", get("centres")),
                ("spreads lower / upper", get("spreads")),
                ("RMS tau_c", get("rms_tau_c_late")),
                ("RMS tau_n", get("rms_tau_n_late")),
                ("takes over", get("takes_over")),
                ("q changes in % of steps", get("q_moving_pct")),
                ("q adapts", get("q_adapts")),
                ("tau_n min", get("tau_n_min")),
                ("tau_n max", get("tau_n_max")),
                ("x1 at the end", get("x1_end")),
                ("max abs x1 (late)", get("max_x1_late"))]
        out.append(_table(starts, cols))
    return "\n".join(out)


def figure(rows, study=None):
    """Takeover ratio and late max |x1| against alpha (log x), one line per
    variant, Theorem 2's bound d''* marked.

    Parameters
    ----------
    rows : list of dict
        As `learner_study` returns them.
    study : Study, optional
        The reproduction's settings (unused).

    Returns
    -------
    dict
        ``{"fig_learner.png": matplotlib.figure.Figure}``.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    sweep = [r for r in rows if r["part"] == "sweep" and not r["diverged"]]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for v in dict.fromkeys(r["variant"] for r in sweep):
        rs = sorted((r for r in sweep if r["variant"] == v),
                    key=lambda r: r["alpha"])
        a = [r["alpha"] for r in rs]
        label = "adaptive (x: alpha(0))" if v == "adaptive" else v
        axes[0].plot(a, [r["takeover_ratio"] for r in rs], "o-", label=label)
        axes[1].plot(a, [r["max_x1_late"] for r in rs], "o-", label=label)
    window = sweep[0]["late_window"] if sweep else ""
    axes[0].axhline(1.0, color="grey", lw=0.8, ls=":")
    axes[0].set_ylabel(f"RMS tau_c / RMS tau_n ({window})")
    axes[0].set_yscale("log")
    axes[1].set_ylabel(f"max |x1| ({window})")
    for ax in axes:
        ax.set_xscale("log")
        ax.axvline(DDOT_BOUND, color="k", ls="--", lw=1,
                   label=f"d''* = {DDOT_BOUND:g}")
        ax.set_xlabel("alpha")
        ax.grid(True, which="both", alpha=0.3)
    legend_outside(axes[1])
    fig.suptitle("FLC-SLDO: the learner across Theorem 2's bound\n"
                 + subtitle(study or Study(), ("flc-sldo",), 130)
                 + " Each line is a learner variant.", fontsize=8)
    fig.tight_layout()
    return {"fig_learner.png": fig}


def _claim(claim, evidence, criterion, measured, holds):
    return claim_row(claim, evidence, criterion, measured, holds, True,
                     "project") | {
        "at_theory_alpha": "the learner study sweeps alpha itself"}


def takeover_from(rows, study=None):
    """Theorem 2 and Fig. (e): from which alpha the learner takes over.

    Parameters
    ----------
    rows : list of dict
        As `learner_study` returns them.
    study : Study, optional
        The reproduction's settings (unused).

    Returns
    -------
    dict or None
        A claim row: the paper's T2NFS takes over (ratio < 1) exactly above
        the bound; None without a sweep of the T2NFS.
    """
    sweep = sorted((r for r in rows if r["part"] == "sweep"
                    and not r["diverged"]), key=lambda r: r["alpha"])
    if not any(r["variant"] == "t2nfs" for r in sweep):
        return None

    def start(variant):
        """The smallest alpha from which every larger one takes over."""
        rs = [r for r in sweep if r["variant"] == variant]
        first = None
        for r in rs:
            if r["takeover_ratio"] < 1:
                first = r["alpha"] if first is None else first
            else:
                first = None
        return first

    own = [r for r in sweep if r["variant"] == "t2nfs"]
    window = own[0]["late_window"]
    holds = all((r["takeover_ratio"] < 1) == (r["alpha"] > DDOT_BOUND)
                for r in own)
    others = "; ".join(
        f"{v} from {_fmt(start(v))}" for v in dict.fromkeys(
            r["variant"] for r in sweep) if v != "t2nfs")
    return _claim(
        f"The T2NFS takes over the estimation signal for alpha above "
        f"Theorem 2's bound d''* = {DDOT_BOUND:g}, not below",
        "Theorem 2, eq (52); Section 4 text; Fig. (e)",
        f"over {window}: RMS tau_c / RMS tau_n < 1 exactly where alpha > "
        f"d''*, alpha in {', '.join(_fmt(r['alpha']) for r in own)}",
        f"the T2NFS takes over from alpha = {_fmt(start('t2nfs'))} on "
        f"(ratio " + ", ".join(f"{_fmt(r['takeover_ratio'], 3)} at "
                               f"{_fmt(r['alpha'])}" for r in own) + ")"
        + (f"; other variants: {others}" if others else ""), holds)


def type2_beats_type1(rows, study=None):
    """Table 1's claim on the learner study's grid: type 2 beats type 1.

    Parameters
    ----------
    rows : list of dict
        As `learner_study` returns them.
    study : Study, optional
        The reproduction's settings (unused).

    Returns
    -------
    list of dict
        A claim row per alpha of the T2NFS's types part: at every SNR the
        paired improvement's 95 % interval is > 0 and the improvement
        >= 1 % (Table 1's criterion at 20 and 40 dB).
    """
    types = [r for r in rows if r["part"] == "types"
             and r["variant"] == "t2nfs"]
    out = []
    for alpha in dict.fromkeys(r["alpha"] for r in types):
        rs = [r for r in types if r["alpha"] == alpha]
        ok = all(not r["diverged"] and r["improvement_ci_low"] > 0
                 and r["improvement_pct"] >= 1 for r in rs)
        measured = "; ".join(
            f"{_fmt(r['snr_db'])} dB: diverged" if r["diverged"] else
            f"{_fmt(r['snr_db'])} dB: type-1 {_fmt(r['type1_mse_mean'])}, "
            f"type-2 {_fmt(r['type2_mse_mean'])}, improvement "
            f"{_fmt(r['improvement_pct'], 3)} % (95 % interval "
            f"{_fmt(r['improvement_ci_low'], 3)} to "
            f"{_fmt(r['improvement_ci_high'], 3)} %, {r['seeds']} seeds)"
            for r in rs)
        out.append(_claim(
            f"At alpha = {_fmt(alpha)} the type-2 T2NFS's MSE is smaller "
            "than type-1's",
            "Table 1; Section 4" + ("" if alpha == 0.03 else
                                    " (the paper's table is at alpha = 0.03)"),
            "MSE of dhat over the run, paired over seeds: 95 % interval of "
            "the improvement > 0 and improvement >= 1 %, at every SNR",
            measured, ok))
    return out


#: The claims this study decides.
CLAIMS = (takeover_from, type2_beats_type1)
