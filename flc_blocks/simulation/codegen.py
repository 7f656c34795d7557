"""The fused program of a flattened diagram, generated as Python source.

`generate` writes one Python module (printable: ``program_info(sys)
["source"]``) for a system flattened by `flc_blocks.simulation.flatten`:
the four evaluation functions `flc_blocks.simulation.loop` runs, for a
diagram of prefix ``f`` and one work vector ``w`` (the leaves' outputs,
then their inputs, then the scratch space of nested discretizations),

* ``f_sig``: every leaf's inputs and outputs, in dependency order, each
  evaluated once; a leaf whose kernel gives ``both`` and whose inputs are
  all known when its output is computed also writes its update there;
* ``f_y``: the diagram's outputs; ``f_dx``: the other leaves' updates;
  ``f_rates``: ``f_sig`` then ``f_dx``;

then the source of `flc_blocks.simulation.loop`'s step and run loop, and
the entry point ``run(T, U, x0, p, i0, i1, substeps, hold, sel, Y, X, D,
info, opts)``, which allocates the work arrays and a copy of the
parameters ``p``, each of a size written into the source: on the stack
when compiled (`flc_blocks.realization.scratch`, up to `STACK_FLOATS`
floats in all).  So LLVM knows no two of them overlap and keeps the
signals in registers across the leaves of a stage: the copies between
leaves vanish, and a function the plant and the law both evaluate at the
same point, such as a(x) of (1) and (12), is computed once (one exp and
one cos a stage in the discretized FLC-BNDO's run,
``benchmarks/model_calls.py``).  And a slice of a stack array carries no
reference count, where one of an array numpy allocated counts by an
atomic operation at every kernel call.  ``x0`` is the state at sample
``i0`` on entry and at ``i1`` on return.

A kernel leaf is called through its kernel's shared functions
(`flc_blocks.simulation.cache.SHARED`): whole arrays and the offsets of its
slices, ``k_out(t, x, w, p, y, xa, xb, ua, ub, pa, pb, ya, yb)``, so one
compiled function serves every program and place that uses the kernel.
A discretization nested in a diagram is one leaf whose update is its own
RK4 step, in the scratch space it is given.  A foreign leaf (a plain
`control.NonlinearIOSystem`) is called back through ``_objmode`` (numba's
object mode when compiled, a no-op in plain Python).
"""

import inspect

import numpy as np

from .flatten import Builder, flatten, schedule, reach, single, Leaf
from .loop import FUNCTIONS, MAP, ODE, RK4, STATIC

__all__ = ["generate", "loop_source", "linear_terms", "STACK_FLOATS"]

#: the most floats a program's work arrays take on the stack (256 KiB; a
#: thread's stack is 8 MiB on Linux); a larger program allocates them
STACK_FLOATS = 32768


def loop_source(decorator="_jit"):
    """The source of `flc_blocks.simulation.loop`'s step and run loop (the
    helpers come compiled, `flc_blocks.simulation.cache`), each function
    decorated ``@decorator``."""
    return "\n\n".join(f"@{decorator}\n" + inspect.getsource(fn)
                       for fn in FUNCTIONS[2:])


def linear_terms(row, names, number=repr):
    """Source of sum_j row[j] * names(j) over the non-zero entries, each
    gain written by ``number`` (the C export writes its own, with the same
    operations in the same order)."""
    out = []
    for j in np.flatnonzero(row):
        g = float(row[j])
        out.append(names(j) if g == 1 else f"-{names(j)}" if g == -1
                   else f"{number(g)} * {names(j)}")
    return " + ".join(out)


