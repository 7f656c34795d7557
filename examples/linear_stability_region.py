"""For which gains is FLC-I stable? Routh-Hurwitz on the linearized loop
=====================================================================

FLC-I's closed loop, (5) with its typo corrected (docs/deviations.md, 'The
FLC-I closed loop'), has the
characteristic polynomial s^3 + k2 s^2 + k1 s + ki.  Its Routh array has the
first column 1, k2, (k1 k2 - ki)/k2, ki, so the loop is stable iff
k1, k2, ki > 0 and k1 k2 > ki.  The paper's k1 = 3, k2 = 5, ki = 3 is well
inside.  FLC and FLC-BNDO need only k1, k2 (and l1) > 0.

`fb.stability_region` linearizes the loop at each grid point (the gains are
changed through python-control's params, without rebuilding the loop) and
applies the Routh-Hurwitz test `fb.is_hurwitz` to det(sI - A).  The shaded
region is what the blocks give; the dashed curve is the analytic boundary
ki = k1 k2.  Change a gain and run linear_poles.py to see the poles move.

Run:  python examples/linear_stability_region.py [--show]
Saves linear_stability_region.png beside this file.
"""

import sys
from pathlib import Path

import matplotlib
if "--show" not in sys.argv:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import flc_blocks as fb

loop = fb.closed_loop("flc-i")
print("Routh array at the paper's gains, first column:",
      fb.routh_array(fb.closed_loop_equation(loop).den)[:, 0].round(4))

fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
planes = [("k1", np.linspace(0.05, 6.0, 40), "ki", np.linspace(0.1, 30, 40),
           {"k2": 5.0}, lambda k1: 5.0 * k1),
          ("k2", np.linspace(0.05, 6.0, 40), "ki", np.linspace(0.1, 30, 40),
           {"k1": 3.0}, lambda k2: 3.0 * k2)]
for ax, (xn, xs, yn, ys, fixed, boundary) in zip(axes, planes):
    stable = fb.stability_region(loop, (xn, xs), (yn, ys), params=fixed)
    ax.contourf(xs, ys, stable, levels=[-0.5, 0.5, 1.5],
                colors=["#f4c7c3", "#c8e6c9"])
    ax.plot(xs, boundary(xs), "k--", label="ki = k1 k2 (Routh-Hurwitz)")
    ax.plot(3.0 if xn == "k1" else 5.0, 3.0, "k*", ms=12,
            label="paper's gains")
    (name, value), = fixed.items()
    ax.set_title(f"FLC-I stable (green), {name} = {value:g}")
    ax.set_xlabel(xn)
    ax.set_ylabel(yn)
    ax.set_ylim(ys[0], ys[-1])
    ax.legend(loc="upper left")
    share = stable.mean()
    print(f"{xn}-{yn} plane at {name} = {value:g}: {100 * share:.0f} % of "
          f"the grid stable")
fig.tight_layout()
# beside this script (sphinx-gallery runs it without __file__)
out = Path(globals().get("__file__", sys.argv[0])).with_suffix(".png")
fig.savefig(out, dpi=120)
print(f"saved {out.name} beside the script")
if "--show" in sys.argv:
    plt.show()
