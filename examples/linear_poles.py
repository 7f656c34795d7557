"""Closed-loop poles and equations of the paper's loops, from the blocks
=====================================================================

Section 2 of the paper derives each closed loop by hand: (3) for FLC, (5)
for FLC-I (with a typo, docs/deviations.md, 'The FLC-I closed loop'), (10)
with (13) for FLC-BNDO.  Here the
same equations come out of the blocks: each loop is linearized at its
equilibrium (`fb.operating_point`, `fb.linearize`) and its characteristic
polynomial and d -> x1 numerator are read off (`fb.closed_loop_equation`),
printed beside the paper's (`fb.paper_equation`).  The equilibria under a
constant d = 0.5 show Remark 1: only FLC keeps x1* = k2 d / k1.

FLC-SLDO has no closed form in the paper ((54) leaves e_d to the SLDO).  Its
linearization at the learner's initial state (consequents 0, the q rule held
by its guard, so tau_n' = -(alpha/delta) s) has the poles of
(s^2 + k2 s + k1) Ph(s) ((1 + eta l1) s + l1) (T_n s^2 + s + g): the FLC's,
the higher-order observer's (s + 50)^3, the SLDO's error pole of (43) and
the learner's behind the observer's rate lag (derived in
tests/test_analysis.py), and a zero eigenvalue for each of the learner's
states but one: they reach nothing at that point.  The table at the end compares the observers: the slowest
observer pole and the d -> x1 gains at the multi-sine's 0.5 and 1.5 rad/s.

The figure shows the poles at the paper's gains, and how FLC-I's poles move
as the integral gain ki grows: they cross into the right half-plane at
ki = k1 k2 = 15 (Routh-Hurwitz, see linear_stability_region.py).

Run:  python examples/linear_poles.py [--show]
Saves linear_poles.png beside this file.
"""

import sys
from pathlib import Path

import matplotlib
if "--show" not in sys.argv:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import flc_blocks as fb

KINDS = ("flc", "flc-i", "flc-bndo", "flc-sldo")
ZERO = 1e-8                            # |pole| below: a zero eigenvalue
loops = {kind: fb.closed_loop(kind) for kind in KINDS}
held = fb.analysis.held_states(loops["flc-sldo"])

for kind, loop in loops.items():
    print(f"{kind.upper()}")
    if kind != "flc-sldo":
        print(f"  paper:   {fb.paper_equation(kind)}")
        print(f"  blocks:  {fb.closed_loop_equation(loop)}")
    op = fb.operating_point(loop, d=0.5)
    states = ", ".join(f"{s} = {v:.4f}"
                       for s, v in zip(loop.state_labels, op.states)
                       if s not in held)
    print(f"  equilibrium under d = 0.5:  {states}")
    p = fb.poles(loop)
    print(f"  poles:   {np.round(p[np.abs(p) > ZERO], 4)}"
          + (f" and {np.sum(np.abs(p) <= ZERO)} at 0 (of the {len(held)} "
             f"learner states)" if kind == "flc-sldo" else ""))

print("\nkind       slowest observer pole   |G(j0.5)|   |G(j1.5)|   (d -> x1)")
for kind, loop in loops.items():
    G = fb.disturbance_tf(loop)
    p = fb.poles(loop)
    slow = "-"                         # FLC, FLC-I: no observer
    if kind == "flc-bndo":             # (10): e_d' + l1 e_d = d'
        obs = next(s for s in loop.syslist if s.name == "obs")
        slow = f"{-obs.params['l1']:.4f}"
    elif kind == "flc-sldo":           # (43)'s -l1 / (1 + eta l1)
        slow = f"{np.max(p[np.abs(p) > ZERO].real):.4f}"
    print(f"{kind.upper():9s}  {slow:>21s}   {abs(G(0.5j)):9.4f}   "
          f"{abs(G(1.5j)):9.4f}")

fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, 4.5))
for (kind, loop), marker in zip(loops.items(), "xo+s"):
    p = fb.poles(loop)
    p = p[(np.abs(p) > ZERO) & (np.abs(p) < 20.0)]
    ax0.plot(p.real, p.imag, marker, ms=9, mfc="none", label=kind.upper())
ax0.set_title("poles at the paper's gains (k1 = 3, k2 = 5, ki = 3, l1 = 5)\n"
              "not shown: FLC-SLDO's -50 (x3), -99.4 and its 34 poles at 0",
              fontsize=10)

loop = loops["flc-i"]
kis = np.linspace(0.2, 30.0, 150)
track = np.array([fb.poles(loop, params={"ki": ki}) for ki in kis])
sc = None
for branch in track.T:
    sc = ax1.scatter(branch.real, branch.imag, c=kis, s=6, cmap="viridis")
fig.colorbar(sc, ax=ax1, label="ki")
ax1.set_title("FLC-I poles as ki grows (k1 k2 = 15)")
for ax in (ax0, ax1):
    ax.axvline(0.0, color="k", lw=0.8)
    ax.axhline(0.0, color="0.7", lw=0.8)
    ax.set_xlabel("Re s")
    ax.set_ylabel("Im s")
    ax.grid(True)
ax0.legend()
fig.tight_layout()
# beside this script (sphinx-gallery runs it without __file__)
out = Path(globals().get("__file__", sys.argv[0])).with_suffix(".png")
fig.savefig(out, dpi=120)
print(f"saved {out.name} beside the script")
if "--show" in sys.argv:
    plt.show()
