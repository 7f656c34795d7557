"""Operating points of the closed loops: equilibria under a constant
disturbance, and the states held fixed where a continuum of equilibria
exists (`flc_blocks.analysis`)."""

import warnings

import numpy as np
import control as ct

from ..realization import initial_state
from ..t2nfs import LEARNER_OUTPUTS
from ..validation import check_finite, check_params

__all__ = ["OperatingPoint", "operating_point", "held_states"]


#: Largest |dx/dt| accepted at an operating point, beside its rounding
#: (`operating_point`).
RESIDUAL_TOL = 1e-9

#: The rounding of dx/dt accepted at an operating point, relative to the
#: size of its terms (about 450 units in the last place).
ROUNDING_TOL = 1e-13

#: Relative step of the central differences that size the terms.
_TERM_STEP = 1e-6


def _check_signal(loop, name, kind, labels):
    if name not in labels:
        raise ValueError(f"{kind}: '{loop.name}' has no {kind} {name!r}; it "
                         f"has {labels}")
    return labels.index(name)


class OperatingPoint(ct.OperatingPoint):
    """A `control.OperatingPoint` that knows its signals' names.

    It is python-control's (``ct.linearize`` and the toolbox's functions take
    it, ``x, u = op`` unpacks it) and prints the states, inputs and outputs
    by name.

    Parameters
    ----------
    sys : control.InputOutputSystem
        The system the point belongs to.
    states, inputs : array_like
        The state and input vectors.
    outputs : array_like, optional
        The output vector.
    result : scipy.optimize.OptimizeResult, optional
        The root finder's result.

    Examples
    --------
    >>> import numpy as np
    >>> from flc_blocks import closed_loop
    >>> print(OperatingPoint(closed_loop("flc"), np.zeros(2), [0.5]))
    OperatingPoint of 'flc'
      states:  plant_x1 = 0, plant_x2 = 0
      inputs:  d = 0.5
    """

    def __init__(self, sys, states, inputs, outputs=None, result=None):
        super().__init__(np.asarray(states, dtype=float),
                         np.asarray(inputs, dtype=float),
                         None if outputs is None else
                         np.asarray(outputs, dtype=float), result)
        self.name = sys.name
        self.state_labels = list(sys.state_labels)
        self.input_labels = list(sys.input_labels)
        self.output_labels = list(sys.output_labels)

    def __repr__(self):
        def line(title, labels, values):
            pairs = ", ".join(f"{k} = {v:.6g}" for k, v in
                              zip(labels, np.atleast_1d(values)))
            return f"\n  {title:<8} {pairs}"
        text = f"OperatingPoint of '{self.name}'"
        text += line("states:", self.state_labels, self.states)
        text += line("inputs:", self.input_labels, self.inputs)
        if self.outputs is not None:
            text += line("outputs:", self.output_labels, self.outputs)
        return text

    __str__ = __repr__


def _disturbance(loop, input, d=0.0):
    """The index of the disturbance input: ``input``, else ``d`` if the loop
    has it; None for a loop without ``d`` when d = 0 (all inputs zero)."""
    if input is None:
        if "d" in loop.input_labels:
            input = "d"
        elif d == 0:
            return None
        else:
            raise ValueError(f"input: '{loop.name}' has no input 'd'; name "
                             f"the disturbance's input among "
                             f"{loop.input_labels}")
    if not isinstance(input, str):
        raise TypeError(f"input: expected a signal name, got {input!r}")
    return _check_signal(loop, input, "input", loop.input_labels)


