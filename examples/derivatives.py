"""Three derivative realizations for the SLDO, under noise
=======================================================

Three ways to give the SLDO its derivatives, and what noise does to each.

The SLDO's conventional law (17) needs the first and second derivative of
the inner BNDO's estimate, which the paper does not say how to obtain.  The
SLDO block takes the realization as a block, its ``front``:

* ``fb.sldo(model)``: the default, the paper's design, a linear
  second-order filter ``fb.differentiator()`` (wf = 50, zeta = 0.7) of
  dhat_BN.  dhat_BN carries the measured x1's noise times l1, and the
  filter differentiates it: the noise in the estimate grows with wf.
* ``fb.sldo(model, front=levant_differentiator(params={"L": L}))``:
  Levant's robust exact differentiator of the same signal (nonlinear
  gains, ``|e|^2/3``, ``|e|^1/2``, sign, in boundary layers for the 1 ms
  step).
* ``fb.sldo(model, front=fb.hodo(model, wo))``: beyond the paper, a
  higher-order disturbance observer (wo = 50 by default) estimates d, d'
  and d'' from (x1, x2, u) through the plant model; xi1, xi2 follow
  algebraically from its states, nothing is differentiated.  It replaces
  the BNDO and the differentiator both (the design "flc-sldo-hodo" of
  `fb.controller`).

Each loop runs the paper's scenario once without noise and then with white
noise on the measured x1, x2 at 20, 40 and 60 dB SNR (the noise of Table 1:
sigma_k = sqrt(P_k / 10^(SNR/10)), P_k the mean power of x_k without
noise; one seed, the same for all).  The figure shows the estimates at
20 dB during the multi-sine, and the MSE of dhat against SNR: the filter's
falls 100x per 20 dB from a high start, Levant's only about 10x, the
observer's is near its noise-free floor already at 40 dB.  The trade-off:
the observer's floor (its tracking of the multi-sine, set by wo) is higher
than the wf = 50 filter's; `flc_blocks.reproduce.derivatives` weighs
both.

Run:  python examples/derivatives.py [--show]
Saves derivatives.png beside this file.
"""

import sys
from pathlib import Path

import matplotlib
if "--show" not in sys.argv:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import flc_blocks as fb
from flc_blocks.derivatives import levant_differentiator

model = fb.paper_model()
# the observer alone, each realization wired by name inside fb.sldo
observers = {
    "filter wf = 50": fb.sldo(model),
    "Levant L = 30": fb.sldo(model, front=levant_differentiator(
        params={"L": 30.0})),
    "HODO wo = 20": fb.sldo(model, front=fb.hodo(model, 20.0)),
}
for label, obs in observers.items():
    print(f"{label:15s} blocks: {[s.name for s in obs.syslist]}")

# the same fronts in FLC-SLDO's design, with a sensor adding noise (inputs
# d, n1, n2)
fronts = {"filter wf = 50": fb.differentiator(),
          "Levant L = 30": levant_differentiator(params={"L": 30.0}),
          "HODO wo = 20": fb.hodo(model, 20.0)}
loops = {label: fb.closed_loop(fb.controller("flc-sldo", front=front),
                               sensor=fb.measurement_noise(2))
         for label, front in fronts.items()}

T = fb.paper_time()
d = fb.paper_disturbance(T)
z = np.random.default_rng(0).standard_normal((2, T.size))
SNR = (20.0, 40.0, 60.0)
mse, at20 = {}, {}
for label, loop in loops.items():
    x0 = fb.initial_state(loop, 1.0, 1.0)
    clean = fb.simulate(loop, T, [d, 0.0, 0.0], x0)
    power = [np.mean(clean.outputs[k] ** 2) for k in ("x1", "x2")]
    mse[label] = [np.mean((clean.outputs["dhat"] - d) ** 2)]
    for snr in SNR:
        sig = [np.sqrt(p / 10 ** (snr / 10)) for p in power]
        r = fb.simulate(loop, T, [d, sig[0] * z[0], sig[1] * z[1]], x0)
        mse[label].append(np.mean((r.outputs["dhat"] - d) ** 2))
        if snr == 20.0:
            at20[label] = r.outputs["dhat"]
    noisy = ", ".join(f"{s:g} dB {v:.2e}" for s, v in zip(SNR, mse[label][1:]))
    print(f"{label:15s} MSE of dhat: noise-free {mse[label][0]:.2e}, {noisy}")

fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
window = (T >= 40.0) & (T <= 50.0)
for label, y in at20.items():
    ax[0].plot(T[window], y[window], lw=0.8, alpha=0.8, label=label)
ax[0].plot(T[window], d[window], "k", lw=2, label="d")
ax[0].set_ylim(-0.5, 1.5)
ax[0].set(xlabel="time [s]", ylabel="dhat at 20 dB",
          title="estimates during the multi-sine, 20 dB")
for label, v in mse.items():
    ax[1].semilogy(SNR, v[1:], "o-", label=label)
    ax[1].axhline(v[0], ls=":", lw=0.8, color=ax[1].lines[-1].get_color())
ax[1].set(xlabel="SNR [dB]", ylabel="MSE of dhat",
          title="MSE against SNR (dotted: noise-free floor)")
for a in ax:
    a.grid(True, which="both", alpha=0.3)
    a.legend(fontsize=8)
fig.tight_layout()
# beside this script (sphinx-gallery runs it without __file__)
out = Path(globals().get("__file__", sys.argv[0])).with_suffix(".png")
fig.savefig(out, dpi=100)
print(f"saved {out.name} beside the script")
if "--show" in sys.argv:
    plt.show()
