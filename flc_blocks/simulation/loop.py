"""The run loop of every program, written once.

`advance` steps a flattened diagram over the samples ``T[i0:i1]``; each
program binds it to its own evaluation functions: the fused program to
its generated glue (`flc_blocks.simulation.codegen`), the table
interpreter to its passes over the tables (`flc_blocks.simulation.tables`).
numba compiles it into each (inlined, with the functions it is given), and
the same source runs as plain Python (``compile=False``).  The step is
`flc_blocks.realization.rk4_step`, the one `flc_blocks.discretize` takes.
Like it, this module is written in the subset numba, plain Python and a C
translation share: scalar arithmetic, loops, array indexing and slices.

The functions a program gives (``data`` is passed through to them):

* ``sig(data, t, x, u, p, w, dx)``: every leaf's inputs and outputs into the
  work vector ``w``, and the updates that pass computes into ``dx``;
* ``outp(data, w, u, y)``: the diagram's outputs;
* ``upd(data, t, x, p, w, dx)``: the other leaves' updates (after ``sig``,
  ``dx`` holds the whole update);
* ``rates(data, t, x, u, p, w, dx)``: ``sig`` then ``upd``, the derivative.

How a step advances (``mode``):

* `MAP`, a discrete system: :math:`y_k = g(x_k, u_k)`,
  :math:`x_{k+1} = f(x_k, u_k)`, as `control.input_output_response`;
* `RK4`, a discretization of a continuous diagram (`flc_blocks.discretize`):
  one RK4 step of ``dt`` per sample, the input held over the step;
* `ODE`, a continuous system: RK4 steps of equal length per interval of
  ``T``, ``substeps`` of them or more where the interval is longer than
  ``opts[0]`` (the step rule's maximum step, `flc_blocks.simulation.step`),
  the input interpolated linearly between samples (``hold = 0``,
  python-control's reading) or held (``hold = 1``);
* `STATIC`: no states, outputs only.

Given ``D`` with columns (a *probe*), the states at each sample are read
from ``X`` instead of advanced, and ``D[:, i]`` receives the derivative
(the first RK4 stage) there: the step rule's linearization and the solver
path (`flc_blocks.simulation.ivp`) evaluate the compiled program this way.
"""

import numpy as np

from ..realization import rk4_step

__all__ = ["first_nonfinite", "STATIC", "MAP",
           "RK4", "ODE", "FUNCTIONS"]

#: the modes of `advance`
STATIC, MAP, RK4, ODE = range(4)


def affine_into(p, om, rows, n, x, xo, on, m, u, uo, out, oo):
    """``out[oo:oo + rows] = M x[xo:xo + n] + N u[uo:uo + m]``, with M
    (rows x n) and N (rows x m) stored in p from offsets om and on."""
    for i in range(rows):
        acc = 0.0
        for j in range(n):
            acc += p[om + i * n + j] * x[xo + j]
        for j in range(m):
            acc += p[on + i * m + j] * u[uo + j]
        out[oo + i] = acc


def first_nonfinite(v):
    """Index of the first non-finite entry of v, or -1."""
    for k in range(v.size):
        if not np.isfinite(v[k]):
            return k
    return -1


def advance(sig, outp, upd, rates, data, T, U, x, p, i0, i1, mode, dt,
            substeps, hold, sel, Y, X, D, info, opts, w, k, xs, xn, y, ui,
            ua, ub, uc):
    """Outputs at the samples ``i0 <= i < i1`` into ``Y`` (those ``sel``),
    states into ``X`` (when it has columns), and the state ``x`` advanced
    to sample ``i1`` (module docstring).

    ``info[0]`` receives the samples done, ``info[1:3]`` a fault: 1 (a
    state) or 2 (an output) and the index of the first non-finite one.
    ``w, k, xs, xn, y, ui, ua, ub, uc`` are work arrays: the work
    vector, the stages (4 nx), two states, the outputs, four inputs (30
    arguments: beyond, CPython passes them as a tuple, which numba does
    not inline).
    """
    nx = x.size
    nu = ui.size
    keep = X.shape[1] > 0
    probe = D.shape[1] > 0
    for i in range(i0, i1):
        info[0] = i
        if probe:
            for e in range(nx):
                x[e] = X[e, i]
        for e in range(nu):
            ui[e] = U[e, i]
        # steps from sample i: none (outputs only), one (a map, a
        # discretization's RK4 step, a probe's step of 0), or the ODE's;
        # each test of the mode written out, so that numba drops the other
        # modes' code from a program that passes a constant mode
        m = 0 if mode == STATIC else 1
        h = 0.0 if probe else dt
        span = 0.0
        if mode == ODE and not probe:
            if i + 1 >= T.size:
                m = 0
            else:
                span = T[i + 1] - T[i]
                # substeps, or more where the interval is longer than the
                # maximum step (an interval of a grid of that step,
                # rounded, is not)
                v = span / opts[0] * (1.0 - 1e-9)
                m = int(v)
                if m < v:
                    m += 1
                if m < substeps:
                    m = substeps
                h = span / m
        steps = m if m > 0 else 1
        # the inputs at the stages: held, or interpolated over the interval
        va, vb, vc = ui, ui, ui
        for j in range(steps):
            t = T[i]
            if mode == ODE and not probe:
                t = T[i] + j / steps * span
                if not hold and m > 0:
                    va, vb, vc = ua, ub, uc
                    fa = j / steps
                    fb = (j + 0.5) / steps
                    fc = (j + 1.0) / steps
                    for e in range(nu):
                        ua[e] = ui[e] * (1.0 - fa) + U[e, i + 1] * fa
                        ub[e] = ui[e] * (1.0 - fb) + U[e, i + 1] * fb
                        uc[e] = ui[e] * (1.0 - fc) + U[e, i + 1] * fc
            if j == 0:
                bad = first_nonfinite(x)
                if bad >= 0:
                    info[1] = 1
                    info[2] = bad
                    return
            # the signals, and the updates this pass computes: the map's
            # new state, or the first RK4 stage; at the sample itself the
            # outputs too
            sig(data, t, x, ui if j == 0 else va, p, w,
                xn if mode == MAP else k[0:nx])
            if j == 0:
                outp(data, w, ui, y)
                bad = first_nonfinite(y)
                if bad >= 0:
                    info[1] = 2
                    info[2] = bad
                    return
                for e in range(sel.size):
                    Y[e, i] = y[sel[e]]
                if keep and not probe:
                    for e in range(nx):
                        X[e, i] = x[e]
            if m == 0:
                break
            upd(data, t, x, p, w, xn if mode == MAP else k[0:nx])
            if mode != MAP:
                rk4_step(rates, data, t, x, vb, vc, p, h, w, k, xs, xn)
            if probe:
                for e in range(nx):
                    D[e, i] = k[e]
            for e in range(nx):
                x[e] = xn[e]
    info[0] = i1


#: the functions of this module a program's source includes, in order
FUNCTIONS = (affine_into, first_nonfinite, rk4_step, advance)
