"""The self-learning disturbance observer (SLDO), Section 3.1, Fig. 2.

Feedback-error learning: a conventional estimation law and the T2NFS learner
work in parallel, the former being the learning error of the latter.

.. math::
    \\tau = \\tau_c - \\tau_n \\quad (16), \\qquad
    \\tau_c = \\dot{\\hat d}_{BN} + \\eta\\,\\ddot{\\hat d}_{BN} \\quad (17), \\qquad
    s = \\tau_c + \\ddot{\\hat d}_{BN} / l_1 \\quad (26), \\qquad
    \\dot{\\hat d}_{SL} = \\tau

The SLDO is an interconnect of replaceable blocks:

==============  ============================================  ================
block           equations                                     signals
==============  ============================================  ================
``bndo``,       by default (the paper's design): BNDO (7)     x1, x2, u,
``diff``        with the SLDO's estimate in its innovation    dhat_in -> dhat;
                (notes below) and the filter `differentiator` v -> xi1, xi2
                of its estimate; a derivative block given as
                ``front`` (input ``v``) in the filter's place
``front``       a front end given as ``front`` instead of     x1, x2, u,
                both: the higher-order disturbance observer   dhat_in, tau_n
                (`flc_blocks.derivatives.hodo`), the BNDO's   -> xi1, xi2,
                derivatives from its estimates of d and d'    dhat0
``law``         (17) and (26), `conventional_law`             xi1, xi2 ->
                                                              tau_c, s
``t2nfs``       the learner, `flc_blocks.t2nfs`               xi1, xi2, s ->
                                                              tau_n, ...
``sum``, ``int``  (16) and the estimate's integrator          tau_c, tau_n ->
                                                              tau -> dhat
==============  ============================================  ================

Which estimate the inner BNDO subtracts (docs/deviations.md, 'The BNDO
inside the SLDO'): read literally, an independent BNDO feeds (17) and the
estimate jumps by :math:`\\eta l_1` times a step in d.  The paper's own error dynamics
(43) hold only if :math:`\\dot{\\hat d}_{BN} = l_1 (d - \\hat d_{SL})`, so by
default the BNDO inside the SLDO uses :math:`\\hat d_{SL}` in its innovation
(``innovation="sldo"``); ``innovation="bndo"`` gives the literal reading, for
comparison only.

Derivatives of the BNDO's estimate (docs/deviations.md, 'Derivatives of
the BNDO's estimate'): :math:`\\xi_1 = \\dot{\\hat d}_{BN}` and
:math:`\\xi_2 = \\ddot{\\hat d}_{BN}` are not measured; the paper names no
differentiator.  By default (the nearest reading of the paper's text) a
second-order filter of bandwidth :math:`\\omega_f`
and damping :math:`\\zeta` differentiates the BNDO's estimate; the
estimate then carries the measurement noise differentiated,
:math:`\\eta l_1 \\dot n_1` within the filter's band.  With the loop
closed through :math:`\\eta l_1 = 50` the filter's poles move to about
:math:`-35 \\pm 357j` for :math:`\\omega_f = 50` rad/s,
:math:`\\zeta = 0.7`: RK4 at 1 ms handles them (the discrete SLDO is
discretized as one block, so this fast loop has no one-step delay),
explicit Euler does not.

Beyond the paper, ``front=hodo(model)`` (`flc_blocks.controller`'s kind
``"flc-sldo-hodo"``) replaces the BNDO and the filter both: with the SLDO's
estimate in the innovation, :math:`\\dot{\\hat d}_{BN} = l_1 (d - \\hat
d_{SL})` and :math:`\\ddot{\\hat d}_{BN} = l_1 (\\dot d - \\tau)`, so
both follow from d and d', which a higher-order disturbance observer
estimates from (x1, x2, u) through the model; no signal is
differentiated (`flc_blocks.derivatives`).  There is then no BNDO (7): the
observer's estimate of d is output as ``dhat0``, not ``dhat_bn``.
"""

import numbers

import control as ct

from .bndo import bndo, bndo_gain_names
from .derivatives import hodo, levant_differentiator, observer_gain_names
from .diagram import Composite, composite, ins, links, out, parts, tune
from .parameters import defaults
from .plant import _check_model
from .realization import Block, Kernel, block, discretize, moved_to_params, \
    naming, naming_keywords, picklable, rename, rename_params
