"""Your own block: an actuator lag the FLC-BNDO design does not know about
=======================================================================

The paper's controllers assume the plant receives u at once.  Here a
first-order actuator, ua' = (u - ua) / tau, sits between FLC-BNDO (12) and
the plant (1); the BNDO (7) is fed the commanded u, the only one the
controller knows.  The actuator is written as a kernel (its equations once,
writing into the arrays it is given), wrapped by `fb.block` as a
python-control system with named signals, and wired with `ct.interconnect`
like the toolbox's own blocks, so `fb.simulate` fuses and compiles it with
them and `fb.poles` linearizes it.  Its rule, tau > 0, is checked at build
and at run time (``params={"tau": -1}`` raises a ValueError naming tau).

The figure shows x1 over the paper's scenario for a few lags, and the
largest real part of the linearized loop's poles against tau for two gain
sets: with the paper's (k2 >= k1) any lag is tolerated, with k1 = 10,
k2 = 2 the loop loses stability at tau = k2 / (k1 - k2) = 0.25 s, as the
Routh-Hurwitz condition on the polynomial derived below says.

Run:  python examples/own_block.py [--show]
Saves own_block.png beside this file.
"""

import sys
from pathlib import Path

import matplotlib
if "--show" not in sys.argv:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import control as ct

import flc_blocks as fb


def make(jit):
    """The lag's equations, once: ua' = (u - ua) / tau, output ua.  A
    module-level function, not a closure, so that pickle can name it."""
    @jit
    def update(t, x, u, p, dx):
        dx[0] = (u[0] - x[0]) / p[0]

    @jit
    def output(t, x, u, p, y):
        y[0] = x[0]

    return update, output


def positive_tau(p):
    """The lag's rule, checked when the block is built and whenever
    python-control or fb.simulate run it with other params."""
    if not p["tau"] > 0:
        raise ValueError(f"tau: must be positive, got {p['tau']}")


def actuator(tau=0.02, *, name="actuator"):
    """First-order lag ua' = (u - ua) / tau; input ``u``, output ``ua``."""
    kernel = fb.Kernel(make, params={"tau": tau}, feedthrough=False,
                       validate=positive_tau)
    return fb.block(kernel, inputs=["u"], outputs=["ua"], states=["ua"],
                    name=name)


def lagged_loop(tau):
    """FLC-BNDO with the actuator between the controller and the plant."""
    model = fb.paper_model()
    return ct.interconnect(
        [fb.plant(model), fb.bndo(model), fb.flc_bndo(model),
         actuator(tau)],
        connections=[["bndo.x1", "plant.x1"], ["bndo.x2", "plant.x2"],
                     ["bndo.u", "flc_bndo.u"],
                     ["flc_bndo.x1", "plant.x1"], ["flc_bndo.x2", "plant.x2"],
                     ["flc_bndo.dhat", "bndo.dhat"],
                     ["actuator.u", "flc_bndo.u"],
                     ["plant.u", "actuator.ua"]],
        inplist=["plant.d"], inputs=["d"],
        outlist=["plant.x1", "actuator.ua"], outputs=["x1", "ua"],
        name="flc-bndo-lag")


T = fb.paper_time()
d = fb.paper_disturbance(T)
loop = lagged_loop(0.02)
X0 = fb.initial_state(loop, 1.0, 1.0)   # the plant at (1, 1), the lag at 0

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.8))
ideal = fb.closed_loop("flc-bndo")
x1 = fb.simulate(ideal, T, d, fb.initial_state(ideal, 1.0, 1.0)).outputs["x1"]
ax1.plot(T, x1, "k", lw=1, label="no lag")
print(f"no lag: peak |x1| after 5 s = {np.max(np.abs(x1[T >= 5])):.4f}")
for tau in (0.05, 0.1):
    # one loop, new parameters: the compiled program is reused
    x1 = fb.simulate(loop, T, d, X0, params={"tau": tau}).outputs["x1"]
    ax1.plot(T, x1, lw=1, label=f"tau = {tau:g} s")
    print(f"tau = {tau:g} s: peak |x1| after 5 s = "
          f"{np.max(np.abs(x1[T >= 5])):.4f}")
ax1.set(xlabel="t [s]", ylabel="x1", title="FLC-BNDO with an actuator lag")
ax1.legend()

# Linearized at its equilibrium, the BNDO (l2 = 0) decouples (pole -l1).
# With a(x) of (55) linearized at the origin (a_x1 = 0, a_x2 = -1), the plant
# gives ua = (s + 1) s x1 and the law u = -(k1 + (k2 - 1) s) x1, so the lag
# (tau s + 1) ua = u closes (tau s + 1)(s + 1) s + (k2 - 1) s + k1 = 0, i.e.
#     tau s^3 + (1 + tau) s^2 + k2 s + k1,
# Hurwitz iff (1 + tau) k2 > tau k1: any lag for k2 >= k1 (the paper's
# gains), tau < k2 / (k1 - k2) otherwise.
taus = np.linspace(0.01, 0.6, 60)
for k1, k2 in ((3.0, 5.0), (10.0, 2.0)):
    params = {"k1": k1, "k2": k2}
    growth = []
    for tau in taus:
        p = params | {"tau": tau}
        op = fb.operating_point(loop, params=p)
        growth.append(fb.poles(loop, op, params=p).real.max())
    label = f"k1 = {k1:g}, k2 = {k2:g}"
    if k2 < k1:
        label += f" (unstable beyond {k2 / (k1 - k2):g} s)"
        ax2.axvline(k2 / (k1 - k2), color="0.6", lw=0.8, ls="--")
    ax2.plot(taus, growth, label=label)
    crossed = np.flatnonzero(np.array(growth) > 0)
    print(f"{label}: max Re(pole) first > 0 at tau = "
          + (f"{taus[crossed[0]]:.2f} s" if crossed.size else "none"))
ax2.axhline(0.0, color="k", lw=0.8)
ax2.set(xlabel="tau [s]", ylabel="max Re(pole)",
        title="linearized at the equilibrium (d = 0)")
ax2.legend(fontsize=8)

fig.tight_layout()
# beside this script (sphinx-gallery runs it without __file__)
out = Path(globals().get("__file__", sys.argv[0])).with_suffix(".png")
fig.savefig(out, dpi=120)
if "--show" in sys.argv:
    plt.show()
