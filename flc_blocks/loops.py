"""The paper's closed loops, wired by signal name with `control.interconnect`.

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
                          (``derivative="hodo"``) + FLC-SLDO (53)
``"flc-hodo"``            plant (1) + the observer + the law (53) fed by
                          its estimates of d and d'; no SLDO, no learner
``"smc-do"``,             plant (1) + BNDO (7) or SLDO + SMC-DO
``"smc-sldo"``            (`flc_blocks.smc_do`)
========================  =================================================

Every loop has the input ``d`` (and ``n1``, ``n2`` with ``noise=True``: noise
added to the states that observers and controllers see, docs/deviations.md,
'Measurement noise') and
the outputs ``x1``, ``x2``, ``u``, and ``dhat`` for loops with an observer
(for a model of order n with named disturbances: the inputs by those
names, the outputs ``x1``, ..., ``xn``, ``u`` and the estimates,
`flc_blocks.model.estimate_name`).
Their parameters are spelled as in ``loop.params`` (``k1``, ``k2``, ``ki``,
``l1``, ``l2``, ``eta``, ``alpha``, ``wo``, ``wf``, ``zeta``,
``sgn_delta``), in
`closed_loop`'s keywords, its ``params=`` and python-control's run-time
``params`` alike.  `learner_loop` is FLC-SLDO around any learner block.

A kind is added by its parameters in `_order_defaults` (or
`_sldo_defaults`) and a branch in `_observer_and_controller` (its blocks).
Every kind takes a model of any order n and any disturbed channels
(docs/nth_order.md), one observer per disturbance; the SLDO of channel
j >= 2 names its parameters for the channel (`flc_blocks.sldo.
channel_param`: ``eta_2``, ``alpha_2``, its BNDO's ``l2_2`` for l1, ...)
and its outputs other than the estimate and its rate carry the
disturbance's name (``tau_n_d2``) when the model has several.
"""

from functools import partial
import numbers

import control as ct

from .bndo import bndo, bndo_gain_names, deprecated_l
from .controllers import _gains, derivative_name, flc, flc_bndo, flc_i, \
    flc_sldo
from .derivatives import higher_order_observer
from .model import paper_model
from .plant import _check_model, plant, sensor as noise_sensor
from .realization import discretize, initial_state as _initial_state, \
    picklable, rename, singular_names
from .smc import smc_do, surface_gain_names
from .validation import check_dt, check_pair, check_positive

__all__ = ["KINDS", "DESIGN_KINDS", "PEER_KINDS", "closed_loop",
           "learner_loop", "initial_state"]

#: The paper's four designs, as `closed_loop` names them.
KINDS = ("flc", "flc-i", "flc-bndo", "flc-sldo")
#: Beyond the paper: the designs on the higher-order disturbance observer,
#: the SLDO on it and the observer alone in the law (53).
DESIGN_KINDS = ("flc-sldo-hodo", "flc-hodo")
#: The paper's peer (its reference Yang2013), kept apart from the paper's own
#: four, which the reproduction's figures and tables iterate over.
PEER_KINDS = ("smc-do", "smc-sldo")

#: The kinds with an SLDO, and the realization each fixes (None: the
#: ``derivative=`` given, the paper's filter by default).
_SLDO_KINDS = {"flc-sldo": None, "smc-sldo": None, "flc-sldo-hodo": "hodo"}

#: The BNDO's own gain and the higher-order observer's bandwidth, the
#: paper's l1 = 5 and the project's wo = 50, for every channel.
_L_MAIN, _WO = 5.0, 50.0


def _order_defaults(kind, model):
    """The parameters of a kind of any order for the model: the law's gains
    (the paper's for n = 2, `flc_blocks.controllers`), then each BNDO's row
    (`flc_blocks.bndo.bndo_gain_names`: the paper's l1 = 5, l2 = 0) or the
    observers' bandwidth ``wo``."""
    p = _smc_gains(model) if kind.startswith("smc") else \
        _gains(model, None, None, None, integral=kind == "flc-i")
    if kind in ("flc-bndo", "smc-do"):
        for j in model.channels:
            names = bndo_gain_names(model.n, j)
            p |= dict.fromkeys(names, 0.0) | {names[j - 1]: _L_MAIN}
    if kind == "flc-hodo":
        p["wo"] = _WO
    return p


