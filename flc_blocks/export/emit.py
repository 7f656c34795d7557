"""The controller side as C99: a header, a source, a harness, a binding.

`generate` turns a `flc_blocks.export.side.ControllerSide` into the text
of four files, for a name ``NAME``:

* ``NAME.h``: the sizes, the state struct (``x[k]`` with the name of each
  state in a comment), the parameter struct (one field per design
  parameter, by name), the error codes and the API::

      void NAME_default_params(NAME_params *p);
      int NAME_init(NAME_state *s, const NAME_params *p, const NAME_real *x0);
      int NAME_output(const NAME_state *s, const NAME_params *p,
                      const NAME_real *meas, NAME_real *out);
      int NAME_update(NAME_state *s, const NAME_params *p,
                      const NAME_real *meas, const NAME_real *fed);
      int NAME_step(NAME_state *s, const NAME_params *p,
                    const NAME_real *meas, NAME_real *u_out);
      const char *NAME_error_message(int code);

* ``NAME.c``: the kernels' functions (`flc_blocks.export.translate`), one
  pass over the controller's blocks in the order of
  `flc_blocks.simulation.flatten.schedule`, and for every block with states
  its RK4 step of length h, inputs held, as `flc_blocks.discretize`
  defines it; nothing but ``<math.h>``, no globals, no heap;
* ``main.c``: reads measurements as CSV on stdin, writes u;
* ``NAME_loop.c``: the API on plain double arrays, for
  `flc_blocks.c_in_the_loop` (not needed on the target).

Inputs of the controller: the *measurements*, which its outputs depend on
at the same instant (the sampled states), and the *fed* signals, which
only its states need (the command or the applied input as the plant side
feeds it back: observers' b(x) u, anti-windup's excess).  ``output``
computes the outputs (u first, then the estimates) from the state and the
measurements; ``update`` advances the state by one sample (``substeps``
RK4 steps of h, the inputs held) given the measurements and the fed
signals; ``step`` does both with every fed signal equal to u (the plant
receives what the controller commands, as in the paper's loop).  Each
returns 0 or an error code: a guard of a kernel (b(x) vanishing) or a
non-finite output or state (``NAME_ERR_NONFINITE``); on an error the state
is left as it was.
"""

from dataclasses import dataclass

import numpy as np

from ..simulation.codegen import linear_terms
from ..simulation.flatten import Builder, Leaf, flatten, order, reach, \
    schedule, single
from .side import discrete
from .translate import CProgram, ExportError, c_float, c_identifier

__all__ = ["generate", "Generated"]


@dataclass
class Generated:
    """The exported files' text and what describes them."""
    name: str
    header: str
    source: str
    main: str
    binding: str
    state_labels: list
    params: dict
    measured: list
    fed: list
    outputs: list
    errors: list
    substeps: int
    h: float
    precision: str
    files: dict = None


