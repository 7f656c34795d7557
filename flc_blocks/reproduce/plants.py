"""The designs side by side on real plants (`flc_blocks.plants`).

Each plant runs every design on a disturbance profile of its own scale,
noise-free, with sensor noise (seed ``study.seed``), and with the noise
and the actuator limit ``u_max`` in the loop; the gains by `design`, the
SLDO designs with three learners (`_LEARNERS`).
"""

import math
import re
from dataclasses import dataclass
from functools import partial

import numpy as np

from .. import metrics as m
from ..controllers import pole_placement
from ..loops import DESIGN_KINDS, KINDS as _KINDS
from ..plants import dc_motor, supply_vessel, \
    supply_vessel_neglected_force
from ..signals import paper_time, step
from .ablation import OFF
from .figures import legend_outside, small_multiples
from .report import markdown_table
from .runner import Case, Part, Scenario, run_part
from .study import build_loop

__all__ = ["PART", "NAME", "TITLE", "COLUMNS", "DESIGNS", "design",
           "vessel_current", "motor_load", "plant_study", "kinds",
           "plant_loop", "setups", "scales", "horizon"]

NAME = "plants"
TITLE = "The designs on real plants"

#: Columns of plants.md.
COLUMNS = ["plant", "kind", "learner", "noise", "limit", "rms_x1",
           "x1_step_end", "max_x1_late", "peak_u", "rms_u", "effort",
           "over_limit_pct", "peak_xi1", "diverged"]

#: The runs of each design: (sensor noise, actuator limit in the loop).
_VARIANTS = ((False, False), (True, False), (True, True))

#: The learner settings of a design with one: the T2NFS scaled by the
#: rule, on its signals scaled to the paper's units, switched off (`OFF`).
_LEARNERS = dict.fromkeys(("flc-sldo", "flc-sldo-hodo"),
                          ("t2nfs", "scaled", "off"))

#: The designs compared (those `flc_blocks.closed_loop` builds, `kinds`).
DESIGNS = ("flc", "flc-i", "flc-bndo", "flc-sldo", "flc-sldo-hodo",
           "flc-hodo")

#: Time exponent of each parameter (a rate ``1``, a time ``-1``), and
#: whether it also scales with the disturbance.
_SCALING = {"wo": (1, False), "wf": (1, False), "zeta": (0, False),
            "eta": (-1, False), "tau_lag": (-1, False), "t_aw": (-1, False),
            "alpha": (2, True), "sgn_delta": (1, True), "u_max": (0, False),
            "xi1_scale": (1, True), "xi2_scale": (2, True),
            "tau_scale": (1, True)}
#: The learner's parameters with its signals scaled to the paper's units
#: (`flc_blocks.sldo.learner_scaling`): alpha a rate, sgn_delta a number.
_SCALED_LEARNER = {"alpha": (1, False), "sgn_delta": (0, False)}


def _exponent(name, scaled=False):
    """(time exponent, scales with d) of a parameter that is not a gain:
    from `_SCALING`, or for an observer's gain row (the BNDO's ``l<k>``,
    ``l<j>_<k>``, the higher-order observer's ``<a-h><i>[_<j>]``) from its
    units."""
    channel = re.fullmatch(r"(.+)_\d+", name)    # channel j's SLDO
    base = channel[1] if channel and channel[1] in _SCALING else name
    if scaled and base in _SCALED_LEARNER:
        return _SCALED_LEARNER[base]
    if base in _SCALING:
        return _SCALING[base]
    row = re.fullmatch(r"l(\d+)(?:_(\d+))?", name)
    if row:
        j, k = (int(row[1]), int(row[2])) if row[2] else (1, int(row[1]))
        return j - k + 1, False
    row = re.fullmatch(r"([a-h])(\d+)(?:_(\d+))?", name)
    if row:
        k, i, j = ord(row[1]) - ord("a") + 1, int(row[2]), int(row[3] or 1)
        return i + 1 + j - k, False
    raise ValueError(f"design: no time scaling known for the parameter "
                     f"{name!r}")


#: The paper's step and natural frequency, the references of the scaling.
_PAPER_STEP, _PAPER_W = 0.5, math.sqrt(3.0)


@dataclass(frozen=True)
class _Setup:
    """A plant's study: its factory and profile, the bandwidth [rad/s], the
    physical disturbance's scale (its unit: m/s, N m), the horizon and step
    [s], the end of the first constant disturbance and the start of the
    late window [s].  Every run starts at rest at the origin."""
    make: object
    profile: object
    bandwidth: float
    scale: float
    t_end: float
    dt: float
    step_end: float
    late: float


