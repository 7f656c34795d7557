"""Where the discretized FLC-BNDO's warm run goes: the model's a(x), which
the plant block and the law block both take, every RK4 stage, and the
work of the diagram around it.

Run:  python benchmarks/model_calls.py [--rounds 7]
      PYTHONPATH=TREE python benchmarks/model_calls.py   # another commit's

Two measurements, in one process:

1. ``fb.simulate`` of ``sample(closed_loop("flc-bndo"), 1e-3)``, 60 s,
   fused and from tables, against hand-written numba RK4 loops of the
   same equations
   (plant (55), BNDO (7) with l2 = 0, law (12)) that evaluate a(x) once a
   stage, shared by the plant and the law as the JAX port
   (`bench_simulate.jax_flc_bndo`) does, or twice; the rows alternated,
   medians over rounds of each row's minimum, each row's ratio to
   ``fb.simulate``'s;
2. the calls in the LLVM IR of each compiled run (the fused program
   compiled in this process, in a temporary cache): of ``llvm.exp`` and
   ``llvm.cos`` (one of each a(x), times the RK4 stages the optimizer
   lays out; the hand loops' counts for once and twice a stage beside
   them), for the paper's a(x) and one carrying 10 extra exp/cos pairs,
   and of numba's reference counts ``NRT_incref`` (an atomic operation
   for an array numba allocated, a test and a jump for a stack array).
"""

import argparse
import math
import os
import re
import statistics
import tempfile
import time
import warnings

import numba
import numpy as np

import flc_blocks as fb

K1, K2, L1, H = 3.0, 5.0, 5.0, 1e-3
CONSTANTS = (1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 6e-3, 7e-3, 8e-3, 9e-3, 1e-2)


def hand_loop(twice):
    """60 s of FLC-BNDO by RK4 at 1 ms, d held over each step; ``twice``
    evaluates a(x) for the law apart from the plant's, at x1 + zero with
    ``zero`` a run-time 0.0, which the compiler cannot merge with x1."""
    @numba.njit
    def rates(x1, x2, p, di, zero, out):
        a = -x1 - x2 + 0.3 * math.cos(x1) + math.exp(x1)
        a_law = a
        if twice:
            z = x1 + zero
            a_law = -z - x2 + 0.3 * math.cos(z) + math.exp(z)
        dhat = p + L1 * x1
        u = -(a_law + K1 * x1 + K2 * (x2 + dhat))
        out[0] = x2 + di
        out[1] = a + u
        out[2] = -L1 * (dhat + x2)

    @numba.njit
    def run(x0, d, y, zero):
        x = x0.copy()
        s = np.empty((4, 3))
        for i in range(d.size):
            y[i] = x[0]
            rates(x[0], x[1], x[2], d[i], zero, s[0])
            for j, c in ((1, H / 2), (2, H / 2), (3, H)):
                rates(x[0] + c * s[j - 1, 0], x[1] + c * s[j - 1, 1],
                      x[2] + c * s[j - 1, 2], d[i], zero, s[j])
            for e in range(3):
                x[e] += H / 6 * (s[0, e] + 2 * s[1, e] + 2 * s[2, e]
                                 + s[3, e])
    return run


def heavy_a(x1, x2):
    """The paper's a(x) and 20 exp/cos pairs of weight 1e-9."""
    s = -x1 - x2 + 0.3 * math.cos(x1) + math.exp(x1)
    for c in CONSTANTS:
        s += 1e-9 * math.exp(c * x1) * math.cos(c * x2)
    return s


def calls(dispatcher):
    """(exp, cos, NRT_incref) calls in the LLVM IR of a function numba
    compiled in this process."""
    ir = dispatcher.inspect_llvm(dispatcher.signatures[0])
    return tuple(len(re.findall(pattern, ir)) for pattern in (
        r"call double @llvm\.exp\.f64", r"call double @llvm\.cos\.f64",
        r"call void @NRT_incref"))


def fused_run(sys):
    """The compiled ``run`` of the fused program that runs ``sys``."""
    from flc_blocks.simulation import programs
    return programs.program(sys, "fused").program._runs["fused"]


def table(rows, rounds, runs=10):
    """Each row's minimum over ``runs`` calls, median over alternated
    rounds."""
    for fn in rows.values():
        fn()                                    # compile or load
    best = {name: [] for name in rows}
    for _ in range(rounds):
        for name, fn in rows.items():
            times = []
            for _ in range(runs):
                start = time.perf_counter()
                fn()
                times.append(time.perf_counter() - start)
            best[name].append(min(times))
    return {name: statistics.median(v) for name, v in best.items()}


def show(result, base):
    for name, t in result.items():
        print(f"  {name:34s} {t * 1e3:8.2f} ms  {t / result[base]:5.2f} x")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args()
    # the fused programs compiled here, so that their LLVM IR is at hand
    os.environ["FLC_BLOCKS_CACHE"] = tempfile.mkdtemp()
    warnings.simplefilter("ignore", fb.FlcBlocksWarning)
    T = fb.paper_time(60.0, H)
    d = fb.paper_disturbance(T)
    loop = fb.sample(fb.closed_loop("flc-bndo"), H)
    x0 = fb.initial_state(loop, 1.0, 1.0)
    heavy = fb.sample(fb.closed_loop(
        "flc-bndo", fb.Model(a=heavy_a, b=lambda x1, x2: 1.0)), H)
    once, twice = hand_loop(False), hand_loop(True)
    X, y = np.array([1.0, 1.0, -5.0]), np.empty(T.size)
    print("1. FLC-BNDO, 60 s at 1 ms, warm")
    show(table({
        "fb.simulate (fused)": lambda: fb.simulate(loop, T, d, x0,
                                                   compile="fused"),
        "fb.simulate (tables)": lambda: fb.simulate(loop, T, d, x0,
                                                    compile="tables"),
        "numba by hand, a(x) once a stage": lambda: once(X, d, y, 0.0),
        "numba by hand, a(x) twice a stage": lambda: twice(X, d, y, 0.0)},
        args.rounds), "fb.simulate (fused)")
    print("2. calls in the compiled runs' LLVM IR (exp, cos, NRT_incref)")
    for name, sys in (("fb.simulate, paper's a(x)", loop),
                      ("fb.simulate, a(x) with 10 more pairs", heavy)):
        fb.simulate(sys, T[:10], d[:10], x0, compile="fused")
        print(f"  {name:38s}", calls(fused_run(sys)))
    for name, fn in (("numba by hand, a(x) once a stage", once),
                     ("numba by hand, a(x) twice a stage", twice)):
        print(f"  {name:38s}", calls(fn))

if __name__ == "__main__":
    main()
