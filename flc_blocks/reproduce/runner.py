"""The runner: every study is a list of `Case` run by `run_cases`.

A `Case` is data: a loop, its run-time parameters and its runs (one
noise-free, a sweep of parameters, seeds at noise levels), with the
measure kept of each run.  A study (`Part`) is a function giving its cases
and one making its table rows from their `Result`; its Markdown, figure
and claims are written on those rows.  `count` gives the runs a list of
cases makes and `run_cases` makes exactly those, through
`flc_blocks.simulate_batch`, so the progress total is exact by
construction.  A run that stops at a non-finite value is diverged: its
measure is None, counted, never averaged.
"""

import time
from dataclasses import dataclass, field

import numpy as np

from .. import metrics as m
from .progress import null_progress
from .simulation import normal, scenario, sigma

__all__ = ["Case", "Scenario", "Result", "Part", "count", "run_cases",
           "run_part", "find", "program_key", "controller_cases",
           "run_controllers"]

_SEEN = set()          # programs run in this process (compiled or loaded)


@dataclass(frozen=True, eq=False)
class Scenario:
    """A time grid and inputs other than the paper's (the real plants).

    ``signals``: input name -> values (inputs not named are zero);
    ``x0``: the plant's initial state; ``hold``: how inputs are realized
    between samples (`flc_blocks.simulate`'s ``input_hold``).
    """

    T: np.ndarray
    signals: dict
    x0: tuple
    hold: str = "linear"


@dataclass(frozen=True, eq=False)
class Case:
    """One loop of a study and the runs made with it.

    Parameters
    ----------
    labels : dict
        What the case is (the leading columns of its rows); `find` looks
        cases up by them.
    loop : callable
        ``loop() -> system``; cases that share one callable share the loop.
    params : dict, optional
        Run-time parameters of every run.
    free : bool
        One noise-free run (its measure; the channel powers of the noise).
    sweep : tuple of (dict, dict)
        A run per entry: its labels and its run-time parameters.
    snr, seeds : tuple of float, int
        ``seeds`` noise runs (seeds 0 .. seeds-1) at each SNR (dB).
    power : dict, optional
        The labels of the case whose noise-free powers scale this one's
        noise; its own by default.
    measure : callable, optional
        ``measure(response, labels) -> value`` kept of each run (``labels``:
        the run's, e.g. ``{"snr": 20.0, "seed": 0}``); the response itself
        by default.
    noise_measure : callable, optional
        The noise runs' measure, if not ``measure``.
    failed : callable, optional
        ``failed(response, labels) -> value`` kept of a run that stopped
        (the response up to the fault); None by default.
    scenario : Scenario, optional
        The paper's scenario on the study's horizon by default.
    states : bool
        Keep the states (``response.states``).
    stage : str, optional
        Shown by the progress when the case starts.
    """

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
    measure per seed; None where a run diverged (or, for the noise runs,
    could not be made: their noise-free run diverged, ``ran`` False)."""

    case: Case
    free: object = None
    power: tuple = None
    sweep: list = field(default_factory=list)
    noisy: dict = field(default_factory=dict)
    ran: bool = True

    @property
    def labels(self):
        return self.case.labels


@dataclass(frozen=True)
class Part:
    """One study of the reproduction.

    Parameters
    ----------
    name : str
        Its files are ``name.csv`` and ``name.md``.
    cases : callable
        ``cases(study) -> list of Case``.
    rows : callable
        ``rows(study, results) -> list of dict``, the table.
    markdown : callable
        ``markdown(rows, study) -> str``, the text of ``name.md``.
    figure : callable, optional
        ``figure(rows, study, results) -> dict`` of file name -> figure.
    claims : tuple of callable
        ``claim(rows, study) -> row, list of rows or None``
        (`flc_blocks.reproduce.report.claim_row`).
    title : str, optional
        Its section's heading in REPORT.md.
    summary : callable, optional
        ``summary(rows, study) -> str``, Markdown under that heading.
    """

    name: str
    cases: object
    rows: object
    markdown: object
    figure: object = None
    claims: tuple = ()
    title: str = None
    summary: object = None


def count(cases):
    """The runs ``cases`` make.

    Examples
    --------
    >>> count([Case({}, None, snr=(20.0, 40.0), seeds=5)])
    11
    """
    return sum(c.runs for c in cases)


def find(results, **labels):
    """The first result whose case has ``labels``, or None.

    Examples
    --------
    >>> r = Result(Case({"kind": "flc"}, None))
    >>> find([r], kind="flc") is r, find([r], kind="x")
    (True, None)
    """
    for r in results:
        if all(r.labels.get(k) == v for k, v in labels.items()):
            return r
    return None


def program_key(loop):
    """What tells two loops' programs apart for the progress: name, size,
    time base, outputs."""
    return (loop.name, loop.nstates, loop.ninputs, loop.dt,
            tuple(loop.output_labels))


def controller_cases(study, kinds=None, stage=None):
    """The study's controllers (or ``kinds``) on the scenario, noise-free,
    each keeping its response."""
    from functools import partial
    return [Case({"kind": k}, partial(study.loop, k),
                 stage=stage if i == 0 else None)
            for i, k in enumerate(kinds or study.controllers)]


def run_controllers(study, progress=None, controllers=None):
    """Simulate the study's controllers on the scenario.

    Parameters
    ----------
    study : Study
        The reproduction's settings.
    progress : Progress, optional
        Where to report runs and stages; silent by default.
    controllers : sequence of str, optional
        A subset to run; ``study.controllers`` by default.

    Returns
    -------
    dict
        kind -> `control.TimeResponseData` (the loop's outputs).

    Examples
    --------
    >>> from flc_blocks.reproduce import Study
    >>> s = Study.quick(controllers=("flc",), input_hold="linear")
    >>> list(run_controllers(s))
    ['flc']
    """
    return {r.labels["kind"]: r.free for r in run_cases(
        study, controller_cases(study, controllers), progress)}


def run_part(part, study, progress=None):
    """A study's table rows: its cases run (`run_cases`), then its rows.

    Parameters
    ----------
    part : Part
        The study.
    study : Study
        The reproduction's settings.
    progress : Progress, optional
        Where to report runs and stages; silent by default.

    Returns
    -------
    list of dict
        ``part.rows(study, results)``.
    """
    return part.rows(study, run_cases(study, part.cases(study), progress))


def run_cases(study, cases, progress=None, loops=None):
    """Make the runs of ``cases``, each through `simulate_batch`.

    Parameters
    ----------
    study : Study
        The reproduction's settings (horizon, seeds, initial state, input
        hold).
    cases : list of Case
        What to run, in order.
    progress : Progress, optional
        Told each run done, each case's stage, each program's first use.
    loops : dict, optional
        ``case.loop`` -> a system built already.

    Returns
    -------
    list of Result
        One per case, in order.
    """
    progress = progress or null_progress()
    T, d = scenario(study)
    paper = Scenario(T, {"d": d}, study.value("x0"), study.input_hold)
    loops = {} if loops is None else loops
    out = []
    for case in cases:
        if case.stage:
            progress.stage(case.stage)
        if case.loop not in loops:
            loops[case.loop] = case.loop()
        loop, sc = loops[case.loop], case.scenario or paper
        res = Result(case)
        fixed = _inputs(loop, sc)
        if case.free:
            res.free, r = _batch(loop, sc, [fixed], [case.params], case,
                                 [{}], progress)[0]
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
            if power is None:              # its noise-free run diverged
                res.ran = False
                progress.skip(len(case.snr) * case.seeds)
            else:
                runs = [(s, i) for s in case.snr for i in range(case.seeds)]
                k = {s: sigma(power, s) for s in case.snr}

                def noisy(j):
                    s, i = runs[j]
                    z = normal(study, i, T.size)
                    return np.vstack([fixed[0], k[s][0] * z[0],
                                      k[s][1] * z[1]])
                got = _batch(loop, sc, noisy, [case.params], case,
                             [{"snr": s, "seed": i} for s, i in runs],
                             progress, len(runs), case.noise_measure)
                for (s, _), (v, _) in zip(runs, got):
                    res.noisy.setdefault(s, []).append(v)
        out.append(res)
    return out


def _inputs(loop, sc):
    """The loop's inputs by name, noise-free (an input not named is 0)."""
    zero = np.zeros_like(sc.T, dtype=float)
    return np.vstack([np.broadcast_to(sc.signals.get(n, zero), sc.T.shape)
                      for n in loop.input_labels])