def setups():
    """Each plant's study: name -> its setup."""
    return {"supply_vessel": _Setup(supply_vessel, vessel_current, 0.1, 0.5,
                                    1800.0, 0.05, 600.0, 1350.0),
            "dc_motor": _Setup(dc_motor, motor_load, 250.0, 0.02,
                               0.6, 1e-5, 0.2, 0.45)}


def scales(plant, setup):
    """The disturbance's scale in each chain-form channel, |c_j| w."""
    return {j: abs(c) * setup.scale
            for j, c in plant.channel_factors.items()}


def kinds(plant=None):
    """The designs of `DESIGNS` that `flc_blocks.closed_loop` builds (for
    ``plant``'s model, if given)."""
    out = []
    for kind in (k for k in DESIGNS if k in _KINDS + DESIGN_KINDS):
        try:
            if plant is not None:
                plant_loop(kind, plant)          # a ValueError: not built
        except ValueError:
            continue
        out.append(kind)
    return out


def design(kind, plant, bandwidth, scale, **loop):
    """The run-time parameters of ``kind`` for a plant: the poles all at
    ``-bandwidth``, every other parameter the paper's, time-scaled; alpha
    and sgn_delta also by the disturbance's ``scale`` (a number, or
    ``{channel: scale}``); ``**loop``: `plant_loop`'s keywords.

    Examples
    --------
    >>> p = design("flc-bndo", supply_vessel(), 0.1, 0.5)
    >>> {k: round(v, 4) for k, v in sorted(p.items())}
    {'k1': 0.01, 'k2': 0.2, 'l1': 0.2887, 'l2': 0.0}
    """
    sigma = bandwidth / _PAPER_W
    p = {k: v for k, v in plant_loop(kind, plant, **loop).params.items()
         if k not in plant.params}
    gains = [k for k in p if re.fullmatch(r"k\d+", k)]
    scales = scale if isinstance(scale, dict) else \
        dict.fromkeys(plant.channels, scale)
    scaled = any(k.startswith("tau_scale") for k in p)
    out = {}
    for k, v in p.items():
        if k not in gains and k != "ki":
            e, by_d = _exponent(k, scaled)
            out[k] = v * sigma ** e
            if by_d:                        # alpha, sgn_delta (_j)
                j = re.fullmatch(r".+_(\d+)", k)
                out[k] *= scales[int(j[1]) if j else plant.channels[0]] / \
                    _PAPER_STEP
    out |= pole_placement(np.full(len(gains) + ("ki" in p), -bandwidth),
                          integral="ki" in p)
    return out


def vessel_current(T):
    """The vessel study's current [m/s]: 0.3 m/s from 150 s, a ramp to
    0.6 m/s over 600-900 s, held, and 0.5 + 0.1 cos(2 pi (t - 1200) / 300) from
    1200 s.

    Examples
    --------
    >>> vessel_current([0.0, 300.0, 750.0, 1000.0, 1275.0]).round(3).tolist()
    [0.0, 0.3, 0.45, 0.6, 0.5]
    """
    T = np.asarray(T, dtype=float)
    ramp = 0.3 * np.clip((T - 600.0) / 300.0, 0.0, 1.0)
    wave = 0.5 + 0.1 * np.cos(2 * np.pi * (T - 1200.0) / 300.0)
    return np.where(T < 1200.0, step(T, 150.0, 0.3) + ramp, wave)


def motor_load(T):
    """The DC-motor study's load torque [N m]: 0.02 N m from 0.05 s, a
    ramp to 0.04 N m over 0.2-0.3 s, held, and 0.03 + 0.01 cos(2 pi 5 (t -
    0.4)) from 0.4 s.

    Examples
    --------
    >>> motor_load([0.0, 0.1, 0.25, 0.35, 0.5]).round(4).tolist()
    [0.0, 0.02, 0.03, 0.04, 0.02]
    """
    T = np.asarray(T, dtype=float)
    ramp = 0.02 * np.clip((T - 0.2) / 0.1, 0.0, 1.0)
    wave = 0.03 + 0.01 * np.cos(2 * np.pi * 5.0 * (T - 0.4))
    return np.where(T < 0.4, step(T, 0.05, 0.02) + ramp, wave)


def plant_loop(kind, plant, learner="t2nfs", *, noise=False, actuator=None,
               applied_u=False, dt=0, rate=None, delay=None):
    """A loop of ``kind`` designed on and run with ``plant``: the SLDO
    kinds' T2NFS on its signals scaled if ``learner`` is "scaled"; the
    other keywords as `flc_blocks.reproduce.study.build_loop` takes them.
    """
    from ..loops import controller
    from ..sldo import scaled_learner
    sldo = kind in ("flc-sldo", "flc-sldo-hodo", "smc-sldo")
    ctrl = controller(kind, plant, applied_u=applied_u,
                      learner=scaled_learner() if sldo and
                      learner == "scaled" else None)
    return build_loop(ctrl, noise=noise, actuator=actuator, delay=delay,
                      dt=dt, rate=rate)


