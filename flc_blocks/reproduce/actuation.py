"""The designs in a buildable loop (`flc_blocks.actuators`).

The paper's scenario and parameters, each design of `DESIGNS` seeing the
applied input, through sweeps of the actuator limit, sample rate, delay,
resolution, model error and the real plants, the swept value a run-time
parameter.  Per run `_measure`'s metrics and a verdict: diverged, limit
cycle (`verdict`) or stable.
"""

from functools import partial

import numpy as np

from .. import metrics as m
from ..actuators import perturbed_plant
from ..loops import controller
from ..model import paper_model
from .figures import design_style, legend_outside, subtitle
from .report import configuration, markdown_table
from .runner import Case, Part, windows
from .segments import segment_mask
from .study import build_loop

__all__ = ["PART", "NAME", "TITLE", "DESIGNS", "LIMITS", "RATES", "DELAYS",
           "RESOLUTIONS", "MODEL_ERRORS", "X_BOUND", "LC_TOL",
           "QUICK_HORIZON", "PLANT_RATES", "PLANTS", "kinds", "verdict",
           "thresholds", "summary"]

NAME = "actuation"
TITLE = ("The designs in a buildable loop: actuator limit, sampling, "
         "delay, resolution, model error")

#: The designs compared (those `flc_blocks.closed_loop` builds join).
DESIGNS = ("flc-bndo", "flc-sldo", "flc-sldo-hodo", "flc-hodo", "smc-do")
#: Designs run through the limit sweep only, with and without anti-windup.
WINDUP = ("flc-i",)
#: Actuator limits U_max, one grid for all designs.
LIMITS = (1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 15.0, 20.0,
          30.0, 50.0, 100.0, 200.0)
#: Controller sample rates [Hz], each with one sample of delay.
RATES = (1000, 500, 250, 200, 100)
#: Pure delays [samples of 1 ms] at 1 kHz.
DELAYS = (1, 2, 5, 10, 20, 50)
#: Sensor resolutions q of x1 and x2.
RESOLUTIONS = (1e-4, 1e-3, 1e-2, 5e-2)
#: Relative errors of a(x) and of b (a grid of their pairs).
MODEL_ERRORS = (-0.5, -0.25, 0.0, 0.25, 0.5)
#: |x1| beyond which a run counts as diverged.
X_BOUND = 10.0
#: Peak-to-peak x1 [same units] above which a sustained oscillation under
#: constant d counts as a limit cycle.
LC_TOL = 1e-3
#: Real plants' controller periods, in steps of the plant study's own dt,
#: each with one sample of delay (none for the DC motor: its RK4 step is
#: unstable in a sampled loop).
PLANT_RATES = {"supply_vessel": (1, 10, 100)}
#: The real plants of the ``plant`` sweep (`flc_blocks.reproduce.plants`).
PLANTS = ("supply_vessel", "dc_motor")
#: Horizons [s] below this (the quick study's 3 s) thin the sweeps.
QUICK_HORIZON = 10.0
#: An actuator limit no run reaches: the loop equals the ideal one.
_UNLIMITED = 1e12


def kinds():
    """The designs of `DESIGNS` that `flc_blocks.closed_loop` builds."""
    from ..loops import DESIGN_KINDS, KINDS, PEER_KINDS
    return [k for k in DESIGNS if k in KINDS + DESIGN_KINDS + PEER_KINDS]


def _grids(study):
    """The sweeps' values: on a horizon under `QUICK_HORIZON` s (the quick
    study) every other value and the last; rates only those a whole
    number of the study's steps apart."""
    def thin(values):
        values = list(values)
        if study.t_end >= QUICK_HORIZON:
            return values
        return values[::2] + values[-1:] * ((len(values) - 1) % 2)

    h = study.step
    rates = [r for r in RATES if 1 / (r * h) >= 1 - 1e-9 and
             abs(1 / (r * h) - round(1 / (r * h))) < 1e-9 / (r * h)]
    return {"limit": thin(LIMITS), "rate": thin(rates),
            "delay": thin(DELAYS), "resolution": thin(RESOLUTIONS),
            "model": thin(MODEL_ERRORS)}