from .sldo_options import INNOVATIONS
from .t2nfs import LEARNER_OUTPUTS, t2nfs
from .validation import check_dt, check_params_dict, deprecated

__all__ = ["sldo", "differentiator", "conventional_law", "SLDO_OUTPUTS",
           "channel_param", "scaled_learner", "ScaledLearner",
           "learner_scaling", "SCALE_NAMES"]

#: The SLDO's outputs with the BNDO (7) in front; with a front end in its
#: place (``derivative="hodo"``, ``front=``) ``dhat_bn`` is ``dhat0``, the
#: front end's estimate of d.
SLDO_OUTPUTS = ["dhat", "dhat_rate", "tau_c", "tau_n", "s", "q", "xi1", "xi2",
                "dhat_bn", "guard", "guard_time"]


def _diff_make(jit):
    """The kernel of `differentiator`."""
    @jit
    def update(t, x, u, p, dx):
        """(z, z') -> (z', z''), the filter's equation."""
        dx[0] = x[1]
        dx[1] = p[0] * p[0] * (u[0] - x[0]) - 2.0 * p[1] * p[0] * x[1]

    @jit
    def output(t, x, u, p, y):
        update(t, x, u, p, y)          # xi1 = z', xi2 = z''

    return update, output


def differentiator(*args, name="diff", params=None, **kwargs):
    """First and second derivative of ``v`` through a second-order filter.

    .. math::
        \\ddot z + 2\\zeta\\omega_f \\dot z + \\omega_f^2 z = \\omega_f^2 v,
        \\qquad \\xi_1 = \\dot z \\approx \\dot v, \\qquad
        \\xi_2 = \\ddot z = \\omega_f^2 (v - z) - 2\\zeta\\omega_f\\dot z
        \\approx \\ddot v

    so :math:`\\xi_1 = s F(s) v`, :math:`\\xi_2 = s^2 F(s) v` with
    :math:`F(s) = \\omega_f^2 / (s^2 + 2\\zeta\\omega_f s + \\omega_f^2)`.
    Input ``v``; states ``z``, ``zdot``; outputs ``xi1``, ``xi2``.
    Parameters ``wf`` (rad/s, 50 by default) and ``zeta`` (0.7), both > 0
    (checked at run time too).  Starts at rest, z(0) = 0, as the BNDO's
    estimate does (docs/deviations.md, 'Derivatives of the BNDO's
    estimate').  The SLDO's front by default (`sldo`).

    Parameters
    ----------
    *args
        The 0.1 positional spellings of the parameters (deprecated; give
        them in ``params=``, docs/migration.md).
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword: ``wf``, ``zeta`` by name.
    **kwargs
        python-control's naming keywords and time base (`flc_blocks.plant`).

    Returns
    -------
    control.NonlinearIOSystem
        The filter block.

    Examples
    --------
    >>> diff = differentiator(params={"wf": 10.0, "zeta": 0.5})
    >>> diff.output(0, [0.0, 1.0], [0.0]).tolist()   # z' and -2 zeta wf z'
    [1.0, -10.0]
    """
    params = moved_to_params("differentiator", kwargs, params,
                             ("wf", "zeta"), args)
    return block(Kernel(_diff_make, params=defaults("wf", "zeta")),
                 **naming("differentiator", kwargs, name, inputs=["v"],
                          outputs=["xi1", "xi2"], states=["z", "zdot"]),
                 name=name, params=params)


def _law_make(jit):
    """The kernel of `conventional_law`."""
    @jit
    def output(t, x, u, p, y):
        y[0] = u[0] + p[0] * u[1]
        y[1] = y[0] + u[1] / p[1]

    return None, output


