"""The learner study: where the SLDO's learner claims hold.

FLC-SLDO on the paper's scenario, its learner swapped (`make_learner`), in
three parts: ``sweep``, each variant at each rate of
``study.learner_alphas``; ``types``, type 2 against type 1 with the same
noise; ``starts``, the T2NFS from each documented start of its premises.
"""

import math
from functools import partial

import numpy as np

from .. import metrics as m
from ..learners import (adaptive_integrator, consequent_learner,
                        sign_integrator)
from ..t2nfs import t2nfs
from .figures import design_style, legend_outside, subtitle
from .report import cell, ci_text, configuration, table
from .runner import Case, Part, find, improvement, mse_dhat, \
    project_claim, run_part, spread, survivors, windows
from .simulation import ci, sigma
from .study import D2_BOUND, Study, build_loop

__all__ = ["PART", "NAME", "TITLE", "CLAIMS", "TYPE_ALPHA", "TYPE_SNR",
           "DDOT_BOUND", "VARIANTS", "TYPE_VARIANTS", "STARTS",
           "make_learner", "start_learner", "learner_study",
           "start_dependence", "takeover_from", "type2_beats_type1"]

NAME = "learner"
TITLE = "The learner across Theorem 2's bound, type 2 against type 1"

#: Rates and noise levels (dB) of the types part; the sweep's noise level.
TYPE_ALPHA, TYPE_SNR, _SWEEP_SNR = (0.03, 1.0), (20.0, 40.0), 40.0
#: Theorem 2's bound for the paper's multi-sine (`D2_BOUND`).
DDOT_BOUND = D2_BOUND
#: Learner variants, in the order of the tables (`make_learner`).
VARIANTS = ("t2nfs", "integrator", "consequent", "consequent-q-fixed",
            "adaptive")
#: Variants with a type (the reduced learners hold q: type 2 is type 1).
TYPE_VARIANTS = ("t2nfs", "consequent", "consequent-q-fixed")
#: Documented starts of the T2NFS's premises: name -> (centres, lower
#: spreads, upper spreads) of each input's three membership functions
#: ("toolbox" is `flc_blocks.t2nfs`'s default).
STARTS = {"toolbox": ((-0.5, 0.5, 1.5), (0.8, 0.8, 0.8), (1.0, 1.0, 1.0)),
          "symmetric": ((-0.95, 0.05, 1.05), (0.8, 0.8, 0.8),
                        (1.2, 1.2, 1.2)),
          "narrow": ((-0.45, 0.05, 0.55), (0.4, 0.4, 0.4),
                     (0.5, 0.5, 0.5))}


def make_learner(variant, alpha, type2=True):
    """The learner block of a variant of `VARIANTS` at rate ``alpha``."""
    rate = {"alpha": alpha}
    blocks = {"t2nfs": partial(t2nfs, params=rate),
              "integrator": partial(sign_integrator, learn_q=False,
                                    params=rate),
              "consequent": partial(consequent_learner, params=rate),
              "consequent-q-fixed": partial(consequent_learner,
                                            q_rule="fixed", params=rate),
              "adaptive": partial(adaptive_integrator, alpha, learn_q=False)}
    if variant not in blocks:
        raise ValueError(f"variant: must be one of {VARIANTS}, got "
                         f"{variant!r}")
    return blocks[variant](type2=type2)


def start_learner(name, alpha, type2=True):
    """The T2NFS from one of the documented `STARTS`."""
    c, lo, up = (np.asarray(v, dtype=float) for v in STARTS[name])
    return t2nfs(type2=type2, initial={"centres": (c, c),
                                       "sigma_lower": (lo, lo),
                                       "sigma_upper": (up, up)},
                 params={"alpha": alpha})


def _loop(study, learner, noise):
    """FLC-SLDO around ``learner()`` with the study's gains."""
    return build_loop(study.design("flc-sldo", learner=learner()),
                      noise=noise)