def verdict(x1):
    """x1's peak-to-peak amplitude over a window of constant d if it is a
    limit cycle (above `LC_TOL`, crossing its mean at least four times, the
    second half's amplitude at least half the first's), else 0.

    Examples
    --------
    >>> t = np.linspace(0, 5, 5001)
    >>> round(verdict(0.01 * np.sin(6 * t)), 4), verdict(np.exp(-t))
    (0.02, 0.0)
    """
    v = np.asarray(x1, dtype=float)
    ptp = float(np.ptp(v))
    if ptp <= LC_TOL:
        return 0.0
    crossings = np.count_nonzero(np.diff(np.sign(v - v.mean())))
    half = v.size // 2
    if crossings >= 4 and np.ptp(v[half:]) >= 0.5 * np.ptp(v[:half]):
        return ptp
    return 0.0


def _measure(masks, limited, limit=False):
    """(measure, failed) of a case: a run's metrics over ``masks`` (late
    window, step segment, windows of constant d for limit cycles); a
    stopped run's message.  The time at the limit (``limited``; NaN
    otherwise): where u and u_a differ, or with ``limit`` where |u_a|
    reaches the run's U_max (its label ``value``)."""
    def measure(r, labels):
        x1, u = r.outputs["x1"], r.outputs["u"]
        ua = r.outputs["ua"] if "ua" in r.output_labels else u
        at = np.abs(ua) >= labels["value"] * (1 - 1e-12) if limit else \
            np.abs(u - ua) > 1e-12 * np.maximum(1.0, np.abs(u))
        got = {"late_max_x1": m.peak(x1[masks["late"]]),
               "step_peak_x1": m.peak(x1[masks["step"]]),
               "effort": m.rms(ua), "peak_ua": m.peak(ua),
               "at_limit_pct": 100.0 * float(np.mean(at)) if limited
               else np.nan,
               "cycle_amplitude": max([verdict(x1[w])
                                       for w in masks["still"]] + [0.0]),
               "beyond_bound": m.peak(x1) > X_BOUND}
        return {k: float(v) for k, v in got.items()} | {"message": None}
    return {"measure": measure,
            "failed": lambda r, _: {"message": r.message}}


def _loop(kind, applied_u, perturbed=False, **hardware):
    """``kind``'s design in a loop with ``hardware`` (`build_loop`), on
    the paper's plant with a model error if ``perturbed``."""
    return build_loop(controller(kind, applied_u=applied_u),
                      plant=perturbed_plant(paper_model()) if perturbed
                      else None, **hardware)