def emit_flat(F, b):
    """Generate the functions of a flattened diagram (module docstring)
    from its `flc_blocks.simulation.flatten.schedule`; return their
    prefix and the leaves' evaluation order."""
    plan, leaf_order = schedule(F)
    NL, NI = F.nl, F.ni
    xo, po, lo, io, so = (F.offsets(a) for a in
                          ("nx", "npar", "ny", "nu", "scratch"))
    f = b.name("f")

    def expr(row):
        text = " + ".join(e for e in (
            linear_terms(row[:NL], lambda c: f"w[{c}]"),
            linear_terms(row[NL:], lambda e: f"u[{e}]")) if e)
        return text or "0.0"

    def scratch(j):
        leaf = F.leaves[j]
        if not leaf.scratch:
            return ""
        a = NL + NI + so[j]
        return f", w[{a}:{a + leaf.scratch}]"

    def call(j, what, into):
        leaf = F.leaves[j]
        x = f"x[{xo[j]}:{xo[j + 1]}]"
        u = f"w[{NL + io[j]}:{NL + io[j + 1]}]"
        if leaf.affine is not None:
            oB, oC, oD = leaf.affine
            if what == "out":
                return (f"    affine_into(p, {po[j] + oC}, {leaf.ny}, "
                        f"{leaf.nx}, x, {xo[j]}, {po[j] + oD}, {leaf.nu}, "
                        f"w, {NL + io[j]}, w, {lo[j]})\n")
            return (f"    affine_into(p, {po[j]}, {leaf.nx}, {leaf.nx}, "
                    f"x, {xo[j]}, {po[j] + oB}, {leaf.nu}, w, "
                    f"{NL + io[j]}, {into}, {xo[j]})\n")
        fn, dst, at, n = (leaf.out, "w", lo[j], leaf.ny) if what == "out" \
            else (leaf.upd, into, xo[j], leaf.nx)
        if leaf.kernel:
            # a kernel's shared function: whole arrays and offsets
            return (f"    {fn}(t, x, w, p, {dst}, {xo[j]}, {xo[j + 1]}, "
                    f"{NL + io[j]}, {NL + io[j + 1]}, {po[j]}, {po[j + 1]}, "
                    f"{at}, {at + n})\n")
        return (f"    {fn}(t, {x}, {u}, p[{po[j]}:{po[j + 1]}], "
                f"{dst}[{at}:{at + n}]{scratch(j)})\n")

    def call_both(j):
        leaf = F.leaves[j]
        if leaf.kernel:
            return (f"    {leaf.both}(t, x, w, p, w, dx, {xo[j]}, "
                    f"{xo[j + 1]}, {NL + io[j]}, {NL + io[j + 1]}, {po[j]}, "
                    f"{po[j + 1]}, {lo[j]}, {lo[j + 1]})\n")
        return (f"    {leaf.both}(t, x[{xo[j]}:{xo[j + 1]}], "
                f"w[{NL + io[j]}:{NL + io[j + 1]}], p[{po[j]}:{po[j + 1]}], "
                f"w[{lo[j]}:{lo[j + 1]}], dx[{xo[j]}:{xo[j + 1]}])\n")

    sig = [f"    w[{NL + op[1]}] = {expr(op[2])}\n" if op[0] == "in"
           else call_both(op[1]) if op[0] == "both"
           else call(op[1], "out", "w") for op in plan.signals]
    code = [f"@_jit\ndef {f}_sig(data, t, x, u, p, w, dx):\n"] + (
        sig or ["    pass\n"])
    code.append(f"\n\n@_jit\ndef {f}_y(data, w, u, y):\n")
    code += [f"    y[{k}] = {expr(row)}\n"
             for k, row in enumerate(plan.outputs)] or ["    pass\n"]
    dx = [call(j, "upd", "dx") for j in plan.updates]
    code.append(f"\n\n@_jit\ndef {f}_dx(data, t, x, p, w, dx):\n")
    code += dx or ["    pass\n"]
    code.append(_RATES.format(f=f))
    b.emit("".join(code))
    return f, leaf_order


# the derivative at one point: a stage of RK4
_RATES = '''

@_jit
def {f}_rates(data, t, x, u, p, w, dx):
    {f}_sig(data, t, x, u, p, w, dx)
    {f}_dx(data, t, x, p, w, dx)
'''


