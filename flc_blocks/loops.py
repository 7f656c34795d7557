"""Designs and closed loops, wired by signal name: `controller`,
`closed_loop` and `sample`.

Three verbs, as python-control composes (`control.interconnect`,
`control.sample_system`):

* ``ctrl = controller(kind, model)``: a design, the observers and the law of
  one of the kinds below for a model, as one system (a `Controller`): what
  runs on the target;
* ``loop = closed_loop(ctrl, plant, actuator=..., sensor=..., delay=...)``:
  the design with a plant and the hardware between them, continuous (a
  `ClosedLoop`); ``closed_loop(kind)`` is ``closed_loop(controller(kind))``;
* ``sample(loop, dt)``: the loop discretized as one block by RK4 (a fixed
  step simulation of the paper's diagram at its sampling), or with
  ``rate=`` a sampled-data loop: every block discretized on its own, the
  controller's measurements sampled and its output held at ``rate``, a
  delay exact.

========================  =================================================
kind                      blocks
========================  =================================================
``"flc"``                 plant (1) + FLC (2)
``"flc-i"``               plant (1) + FLC-I (4)
``"flc-bndo"``            plant (1) + BNDO (7) + FLC-BNDO (12)
``"flc-sldo"``            plant (1) + SLDO (16)-(34) (the BNDO (7) and the
                          filter of its estimate) + FLC-SLDO (53)
========================  =================================================

Beyond the paper (`DESIGN_KINDS`), the higher-order disturbance observer
(`flc_blocks.derivatives.hodo`, Kim, Rew & Kim 2010) in two designs of its
own, and the paper's cited peer (`PEER_KINDS`):

========================  =================================================
``"flc-sldo-hodo"``       plant (1) + SLDO (16)-(34) on the observer in
                          place of the BNDO and the filter
                          (``front=hodo(model)``) + FLC-SLDO (53)
``"flc-hodo"``            plant (1) + the observer + the law (53) fed by
                          its estimates of d and d'; no SLDO, no learner
``"smc-do"``,             plant (1) + BNDO (7) or SLDO + SMC-DO
``"smc-sldo"``            (`flc_blocks.smc_do`)
========================  =================================================

A loop has the inputs named as the model's disturbances (the paper's ``d``)
and the free inputs of its sensor blocks (``n1``, ..., ``nn`` of
`flc_blocks.measurement_noise`: noise on the states the designs see,
docs/deviations.md, 'Measurement noise'), and the outputs ``x1``, ...,
``xn``, ``u``, ``ua`` (the input the plant receives, when hardware sits
between them) and the design's estimates (``dhat``, ``dhat_rate``, ...,
`flc_blocks.model.estimate_name`).  Its parameters are its blocks'
(`flc_blocks.parameters`), set through ``params=`` here and at run time
alike.  Every kind takes a model of any order n and any disturbed channels
(docs/nth_order.md), one observer per disturbance; the SLDO of channel j >=
2 names its parameters for the channel (`flc_blocks.sldo.channel_param`)
and its outputs other than the estimate and its rate carry the
disturbance's name (``tau_n_d2``) when the model has several.

A design's blocks and the hardware join the loop flat
(`flc_blocks.diagram`): the loop has the states and names it has when wired
block by block (``obs_bndo_p``, ``ctrl_z``, ``plant_x1``).
"""

from dataclasses import dataclass, field
import numbers

import control as ct

from . import actuators as act
from .bndo import bndo
from .controllers import check_gain_set, derivative_name, flc, flc_bndo, \
    flc_i, flc_sldo
from .derivatives import higher_order_observer, hodo
from .diagram import Composite, composite, ins, links, out, parts, tune
from .model import Model, paper_model
from .parameters import PARAMETERS, check, lookup
from .plant import _check_model, measurement_noise, plant as plant_block
from .realization import discretize, initial_state as _initial_state, \
    naming_keywords, picklable, rename
from .smc import smc_do
from .validation import check_dt, check_pair, check_params_dict, \
    check_positive, deprecated

__all__ = ["KINDS", "DESIGN_KINDS", "PEER_KINDS", "Controller", "ClosedLoop",
           "controller", "closed_loop", "sample", "learner_loop",
           "initial_state"]

#: The paper's four designs, as `controller` names them.
KINDS = ("flc", "flc-i", "flc-bndo", "flc-sldo")
#: Beyond the paper: the designs on the higher-order disturbance observer,
#: the SLDO on it and the observer alone in the law (53).
DESIGN_KINDS = ("flc-sldo-hodo", "flc-hodo")
#: The paper's peer (its reference Yang2013), kept apart from the paper's own
#: four, which the reproduction's figures and tables iterate over.
PEER_KINDS = ("smc-do", "smc-sldo")

_ALL_KINDS = KINDS + DESIGN_KINDS + PEER_KINDS
_SLDO_KINDS = ("flc-sldo", "smc-sldo", "flc-sldo-hodo")
#: The kinds built with the higher-order observers' bandwidth ``wo``.
_WO_KINDS = ("flc-hodo", "flc-sldo-hodo")


