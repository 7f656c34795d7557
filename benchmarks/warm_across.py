"""Warm `flc_blocks.simulate` across source trees (commits), processes
alternated, so that a speed change can be told from the machine's load.

Run:  python benchmarks/warm_across.py A=/path/to/tree B=/path/to/other \
          [--loop flc-bndo] [--rounds 5] [--runs 30] [--jax]

Each ``NAME=TREE`` is a checkout of the project (a ``git worktree`` of a
commit); each round runs one child process per tree, in turn, with
``PYTHONPATH=TREE`` and a disk cache of its own (``flc-warm-NAME`` in
the temporary folder, filled by the round before, so only the first round
compiles).  A child
builds ``closed_loop(LOOP)`` discretized at 1 ms (or, with
``--continuous``, continuous on the 1 ms grid), runs the paper's 60 s
once (compile or load) and then ``--runs`` times; it reports the median
of its runs.  ``--jax`` adds a child running the JAX ``lax.scan`` RK4 port
of FLC-BNDO (`bench_simulate.jax_flc_bndo`) the same way.  Printed: per
tree, the median over rounds of the children's medians, the range, and
the ratio to the first tree; the load average before and after.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent

CHILD = r"""
import json, sys, time, warnings
import numpy as np
warnings.simplefilter("ignore")
import flc_blocks as fb
kind, runs, how = sys.argv[1], int(sys.argv[2]), sys.argv[4]
T = fb.paper_time(60.0, 1e-3)
d = fb.paper_disturbance(T)
if how == "continuous":
    loop = fb.closed_loop(kind)
elif hasattr(fb, "sample"):
    loop = fb.sample(fb.closed_loop(kind), 1e-3)
else:                               # a tree before 0.2 (8154b54, b016caf)
    loop = fb.closed_loop(kind, dt=1e-3)
x0 = fb.initial_state(loop, 1.0, 1.0)
first = time.perf_counter()
fb.simulate(loop, T, d, x0, compile="fused")
first = time.perf_counter() - first
times = []
for _ in range(runs):
    start = time.perf_counter()
    fb.simulate(loop, T, d, x0, compile="fused")
    times.append(time.perf_counter() - start)
print(json.dumps({"first": first, "median": float(np.median(times)),
                  "min": min(times)}))
"""

JAX = r"""
import json, sys, time
import numpy as np
sys.path.insert(0, sys.argv[3])
from bench_simulate import jax_flc_bndo, DT
import flc_blocks as fb
runs = int(sys.argv[2])
T = fb.paper_time(60.0, DT)
d = fb.paper_disturbance(T)
P = {"k1": 3.0, "k2": 5.0, "l1": 5.0}
run = jax_flc_bndo(P)
x0 = np.array([1.0, 1.0, -5.0])
first = time.perf_counter()
run(x0, d)
first = time.perf_counter() - first
times = []
for _ in range(runs):
    start = time.perf_counter()
    run(x0, d)
    times.append(time.perf_counter() - start)
print(json.dumps({"first": first, "median": float(np.median(times)),
                  "min": min(times)}))
"""


def child(name, tree, loop, runs, how, code=CHILD):
    cache = Path(tempfile.gettempdir()) / f"flc-warm-{name}"
    env = dict(os.environ, PYTHONPATH=str(tree), FLC_BLOCKS_CACHE=str(cache))
    out = subprocess.run([sys.executable, "-c", code, loop, str(runs),
                          str(HERE), how], env=env, capture_output=True,
                         text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trees", nargs="+", help="NAME=TREE")
    parser.add_argument("--loop", default="flc-bndo")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--jax", action="store_true")
    parser.add_argument("--continuous", action="store_true",
                        help="the continuous loop on the 1 ms grid (RK4 "
                        "steps of the grid) instead of the discretized one")
    args = parser.parse_args()
    trees = dict(t.split("=", 1) for t in args.trees)
    names = list(trees) + (["jax"] if args.jax else [])
    print("load before:", os.getloadavg())
    medians = {name: [] for name in names}
    for r in range(args.rounds):
        for name in names:
            if name == "jax":
                got = child(name, next(iter(trees.values())), args.loop,
                            args.runs, "", JAX)
            else:
                got = child(name, trees[name], args.loop, args.runs,
                            "continuous" if args.continuous else "sampled")
            medians[name].append(got["median"])
            print(f"round {r} {name}: median {got['median'] * 1e3:.2f} ms "
                  f"(min {got['min'] * 1e3:.2f}, first "
                  f"{got['first']:.2f} s)", flush=True)
    base = statistics.median(medians[names[0]])
    for name in names:
        m = statistics.median(medians[name])
        print(f"{name}: {m * 1e3:.2f} ms (rounds {min(medians[name]) * 1e3:.2f}"
              f"-{max(medians[name]) * 1e3:.2f}), {m / base:.3f} x "
              f"{names[0]}")
    print("load after:", os.getloadavg())


if __name__ == "__main__":
    main()
