"""The controller side of a loop: what runs on the target.

`ControllerSide` is the input of the C export: a *continuous* diagram of
the blocks that run on the target (observers, the SLDO with its learner,
the law, anti-windup), a sample time h and the number of RK4 steps of
length h per sample, and which of the diagram's inputs are measurements.
`discrete` realizes it as the sampled loops of `flc_blocks.closed_loop`
do (``rate=``): every top-level block with states discretized on its own
(`flc_blocks.discretize`: one RK4 step of h, its inputs held), the static
ones as they are, the wiring unchanged.

`from_loop` picks it out of one of today's loops (the adapter that
``fb.controller`` replaces): every block of the loop but the plant and the
hardware between it and the controller (``plant``, ``sensor``, ``adc``,
``zoh_x``, ``zoh_u``, ``delay``, ``act``, ``error``).
"""

from dataclasses import dataclass, field

import numpy as np
import control as ct

from ..realization import discretize, initial_state

__all__ = ["ControllerSide", "from_loop", "discrete", "rewired",
           "PLANT_SIDE"]

#: The blocks of `flc_blocks.closed_loop` that do not run on the target.
PLANT_SIDE = ("plant", "sensor", "adc", "zoh_x", "zoh_u", "delay", "act",
              "error")


@dataclass
class ControllerSide:
    """A controller to export.

    Attributes
    ----------
    diagram : control.InterconnectedSystem
        The continuous controller side; its inputs are the measurements
        and the signals fed back from the plant side (the command as the
        plant sees it, the applied input), its first output ``u``.
    h : float
        The step of the RK4 discretization of each block.
    substeps : int
        RK4 steps per sample (the sampled loops integrate their observers
        at the plant's step h over each sample period, inputs held).
    order : int
        The plant's order n: `initial_state` takes x1, ..., xn.
    origin : tuple, optional
        Where it was in a loop (`from_loop`): the controller blocks'
        indices, the sources of its inputs, the loop's outputs it gives.
    """
    diagram: ct.InterconnectedSystem
    h: float
    substeps: int
    order: int
    origin: tuple = field(default=None, repr=False)

    @property
    def name(self):
        return self.diagram.name

    @property
    def rate(self):
        """The sample rate, 1 / (h substeps)."""
        return 1.0 / (self.h * self.substeps)

    def initial_state(self, *x):
        """The controller's states when the plant starts at ``x``
        (`flc_blocks.realization.initial_state` of the diagram)."""
        return initial_state(self.diagram, *x)


def rewired(sys, syslist, dt, name=None):
    """``sys``'s wiring around other blocks of the same signals.

    Parameters
    ----------
    sys : control.InterconnectedSystem
        The diagram whose maps are kept.
    syslist : list
        One block per block of ``sys``, with its inputs and outputs.
    dt : float, True or None
        The new diagram's time base.

    Returns
    -------
    control.InterconnectedSystem
    """
    new = ct.InterconnectedSystem(
        syslist, inputs=sys.input_labels, outputs=sys.output_labels,
        name=sys.name if name is None else name, dt=dt,
        params=dict(sys.params))
    new.set_connect_map(np.array(sys.connect_map, dtype=float))
    new.set_input_map(np.array(sys.input_map, dtype=float))
    new.set_output_map(np.array(sys.output_map, dtype=float))
    return new


def discrete(side):
    """The sampled realization of ``side`` at its step h: each block with
    states discretized on its own, the static ones kept (those of
    python-control's ``dt = None``; a static block declared continuous is
    discretized, which changes nothing but its time base)."""
    blocks = []
    for s in side.diagram.syslist:
        if not s.isdtime(strict=True) and (s.nstates or s.dt is not None):
            s = discretize(s, side.h)
        blocks.append(s)
    return rewired(side.diagram, blocks, side.h)


def _groups(loop, controller):
    """For the blocks ``controller`` (indices) of ``loop``: the external
    sources feeding them (('out', column) of a block's output or ('in', k)
    of a loop input) with the controller inputs each feeds, and the
    controller outputs leaving the group."""
    owner_in = np.concatenate([[i] * s.ninputs for i, s in
                               enumerate(loop.syslist)]).astype(int)
    owner_out = np.concatenate([[i] * s.noutputs for i, s in
                                enumerate(loop.syslist)]).astype(int)
    rows = [r for r in range(owner_in.size) if owner_in[r] in controller]
    cols = [c for c in range(owner_out.size) if owner_out[c] in controller]
    CM, IM = np.asarray(loop.connect_map), np.asarray(loop.input_map)
    sources = {}
    for r in rows:
        for c in np.flatnonzero(CM[r]):
            if owner_out[c] not in controller:
                if CM[r, c] != 1:
                    raise ValueError(f"loop: a gain {CM[r, c]} on a signal "
                                     "entering the controller side")
                sources.setdefault(("out", int(c)), []).append(r)
        for k in np.flatnonzero(IM[r]):
            sources.setdefault(("in", int(k)), []).append(r)
    leaving = [c for c in cols
               if np.any(CM[[r for r in range(owner_in.size)
                             if owner_in[r] not in controller]][:, c])
               or np.any(np.asarray(loop.output_map)[:, c])]
    return rows, cols, sources, leaving