def conventional_law(*args, name="law", params=None, **kwargs):
    """The conventional estimation law (17) and the sliding surface (26).

    .. math:: \\tau_c = \\xi_1 + \\eta\\,\\xi_2, \\qquad
              s = \\tau_c + \\xi_2 / l_1

    with :math:`\\xi_1 = \\dot{\\hat d}_{BN}`, :math:`\\xi_2 = \\ddot{\\hat d}_{BN}`.
    Inputs ``xi1``, ``xi2``; outputs ``tau_c``, ``s``.  Parameters ``eta``
    (10 by default) and ``l1`` (the BNDO's gain, 5; the same name, so one
    value reaches both), both > 0, checked at run time too.

    Parameters
    ----------
    *args
        The 0.1 positional spellings of the parameters (deprecated; give
        them in ``params=``, docs/migration.md).
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword: ``eta``, ``l1`` by name.
    **kwargs
        python-control's naming keywords and time base (`flc_blocks.plant`).

    Returns
    -------
    control.NonlinearIOSystem
        The static law block.

    Examples
    --------
    >>> law = conventional_law()
    >>> law.output(0, [], [1.0, 0.5]).tolist()     # 1 + 10 * 0.5, + 0.5 / 5
    [6.0, 6.1]
    """
    params = moved_to_params("conventional_law", kwargs, params,
                             ("eta", "l1"), args)
    return block(Kernel(_law_make, params=defaults("eta", "l1")),
                 **naming("conventional_law", kwargs, name,
                          inputs=["xi1", "xi2"], outputs=["tau_c", "s"]),
                 name=name, params=params)


#: The names of `learner_scaling`'s parameters: S_1, S_2, S_tau.
SCALE_NAMES = ("xi1_scale", "xi2_scale", "tau_scale")


def _scale_in_make(jit):
    """The kernel of `learner_scaling`'s input side."""
    @jit
    def output(t, x, u, p, y):
        y[0] = u[0] / p[0]
        y[1] = u[1] / p[1]
        y[2] = u[2] / p[2]

    return None, output


def _scale_out_make(jit):
    """The kernel of `learner_scaling`'s output side."""
    @jit
    def output(t, x, u, p, y):
        y[0] = u[0] * p[0]

    return None, output


class ScaledLearner(Composite):
    """A learner between the two static blocks of `scaled_learner`: a
    learner block itself (inputs ``xi1``, ``xi2``, ``s``; the learner's
    outputs), spliced into the SLDO."""


def scaled_learner(learner=None, *, params=None):
    """The learner between scales, so that it runs in the paper's units
    (beyond the paper).

    .. math:: \\tilde\\xi_1 = \\xi_1 / S_1, \\quad
              \\tilde\\xi_2 = \\xi_2 / S_2, \\quad \\tilde s = s / S_\\tau,
              \\qquad \\tau_n = S_\\tau \\tilde\\tau_n

    The T2NFS's learning rules share one alpha whose units differ: (27)-(32)
    make :math:`(N^2)' = 2\\alpha\\,\\mathrm{sgn}(s)`, N a pure number, so
    alpha is a rate (1/s); (33), (34) make :math:`\\dot\\tau_n =
    -2\\alpha\\,\\mathrm{sgn}(s)`, so alpha has the units of tau_n per
    second.  The rules are consistent only for signals of the paper's
    order 1, and no value of alpha carries the paper's design to a plant
    whose xi and s are of another size (docs/deviations.md, 'The
    learner's units'; docs/nth_order.md, 'The SLDO').
    Between these two static blocks the learner runs on the signals divided
    by the scales, its equations the paper's; with the scales of a plant
    whose disturbance is A / A_p times the paper's and whose time runs
    sigma times faster, :math:`S_1 = (A/A_p)\\sigma`, :math:`S_2 =
    (A/A_p)\\sigma^2`, :math:`S_\\tau = (A/A_p)\\sigma` and alpha =
    sigma 0.03, the learner is the paper's in the paper's units
    (the plant study of the reproduction).

    Parameters
    ----------
    learner : control.InputOutputSystem, optional
        The learner scaled; the paper's `flc_blocks.t2nfs` by default.
    params : dict, optional
        python-control's parameter keyword: S_1, S_2, S_tau as
        ``xi1_scale``, ``xi2_scale``, ``tau_scale`` (`SCALE_NAMES`; 1 by
        default, > 0), and the learner's.

    Returns
    -------
    ScaledLearner
        Blocks ``scale_in`` (``xi1``, ``xi2``, ``s`` -> ``xi1n``,
        ``xi2n``, ``sn``), the learner and ``scale_out`` (``tau_nn`` ->
        ``tau_n``); with every scale 1, the learner's outputs bit for bit.

    Examples
    --------
    >>> nf = scaled_learner(params={"xi1_scale": 2.0, "tau_scale": 8.0})
    >>> nf.input_labels, [b.name for b in nf.parts]
    (['xi1', 'xi2', 's'], ['scale_in', 't2nfs', 'scale_out'])
    >>> nf.params["tau_scale"], nf.params["alpha"]
    (8.0, 0.03)
    """
    learner = _learner(t2nfs() if learner is None else learner)
    params = check_params_dict(params)
    into, scale = _scale_blocks()
    blocks = [tune(b, params) for b in (into, learner, scale)]
    _unknown(params, blocks, "scaled_learner")
    nf = learner.name
    ports = {k: [f"scale_in.{k}"] for k in ("xi1", "xi2", "s")}
    outs = {k: f"{nf}.{k}" for k in learner.output_labels} | {
        "tau_n": "scale_out.tau_n"}
    return composite(blocks, [[f"{nf}.{k}", f"scale_in.{k}n"]
                              for k in ("xi1", "xi2", "s")]
                     + [["scale_out.tau_nn", f"{nf}.tau_n"]],
                     ports, outs, name=nf, cls=ScaledLearner)


