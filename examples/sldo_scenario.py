"""The four controllers on the paper's scenario, and inside the SLDO
=================================================================

Figures (a), (d), (e), (f) of the paper: x1 for FLC (2), FLC-I (4),
FLC-BNDO (12) and FLC-SLDO (53); the true disturbance and the BNDO's and
SLDO's estimates; the SLDO's estimation signals tau_c (17) and tau_n (24);
the learner's weight q (34).  The loops are simulated with `fb.simulate`,
the same blocks fused and compiled, since the SLDO's fast inner loop makes
`ct.input_output_response` take minutes.

Run:  python examples/sldo_scenario.py [--show]
Saves sldo_scenario.png beside this file.
"""

import sys
from pathlib import Path

import matplotlib
if "--show" not in sys.argv:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt

import flc_blocks as fb

T = fb.paper_time()                      # 0..60 s at 1 ms, as the paper
d = fb.paper_disturbance(T)
resp = {}
for kind in fb.KINDS:
    loop = fb.closed_loop(kind)
    resp[kind] = fb.simulate(loop, T, d, fb.initial_state(loop, 1.0, 1.0))

fig, ax = plt.subplots(4, 1, sharex=True, figsize=(8, 10))
for kind, r in resp.items():
    ax[0].plot(T, r.outputs["x1"], label=kind.upper())
ax[0].set_ylabel("(a) x1")
ax[1].plot(T, d, "k", lw=2, label="d")
for kind in ("flc-bndo", "flc-sldo"):
    ax[1].plot(T, resp[kind].outputs["dhat"], label=f"dhat ({kind[4:].upper()})")
ax[1].set_ylabel("(d) disturbance")
sl = resp["flc-sldo"]
ax[2].plot(T, sl.outputs["tau_c"], label="tau_c")
ax[2].plot(T, sl.outputs["tau_n"], label="tau_n")
ax[2].set_ylim(-1, 1)                    # tau_c spikes at the switches
i = abs(sl.outputs["tau_c"]).argmax()
ax[2].text(0.01, 0.95, f"clipped: tau_c peaks at {sl.outputs['tau_c'][i]:.1f}"
           f" (t = {T[i]:.3f} s)", transform=ax[2].transAxes, va="top",
           fontsize=8)
ax[2].set_ylabel("(e) estimation signals")
ax[3].plot(T, sl.outputs["q"])
ax[3].set_ylabel("(f) q")
ax[3].set_xlabel("time [s]")
for a in ax:
    a.grid(True)
    for t in (20, 40):
        a.axvline(t, color="0.7", lw=0.8)
    if a.get_legend_handles_labels()[0]:
        a.legend(loc="upper right", fontsize=8)
fig.suptitle("Paper scenario: the four controllers and the SLDO")
fig.tight_layout()
# beside this script (sphinx-gallery runs it without __file__)
out = Path(globals().get("__file__", sys.argv[0])).with_suffix(".png")
fig.savefig(out, dpi=100)
print(f"saved {out.name} beside the script")
print(f"guards of the learner acted {sl.outputs['guard_time'][-1]:.1f} s "
      f"of {T[-1]:.0f} s")
if "--show" in sys.argv:
    plt.show()