class _Emitter:
    def __init__(self, side, name, precision):
        self.side, self.name = side, c_identifier(name)
        self.precision = precision
        self.prog = CProgram(self.name, precision)
        self.real = self.prog.real
        self.single = precision == "single"
        self.b = Builder()
        self.units = {}
        self.kernels = {}
        self.code = []
        self.roots = []
        self.count = 0
        self.has_affine = False
        self.disc = discrete(side)
        self.F = flatten(self.disc, self.b, self._unit)

    # -- structure ----------------------------------------------------

    def _unit(self, sys, b):
        """A block discretized on its own: one leaf, its RK4 step over its
        own flattened continuous diagram."""
        inner = flatten(sys.continuous, b, self._unit)
        self.count += 1
        d = f"{self.name}_d{self.count}"
        leaf_order = order(inner)
        leaf = Leaf(sys.name, inner.nx, inner.nin, inner.Gout.shape[0],
                    sum(sub.npar for sub in inner.leaves), d + "_out",
                    d + "_upd" if inner.nx else None,
                    reach(inner, leaf_order, "deps"),
                    reach(inner, leaf_order, "soft"))
        self.units[d + "_out"] = (inner, float(sys.dt), d)
        return single(leaf, lambda passed, ctx: inner.pack(
            sys.params | passed, ctx))

    def kernel_of(self, leaf):
        prefix = leaf.out[:-len("_out")]
        if prefix not in self.kernels:
            kernel = dict(self.b.kernels)[prefix]
            self.kernels[prefix] = self.prog.kernel(
                kernel, leaf.nx, leaf.nu, leaf.ny, leaf.npar, leaf.name)
        return self.kernels[prefix]

    def check_leaves(self, F):
        for leaf in F.leaves:
            if leaf.foreign:
                raise ExportError(
                    f"block '{leaf.name}' is a control.NonlinearIOSystem of "
                    "Python functions, not a Kernel block "
                    "(flc_blocks.block): its equations cannot be read")

    # -- code of a flattened diagram ----------------------------------

    def flat(self, F, f, top=False):
        """``f_sig``, ``f_y``, ``f_dx`` of a flat (`flc_blocks.simulation.
        codegen` module notes); at the top, the pass split in ``f_siga``
        (what the measurements decide) and ``f_sigb`` (the rest)."""
        self.check_leaves(F)
        if top:
            for leaf in F.leaves:
                leaf.both = None
        plan, leaf_order = schedule(F)
        NL = F.nl
        xo, po, lo, io = (F.offsets(a) for a in ("nx", "npar", "ny", "nu"))
        R = self.real

        def expr(row):
            text = " + ".join(e for e in (
                linear_terms(row[:NL], lambda c: f"w[{c}]", c_float),
                linear_terms(row[NL:], lambda e: f"u[{e}]", c_float)) if e)
            return text or "0"

        def call(j, what, into):
            leaf = F.leaves[j]
            x, u = f"x + {xo[j]}", f"w + {NL + io[j]}"
            p = f"p + {po[j]}"
            if leaf.affine is not None:
                oB, oC, oD = leaf.affine
                aff = self.affine()
                if what == "out":
                    return (f"    {aff}(p + {po[j] + oC}, {leaf.ny}, "
                            f"{leaf.nx}, {x}, p + {po[j] + oD}, {leaf.nu}, "
                            f"{u}, w + {lo[j]});\n")
                return (f"    {aff}(p + {po[j]}, {leaf.nx}, {leaf.nx}, {x}, "
                        f"p + {po[j] + oB}, {leaf.nu}, {u}, "
                        f"{into} + {xo[j]});\n")
            dst = f"w + {lo[j]}" if what == "out" else f"{into} + {xo[j]}"
            if leaf.out in self.units:
                fn = leaf.out if what == "out" else leaf.upd
                return (f"    {fn}({x}, {u}, {p}, {dst}, st);\n"
                        "    if (*st) return;\n")
            names = self.kernel_of(leaf)
            fn = names[what]
            self.roots.append(fn)
            return (f"    {fn}(0, {x}, {u}, {p}, {dst}, st);\n"
                    "    if (*st) return;\n")

        def call_both(j):
            leaf = F.leaves[j]
            fn = self.kernel_of(leaf)["both"]
            self.roots.append(fn)
            return (f"    {fn}(0, x + {xo[j]}, w + {NL + io[j]}, "
                    f"p + {po[j]}, w + {lo[j]}, dx + {xo[j]}, st);\n"
                    "    if (*st) return;\n")

        def op_code(op):
            if op[0] == "in":
                return f"    w[{NL + op[1]}] = {expr(op[2])};\n"
            if op[0] == "both":
                return call_both(op[1])
            return call(op[1], "out", "w")

        def head(fname):
            return (f"static void {fname}({R} *x, {R} *u, {R} *p, {R} *w, "
                    f"{R} *dx, int *st)\n{{\n    (void)x; (void)u; (void)p; "
                    "(void)w; (void)dx; (void)st;\n")
        if top:
            fed = self.fed_signals(F, plan)
            parts = {False: [], True: []}
            for op in plan.signals:
                parts[fed(op)].append(op_code(op))
            for which, key in (("siga", False), ("sigb", True)):
                self.code.append(head(f"{f}_{which}")
                                 + "".join(parts[key]) + "}\n")
        else:
            self.code.append(head(f"{f}_sig")
                             + "".join(op_code(op) for op in plan.signals)
                             + "}\n")
        ys = "".join(f"    y[{k}] = {expr(row)};\n"
                     for k, row in enumerate(plan.outputs))
        self.code.append(f"static void {f}_y({R} *w, {R} *u, {R} *y)\n{{\n"
                         f"    (void)w; (void)u; (void)y;\n{ys}}}\n")
        dx = "".join(call(j, "upd", "dx") for j in plan.updates)
        self.code.append(f"static void {f}_dx({R} *x, {R} *p, {R} *w, "
                         f"{R} *dx, int *st)\n{{\n    (void)x; (void)p; "
                         f"(void)w; (void)dx; (void)st;\n{dx}}}\n")
        return plan

    def fed_signals(self, F, plan):
        """Which operations of the top pass depend on the fed inputs."""
        NL = F.nl
        lo, io = F.offsets("ny"), F.offsets("nu")
        fed_in = np.zeros(F.nin, dtype=bool)
        fed_in[self.fed] = True
        out_fed = np.zeros(NL, dtype=bool)
        in_fed = np.zeros(F.ni, dtype=bool)
        marks = {}
        for op in plan.signals:
            if op[0] == "in":
                row = op[2]
                v = bool(np.any(row[NL:][fed_in] != 0)
                         or np.any(out_fed[row[:NL] != 0]))
                in_fed[op[1]] = in_fed[op[1]] or v
            else:
                j = op[1]
                leaf = F.leaves[j]
                v = any(in_fed[io[j] + r] for r in leaf.deps)
                out_fed[lo[j]:lo[j + 1]] |= v
            marks[id(op)] = v
        self.out_fed = out_fed
        return lambda op: marks[id(op)]

    def unit_code(self, d, inner, h):
        """The output and the RK4 step of a block discretized on its own."""
        f = f"{d}_f"
        self.flat(inner, f)
        R, n, nw = self.real, inner.nx, max(1, inner.nl + inner.ni)
        lit = (lambda v: c_float(v, self.single))
        zero = f"    for (i = 0; i < {nw}; ++i) w[i] = 0;\n"
        self.code.append(
            f"static void {d}_out({R} *x, {R} *u, {R} *p, {R} *y, int *st)"
            f"\n{{\n    {R} w[{nw}];\n    {R} k[{max(1, n)}];\n    int i;\n"
            f"{zero}    {f}_sig(x, u, p, w, k, st);\n    if (*st) return;\n"
            f"    {f}_y(w, u, y);\n}}\n")
        if not n:
            return
        self.code.append(
            f"/* one RK4 step of h = {h!r} s, u held (flc_blocks.discretize)"
            f" */\nstatic void {d}_upd({R} *x, {R} *u, {R} *p, {R} *xn, "
            f"int *st)\n{{\n    {R} w[{nw}];\n    {R} k[{4 * n}];\n"
            f"    {R} xs[{n}];\n    {R} c;\n    int i, s;\n{zero}"
            f"    {f}_sig(x, u, p, w, k, st);\n    if (*st) return;\n"
            f"    {f}_dx(x, p, w, k, st);\n    if (*st) return;\n"
            f"    for (s = 1; s < 4; ++s) {{\n"
            f"        c = s == 3 ? {lit(h)} : {lit(h)} / 2;\n"
            f"        for (i = 0; i < {n}; ++i) xs[i] = x[i] + c * "
            f"k[(s - 1) * {n} + i];\n"
            f"        {f}_sig(xs, u, p, w, k + s * {n}, st);\n"
            f"        if (*st) return;\n"
            f"        {f}_dx(xs, p, w, k + s * {n}, st);\n"
            f"        if (*st) return;\n    }}\n"
            f"    for (i = 0; i < {n}; ++i)\n"
            f"        xn[i] = x[i] + {lit(h)} / 6 * (k[i] + 2 * k[{n} + i] "
            f"+ 2 * k[{2 * n} + i] + k[{3 * n} + i]);\n}}\n")

    def affine(self):
        name = f"{self.name}_affine"
        if not self.has_affine:
            R = self.real
            self.has_affine = True
            self.code.insert(0, (
                f"/* out = M x + N u, M (rows x n) and N (rows x m) row by "
                f"row (codegen.affine_into) */\nstatic void {name}({R} *M, "
                f"int rows, int n, {R} *x, {R} *N, int m, {R} *u, {R} *out)"
                f"\n{{\n    int i, j;\n    {R} acc;\n"
                f"    for (i = 0; i < rows; ++i) {{\n        acc = 0;\n"
                f"        for (j = 0; j < n; ++j) acc += M[i * n + j] * x[j];"
                f"\n        for (j = 0; j < m; ++j) acc += N[i * m + j] * "
                f"u[j];\n        out[i] = acc;\n    }}\n}}\n"))
        return name

    # -- parameters ---------------------------------------------------

    def parameters(self, F):
        """The flat parameter vector P: for each entry the design
        parameter's name (or None: a constant) and its value."""
        values = F.pack(dict(self.disc.params), {})
        names = []

        def walk(flat):
            for leaf in flat.leaves:
                if leaf.out in self.units:
                    walk(self.units[leaf.out][0])
                elif leaf.affine is not None:
                    names.extend([None] * leaf.npar)
                else:
                    kernel = dict(self.b.kernels)[leaf.out[:-4]]
                    names.extend(kernel.params)

        walk(F)
        if len(names) != len(values):
            raise ExportError("internal: parameter layout mismatch")
        params = {}
        for n, v in zip(names, values):
            if n is not None:
                if n in params and params[n] != v:
                    raise ExportError(f"parameter '{n}' takes two values in "
                                      f"the diagram ({params[n]}, {v})")
                params.setdefault(n, v)
        return names, values, params

    # -- the whole ----------------------------------------------------

    def generate(self):
        F = self.F
        if F.nin == 0:
            raise ExportError("the controller side has no inputs")
        # which inputs the outputs depend on (at the same instant)
        leaf_order = order(F)
        measured = sorted(reach(F, leaf_order, "deps"))
        self.fed = [k for k in range(F.nin) if k not in measured]
        self.measured = measured
        for d_out, (inner, h, d) in list(self.units.items()):
            self.unit_code(d, inner, h)
        plan = self.flat(F, self.name, top=True)
        for row in plan.outputs:
            if np.any(row[F.nl:][self.fed] != 0) or \
                    np.any(self.out_fed[row[:F.nl] != 0]):
                raise ExportError("an output of the controller depends on a"
                                  " fed input at the same instant")
        if self.prog.uses_time(self.roots):
            raise ExportError("a kernel reads the time t; the exported "
                              "controller is time-invariant (sampled by its "
                              "caller)")
        names, values, params = self.parameters(F)
        return self.files(F, names, values, params)

    def files(self, F, names, values, params):
        N, R, side = self.name, self.real, self.side
        NX, NP = F.nx, len(values)
        NM, NF, NY = len(self.measured), len(self.fed), F.Gout.shape[0]
        NW = max(1, F.nl + F.ni)
        inputs, outputs = self.disc.input_labels, self.disc.output_labels
        meas = [inputs[k] for k in self.measured]
        fed = [inputs[k] for k in self.fed]
        errors = self.prog.errors + ["a non-finite output or state"]
        lit = (lambda v: c_float(v, self.single))
        fields = list(params)
        x0 = _affine_start(side)
        up = N.upper()
        build = (f"cc -std=c99 -Wall -Wextra -Werror -pedantic -O2 -o "
                 f"{N}_main main.c {N}.c -lm")
        doc_states = "\n".join(f" *   x[{i}]  {s}" for i, s in
                               enumerate(self.disc.state_labels)) or \
            " *   (none)"
        header = [
            f"/* {N}.h: the controller side of '{side.name}' as C99, "
            f"exported by flc_blocks.",
            " *",
            f" * Sample rate {side.rate:.10g} Hz: each sample, {side.substeps}"
            f" RK4 step(s) of h = {side.h!r} s,",
            " * inputs held, per block (flc_blocks.discretize), as the "
            "sampled loop runs it.",
            f" * Precision: {self.precision} ({R}).  Needs only <math.h>; "
            "no globals, no heap.",
            " *",
            " * Build (harness): " + build,
            f" * Build (library): cc -std=c99 -O2 -c {N}.c",
            " *",
            " * States:", doc_states,
            f" * Measurements (meas[], {NM}): " + ", ".join(meas),
            f" * Fed back (fed[], {NF}): " + (", ".join(fed) or "none")
            + "  (step() takes each equal to u)",
            f" * Outputs (out[], {NY}): " + ", ".join(outputs),
            " * Error codes (int returned; 0 = ok):"]
        header += [f" *   {k + 1}  {_c_text(e)}" for k, e in
                   enumerate(errors)]
        header += [" */", f"#ifndef {up}_H", f"#define {up}_H", "",
                   f"typedef {R} {N}_real;", "",
                   f"#define {up}_NX {NX}", f"#define {up}_NMEAS {NM}",
                   f"#define {up}_NFED {NF}", f"#define {up}_NOUT {NY}",
                   f"#define {up}_ORDER {side.order}",
                   f"#define {up}_SUBSTEPS {side.substeps}",
                   f"#define {up}_H_STEP {side.h!r}",
                   f"#define {up}_ERR_NONFINITE {len(errors)}", ""]
        header += [f"#define {up}_OUT_{c_identifier(o).upper()} {k}"
                   for k, o in enumerate(outputs)] + [""]
        header += ["typedef struct {",
                   f"    {N}_real x[{max(1, NX)}];"
                   + ("  /* no states */" if not NX else ""),
                   f"}} {N}_state;", "", "typedef struct {"]
        header += [f"    {N}_real {c_identifier(k)};" for k in fields] or \
            [f"    {N}_real unused_;"]
        header += [f"}} {N}_params;", "",
                   f"void {N}_default_params({N}_params *p);",
                   f"int {N}_init({N}_state *s, const {N}_params *p, "
                   f"const {N}_real *x0);",
                   f"int {N}_output(const {N}_state *s, const {N}_params *p,"
                   f" const {N}_real *meas, {N}_real *out);",
                   f"int {N}_update({N}_state *s, const {N}_params *p, "
                   f"const {N}_real *meas, const {N}_real *fed);",
                   f"int {N}_step({N}_state *s, const {N}_params *p, "
                   f"const {N}_real *meas, {N}_real *u_out);",
                   f"const char *{N}_error_message(int code);", "",
                   "#endif", ""]
        # the source
        body = [f"/* {N}.c: generated by flc_blocks from the blocks' "
                "kernels; do not edit. */", "#include <math.h>",
                f'#include "{N}.h"', "", self.prog.source(self.roots)]
        body += self.code
        pack = [f"static void {N}_pack(const {N}_params *prm, {R} *P)",
                "{", "    (void)prm; (void)P;"]
        for i, (n, v) in enumerate(zip(names, values)):
            pack.append(f"    P[{i}] = prm->{c_identifier(n)};" if n is not None
                        else f"    P[{i}] = {lit(v)};")
        body += pack + ["}", ""]
        body += [f"void {N}_default_params({N}_params *p)", "{"]
        body += [f"    p->{c_identifier(k)} = {lit(v)};"
                 for k, v in params.items()] or ["    p->unused_ = 0;"]
        body += ["}", ""]
        M, c = x0
        init = [f"int {N}_init({N}_state *s, const {N}_params *p, "
                f"const {R} *x0)", "{", "    (void)p; (void)x0;"]
        for i in range(NX):
            terms = [lit(c[i])] if c[i] != 0 or not np.any(M[i]) else []
            terms += [f"{lit(M[i, j])} * x0[{j}]" for j in range(M.shape[1])
                      if M[i, j] != 0]
            init.append(f"    s->x[{i}] = {' + '.join(terms)};")
        if not NX:
            init.append("    s->x[0] = 0;")
        body += init + ["    return 0;", "}", ""]
        v_meas = "".join(f"    v[{k}] = meas[{i}];\n"
                         for i, k in enumerate(self.measured))
        v_fed = "".join(f"    v[{k}] = fed[{i}];\n"
                        for i, k in enumerate(self.fed))
        v_zero = "".join(f"    v[{k}] = 0;\n" for k in self.fed)
        v_u = "".join(f"    v[{k}] = out[0];\n" for k in self.fed)
        locals_ = (f"    {R} P[{max(1, NP)}];\n    {R} v[{F.nin}];\n"
                   f"    {R} w[{NW}];\n    {R} x[{max(1, NX)}];\n"
                   f"    {R} xn[{max(1, NX)}];\n    int i, j, st = 0;\n"
                   f"    {N}_pack(prm, P);\n"
                   f"    for (i = 0; i < {max(1, NX)}; ++i) {{ x[i] = "
                   f"s->x[i]; xn[i] = x[i]; }}\n"
                   f"    for (i = 0; i < {NW}; ++i) w[i] = 0;\n"
                   "    (void)j; (void)xn;\n")
        advance = (f"    for (j = 0; j < {side.substeps}; ++j) {{\n"
                   f"        if (j > 0) {{\n"
                   f"            {N}_siga(x, v, P, w, xn, &st);\n"
                   f"            if (st) return st;\n        }}\n"
                   f"        {N}_sigb(x, v, P, w, xn, &st);\n"
                   f"        if (st) return st;\n"
                   f"        {N}_dx(x, P, w, xn, &st);\n"
                   f"        if (st) return st;\n"
                   f"        for (i = 0; i < {NX}; ++i) x[i] = xn[i];\n"
                   f"    }}\n"
                   f"    for (i = 0; i < {NX}; ++i)\n"
                   f"        if (!isfinite(x[i])) return {up}_ERR_NONFINITE;"
                   f"\n    for (i = 0; i < {NX}; ++i) s->x[i] = x[i];\n")
        outs = (f"    {N}_y(w, v, out);\n"
                f"    for (i = 0; i < {NY}; ++i)\n"
                f"        if (!isfinite(out[i])) return {up}_ERR_NONFINITE;"
                "\n")
        body += [
            f"int {N}_output(const {N}_state *s, const {N}_params *prm, "
            f"const {R} *meas, {R} *out)\n{{\n{locals_}{v_meas}{v_zero}"
            f"    {N}_siga(x, v, P, w, xn, &st);\n    if (st) return st;\n"
            f"{outs}    return 0;\n}}\n",
            f"int {N}_update({N}_state *s, const {N}_params *prm, "
            f"const {R} *meas, const {R} *fed)\n{{\n{locals_}{v_meas}"
            f"{v_fed}    (void)fed;\n    {N}_siga(x, v, P, w, xn, &st);\n"
            f"    if (st) return st;\n{advance}    return 0;\n}}\n",
            f"int {N}_step({N}_state *s, const {N}_params *prm, "
            f"const {R} *meas, {R} *u_out)\n{{\n{locals_}"
            f"    {R} *out = u_out;\n{v_meas}{v_zero}"
            f"    {N}_siga(x, v, P, w, xn, &st);\n    if (st) return st;\n"
            f"{outs}{v_u}{advance}    return 0;\n}}\n"]
        cases = "".join(f"    case {k + 1}: return \"{_c_text(e)}\";\n"
                        for k, e in enumerate(errors))
        body.append(f"const char *{N}_error_message(int code)\n{{\n"
                    f"    switch (code) {{\n    case 0: return \"ok\";\n"
                    f"{cases}    default: return \"unknown error code\";\n"
                    "    }\n}\n")
        return Generated(
            N, "\n".join(header), "\n".join(body), _main(N, R, NM, NF, NY,
                                                         side.order),
            _binding(N, R, NX, NM, NF, NY, fields),
            list(self.disc.state_labels), params, meas, fed, list(outputs),
            errors, side.substeps, side.h, self.precision)