#: The SLDO kinds' parameters that a learner given to `closed_loop`
#: replaces; a derivative realization takes only its own tuning
#: (`flc_blocks.sldo`): the others' are then not taken.
_LEARNER_REPLACES = ("alpha", "n_mf", "type2", "learn_q", "sgn_delta")


def _smc_gains(model):
    """`flc_blocks.smc_do`'s default gains for the model (the paper peer's
    c_s = 1, k_s = 4, phi_s = 0.1 for n = 2)."""
    return {k: v for k, v in smc_do(model).params.items()
            if k not in model.params}


#: The SLDO's settings that fix its structure, one for all channels; its
#: other settings are run-time parameters, named per channel.
_SLDO_STRUCTURE = ("n_mf", "type2", "learn_q", "innovation")


def _sldo_defaults(kind="flc-sldo", model=None, scaled=False):
    """The SLDO kinds' parameters: the law's gains, then each channel's
    SLDO's (`flc_blocks.sldo.SLDO_DEFAULTS`, the paper's, under
    `flc_blocks.sldo.channel_param`'s names; ``l2`` only in channel 1),
    ``scaled_learner`` (off: the paper's) and, with it on (``scaled``),
    each channel's scales (`flc_blocks.sldo.learner_scaling`)."""
    from .sldo import SCALE_NAMES, SLDO_DEFAULTS, channel_param
    model = paper_model() if model is None else model
    own = {}
    for i, j in enumerate(model.channels):    # the structure once, first
        own |= {k if k in _SLDO_STRUCTURE else channel_param(k, j): v
                for k, v in SLDO_DEFAULTS.items()
                if k != "derivative" and (j == 1 or k != "l2")
                and (i == 0 or k not in _SLDO_STRUCTURE)}
        if scaled:
            own |= {channel_param(k, j): 1.0 for k in SCALE_NAMES}
    own["scaled_learner"] = False
    return (_smc_gains(model) if kind.startswith("smc") else
            _gains(model, None, None, None)) | own


def _parameters(kind, gains, params, applied_u=False, model=None):
    """The kind's parameters for the design model: the paper's, the
    keywords over them, then ``params=`` over those (the old
    ``l=(l1, l2)`` warned and converted)."""
    kinds = KINDS + DESIGN_KINDS + PEER_KINDS
    if kind not in kinds:
        raise ValueError(f"kind: must be one of {kinds}, got {kind!r}")
    model = paper_model() if model is None else model
    scaled = bool((params or {}).get("scaled_learner",
                                     gains.get("scaled_learner", False)))
    defaults = _sldo_defaults(kind, model, scaled) \
        if kind in _SLDO_KINDS else \
        _order_defaults(kind, model)
    if kind == "flc-i" and applied_u:
        defaults = defaults | {"t_aw": 1.0}     # its anti-windup
    if params is not None and not isinstance(params, dict):
        raise TypeError(f"params: expected a dict, got "
                        f"{type(params).__name__}")
    merged = {}
    for source in (gains, params or {}):
        source = dict(source)
        if "l" in source and "l1" in defaults:
            if "l1" in source or "l2" in source:
                raise TypeError("closed_loop: give either l=(l1, l2) "
                                "(deprecated) or l1, l2")
            source["l1"], source["l2"] = deprecated_l(source.pop("l"),
                                                      "closed_loop")
        merged |= source
    unknown = set(merged) - set(defaults)
    if unknown:
        raise TypeError(f"closed_loop: unknown parameter(s) "
                        f"{sorted(unknown)} for kind {kind!r}; it takes "
                        f"{sorted(defaults)}")
    return defaults | merged


def _derivative(kind, given):
    """The SLDO's ``derivative`` argument: the one given, else the one the
    kind fixes (None with a ``front``, or for the default)."""
    if "derivative" in given or "front" in given:
        return given.get("derivative")
    return _SLDO_KINDS[kind]