def operating_point(loop, d=0.0, *, input=None, fix=None, x0=None,
                    params=None, root_method=None):
    """The equilibrium of a closed loop under a constant disturbance.

    Solves :math:`f(x^*, u^*) = 0` (a discrete loop: :math:`x^* = F(x^*,
    u^*)`) for the states with the disturbance input held at ``d`` and every
    other input at zero.

    Parameters
    ----------
    loop : control.InputOutputSystem
        A closed loop, continuous or discrete, or any system.
    d : float or dict
        The constant disturbance; or constant values of several inputs by
        name, ``{"d2": ..., "d3": ...}`` (a loop of an n-th order model
        with several disturbed channels), the others at zero.
    input : str, optional
        The disturbance's input: ``d`` by default; a loop without one (e.g.
        a `control.create_statefbk_iosystem` loop) is solved with all inputs
        zero, and then takes only d = 0.  Not with a dict ``d``.
    fix : sequence of str, optional
        Names of states held at their value in ``x0``; their derivatives are
        dropped from the equations (and from the check below).  Learning
        states (the SLDO's) have a continuum of equilibria, and a counter
        such as the learner's ``guard_time`` has none: fix them.
        `held_states` of the loop by default (none for FLC, FLC-I and
        FLC-BNDO); ``()`` holds nothing.
    x0 : array_like, optional
        Initial guess, `initial_state` of the loop at x = 0 by default (the
        observers at dhat = 0, learners at their initial values).
    params : dict, optional
        Parameter values to use instead of the loop's.
    root_method : str, optional
        Method of `scipy.optimize.root`.

    Returns
    -------
    OperatingPoint
        A `control.OperatingPoint` with ``.states``, ``.inputs``,
        ``.outputs`` at the equilibrium, printed by name.

    Raises
    ------
    RuntimeError
        If the point the solver stops at leaves a state not fixed with
        :math:`|f_i| > 10^{-9} + 10^{-13} S_i` (below).

    Notes
    -----
    A residual cannot be smaller than the rounding of the terms it is
    computed from: a DC motor's current equation carries terms of
    :math:`10^{10}` that cancel at rest to about :math:`10^{-6}`.  So each
    state's residual :math:`f_i` is compared with the size :math:`S_i` of
    its terms.  In each block of the diagram (nested diagrams looked into),
    over the block's states and inputs :math:`v_j` at the point,

    .. math:: S_i = \\sum_j \\Big|\\frac{\\partial f_i}{\\partial v_j}\\Big|
              M_j, \\qquad M_k^{out} = \\sum_j \\Big|\\frac{\\partial g_k}
              {\\partial v_j}\\Big| M_j

    by central differences, with :math:`M_j = |v_j|` for a state and for
    a loop input, and an input of a block the size :math:`M^{out}` of the
    output it is connected to: the sizes of the terms, through the diagram
    (for linear blocks exactly the sum of the terms' magnitudes).  A point
    is an equilibrium when every state not fixed has

    .. math:: |f_i| \\le 10^{-9} + 10^{-13} S_i

    (``RESIDUAL_TOL``, ``ROUNDING_TOL``): :math:`10^{-9}` at the paper's
    unit scale, and beyond it the rounding of the terms, about 450 units in
    their last place (the motor's loops stop within one or two).  The point
    is then the equilibrium to the resolution of :math:`f` itself, about
    :math:`\\epsilon S_i` over the loop's gain.  A discrete loop's rate is
    :math:`F(x) - x`, its terms those of :math:`F` (so :math:`x_i` among
    them).  The root finder's own convergence flag is not required: where
    the terms are large it stops at their rounding before its step
    criterion holds.

    Examples
    --------
    >>> from flc_blocks import closed_loop
    >>> op = operating_point(closed_loop("flc"), d=0.5)
    >>> op.states.round(6).tolist()        # x1* = k2 d / k1, x2* = -d
    [0.833333, -0.5]
    >>> print(op)                          # u* = -a(x*)
    OperatingPoint of 'flc'
      states:  plant_x1 = 0.833333, plant_x2 = -0.5
      inputs:  d = 0.5
      outputs: x1 = 0.833333, x2 = -0.5, u = -2.16937
    """
    params = check_params(loop, params)
    u0 = np.zeros(loop.ninputs)
    if isinstance(d, dict):
        if input is not None:
            raise TypeError("input: not taken with d given by input name")
        for name, value in d.items():
            u0[_disturbance(loop, name)] = check_finite(f"d[{name!r}]",
                                                        value)
    else:
        d = check_finite("d", d)
        k = _disturbance(loop, input, d)
        if k is not None:
            u0[k] = d
    x0 = initial_state(loop, 0.0, 0.0) if x0 is None else np.asarray(
        x0, dtype=float)
    if x0.shape != (loop.nstates,):
        raise ValueError(f"x0: expected {loop.nstates} states, got shape "
                         f"{x0.shape}")
    if fix is None:
        fix = held_states(loop)
    elif isinstance(fix, str):
        fix = (fix,)
    ix = [_check_signal(loop, s, "fix", loop.state_labels) for s in fix]
    kwargs = {}
    if ix:
        kwargs = {"iu": list(range(loop.ninputs)), "ix": ix,
                  "idx": [i for i in range(loop.nstates) if i not in ix]}
    with warnings.catch_warnings():
        # control 0.10.2 counts every output as a constraint when y0 is not
        # given, and warns of a mismatch that its solver does not have
        warnings.filterwarnings("ignore", "number of constraints")
        op = ct.find_operating_point(loop, x0, u0, params=params,
                                     root_method=root_method,
                                     return_result=True, **kwargs)
    free = [i for i in range(loop.nstates) if i not in ix]
    rate = loop.dynamics(0.0, op.states, u0, params)
    if loop.isdtime(strict=True):
        rate = rate - op.states
    residual = np.abs(rate[free])
    if not np.all(np.isfinite(residual)):
        excess = np.where(np.isfinite(residual), 0.0, np.inf)
    else:
        sizes = _term_sizes(loop, op.states, u0, params or {})[free]
        excess = residual / (RESIDUAL_TOL + ROUNDING_TOL * sizes)
    if np.any(excess > 1.0):
        k = int(np.argmax(excess))
        raise RuntimeError(f"operating_point: no equilibrium of "
                           f"'{loop.name}' found at d = {d} (|dx/dt| of "
                           f"'{loop.state_labels[free[k]]}' = "
                           f"{residual[k]:.3g}, {excess[k]:.3g} x its "
                           f"tolerance; solver: {op.result.message}); fix "
                           f"states with a continuum of equilibria, or try "
                           f"root_method='lm'")
    return OperatingPoint(loop, op.states, op.inputs, op.outputs, op.result)