def horizon(study, setup):
    """The plant's time grid, shortened as the study's is (``--quick``),
    and its disturbance profile compressed onto it."""
    n = max(60, int(round(setup.t_end * min(1.0, study.t_end / 60.0)
                          / setup.dt)))
    T = paper_time(n * setup.dt, setup.dt)
    return T, setup.profile(T * (setup.t_end / T[-1]))


def scenario(plant, T, w, noise=None):
    """The plant's inputs by name (`RealPlant.inputs`), from rest."""
    return Scenario(T, plant.inputs(w, noise), (0.0,) * plant.order)


def params(kind, plant, setup, learner="t2nfs", **loop):
    """The run-time parameters of ``kind`` on ``plant`` (`design`), the
    learner off (``learner="off"``) if asked."""
    p = design(kind, plant, setup.bandwidth, scales(plant, setup),
               learner=learner, **loop)
    if learner == "off":
        p |= {k: OFF for k in p if re.fullmatch(r"alpha(_\d+)?", k)}
    return p


def _measure(plant, setup, T, keep):
    f = T[-1] / setup.t_end
    step_end = np.searchsorted(T, setup.step_end * f) - 1
    late = T >= setup.late * f

    def measure(r, _):
        x1, u = r.outputs["x1"], r.outputs["u"]
        xi = [r.outputs[s] for s in r.output_labels
              if re.fullmatch(r"xi1(_\w+)?", s)]
        row = {"rms_x1": m.rms(x1), "x1_step_end": float(x1[step_end]),
               "max_x1_late": m.peak(x1[late]), "peak_u": m.peak(u),
               "rms_u": m.rms(u),
               "effort": float(np.sum(np.abs(u[1:]) * np.diff(T))),
               "over_limit_pct": 100.0 * float(np.mean(np.abs(u) >
                                                       plant.u_max)),
               "diverged": 0} | ({"peak_xi1": max(m.peak(x) for x in xi)}
                                 if xi else {})
        return (row, x1, u) if keep else (row,)
    return measure


def cases(study):
    """Every plant, design, learner and variant: one run each."""
    out = []
    for name, setup in setups().items():
        plant = setup.make()
        T, w = horizon(study, setup)
        noise = np.random.default_rng(study.seed).standard_normal(
            (plant.order, T.size)) * np.asarray(plant.noise)[:, None]
        for kind in kinds(plant):
            for learner in _LEARNERS.get(kind, "-"):
                for noisy, limit in _VARIANTS:
                    real = {"actuator": plant.u_max, "applied_u": True} \
                        if limit else {}
                    out.append(Case(
                        {"plant": name, "kind": kind, "learner": learner,
                         "noise": noisy, "limit": limit},
                        partial(plant_loop, kind, plant, learner,
                                noise=noisy, **real),
                        params(kind, plant, setup, learner, **real),
                        measure=_measure(plant, setup, T, not noisy),
                        scenario=scenario(plant, T, w,
                                          noise if noisy else None),
                        stage=f"real plant: {name}"))
    return out


def rows(study, results):
    """One row per plant, kind, learner and variant (`COLUMNS`);
    ``diverged`` 1 where the run stopped at a non-finite value."""
    out = []
    for res in results:
        lab = res.labels
        head = {"plant": lab["plant"], "kind": lab["kind"],
                "noise": "sensors" if lab["noise"] else "none",
                "limit": "u_max" if lab["limit"] else "none"}
        out.append(head | (res.free[0] if res.free else {"diverged": 1})
                   | {"learner": lab["learner"]})
    return out


def plant_study(study, progress=None):
    """The plant study's rows (`rows`) for a study's settings."""
    return run_part(PART, study, progress)