def _scale_blocks():
    """`scaled_learner`'s two static blocks, the scales 1."""
    scales = defaults(*SCALE_NAMES)
    into = block(Kernel(_scale_in_make, params=scales),
                 inputs=["xi1", "xi2", "s"], outputs=["xi1n", "xi2n", "sn"],
                 name="scale_in")
    out = block(Kernel(_scale_out_make, params=defaults("tau_scale")),
                inputs=["tau_nn"], outputs=["tau_n"], name="scale_out")
    return into, out


def learner_scaling(xi1_scale=1.0, xi2_scale=1.0, tau_scale=1.0):
    """`scaled_learner`'s two blocks, as 0.1 gave them (deprecated)."""
    deprecated("learner_scaling(S1, S2, S_tau)",
               "scaled_learner(learner, params={'xi1_scale': S1, ...})")
    values = dict(zip(SCALE_NAMES, (xi1_scale, xi2_scale, tau_scale)))
    into, out = _scale_blocks()
    return tune(into, values), tune(out, values)


def _unknown(params, blocks, where):
    """Every name in ``params`` is a parameter of one of ``blocks``."""
    known = set().union(*(b.params for b in blocks))
    unknown = sorted(set(params or ()) - known, key=str)
    if unknown:
        raise ValueError(f"params: {where} has no parameter(s) {unknown}; "
                         f"it has {sorted(known, key=str)}")


def channel_param(name, channel):
    """The name of the SLDO parameter ``name`` in the SLDO of channel j.

    Channel 1's SLDO (the paper's) has the paper's names; channel j >= 2's
    the same with the suffix ``_j``, except ``l1``, its BNDO's own gain,
    which is that BNDO's ``l{j}_{j}`` (`flc_blocks.bndo.bndo_gain_names`),
    so that one value still reaches the BNDO and (26).  Parameters are
    shared by name in a diagram: the names keep the SLDOs of a loop with
    several disturbed channels apart (docs/nth_order.md, 'The SLDO').

    Parameters
    ----------
    name : str
        A parameter of `sldo` (or of its learner or front end).
    channel : int
        The disturbed channel j.

    Returns
    -------
    str

    Examples
    --------
    >>> [channel_param(k, j) for k, j in (("eta", 1), ("eta", 3), ("l1", 3))]
    ['eta', 'eta_3', 'l3_3']
    """
    if channel == 1:
        return name
    return f"l{channel}_{channel}" if name == "l1" else f"{name}_{channel}"


def _for_channel(blk, channel, model):
    """A block of the SLDO with its parameters named for ``channel``
    (`channel_param`); the model's physical parameters and the observers'
    rows (named by their channel already) are kept."""
    if channel == 1:
        return blk
    if isinstance(blk, Composite):
        return composite([_for_channel(b, channel, model) for b in blk.parts],
                         blk.links, blk.ports_in, blk.ports_out,
                         name=blk.name, cls=type(blk))
    keep = set(model.params) | set(bndo_gain_names(model.n, channel)) | \
        set(observer_gain_names(model.n, 3, channel))
    mapping = {k: channel_param(k, channel) for k in blk.params
               if k not in keep}
    if mapping and not isinstance(blk, Block):
        raise ValueError(f"{blk.name}: the SLDO of channel {channel} names "
                         f"its blocks' parameters for the channel "
                         f"({mapping}); give a block made by "
                         f"flc_blocks.block")
    return rename_params(blk, mapping) if mapping else blk


