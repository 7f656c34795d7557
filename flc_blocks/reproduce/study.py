"""The settings of a reproduction, `Study`, and the paper's numbers; no
simulation code is imported, so the command line checks its arguments fast.
"""

import math
from dataclasses import dataclass, field, replace

from ..parameters import PARAMETERS, SETTINGS, check_setting
from ..sldo_options import DERIVATIVES, TUNING_NAMES

__all__ = ["Study", "PAPER_PARAMETERS", "OTHER_TUNING", "PAPER_TABLE1",
           "STEP", "LABEL", "INPUT_HOLDS", "THEORY_ALPHA", "D2_BOUND",
           "LEARNER_ALPHAS", "format_value", "build_loop", "check_setting"]

#: The paper's loops, as `flc_blocks.KINDS`.
KINDS = ("flc", "flc-i", "flc-bndo", "flc-sldo")

#: The names a study sets (``--set name=value``), by default the paper's
#: values (Section 4) and this project's choices (`flc_blocks.parameters`).
PAPER_PARAMETERS = {k: PARAMETERS[k].default if k in PARAMETERS else
                    SETTINGS[k].default for k in (
                        "k1", "k2", "ki", "x0", "l1", "l2", "eta", "alpha",
                        "derivative", "wo", "wf", "zeta", "n_mf", "type2",
                        "learn_q", "innovation", "sgn_delta", "L", "h")}

#: Each derivative realization -> the others' tuning, not to be set with
#: it (but ``l2``, also FLC-BNDO's, and ``wo``, the HODO designs').
OTHER_TUNING = {kind: tuple(n for n in TUNING_NAMES
                            if n not in own and n not in ("l2", "wo"))
                for kind, own in DERIVATIVES.items()}

#: The kinds with an SLDO; those with a ``derivative`` front; those
#: built with the observers' bandwidth ``wo``.
_SLDO = ("flc-sldo", "smc-sldo", "flc-sldo-hodo")
_FRONTED = ("flc-sldo", "smc-sldo")
_WO = ("flc-hodo", "flc-sldo-hodo")

#: Table 1 of the paper: SNR (dB) -> (type-1 MSE, type-2 MSE, the paper's
#: "performance" in percent).
PAPER_TABLE1 = {20.0: (0.6084, 0.5542, 8.90), 40.0: (0.0133, 0.0129, 3.76),
                80.0: (0.0016, 0.0016, 0.0)}

#: Step size of the disturbance (Section 4).
STEP = 0.5

#: Theorem 2's bound for the paper's multi-sine, d''* = 0.15 (0.5^2 + 1.5^2)
#: = 0.375, and the learning rate above it at which failing claims are
#: judged again.
D2_BOUND = 0.375
THEORY_ALPHA = 1.0

#: How inputs (disturbance, noise) are realized between samples.
INPUT_HOLDS = ("zoh", "linear")

#: Display names of the loops.
LABEL = {"flc": "FLC", "flc-i": "FLC-I", "flc-bndo": "FLC-BNDO",
         "flc-sldo": "FLC-SLDO", "smc-do": "SMC-DO", "smc-sldo": "SMC-SLDO",
         "flc-sldo-hodo": "FLC-SLDO-HODO", "flc-hodo": "FLC-HODO"}

#: Learning rates of the learner study's sweep, across Theorem 2's bound.
LEARNER_ALPHAS = (0.03, 0.1, 0.4, 1.0, 3.0)


def build_loop(design, *, plant=None, noise=False, actuator=None,
               sensor=None, delay=None, dt=0, sampled=False, rate=None,
               name=None):
    """A loop of the reproduction: ``design`` (a `flc_blocks.Controller`
    or a kind) on ``plant``, with the noise inputs (``noise``), the
    hardware (``actuator``, a quantizer of resolution ``sensor``,
    ``delay``), at step ``dt`` as `flc_blocks.sample` takes it."""
    from ..actuators import quantizer
    from ..loops import closed_loop, controller, sample
    from ..plant import measurement_noise
    if (sampled or rate is not None) and not dt:
        raise ValueError("sampled, rate: a sampled loop needs a step dt > 0")
    ctrl = controller(design) if isinstance(design, str) else design
    chain = ([measurement_noise(ctrl.model.n)] if noise else []) + (
        [] if sensor is None else [quantizer(
            sensor, signals=list(ctrl.model.states))])
    loop = closed_loop(ctrl, plant, actuator=actuator, sensor=chain or None,
                       delay=delay, name=name)
    if dt and (sampled or rate is not None):
        return sample(loop, dt, rate=rate, per_block=rate is None)
    return sample(loop, dt) if dt else loop