def _labels(loop):
    ins = [f"{s.name}.{a}" for s in loop.syslist for a in s.input_labels]
    outs = [f"{s.name}.{a}" for s in loop.syslist for a in s.output_labels]
    return ins, outs


def from_loop(loop, rate):
    """The controller side of one of `flc_blocks.closed_loop`'s loops.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        A continuous loop (``closed_loop(kind)``: the controller's blocks
        then step once per sample, h = 1 / rate) or a sampled one
        (``sample(closed_loop(kind), h, rate=rate)``: h its step, 1/(rate h)
        steps per sample, as it runs them).
    rate : float
        The sample rate in Hz.

    Returns
    -------
    ControllerSide
    """
    if not isinstance(loop, ct.InterconnectedSystem):
        if hasattr(loop, "continuous"):
            raise ValueError(f"loop: '{loop.name}' is the discretization of "
                             "a whole loop (sample(loop, dt) without "
                             "rate=); give the continuous loop or the "
                             "sampled one (rate=)")
        raise TypeError(f"loop: expected a closed loop (a control."
                        f"InterconnectedSystem), got {type(loop).__name__}")
    try:
        rate = float(rate)
    except (TypeError, ValueError):
        raise TypeError(f"rate: expected a number, got {rate!r}") from None
    if not (np.isfinite(rate) and rate > 0):
        raise ValueError(f"rate: must be a positive number of Hz, got {rate}")
    names = [s.name for s in loop.syslist]
    if "plant" not in names:
        raise ValueError(f"loop: '{loop.name}' has no block 'plant'; its "
                         f"blocks are {names}")
    controller = [i for i, s in enumerate(loop.syslist)
                  if s.name not in PLANT_SIDE]
    if not controller:
        raise ValueError(f"loop: '{loop.name}' has no controller blocks")
    dt = loop.dt
    if dt and dt is not True:
        substeps = 1.0 / (rate * dt)
        if abs(substeps - round(substeps)) > 1e-9 * substeps:
            raise ValueError(f"rate: 1/(rate dt) must be a whole number of "
                             f"the loop's steps (dt = {dt}), got "
                             f"{substeps:.6g}")
        h, substeps = float(dt), int(round(substeps))
        hold = loop.params.get("n_hold", 1.0)
        if hold != substeps:
            raise ValueError(f"rate: the loop samples every {hold:g} steps "
                             f"of {dt} s, not {substeps} (rate {rate} Hz)")
    elif dt == 0 or dt is None:
        h, substeps = 1.0 / rate, 1
    else:
        raise ValueError("loop: a loop with dt=True has no sample time")
    rows, cols, sources, leaving = _groups(loop, controller)
    ins, outs = _labels(loop)
    blocks = [loop.syslist[i] for i in controller]
    blocks = [getattr(s, "continuous", s) for s in blocks]
    for s in blocks:
        if s.isdtime(strict=True):
            raise ValueError(f"loop: the controller's block '{s.name}' is "
                             "discrete with no continuous realization")
    # the controller's inputs, named by the first input each feeds
    inputs, taken = [], set()
    for key, dests in sources.items():
        base = ins[dests[0]].split(".", 1)[1]
        label, k = base, 2
        while label in taken:
            label, k = f"{base}_{k}", k + 1
        taken.add(label)
        inputs.append(label)
    u = [c for c in leaving if outs[c].endswith(".u")
         and outs[c].split(".")[0] == "ctrl"]
    leaving = u + [c for c in leaving if c not in u]
    outputs, taken = [], set()
    OMloop = np.asarray(loop.output_map)
    for c in leaving:
        named = np.flatnonzero(OMloop[:, c] == 1)
        base = loop.output_labels[named[0]] if named.size else \
            outs[c].split(".", 1)[1]
        label, k = base, 2
        while label in taken:
            label, k = f"{base}_{k}", k + 1
        taken.add(label)
        outputs.append(label)
    side = ct.InterconnectedSystem(blocks, inputs=inputs, outputs=outputs,
                                   name=loop.name, dt=0,
                                   params=dict(loop.params))
    side.set_connect_map(np.asarray(loop.connect_map)[np.ix_(rows, cols)])
    IM = np.zeros((len(rows), len(inputs)))
    for j, dests in enumerate(sources.values()):
        for r in dests:
            IM[rows.index(r), j] = 1.0
    side.set_input_map(IM)
    OM = np.zeros((len(outputs), len(cols) + len(rows)))
    for i, c in enumerate(leaving):
        OM[i, cols.index(c)] = 1.0
    side.set_output_map(OM)
    side.params = {k: v for k, v in side.params.items()
                   if any(k in s.params for s in blocks)}
    order = loop.syslist[names.index("plant")].nstates
    return ControllerSide(side, h, substeps, order,
                          (controller, sources, leaving))