def _check_signals(what, source, want):
    """``source`` is a continuous block with the signals ``want`` (inputs,
    outputs)."""
    missing = want[0] - set(source.input_labels) | \
        want[1] - set(source.output_labels)
    if missing or source.isdtime(strict=True):
        raise ValueError(f"{what}: give a continuous block with the signals "
                         f"{sorted(want[0])} -> {sorted(want[1])}; it lacks "
                         f"{sorted(missing)}")


#: A derivative block's signals (after the BNDO) and a front end's (in
#: place of the BNDO and the derivative block).
_DERIVATIVE = ({"v"}, {"xi1", "xi2"})
_FRONT_END = ({"u", "dhat_in", "tau_n"}, {"xi1", "xi2", "dhat0"})


def _front_end(model, front, feed, disturbance):
    """The blocks that make xi1, xi2 from (x, u): the BNDO (7) and the
    derivative block ``front`` of its estimate (the filter by default), or
    the front end ``front`` in place of both; returned as (head,
    derivative block or None)."""
    if front is None:
        front = differentiator()
    if not isinstance(front, ct.InputOutputSystem):
        raise TypeError(f"front: expected a block, got "
                        f"{type(front).__name__}")
    if "v" not in front.input_labels:
        _check_signals("front", front, (_FRONT_END[0] | set(model.states),
                                        _FRONT_END[1]))
        if not feed:
            raise ValueError("innovation: 'bndo' needs a BNDO in front; "
                             "give a derivative block as front (input v)")
        return front, None
    _check_signals("front", front, _DERIVATIVE)
    return bndo(model, disturbance=disturbance,
                innovation="input" if feed else "own", outputs=["dhat"],
                name="bndo"), front


def _learner(learner):
    """The learner block, checked."""
    if not isinstance(learner, ct.InputOutputSystem):
        raise TypeError(f"learner: expected a block, got "
                        f"{type(learner).__name__}")
    missing = {"xi1", "xi2", "s"} - set(learner.input_labels) | \
        set(LEARNER_OUTPUTS) - set(learner.output_labels)
    if missing:
        raise ValueError(f"learner: lacks the signals {sorted(missing)}")
    if learner.isdtime(strict=True):
        raise ValueError("learner: give a continuous learner; sldo(dt=...) "
                         "discretizes the whole observer")
    return learner


def _wiring(head, diff, law, learner, feed, states, names, name,
            second=False):
    """The SLDO's interconnect: ``head`` (the BNDO or a front end), the
    derivative block ``diff`` after the BNDO (None with a front end), the
    ``law`` (17), (26), the learner (a block or a composite spliced in),
    (16) and the integrator; inputs the model's ``states`` and u;
    ``second``: a front end's estimate of d'' is output too, as
    ``dhat_d2``."""
    nh = head.name
    nd = nh if diff is None else diff.name
    blocks = [head] + ([] if diff is None else [diff]) + [law] + \
        parts(learner) + [
        ct.summing_junction(inputs=["tau_c", "-tau_n"], output="tau",
                            name="sum"),
        ct.ss(0, 1, 1, 0, inputs="tau", outputs="dhat", states="dhat",
              name="int")]
    tau_n = out(learner, "tau_n")
    connections = links(learner) + [
        ["law.xi1", f"{nd}.xi1"], ["law.xi2", f"{nd}.xi2"]] + [
        [dst, f"{nd}.{k}"] for k in ("xi1", "xi2")
        for dst in ins(learner, k)] + [
        [dst, "law.s"] for dst in ins(learner, "s")] + [
        ["sum.tau_c", "law.tau_c"], ["sum.tau_n", tau_n],
        ["int.tau", "sum.tau"]]
    if diff is None:
        connections += [[f"{nh}.dhat_in", "int.dhat"],
                        [f"{nh}.tau_n", tau_n]]
        estimate, labels = f"{nh}.dhat0", [
            "dhat0" if s == "dhat_bn" else s for s in SLDO_OUTPUTS]
    else:
        connections.append([f"{nd}.v", f"{nh}.dhat"])
        if feed:
            connections.append([f"{nh}.dhat_in", "int.dhat"])
        estimate, labels = f"{nh}.dhat", SLDO_OUTPUTS
    outlist = ["int.dhat", "sum.tau", "law.tau_c", tau_n, "law.s",
               out(learner, "q"), f"{nd}.xi1", f"{nd}.xi2", estimate,
               out(learner, "guard"), out(learner, "guard_time")]
    if second and diff is None and "dhat2" in head.output_labels:
        outlist.append(f"{nh}.dhat2")
        labels = labels + ["dhat_d2"]
    return ct.interconnect(
        blocks, connections=connections,
        inplist=[[f"{nh}.{x}"] for x in states] + [[f"{nh}.u"]],
        inputs=rename("inputs", [*states, "u"], names["inputs"], name),
        outlist=outlist,
        outputs=rename("outputs", labels, names["outputs"], name),
        name=name, check_unused=False)