def markdown(rows, study):
    """The file plants.md."""
    vessel = setups()["supply_vessel"]
    T = paper_time(vessel.t_end, vessel.dt)
    force = np.abs(supply_vessel_neglected_force(T, vessel_current(T)))
    smooth = force[np.abs(T - 150.0) > 1.0].max()
    damping = supply_vessel().parameters["D11"][0]
    bad = [f"{r['plant']} {r['kind']} (learner {r['learner']}, noise "
           f"{r['noise']}, limit {r['limit']})" for r in rows
           if r["diverged"]]
    return ("# The designs on real plants\n\n"
            "Configuration: each plant's designs (the kind column) placed "
            "at its own bandwidth, " + "; ".join(
                f"{name} {st.bandwidth:g} rad/s, {st.t_end:g} s at a "
                f"{st.dt:g} s step" for name, st in setups().items())
            + " (`flc_blocks.reproduce.plants`); every run from rest at the "
            "origin.\n\n"
            "Each design noise-free, with sensor noise, and with sensor "
            "noise and the actuator limit in the loop (limit u_max; the "
            "designs see the applied input).  Units: x1 in the plant's "
            "position unit (m, rad), u (the command) in its input's (N, "
            "V), effort in those times s; over_limit_pct: samples with the "
            "commanded |u| above the actuator limit (`flc_blocks.plants`).  "
            "x1_step_end: x1 at the end of the first constant "
            "disturbance.\n\n"
            "learner: the SLDO designs' T2NFS as the rule scales its "
            "parameters (t2nfs, the paper's learner); the same T2NFS on "
            "its signals divided by the plant's scales, so that it runs in "
            "the paper's units (scaled, beyond the paper, "
            "`flc_blocks.sldo.learner_scaling`); and switched off (off: "
            f"alpha = {OFF:g} in every channel), the ablation that shows "
            "what the learner does on the plant; peak_xi1: the largest "
            "|xi1| = "
            "|dhat_BN'| an SLDO feeds its learner, whose membership "
            "functions start centred on [-1, 1] with spreads bounded to "
            "[1e-3, 10] (the paper's scale, `flc_blocks.t2nfs`).  "
            + (f"Diverged (a state not finite, the run stopped): "
               f"{'; '.join(bad)}." if bad else "No run diverged.")
            + "\n\n"
            f"Supply vessel: the surge force the model neglects for the "
            f"varying current, m dVc/dt, is at most {smooth / 1e3:.3g} kN "
            f"away from the step (an impulse there), against the holding "
            f"thrust D11 Vc of {0.3 * damping / 1e3:.3g}-"
            f"{0.6 * damping / 1e3:.3g} kN.\n\n"
            + markdown_table(rows, COLUMNS))


def figure(rows, study, results):
    """Each plant's designs noise-free, a row of panels each: x1, and u
    (symlog when it passes the actuator limit)."""
    figs, styles = {}, {"-": "-", "t2nfs": "-", "scaled": "--", "off": ":"}
    for name, setup in setups().items():
        plant = setup.make()
        T, w = horizon(study, setup)
        mine = [r for r in results if r.labels["plant"] == name
                and not r.labels["noise"]]
        designs = list(dict.fromkeys(r.labels["kind"] for r in mine))
        fig, axes = small_multiples(2 * len(designs) + 2, 2, (5.6, 1.75))
        axes[0].plot(T, w, color="k")
        axes[0].set_title(f"the disturbance: {plant.disturbance}",
                          fontsize=9)
        axes[1].set_visible(False)
        for i, kind in enumerate(designs):
            ax_x, ax_u = axes[2 + 2 * i], axes[3 + 2 * i]
            gone, own = [], "C3" if kind == "flc-sldo" else f"C{i}"
            for res in (r for r in mine if r.labels["kind"] == kind):
                learner = res.labels["learner"]
                if res.free is None:
                    gone.append(f"learner {learner}")
                    continue
                style = {"ls": styles[learner], "lw": 1.4, "color": {
                    "scaled": "k", "off": "0.45"}.get(learner, own),
                    "label": kind if learner == "-" else f"learner {learner}"}
                ax_x.plot(T, res.free[1], **style)
                ax_u.plot(T, res.free[2], **style)
            ax_x.set_title(kind + (f" (diverged: {', '.join(gone)})"
                                   if gone else ""), fontsize=9)
            ax_x.set_ylabel(plant.state_doc[0].split(": ")[1], fontsize=8)
            ax_u.set_ylabel(plant.u, fontsize=8)
            if max([m.peak(ln.get_ydata()) for ln in ax_u.get_lines()]
                   + [0.0]) > plant.u_max:
                ax_u.set_yscale("symlog", linthresh=plant.u_max / 10)
            for s in (1, -1):
                ax_u.axhline(s * plant.u_max, color="r", lw=0.8, ls="--")
            if kind in _LEARNERS:
                legend_outside(ax_u, fontsize=7)
        for ax in axes:
            ax.grid(True, lw=0.4)
        for ax in axes[-2:]:
            ax.set_xlabel("time [s]")
        fig.suptitle(f"{plant.name}, noise-free: x1 (left) and u (right; red:"
                     f" the actuator limit ±{plant.u_max:.3g})\na u beyond "
                     "the limit on a scale linear within a tenth of it, "
                     "logarithmic beyond: nothing clipped\nConfiguration: "
                     f"each design placed at {setup.bandwidth:g} rad/s, a "
                     f"{setup.dt:g} s step, from rest at the origin",
                     fontsize=9)
        fig.tight_layout()
        figs[f"plants_{name}.png"] = fig
    return figs


PART = Part(NAME, cases, rows, markdown, figure, title=TITLE)