class Controller(Composite):
    """A design: the observers and the law of one kind for a model, as one
    system.  Made by `controller`, not by calling the class.

    Inputs the model's states (as measured), ``ua`` (the applied input)
    with ``applied_u``, ``du`` (what the actuator did not deliver) for
    FLC-I with ``applied_u``; outputs ``u`` and the estimates.  Attributes
    ``kind``, ``model`` and ``applied_u``.

    Examples
    --------
    >>> ctrl = controller("flc-bndo")
    >>> isinstance(ctrl, Controller), ctrl.kind, ctrl.state_labels
    (True, 'flc-bndo', ['obs_p'])
    """

    kind = None
    model = None
    applied_u = False
    #: The observers' inputs of the design's own u (without ``applied_u``),
    #: which a loop feeds with the command as sent (held, in a sampled
    #: loop).
    feedback = ()

    def __init__(self):
        raise TypeError("Controller: made by flc_blocks.controller(kind, "
                        "model, ...)")


class ClosedLoop(ct.InterconnectedSystem):
    """A closed loop of `closed_loop` (continuous) or of `sample`
    (sampled-data): a `control.InterconnectedSystem` that keeps what it is
    made of, ``controller``, ``plant`` and ``hardware``, so that `sample`
    can build its sampled-data form.  Made by `closed_loop`, not by calling
    the class.

    Examples
    --------
    >>> loop = closed_loop("flc-bndo", actuator=4.0)
    >>> loop.controller.kind, loop.plant.name, loop.hardware.actuator.name
    ('flc-bndo', 'plant', 'act')
    """

    controller = None
    plant = None
    hardware = None

    def __init__(self):
        raise TypeError("ClosedLoop: made by flc_blocks.closed_loop(...)")


@dataclass(frozen=True)
class _Hardware:
    """What sits between a design and its plant, as `closed_loop` takes it,
    and how the loop is named."""
    actuator: object = None
    sensor: tuple = ()
    delay: object = None
    name: str = None
    params: dict = field(default_factory=dict)
    names: dict = field(default_factory=dict)


def _observer_name(model, disturbance):
    """``obs`` for a model with one disturbance (the paper's), else
    ``obs_<name>``."""
    return "obs" if len(model.names) == 1 else f"obs_{disturbance}"


def _smc(model, rate):
    return smc_do(model, rate=rate, name="ctrl")


def _sldo(kind, model, disturbance, options, wo, params=None):
    """The SLDO of one disturbance for a kind (``options``: its front,
    learner and innovation; the kind "flc-sldo-hodo" on the observer of
    bandwidth ``wo`` by default)."""
    from .sldo import sldo
    front = options["front"]
    if kind == "flc-sldo-hodo" and front is None:
        front = hodo(model, wo, disturbance=disturbance, name="front")
    return sldo(model, front=front, learner=options["learner"],
                innovation=options["innovation"], disturbance=disturbance,
                name=_observer_name(model, disturbance), params=params)


def _sldo_observer(kind, model, disturbance, options, wo):
    """The SLDO of one disturbance and its outputs as the loop names them:
    its estimate and rate by the estimate's name, the others with the
    disturbance's name when the model has several."""
    _, j, e = model.pick(disturbance)
    obs = _sldo(kind, model, disturbance, options, wo)
    several = len(model.names) > 1
    loop_name = {"dhat": e, "dhat_rate": derivative_name(e, 1),
                 "dhat_d2": derivative_name(e, 2)}
    return obs, [(loop_name.get(s, f"{s}_{disturbance}" if several else s),
                  s) for s in obs.output_labels]


def _design_blocks(kind, model, options, applied_u, wo):
    """The kind's observers, each with the outputs the loop passes on as
    pairs (the loop's name, the observer's), and its law ``ctrl``."""
    if kind == "flc":
        return [], flc(model, name="ctrl")
    if kind == "flc-i":
        return [], flc_i(model, anti_windup=applied_u, name="ctrl")
    if kind in ("flc-bndo", "smc-do"):
        observers = [(bndo(model, disturbance=d,
                           name=_observer_name(model, d)), [(e, e)])
                     for d, j, e in map(model.pick, model.names)]
        return observers, flc_bndo(model, name="ctrl") \
            if kind == "flc-bndo" else _smc(model, False)
    if kind == "flc-hodo":
        return [(higher_order_observer(model, disturbance=d, wo=wo,
                                       name=_observer_name(model, d)),
                 [(derivative_name(e, i),) * 2 for i in range(model.n - j
                                                              + 1)])
                for d, j, e in map(model.pick, model.names)], \
            flc_sldo(model, orders="full", name="ctrl")
    observers = [_sldo_observer(kind, model, d, options, wo)
                 for d in model.names]
    # a front end's estimates of d_j'' where the chain needs them (n - j
    # >= 2; docs/nth_order.md, 'The SLDO'); none at the paper's n = 2
    second = any("dhat_d2" in obs.output_labels for obs, _ in observers)
    law = _smc(model, True) if kind == "smc-sldo" else \
        flc_sldo(model, orders=2 if second else None, name="ctrl")
    return observers, law