def _given_blocks(kind, given, gains, params, channels=(1,)):
    """The blocks and realization given to replace the SLDO's own, checked,
    and the parameters they make unused (each SLDO's, of ``channels``)."""
    given = {k: v for k, v in given.items() if v is not None}
    if kind not in _SLDO_KINDS:
        if given:
            raise TypeError(f"closed_loop: {sorted(given)} only for the SLDO "
                            f"kinds {tuple(_SLDO_KINDS)}, not {kind!r}")
        return given, set()
    from .sldo import _TUNING, _TUNING_NAMES, _realization, channel_param
    from .sldo_options import DERIVATIVES

    def every_channel(names):             # l2: channel 1's row only
        return {channel_param(k, j) for k in names for j in channels
                if j == 1 or k != "l2"}
    if _SLDO_KINDS[kind] is not None and "derivative" in given:
        raise TypeError(f"closed_loop: derivative not taken by {kind!r}, "
                        f"whose name fixes it ({_SLDO_KINDS[kind]!r}); give "
                        f"front= to retune its observer")
    realization = _realization(_derivative(kind, given), given.get("front"))
    unused = every_channel(set(_TUNING_NAMES) - set(_TUNING[realization]))
    named = set(gains) | set(params or {})
    if "l" in named:
        named |= {"l1", "l2"}
    clash = sorted(unused & named)
    if clash:
        takes = "; ".join(f"{k!r} takes {', '.join(v)}"
                          for k, v in DERIVATIVES.items())
        raise TypeError(f"closed_loop: {clash} not taken with derivative="
                        f"{realization!r} (the default is 'filter'; "
                        f"{takes})")
    if "learner" in given:
        replaced = every_channel(_LEARNER_REPLACES)
        unused |= replaced
        clash = sorted(replaced & named)
        if clash:
            raise TypeError(f"closed_loop: {clash} set what the block given "
                            f"as learner replaces; not taken with it (set "
                            f"such values on that block)")
    return given, unused


def _observer_and_controller(kind, model, p, dt, given=None):
    """The kind's observers and controller ``ctrl``: a list of pairs (an
    observer, the outputs the loop passes on as pairs (the loop's name, the
    observer's), its estimate first), one observer per disturbance
    (`_observer_name`); ``given`` the SLDO's blocks given to
    `closed_loop`."""
    gains = {f"k{m}": p[f"k{m}"] for m in range(1, model.n + 1)
             if f"k{m}" in p}
    if kind == "flc":
        return [], flc(model, gains=gains, name="ctrl", dt=dt)
    if kind == "flc-i":
        return [], flc_i(model, gains=gains | {"ki": p["ki"]}, name="ctrl",
                         anti_windup="t_aw" in p,
                         t_aw=p.get("t_aw", 1.0), dt=dt)
    if kind in ("flc-bndo", "smc-do"):
        return [(bndo(model, disturbance=d, name=_observer_name(model, d),
                      gains=[p[k] for k in bndo_gain_names(model.n, j)],
                      dt=dt), [(e, e)])
                for d, j, e in map(model.pick, model.names)], \
            flc_bndo(model, gains=gains, name="ctrl", dt=dt) \
            if kind == "flc-bndo" else _smc(model, p, False, dt)
    if kind == "flc-hodo":
        return [(higher_order_observer(model, disturbance=d, wo=p["wo"],
                                       name=_observer_name(model, d),
                                       dt=dt),
                 [(derivative_name(e, i),) * 2 for i in range(model.n - j
                                                              + 1)])
                for d, j, e in map(model.pick, model.names)], \
            flc_sldo(model, gains=gains, orders="full", name="ctrl", dt=dt)
    observers = [_sldo_observer(kind, model, p, dt, given or {}, d)
                 for d in model.names]
    # a front end's estimates of d_j'' where the chain needs them (n - j
    # >= 2; docs/nth_order.md, 'The SLDO'); none at the paper's n = 2
    second = any("dhat_d2" in obs.output_labels for obs, _ in observers)
    ctrl = _smc(model, p, True, dt) if kind == "smc-sldo" else \
        flc_sldo(model, gains=gains, orders=2 if second else None,
                 name="ctrl", dt=dt)
    return observers, ctrl


