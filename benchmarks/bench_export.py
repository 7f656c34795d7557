"""The exported controllers on this machine: cost per step, code size, and
single precision against double.

Run from the repository's root:

    python benchmarks/bench_export.py cost        # ns per step, sizes
    python benchmarks/bench_export.py precision [paper|motor]
    python benchmarks/bench_export.py options     # translator vs sympy

``cost``: each design exported at 1 kHz (the paper's loops), compiled with
``cc -std=c99 -O2`` into a harness that replays the measurements of the
design's own 60 s Python run (the paper's scenario) through ``NAME_step``,
1e6 steps in batches of 100 timed with ``clock_gettime``; the median batch
over 100 gives ns per step (the minimum too).  The ratio is against
FLC-BNDO, run in the same process: what the SLDO (the T2NFS and its
filter) costs against the BNDO alone.  Size: ``size`` of the object file
``NAME.o`` (text, data).

``precision``: c_in_the_loop in double and in single precision on the
paper's scenario (60 s, 1 kHz) and on the DC motor (FLC-BNDO and FLC-SLDO
with the scaled learner at 10 kHz and at 1 MHz, 1 us plant step, the whole
0.6 s load profile): the late max |x1| (paper: t >= 40 s; motor: t >= 0.45 s), the
peak |u|, and the learner's final tau_n and guard time.

``options``: what the two ways of one source of the equations give on the
toolbox's kernels: the translator (flc_blocks.export.translate) and a
symbolic trace (sympy symbols through the Python kernels, sympy's C code
printer), if sympy is installed: which kernels each handles, lines of C,
time to generate and to compile.
"""

import datetime
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import flc_blocks as fb
from flc_blocks import export
from flc_blocks.export.build import compiler

KINDS = ["flc", "flc-i", "flc-bndo", "flc-sldo", "flc-hodo", "smc-do",
         "flc-sldo-hodo", "smc-sldo"]

