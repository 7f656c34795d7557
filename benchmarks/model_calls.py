"""Where the discretized FLC-BNDO's warm run goes: the model's a(x), which
the plant block and the law block each evaluate, every RK4 stage.

Run:  python benchmarks/model_calls.py [--rounds 7]

Two measurements, each in one process with its rows alternated (medians
over rounds of each row's minimum):

1. ``fb.simulate`` of ``sample(closed_loop("flc-bndo"), 1e-3)``, 60 s,
   fused, against hand-written numba RK4 loops of the same equations
   (plant (55), BNDO (7) with l2 = 0, law (12)) that evaluate a(x) once a
   stage, shared by the plant and the law as the JAX port
   (`bench_simulate.jax_flc_bndo`) does, or twice, as the diagram does;
2. the same loop on a model whose a(x) carries 20 extra exp/cos pairs,
   against a bare numba loop of 40 and 80 such pairs a step: the run's
   extra time matches 80 pairs a step (20 x 4 stages x 2 evaluations),
   so the compiled program evaluates a(x) twice a stage.

Printed: each row's time and its ratio to ``fb.simulate``'s.
"""

import argparse
import math
import statistics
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


@numba.njit
def pairs(n, m):
    """``m`` exp/cos pairs a step over ``n`` steps."""
    s, x = 0.0, 0.3
    for _ in range(n):
        for _ in range(m):
            x = x * 0.999999 + 1e-7
            s += 1e-9 * math.exp(1e-3 * x) * math.cos(2e-3 * x)
    return s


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
        "numba by hand, a(x) once a stage": lambda: once(X, d, y, 0.0),
        "numba by hand, a(x) twice a stage": lambda: twice(X, d, y, 0.0)},
        args.rounds), "fb.simulate (fused)")
    print("2. a(x) with 20 extra exp/cos pairs")
    show(table({
        "fb.simulate, paper's a(x)": lambda: fb.simulate(
            loop, T, d, x0, compile="fused"),
        "fb.simulate, heavy a(x)": lambda: fb.simulate(
            heavy, T, d, x0, compile="fused"),
        "40 pairs a step (bare loop)": lambda: pairs(T.size, 40),
        "80 pairs a step (bare loop)": lambda: pairs(T.size, 80)},
        args.rounds), "fb.simulate, paper's a(x)")


if __name__ == "__main__":
    main()
