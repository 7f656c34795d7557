"""The paper's scenario (Section 4) with the conventional controllers
==================================================================

FLC (2), FLC-I (4) and FLC-BNDO (12) on the plant (55) from x(0) = [1, 1]:
no disturbance for 0-20 s, a step d = 0.5 for 20-40 s, the multi-sine
d = 0.25 + 0.15 (sin 0.5t + sin 1.5t) for 40-60 s.  It shows Remarks 1-4:
FLC keeps an error k2 d / k1 under the step, FLC-I and FLC-BNDO remove it,
FLC-I's nominal response is slower, and no one rejects the multi-sine.

The loops run in python-control's own `ct.input_output_response`: the
blocks are ordinary python-control systems.  `fb.simulate(loop, T, d, X0)`
takes the same arguments and is far faster (sldo_scenario.py uses it).

Run:  python examples/paper_scenario.py [--show]
Saves paper_scenario.png beside this file.
"""

import sys
from pathlib import Path

import control as ct
import matplotlib
if "--show" not in sys.argv:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt

import flc_blocks as fb

T = fb.paper_time(60.0, 0.01)           # 10 ms output is plenty for a plot
d = fb.paper_disturbance(T)

fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 8))
for kind in ("flc", "flc-i", "flc-bndo"):
    loop = fb.closed_loop(kind)
    resp = ct.input_output_response(loop, T, d, fb.initial_state(loop, 1, 1))
    for ax, signal in zip(axes, ("x1", "x2", "u")):
        ax.plot(resp.time, resp.outputs[signal], label=kind.upper())
for ax, signal in zip(axes, ("x1", "x2", "u")):
    ax.set_ylabel(signal)
    ax.grid(True)
    for t in (20, 40):
        ax.axvline(t, color="0.7", lw=0.8)
axes[0].legend()
axes[-1].set_xlabel("time [s]")
fig.suptitle("Paper scenario: FLC, FLC-I, FLC-BNDO")
# beside this script (sphinx-gallery runs it without __file__)
out = Path(globals().get("__file__", sys.argv[0])).with_suffix(".png")
fig.savefig(out, dpi=120)
print(f"saved {out.name} beside the script")
if "--show" in sys.argv:
    plt.show()