def _sldo_observer(kind, model, p, dt, given, disturbance):
    """The SLDO of one disturbance, its parameters those of its channel
    (`flc_blocks.sldo.channel_param`), and its outputs as the loop names
    them: its estimate and rate by the estimate's name, the others with
    the disturbance's name when the model has several."""
    from .sldo import SCALE_NAMES, _TUNING_NAMES, channel_param, sldo
    from .t2nfs import t2nfs
    _, j, e = model.pick(disturbance)
    own = {k: p[channel_param(k, j)] for k in
           ("l1", "eta", "alpha", "sgn_delta") + _TUNING_NAMES
           if channel_param(k, j) in p and (j == 1 or k != "l2")}
    scales = {channel_param(k, j): p[channel_param(k, j)]
              for k in SCALE_NAMES if p["scaled_learner"]}
    learner = given.get("learner")
    if learner is None:
        learner = t2nfs(own["alpha"], p["n_mf"], type2=p["type2"],
                        learn_q=p["learn_q"], sgn_delta=own["sgn_delta"])
    obs = sldo(model, own["l1"], own["eta"], learner=learner,
               innovation=p["innovation"], derivative=_derivative(kind, given),
               front=given.get("front"), disturbance=disturbance,
               scaled_learner=p["scaled_learner"], params=scales or None,
               name=_observer_name(model, disturbance), dt=dt,
               **{k: own[k] for k in _TUNING_NAMES if k in own})
    several = len(model.names) > 1
    loop_name = {"dhat": e, "dhat_rate": derivative_name(e, 1),
                 "dhat_d2": derivative_name(e, 2)}
    return obs, [(loop_name.get(s, f"{s}_{disturbance}" if several else s),
                  s) for s in obs.output_labels]


def _observer_name(model, disturbance):
    """``obs`` for a model with one disturbance (the paper's), else
    ``obs_<name>``."""
    return "obs" if len(model.names) == 1 else f"obs_{disturbance}"


def _smc(model, p, rate, dt):
    return smc_do(model, [p[k] for k in surface_gain_names(model.n)],
                  p["k_s"], boundary=p["phi_s"], rate=rate, name="ctrl",
                  dt=dt)