def _c_text(text):
    return text.replace("\\", "\\\\").replace('"', "'").replace("\n", " ") \
        .replace("*/", "* /")


def _affine_start(side):
    """The controller's initial state as M x0 + c of the plant's start x0,
    probed and checked at random points."""
    n = side.order
    c = np.asarray(side.initial_state(*np.zeros(n)), dtype=float)
    M = np.column_stack([np.asarray(side.initial_state(*np.eye(n)[j]),
                                    dtype=float) - c for j in range(n)]) \
        if c.size else np.zeros((0, n))
    rng = np.random.default_rng(1)
    for _ in range(3):
        x = rng.standard_normal(n)
        got = np.asarray(side.initial_state(*x), dtype=float)
        if not np.allclose(got, c + M @ x, rtol=1e-12, atol=1e-12):
            raise ExportError("the controller's initial state is not affine "
                              "in the plant's start; init() cannot place it")
    return M, c


def _main(N, R, NM, NF, NY, order):
    fmt = "%.17g" if R == "double" else "%.9g"
    return f"""/* main.c: runs {N} on measurements read as CSV from stdin.

   Each line: the {NM} measurements, comma separated (and optionally the
   {NF} fed signals after them); a line that does not parse (a header) is
   skipped.  Writes u, one line per sample ("-a": every output).  The
   state starts from {N}_init at the plant start given as arguments
   ({order} numbers), or else at the first line's first {order} values.
   Exits with the error code of the controller, its message on stderr. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "{N}.h"

static int parse(char *line, double *v, int most)
{{
    int n = 0;
    char *p = line, *end;
    while (n < most) {{
        v[n] = strtod(p, &end);
        if (end == p) break;
        ++n;
        while (*end == ' ' || *end == '\\t') ++end;
        if (*end != ',') break;
        p = end + 1;
    }}
    return n;
}}

int main(int argc, char **argv)
{{
    {N}_state s;
    {N}_params p;
    {N}_real meas[{max(1, NM)}], fed[{max(1, NF)}], out[{NY}], x0[{order}];
    double v[{NM + NF + 1}];
    char line[8192];
    int all = 0, started = 0, given = 0, i, n, code;
    for (i = 1; i < argc; ++i) {{
        if (strcmp(argv[i], "-a") == 0) all = 1;
        else if (given < {order}) x0[given++] = ({N}_real)atof(argv[i]);
    }}
    {N}_default_params(&p);
    if (given == {order}) {{ {N}_init(&s, &p, x0); started = 1; }}
    while (fgets(line, sizeof line, stdin)) {{
        n = parse(line, v, {NM + NF});
        if (n != {NM} && n != {NM + NF}) continue;
        for (i = 0; i < {NM}; ++i) meas[i] = ({N}_real)v[i];
        if (!started) {{
            for (i = 0; i < {order}; ++i) x0[i] = ({N}_real)v[i];
            {N}_init(&s, &p, x0);
            started = 1;
        }}
        if (n == {NM}) code = {N}_step(&s, &p, meas, out);
        else {{
            for (i = 0; i < {NF}; ++i) fed[i] = ({N}_real)v[{NM} + i];
            code = {N}_output(&s, &p, meas, out);
            if (!code) code = {N}_update(&s, &p, meas, fed);
        }}
        if (code) {{
            fprintf(stderr, "{N}: %s\\n", {N}_error_message(code));
            return code;
        }}
        for (i = 0; i < (all ? {NY} : 1); ++i)
            printf(i ? ",{fmt}" : "{fmt}", (double)out[i]);
        printf("\\n");
    }}
    return 0;
}}
"""


