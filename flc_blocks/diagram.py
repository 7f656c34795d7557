"""Diagrams that larger diagrams take in flat: `Composite`.

A design (the observers and the law, `flc_blocks.controller`), a scaled
learner (`flc_blocks.sldo.scaled_learner`) or a plant with a model error
(`flc_blocks.actuators.perturbed_plant`) is a diagram of its own, a
`control.InterconnectedSystem` that can be simulated and analysed alone.
Placed in a larger diagram it is spliced in: its blocks join the larger
diagram's under their own names, its inner connections with them, and a
signal of its ports stands for the blocks' signals it reaches.  So a loop
of a design has the blocks, states and parameters it would have if it
were wired block by block (the state ``obs_bndo_p``, not
``controller_obs_bndo_p``), and the fast simulator runs the same program.
"""

import control as ct

from .realization import Block, block, picklable

__all__ = ["Composite", "composite", "tune", "parts", "links", "ins", "out"]


class Composite(ct.InterconnectedSystem):
    """A `control.InterconnectedSystem` that larger diagrams splice in.

    Attributes
    ----------
    parts : tuple of control.InputOutputSystem
        Its blocks, in order.
    links : tuple of list of str
        Its inner connections, as `control.interconnect` takes them.
    ports_in : dict
        Each input -> the blocks' inputs it feeds (``"block.signal"``).
    ports_out : dict
        Each output -> the block's output it is (``"block.signal"``).
    """

    parts = ()
    links = ()
    ports_in = {}
    ports_out = {}

    def __init__(self):
        raise TypeError("Composite: made by flc_blocks.diagram.composite(...)")


def composite(blocks, connections, ports_in, ports_out, *, name,
              cls=Composite):
    """A diagram of ``blocks`` as a `Composite` (or a subclass of it).

    Parameters
    ----------
    blocks : sequence of control.InputOutputSystem
        The blocks (composites among them are spliced in).
    connections : sequence of list of str
        ``[destination, source]`` pairs between the blocks' signals.
    ports_in, ports_out : dict
        The diagram's inputs (each -> the list of block inputs it feeds)
        and outputs (each -> the block output it is).
    name : str
        The diagram's name.
    cls : type
        `Composite` or a subclass.

    Returns
    -------
    Composite

    Examples
    --------
    >>> import control as ct
    >>> g = ct.nlsys(None, lambda t, x, u, p: 2 * u, inputs="a",
    ...              outputs="b", name="g")
    >>> h = ct.nlsys(None, lambda t, x, u, p: u + 1, inputs="b",
    ...              outputs="c", name="h")
    >>> gh = composite([g, h], [["h.b", "g.b"]], {"u": ["g.a"]},
    ...                {"y": "h.c"}, name="gh")
    >>> float(gh.output(0, [], [1.0])[0]), [s.name for s in parts(gh)]
    (3.0, ['g', 'h'])
    """
    flat, inner = [], []
    resolve_in, resolve_out = {}, {}
    for b in blocks:
        flat += parts(b)
        inner += links(b)
        for s in b.input_labels:
            resolve_in[f"{b.name}.{s}"] = ins(b, s)
        for s in b.output_labels:
            resolve_out[f"{b.name}.{s}"] = out(b, s)
    inner += [[dst, resolve_out.get(src, src)] for dst0, src in connections
              for dst in resolve_in.get(dst0, [dst0])]
    ports_in = {k: [d for s in v for d in resolve_in.get(s, [s])]
                for k, v in ports_in.items()}
    ports_out = {k: resolve_out.get(v, v) for k, v in ports_out.items()}
    sys = ct.interconnect(flat, connections=inner or False,
                          inplist=list(ports_in.values()),
                          inputs=list(ports_in),
                          outlist=list(ports_out.values()),
                          outputs=list(ports_out), name=name,
                          check_unused=False)
    sys.__class__ = cls
    sys.parts, sys.links = tuple(flat), tuple(inner)
    sys.ports_in, sys.ports_out = ports_in, ports_out
    return picklable(sys)


def tune(sys, params):
    """``sys`` with the values in ``params`` of its own parameters: a
    continuous `flc_blocks.realization.Block` built again with them, a
    `Composite` of such blocks likewise; other names are left for other
    blocks (python-control's parameters are not namespaced), other systems
    returned as they are.

    Parameters
    ----------
    sys : control.InputOutputSystem
        A block or composite.
    params : dict or None
        Parameter values by name.

    Returns
    -------
    control.InputOutputSystem

    Examples
    --------
    >>> from flc_blocks import differentiator
    >>> tune(differentiator(), {"wf": 20.0, "k1": 4.0}).params
    {'wf': 20.0, 'zeta': 0.7}
    """
    if not params:
        return sys
    if isinstance(sys, Composite):
        tuned = [tune(b, params) for b in sys.parts]
        if all(a is b for a, b in zip(tuned, sys.parts)):
            return sys
        return composite(tuned, sys.links, sys.ports_in, sys.ports_out,
                         name=sys.name, cls=type(sys))
    if not isinstance(sys, Block) or sys.isdtime(strict=True):
        return sys
    own = {k: v for k, v in params.items() if k in sys.kernel.params}
    if not own:
        return sys
    return block(sys.kernel, inputs=sys.input_labels,
                 outputs=sys.output_labels, states=sys.state_labels,
                 name=sys.name, params=own)


def parts(sys):
    """The blocks ``sys`` brings to a diagram: its own for a `Composite`,
    itself otherwise."""
    return list(sys.parts) if isinstance(sys, Composite) else [sys]


def links(sys):
    """The connections ``sys`` brings to a diagram (a `Composite`'s inner
    ones)."""
    return [list(c) for c in sys.links] if isinstance(sys, Composite) \
        else []


def ins(sys, signal):
    """The block inputs that ``sys``'s input ``signal`` feeds."""
    if isinstance(sys, Composite):
        return list(sys.ports_in[signal])
    return [f"{sys.name}.{signal}"]


def out(sys, signal):
    """The block output that ``sys``'s output ``signal`` is."""
    if isinstance(sys, Composite):
        return sys.ports_out[signal]
    return f"{sys.name}.{signal}"