@singular_names
def closed_loop(kind, *, model=None, plant_model=None, noise=False, dt=0,
                sampled=False, learner=None, derivative=None, front=None,
                actuator=None, sensor=None, delay=None, rate=None,
                applied_u=False, plant_error=None,
                inputs=None, outputs=None, states=None, name=None,
                params=None, **gains):
    """Plant, observer and controller of one of the paper's designs.

    Parameters
    ----------
    kind : str
        The design: the paper's four (`KINDS`: "flc", "flc-i", "flc-bndo",
        "flc-sldo"), the higher-order observer's designs beyond the paper
        (`DESIGN_KINDS`: "flc-sldo-hodo", "flc-hodo") or the paper's peer
        (`PEER_KINDS`: "smc-do", "smc-sldo"); module notes.
    model : Model, optional
        The model the controller and observer are designed with; the paper's
        (55) by default.
    plant_model : Model, optional
        The plant's true dynamics; ``model`` by default (set it to study
        model mismatch).
    noise : bool
        Add the inputs ``n1``, ``n2`` (measurement noise on x1, x2; for an
        n-th order model ``n1``, ..., ``nn``).
    dt : float, True or None
        python-control's time base.  0 or None for the continuous loop.
        ``dt > 0`` gives the discrete loop: the whole continuous loop
        advanced by one RK4 step per sample, the disturbance and noise held
        over the step (`discretize`), which is a fixed-step simulation of
        the paper's diagram as at its 1 ms sampling.  True: the same with a
        unit step (python-control's unspecified sampling period).
    sampled : bool
        With ``dt > 0``: discretize every block separately instead, so that
        observers and controllers see the plant's states only at the samples
        and hold their outputs in between (a sampled-data implementation).
        The SLDO is sensitive to this, see the README.
    learner : NonlinearIOSystem, optional
        The SLDO kinds: the learner inside the SLDO in place of the
        T2NFS built from ``alpha``, ``n_mf``, ``type2``, ``learn_q``,
        ``sgn_delta`` (which are then not taken; the learner's own
        parameters join ``loop.params``), e.g.
        `flc_blocks.learners.sign_integrator`; a continuous block with the
        learner's signals (`flc_blocks.sldo`).
    derivative : {"filter", "hodo", "levant"} or NonlinearIOSystem, optional
        FLC-SLDO and SMC-SLDO: how the SLDO makes xi1, xi2
        (`flc_blocks.sldo`): ``"filter"`` by default, the paper's BNDO and
        the linear filter of its estimate (tuned by ``l2``, ``wf``,
        ``zeta``); ``"levant"``, the BNDO and Levant's differentiator of
        its estimate (tuned by ``l2``, ``L``, ``h``); a block
        differentiating the BNDO's estimate (e.g.
        `flc_blocks.derivatives.levant_differentiator`; tuned on the block,
        ``l2`` the BNDO's); or ``"hodo"``, the higher-order disturbance
        observer in place of the BNDO (tuned by ``wo``; the kind
        ``"flc-sldo-hodo"`` names this design).  Another realization's
        tuning is refused; "flc-sldo-hodo" takes no ``derivative``.
    front : NonlinearIOSystem, optional
        The SLDO kinds: a block replacing the BNDO and the derivative
        realization both (e.g. a retuned `flc_blocks.derivatives.hodo`),
        passed to `flc_blocks.sldo`; then no tuning is taken.
    actuator : float or NonlinearIOSystem, optional
        Between the controller and the plant: a limit ``u_max`` (a float,
        `flc_blocks.actuators.actuator`) or an actuator block (input ``u``,
        one output), e.g. ``actuator(5.0, rate_max=50.0)``.
    sensor : float or NonlinearIOSystem, optional
        The measurement's resolution ``q_step`` (a float,
        `flc_blocks.actuators.quantizer`) or a block of inputs ``x1``,
        ``x2`` and two outputs, after the noise of ``noise=True``.
    delay : float or NonlinearIOSystem, optional
        A transport delay of the controller's output, in seconds.  In a
        sampled loop (``sampled`` or ``rate``) exact, a whole number of
        samples (`flc_blocks.actuators.sample_hold`, parameter
        ``n_delay``); in a continuous one (and its discretization) the
        third-order Pade approximation
        (`flc_blocks.actuators.transport_delay`, its error stated there) or
        the delay block given.
    rate : float, optional
        The controller's sample rate in Hz, with ``dt > 0`` the plant's
        step (1/(rate dt) = ``n_hold`` a whole number): the measured states
        sampled and the controller's output held at that rate (zero-order
        holds); the loop is ``sampled``, its observers integrated over
        each sample period with the samples held.
    applied_u : bool
        The designs see the input the plant receives (after delay, hold and
        actuator) instead of the controller's output (the paper's loop,
        where they are equal): the observers' model term b(x) u (the BNDO
        (7), the SLDO's) takes it, and FLC-I integrates with
        back-calculation anti-windup (`flc_blocks.flc_i`, parameter
        ``t_aw``).  docs/deviations.md, 'The ideal loop'.
    plant_error : (float, float), optional
        Relative errors (eps_a, eps_b) of the plant's a(x), b(x) against
        the design's, as run-time parameters ``eps_a``, ``eps_b``
        (`flc_blocks.actuators.model_error`).
    inputs, outputs, states : list of str, dict or int, optional
        python-control's naming keywords: new names for the loop's signals
        (`flc_blocks.realization.rename`), e.g. ``inputs={"d": "w"}``.
    name : str, optional
        The loop's name; ``kind`` by default.
    params : dict, optional
        python-control's parameter keyword: design parameters by name, over
        ``**gains``.
    **gains
        Design parameters, the paper's by default: ``k1=3, k2=5`` for all,
        ``ki=3`` (FLC-I), ``l1=5, l2=0`` (FLC-BNDO; FLC-SLDO takes ``l2`` with a
        BNDO in front), and for
        FLC-SLDO ``eta=10``, ``alpha=0.03``, ``sgn_delta=0.05``,
        ``n_mf=(3, 3)``, ``type2=True``, ``learn_q=True`` (the learner,
        `flc_blocks.t2nfs`), ``wf=50``, ``zeta=0.7`` (the filter; with
        ``derivative="hodo"`` ``wo=50`` instead) and ``innovation="sldo"``
        (see `flc_blocks.sldo`).  FLC-SLDO-HODO takes FLC-SLDO's with
        ``wo`` for the filter's; FLC-HODO takes ``k1``, ``k2`` and the
        observer's ``wo=50`` (the observer block's ``l1``, ``eta`` and
        ``tau_lag`` shape only its xi outputs, which FLC-HODO leaves
        unused).
        ``l=(l1, l2)`` is the deprecated spelling of ``l1, l2``.
        SMC-DO and SMC-SLDO take ``c_s=1``, ``k_s=4``, ``phi_s=0.1``
        (`flc_blocks.smc_do`) instead of k1, k2, and the observer's
        parameters as FLC-BNDO and FLC-SLDO do.

    Returns
    -------
    control.InterconnectedSystem
        The loop (for ``dt > 0`` without ``sampled``, its discretization, a
        `control.NonlinearIOSystem` keeping it as ``.continuous``).  With
        any of ``actuator``, ``delay``, ``rate`` it has
        the output ``ua`` after ``u``: the input the plant receives.

    Examples
    --------
    >>> loop = closed_loop("flc-bndo", l1=6.0)
    >>> loop.input_labels, loop.output_labels
    (['d'], ['x1', 'x2', 'u', 'dhat'])
    >>> sorted(loop.params.items())
    [('k1', 3.0), ('k2', 5.0), ('l1', 6.0), ('l2', 0.0)]

    FLC-SLDO with the T2NFS's reduction as its learner:

    >>> from flc_blocks.learners import sign_integrator
    >>> loop = closed_loop("flc-sldo", learner=sign_integrator(0.03))
    >>> [s for s in loop.state_labels if "learner" in s]
    ['obs_learner_tau_n', 'obs_learner_guard_time']

    The higher-order observer's estimates of d and d' in the law (53):

    >>> closed_loop("flc-hodo").output_labels
    ['x1', 'x2', 'u', 'dhat', 'dhat_rate']

    FLC-BNDO with ``|u| <= 4``, run at 100 Hz with one sample of delay:

    >>> loop = closed_loop("flc-bndo", actuator=4.0, rate=100, delay=0.01,
    ...                    dt=0.001, applied_u=True)
    >>> loop.output_labels, loop.params["n_hold"], loop.params["n_delay"]
    (['x1', 'x2', 'u', 'ua', 'dhat'], 10.0, 1.0)
    """
    p = _parameters(kind, gains, params, applied_u,
                    paper_model() if model is None else _check_model(model))
    given, unused = _given_blocks(
        kind, {"learner": learner, "derivative": derivative, "front": front},
        gains, params, (paper_model() if model is None else model).channels)
    p = {k: v for k, v in p.items() if k not in unused}
    dt = check_dt(dt)
    sampled = sampled or rate is not None
    if sampled and not dt:
        raise ValueError("sampled: needs a sample time dt > 0 (rate= makes "
                         "the loop sampled)")
    if dt and not sampled:
        loop = closed_loop(kind, model=model, plant_model=plant_model,
                           noise=noise, actuator=actuator, sensor=sensor,
                           delay=delay, applied_u=applied_u,
                           plant_error=plant_error, inputs=inputs,
                           outputs=outputs, states=states, name=name,
                           **given, **p)
        return discretize(loop, dt)
    model = paper_model() if model is None else model
    plant_model = model if plant_model is None else plant_model
    name = kind if name is None else name

    if (plant_model.n, plant_model.names) != (model.n, model.names):
        raise ValueError(f"plant_model: must have the design model's order "
                         f"and disturbances (n = {model.n}, "
                         f"{list(model.names)}), got n = {plant_model.n}, "
                         f"{list(plant_model.names)}")
    xs = list(model.states)

    blocks = [plant(plant_model, dt=dt)]
    inplist = [[f"plant.{d}"] for d in model.names]
    own_inputs = list(model.names)
    if noise:
        blocks.append(noise_sensor(n=model.n, dt=dt))
        connections = [[f"sensor.{x}", f"plant.{x}"] for x in xs]
        inplist += [[f"sensor.n{i}"] for i in range(1, model.n + 1)]
        own_inputs += [f"n{i}" for i in range(1, model.n + 1)]
        measured = [f"sensor.{x}m" for x in xs]
    else:
        connections, measured = [], [f"plant.{x}" for x in xs]
    real = _real_blocks(plant_model, dt, sampled, actuator, sensor, delay,
                        rate, plant_error)
    measured, command, asked, applied, wiring = _wire_real(real, measured,
                                                           xs)
    connections += wiring + [[f"ctrl.{x}", m] for x, m in
                             zip(xs, measured)]
    outlist = [f"plant.{x}" for x in xs] + ["ctrl.u"]
    own_outputs = xs + ["u"]
    if applied != "ctrl.u":
        outlist.append(applied)
        own_outputs.append("ua")
    seen = applied if applied_u else command

    observers, ctrl = _observer_and_controller(kind, model, p, dt, given)
    act = real["actuator"]
    if "du" in ctrl.input_labels and act is not None:
        # FLC-I's anti-windup: what the actuator did not deliver
        blocks.append(picklable(ct.summing_junction(["ua", "-u"], "du",
                                                    name="excess")))
        connections += [["excess.ua", applied], ["excess.u", asked],
                        ["ctrl.du", "excess.du"]]
    for obs, passed in observers:
        blocks.append(obs)
        connections += [[f"{obs.name}.{x}", m] for x, m in
                        zip(xs, measured)] + [[f"{obs.name}.u", seen]]
        connections += [[f"ctrl.{s}", f"{obs.name}.{o}"] for s, o in passed
                        if s in ctrl.input_labels]
        outlist += [f"{obs.name}.{o}" for _, o in passed]
        own_outputs += [s for s, _ in passed]
    blocks.append(ctrl)
    blocks += [b for b in real.values() if b is not None]

    loop = ct.interconnect(
        blocks, connections=connections, inplist=inplist,
        inputs=rename("inputs", own_inputs, inputs, name), outlist=outlist,
        outputs=rename("outputs", own_outputs, outputs, name), name=name,
        check_unused=False)
    if states is not None:
        loop.set_states(rename("states", loop.state_labels, states, name))
    return picklable(loop)