def cases(study, variants=VARIANTS, type_variants=TYPE_VARIANTS,
          type_alphas=TYPE_ALPHA):
    """The three parts' loops and runs."""
    if study.dt:
        raise ValueError("study: the learner study runs continuous loops; "
                         f"got dt = {study.dt}")
    bad = (set(variants) | set(type_variants)) - set(VARIANTS)
    if bad:
        raise ValueError(f"variants: choose from {VARIANTS}, got "
                         f"{sorted(bad)}")
    late, mse = windows(study)[3], mse_dhat(study)

    def sweep(r, _):
        y, names = r.outputs, r.state_labels or []
        rc, rn = m.rms(y["tau_c"][late]), m.rms(y["tau_n"][late])
        return {"rms_tau_c_late": rc, "rms_tau_n_late": rn,
                "takeover_ratio": rc / rn if rn > 0 else math.inf,
                "max_x1_late": m.peak(y["x1"][late]), "peak_u": m.peak(y["u"]),
                "peak_u_late": m.peak(y["u"][late]), "mse_dhat": mse(r, _),
                "guard_time": float(y["guard_time"][-1]),
                "alpha_end": float(r.states[names.index(
                    "obs_learner_alpha")][-1])
                if "obs_learner_alpha" in names else None}

    def start(r, _):
        y = r.outputs
        return {"rms_tau_c_late": m.rms(y["tau_c"][late]),
                "rms_tau_n_late": m.rms(y["tau_n"][late]),
                "moving": float(np.mean(np.abs(np.diff(y["q"])) > 1e-9)),
                "tau_n_min": float(y["tau_n"].min()),
                "tau_n_max": float(y["tau_n"].max()),
                "x1_end": float(y["x1"][-1]),
                "max_x1_late": m.peak(y["x1"][late])}
    n, out = study.study_seeds, []
    for v in variants:
        out += [Case({"part": "sweep", "variant": v, "alpha": a}, partial(
            _loop, study, partial(make_learner, v, a), True),
            snr=(_SWEEP_SNR,), seeds=n, measure=sweep, noise_measure=mse,
            states=v == "adaptive", stage=f"learner sweep, {v}")
            for a in study.learner_alphas]
    for v in type_variants:
        for a in type_alphas:
            head = {"part": "types", "variant": v, "alpha": a}
            out += [Case(head | {"type": f"type{1 + t2}"}, partial(
                _loop, study, partial(make_learner, v, a, t2), True),
                free=not t2, snr=TYPE_SNR, seeds=n, measure=mse,
                power=head | {"type": "type1"} if t2 else None,
                stage=f"learner, type 2 against type 1, {v}")
                for t2 in (False, True)]
    v = study.value
    return out + [Case({"part": "starts", "start": s}, partial(
        _loop, study, partial(start_learner, s, v("alpha"), v("type2")),
        False), measure=start, stage="learner, its unstated start")
        for s in STARTS]


def rows(study, results):
    """Rows with ``part`` "sweep" (a variant and alpha), "types" (a
    variant, alpha and SNR) and "starts" (a start); ``diverged`` 1 where
    the noise-free run stopped at a non-finite value."""
    window = f"{study.late[0]:g}-{study.late[1]:g} s"
    n, out = study.study_seeds, []
    for res in results:
        lab = res.labels
        if lab["part"] == "sweep":
            row = {"part": "sweep", "variant": lab["variant"],
                   "alpha": lab["alpha"],
                   "above_bound": int(lab["alpha"] > DDOT_BOUND),
                   "late_window": window}
            got = res.noisy.get(_SWEEP_SNR, [])
            out.append(row | {"diverged": 1} if res.free is None else
                       row | res.free | ci("mse_40db", got) | {
                           "noise_seeds": n,
                           "noise_diverged": survivors(got)[1],
                           "diverged": 0})
        elif lab["part"] == "types" and lab["type"] == "type2":
            head = {k: lab[k] for k in ("part", "variant", "alpha")}
            one = find(results, **head, type="type1")
            for snr in TYPE_SNR:
                row = head | {"snr_db": snr, "seeds": n}
                if one.power is None:
                    out.append(row | {"diverged": 1})
                    continue
                got = {"type1": one.noisy[snr], "type2": res.noisy[snr]}
                row |= dict(zip(("sigma_x1", "sigma_x2"),
                                sigma(one.power, snr)))
                for tag, vals in got.items():
                    row |= spread(f"{tag}_mse", vals,
                                  diverged=f"{tag}_diverged")
                out.append(row | improvement(
                    got["type1"], got["type2"], row["type1_mse_mean"])
                    | {"diverged": 0})
        elif lab["part"] == "starts":
            f, (c, lo, up) = res.free, STARTS[lab["start"]]
            tc, tn = f["rms_tau_c_late"], f["rms_tau_n_late"]
            out.append({
                "part": "starts", "start": lab["start"],
                "centres": ", ".join(f"{x:g}" for x in c),
                "spreads": f"{lo[0]:g} / {up[0]:g}",
                "alpha": study.value("alpha"), "rms_tau_c_late": tc,
                "rms_tau_n_late": tn, "takes_over": "yes" if tn > tc else "no",
                "q_moving_pct": 100 * f["moving"],
                "q_adapts": "yes" if f["moving"] > 0.5 else "no"}
                | {k: f[k] for k in ("tau_n_min", "tau_n_max", "x1_end",
                                     "max_x1_late")}
                | {"late_window": window})
    return out


