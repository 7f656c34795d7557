"""Why the SLDO's T2NFS learner is an integrator
=============================================

With the paper's rules, the learner integrates the sign of the sliding
surface.

The idea, in three steps (the derivation is in `flc_blocks.learners`):

1. Constant normalized firing.  Every rule (27)-(32) moves a membership
   function's centre and spread so that N = (xi - c)/sigma obeys
   (N^2)' = 2 alpha sgn(s), the same for every membership function.  So all
   the firing strengths w_ij = exp(-N1i^2 - N2j^2) shrink or grow by the
   same factor, and the normalized ones, w_ij / sum w, never change.  The
   learner's output tau_n = F M^T then moves only through its consequents:
   tau_n' = -alpha sgn(s) (type 1, or q held), whatever xi1, xi2 do.  A
   learner that ignores its inputs, `fb.learners.sign_integrator`, gives the
   same closed loop.
2. The sliding surface is the learner's own error.  With the BNDO's
   innovation xi1 = l1 e_d, xi2 = l1 e_d' and the SLDO's error dynamics
   (43), s = tau_c + xi2/l1 = l1 e_d + (1 + eta l1) e_d' = d' + tau_n.  The
   learner integrates -sgn(d' + tau_n): it drives tau_n towards -d'.
3. The rate bound.  tau_n changes by at most alpha per second, so it can
   follow -d' only where ``|d''| < alpha``: Theorem 2's alpha > d''* (0.375
   bounds the multi-sine's ``|d''|``).  At the paper's alpha = 0.03 it cannot,
   and the conventional law tau_c carries the estimate; at alpha = 1 the
   learner takes over.

Blocks are wired by name: ``fb.controller("flc-sldo", learner=learner)``
is the SLDO (16) with the given learner and FLC-SLDO (53), which
`fb.closed_loop` closes around the plant.

Run:  python examples/learner.py [--show]
Saves learner.png beside this file.
"""

import sys
from pathlib import Path

import matplotlib
if "--show" not in sys.argv:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import flc_blocks as fb
from flc_blocks.learners import sign_integrator

T = fb.paper_time()                       # the paper's scenario, 1 ms grid
d = fb.paper_disturbance(T)
d_rate = np.gradient(d, T)                # d', for step 2
late = T >= 45.0


def run(learner, alpha):
    loop = fb.closed_loop(fb.controller("flc-sldo", learner=learner))
    r = fb.simulate(loop, T, d, fb.initial_state(loop, 1.0, 1.0),
                    params={"alpha": alpha}, return_states=True)
    return loop, r


# 1. the paper's T2NFS (q held, so the rate is alpha) and its reduction
nf = fb.t2nfs(learn_q=False)                 # alpha 0.03, the paper's
loop, full = run(nf, 0.03)
_, reduced = run(sign_integrator(learn_q=False), 0.03)
states = full.states[[loop.state_labels.index(f"obs_t2nfs_{s}")
                      for s in nf.state_labels]]
r1, s1 = states[3:6], states[15:18]           # upper sets of input 1
r2, s2 = states[9:12], states[21:24]          # and of input 2
w = np.exp(-(r1 / s1)[:, None] ** 2 - (r2 / s2)[None, :] ** 2)  # (23)
w_norm = w / w.sum(axis=(0, 1))                                  # (25)
gap = np.max(np.abs(full.outputs["tau_n"] - reduced.outputs["tau_n"]))

# 2. the surface: s against d' + tau_n
y = full.outputs
resid = y["s"] - (d_rate + y["tau_n"])

# 3. the rate bound: alpha below and above d''* = 0.375
runs = {a: run(sign_integrator(learn_q=False, params={"alpha": a}), a)[1]
        for a in (0.03, 1.0)}

fig, ax = plt.subplots(4, 1, figsize=(8, 11))
for i, j in ((0, 1), (1, 1), (2, 0)):
    line, = ax[0].semilogy(T, w[i, j], lw=1, label=f"w[{i},{j}]")
    ax[0].semilogy(T, w_norm[i, j], "--", color=line.get_color(),
                   label=f"normalized w[{i},{j}]")
ax[0].set_ylabel("1. firing strengths")
ax[0].set_title("raw firing moves, normalized firing stays: tau_n ignores xi",
                fontsize=9)
ax[1].plot(T, y["tau_n"], label="T2NFS, paper's rules")
ax[1].plot(T, reduced.outputs["tau_n"], "--",
           label=f"sign integrator (max gap {gap:.1e})")
ax[1].set_ylabel("tau_n, alpha = 0.03")
ax[2].plot(T, y["s"], label="s")
ax[2].plot(T, d_rate + y["tau_n"], "--", label="d' + tau_n")
ax[2].set_xlim(41, 60)
ax[2].set_ylim(-0.45, 0.45)
ax[2].set_ylabel("2. s = d' + tau_n")
for a, r in runs.items():
    ax[3].plot(T, r.outputs["tau_n"], label=f"tau_n, alpha = {a:g}")
ax[3].plot(T, -d_rate, "k:", label="-d'")
ax[3].set_xlim(41, 60)
ax[3].set_ylim(-0.45, 0.45)
ax[3].set_ylabel("3. rate bound")
ax[3].set_title("tau_n follows -d' only where |d''| < alpha (d''* = 0.375)",
                fontsize=9)
for a in ax:
    a.grid(True, alpha=0.4)
    a.legend(loc="upper right", fontsize=7)
ax[3].set_xlabel("time [s]")
fig.tight_layout()
# beside this script (sphinx-gallery runs it without __file__)
out = Path(globals().get("__file__", sys.argv[0])).with_suffix(".png")
fig.savefig(out, dpi=100)
print(f"saved {out.name} beside the script")


def rms(v):
    return float(np.sqrt(np.mean(v ** 2)))


print(f"1. normalized firing: largest change over 60 s "
      f"{np.max(np.ptp(w_norm, axis=2)):.1e} (raw firing: "
      f"{np.max(np.ptp(w, axis=2)):.2f}); T2NFS vs sign integrator: "
      f"max |tau_n gap| {gap:.1e}")
print(f"2. 45-60 s: RMS (s - d' - tau_n) {rms(resid[late]):.1e} against "
      f"RMS s {rms(y['s'][late]):.3f}")
for a, r in runs.items():
    o = r.outputs
    print(f"3. alpha = {a:g}: max |tau_n| {np.max(np.abs(o['tau_n'][late])):.3f}"
          f" (max |d'| 0.3), RMS tau_c / RMS tau_n "
          f"{rms(o['tau_c'][late]):.3f} / {rms(o['tau_n'][late]):.3f}, "
          f"max |x1| {np.max(np.abs(o['x1'][late])):.4f}")
if "--show" in sys.argv:
    plt.show()