def _tuned_observer(obs, kind, model, params, d, options, wo):
    """An observer with the values of ``params`` that name its parameters:
    a block tuned (`flc_blocks.diagram.tune`), an SLDO built again with
    them (its blocks take their own)."""
    own = {k: v for k, v in params.items() if k in obs.params}
    if not own:
        return obs
    if kind not in _SLDO_KINDS:
        return tune(obs, own)
    return _sldo(kind, model, d, options, wo, own)


def controller(kind, model=None, *, front=None, learner=None,
               innovation="sldo", applied_u=False, name="controller",
               params=None):
    """The observers and the law of a design, as one system.

    Parameters
    ----------
    kind : str
        The design: the paper's four (`KINDS`: "flc", "flc-i", "flc-bndo",
        "flc-sldo"), the higher-order observer's designs beyond the paper
        (`DESIGN_KINDS`: "flc-sldo-hodo", "flc-hodo") or the paper's peer
        (`PEER_KINDS`: "smc-do", "smc-sldo"); module notes.
    model : Model, optional
        The model the design is made for, any order, any disturbed
        channels; the paper's (55) by default.
    front : control.InputOutputSystem, optional
        The SLDO kinds "flc-sldo" and "smc-sldo": how the SLDO makes xi1,
        xi2 (`flc_blocks.sldo`): the paper's filter
        (`flc_blocks.differentiator`) by default, another derivative block
        of the BNDO's estimate (`flc_blocks.levant_differentiator`) or a
        front end in place of the BNDO (`flc_blocks.derivatives.hodo`,
        which the kind "flc-sldo-hodo" names).
    learner : control.InputOutputSystem, optional
        The SLDO kinds: the learner inside the SLDO in place of the
        paper's T2NFS (`flc_blocks.t2nfs`, with its structure:
        ``t2nfs(type2=False)``), e.g. `flc_blocks.learners.sign_integrator`
        or `flc_blocks.sldo.scaled_learner`; a continuous block with the
        learner's signals.
    innovation : {"sldo", "bndo"}
        The SLDO kinds: what the SLDO's inner BNDO subtracts in its
        innovation, its own estimate (the default, under which the paper's
        (43) holds) or the BNDO's (the literal reading, for comparison;
        `flc_blocks.sldo`, docs/deviations.md).
    applied_u : bool
        The design sees the input the plant receives (input ``ua``; after
        delay, hold and actuator) instead of its own output (the paper's
        loop, where they are equal): the observers' model term b(x) u (the
        BNDO (7), the SLDO's) takes it, and FLC-I integrates with
        back-calculation anti-windup (`flc_blocks.flc_i`, input ``du``,
        parameter ``t_aw``).  docs/deviations.md, 'The ideal loop'.
    name : str
        The design's name.
    params : dict, optional
        Its parameters by name, the paper's by default: ``k1``, ``k2``
        (all kinds but SMC; ``k1``, ..., ``kn`` as a set for n >= 3),
        ``ki`` (FLC-I), ``l1``, ``l2`` (the BNDO, also the SLDO's),
        ``eta``, ``alpha``, ``sgn_delta`` and the front's ``wf``,
        ``zeta`` (the SLDO), ``c_s``, ``k_s``, ``phi_s`` (SMC), and ``wo``
        (the observers' bandwidth of "flc-hodo" and "flc-sldo-hodo", used
        when they are built); every name `flc_blocks.parameters`.  An
        unknown name is a ValueError.

    Returns
    -------
    Controller
        Inputs the model's states (and ``ua``, ``du``), outputs ``u`` and
        the estimates.

    Examples
    --------
    >>> ctrl = controller("flc-bndo", params={"l1": 6.0})
    >>> ctrl.input_labels, ctrl.output_labels
    (['x1', 'x2'], ['u', 'dhat'])
    >>> sorted(ctrl.params.items())
    [('k1', 3.0), ('k2', 5.0), ('l1', 6.0), ('l2', 0.0)]
    >>> from flc_blocks.learners import sign_integrator
    >>> ctrl = controller("flc-sldo", learner=sign_integrator())
    >>> [s for s in ctrl.state_labels if "learner" in s]
    ['obs_learner_tau_n', 'obs_learner_guard_time']
    """
    if kind not in _ALL_KINDS:
        raise ValueError(f"kind: must be one of {_ALL_KINDS}, got {kind!r}")
    model = paper_model() if model is None else _check_model(model)
    if not isinstance(applied_u, bool):
        raise TypeError(f"applied_u: expected True or False, got "
                        f"{applied_u!r}")
    params = check_params_dict(params)
    if kind not in _SLDO_KINDS and (front, learner, innovation) != (
            None, None, "sldo"):
        raise TypeError(f"front, learner, innovation: taken by the SLDO "
                        f"kinds {_SLDO_KINDS}, not {kind!r}")
    if kind == "flc-sldo-hodo" and front is not None and \
            "v" in front.input_labels:
        raise TypeError("front: 'flc-sldo-hodo' is the SLDO on a front end "
                        "(hodo(model, wo)); a derivative block is "
                        "'flc-sldo''s")
    if kind not in _WO_KINDS and "wo" in params:
        raise ValueError(f"params: wo is a parameter of {_WO_KINDS}, not "
                         f"{kind!r}")
    wo = check("wo", params.pop("wo", PARAMETERS["wo"].default))
    check_gain_set(model.n, params, integral=kind == "flc-i")
    sldo_options = {"front": front, "learner": learner,
                    "innovation": innovation}
    observers, law = _design_blocks(kind, model, sldo_options, applied_u, wo)
    observers = [(_tuned_observer(obs, kind, model, params, d, sldo_options,
                                  wo), passed)
                 for (obs, passed), d in zip(observers, model.names)]
    law = tune(law, params)
    known = set(law.params).union(*(o.params for o, _ in observers))
    unknown = sorted(set(params) - known, key=str)
    if unknown:
        raise ValueError(f"params: the design {kind!r} has no parameter(s) "
                         f"{unknown}; it has {sorted(known, key=str)}"
                         + ("; wo only when it is built" if kind in _WO_KINDS
                            else ""))
    xs = list(model.states)
    ports = {x: [f"{o.name}.{x}" for o, _ in observers] + [f"ctrl.{x}"]
             for x in xs}
    inner = [[f"ctrl.{s}", f"{obs.name}.{o}"] for obs, passed in observers
             for s, o in passed if s in law.input_labels]
    feedback = [] if applied_u else [f"{o.name}.u" for o, _ in observers]
    inner += [[dst, "ctrl.u"] for dst in feedback]
    if applied_u and observers:
        ports["ua"] = [f"{o.name}.u" for o, _ in observers]
    if "du" in law.input_labels:
        ports["du"] = ["ctrl.du"]
    outputs = {"u": "ctrl.u"} | {s: f"{obs.name}.{o}" for obs, passed in
                                 observers for s, o in passed}
    ctrl = composite([o for o, _ in observers] + [law], inner, ports,
                     outputs, name=name, cls=Controller)
    ctrl.kind, ctrl.model, ctrl.applied_u = kind, model, applied_u
    ctrl.feedback = tuple(feedback)
    return ctrl


