"""From design to deployment: FLC-SLDO as C, verified in the loop
================================================================

The design: FLC-SLDO (53) with its SLDO (16)-(34) on the paper's plant,
sampled at 1 kHz (``sample(closed_loop(...), 0.001, rate=1000)``: the observer
and the law each take one RK4 step per sample, the measurements held).

1. **Export.**  `flc_blocks.export.export_c` writes what runs on the
   target (the BNDO, the filter, the T2NFS learner, the law; not the plant)
   as C99: a header with a state struct, a parameter struct filled with the
   design's values, ``init``/``output``/``update``/``step``, and a
   ``main.c`` harness.  The C comes from the blocks' own kernels, the same
   functions the simulator compiles.
2. **Build and run the harness** on the measurements of a Python run: it
   writes the same u.
3. **In the loop.**  `flc_blocks.export.c_in_the_loop` compiles the C,
   loads it and puts it back in the simulated loop in place of the Python
   blocks; `fb.simulate` runs it (numba calls the C directly).  In double
   precision x1 equals the Python loop's; in single precision it differs
   by float's rounding.

The figure: x1 of the Python loop and of the C in the loop, and their
differences in double and single precision.

Run:  python examples/export_c.py [--show]
Saves export_c.png beside this file, and the C files in a temporary folder.
"""

import subprocess
import sys
import tempfile
from pathlib import Path

import matplotlib
if "--show" not in sys.argv:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import flc_blocks as fb
from flc_blocks.export import CompilerNotFound, c_in_the_loop, export_c
from flc_blocks.export.build import compile_program

# the design, sampled at 1 kHz, and its Python run
loop = fb.sample(fb.closed_loop("flc-sldo"), 0.001, rate=1000)
T = fb.paper_time()
d = fb.paper_disturbance(T)
python = fb.simulate(loop, T, d, fb.initial_state(loop, 1.0, 1.0))

# 1. export
folder = Path(tempfile.mkdtemp(prefix="flc_sldo_c_"))
generated = export_c(loop, folder, rate=1000)
print(f"wrote {', '.join(p.name for p in generated.files.values())} "
      f"in {folder}")
print(f"{len(generated.state_labels)} states, parameters "
      f"{list(generated.params)}")
print(f"measurements {generated.measured}, fed back {generated.fed}")

try:
    # 2. build the harness with the header's line and replay the
    # measurements of the Python run (x1, x2 at each sample)
    exe = compile_program([generated.files["main"],
                           generated.files["source"]], folder / "main")
    x = python.outputs[[loop.output_labels.index(s)
                        for s in generated.measured]]
    csv = "\n".join(",".join(f"{v:.17g}" for v in row) for row in x.T)
    done = subprocess.run([str(exe)], input=csv + "\n", capture_output=True,
                          text=True, check=True)
    u_c = np.array(done.stdout.split(), dtype=float)
    u = python.outputs[loop.output_labels.index("u")]
    print(f"harness: max |u_C - u_Python| = {np.max(np.abs(u_c - u)):.3g} "
          f"(peak |u| = {np.max(np.abs(u)):.3g})")

    # 3. the C in the loop, double and single precision
    runs = {}
    for precision in ("double", "single"):
        cloop = c_in_the_loop(loop, rate=1000, precision=precision)
        runs[precision] = fb.simulate(cloop, T, d,
                                      fb.initial_state(cloop, 1.0, 1.0))
except CompilerNotFound as err:
    print(err)
    sys.exit(0)

x1 = python.outputs[0]
fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
top.plot(T, x1, label="Python (sampled loop)")
top.plot(T, runs["double"].outputs[0], "--", label="C in the loop")
top.set_ylabel("x1")
top.legend()
for precision, r in runs.items():
    diff = np.abs(r.outputs[0] - x1)
    print(f"{precision}: max |x1_C - x1_Python| = {np.max(diff):.3g}")
    bottom.semilogy(T, np.maximum(diff, 1e-18), label=precision)
bottom.set_ylabel("|x1 C - x1 Python|")
bottom.set_xlabel("t [s]")
bottom.legend()
bottom.set_title("0 in double precision (plotted at 1e-18)", fontsize=9)
fig.tight_layout()
out = Path(globals().get("__file__", sys.argv[0])).with_suffix(".png")
fig.savefig(out, dpi=120)
if "--show" in sys.argv:
    plt.show()