_BENCH = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "@.h"

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1e9 + t.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(void)
{
    int n = 0, cap = 1 << 17, i, k, b, batches = 10000, per = 100;
    double *m = malloc(sizeof(double) * cap * @U_NMEAS), *t, sink = 0;
    @_real meas[@U_NMEAS], out[@U_NOUT], x0[@U_ORDER];
    @_state s;
    @_params p;
    while (n < cap && scanf("%lf", &m[n * @U_NMEAS]) == 1) {
        for (i = 1; i < @U_NMEAS; ++i)
            if (scanf(",%lf", &m[n * @U_NMEAS + i]) != 1) return 2;
        ++n;
    }
    t = malloc(sizeof(double) * batches);
    @_default_params(&p);
    for (i = 0; i < @U_ORDER; ++i) x0[i] = (@_real)m[i];
    @_init(&s, &p, x0);
    for (k = 0, b = 0; b < batches; ++b) {
        double t0 = now();
        for (i = 0; i < per; ++i, ++k) {
            int j;
            if (k == n) { k = 0; @_init(&s, &p, x0); }
            for (j = 0; j < @U_NMEAS; ++j)
                meas[j] = (@_real)m[k * @U_NMEAS + j];
            if (@_step(&s, &p, meas, out)) return 3;
            sink += out[0];
        }
        t[b] = (now() - t0) / per;
    }
    qsort(t, batches, sizeof(double), cmp);
    printf("%.2f %.2f %g\n", t[batches / 2], t[0], sink);
    return 0;
}
"""


def _measurements(kind):
    loop = fb.sample(fb.closed_loop(kind), 0.001, rate=1000)
    T = fb.paper_time()
    r = fb.simulate(loop, T, fb.paper_disturbance(T),
                    fb.initial_state(loop, 1.0, 1.0))
    return loop, r


def cost():
    cc = compiler()
    rows = {}
    for kind in KINDS:
        loop, r = _measurements(kind)
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            g = export.export_c(loop, tmp, rate=1000)
            (tmp / "bench.c").write_text(_BENCH.replace("@U", g.name.upper())
                                      .replace("@", g.name))
            exe = tmp / "bench"
            subprocess.run(cc + ["-std=c99", "-O2", "-o", str(exe),
                                 str(tmp / "bench.c"),
                                 str(g.files["source"]), "-lm"], check=True)
            obj = tmp / f"{g.name}.o"
            subprocess.run(cc + ["-std=c99", "-O2", "-c", "-o", str(obj),
                                 str(g.files["source"])], check=True)
            text, data = subprocess.run(
                ["size", str(obj)], capture_output=True, text=True,
                check=True).stdout.splitlines()[1].split()[:2]
            x = r.outputs[[loop.output_labels.index(s)
                           for s in g.measured]]
            csv = "\n".join(",".join(f"{v:.17g}" for v in row)
                            for row in x.T) + "\n"
            out = subprocess.run([str(exe)], input=csv, capture_output=True,
                                 text=True, check=True).stdout.split()
            rows[kind] = (float(out[0]), float(out[1]), int(text), int(data),
                          len(g.state_labels), len(g.source.splitlines()))
        print(f"  {kind}: {rows[kind][0]:.1f} ns", file=sys.stderr)
    base = rows["flc-bndo"][0]
    print(_machine())
    print("| design | ns per step (median) | min | / FLC-BNDO | states | "
          "text [B] | data [B] | lines of C |")
    print("|---|---|---|---|---|---|---|---|")
    for kind, (med, low, text, data, nx, lines) in rows.items():
        print(f"| {kind} | {med:.1f} | {low:.1f} | {med / base:.2f} | {nx} "
              f"| {text} | {data} | {lines} |")


def _run(loop, T, U, x0, params=None):
    return fb.simulate(loop, T, U, fb.initial_state(loop, *x0),
                       params=params)


def precision(which="all"):
    from flc_blocks.reproduce.plants import design, motor_load, setups, \
        scales
    cases = []
    T = fb.paper_time()
    d = fb.paper_disturbance(T)
    for kind in KINDS if which in ("all", "paper") else ():
        loop = fb.sample(fb.closed_loop(kind), 0.001, rate=1000)
        cases.append((f"paper, {kind}", loop, 1000, T, d, (1.0, 1.0), None,
                      T >= 40.0))
    plant = fb.dc_motor()
    setup = setups()["dc_motor"]
    Tm = fb.paper_time(setup.t_end, 1e-6)
    signals = plant.inputs(motor_load(Tm), None)
    motor = [(kind, rate) for rate in (1e4, 1e6)
             for kind in ("flc-bndo", "flc-sldo")]
    for kind, rate in motor if which in ("all", "motor") else ():
        scaled = kind == "flc-sldo"
        ctrl = fb.controller(kind, plant, learner=fb.scaled_learner()
                             if scaled else None)
        loop = fb.sample(fb.closed_loop(ctrl), 1e-6, rate=rate)
        U = np.vstack([signals[n] for n in loop.input_labels])
        p = design(kind, plant, setup.bandwidth, scales(plant, setup),
                   learner="scaled" if scaled else "t2nfs")
        cases.append((f"DC motor {rate / 1e3:g} kHz, {kind}", loop, rate,
                      Tm, U, (0.0, 0.0, 0.0), p, Tm >= setup.late))
    print(_machine())
    print("| run | late max abs x1, double | single | peak abs u, double |"
          " single | learner tau_n at the end, double / single | guard "
          "time [s], double / single |")
    print("|---|---|---|---|---|---|---|")
    for label, loop, rate, T, U, x0, p, late in cases:
        res = {}
        for prec in ("double", "single"):
            cloop = export.c_in_the_loop(loop, rate=rate, precision=prec)
            r = _run(cloop, T, U, x0, p)
            lab = cloop.output_labels

            def sig(name, r=r, lab=lab):
                names = [s for s in lab if s == name or
                         s.startswith(name + "_")]
                return r.outputs[lab.index(names[0])] if names else None
            tau, guard = sig("tau_n"), sig("guard_time")
            res[prec] = (np.max(np.abs(sig("x1")[late])),
                         np.max(np.abs(sig("u"))),
                         None if tau is None else tau[-1],
                         None if guard is None else guard[-1])
        dd, ss = res["double"], res["single"]
        learner = "-" if dd[2] is None else f"{dd[2]:.6g} / {ss[2]:.6g}"
        guard = "-" if dd[3] is None else f"{dd[3]:.4g} / {ss[3]:.4g}"
        print(f"| {label} | {dd[0]:.6g} | {ss[0]:.6g} | {dd[1]:.6g} | "
              f"{ss[1]:.6g} | {learner} | {guard} |", flush=True)


def options():
    """Translator against a symbolic trace, on the toolbox's kernels."""
    from flc_blocks.export.build import compile_shared
    from flc_blocks.export.translate import CProgram
    from flc_blocks.realization import no_jit
    m = fb.paper_model()
    blocks = {"plant": fb.plant(m), "bndo": fb.bndo(m), "flc": fb.flc(m),
              "flc_i": fb.flc_i(m), "smc_do": fb.smc_do(m),
              "differentiator": fb.differentiator(), "t2nfs": fb.t2nfs(),
              "hodo": fb.hodo(m),
              "levant": fb.levant_differentiator(),
              "actuator": fb.actuator(2.0)}
    try:
        import sympy
    except ImportError:
        sympy = None
    print(_machine())
    print("| kernel | translator: lines of C | generate [ms] | compile [ms]"
          " | sympy trace |")
    print("|---|---|---|---|---|")
    for name, sys_ in blocks.items():
        k = sys_.kernel
        t0 = time.perf_counter()
        prog = CProgram("k")
        names = prog.kernel(k, sys_.nstates, sys_.ninputs, sys_.noutputs,
                            len(k.params), name)
        src = "#include <math.h>\n" + prog.source(
            [v for v in names.values() if v])
        t1 = time.perf_counter()
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "k.c"
            path.write_text(src + "\nint k_used(void) { return 0; }\n")
            t2 = time.perf_counter()
            compile_shared([path], tmp, flags=("-std=c99", "-O2"))
            t3 = time.perf_counter()
        trace = "not installed"
        if sympy is not None:
            trace = _sympy_trace(sympy, sys_, no_jit)
        print(f"| {name} | {len(src.splitlines())} | "
              f"{(t1 - t0) * 1e3:.1f} | {(t3 - t2) * 1e3:.0f} | {trace} |")