def _check_block(role, b):
    if not isinstance(b, ct.InputOutputSystem):
        raise TypeError(f"{role}: expected a block, got {type(b).__name__}")
    return b


def _sensors(sensor, n):
    """The sensor chain: blocks whose first n inputs take the states and
    first n outputs are them as measured."""
    chain = () if sensor is None else tuple(sensor) if isinstance(
        sensor, (list, tuple)) else (sensor,)
    for b in chain:
        _check_block("sensor", b)
        if b.ninputs < n or b.noutputs < n:
            raise ValueError(f"sensor: '{b.name}' must take the {n} states "
                             f"as its first inputs and give them as its "
                             f"first outputs, it has {b.input_labels} -> "
                             f"{b.output_labels}")
    return chain


def _single(role, b):
    """A block of one input and one output, under its role's name."""
    if (b.ninputs, b.noutputs) != (1, 1):
        raise ValueError(f"{role}: expected a block of one input and one "
                         f"output, got {b.input_labels} -> {b.output_labels}")
    name = {"actuator": "act"}.get(role, b.name)
    return b if b.name == name else picklable(b.copy(name=name))


def _plant_of(plant, model):
    """The plant block (or composite) from ``plant``: the design model's by
    default, a `Model`, or a block with inputs ``u`` and the disturbances
    and outputs the states."""
    if plant is None:
        plant = model
    if isinstance(plant, Model):
        if (plant.n, plant.names) != (model.n, model.names):
            raise ValueError(f"plant: must have the design model's order "
                             f"and disturbances (n = {model.n}, "
                             f"{list(model.names)}), got n = {plant.n}, "
                             f"{list(plant.names)}")
        return plant_block(plant)
    _check_block("plant", plant)
    want = {"u", *model.names}, set(model.states)
    if not want[0] <= set(plant.input_labels) or \
            not want[1] <= set(plant.output_labels):
        raise ValueError(f"plant: needs the inputs {sorted(want[0])} and the "
                         f"outputs {sorted(want[1])}, has "
                         f"{plant.input_labels} -> {plant.output_labels}")
    return plant