def learner_study(study, progress=None, **parts):
    """The learner study's rows for a study's settings; ``parts``: the
    ``variants``, ``type_variants``, ``type_alphas`` of `cases`."""
    return run_part(Part(NAME, partial(cases, **parts), rows, markdown),
                    study, progress)


def start_dependence(rows):
    """criterion ("takes_over", "q_adapts") -> {start: verdict}."""
    starts = [r for r in rows if r["part"] == "starts"]
    return {k: {r["start"]: r[k] for r in starts}
            for k in ("takes_over", "q_adapts")}


def markdown(rows, study=None):
    """The file learner.md: the three parts as tables."""
    part = {p: [r for r in rows if r["part"] == p]
            for p in ("sweep", "types", "starts")}
    sweep, starts = part["sweep"], part["starts"]
    out = [f"# {TITLE}\n",
           (configuration(study) + "\n") if study is not None else "",
           f"## Learning rate across Theorem 2's bound (d''* = "
           f"{DDOT_BOUND:g})\n",
           f"Late window {sweep[0]['late_window'] if sweep else ''} (the "
           "multi-sine's last three quarters); takeover when RMS tau_c / "
           "RMS tau_n < 1.\n",
           table(sweep, [
               ("variant", "variant"), ("alpha", "alpha"),
               ("alpha > d''*", lambda r: "yes" if r["alpha"] > DDOT_BOUND
                else "no"),
               ("RMS tau_c", "rms_tau_c_late", 3),
               ("RMS tau_n", "rms_tau_n_late"), ("ratio", "takeover_ratio"),
               ("max abs x1 (late)", "max_x1_late"),
               ("peak abs u", "peak_u"), ("peak abs u (late)", "peak_u_late"),
               ("MSE dhat 40 dB (95 % CI)",
                lambda r: ci_text(r, "mse_40db", 4, 3)),
               ("guard time [s]", "guard_time"),
               ("alpha at end", "alpha_end")])]
    if part["types"]:
        out += ["\n## Type 2 against type 1 (same noise for both; "
                "improvement = (type 1 - type 2) / type 1, paired over "
                "seeds)\n", table(part["types"], [
                    ("variant", "variant"), ("alpha", "alpha"),
                    ("SNR (dB)", "snr_db"), ("seeds", "seeds"),
                    ("type-1 MSE (95 % CI)",
                     lambda r: ci_text(r, "type1_mse", 4, 3)),
                    ("type-2 MSE (95 % CI)",
                     lambda r: ci_text(r, "type2_mse", 4, 3)),
                    ("improvement % (95 % CI)", lambda r: ci_text(
                        r, "improvement", 3, mean="improvement_pct")),
                    ("diverged (t1/t2)",
                     lambda r: f"{cell(r.get('type1_diverged'))}"
                               f"/{cell(r.get('type2_diverged'))}")])]
    if starts:
        same = {k: "depends on the start" if len(set(v.values())) > 1
                else "is the same from every start"
                for k, v in start_dependence(rows).items()}
        out += [
            "\n## The learner's unstated start\n",
            "The paper gives only q(0) = 0.5.  FLC-SLDO noise-free at alpha "
            f"= {starts[0]['alpha']:g} from three documented starts of the "
            "T2NFS's centres and spreads (`STARTS`; the same for both "
            "inputs, consequents 0): the takeover criterion (RMS tau_n > "
            f"RMS tau_c over {starts[0]['late_window']}) and \"q adapts\" "
            "(q changes in > 50 % of the steps) of REPORT.md's claims.  "
            f"The takeover verdict {same['takes_over']}; the \"q adapts\" "
            f"verdict {same['q_adapts']}.\n",
            table(starts, [
                ("start", "start"), ("centres", "centres"),
                ("spreads lower / upper", "spreads"),
                ("RMS tau_c", "rms_tau_c_late"),
                ("RMS tau_n", "rms_tau_n_late"),
                ("takes over", "takes_over"),
                ("q changes in % of steps", "q_moving_pct"),
                ("q adapts", "q_adapts"), ("tau_n min", "tau_n_min"),
                ("tau_n max", "tau_n_max"), ("x1 at the end", "x1_end"),
                ("max abs x1 (late)", "max_x1_late")])]
    return "\n".join(out)