def _old_front(model, kwargs, front, warn=True):
    """The front from the 0.1 keywords ``derivative=`` and ``wo=`` (warned
    of here with ``warn``)."""
    derivative, wo = kwargs.pop("derivative", None), kwargs.pop("wo", None)
    if derivative is None and wo is None:
        return front
    if front is not None:
        raise TypeError("sldo: give front= alone (derivative= is its 0.1 "
                        "spelling)")
    if wo is not None and derivative != "hodo":
        raise ValueError("wo: tunes the front hodo(model, wo) alone")
    new = {"filter": "differentiator()", "levant": "levant_differentiator()",
           "hodo": f"hodo(model{'' if wo is None else f', wo={wo}'})"}
    if isinstance(derivative, str) and derivative not in new:
        raise ValueError(f"derivative: must be one of {list(new)} or a "
                         f"block, got {derivative!r}")
    if warn:
        deprecated(f"sldo(..., derivative={derivative!r})",
                   f"sldo(..., front={new.get(derivative, 'block')})"
                   if isinstance(derivative, str) else
                   "sldo(..., front=block)")
    if derivative == "hodo":
        return hodo(model, 50.0 if wo is None else wo, name="front")
    if derivative == "levant":
        return levant_differentiator()
    return None if derivative == "filter" else derivative