def _sympy_trace(sympy, sys_, no_jit):
    """Run the kernel's output on sympy symbols; the C code printer's
    lines, or why it fails."""
    update, output, _ = sys_.kernel.functions(no_jit)
    x = np.array(sympy.symbols(f"x0:{max(sys_.nstates, 1)}"))
    u = np.array(sympy.symbols(f"u0:{max(sys_.ninputs, 1)}"))
    p = np.array(sympy.symbols(f"p0:{max(len(sys_.kernel.params), 1)}"))
    y = np.empty(sys_.noutputs, dtype=object)
    t0 = time.perf_counter()
    try:
        with np.errstate(all="ignore"):
            output(0.0, x, u, p, y)
        code = "\n".join(sympy.ccode(e) for e in y)
    except Exception as err:                        # noqa: BLE001
        return f"fails: {type(err).__name__}: {str(err)[:60]}"
    return (f"{len(code.splitlines())} lines, "
            f"{(time.perf_counter() - t0) * 1e3:.0f} ms")


def _machine():
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()
    cc = subprocess.run(compiler() + ["--version"], capture_output=True,
                        text=True).stdout.splitlines()[0]
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (f"\n{datetime.date.today()}, commit {commit}, {cpu}, {cc}, "
            f"Python {platform.python_version()}\n")


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else "cost"
    {"cost": cost, "precision": precision, "options": options}[what](
        *sys.argv[2:3])