def closed_loop(controller, plant=None, *, actuator=None, sensor=None,
                delay=None, name=None, params=None, **kwargs):
    """A design with a plant and the hardware between them.

    Parameters
    ----------
    controller : Controller or str
        The design (`controller`); a kind (``"flc-sldo"``) for that kind's
        design for ``plant`` (the paper's model by default).
    plant : Model or control.InputOutputSystem, optional
        The plant: the design's model by default; a `Model` (the true
        dynamics, to study model mismatch; `flc_blocks.dc_motor` and
        `flc_blocks.supply_vessel` are Models); or a plant block with the
        inputs ``u`` and the disturbances and the outputs ``x1``, ...,
        ``xn`` (`flc_blocks.plant`, `flc_blocks.perturbed_plant`).
    actuator : float or control.InputOutputSystem, optional
        Between the design and the plant: a limit ``u_max`` (a float,
        `flc_blocks.actuator`) or an actuator block (input ``u``, one
        output), e.g. ``actuator(5.0, rate_max=50.0)``.
    sensor : control.InputOutputSystem or list of them, optional
        Between the plant and the design, in order: blocks whose first n
        inputs take the states and whose first n outputs are them as
        measured, their other inputs inputs of the loop;
        `flc_blocks.measurement_noise` (inputs ``n1``, ..., ``nn``),
        `flc_blocks.quantizer`.
    delay : float or control.InputOutputSystem, optional
        A transport delay of the design's output, in seconds: in this
        continuous loop (and its discretization by `sample`) the
        third-order Pade approximation (`flc_blocks.transport_delay`, its
        error stated there), in a sampled-data loop (`sample` with
        ``rate``) exact, a whole number of samples; or a delay block.
    name : str, optional
        The loop's name; the design's kind by default.
    params : dict, optional
        python-control's parameter keyword: parameters of the loop's blocks
        by name, over their values (an unknown name is a ValueError).
    **kwargs
        python-control's naming keywords ``inputs``, ``outputs``,
        ``states``: new names for the loop's signals
        (`flc_blocks.realization.rename`), e.g. ``inputs={"d": "w"}``.
        The 0.1 keywords (``model=``, ``dt=``, ``noise=``, the gains, ...)
        still work, with a DeprecationWarning naming the new call
        (docs/migration.md).

    Returns
    -------
    ClosedLoop
        Inputs the disturbances and the sensors' free inputs; outputs the
        states, ``u``, ``ua`` (with hardware between design and plant) and
        the design's estimates.

    Examples
    --------
    >>> loop = closed_loop("flc-bndo", params={"l1": 6.0})
    >>> loop.input_labels, loop.output_labels
    (['d'], ['x1', 'x2', 'u', 'dhat'])
    >>> sorted(loop.params.items())
    [('k1', 3.0), ('k2', 5.0), ('l1', 6.0), ('l2', 0.0)]

    FLC-BNDO seeing the applied input, with ``|u| <= 4`` and noisy states:

    >>> import flc_blocks as fb
    >>> loop = closed_loop(controller("flc-bndo", applied_u=True),
    ...                    actuator=4.0, sensor=fb.measurement_noise(2))
    >>> loop.input_labels, loop.output_labels
    (['d', 'n1', 'n2'], ['x1', 'x2', 'u', 'ua', 'dhat'])
    """
    old = _OLD & set(kwargs) or (set(kwargs) - set(_NAMING_KEYS))
    if old or (sensor is not None and isinstance(sensor, numbers.Real)):
        return _old_closed_loop(controller, plant, actuator, sensor, delay,
                                name, params, kwargs)
    names = naming_keywords("closed_loop", kwargs)
    params = check_params_dict(params)
    if isinstance(controller, str):
        controller, params = _design_of(
            controller, plant if isinstance(plant, Model) else None, params)
    if not isinstance(controller, Controller):
        raise TypeError(f"controller: expected a flc_blocks.Controller or a "
                        f"kind, got {type(controller).__name__}")
    model = controller.model
    hardware = _Hardware(
        actuator=None if actuator is None else act.actuator(
            actuator) if isinstance(actuator, numbers.Real) else
        _check_block("actuator", actuator),
        sensor=_sensors(sensor, model.n),
        delay=None if delay is None else check_positive("delay", delay)
        if isinstance(delay, numbers.Real) else _check_block("delay", delay),
        name=controller.kind if name is None else name,
        params=params,
        names={k: names[k] for k in ("inputs", "outputs", "states")})
    check_gain_set(model.n, hardware.params,
                   integral=controller.kind == "flc-i")
    return _wire(controller, _plant_of(plant, model), hardware)


_NAMING_KEYS = ("inputs", "outputs", "states", "input", "output", "state")


def _design_of(kind, model, params):
    """A kind's design for ``model`` with the parameters of ``params`` that
    are its own (``wo`` too, for the kinds built with it), and the others,
    for the loop."""
    ctrl = controller(kind, model)
    own = set(ctrl.params) | ({"wo"} if kind in _WO_KINDS else set())
    design = {k: v for k, v in params.items() if k in own}
    if design:
        ctrl = controller(kind, model, params=design)
    return ctrl, {k: v for k, v in params.items() if k not in own}


def _discretized(b, dt):
    """A block with states in a sampled-data loop: on its own, by RK4."""
    if dt and b.nstates and not b.isdtime(strict=True):
        return discretize(b, dt)
    return b