def _require(ok, message):
    """ValueError(``message``) unless ``ok``."""
    if not ok:
        raise ValueError(message)


def format_value(v):
    """A parameter value as ``--set`` spells it."""
    if isinstance(v, tuple):
        return ",".join(f"{x:g}" for x in v)
    return f"{v:g}" if isinstance(v, float) else str(v)


@dataclass(frozen=True)
class Study:
    """Settings of a reproduction; the paper's by default.

    Parameters
    ----------
    t_end : float
        Horizon, s (the paper: 60); d switches at a third and two thirds.
    dt : float
        0: continuous loops, RK4 on a 1 ms grid; > 0: the discrete
        realization at that step (`flc_blocks.closed_loop` ``dt``).
    sampled : bool
        With ``dt > 0``, discretize every block separately (sampled data).
    controllers : tuple of str
        The loops of the figures and the metrics table.
    snr : tuple of float
        Noise levels of Table 1, dB (finite; negative allowed).
    seeds : int
        Monte Carlo runs per learner and SNR (>= 2), seeds 0..seeds-1.
    study_seeds : int
        Runs per cell (>= 2) of the side studies, which have many cells.
    bandwidths : tuple of float
        Differentiator bandwidths wf (rad/s) of the bandwidth study.
    learner_alphas : tuple of float
        Learning rates (> 0) of the learner study's sweep.
    seed : int
        Base of the random streams (`numpy.random.SeedSequence`), >= 0.
    params : dict
        Overrides of `PAPER_PARAMETERS`.
    input_hold : {"zoh", "linear"}
        The disturbance and noise between samples in the continuous
        loops: held, or interpolated linearly (python-control's); see
        docs/deviations.md, "Inputs between samples".

    Examples
    --------
    >>> s = Study(params={"alpha": 0.4})
    >>> s.segments
    [(0.0, 20.0), (20.0, 40.0), (40.0, 60.0)]
    >>> s.command()
    'flc-blocks reproduce --set alpha=0.4'
    """

    t_end: float = 60.0
    dt: float = 0.0
    sampled: bool = False
    controllers: tuple = KINDS
    snr: tuple = (20.0, 40.0, 80.0)
    seeds: int = 20
    study_seeds: int = 5
    bandwidths: tuple = (10.0, 20.0, 50.0, 100.0)
    learner_alphas: tuple = LEARNER_ALPHAS
    seed: int = 0
    params: dict = field(default_factory=dict)
    input_hold: str = "zoh"

    @classmethod
    def quick(cls, **kw):
        """A short study for CI (3 s, 2 seeds); ``**kw`` other fields."""
        return cls(**({"t_end": 3.0, "seeds": 2, "study_seeds": 2,
                       "bandwidths": (20.0, 50.0),
                       "learner_alphas": (0.03, 1.0)} | kw))

    def __post_init__(self):
        unknown = set(self.params) - set(PAPER_PARAMETERS)
        _require(not unknown, f"params: unknown parameter(s) "
                 f"{sorted(unknown)}; known: {sorted(PAPER_PARAMETERS)}")
        for name, value in self.params.items():
            check_setting(name, value)
        realization = self.value("derivative")
        for name in OTHER_TUNING[realization]:
            _require(name not in self.params, f"params: {name} tunes another "
                     f"derivative realization than {realization!r}; set "
                     "derivative too")
        _require(self.controllers and set(self.controllers) <= set(KINDS),
                 f"controllers: choose from {KINDS}, got "
                 f"{list(self.controllers)}")
        _require(self.seeds >= 2 and self.study_seeds >= 2,
                 "seeds: need at least 2 runs for an interval")
        _require(self.snr and all(isinstance(v, (int, float)) and
                                  math.isfinite(v) for v in self.snr),
                 f"snr: expected finite dB values, got {self.snr}")
        _require(isinstance(self.seed, int) and not isinstance(
            self.seed, bool) and self.seed >= 0,
            f"seed: must be an integer >= 0, got {self.seed!r}")
        _require(self.learner_alphas and all(
            isinstance(a, (int, float)) and not isinstance(a, bool)
            and math.isfinite(a) and a > 0 for a in self.learner_alphas),
            f"learner_alphas: expected finite rates > 0, got "
            f"{self.learner_alphas!r}")
        _require(self.input_hold in INPUT_HOLDS, f"input_hold: must be one "
                 f"of {INPUT_HOLDS}, got {self.input_hold!r}")
        _require(self.dt or not self.sampled,
                 "sampled: needs a discrete realization, dt > 0")
        _require(self.dt >= 0 and math.isfinite(self.dt), f"dt: must be 0 "
                 f"(continuous) or a finite sample time > 0, got {self.dt!r}")
        _require(self.t_end > 0 and math.isfinite(self.t_end),
                 f"t_end: must be finite and > 0, got {self.t_end!r}")
        n = round(self.t_end / self.step)
        _require(abs(n * self.step - self.t_end) <= 1e-9 * max(
            1.0, self.t_end), f"t_end: must be a whole number of steps "
            f"{self.step:g} s, got {self.t_end:g}")

    @property
    def step(self):
        """Simulation step: dt, or 1 ms (the paper's) for continuous loops."""
        return self.dt or 1e-3

    @property
    def switches(self):
        """Times the disturbance switches: the step, then the multi-sine."""
        return self.t_end / 3, 2 * self.t_end / 3

    @property
    def segments(self):
        """The three segments (start, stop), [start, stop), the last closed."""
        t1, t2 = self.switches
        return [(0.0, t1), (t1, t2), (t2, self.t_end)]

    @property
    def late(self):
        """The multi-sine's window after its first quarter (45-60 s)."""
        t2 = self.switches[1]
        return t2 + (self.t_end - t2) / 4, self.t_end

    def value(self, name):
        """A parameter's value in this study: the override, or the paper's."""
        return self.params.get(name, PAPER_PARAMETERS[name])

    def with_params(self, **params):
        """This study with more parameter overrides."""
        return replace(self, params=self.params | params)

    def design(self, kind, model=None, *, learner=None, applied_u=False,
               **override):
        """The design of ``kind`` with this study's parameters (those the
        kind takes) and ``**override``, the T2NFS or the ``learner`` given.

        Examples
        --------
        >>> Study(params={"l1": 6.0}).design("flc-bndo").params["l1"]
        6.0
        """
        from ..derivatives import hodo, levant_differentiator
        from ..loops import controller
        from ..model import paper_model
        from ..t2nfs import t2nfs
        values = self.params | override

        def value(k):
            return values.get(k, PAPER_PARAMETERS[k])
        front, own = None, learner is None
        if kind in _FRONTED:
            front = {"filter": None, "levant": levant_differentiator,
                     "hodo": lambda: hodo(model or paper_model(),
                                          value("wo"))}[value("derivative")]
            front = front and front()
        if kind in _SLDO and learner is None:
            learner = t2nfs(n_mf=value("n_mf"), type2=value("type2"),
                            learn_q=value("learn_q"))
        structure = dict(front=front, learner=learner,
                         innovation=value("innovation")) \
            if kind in _SLDO else {}
        names = set(controller(kind, model, applied_u=applied_u,
                               **structure).params)
        if not own:
            names -= set(learner.params)
        names = names & set(PAPER_PARAMETERS) | (
            {"wo"} if kind in _WO else set())
        return controller(kind, model, applied_u=applied_u, params={
            k: value(k) for k in PAPER_PARAMETERS if k in names}, **structure)

    def loop(self, kind, *, noise=False, **override):
        """The closed loop of ``kind``; ``noise`` adds ``n1``, ``n2``.

        Examples
        --------
        >>> Study().loop("flc-bndo").input_labels
        ['d']
        """
        return build_loop(self.design(kind, **override), noise=noise,
                          dt=self.dt, sampled=self.sampled)

    def x0(self, loop):
        """The full initial state of a loop: the plant at ``x0``."""
        from ..loops import initial_state
        return initial_state(loop, *self.value("x0"))

    def realization(self):
        """A short name of the loop realization."""
        if not self.dt:
            return "continuous (RK4, 1 ms)"
        return f"dt = {self.dt:g} s " + ("sampled (per block)" if self.sampled
                                         else "whole loop (RK4)")

    def command(self, **changes):
        """The command line that runs this study, with ``changes``.

        Examples
        --------
        >>> Study().command(dt=0.001, sampled=True)
        'flc-blocks reproduce --dt 0.001 --sampled'
        """
        s = replace(self, **changes)
        args = ["flc-blocks reproduce"]
        if s.dt:
            args.append(f"--dt {s.dt:g}" + (" --sampled" if s.sampled else ""))
        if s.input_hold != "zoh":
            args.append(f"--input-hold {s.input_hold}")
        for k, v in sorted(s.params.items()):
            args.append(f"--set {k}={format_value(v)}")
        return " ".join(args)
