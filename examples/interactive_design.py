"""Interactive design of FLC-SLDO
==============================

Drag k1, k2, l1, eta, alpha and watch the paper's scenario re-simulate.

The scenario of Section 4 (x(0) = [1, 1]; d = 0, a step 0.5 at 20 s, the
multi-sine from 40 s; 60 s at 1 ms) with FLC-SLDO (53) and, for reference,
FLC-BNDO (12).  Each slider move runs both 60 s loops again with
`flc_blocks.simulate`: the loops are compiled once (and cached on disk), and
new parameters are passed as python-control ``params``, so nothing is
recompiled while you drag.  ``ct.input_output_response`` would take minutes
per move.

Run:  python examples/interactive_design.py [--show]
Without --show it builds the figure, moves the k1 slider once
programmatically (one slider-driven re-simulation) and saves
interactive_design.png beside this file.
"""

import sys
from pathlib import Path

import matplotlib
if "--show" not in sys.argv:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.widgets import Slider

import flc_blocks as fb

DT = 1e-3
T = fb.paper_time(60.0, DT)
d = fb.paper_disturbance(T)
loops = {kind: fb.sample(fb.closed_loop(kind), DT)
         for kind in ("flc-bndo", "flc-sldo")}
X0 = {kind: fb.initial_state(loop, 1.0, 1.0) for kind, loop in loops.items()}

# (name, label, min, max, paper value): names as in loop.params; l1 is the
# observers' gain (the BNDO's, and the BNDO inside the SLDO)
SLIDERS = [("k1", "k1", 0.5, 10.0, 3.0), ("k2", "k2", 0.5, 10.0, 5.0),
           ("l1", "l1", 0.5, 20.0, 5.0), ("eta", "eta", 1.0, 20.0, 10.0),
           ("alpha", "alpha", 0.005, 0.5, 0.03)]


def run(params):
    """Both loops under the sliders' values, each given the ones it has
    (FLC-BNDO has no eta, alpha: a name a loop lacks is an error)."""
    params = params or {}
    return {kind: fb.simulate(loop, T, d, X0[kind],
                              params={k: v for k, v in params.items()
                                      if k in loop.params})
            for kind, loop in loops.items()}


fig, (ax_x1, ax_d) = plt.subplots(2, 1, sharex=True, figsize=(9, 8))
fig.subplots_adjust(bottom=0.36)
responses = run(None)
lines = {}
for kind, resp in responses.items():
    lines[kind, "x1"], = ax_x1.plot(T, resp.outputs["x1"], label=kind.upper())
    lines[kind, "dhat"], = ax_d.plot(T, resp.outputs["dhat"],
                                     label=f"dhat {kind.upper()}")
ax_d.plot(T, d, "k--", lw=0.8, label="d")
ax_x1.set_ylabel("x1")
ax_d.set_ylabel("disturbance estimate")
ax_d.set_xlabel("time [s]")
for ax in (ax_x1, ax_d):
    ax.grid(True)
    ax.legend(loc="upper right")
    for t in (20, 40):
        ax.axvline(t, color="0.7", lw=0.8)
title = fig.suptitle("")

sliders = {}
for row, (key, label, low, high, value) in enumerate(SLIDERS):
    ax = fig.add_axes([0.15, 0.27 - 0.05 * row, 0.7, 0.03])
    sliders[key] = Slider(ax, label, low, high, valinit=value)


def update(_):
    params = {key: s.val for key, s in sliders.items()}
    try:
        new = run(params)
    except FloatingPointError as err:       # e.g. a gain that destabilizes
        title.set_text(f"unstable: {err}"[:90])
        fig.canvas.draw_idle()
        return
    for kind, resp in new.items():
        lines[kind, "x1"].set_ydata(resp.outputs["x1"])
        lines[kind, "dhat"].set_ydata(resp.outputs["dhat"])
    for ax in (ax_x1, ax_d):
        ax.relim()
        ax.autoscale_view()
    title.set_text("FLC-SLDO vs FLC-BNDO: " + ", ".join(
        f"{k} = {v:.3g}" for k, v in params.items()))
    fig.canvas.draw_idle()


for s in sliders.values():
    s.on_changed(update)
update(None)

if "--show" in sys.argv:
    plt.show()
else:
    sliders["k1"].set_val(4.0)           # one slider-driven re-simulation
    # beside this script (sphinx-gallery runs it without __file__)
    out = Path(globals().get("__file__", sys.argv[0])).with_suffix(".png")
    fig.savefig(out, dpi=110)
    print(f"saved {out.name} beside the script")