def _wire(ctrl, plant, hw, dt=0, per_sample=None, sampled=False):
    """The loop of `closed_loop` (``dt`` 0) or its sampled-data form
    (`sample`, ``sampled``: every block with states discretized at ``dt``,
    holds of ``per_sample`` steps unless None, a delay exact)."""
    model = ctrl.model
    xs = list(model.states)
    n = model.n
    blocks, connections = [], []

    def add(b):
        b = [_discretized(p, dt) for p in parts(b)]
        blocks.extend(b)

    _shared_values(plant, ctrl)
    add(plant)
    connections += links(plant)
    inplist = [ins(plant, d) for d in model.names]
    own_inputs = list(model.names)
    measured = [out(plant, x) for x in xs]
    for s in hw.sensor:
        add(s)
        connections += links(s)
        connections += [[dst, m] for sig, m in zip(s.input_labels, measured)
                        for dst in ins(s, sig)]
        for sig in s.input_labels[n:]:
            inplist.append(ins(s, sig))
            own_inputs.append(sig)
        measured = [out(s, sig) for sig in s.output_labels[:n]]
    add(ctrl)
    connections += [c for c in links(ctrl) if c[0] not in ctrl.feedback]
    hold = delay = None
    if per_sample is not None:
        sample_x = act.sample_hold(per_sample, signals=xs, name="zoh_x",
                                   dt=dt)
        hold = act.sample_hold(per_sample, name="zoh_u", dt=dt)
        blocks += [sample_x, hold]
        connections += [[f"zoh_x.{x}", m] for x, m in zip(xs, measured)]
        measured = [f"zoh_x.{x}_h" for x in xs]
    connections += [[dst, m] for x, m in zip(xs, measured)
                    for dst in ins(ctrl, x)]
    command = out(ctrl, "u")
    if hold is not None:
        connections.append(["zoh_u.u", command])
        command = "zoh_u.u_h"
    if isinstance(hw.delay, numbers.Real):
        if not sampled:
            delay = act.transport_delay(hw.delay)
        else:
            per = per_sample or 1
            period = per * (1.0 if dt is True else dt)
            samples = hw.delay / period
            if abs(samples - round(samples)) > 1e-9 * samples:
                raise ValueError(f"delay: must be a whole number of samples "
                                 f"({period:.6g} s) in a sampled loop, got "
                                 f"{hw.delay} s")
            delay = act.sample_hold(per, n_delay=int(round(samples)),
                                    name="delay", dt=dt)
    elif hw.delay is not None:
        delay = _single("delay", hw.delay)
    connections += [[dst, command] for dst in ctrl.feedback]
    asked = command
    if delay is not None:
        delay = _discretized(delay, dt if sampled else 0)
        blocks.append(delay)
        connections.append([f"{delay.name}.{delay.input_labels[0]}", asked])
        asked = f"{delay.name}.{delay.output_labels[0]}"
    applied = asked
    if hw.actuator is not None:
        a = _discretized(_single("actuator", hw.actuator),
                         dt if sampled else 0)
        blocks.append(a)
        connections.append([f"act.{a.input_labels[0]}", asked])
        applied = f"act.{a.output_labels[0]}"
        if "du" in ctrl.input_labels:     # FLC-I's anti-windup
            blocks.append(picklable(ct.summing_junction(
                ["ua", "-u"], "du", name="excess")))
            connections += [["excess.ua", applied], ["excess.u", asked]] + [
                [dst, "excess.du"] for dst in ins(ctrl, "du")]
    connections += [[dst, applied] for dst in ins(plant, "u")]
    if "ua" in ctrl.input_labels:
        connections += [[dst, applied] for dst in ins(ctrl, "ua")]
    outlist = [out(plant, x) for x in xs] + [out(ctrl, "u")]
    own_outputs = xs + ["u"]
    if applied != out(ctrl, "u"):
        outlist.append(applied)
        own_outputs.append("ua")
    for s in ctrl.output_labels[1:]:
        outlist.append(out(ctrl, s))
        own_outputs.append(s)
    name = hw.name
    loop = ct.interconnect(
        blocks, connections=connections, inplist=inplist,
        inputs=rename("inputs", own_inputs, hw.names["inputs"], name),
        outlist=outlist,
        outputs=rename("outputs", own_outputs, hw.names["outputs"], name),
        name=name, check_unused=False)
    if hw.names["states"] is not None:
        loop.set_states(rename("states", loop.state_labels,
                               hw.names["states"], name))
    loop.__class__ = ClosedLoop
    loop.controller, loop.plant, loop.hardware = ctrl, plant, hw
    _set_params(loop, hw.params)
    return picklable(loop)


def _shared_values(plant, ctrl):
    """A plant and a design that share a parameter name share its value:
    python-control's parameters are not namespaced, so a loop would run
    both with one of them."""
    for name in sorted(set(plant.params) & set(ctrl.params)):
        if plant.params[name] != ctrl.params[name]:
            raise ValueError(
                f"plant: its parameter {name} = {plant.params[name]!r} "
                f"differs from the design's {ctrl.params[name]!r}; a loop "
                f"has one value per name (python-control's parameters are "
                f"not namespaced): give the plant a model whose parameters "
                f"have names of their own")