def sldo(model, front=None, learner=None, *args, innovation="sldo",
         disturbance=None, name="sldo", params=None, **kwargs):
    """The SLDO of Section 3.1 as an interconnect of replaceable blocks.

    Parameters
    ----------
    model : Model
        Design model of the observer's front end: any order n, any
        disturbed channels (docs/nth_order.md, 'The SLDO').
    front : control.InputOutputSystem, optional
        How xi1 = dhat_BN' and xi2 = dhat_BN'' are made (docs/deviations.md,
        'Derivatives of the BNDO's estimate'): a derivative block (input
        ``v``, outputs ``xi1``, ``xi2``) of the estimate of the BNDO (7)
        placed before it, `differentiator` (the paper's design, the
        default) or `flc_blocks.derivatives.levant_differentiator`; or a
        front end in place of both (inputs the model's states, ``u``,
        ``dhat_in``, the SLDO's estimate, and ``tau_n``, the learner's
        output; outputs ``xi1``, ``xi2``, ``dhat0``, its estimate of d),
        `flc_blocks.derivatives.hodo` (beyond the paper: it estimates d and
        d' from (x, u) and differentiates no signal).
    learner : control.InputOutputSystem, optional
        Any block with inputs ``xi1``, ``xi2``, ``s`` and outputs
        ``tau_n``, ``q``, ``guard``, ``guard_time``; `flc_blocks.t2nfs`
        (the paper's) by default; `scaled_learner` of one.
    *args
        The 0.1 positional spellings of the parameters (deprecated; give
        them in ``params=``, docs/migration.md).
    innovation : {"sldo", "bndo"}
        What the inner BNDO subtracts in its innovation (module notes).
    disturbance : str, optional
        The model's disturbance it estimates, by name (its first by
        default).  In channel j >= 2 the BNDO has the row l e_j and every
        parameter the channel's name, `channel_param` (``eta_2``, ``l2_2``
        for ``l1``, ...), given so in ``params=`` too.
    name : str
        The observer's name in a diagram.
    params : dict, optional
        python-control's parameter keyword: any parameter of the blocks the
        SLDO holds, by name: ``l1`` (5, the BNDO's gain, in (26) too),
        ``eta`` (10, (17)), the BNDO's ``l2``, the front's (``wf``,
        ``zeta``), the learner's (``alpha``, ``sgn_delta``); an unknown
        name is a ValueError.
    **kwargs
        python-control's naming keywords (inputs ``x1``, ..., ``xn``,
        ``u``; the outputs below) and time base ``dt``: 0 or None
        continuous, h > 0 (or True, a unit step) the whole SLDO as one
        block by RK4 (`flc_blocks.discretize`).

    Returns
    -------
    control.InterconnectedSystem (or its discretization)
        Inputs ``x1``, ..., ``xn``, ``u``; outputs ``dhat`` (= dhat_SL),
        ``dhat_rate`` (= tau), ``tau_c``, ``tau_n``, ``s``, ``q``, ``xi1``,
        ``xi2``, ``dhat_bn`` (the BNDO's estimate; ``dhat0``, the front
        end's, with a front end), ``guard``, ``guard_time``; with a front
        end that has ``dhat2`` and a channel j with n - j >= 2, also
        ``dhat_d2``, its estimate of d_j'' (FLC-SLDO's law needs it there,
        docs/nth_order.md).

    Examples
    --------
    >>> from flc_blocks import paper_model
    >>> from flc_blocks.derivatives import hodo
    >>> obs = sldo(paper_model())
    >>> obs.output_labels[:4]
    ['dhat', 'dhat_rate', 'tau_c', 'tau_n']
    >>> sorted(obs.params)
    ['alpha', 'eta', 'l1', 'l2', 'sgn_delta', 'wf', 'zeta']
    >>> obs = sldo(paper_model(), front=hodo(paper_model(), wo=20.0))
    >>> sorted(obs.params)
    ['a0', 'a1', 'a2', 'alpha', 'b0', 'b1', 'b2', 'eta', 'l1', 'sgn_delta', 'tau_lag']
    >>> obs.output_labels[8]
    'dhat0'
    >>> sldo(paper_model(), params={"eta": 5.0}).params["eta"]
    5.0
    """
    if innovation not in INNOVATIONS:
        raise ValueError(f"innovation: must be one of {INNOVATIONS}, got "
                         f"{innovation!r}")
    disturbance, channel, _ = _check_model(model).pick(disturbance)
    if isinstance(front, numbers.Real):           # the 0.1 sldo(model, l1, eta)
        args = (front,) + ((learner,) if learner is not None else ()) + args
        front = learner = None
    params = check_params_dict(params) or None
    front = _old_front(model, kwargs, front)
    scaled = kwargs.pop("scaled_learner", None)
    params = moved_to_params("sldo", kwargs, params,
                             ("l1", "eta", "l2", "wf", "zeta", "L", "h"),
                             args)
    if scaled:
        deprecated("sldo(..., scaled_learner=True)",
                   "sldo(..., learner=scaled_learner(learner))")
        learner = scaled_learner(learner)
    names = naming_keywords("sldo", kwargs)
    dt = check_dt(names["dt"])
    feed = innovation == "sldo"
    head, diff = _front_end(model, front, feed, disturbance)
    learner = _learner(t2nfs() if learner is None else learner)
    blocks = [b for b in (head, diff, conventional_law(), learner)
              if b is not None]
    own = set().union(*(b.params for b in blocks))
    blocks = [tune(_for_channel(b, channel, model), params) for b in blocks]
    renamed = own - set().union(*(b.params for b in blocks))
    base = sorted(k for k in params or () if k in renamed)
    if base:
        raise ValueError(f"params: the SLDO of channel {channel} names its "
                         f"parameters {[channel_param(k, channel) for k in base]},"
                         f" got {base}")
    _unknown(params, blocks, f"the SLDO '{name}'")
    head, *rest = blocks
    diff, law, learner = (None, *rest) if diff is None else rest
    sys = _wiring(head, diff, law, learner, feed, list(model.states), names,
                  name, second=model.n - channel >= 2)
    if names["states"] is not None:
        sys.set_states(rename("states", sys.state_labels, names["states"],
                              name))
    picklable(sys)
    return discretize(sys, dt) if dt else sys