def cases(study):
    """Every design through the sweeps, the real plants, FLC-I with and
    without anti-windup."""
    from . import plants
    T, _, step, late = windows(study)
    (a, b), (_, e), _ = study.segments
    q = (b - a) / 4
    h, grids = study.step, _grids(study)
    real = {"dt": study.dt, "sampled": study.sampled}
    masks = {"late": late, "step": step, "still": [
        segment_mask(T, b - q, b), segment_mask(T, e - q, e)]}
    limited, plain, out = _measure(masks, True), _measure(masks, False), []

    def add(kind, sweep, unit, loop, entries, how=limited, applied=True,
            stage=None, scenario=None, **more):
        out.append(Case({"design": kind, "sweep": sweep, "unit": unit,
                         "applied_u": applied} | more, loop, free=False,
                        sweep=tuple(entries), stage=stage,
                        scenario=scenario, **how))

    def limits(kind, applied, stage, perturbed=False):
        loop = partial(_loop, kind, applied, perturbed, actuator=_UNLIMITED,
                       **real)
        add(kind, "limit", "U_max", loop, [({"value": np.inf},
                                            {"u_max": _UNLIMITED})],
            applied=applied, stage=stage, unlimited=True)
        add(kind, "limit", "U_max", loop, [({"value": u}, {"u_max": u})
                                           for u in grids["limit"]],
            applied=applied)
        return loop

    for kind in kinds():
        loop = limits(kind, True, f"actuation, {kind}", perturbed=True)
        add(kind, "model", "-", loop, [
            ({"value": None, "eps_a": a, "eps_b": b}, {"eps_a": a, "eps_b": b})
            for a in grids["model"] for b in grids["model"]])
        add(kind, "resolution", "q", partial(
            _loop, kind, True, sensor=RESOLUTIONS[0], **real),
            [({"value": q}, {"q_step": q}) for q in grids["resolution"]],
            plain)
        # one program for both: the hold's period and the register's
        # length are run-time parameters
        held = partial(_loop, kind, True, dt=h, rate=1 / h,
                       delay=max(grids["delay"]) * h)
        add(kind, "rate", "Hz", held, [
            ({"value": r}, {"n_hold": float(round(1 / (r * h))),
                            "n_delay": 1.0}) for r in grids["rate"]], plain)
        add(kind, "delay", "ms", held, [
            ({"value": k * h * 1e3}, {"n_hold": 1.0, "n_delay": float(k)})
            for k in grids["delay"]], plain)
    for name in PLANTS:
        setup = plants.setups()[name]
        plant = setup.make()
        T, w = plants.horizon(study, setup)
        f = T[-1] / setup.t_end
        how = _measure({"late": T >= setup.late * f, "still": [],
                        "step": T <= setup.step_end * f}, True, limit=True)
        sc, dt = plants.scenario(plant, T, w), setup.dt
        for kind in plants.kinds(plant):
            p = plants.params(kind, plant, setup)
            runs = {partial(plants.plant_loop, kind, plant,
                            actuator=_UNLIMITED, applied_u=True): [
                ({"value": u, "rate_hz": np.inf}, p | {"u_max": min(
                    u, _UNLIMITED)})
                for u in (np.inf, plant.u_max, plant.u_max / 2)]}
            if name in PLANT_RATES:
                runs[partial(plants.plant_loop, kind, plant, dt=dt,
                             rate=1 / dt, delay=dt, actuator=plant.u_max,
                             applied_u=True)] = [
                    ({"value": plant.u_max, "rate_hz": 1 / (n * dt)},
                     p | {"n_hold": float(n)}) for n in PLANT_RATES[name]]
            for loop, entries in runs.items():
                add(kind, "plant", "U_max", loop, entries, how, plant=name,
                    scenario=sc, stage=f"actuation, real plant: {name}")
    for kind in WINDUP:
        for applied in (True, False):
            limits(kind, applied, f"actuation, {kind} with and without "
                   "anti-windup")
    return out


def rows(study, results):
    """A row per run: design, sweep, the swept value (``value`` in
    ``unit``; ``eps_a``, ``eps_b``), ``applied_u``, the metrics, the
    verdict, the unlimited ``peak_u_free`` on the limit rows."""
    out, free = [], {}
    for res in results:
        lab, key = res.labels, (res.labels["design"], res.labels["applied_u"])
        plant = lab["sweep"] == "plant"
        for (entry, _), got in zip(res.case.sweep, res.sweep):
            row = {k: entry[k] if k == "value" else lab[k] for k in (
                "design", "sweep", "value", "unit", "applied_u")}
            if plant:
                row |= {"plant": lab["plant"], "rate_hz": entry["rate_hz"]}
            failed = "late_max_x1" not in got
            far = failed or got.pop("beyond_bound") > 0
            if plant:
                got.pop("cycle_amplitude", None)
            row |= got | {"verdict": ("diverged" if failed else "finite")
                          if plant else "diverged" if far else
                          "limit cycle" if got["cycle_amplitude"]
                          else "stable"}
            if lab["sweep"] == "model":
                row |= {"eps_a": entry["eps_a"], "eps_b": entry["eps_b"]}
            if lab.get("unlimited"):
                free[key] = np.nan if failed else row["peak_ua"]
            elif lab["sweep"] == "limit":
                row["peak_u_free"] = free[key]
            out.append(row)
    return out


#: Where a design stops being stable: (column of the last stable value,
#: column of the verdict beyond it, sweep, from high to low, applied_u).
_EDGES = (("min_stable_u_max", "below", "limit", True, True),
          ("min_stable_u_max_no_aw", "below_no_aw", "limit", True, False),
          ("min_stable_rate_hz", "slower", "rate", True, True),
          ("max_stable_delay_ms", "longer", "delay", False, True),
          ("max_stable_q", "coarser", "resolution", False, True))


