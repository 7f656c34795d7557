"""Linearization of the closed loops by blocks, and their poles
(`flc_blocks.analysis`)."""

import warnings

import numpy as np
import control as ct
import scipy.linalg

from ..validation import FlcBlocksWarning, check_params, check_positive
from .operating import RESIDUAL_TOL, _block_params, _parts, _signals, \
    operating_point

__all__ = ["linearize", "poles"]


def _point(loop, op, u, params):
    """(x, u) of an operating point given as python-control takes one."""
    if op is None:
        if u is not None:
            raise ValueError("u: give the states (op) with the inputs")
        op = operating_point(loop, params=params)
    if isinstance(op, ct.OperatingPoint):
        x, u = op.states, op.inputs if u is None else u
    elif isinstance(op, tuple) and len(op) == 2 and np.ndim(op[0]) == 1 \
            and u is None:
        x, u = op
    else:
        x = op
    try:
        x = np.asarray(x, dtype=float).reshape(-1)
        u = np.asarray(0.0 if u is None else u, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"op: expected an OperatingPoint, an array of "
                        f"states or a pair (x, u), got {op!r}") from None
    if x.shape != (loop.nstates,):
        raise ValueError(f"op: '{loop.name}' has {loop.nstates} states, got "
                         f"{x.size} values")
    if u.ndim == 0:
        u = np.full(loop.ninputs, float(u))
    if u.shape != (loop.ninputs,):
        raise ValueError(f"u: '{loop.name}' has {loop.ninputs} inputs, got "
                         f"shape {u.shape}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(u))):
        raise ValueError("op: states and inputs must be finite")
    return x, u


def linearize(loop, op=None, u=None, *, params=None, eps=1e-5):
    """The linearization of a closed loop at an operating point, by blocks.

    .. math:: \\dot{\\delta x} = A\\,\\delta x + B\\,\\delta u, \\qquad
              \\delta y = C\\,\\delta x + D\\,\\delta u, \\qquad
              A = \\partial f / \\partial x\\,(x^*, u^*), \\ \\ldots

    Each elementary block is linearized at its own operating point (its
    states, and its inputs as the diagram's signals are at :math:`(x^*, u^*)`),
    a `control.StateSpace` block is taken as it is, and the linear blocks are
    connected by the diagram's own ``connect_map``, ``input_map`` and
    ``output_map`` (nested diagrams, such as the SLDO, recursively):

    .. math:: u_b = (I - M_c D_b)^{-1} (M_c C_b\\, x + M_i\\, u), \\qquad
              \\dot x = A_b x + B_b u_b, \\qquad
              y = M_o [C_b x + D_b u_b;\\ u_b]

    with :math:`A_b, B_b, C_b, D_b` block-diagonal over the blocks.  So every
    finite difference perturbs one block's own input or state: the T2NFS
    learner sees a step in ``s`` itself, not the step of ``s`` that a state
    of the derivative filter causes through the gain :math:`\\partial
    s/\\partial z \\approx -\\omega_f^2 (\\eta + 1/l_1)`, which
    is far outside the linear range of the smoothed sign (56).

    A block's Jacobian is the average of the one-sided Richardson-extrapolated
    differences

    .. math:: R_\\pm = \\pm\\big(4 f(v \\pm h/2) - f(v \\pm h)
              - 3 f(v)\\big)/h,
              \\qquad h = \\epsilon \\max(1, |v_j|)

    per coordinate :math:`v_j`.  Each is exact to :math:`O(h^2)` on its side
    even where :math:`f` has a kink at :math:`v` (the :math:`s|s|` term of
    the smoothed sign (56) at :math:`s = 0`, on which a plain central
    difference errs by :math:`h/\\delta` relative).  Where :math:`R_+` and
    :math:`R_-` differ (a guard or a clip switching at the point, a true
    corner) the block has no derivative there: a
    `flc_blocks.FlcBlocksWarning` names the block and the coordinate, and
    the average is returned.

    A discretized block or diagram (`flc_blocks.discretize`) is linearized
    in z: where its continuous system is at rest (every state derivative
    that some derivative depends on is below 1e-9), by the RK4 polynomials of
    its continuous linearization (module notes), exact; elsewhere by the
    differences above applied to its step map.

    Parameters
    ----------
    loop : control.InputOutputSystem
        A closed loop, continuous or discrete, or any system.
    op : OperatingPoint, array_like or (array_like, array_like), optional
        Where to linearize, as python-control takes it: an operating point,
        the states (inputs zero, or ``u``), or a pair ``(x, u)``.
        `operating_point` of the loop at d = 0 (the origin) by default, its
        `held_states` at their initial values (FLC-SLDO: the learner's).
    u : array_like or float, optional
        The inputs, with ``op`` an array of states; zero by default.
    params : dict, optional
        Parameter values to use instead of the loop's.
    eps : float
        Relative finite-difference step, > 0.

    Returns
    -------
    control.StateSpace
        With the loop's input, output and state names, and its ``dt``.

    Examples
    --------
    >>> import numpy as np
    >>> from flc_blocks import closed_loop
    >>> lin = linearize(closed_loop("flc"), np.zeros(2))
    >>> lin.A.round(6).tolist(), lin.state_labels
    ([[0.0, 1.0], [-3.0, -5.0]], ['plant_x1', 'plant_x2'])
    """
    eps = check_positive("eps", eps)
    x, u = _point(loop, op, u, check_params(loop, params))
    A, B, C, D = _linear(loop, 0.0, x, u, dict(params or {}), eps)
    return ct.ss(A, B, C, D, loop.dt, inputs=loop.input_labels,
                 outputs=loop.output_labels, states=loop.state_labels,
                 name=f"{loop.name}$linearized")


#: Relative difference of the one-sided derivatives taken as a corner.
KINK_TOL = 1e-6


def _linear(sys, t, x, u, params, eps):
    """(A, B, C, D) of any system at (x, u), the parameters ``params``
    merged as python-control merges them."""
    if isinstance(sys, ct.StateSpace):
        return sys.A, sys.B, sys.C, sys.D
    if hasattr(sys, "continuous"):
        return _linear_discretized(sys, t, x, u, params, eps)
    if isinstance(sys, ct.InterconnectedSystem):
        return _linear_diagram(sys, t, x, u, params, eps)
    return _linear_block(sys, t, x, u, params, eps)


def _linear_discretized(sys, t, x, u, params, eps):
    """The step map's Jacobians of a `discretize` result (see
    `linearize`)."""
    A, B, C, D = _linear(sys.continuous, t, x, u, sys.params | params, eps)
    if not sys.nstates:
        return A, B, C, D
    rate = np.reshape(sys.continuous.dynamics(t, x, u, params), -1)
    live = np.any(A != 0, axis=0)
    if np.max(np.abs(rate[live]), initial=0.0) > RESIDUAL_TOL:
        return _linear_block(sys, t, x, u, params, eps)
    h = 1.0 if sys.dt is True else float(sys.dt)
    M, n = h * A, A.shape[0]
    term, Phi, Gam = np.eye(n), np.eye(n), np.eye(n)
    for k in range(1, 5):
        term = term @ M / k                        # (hA)^k / k!
        Phi = Phi + term
        if k < 4:
            Gam = Gam + term / (k + 1)             # (hA)^k / (k + 1)!
    return Phi, h * Gam @ B, C, D


def _linear_diagram(diagram, t, x, u, params, eps):
    ub = _signals(diagram, t, x, u, params)
    parts = [_linear(sys, t, x[sx], ub[su],
                     _block_params(diagram, sys, params), eps)
             for sys, sx, su in _parts(diagram)]
    Ab, Bb, Cb, Db = (scipy.linalg.block_diag(*m) for m in zip(*parts))
    Mc, Mi = diagram.connect_map, diagram.input_map
    ny = Mc.shape[1]
    Mo_y, Mo_u = diagram.output_map[:, :ny], diagram.output_map[:, ny:]
    # M_c D_b is nilpotent (`_signals` rejects algebraic loops): solvable
    loop_gain = np.eye(Mc.shape[0]) - Mc @ Db
    Ux = np.linalg.solve(loop_gain, Mc @ Cb)
    Uu = np.linalg.solve(loop_gain, Mi)
    return (Ab + Bb @ Ux, Bb @ Uu, Mo_y @ (Cb + Db @ Ux) + Mo_u @ Ux,
            Mo_y @ Db @ Uu + Mo_u @ Uu)


def _linear_block(sys, t, x, u, params, eps):
    """Jacobians of one block's dynamics and output (see `linearize`)."""
    nx = sys.nstates

    def f(v):
        y = np.reshape(sys.output(t, v[:nx], v[nx:], params), -1)
        if not nx:
            return y
        return np.concatenate([np.reshape(
            sys.dynamics(t, v[:nx], v[nx:], params), -1), y])

    v = np.concatenate([x, u])
    f0 = f(v)
    J = np.zeros((f0.size, v.size))
    jump = np.zeros_like(J)
    for j in range(v.size):
        h = eps * max(1.0, abs(v[j]))
        e = np.zeros(v.size)
        e[j] = h
        right = (4.0 * f(v + e / 2) - f(v + e) - 3.0 * f0) / h
        left = (3.0 * f0 + f(v - e) - 4.0 * f(v - e / 2)) / h
        J[:, j] = (right + left) / 2
        jump[:, j] = right - left
    bad = np.abs(jump) > KINK_TOL * (1.0 + np.max(np.abs(J), initial=0.0))
    if np.any(bad):
        i, j = np.argwhere(bad)[0]
        names = sys.state_labels + sys.input_labels
        rows = sys.state_labels + sys.output_labels if nx else \
            sys.output_labels
        warnings.warn(f"linearize: block '{sys.name}' is not differentiable "
                      f"in {names[j]!r} at {v[j]:.6g}: d {rows[i]} / "
                      f"d {names[j]} is {J[i, j] + jump[i, j] / 2:.6g} to "
                      f"the right and {J[i, j] - jump[i, j] / 2:.6g} to the "
                      f"left; the average is used", FlcBlocksWarning,
                      stacklevel=4)
    return J[:nx, :nx], J[:nx, nx:], J[nx:, :nx], J[nx:, nx:]


def poles(loop, op=None, u=None, *, params=None):
    """Eigenvalues of the linearized closed loop, at the origin by default.

    Parameters
    ----------
    loop : control.InputOutputSystem
        A closed loop (`flc_blocks.closed_loop`) or any system; for a
        discrete one the poles are in z (module notes).
    op : OperatingPoint, array_like or (array_like, array_like), optional
        Where to linearize, as `linearize` takes it; the origin by default.
    u : array_like or float, optional
        The inputs, with ``op`` an array of states.
    params : dict, optional
        Parameter values, e.g. other gains, without rebuilding the loop.

    Returns
    -------
    ndarray of complex
        The eigenvalues sorted by real part, then imaginary part.

    Examples
    --------
    >>> import numpy as np
    >>> from flc_blocks import closed_loop
    >>> poles(closed_loop("flc")).real.round(4).tolist()   # s^2 + 5 s + 3
    [-4.3028, -0.6972]
    >>> p = poles(closed_loop("flc"), np.zeros(2), params={"k1": 4.0})
    >>> p.real.round(8).tolist()                           # s^2 + 5 s + 4
    [-4.0, -1.0]
    """
    return np.sort_complex(linearize(loop, op, u, params=params).poles())