def _real_blocks(plant_model, dt, sampled, actuator, sensor, delay, rate,
                 plant_error):
    """The blocks of `closed_loop`'s ``actuator``, ``sensor``, ``delay``,
    ``rate``, ``plant_error`` (None where not asked), by role."""
    from . import actuators as act
    per_sample = 1
    if rate is not None:
        per_sample = 1.0 / (check_positive("rate", rate) * dt)
        if abs(per_sample - round(per_sample)) > 1e-9 * per_sample:
            raise ValueError(f"rate: 1/(rate dt) must be a whole number of "
                             f"steps, got {per_sample:.6g} (rate = {rate}, "
                             f"dt = {dt})")
        per_sample = int(round(per_sample))
    hold = None if rate is None else partial(act.sample_hold, per_sample,
                                             dt=dt)
    real = {"sample": hold and hold(signals=list(plant_model.states),
                                    name="zoh_x"),
            "hold": hold and hold(name="zoh_u"), "delay": delay,
            "actuator": actuator, "sensor": sensor, "error": None}
    if isinstance(delay, numbers.Real):
        if not sampled:
            real["delay"] = act.transport_delay(delay)
        else:
            samples = check_positive("delay", delay) / (per_sample * dt)
            if abs(samples - round(samples)) > 1e-9 * samples:
                raise ValueError(f"delay: must be a whole number of samples "
                                 f"({per_sample * dt:.6g} s) in a sampled "
                                 f"loop, got {delay} s")
            real["delay"] = act.sample_hold(per_sample,
                                            delay=int(round(samples)),
                                            name="delay", dt=dt)
    if isinstance(actuator, numbers.Real):
        real["actuator"] = act.actuator(actuator)
    if isinstance(sensor, numbers.Real):
        real["sensor"] = act.quantizer(sensor,
                                       signals=list(plant_model.states))
    if plant_error is not None:
        eps_a, eps_b = check_pair("plant_error", plant_error,
                                  "(eps_a, eps_b)")
        real["error"] = act.model_error(plant_model, eps_a, eps_b)
    for role in ("delay", "actuator", "sensor"):
        b = real[role]
        if b is not None and not isinstance(b, ct.NonlinearIOSystem):
            raise TypeError(f"{role}: expected a number or a block, got "
                            f"{type(b).__name__}")
        if b is not None and dt and b.nstates and not b.isdtime(strict=True):
            real[role] = discretize(b, dt) if sampled else b
    return {role: b if b is None else _named(b, role, plant_model.n)
            for role, b in real.items()}


