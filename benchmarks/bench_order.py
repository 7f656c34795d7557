"""Cost of `flc_blocks.simulate` against the plant's order n, as ratios
measured in this one process.

Run:  python benchmarks/bench_order.py            # n = 2, 3, 5; 60 s at 1 ms
      python benchmarks/bench_order.py --quick    # 10 s

The plant of order n (docs/nth_order.md) is the chain x_i' = x_{i+1} +
d_i, x_n' = a(x) + u with a(x) = -c x1 - x_n + 0.3 cos x1 + e^(-x1^2), its
disturbance d in channel 1 and c a model parameter (`flc_blocks.Model`
params).  Rows, per n:

- FLC-BNDO (a BNDO and the law (12), both of order n), and FLC-HODO (the
  higher-order observer of order n + 1 in the full law), the discrete loop
  (``dt=0.001``), its fused program (``compile="fused"``): min and median
  of 5 runs after a first, compiling one;
  time per step, and the ratio to n = 2's time and to n = 2's per state;
- the first run after a change of the plant's parameter c (a run-time
  ``params`` value, not a new function): its time against the warm runs',
  and whether the program was compiled again (``program_info``).

The paper's pair of states is n = 2; the work per step of the plant, the
law and the BNDO is linear in n, the higher-order observer's quadratic
(n + 1 estimates, each a row over n states).
"""

import argparse
import time

import numpy as np

import flc_blocks as fb


def a2(x1, x2, c):
    return -c * x1 - x2 + 0.3 * np.cos(x1) + np.exp(-x1 * x1)


def a3(x1, x2, x3, c):
    return -c * x1 - x3 + 0.3 * np.cos(x1) + np.exp(-x1 * x1)


def a5(x1, x2, x3, x4, x5, c):
    return -c * x1 - x5 + 0.3 * np.cos(x1) + np.exp(-x1 * x1)


def b2(x1, x2, c):
    return 1.0


def b3(x1, x2, x3, c):
    return 1.0


def b5(x1, x2, x3, x4, x5, c):
    return 1.0


MODELS = {2: (a2, b2), 3: (a3, b3), 5: (a5, b5)}


def model(n):
    """The chain of order n with the parameter c = 1."""
    a, b = MODELS[n]
    return fb.Model(a=a, b=b, n=n, params={"c": 1.0}, name=f"chain {n}")


def timed(fn, repeat=5):
    """(min, median) seconds over ``repeat`` calls."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times), float(np.median(times))


def row(kind, n, T, d):
    """Timings of one loop: (min, median, first-with-new-c seconds,
    compiled again?)."""
    loop = fb.sample(fb.closed_loop(kind, model(n)), 0.001)
    x0 = fb.initial_state(loop, 0.5)

    def run(params=None):
        return fb.simulate(loop, T, d, x0, params=params, compile="fused")

    first = run()                                  # compiles
    assert np.all(np.isfinite(first.outputs))
    low, med = timed(run)
    before = fb.program_info(loop)["fingerprint"]
    start = time.perf_counter()
    changed = run({"c": 2.0})
    again = time.perf_counter() - start
    assert not np.array_equal(changed.outputs, first.outputs)
    recompiled = fb.program_info(loop)["fingerprint"] != before
    return low, med, again, recompiled


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="10 s instead of 60 s")
    args = parser.parse_args()
    horizon = 10.0 if args.quick else 60.0
    T = np.arange(0, round(horizon / 1e-3) + 1) * 1e-3
    d = fb.paper_disturbance(T)
    steps = T.size - 1
    print(f"{horizon:g} s at 1 ms ({steps} steps), discrete loops "
          f"(dt=0.001), min / median of 5 runs")
    for kind in ("flc-bndo", "flc-hodo"):
        base = None
        print(f"\n{kind}")
        print(f"{'n':>3} {'min s':>8} {'median s':>9} {'us/step':>8} "
              f"{'x n=2':>6} {'x n=2 per state':>16} "
              f"{'new c: s':>9} {'compiled again':>15}")
        for n in (2, 3, 5):
            low, med, again, recompiled = row(kind, n, T, d)
            base = low if base is None else base
            print(f"{n:>3} {low:8.4f} {med:9.4f} {low / steps * 1e6:8.3f} "
                  f"{low / base:6.2f} {low / base * 2 / n:16.2f} "
                  f"{again:9.4f} {str(recompiled):>15}")


if __name__ == "__main__":
    main()