def figure(rows, study=None, results=None):
    """Takeover ratio and late max |x1| against alpha (log x), one line per
    variant, Theorem 2's bound d''* marked."""
    import matplotlib.pyplot as plt
    sweep = [r for r in rows if r["part"] == "sweep" and not r["diverged"]]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
    for i, v in enumerate(dict.fromkeys(r["variant"] for r in sweep)):
        rs = sorted((r for r in sweep if r["variant"] == v),
                    key=lambda r: r["alpha"])
        for ax, key in zip(axes, ("takeover_ratio", "max_x1_late")):
            ax.plot([r["alpha"] for r in rs], [r[key] for r in rs],
                    label="adaptive (x: alpha(0))" if v == "adaptive" else v,
                    **design_style(i, headline=v == "t2nfs"))
    window = sweep[0]["late_window"] if sweep else ""
    axes[0].axhline(1.0, color="grey", lw=0.8, ls=":")
    axes[0].set(ylabel=f"RMS tau_c / RMS tau_n ({window})", yscale="log")
    axes[1].set_ylabel(f"max |x1| ({window})")
    for ax in axes:
        ax.axvline(DDOT_BOUND, color="k", ls="--", lw=1,
                   label=f"d''* = {DDOT_BOUND:g}")
        ax.set(xscale="log", xlabel="alpha")
        ax.grid(True, which="both", alpha=0.3)
    legend_outside(axes[1])
    fig.suptitle("FLC-SLDO: the learner across Theorem 2's bound\n"
                 + subtitle(study or Study(), ("flc-sldo",), 130)
                 + " Each line is a learner variant.", fontsize=9)
    fig.tight_layout()
    return {"fig_learner.png": fig}


#: What re-judging the learner study's claims at alpha = 1 says.
_SWEPT = "the learner study sweeps alpha itself"


def takeover_from(rows, study=None):
    """Theorem 2 and Fig. (e): the paper's T2NFS takes over (ratio < 1)
    exactly above the bound; None without its sweep."""
    sweep = sorted((r for r in rows if r["part"] == "sweep"
                    and not r["diverged"]), key=lambda r: r["alpha"])
    own = [r for r in sweep if r["variant"] == "t2nfs"]
    if not own:
        return None

    def start(variant):
        """The smallest alpha from which every larger one takes over."""
        first = None
        for r in (r for r in sweep if r["variant"] == variant):
            first = (first if first is not None else r["alpha"]) \
                if r["takeover_ratio"] < 1 else None
        return first
    holds = all((r["takeover_ratio"] < 1) == (r["alpha"] > DDOT_BOUND)
                for r in own)
    others = "; ".join(f"{v} from {cell(start(v))}" for v in dict.fromkeys(
        r["variant"] for r in sweep) if v != "t2nfs")
    return project_claim(
        f"The T2NFS takes over the estimation signal for alpha above "
        f"Theorem 2's bound d''* = {DDOT_BOUND:g}, not below",
        "Theorem 2, eq (52); Section 4 text; Fig. (e)",
        f"over {own[0]['late_window']}: RMS tau_c / RMS tau_n < 1 exactly "
        f"where alpha > d''*, alpha in "
        f"{', '.join(cell(r['alpha']) for r in own)}",
        f"the T2NFS takes over from alpha = {cell(start('t2nfs'))} on "
        f"(ratio " + ", ".join(f"{cell(r['takeover_ratio'], 3)} at "
                               f"{cell(r['alpha'])}" for r in own) + ")"
        + (f"; other variants: {others}" if others else ""), holds, _SWEPT)


def type2_beats_type1(rows, study=None):
    """Table 1's claim on the learner study's grid: a row per alpha of the
    T2NFS's types part, holding if at every SNR the paired improvement's
    95 % interval is > 0 and the improvement >= 1 %."""
    types = [r for r in rows if r["part"] == "types"
             and r["variant"] == "t2nfs"]
    out = []
    for alpha in dict.fromkeys(r["alpha"] for r in types):
        rs = [r for r in types if r["alpha"] == alpha]
        out.append(project_claim(
            f"At alpha = {cell(alpha)} the type-2 T2NFS's MSE is smaller "
            "than type-1's", "Table 1; Section 4" + (
                "" if alpha == 0.03 else
                " (the paper's table is at alpha = 0.03)"),
            "MSE of dhat over the run, paired over seeds: 95 % interval of "
            "the improvement > 0 and improvement >= 1 %, at every SNR",
            "; ".join(
                f"{cell(r['snr_db'])} dB: diverged" if r["diverged"] else
                f"{cell(r['snr_db'])} dB: type-1 {cell(r['type1_mse_mean'])}"
                f", type-2 {cell(r['type2_mse_mean'])}, improvement "
                f"{cell(r['improvement_pct'], 3)} % (95 % interval "
                f"{cell(r['improvement_ci_low'], 3)} to "
                f"{cell(r['improvement_ci_high'], 3)} %, {r['seeds']} seeds)"
                for r in rs),
            all(not r["diverged"] and r["improvement_ci_low"] > 0
                and r["improvement_pct"] >= 1 for r in rs), _SWEPT))
    return out


#: The claims this study decides.
CLAIMS = (takeover_from, type2_beats_type1)

PART = Part(NAME, cases, rows, markdown, figure, CLAIMS, TITLE)