def _named(b, role, n):
    """The block under its role's name in the loop, its signals checked."""
    want = {"sensor": n, "actuator": 1, "delay": 1}
    if role in want and (b.ninputs, b.noutputs) != (want[role], want[role]):
        raise ValueError(f"{role}: expected a block of {want[role]} input(s) "
                         f"and output(s), got {b.input_labels} -> "
                         f"{b.output_labels}")
    name = {"actuator": "act", "sensor": "adc"}.get(role, b.name)
    if b.name == name:
        return b
    copy = b.copy(name=name) if hasattr(b, "copy") else b
    return picklable(copy)


def _wire_real(real, measured, states):
    """The connections of the blocks of `_real_blocks`: the measured states
    through quantizer and sampler, the controller's output through hold,
    delay, actuator and model error to the plant.  Returns the states the
    designs see, the command they may see, the actuator's input, the
    applied input and the connections."""
    wiring = []

    def through(b, signals):
        if b is None:
            return signals
        wiring.extend([f"{b.name}.{i}", s]
                      for i, s in zip(b.input_labels, signals))
        return [f"{b.name}.{o}" for o in b.output_labels]

    measured = through(real["sample"], through(real["sensor"], measured))
    command = through(real["hold"], ["ctrl.u"])
    asked = through(real["delay"], command)
    applied = through(real["actuator"], asked)
    error = real["error"]
    if error is not None:
        wiring += [["error.u", applied[0]]] + [
            [f"error.{x}", f"plant.{x}"] for x in states]
    wiring.append(["plant.u", "error.up" if error is not None
                   else applied[0]])
    return measured, command[0], asked[0], applied[0], wiring


