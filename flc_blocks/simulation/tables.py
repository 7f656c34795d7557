"""The fused program of a flat diagram as tables, run by one interpreter.

A diagram whose leaves are all kernels or state-space blocks (no nested
discretization, no foreign leaf) needs no generated code: its `Schedule`
(`flc_blocks.simulation.flatten.schedule`) is written as integer tables
and run by the functions of this module, which numba compiles once, for
every such diagram, and caches on disk.  A new diagram then compiles only
kernels it has not met before (`flc_blocks.simulation.cache`).

The tables (`Tables`), one row per operation, columns ``OP``:

* ``signals``: the pass over the leaves, in order: an input (``IN``: the
  work vector's entry ``ya`` is the sum of ``val[e] * s[idx[e]]`` for e in
  ``[a, b)``, with s = [leaf outputs, diagram inputs]), a kernel's output
  (``OUT``), its output and update together (``BOTH``) or a state-space
  block's output (``AOUT``, :math:`C x + D u`);
* ``outputs``: the diagram's outputs (``IN`` rows into y);
* ``updates``: the other leaves' updates (``UPD``, ``AUPD``:
  :math:`A x + B u`);

and the kernels' shared functions (`flc_blocks.simulation.cache.SHARED`)
in three typed lists of `SLOTS` (the rest `unused`), called through
numba's first-class function type.  The
operations, their order and their arithmetic are those of the generated
source (`flc_blocks.simulation.codegen`), so the two give the same numbers
(the tests compare them).  The run loop is `flc_blocks.simulation.loop`'s,
the mode a number.
"""

from dataclasses import dataclass

import numpy as np

from ..realization import unowned
from .loop import advance, affine_into

__all__ = ["Tables", "tables", "interpretable", "work_size", "INTERPRETER"]

#: the columns of an operation row
OP = ("code", "a", "b", "xa", "xb", "ua", "ub", "pa", "pb", "ya", "yb")
#: operation codes
IN, OUT, BOTH, AOUT, UPD, AUPD = range(6)
#: kernel leaves a table program can call (its function lists are filled
#: from tuples of this length: one type for every program)
SLOTS = 16


@dataclass
class Tables:
    """A flat diagram's `Schedule` as arrays (module docstring)."""
    signals: np.ndarray     # int64, (n, len(OP))
    outputs: np.ndarray
    updates: np.ndarray
    idx: np.ndarray         # int64: entries of [L; v] in the sums
    val: np.ndarray         # float64: their coefficients
    nl: int                 # size of L
    nwork: int
    kernels: list           # (kind, leaf) of each function list entry


def interpretable(F):
    """Whether the table interpreter runs F: every leaf a kernel or a
    state-space block, at most `SLOTS` kernels."""
    return sum(leaf.kernel for leaf in F.leaves) <= SLOTS and all(
        leaf.kernel or leaf.affine is not None for leaf in F.leaves)


def tables(F, plan):
    """The `Tables` of flat diagram F and its schedule ``plan``."""
    NL = F.nl
    xo, po, lo, io = (F.offsets(a) for a in ("nx", "npar", "ny", "nu"))
    idx, val, kernels = [], [], {"out": [], "upd": [], "both": []}

    def row_sum(row, dst):
        a = len(idx)
        for j in np.flatnonzero(row):
            idx.append(int(j))
            val.append(float(row[j]))
        return (IN, a, len(idx), 0, 0, 0, 0, 0, 0, dst, 0)

    def leaf_op(j, kind):
        leaf = F.leaves[j]
        at = (lo[j], lo[j + 1]) if kind != "upd" else (xo[j], xo[j + 1])
        offsets = (xo[j], xo[j + 1], NL + io[j], NL + io[j + 1], po[j],
                   po[j + 1]) + at
        if leaf.affine is not None:
            oB, oC, oD = leaf.affine
            a, b = (po[j] + oC, po[j] + oD) if kind == "out" \
                else (po[j], po[j] + oB)
            return (AOUT if kind == "out" else AUPD, a, b) + offsets
        kernels[kind].append(leaf)
        return ({"out": OUT, "upd": UPD, "both": BOTH}[kind],
                len(kernels[kind]) - 1, 0) + offsets

    signals = [row_sum(op[2], NL + op[1]) if op[0] == "in"
               else leaf_op(op[1], op[0]) for op in plan.signals]
    outputs = [row_sum(row, k) for k, row in enumerate(plan.outputs)]
    updates = [leaf_op(j, "upd") for j in plan.updates]

    def array(rows):
        return np.array(rows, dtype=np.int64).reshape(-1, len(OP))

    return Tables(array(signals), array(outputs), array(updates),
                  np.array(idx, dtype=np.int64),
                  np.array(val, dtype=np.float64), NL, F.nwork,
                  [(kind, leaf) for kind in ("out", "upd", "both")
                   for leaf in kernels[kind]])


# ------------------------------------------------- the interpreter (numba)

def row_value(w, u, idx, val, nl, a, b):
    """sum of val[e] * [w[:nl]; u][idx[e]] for e in [a, b)."""
    acc = 0.0
    for e in range(a, b):
        j = idx[e]
        acc += val[e] * (w[j] if j < nl else u[j - nl])
    return acc