def thresholds(rows):
    """Per design, where it stops being stable (`_EDGES`); the model
    error cells not stable and the worst stable late max |x1| among them.
    """
    out = []
    rows = [r for r in rows if r["sweep"] != "plant"]
    for kind in dict.fromkeys(r["design"] for r in rows):
        mine = [r for r in rows if r["design"] == kind]
        peak = next((r["peak_u_free"] for r in mine
                     if r.get("peak_u_free") is not None), None)
        row = {"design": kind, "peak_u_free": peak}
        for last, beyond, sweep, down, applied in _EDGES:
            row |= {last: None, beyond: None}
            for r in sorted((r for r in mine if r["sweep"] == sweep and
                             r["applied_u"] == applied and
                             np.isfinite(r["value"])),
                            key=lambda r: r["value"], reverse=down):
                if r["verdict"] != "stable":
                    row[beyond] = r["verdict"]
                    break
                row[last] = r["value"]
        model = [r for r in mine if r["sweep"] == "model"]
        ok = [r["late_max_x1"] for r in model if r["verdict"] == "stable"]
        out.append(row | {
            "model_cells_unstable": len(model) - len(ok) if model else None,
            "model_worst_late_max_x1": max(ok) if ok else None})
    return out


def summary(rows, study):
    """REPORT.md's section: where each design stops being stable, and the
    best design for a given actuator, sample rate and resolution.
    """
    cols = ["design", "peak_u_free", "min_stable_u_max", "below",
            "min_stable_rate_hz", "max_stable_delay_ms", "longer",
            "max_stable_q", "model_cells_unstable",
            "model_worst_late_max_x1"]
    return markdown_table(thresholds(rows), cols) + "\n\n" + _ranking(rows)


def _ranking(rows):
    """The best stable design (by late max |x1|, then the runner-up) at
    each actuator limit, rate and resolution, and on each real plant's
    limit and rate, as Markdown."""
    lines = ["Best stable design by late max |x1| (then the runner-up):", ""]
    for sweep, label, down in (("limit", "U_max", True),
                               ("rate", "Hz, one sample late", True),
                               ("resolution", "q", False)):
        for v in sorted({r["value"] for r in rows if r["sweep"] == sweep},
                        reverse=down):
            ranked = sorted(((r["late_max_x1"], r["design"]) for r in rows
                             if r["sweep"] == sweep and r["value"] == v
                             and r["applied_u"] and
                             r["verdict"] == "stable"), key=lambda g: g[0])
            lines.append(f"- {label} = {v:g}: " + (", ".join(
                f"{k} {x:.3g}" for x, k in ranked[:2])
                + ("" if len(ranked) > 1 else " (the only stable one)")
                if ranked else "none stable"))
    real = [r for r in rows if r["sweep"] == "plant"]
    for key in dict.fromkeys((r["plant"], r["value"], r["rate_hz"])
                             for r in real):
        ranked = sorted((r["late_max_x1"], r["design"]) for r in real
                        if (r["plant"], r["value"], r["rate_hz"]) == key
                        and r["verdict"] == "finite")
        rate = "continuous" if key[2] == np.inf else \
            f"{key[2]:g} Hz, one sample late"
        lines.append(f"- {key[0]}, U_max = {key[1]:g}, {rate}: "
                     + (", ".join(f"{k} {x:.3g}" for x, k in ranked[:2])
                        or "none stable"))
    return "\n".join(lines)


#: Columns of the tables in actuation.md.
_COLUMNS = ["design", "value", "late_max_x1", "step_peak_x1", "effort",
            "peak_ua", "at_limit_pct", "verdict"]