def _term_sizes(sys, x, u, params):
    """:math:`S_i` of `operating_point`, for each state of ``sys``."""
    return _magnitudes(sys, x, u, np.abs(x), np.abs(u), params, {})[0]


def _magnitudes(sys, x, u, mx, mu, params, jacobians):
    """``(S, M)``: the sizes of the terms of the state rates and of the
    outputs of ``sys`` at ``(x, u)``, given the sizes ``mx``, ``mu`` of its
    states and inputs; ``jacobians`` keeps each block's [f; g] Jacobian."""
    if isinstance(sys, ct.InterconnectedSystem):
        ub, parts = _signals(sys, 0.0, x, u, params), list(_parts(sys))
        Mc, Mi, Mo = (np.abs(m) for m in (sys.connect_map, sys.input_map,
                                          sys.output_map))
        mub = Mi @ mu
        for _ in range(len(parts) + 1):
            found = [_magnitudes(s, x[sx], ub[su], mx[sx], mub[su],
                                 _block_params(sys, s, params), jacobians)
                     for s, sx, su in parts]
            my = np.concatenate([m for _, m in found])
            new = Mc @ my + Mi @ mu
            if np.array_equal(new, mub):
                break
            mub = new
        sizes = np.concatenate([S for S, _ in found] or [np.zeros(0)])
        return sizes, Mo @ np.concatenate([my, mub])
    key = id(sys), x.tobytes(), u.tobytes()
    if key not in jacobians:
        jacobians[key] = _jacobian(sys, x, u, params)
    sizes = np.abs(jacobians[key]) @ np.concatenate([mx, mu])
    return sizes[:sys.nstates], sizes[sys.nstates:]


def _jacobian(sys, x, u, params):
    """The Jacobian of a block's ``[f; g]`` (rate, or next state, and
    output) in ``[x; u]``, by central differences (a `control.StateSpace`
    its matrices)."""
    if isinstance(sys, ct.StateSpace):
        return np.block([[sys.A, sys.B], [sys.C, sys.D]])
    nx = sys.nstates

    def f(v):
        y = np.reshape(sys.output(0.0, v[:nx], v[nx:], params), -1)
        if not nx:
            return y
        return np.concatenate([np.reshape(
            sys.dynamics(0.0, v[:nx], v[nx:], params), -1), y])

    v = np.concatenate([x, u])
    columns = []
    for j in range(v.size):
        e = np.zeros(v.size)
        e[j] = _TERM_STEP * max(1.0, abs(v[j]))
        columns.append((f(v + e) - f(v - e)) / (2.0 * e[j]))
    return np.column_stack(columns) if columns else np.zeros((nx, 0))


