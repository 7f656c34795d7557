"""How much of a disturbance reaches x1: the d -> x1 Bode magnitudes
=================================================================

`fb.disturbance_tf` linearizes each closed loop at the origin and returns its
d -> x1 transfer function.  The paper's remarks read off it:

- FLC, (3): G(s) = (s + k2)/(s^2 + k2 s + k1), DC gain k2/k1 = 5/3: a
  constant d leaves the error k2 d / k1 (Remark 1).
- FLC-I, (5) corrected: G(s) = s (s + k2)/(s^3 + k2 s^2 + k1 s + ki), a zero
  at s = 0: no steady error under a step (Remark 2).
- FLC-BNDO, (10) with (13): G(s) = s (s + l1 + k2)/((s + l1)(s^2 + k2 s + k1)),
  zero DC gain too, but it peaks near 1.5 rad/s at about 0.39: the
  multi-sine's 0.5 and 1.5 rad/s are attenuated, not rejected (Remark 4).
  FLC-I even amplifies them (its resonance near 0.8 rad/s).
- FLC-SLDO, (54) with the SLDO linearized at the learner's initial state:
  G(s) = (s + k2) s^2 Pf(s) / ((s^2 + k2 s + k1) Delta_o(s)) (derived in
  tests/test_analysis.py): a double zero at s = 0, and 0.0167 / 0.0126 at
  0.5 / 1.5 rad/s, 16 and 31 times below FLC-BNDO.  Its slowest pole, -0.098,
  nearly cancels against a zero of dhat/d (-0.0977): it does not limit the
  bandwidth.  This holds for small signals only: the smoothed sign (56) is
  linear for ``|s| << 0.05``, which d = 1e-6 (sin 0.5t + sin 1.5t) keeps
  (``|s| < 3.4e-6``); at d = 0.01 (...) ``|s|`` reaches 0.033 and the amplitude at
  0.5 rad/s is 24 % above the linear one; the paper's 0.15 is far outside.

The markers are simulated: the steady amplitude of x1 under
d = A (sin 0.5t + sin 1.5t), divided by A, A = 0.1 (FLC-SLDO: A = 1e-6,
150 s with the compiled simulator `flc_blocks.simulate`); they sit on the
curves.

Run:  python examples/linear_bode.py [--show]
Saves linear_bode.png beside this file.
"""

import sys
from pathlib import Path

import control as ct
import matplotlib
if "--show" not in sys.argv:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import flc_blocks as fb
from flc_blocks.simulate import simulate

KINDS = ("flc", "flc-i", "flc-bndo", "flc-sldo")
MULTISINE = (0.5, 1.5)                 # rad/s, the paper's multi-sine
#: amplitude, horizon [s] and start of the fitted window [s]: transients
#: (slowest pole FLC-I -0.26, FLC-SLDO -0.098) have died by then
RUN = {"flc-sldo": (1e-6, 150.0, 100.0)}
w = np.logspace(-2, 2, 400)

fig, ax = plt.subplots(figsize=(8, 5))
for kind in KINDS:
    loop = fb.closed_loop(kind)
    G = fb.disturbance_tf(loop)
    mag = np.abs(G(1j * w))
    line, = ax.loglog(w, mag, label=f"{kind.upper()}")
    # FLC-SLDO's equation has the order of its 41 states: not printed
    equation = "" if kind == "flc-sldo" else \
        f"{fb.closed_loop_equation(loop)}, "
    print(f"{kind.upper():9s} {equation} DC gain {float(ct.dcgain(G)):.3g}")

    A, t_end, t_fit = RUN.get(kind, (0.1, 60.0, 35.0))
    T = fb.paper_time(t_end, 0.01)
    d = A * sum(np.sin(wk * T) for wk in MULTISINE)
    x0 = fb.initial_state(loop, 0.0, 0.0)
    if kind == "flc-sldo":             # stiff (-99.4, -50): RK4 at 1 ms
        resp = simulate(loop, T, d, x0, substeps=10)
    else:
        resp = ct.input_output_response(loop, T, d, x0)
    late = T >= t_fit
    t, x1 = T[late], resp.outputs["x1"][late]
    M = np.column_stack([np.ones_like(t)] + [f(wk * t) for wk in MULTISINE
                                              for f in (np.sin, np.cos)])
    coef = np.linalg.lstsq(M, x1, rcond=None)[0]
    simulated = np.hypot(coef[1::2], coef[2::2]) / A
    ax.loglog(MULTISINE, simulated, "o", mfc="none", ms=9,
              color=line.get_color())
    for wk, s in zip(MULTISINE, simulated):
        print(f"    |G(j{wk})| = {abs(G(1j * wk)):.4f}, simulated {s:.4f}")

for wk in MULTISINE:
    ax.axvline(wk, color="0.7", lw=0.8)
ax.set_xlabel("frequency [rad/s]")
ax.set_ylabel("|x1 / d|")
ax.set_ylim(1e-5, 3)
ax.grid(True, which="both", alpha=0.4)
ax.legend(title="linearized (lines), simulated (o)")
ax.set_title("Disturbance to x1 of the linearized closed loops")
fig.tight_layout()
# beside this script (sphinx-gallery runs it without __file__)
out = Path(globals().get("__file__", sys.argv[0])).with_suffix(".png")
fig.savefig(out, dpi=120)
print(f"saved {out.name} beside the script")
if "--show" in sys.argv:
    plt.show()