def learner_loop(learner, *, noise=False, model=None, plant_model=None,
                 name="flc-sldo", **gains):
    """FLC-SLDO (plant, SLDO (16), FLC-SLDO (53)) around any learner block.

    ``closed_loop("flc-sldo", learner=learner, ...)``, the given learner
    inside the SLDO in place of the T2NFS; with ``learner=t2nfs()`` it is
    ``closed_loop("flc-sldo")``.  The paper's gains by default.
    `closed_loop` takes the learner with all its other keywords (``dt``,
    ``sampled``, ``params``, naming).

    Parameters
    ----------
    learner : NonlinearIOSystem
        A continuous learner block (inputs ``xi1``, ``xi2``, ``s``; outputs
        `flc_blocks.t2nfs.LEARNER_OUTPUTS`), e.g. one of
        `flc_blocks.learners`.
    noise : bool
        Add the inputs ``n1``, ``n2``, measurement noise (`sensor`).
    model, plant_model : Model, optional
        Design model and true plant; the paper's (55) by default.
    name : str
        The loop's name.
    **gains
        ``closed_loop``'s design parameters other than the learner's:
        ``k1``, ``k2``, ``l1``, ``eta``, ``innovation``, ``derivative`` and
        its tuning (`flc_blocks.sldo`).

    Returns
    -------
    control.InterconnectedSystem
        Inputs ``d`` (``n1``, ``n2``); the outputs of
        ``closed_loop("flc-sldo")``.

    Examples
    --------
    >>> from flc_blocks.learners import sign_integrator
    >>> loop = learner_loop(sign_integrator(0.03))
    >>> loop.output_labels[:5]
    ['x1', 'x2', 'u', 'dhat', 'dhat_rate']
    """
    return closed_loop("flc-sldo", learner=learner, noise=noise, model=model,
                       plant_model=plant_model, name=name, **gains)


#: The full initial state of a closed loop (or any diagram of blocks): the
#: plant at the values given, its other states at 0
#: (`flc_blocks.realization.initial_state`).
initial_state = _initial_state