def _block_params(diagram, sys, params):
    """A block's parameters in a diagram: its own, the diagram's, then
    those given."""
    return sys.params | diagram.params | params


def _signals(diagram, t, x, u, params):
    """The blocks' inputs at (t, x, u): the fixed point of u_b = M_c y_b +
    M_i u that python-control's interconnect iterates to."""
    def output(sys, sx, su):
        if isinstance(sys, ct.StateSpace):      # takes no parameters
            return sys.C @ x[sx] + sys.D @ ub[su]
        return np.reshape(sys.output(t, x[sx], ub[su],
                                     _block_params(diagram, sys, params)), -1)

    ub = diagram.input_map @ u
    for _ in range(len(diagram.syslist) + 1):
        yb = np.concatenate([output(*part) for part in _parts(diagram)])
        new = diagram.connect_map @ yb + diagram.input_map @ u
        if np.array_equal(new, ub):
            return ub
        ub = new
    raise RuntimeError(f"loop: '{diagram.name}' has an algebraic loop")


def held_states(loop):
    """The states `operating_point` holds by default: those without an
    isolated equilibrium.

    - Every state of a learner, a block with the SLDO's learner interface
      (outputs ``tau_n``, ``q``, ``guard``, ``guard_time``, `flc_blocks.sldo`)
      that is not itself a diagram:
      where :math:`s = 0` all its rates vanish (they carry the factor
      :math:`\\mathrm{sgn}(s)`), so any centres, spreads, consequents with
      :math:`\\tau_n = 0` and any q are equilibria, and ``guard_time``
      grows wherever a guard acts (at :math:`F = 0` the q rule's).
    - The state ``z`` of the derivative filter ``diff`` of that diagram
      (the SLDO with ``derivative="filter"``, its default): the filter and
      the learner see the inner BNDO's estimate
      only through its derivatives, so its level, with ``z`` and the BNDO's
      ``p``, is a line of equilibria.

    Discretized blocks and diagrams are looked into through their
    ``.continuous`` systems.

    Parameters
    ----------
    loop : control.InputOutputSystem
        A closed loop or any diagram.

    Returns
    -------
    list of str
        State names of ``loop``.

    Examples
    --------
    >>> from flc_blocks import closed_loop
    >>> held_states(closed_loop("flc-bndo"))
    []
    >>> held = held_states(closed_loop("flc-sldo"))
    >>> len(held), held[0], held[-1]
    (36, 'obs_diff_z', 'obs_t2nfs_guard_time')
    >>> held_states(closed_loop("flc-sldo-hodo"))[0]
    'obs_t2nfs_r1_lo[0]'
    """
    held = []

    def walk(diagram, offset):
        subs = [getattr(sys, "continuous", sys) for sys in diagram.syslist]
        learner = [_is_learner(sys) for sys in subs]
        for (_, sx, _), sys, is_learner in zip(_parts(diagram), subs,
                                                learner):
            index = range(offset + sx.start, offset + sx.stop)
            if is_learner:
                held.extend(index)
            elif any(learner) and sys.name == "diff" and \
                    "z" in sys.state_labels:
                held.append(index[sys.state_labels.index("z")])
            elif isinstance(sys, ct.InterconnectedSystem):
                walk(sys, offset + sx.start)

    structure = getattr(loop, "continuous", loop)
    if isinstance(structure, ct.InterconnectedSystem):
        walk(structure, 0)
    return [loop.state_labels[i] for i in sorted(held)]


def _is_learner(sys):
    return not isinstance(sys, ct.InterconnectedSystem) and \
        set(LEARNER_OUTPUTS) <= set(sys.output_labels)


def _parts(diagram):
    """Each block's state and input offsets in the diagram's vectors."""
    ix, iu = 0, 0
    for sys in diagram.syslist:
        yield sys, slice(ix, ix + sys.nstates), slice(iu, iu + sys.ninputs)
        ix, iu = ix + sys.nstates, iu + sys.ninputs
