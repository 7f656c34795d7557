"""The runner: a study (`Part`) is a list of `Case`, data that
`run_cases` makes through `flc_blocks.simulate_batch`, a `Result` each.  A
run that stops at a non-finite value is diverged: its measure None,
counted, never averaged.
"""

import time
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from .. import metrics as m
from .progress import Progress
from .report import claim_row
from .segments import segment_mask
from .simulation import ci, normal, paired_improvement, scenario, sigma

__all__ = ["Case", "Scenario", "Result", "Part", "count", "run_cases",
           "run_part", "find", "find_row", "program_key", "controller_cases",
           "run_controllers", "windows", "mse_dhat", "spread", "improvement",
           "survivors", "project_claim"]

_SEEN = set()          # programs run in this process (compiled or loaded)


@dataclass(frozen=True, eq=False)
class Scenario:
    """A time grid and inputs other than the paper's: ``signals`` input
    name -> values (others zero), ``x0``, ``hold`` (``input_hold``)."""

    T: np.ndarray
    signals: dict
    x0: tuple
    hold: str = "linear"


@dataclass(frozen=True, eq=False)
class Case:
    """One loop of a study and its runs: ``labels`` (for `find`),
    ``loop()`` (cases sharing the callable share the system), ``params``
    (of every run); a noise-free run (``free``), one per ``sweep`` entry
    (labels, parameters), ``seeds`` at each SNR of ``snr`` (dB), scaled by
    the channel powers of the case labelled ``power`` (its own by
    default).  Each run's ``measure(response, labels)`` (the response by
    default; ``noise_measure`` for the noise runs, ``failed`` for a run
    that stopped).  ``scenario`` replaces the paper's, ``states`` keeps the
    states, ``stage`` is shown when the case starts."""

    labels: dict
    loop: object
    params: dict = None
    free: bool = True
    sweep: tuple = ()
    snr: tuple = ()
    seeds: int = 0
    power: dict = None
    measure: object = None
    noise_measure: object = None
    failed: object = None
    scenario: Scenario = None
    states: bool = False
    stage: str = None

    @property
    def runs(self):
        """The runs the case makes."""
        return int(self.free) + len(self.sweep) + len(self.snr) * self.seeds


@dataclass(eq=False)
class Result:
    """What a `Case` gave: ``free`` the noise-free run's measure, ``power``
    its channel powers, ``sweep`` a measure per entry, ``noisy`` SNR -> a
    measure per seed."""

    case: Case
    free: object = None
    power: tuple = None
    sweep: list = field(default_factory=list)
    noisy: dict = field(default_factory=dict)

    @property
    def labels(self):
        return self.case.labels


@dataclass(frozen=True)
class Part:
    """One study: ``name`` (its files ``name.csv``, ``name.md``),
    ``cases(study)``, ``rows(study, results)`` (the table),
    ``markdown(rows, study)``, and optionally ``figure(rows, study,
    results) -> {file: figure}``, ``claims`` (``claim(rows, study) -> row,
    rows or None``), the ``title`` of its section in REPORT.md and
    ``summary(rows, study)``, Markdown under it."""

    name: str
    cases: object
    rows: object
    markdown: object
    figure: object = None
    claims: tuple = ()
    title: str = None
    summary: object = None


def count(cases):
    """The runs ``cases`` make."""
    return sum(c.runs for c in cases)


def find(results, **labels):
    """The first result whose case has ``labels``, or None."""
    return next((r for r in results if all(
        r.labels.get(k) == v for k, v in labels.items())), None)


def find_row(rows, **match):
    """The first row whose entries equal ``match``, or None."""
    return next((r for r in rows if all(
        r.get(k) == v for k, v in match.items())), None)


def program_key(loop):
    """What tells two loops' programs apart for the time left."""
    return (loop.name, loop.nstates, loop.ninputs, loop.dt,
            tuple(loop.output_labels))


def windows(study):
    """The scenario's time grid and d, and the masks of the step's segment
    [t1, t2) and of the late window (`Study.late`)."""
    T, d = scenario(study)
    return T, d, segment_mask(T, *study.switches), \
        segment_mask(T, *study.late, last=True)


def mse_dhat(study):
    """The measure ``(response, labels) -> MSE of dhat against d``."""
    d = scenario(study)[1]
    return lambda r, _: m.mse(r.outputs["dhat"], d)


def survivors(values):
    """The values of the runs that did not stop (not None), and how many
    stopped."""
    ok = [v for v in values if v is not None]
    return ok, len(values) - len(ok)


def spread(name, values, mean=None, diverged=None):
    """The interval columns of ``values`` (`ci`) and the runs that stopped,
    ``diverged`` (``<name>_diverged`` by default)."""
    return ci(name, values, mean) | {
        diverged or f"{name}_diverged": survivors(values)[1]}


def improvement(first, second, base, name="improvement",
                mean="improvement_pct"):
    """`paired_improvement` as columns: ``mean``, ``<name>_ci_low``,
    ``<name>_ci_high``."""
    return dict(zip((mean, f"{name}_ci_low", f"{name}_ci_high"),
                    paired_improvement(first, second, base)))