def _set_params(loop, params):
    """The loop's parameters with ``params`` over its blocks' values, each a
    parameter of one of its blocks, checked by its rule."""
    if not params:
        return
    unknown = sorted(set(params) - set(loop.params), key=str)
    if unknown:
        raise ValueError(f"params: the loop '{loop.name}' has no "
                         f"parameter(s) {unknown}; it has "
                         f"{sorted(loop.params, key=str)}")
    values = {k: check(k, v) for k, v in params.items()}

    def leaves(sys):
        inner = getattr(sys, "continuous", None) or sys
        if isinstance(inner, ct.InterconnectedSystem):
            for sub in inner.syslist:
                yield from leaves(sub)
        elif getattr(inner, "kernel", None) is not None:
            yield inner
    for b in leaves(loop):
        b.kernel.check(b.params | values)
    loop.params = loop.params | values


def sample(sys, dt, *, rate=None, per_block=False):
    """A system in discrete time: one RK4 step per sample, or a sampled-data
    loop.

    Parameters
    ----------
    sys : control.InputOutputSystem
        A continuous system: a `ClosedLoop` (``rate`` is taken only then),
        a design, any block or diagram.
    dt : float or True
        The step h > 0 (True: python-control's unspecified period, a unit
        step).
    rate : float, optional
        The controller's sample rate in Hz, 1/(rate dt) a whole number of
        steps (``n_hold``): a sampled-data loop, every block with states
        discretized on its own at ``dt`` (the plant's step), the measured
        states sampled and the design's output held at ``rate`` (zero-order
        holds ``zoh_x``, ``zoh_u``), a delay exact.  Without it the whole
        system is one discrete block (`flc_blocks.discretize`): the paper's
        diagram stepped at its sampling, the disturbance held over the
        step.
    per_block : bool
        Without ``rate``: every block of a `ClosedLoop` discretized on its
        own at ``dt`` and no holds, a delay exact (the controller sampled at
        every step; ``rate = 1/dt`` with its holds, which are then the
        identity, gives the same numbers with more states).

    Returns
    -------
    control.NonlinearIOSystem or ClosedLoop
        The discrete system.

    Examples
    --------
    >>> loop = sample(closed_loop("flc-bndo"), 0.001)
    >>> loop.dt, loop.state_labels
    (0.001, ['plant_x1', 'plant_x2', 'obs_p'])
    >>> loop = sample(closed_loop("flc-bndo", actuator=4.0, delay=0.01),
    ...               0.001, rate=100)
    >>> loop.params["n_hold"], loop.params["n_delay"]
    (10.0, 1.0)
    """
    if rate is None and not per_block:
        return discretize(sys, dt)
    if not isinstance(sys, ClosedLoop) or sys.isdtime(strict=True):
        raise TypeError(f"rate, per_block: a sampled-data loop is built from "
                        f"a continuous flc_blocks.ClosedLoop, got "
                        f"{type(sys).__name__}")
    dt = check_dt(dt)
    if not dt:
        raise ValueError("dt: sample needs a step dt > 0 or True")
    if rate is None:
        return _wire(sys.controller, sys.plant, sys.hardware, dt, None, True)
    step = 1.0 if dt is True else dt
    per_sample = 1.0 / (check_positive("rate", rate) * step)
    if abs(per_sample - round(per_sample)) > 1e-9 * per_sample:
        raise ValueError(f"rate: 1/(rate dt) must be a whole number of "
                         f"steps, got {per_sample:.6g} (rate = {rate}, dt = "
                         f"{dt})")
    return _wire(sys.controller, sys.plant, sys.hardware, dt,
                 int(round(per_sample)), True)


# -- the 0.1 spellings --------------------------------------------------------

#: The 0.1 keywords of closed_loop that the new verbs took over.
_OLD = {"model", "plant_model", "noise", "dt", "sampled", "learner",
        "derivative", "front", "rate", "applied_u", "plant_error"}


