"""The paper's designs beside its cited peer, SMC-DO
=================================================

Sliding-mode control whose sliding surface contains the disturbance
estimate (Yang, Li & Yu 2013).

The idea: for the plant (1) the mismatched disturbance d enters x1' = x2 + d,
where u cannot cancel it.  SMC-DO (`fb.smc_do`) slides on
s = x2 + c x1 + dhat, so that on s = 0, x1' = -c x1 + (d - dhat): the
estimate cancels d where it enters, as FLC-BNDO (12) does with its
k2 (x2 + dhat).  Here the SMC-DO loop is wired by signal name from the
plant, the BNDO and the controller, and run beside FLC, FLC-I, FLC-BNDO and
FLC-SLDO on the paper's scenario (0 / step 0.5 / multi-sine), without noise
and with measurement noise of 20 and 40 dB (one seed each; the Monte Carlo
is `flc-blocks reproduce`, its peers.md).  The table: per segment, peak
``|x1|``, late max ``|x1|`` (45-60 s), peak ``|u|`` and the control effort, the integral of
u^2; under noise the plant's true x1, the regulation error.

Run:  python examples/peers.py [--show]
Saves peers.png beside this file.
"""

import math
import sys
from pathlib import Path

import control as ct
import matplotlib
if "--show" not in sys.argv:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import flc_blocks as fb
from flc_blocks.reproduce.peers import peer_metrics

model = fb.paper_model()
T = fb.paper_time()                      # 0..60 s at 1 ms
d = fb.paper_disturbance(T)
SEGMENTS, LATE = [(0, 20), (20, 40), (40, 60)], (45, 60)

# SMC-DO wired by name: the plant's states go to the observer and the
# controller, the observer's dhat into the sliding surface, u to both
smc_loop = ct.interconnect(
    [fb.plant(model), fb.bndo(model, name="obs"),
     fb.smc_do(model, name="ctrl",
               params={"c_s": 1.0, "k_s": 4.0, "phi_s": 0.1})],
    connections=[["plant.u", "ctrl.u"], ["obs.u", "ctrl.u"],
                 ["obs.x1", "plant.x1"], ["obs.x2", "plant.x2"],
                 ["ctrl.x1", "plant.x1"], ["ctrl.x2", "plant.x2"],
                 ["ctrl.dhat", "obs.dhat"]],
    inplist=["plant.d"], inputs=["d"],
    outlist=["plant.x1", "ctrl.u", "obs.dhat"], outputs=["x1", "u", "dhat"],
    name="smc-do")

KINDS = {"FLC": "flc", "FLC-I": "flc-i", "FLC-BNDO": "flc-bndo",
         "FLC-SLDO": "flc-sldo", "SMC-DO": "smc-do"}
loops = {label: fb.closed_loop(kind) for label, kind in KINDS.items()}
loops["SMC-DO"] = smc_loop
resp = {label: fb.simulate(loop, T, d, fb.initial_state(loop, 1.0, 1.0))
        for label, loop in loops.items()}


def noisy(kind, snr, seed=0):
    """The loop of ``kind`` under noise of ``snr`` dB on the measured x1, x2
    (sigma from the noise-free mean power of each, as the reproduction)."""
    loop = fb.closed_loop(kind, sensor=fb.measurement_noise(2))
    x0 = fb.initial_state(loop, 1.0, 1.0)
    clean = fb.simulate(loop, T, [d, 0.0, 0.0], x0).outputs
    z = np.random.default_rng(seed).standard_normal((2, T.size))
    sig = [math.sqrt(np.mean(clean[s] ** 2) / 10 ** (snr / 10))
           for s in ("x1", "x2")]
    return fb.simulate(loop, T, [d, sig[0] * z[0], sig[1] * z[1]], x0)


rows = []
for label, kind in KINDS.items():
    runs = [("none", resp[label])] + [(f"{snr:g} dB", noisy(kind, snr))
                                      for snr in (20.0, 40.0)]
    for noise, r in runs:
        for m in peer_metrics(T, r.outputs["x1"], r.outputs["u"],
                              SEGMENTS, LATE):
            rows.append((label, noise, m))

print(f"{'controller':<10} {'noise':<6} {'segment':<9} {'peak|x1|':>9} "
      f"{'late|x1|':>9} {'peak|u|':>9} {'int u^2':>10}")
for label, noise, m in rows:
    late = "" if m["late_max_abs_x1"] is None else \
        f"{m['late_max_abs_x1']:.4f}"
    print(f"{label:<10} {noise:<6} {m['segment']:<9} "
          f"{m['peak_abs_x1']:9.4f} {late:>9} {m['peak_abs_u']:9.3g} "
          f"{m['effort_u2']:10.4g}")

fig, ax = plt.subplots(2, 1, sharex=True, figsize=(8, 7))
for label, r in resp.items():
    ax[0].plot(T, r.outputs["x1"], label=label, lw=1)
    ax[1].plot(T, r.outputs["u"], label=label, lw=1)
ax[0].set_ylabel("(a) x1")
ax[1].set_ylabel("u")
ax[1].set_ylim(-10, 10)                  # FLC-SLDO's u peaks at 151 at 20 s
ax[1].set_xlabel("time [s]")
for a in ax:
    a.grid(True)
    for t in (20, 40):
        a.axvline(t, color="0.7", lw=0.8)
ax[0].legend(loc="upper right", fontsize=8)
fig.suptitle("The paper's designs and SMC-DO (Yang, Li & Yu 2013)")
fig.tight_layout()
# beside this script (sphinx-gallery runs it without __file__)
out = Path(globals().get("__file__", sys.argv[0])).with_suffix(".png")
fig.savefig(out, dpi=100)
print(f"saved {out.name} beside the script")
if "--show" in sys.argv:
    plt.show()