def _discretized(sys, b):
    """A discretization nested in a diagram: one leaf, its own RK4 step
    run in the scratch space ``s`` it is given (w, k, xs)."""
    inner = flatten(sys.continuous, b, _discretized)
    f, leaf_order = emit_flat(inner, b)
    nw, nx = inner.nwork, inner.nx
    d = b.name("dsc")
    code = (f"@_jit\ndef {d}_out(t, x, u, p, y, s):\n"
            f"    {f}_sig(0, t, x, u, p, s[0:{nw}], s[{nw}:{nw + nx}])\n"
            f"    {f}_y(0, s[0:{nw}], u, y)\n")
    upd = None
    if nx:
        code += (f"\n\n@_jit\ndef {d}_upd(t, x, u, p, xn, s):\n"
                 f"    w = s[0:{nw}]\n"
                 f"    k = s[{nw}:{nw + 4 * nx}]\n"
                 f"    {f}_rates(0, t, x, u, p, w, k[0:{nx}])\n"
                 f"    rk4_step({f}_rates, 0, t, x, u, u, p, "
                 f"{float(sys.dt)!r}, w, k, s[{nw + 4 * nx}:{nw + 5 * nx}], "
                 "xn)\n")
        upd = d + "_upd"
    b.emit(code)

    def pack(passed, ctx):
        return inner.pack(sys.params | passed, ctx)

    leaf = Leaf(sys.name, nx, inner.nin, inner.Gout.shape[0],
                sum(sub.npar for sub in inner.leaves), d + "_out", upd,
                reach(inner, leaf_order, "deps"),
                reach(inner, leaf_order, "soft"), scratch=nw + 5 * nx)
    return single(leaf, pack)


# the entry point: the work arrays (on the stack when compiled, sizes
# constants of the source, so that LLVM knows no two of them overlap), the
# state copied in, the run loop, the state copied out
_RUN = '''
@_entry
def run(T, U, x0, p, i0, i1, substeps, hold, sel, Y, X, D, info, opts):
    x = {x}
    for e in range({nx}):
        x[e] = x0[e]
    w = {w}
    for e in range({nw}):
        w[e] = 0.0
    q = {q}
    for e in range({npar}):
        q[e] = p[e]
    advance({f}_sig, {f}_y, {f}_dx, {f}_rates, 0, T, U, x, q, i0, i1,
            {mode}, {dt!r}, substeps, hold, sel, Y, X, D, info, opts, w, {k},
            {x}, {x}, {y}, {u}, {u}, {u}, {u})
    for e in range({nx}):
        x0[e] = x[e]
'''


def generate(sys):
    """Source of the fused program of sys, its builder, flat and mode
    (`flc_blocks.simulation.loop`'s)."""
    b = Builder()
    if hasattr(sys, "continuous"):
        flat = flatten(sys.continuous, b, _discretized)
        pack = flat.pack
        flat.pack = lambda passed, ctx: pack(sys.params | passed, ctx)
        mode = RK4
    else:
        flat = flatten(sys, b, _discretized)
        mode = MAP if sys.isdtime(strict=True) else ODE
    if not flat.nx:
        mode = STATIC
    f, _ = emit_flat(flat, b)
    nw, ny, nu, nx = flat.nwork, flat.Gout.shape[0], flat.nin, flat.nx
    npar = int(flat.offsets("npar")[-1])
    new = "_scratch" if nw + ny + 4 * nu + 7 * nx + npar <= STACK_FLOATS \
        else "np.empty"

    def array(n):               # a stack array has at least one float
        return f"{new}({n})" if n else f"{new}(1)[:0]"
    b.emit(_RUN.format(f=f, nw=nw, nx=nx, x=array(nx), k=array(4 * nx),
                       w=array(nw), q=array(npar), npar=npar, y=array(ny),
                       u=array(nu), mode=mode,
                       dt=float(sys.dt) if mode == RK4 else 0.0))
    source = ('"""Fused program generated by flc_blocks.simulation for '
              f"'{sys.name}'.\"\"\"\n\nimport numpy as np\n\n\n"
              + "\n\n".join(b.lines) + "\n\n" + loop_source())
    return source, b, flat, mode