def signals_pass(data, t, x, u, p, w, dx):
    """Every leaf's inputs and outputs (``f_sig`` of the generated code)."""
    tab, idx, val, nl, outs, upds, boths = data
    ops = tab[0]
    for k in range(ops.shape[0]):
        code = ops[k, 0]
        if code == IN:
            w[ops[k, 9]] = row_value(w, u, idx, val, nl, ops[k, 1],
                                     ops[k, 2])
        elif code == OUT:
            f = outs[ops[k, 1]]
            f(t, x, w, p, w, ops[k, 3], ops[k, 4], ops[k, 5], ops[k, 6],
              ops[k, 7], ops[k, 8], ops[k, 9], ops[k, 10])
        elif code == BOTH:
            f = boths[ops[k, 1]]
            f(t, x, w, p, w, dx, ops[k, 3], ops[k, 4], ops[k, 5], ops[k, 6],
              ops[k, 7], ops[k, 8], ops[k, 9], ops[k, 10])
        else:                                           # AOUT
            affine_into(p, ops[k, 1], ops[k, 10] - ops[k, 9],
                        ops[k, 4] - ops[k, 3], x, ops[k, 3], ops[k, 2],
                        ops[k, 6] - ops[k, 5], w, ops[k, 5], w, ops[k, 9])


def outputs_pass(data, w, u, y):
    """The diagram's outputs into y (``f_y``)."""
    tab, idx, val, nl = data[0], data[1], data[2], data[3]
    ops = tab[1]
    for k in range(ops.shape[0]):
        y[ops[k, 9]] = row_value(w, u, idx, val, nl, ops[k, 1], ops[k, 2])


def updates_pass(data, t, x, p, w, dx):
    """The other leaves' updates into dx (``f_dx``)."""
    ops, upds = data[0][2], data[5]
    for k in range(ops.shape[0]):
        if ops[k, 0] == UPD:
            f = upds[ops[k, 1]]
            f(t, x, w, p, dx, ops[k, 3], ops[k, 4], ops[k, 5], ops[k, 6],
              ops[k, 7], ops[k, 8], ops[k, 9], ops[k, 10])
        else:                                           # AUPD
            affine_into(p, ops[k, 1], ops[k, 4] - ops[k, 3],
                        ops[k, 4] - ops[k, 3], x, ops[k, 3], ops[k, 2],
                        ops[k, 6] - ops[k, 5], w, ops[k, 5], dx, ops[k, 3])


def rates_pass(data, t, x, u, p, w, dx):
    """The derivative at one point (``f_rates``)."""
    signals_pass(data, t, x, u, p, w, dx)
    updates_pass(data, t, x, p, w, dx)


def fill(functions, out):
    """Append the `SLOTS` functions of the tuple ``functions`` to the typed
    list ``out``: once per program (a typed list passes to compiled code by
    reference, where a tuple of functions is converted at every call, and
    appending from Python compiles an append for each function)."""
    for k in range(SLOTS):
        out.append(functions[k])


def interpret(T, U, x0, p, i0, i1, substeps, hold, sel, Y, X, D, info, opts,
              mode, dt, tab, idx, val, nl, nw, ny, work, outs, upds, boths):
    """The fused program's ``run`` (`flc_blocks.simulation.codegen`) over
    the tables ``tab = (signals, outputs, updates)``, the mode a number.

    ``work`` (`work_size` floats, the caller's, so that it outlives the
    run) holds a copy of the parameters, the state and the work arrays.
    They, the tables and the function lists are seen through
    `flc_blocks.realization.unowned`: the passes and the kernels' slices
    count no references, as with the fused program's stack arrays.
    """
    data = ((unowned(tab[0]), unowned(tab[1]), unowned(tab[2])),
            unowned(idx), unowned(val), nl, unowned(outs), unowned(upds),
            unowned(boths))
    nx, nu, npar = x0.size, U.shape[0], p.size
    v = unowned(work)
    q, x = v[0:npar], v[npar:npar + nx]
    w = v[npar + nx:npar + nx + nw]
    k = v[npar + nx + nw:npar + 5 * nx + nw]
    s = v[npar + 5 * nx + nw:]          # xs, xn (nx each), y, four inputs
    u = s[2 * nx + ny:]
    for e in range(npar):
        q[e] = p[e]
    for e in range(nx):
        x[e] = x0[e]
    for e in range(nw):
        w[e] = 0.0
    advance(signals_pass, outputs_pass, updates_pass, rates_pass, data, T,
            U, x, q, i0, i1, mode, dt, substeps, hold, sel, Y, X, D, info,
            opts, w, k, s[0:nx], s[nx:2 * nx], s[2 * nx:2 * nx + ny],
            u[0:nu], u[nu:2 * nu], u[2 * nu:3 * nu], u[3 * nu:4 * nu])
    for e in range(nx):
        x0[e] = x[e]


def work_size(npar, nx, nw, ny, nu):
    """The floats of `interpret`'s ``work``."""
    return npar + 7 * nx + nw + ny + 4 * nu


def unused(t, x, w, p, y, xa, xb, ua, ub, pa, pb, ya, yb):
    """An empty slot of the out and upd tuples (never called)."""
    raise RuntimeError("an empty kernel slot was called")


def unused_both(t, x, w, p, y, dx, xa, xb, ua, ub, pa, pb, ya, yb):
    """An empty slot of the both tuple (never called)."""
    raise RuntimeError("an empty kernel slot was called")


#: the interpreter's functions, in the order they are compiled (with
#: `flc_blocks.simulation.loop`'s step and run loop)
INTERPRETER = (row_value, signals_pass, outputs_pass, updates_pass,
               rates_pass, fill, interpret, unused, unused_both)