def _binding(N, R, NX, NM, NF, NY, fields):
    load = "".join(f"    q.{c_identifier(k)} = ({R})p[{i}];\n"
                   for i, k in enumerate(fields)) or "    q.unused_ = 0;\n"
    common = (f"    {N}_state s;\n    {N}_params q;\n"
              f"    {R} m[{max(1, NM)}], f[{max(1, NF)}], o[{NY}];\n"
              f"    int i, code;\n"
              f"    for (i = 0; i < {max(1, NX)}; ++i) s.x[i] = ({R})x[i];\n"
              f"    for (i = 0; i < {max(1, NM)}; ++i) m[i] = 0;\n"
              f"    for (i = 0; i < {max(1, NF)}; ++i) f[i] = 0;\n"
              f"    for (i = 0; i < {NM}; ++i) m[i] = ({R})meas[i];\n"
              f"    (void)f; (void)o;\n{load}")
    return f"""/* {N}_loop.c: {N}'s API on double arrays, for Python
   (flc_blocks.c_in_the_loop); not needed on the target. */
#include "{N}.h"

int {N}_loop_output(const double *x, const double *p, const double *meas,
                    double *out)
{{
{common}    code = {N}_output(&s, &q, m, o);
    for (i = 0; i < {NY}; ++i) out[i] = (double)o[i];
    return code;
}}

int {N}_loop_update(double *x, const double *p, const double *meas,
                    const double *fed)
{{
{common}    for (i = 0; i < {NF}; ++i) f[i] = ({R})fed[i];
    code = {N}_update(&s, &q, m, f);
    for (i = 0; i < {NX}; ++i) x[i] = (double)s.x[i];
    return code;
}}
"""


def generate(side, name, precision="double"):
    """The C files of a controller side (module notes).

    Parameters
    ----------
    side : ControllerSide
        The controller, its step and substeps.
    name : str
        The prefix of every C name (a C identifier is made of it).
    precision : {"double", "single"}
        The floating-point type.

    Returns
    -------
    Generated
    """
    return _Emitter(side, name, precision).generate()