def _old_closed_loop(kind, plant, actuator, sensor, delay, name, params,
                     kwargs, warn=True):
    """``closed_loop(kind, **0.1 keywords)``, with one DeprecationWarning
    naming the new call (unless the caller gave its own, ``warn``)."""
    from .sldo import _old_front, scaled_learner
    kw = dict(kwargs)
    names = {k: kw.pop(k) for k in _NAMING_KEYS if k in kw}
    model = kw.pop("model", None)
    plant_model = kw.pop("plant_model", plant)
    noise, dt = kw.pop("noise", False), kw.pop("dt", 0)
    sampled, rate = kw.pop("sampled", False), kw.pop("rate", None)
    learner, front = kw.pop("learner", None), kw.pop("front", None)
    applied_u = kw.pop("applied_u", False)
    plant_error = kw.pop("plant_error", None)
    params = check_params_dict(params)
    if "l" in params:                       # 0.1 took l=(l1, l2) there too
        kw["l"], params = params["l"], {k: v for k, v in params.items()
                                        if k != "l"}
    if "l" in kw:                           # the 0.1 l=(l1, l2)
        if "l1" in kw or "l2" in kw:
            raise TypeError("closed_loop: give either l=(l1, l2) "
                            "(deprecated) or l1, l2")
        kw["l1"], kw["l2"] = check_pair("l", kw.pop("l"), "(l1, l2)")
    structure = {k: kw.pop(k) for k in ("n_mf", "type2", "learn_q",
                                        "innovation") if k in kw}
    scaled = kw.pop("scaled_learner", False)
    model = paper_model() if model is None else _check_model(model)
    derivative = kw.pop("derivative", None)
    if kind in ("flc-sldo", "smc-sldo") and (derivative is not None
                                             or "wo" in kw):
        front = _old_front(model, {"derivative": derivative,
                                   "wo": kw.pop("wo", None)}, front,
                           warn=False)
    elif derivative is not None:
        raise TypeError(f"closed_loop: derivative not taken by {kind!r}")
    unknown = sorted(k for k in kw if lookup(k) is None)
    if unknown:
        raise TypeError(f"closed_loop: unexpected keyword argument(s) "
                        f"{unknown}")
    if structure or scaled:
        if learner is not None:
            raise TypeError(f"closed_loop: {sorted(structure)} set what the "
                            f"block given as learner replaces")
        from .t2nfs import t2nfs
        inner = t2nfs(**{k: v for k, v in structure.items()
                         if k in ("n_mf", "type2", "learn_q")})
        learner = scaled_learner(inner) if scaled else inner
    innovation = structure.get("innovation", "sldo")
    sensor_was_number = isinstance(sensor, numbers.Real)
    if sensor_was_number:
        sensor = act.quantizer(sensor, signals=list(model.states))
    chain = ([measurement_noise(model.n)] if noise else []) + (
        [] if sensor is None else list(sensor) if isinstance(
            sensor, (list, tuple)) else [sensor])
    gains = kw | params
    if kind == "flc-i" and not applied_u:
        gains.pop("t_aw", None)             # 0.1 ignored it without a limit
    ctrl = controller(kind, model, front=front, learner=learner,
                      innovation=innovation, applied_u=applied_u,
                      params=gains or None)
    if plant_error is not None:
        eps_a, eps_b = plant_error
        plant_sys = act.perturbed_plant(
            model if plant_model is None else plant_model,
            params={"eps_a": eps_a, "eps_b": eps_b})
    else:
        plant_sys = plant_model
    shown = list(kwargs) + (["sensor"] if sensor_was_number else [])
    if warn:
        deprecated(
            f"closed_loop({kind!r}, {', '.join(f'{k}=' for k in shown)})",
            _new_call(kind, model, front, learner, applied_u, gains,
                      plant_model, plant_error, actuator, chain, delay, dt,
                      sampled, rate))
    loop = closed_loop(ctrl, plant_sys, actuator=actuator,
                       sensor=chain or None, delay=delay,
                       name=kind if name is None else name, **names)
    if dt and (sampled or rate is not None):
        return sample(loop, dt, rate=rate, per_block=rate is None)
    if sampled:
        raise ValueError("sampled: needs a sample time dt > 0 (rate= makes "
                         "the loop sampled)")
    return sample(loop, dt) if dt else loop


def _block_call(b):
    """How a sensor block of the 0.1 keywords is made in 0.2."""
    if b.name == "adc":
        return f"quantizer({b.params['q_step']!r})"
    return f"measurement_noise({b.ninputs // 2})"


def _new_call(kind, model, front, learner, applied_u, params, plant,
              plant_error, actuator, sensor, delay, dt, sampled, rate):
    """The 0.2 call that builds what a 0.1 closed_loop call did, as text."""
    design = [repr(kind)] + (["model"] if model is not paper_model() and
                             model != paper_model() else [])
    design += ["front=..."] * (front is not None) + \
        ["learner=..."] * (learner is not None) + \
        ["applied_u=True"] * applied_u + \
        [f"params={params!r}"] * bool(params)
    ctrl = f"controller({', '.join(design)})" if len(design) > 1 else \
        repr(kind)
    loop = [ctrl] + (["perturbed_plant(model, params={'eps_a': ..., "
                      "'eps_b': ...})"] if plant_error is not None else
                     ["plant"] if plant is not None else [])
    loop += [f"actuator={actuator!r}"] * (actuator is not None)
    loop += [f"sensor=[{', '.join(_block_call(b) for b in sensor)}]"] * \
        bool(sensor)
    loop += [f"delay={delay!r}"] * (delay is not None)
    text = f"closed_loop({', '.join(loop)})"
    if dt and rate is not None:
        return f"sample({text}, {dt!r}, rate={rate!r})"
    if dt and sampled:
        return f"sample({text}, {dt!r}, per_block=True)"
    return f"sample({text}, {dt!r})" if dt else text


def learner_loop(learner, *, noise=False, model=None, plant_model=None,
                 name="flc-sldo", **gains):
    """``closed_loop("flc-sldo", ...)`` around a learner (deprecated:
    ``closed_loop(controller("flc-sldo", learner=learner))``)."""
    deprecated("learner_loop(learner, ...)",
               "closed_loop(controller('flc-sldo', model, learner=learner, "
               "params=...), plant)")
    return _old_closed_loop("flc-sldo", plant_model, None, None, None, name,
                            None, gains | {"learner": learner,
                                           "noise": noise, "model": model},
                            warn=False)


#: The full initial state of a closed loop (or any diagram of blocks): the
#: plant at the values given, its other states at 0
#: (`flc_blocks.realization.initial_state`).
initial_state = _initial_state