def _hold(loop, how):
    """The ``input_hold`` keyword: none for a discrete loop (it holds its
    inputs over the step anyway) or for "linear", `simulate`'s default."""
    return {} if loop.isdtime(strict=True) or how == "linear" else \
        {"input_hold": how}


def _batch(loop, sc, Us, params, case, labels, progress, nruns=None,
           measure=None):
    """(measure, response or None) of each run, as they finish, through
    `simulate_batch`; the first run of a program is timed as its
    compiling (`Progress.timed`)."""
    from ..loops import initial_state
    from ..simulate import simulate_batch
    key = program_key(loop)
    new = key not in _SEEN
    start = time.perf_counter()
    if new:
        _SEEN.add(key)
        from ..simulate import program_info            # compiles or loads
        info = program_info(loop)
        if info["origin"] == "compiled":
            progress.note(f"compiled the {loop.name} program ({loop.nstates}"
                          f" states) in {info['seconds']:.1f} s; later runs "
                          f"load it from the disk cache")
    n = nruns or len(Us)
    out = [None] * n
    measure = measure or case.measure or (lambda r, _: r)
    for i, r in simulate_batch(
            loop, sc.T, Us, initial_state(loop, *sc.x0),
            params[0] if len(params) == 1 else params, nruns=nruns,
            stream=True, ignore_errors=True, keep_states=case.states,
            **_hold(loop, sc.hold)):
        if r.success:
            out[i] = measure(r, labels[i]), r
        else:
            out[i] = case.failed and case.failed(r, labels[i]), None
        progress.advance(1)
    progress.timed(time.perf_counter() - start, n, key if new else None)
    return out
