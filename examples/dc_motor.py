"""A real plant of order 3: a DC-motor position servo under a load torque
=========================================================================

A load torque T_L enters the motor's velocity equation, the voltage its
current equation: the disturbance is mismatched, two integrators away from
the output.  `fb.plants.dc_motor` holds the Control Tutorials' motor
(J, b, K, R, L of a Carnegie Mellon lab motor) in the chain form
x1 = theta, x2 = omega, x3 = (K i - b omega) / J, where the torque shows up
twice: d2 = -T_L / J in the velocity channel and, through the viscous
friction, d3 = b T_L / J^2 in the third; the voltage enters the third.

The lesson: the n-th order designs on it, gains by pole placement,
(s + 250)^3 (FLC-I: (s + 250)^4), which meet the tutorial's settling
requirement of 40 ms (`flc_blocks.reproduce.plants.design`).  FLC drifts
by (k3 d2 + d3) / k1 under a constant torque (printed against that
formula); FLC-I, FLC-BNDO (a BNDO per disturbed channel) and FLC-HODO (the
higher-order observer's d2, d2', d3) hold the shaft at zero with the
holding voltage R T_L / K; every design's voltage against the assumed 12 V
supply.  FLC-SLDO and FLC-SLDO-HODO run one SLDO per channel (parameters
``eta_2``, ``alpha_3``, ...): with the paper's T2NFS learners they diverge
at the load step (the learners' inputs reach 1e5 and more, far outside
their membership functions on [-1, 1], and no value of alpha fixes that:
`flc_blocks.scaled_learner`), so they are shown with
``fb.scaled_learner()``, beyond the paper: the same T2NFS on its signals
divided by the motor's scales, so that it runs in the paper's units.

Run:  python examples/dc_motor.py [--show]
Saves dc_motor.png beside this file.
"""

import sys
from pathlib import Path

import matplotlib
if "--show" not in sys.argv:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import flc_blocks as fb
from flc_blocks.plants import dc_motor
from flc_blocks.reproduce.plants import design, kinds, motor_load

motor = dc_motor()
model = motor                        # a Model: n = 3, disturbances d2, d3
K, R = (motor.params[k] for k in ("K_m", "R_m"))
print(f"{motor.name}: channels of T_L {motor.disturbances}, "
      f"d_i = c_i T_L with c = {motor.channel_factors}")

T = fb.paper_time(0.6, 1e-5)
load = motor_load(T)                 # N m
signals = motor.inputs(load)         # by the loops' input names: d2, d3
step_end = np.searchsorted(T, 0.2) - 1

fig, ax = plt.subplots(3, 1, sharex=True, figsize=(9.5, 9))
ax[0].plot(T, load, "k")
scales = {i: abs(c) * 0.02 for i, c in motor.channel_factors.items()}  # d2, d3
print(f"{'design':24s} {'theta at 0.2 s [rad]':>21s} {'peak |V|':>9s}")
for kind in kinds(motor):           # flc, flc-i, flc-bndo, flc-sldo, ...
    params = design(kind, model, 250.0, scales)
    loop = fb.closed_loop(kind, model)      # designed on and planting it
    U = [signals[name] for name in loop.input_labels]
    x0 = fb.initial_state(loop, 0.0, 0.0, 0.0)
    label = kind.upper()
    try:
        r = fb.simulate(loop, T, U, x0, params=params)
    except FloatingPointError as err:          # the T2NFS, see above
        print(f"{label:24s} diverged: {str(err)[:60]}...")
        params = design(kind, model, 250.0, scales, learner="scaled")
        loop = fb.closed_loop(fb.controller(
            kind, model, learner=fb.scaled_learner()))
        label += ", scaled learner"
        r = fb.simulate(loop, T, U, x0, params=params)
    print(f"{label:24s} {r.outputs['x1'][step_end]:21.4g} "
          f"{np.abs(r.outputs['u']).max():9.4g}")
    style = {"lw": 2.2 if kind.startswith("flc-sldo") else 1.3,
             "ls": "--" if kind == "flc-sldo-hodo" else "-", "label": label}
    ax[1].semilogy(T, np.maximum(np.abs(r.outputs["x1"]), 1e-9), **style)
    ax[2].plot(T, r.outputs["u"], **style)
k = design("flc", model, 250.0, scales)
d2, d3 = (motor.channel_factors[i] * 0.02 for i in (2, 3))
print(f"FLC's offset under 0.02 N m, (k3 d2 + d3) / k1 = "
      f"{(k['k3'] * d2 + d3) / k['k1']:.4g} rad; holding voltage "
      f"R T_L / K = {R * 0.02 / K:.4g} V")

ax[0].set_ylabel("load torque T_L [N m]")
ax[1].set_ylabel("|shaft angle theta| [rad] (floor 1e-9)")
ax[2].set_ylabel("voltage V [V]")
for s in (1, -1):
    ax[2].axhline(s * motor.u_max, color="r", ls="--", lw=0.8)
ax[1].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
for a in ax:
    a.grid(True)
ax[-1].set_xlabel("time [s]")
fig.suptitle("DC motor under a load torque, noise-free (red: 12 V supply)")
fig.tight_layout()
# beside this script (sphinx-gallery runs it without __file__)
out = Path(globals().get("__file__", sys.argv[0])).with_suffix(".png")
fig.savefig(out, dpi=120)
print(f"saved {out.name} beside the script")
if "--show" in sys.argv:
    plt.show()