def project_claim(claim, evidence, criterion, measured, holds, theory):
    """A claim of this project's studies that involves the learner, with
    what re-judging it at alpha = 1 says (``theory``)."""
    return claim_row(claim, evidence, criterion, measured, holds, True,
                     "project") | {"at_theory_alpha": theory}


def controller_cases(study, kinds=None, stage=None):
    """The study's controllers (or ``kinds``) noise-free, each keeping its
    response."""
    return [Case({"kind": k}, partial(study.loop, k), stage=stage)
            for k in kinds or study.controllers]


def run_controllers(study, progress=None, controllers=None):
    """kind -> response of the study's controllers (or ``controllers``)."""
    return {r.labels["kind"]: r.free for r in run_cases(
        study, controller_cases(study, controllers), progress)}


def run_part(part, study, progress=None):
    """A study's rows: ``part.rows(study, run_cases(...))``."""
    return part.rows(study, run_cases(study, part.cases(study), progress))


def run_cases(study, cases, progress=None, loops=None):
    """The `Result` of each case, in order (``loops``: ``case.loop`` -> its
    system, built already); ``progress`` is told each run and stage."""
    progress = progress or Progress(1, mode="off")
    T, d = scenario(study)
    paper = Scenario(T, {"d": d}, study.value("x0"), study.input_hold)
    loops = {} if loops is None else loops
    out, shown = [], None
    for case in cases:
        if case.stage and case.stage != shown:
            progress.stage(shown := case.stage)
        if case.loop not in loops:
            loops[case.loop] = case.loop()
        loop, sc, res = loops[case.loop], case.scenario or paper, Result(case)
        zero = np.zeros_like(sc.T, dtype=float)     # an input not named
        fixed = np.vstack([np.broadcast_to(sc.signals.get(n, zero),
                                           sc.T.shape)
                           for n in loop.input_labels])
        if case.free:
            try:
                res.free, r = _batch(loop, sc, [fixed], case.params, case,
                                     [{}], progress, keep=True)[0]
            except FloatingPointError as err:
                raise FloatingPointError(f"{case.labels}: {err}") from err
            if r is not None and "n1" in loop.input_labels:
                res.power = (m.mse(r.outputs["x1"]), m.mse(r.outputs["x2"]))
        if case.sweep:
            res.sweep = [v for v, _ in _batch(
                loop, sc, [fixed] * len(case.sweep),
                [(case.params or {}) | p for _, p in case.sweep], case,
                [lab for lab, _ in case.sweep], progress)]
        if case.snr:
            power = res.power if case.power is None else \
                find(out, **case.power).power
            if power is None:                  # the noise-free run diverged
                progress.skip(len(case.snr) * case.seeds)
                out.append(res)
                continue
            runs = [(s, i) for s in case.snr for i in range(case.seeds)]
            scale = {s: sigma(power, s) for s in case.snr}

            def noisy(j):
                s, i = runs[j]
                z = normal(study, i, T.size)
                return np.vstack([fixed[0], scale[s][0] * z[0],
                                  scale[s][1] * z[1]])
            got = _batch(loop, sc, noisy, case.params, case,
                         [{"snr": s, "seed": i} for s, i in runs], progress,
                         len(runs), case.noise_measure)
            for (s, _), (v, _) in zip(runs, got):
                res.noisy.setdefault(s, []).append(v)
        out.append(res)
    return out


def _hold(loop, how):
    """The ``input_hold`` keyword: none for a discrete loop (it holds its
    inputs over the step anyway) or for "linear", `simulate`'s default."""
    return {} if loop.isdtime(strict=True) or how == "linear" else \
        {"input_hold": how}


def _batch(loop, sc, Us, params, case, labels, progress, nruns=None,
           measure=None, keep=False):
    """(measure, the response if ``keep`` and the run did not stop) of each
    run; a program's first use is timed apart (`Progress.timed`)."""
    from ..loops import initial_state
    from ..simulate import program_info, simulate_batch
    key = program_key(loop)
    new, start = key not in _SEEN, time.perf_counter()
    if new:
        _SEEN.add(key)
        info = program_info(loop)                     # compiles or loads
        if info["origin"] == "compiled":
            progress.note(f"compiled the {loop.name} program ({loop.nstates}"
                          f" states) in {info['seconds']:.1f} s; later runs "
                          f"load it from the disk cache")
    n = nruns or len(Us)
    out = [None] * n
    measure = measure or case.measure or (lambda r, _: r)
    for i, r in simulate_batch(
            loop, sc.T, Us, initial_state(loop, *sc.x0), params,
            nruns=nruns, stream=True, ignore_errors=True,
            keep_states=case.states, **_hold(loop, sc.hold)):
        out[i] = (measure(r, labels[i]), r if keep else None) \
            if r.success else (case.failed and case.failed(r, labels[i]), None)
        progress.advance(1)
    progress.timed(time.perf_counter() - start, n, key if new else None)
    return out