def markdown(rows, study):
    """The file actuation.md."""
    parts = ["# The designs in a buildable loop\n",
             configuration(study, DESIGNS) + "\n",
             "The paper's scenario and parameters; the designs see the "
             "applied input (`applied_u=True`; FLC-I's anti-windup) except "
             "in the rows marked `no anti-windup`.  Realization of the "
             f"limit, resolution and model sweeps: {study.realization()}; "
             "the rate and delay sweeps are "
             "sampled loops at a 1 ms plant step.  Late max |x1|: "
             f"{study.late[0]:g}-{study.late[1]:g} s.  Verdicts: diverged "
             f"(|x1| > {X_BOUND:g} or a non-finite state), limit cycle "
             f"(peak-to-peak x1 > {LC_TOL:g} sustained under constant d), "
             "stable.\n", "## Where each design stops being stable\n",
             markdown_table(thresholds(rows)), "",
             _ranking(rows)]
    titles = {"limit": "Actuator limit |u| <= U_max",
              "rate": "Sample rate [Hz], one sample of delay",
              "delay": "Pure delay [ms] at 1 kHz",
              "resolution": "Sensor resolution q",
              "model": "Model error (eps_a, eps_b)",
              "plant": "Real plants: their actuator limit and sample rate"}
    for sweep, title in titles.items():
        got = [r | {"value": r["value"] if sweep != "limit" or
                    r["applied_u"] else f"{r['value']:.4g} (no anti-windup)"}
               for r in rows if r["sweep"] == sweep]
        cols = {"model": ["design", "eps_a", "eps_b"] + _COLUMNS[2:],
                "plant": ["plant", "design", "value", "rate_hz",
                          "late_max_x1", "peak_ua", "at_limit_pct",
                          "verdict"]}.get(sweep, _COLUMNS)
        parts += [f"\n## {title}\n", markdown_table(got, cols)]
    return "\n".join(parts) + "\n"


def figure(rows, study, results=None):
    """Each design's late max |x1| against U_max, the sample period and
    the pure delay; the runs not stable marked in a strip above each
    panel: ``{"fig_actuation.png": fig}``."""
    import matplotlib.pyplot as plt
    fig, grid = plt.subplots(2, 3, figsize=(13, 5.6), sharex="col",
                             gridspec_kw={"height_ratios": [1, 4]})
    panels = [("limit", "actuator limit U_max", False),
              ("rate", "sample period [ms] (one sample of delay)", True),
              ("delay", "pure delay [ms] at 1 kHz", False)]
    lines = list(dict.fromkeys((r["design"], r["applied_u"]) for r in rows
                               if r["sweep"] != "plant"))
    for col, (sweep, label, period) in enumerate(panels):
        strip, ax = grid[0, col], grid[1, col]
        for i, (kind, applied) in enumerate(lines):
            got = sorted((r for r in rows if r["design"] == kind and
                          r["sweep"] == sweep and r["applied_u"] == applied
                          and np.isfinite(r["value"])),
                         key=lambda r: r["value"])
            if not got:
                continue
            x = np.array([1e3 / r["value"] if period else r["value"]
                          for r in got])
            y = np.array([r["late_max_x1"] if r["verdict"] == "stable"
                          else np.nan for r in got], dtype=float)
            name = kind if applied else f"{kind}, no anti-windup"
            style = design_style(i, headline=kind == "flc-sldo") | (
                {} if applied else {"ls": "--", "marker": "s"})
            ax.plot(x, y, label=name, gid=f"{name}:{sweep}", **style)
            bad = [(xx, r["verdict"]) for xx, r in zip(x, got)
                   if r["verdict"] != "stable"]
            strip.plot([b[0] for b in bad], [i] * len(bad), ls="",
                       marker="x", color=style["color"], ms=6)
        for a in (strip, ax):
            a.set_xscale("log")
            a.grid(True, which="both", lw=0.3)
        ax.set_yscale("log")
        ax.set_xlabel(label)
        strip.set_ylim(-0.7, len(lines) - 0.3)
        strip.set_yticks([])
        strip.set_title(label.split(" (")[0], fontsize=9)
    grid[0, 0].set_ylabel("not stable", fontsize=8)
    grid[1, 0].set_ylabel(f"late max |x1| ({study.late[0]:g}-"
                          f"{study.late[1]:g} s), stable runs")
    for col in (1, 2):
        grid[1, col].sharey(grid[1, 0])
    labelled = {}                      # every panel's designs, once
    for ax in grid[1]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            labelled.setdefault(lab, h)
    legend_outside(grid[1, -1], fontsize=8, handles=list(labelled.values()),
                   labels=list(labelled))
    fig.suptitle("The paper's scenario in a buildable loop (x in the strip "
                 "above a panel: a run that diverged or settles in a limit "
                 "cycle, at its value)\n" + subtitle(study, DESIGNS, 170),
                 fontsize=9)
    fig.tight_layout()
    return {"fig_actuation.png": fig}


PART = Part(NAME, cases, rows, markdown, figure, title=TITLE,
            summary=summary)
