"""Closed-loop poles and equations of the paper's loops, from the blocks.

Section 2 of the paper derives each closed loop by hand: (3) for FLC, (5)
for FLC-I (with a typo, NOTES item 7), (10) with (13) for FLC-BNDO.  Here the
same equations come out of the blocks: each loop is linearized at its
equilibrium (`fb.operating_point`, `fb.linearize`) and its characteristic
polynomial and d -> x1 numerator are read off (`fb.closed_loop_equation`),
printed beside the paper's (`fb.paper_equation`).  The equilibria under a
constant d = 0.5 show Remark 1: only FLC keeps x1* = k2 d / k1.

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

KINDS = ("flc", "flc-i", "flc-bndo")
loops = {kind: fb.closed_loop(kind) for kind in KINDS}

for kind, loop in loops.items():
    print(f"{kind.upper()}")
    print(f"  paper:   {fb.paper_equation(kind)}")
    print(f"  blocks:  {fb.closed_loop_equation(loop)}")
    op = fb.operating_point(loop, d=0.5)
    states = ", ".join(f"{s} = {v:.4f}"
                       for s, v in zip(loop.state_labels, op.states))
    print(f"  equilibrium under d = 0.5:  {states}")
    print(f"  poles:   {np.round(fb.poles(loop), 4)}")

fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, 4.5))
for (kind, loop), marker in zip(loops.items(), "xo+"):
    p = fb.poles(loop)
    ax0.plot(p.real, p.imag, marker, ms=9, mfc="none", label=kind.upper())
ax0.set_title("poles at the paper's gains (k1 = 3, k2 = 5, ki = 3, l1 = 5)")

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
out = Path(__file__).with_suffix(".png")
fig.savefig(out, dpi=120)
print(f"saved {out}")
if "--show" in sys.argv:
    plt.show()
