"""A real plant: a supply vessel holding position against an ocean current
=========================================================================

The paper's form (1) is exactly the surge of a ship in a current: the
current V_c moves the ship over the ground (the kinematics, channel 1),
while the thrust acts on its velocity through the water (channel 2), so the
disturbance is mismatched.  `fb.plants.supply_vessel` holds the surge model
of a 76.2 m, 6000 t supply vessel identified at full scale (Fossen,
Sagatun and Sorensen, 1996), its map to the chain form, a thrust limit and
its sensors' noise, with their sources.

The lesson: the designs of the paper on this plant, gains by pole
placement at a DP bandwidth omega = 0.1 rad/s
(`flc_blocks.reproduce.plants.design`), under a current that steps, ramps
and varies slowly.  FLC drifts off station by k2 V_c / k1 (6 m at
0.3 m/s, printed against that formula); FLC-I and FLC-BNDO hold station;
FLC-SLDO's derivative of the estimate asks for a thrust spike at the
current's step, and with the sensors' noise its thrust saturates (see the
printed table and the study ``plants`` of `flc-blocks reproduce`).

Run:  python examples/supply_vessel.py [--show]
Saves supply_vessel.png beside this file.
"""

import sys
from pathlib import Path

import matplotlib
if "--show" not in sys.argv:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import flc_blocks as fb
from flc_blocks.plants import supply_vessel
from flc_blocks.reproduce.plants import design, vessel_current

vessel = supply_vessel()
model = vessel                       # a Model: a(x) = -(D11/M11) x2, b = 1/M11
print(f"{vessel.name}: M11 = {vessel.parameters['M11'][0]:.4g} kg, "
      f"D11 = {vessel.parameters['D11'][0]:.4g} kg/s, thrust limit "
      f"{vessel.u_max / 1e3:g} kN")

T = fb.paper_time(1800.0, 0.05)
current = vessel_current(T)          # m/s, the disturbance d = V_c
rng = np.random.default_rng(0)       # position and speed-log noise
noise = rng.standard_normal((2, T.size)) * np.array(vessel.noise)[:, None]

fig, ax = plt.subplots(3, 1, sharex=True, figsize=(9.5, 9))
ax[0].plot(T, current, "k")
print(f"{'design':10s} {'x1 at 600 s':>12s} {'peak |tau| [kN]':>16s} "
      f"{'over limit, noisy':>18s}")
for kind in ("flc", "flc-i", "flc-bndo", "flc-sldo"):
    params = design(kind, model, 0.1, 0.5)       # run-time parameters
    loop = fb.closed_loop(kind, model)      # designed on and planting it
    r = fb.simulate(loop, T, current, fb.initial_state(loop, 0.0, 0.0),
                    params=params)
    noisy = fb.closed_loop(kind, model, sensor=fb.measurement_noise(2))
    rn = fb.simulate(noisy, T, [current, noise[0], noise[1]],
                     fb.initial_state(noisy, 0.0, 0.0), params=params)
    over = np.mean(np.abs(rn.outputs["u"]) > vessel.u_max)
    x1_600 = r.outputs["x1"][np.searchsorted(T, 600.0) - 1]
    print(f"{kind:10s} {x1_600:12.4g} "
          f"{np.abs(r.outputs['u']).max() / 1e3:16.4g} {over:18.1%}")
    style = {"lw": 1.8 if kind == "flc-sldo" else 1.3, "label": kind.upper()}
    ax[1].semilogy(T, np.maximum(np.abs(r.outputs["x1"]), 1e-6), **style)
    ax[2].plot(T, r.outputs["u"] / 1e3, **style)
k = design("flc", model, 0.1, 0.5)
print(f"FLC's offset under 0.3 m/s, k2 d / k1 = {k['k2'] * 0.3 / k['k1']:g} m")

ax[0].set_ylabel("current V_c [m/s]")
ax[1].set_ylabel("|position x_N| [m] (floor 1e-6)")
ax[2].set_ylabel("thrust tau [kN]")
ax[2].set_yscale("symlog", linthresh=10.0)      # nothing clipped
for s in (1, -1):
    ax[2].axhline(s * vessel.u_max / 1e3, color="r", ls="--", lw=0.8)
ax[1].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
for a in ax:
    a.grid(True)
ax[-1].set_xlabel("time [s]")
fig.suptitle("Supply vessel in a current, noise-free (red: the thrust limit; "
             "the thrust axis linear\nwithin 10 kN, logarithmic beyond, so "
             "FLC-SLDO's peak is shown, not clipped)")
fig.tight_layout()
# beside this script (sphinx-gallery runs it without __file__)
out = Path(globals().get("__file__", sys.argv[0])).with_suffix(".png")
fig.savefig(out, dpi=120)
print(f"saved {out.name} beside the script")
if "--show" in sys.argv:
    plt.show()
