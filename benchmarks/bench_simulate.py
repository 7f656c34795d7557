"""Speed of `flc_blocks.simulate` against a hand-fused loop and against
`control.input_output_response`, all measured in this one process.

Run:  python benchmarks/bench_simulate.py [--ct-seconds 2] [--skip-mc]

Rows:
- compile: building (or loading from the disk cache) the fused FLC-SLDO
  program, reported separately and excluded from the run times;
- one 60 s FLC-SLDO run at 1 ms (``closed_loop("flc-sldo", dt=0.001)``: RK4
  of the whole loop, d held over the step): the fused program, the same
  equations hand-fused below (the reference; written only here), and
  ``ct.input_output_response`` on the same interconnect, timed on a shorter
  horizon (``--ct-seconds``) and scaled by the number of steps (its cost per
  step is constant);
- the Table 1 Monte Carlo: 2 learner types x 3 SNR x 20 seeds, 60 s at 1 ms,
  with measurement noise n1, n2 of the given SNR, by `simulate_batch`
  (one thread per core: the compiled program releases the GIL), and ten of
  its runs in one thread against one thread per core.
"""

import argparse
import os
import time

import numpy as np
import numba
import control as ct

import flc_blocks as fb

DT = 1e-3
I = J = 3                       # membership functions (the paper: 3, 3)


# ------------------------------------------------- hand-fused reference

@numba.njit
def a_model(x1, x2):
    return -x1 - x2 + 0.3 * np.cos(x1) + np.exp(x1)


@numba.njit
def learner(x, xi1, xi2, s, alpha, delta, dx):
    """T2NFS (18)-(34) with the guards of flc_blocks.t2nfs, type 2, I = J
    = 3, learning q; writes the rates into dx, returns tau_n."""
    s_min, s_max, N_min, D_min = 1e-3, 10.0, 0.05, 1e-3
    sg = s / (abs(s) + delta)
    count = 0
    for k in range(2):
        for inp in range(2):
            xi = xi1 if inp == 0 else xi2
            base_r, base_s = (0, 12) if inp == 0 else (6, 18)
            for i in range(3):
                r, sig = x[base_r + 3 * k + i], x[base_s + 3 * k + i]
                dx[base_r + 3 * k + i] = -xi * alpha * sg
                if abs(r) < N_min * sig:
                    r = N_min * sig if r >= 0 else -N_min * sig
                    count += 1
                ds = -sig / r * (xi + sig * sig / r) * alpha * sg
                if (sig >= s_max and ds > 0) or (sig <= s_min and ds < 0):
                    ds = 0.0
                dx[base_s + 3 * k + i] = ds
    W = np.empty((2, 3, 3))
    for k in range(2):
        emin = np.inf
        for i in range(3):
            s1 = min(max(x[12 + 3 * k + i], s_min), s_max)
            for j in range(3):
                s2 = min(max(x[18 + 3 * k + j], s_min), s_max)
                e = (x[3 * k + i] / s1) ** 2 + (x[6 + 3 * k + j] / s2) ** 2
                W[k, i, j] = e
                emin = min(emin, e)
        total = 0.0
        for i in range(3):
            for j in range(3):
                W[k, i, j] = np.exp(-(W[k, i, j] - emin))
                total += W[k, i, j]
        W[k] /= total
    q = min(max(x[33], 0.0), 1.0)
    MM, tau_n, D = 0.0, 0.0, 0.0
    for i in range(3):
        for j in range(3):
            m = q * W[0, i, j] + (1.0 - q) * W[1, i, j]
            MM += m * m
            tau_n += x[24 + 3 * i + j] * m
            D += x[24 + 3 * i + j] * (W[0, i, j] - W[1, i, j])
    for i in range(3):
        for j in range(3):
            m = q * W[0, i, j] + (1.0 - q) * W[1, i, j]
            dx[24 + 3 * i + j] = -m / MM * alpha * sg
    dq = 0.0 if abs(D) < D_min else -alpha * sg / D
    if (q >= 1.0 and dq > 0) or (q <= 0.0 and dq < 0):
        dq = 0.0
    dx[33] = dq
    dx[34] = 1.0 if count > 0 else 0.0
    return tau_n


@numba.njit
def loop_rhs(x, d, k1, k2, l1, eta, wf, zeta, alpha, delta):
    """FLC-SLDO closed loop: plant (1), SLDO (16)-(34), FLC-SLDO (53)."""
    dx = np.empty(x.size)
    x1, x2, p, z, zd, dh = x[0], x[1], x[2], x[3], x[4], x[40]
    dhat_bn = p + l1 * x1
    xi1, xi2 = zd, wf * wf * (dhat_bn - z) - 2.0 * zeta * wf * zd
    tau_c = xi1 + eta * xi2
    s = tau_c + xi2 / l1
    tau_n = learner(x[5:40], xi1, xi2, s, alpha, delta, dx[5:40])
    tau = tau_c - tau_n
    ax = a_model(x1, x2)
    u = -(ax + k1 * x1 + k2 * (x2 + dh) + tau)
    dx[0] = x2 + d
    dx[1] = ax + u
    dx[2] = -l1 * dh - l1 * x2
    dx[3] = zd
    dx[4] = xi2
    dx[40] = tau
    return dx, u, dh


@numba.njit
def hand_run(T, d, x0, k1, k2, l1, eta, wf, zeta, alpha, delta):
    """RK4 of the whole loop per sample, d held: outputs x1, x2, u, dhat."""
    x = x0.copy()
    Y = np.empty((T.size, 4))
    h = T[1] - T[0]
    for n in range(T.size):
        k_1, u, dh = loop_rhs(x, d[n], k1, k2, l1, eta, wf, zeta, alpha,
                              delta)
        Y[n, 0], Y[n, 1], Y[n, 2], Y[n, 3] = x[0], x[1], u, dh
        k_2 = loop_rhs(x + h / 2 * k_1, d[n], k1, k2, l1, eta, wf, zeta,
                       alpha, delta)[0]
        k_3 = loop_rhs(x + h / 2 * k_2, d[n], k1, k2, l1, eta, wf, zeta,
                       alpha, delta)[0]
        k_4 = loop_rhs(x + h * k_3, d[n], k1, k2, l1, eta, wf, zeta, alpha,
                       delta)[0]
        x = x + h / 6 * (k_1 + 2 * k_2 + 2 * k_3 + k_4)
    return Y


# ------------------------------------------------------------ helpers

def best_of(fn, repeat=3):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return min(times), out


def noise_for(clean, snr_db, rng):
    """White noise per channel at the SNR against the channel's mean power
    (NOTES item 10)."""
    power = np.mean(clean ** 2, axis=1, keepdims=True)
    std = np.sqrt(power / 10 ** (snr_db / 10))
    return std * rng.standard_normal(clean.shape)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ct-seconds", type=float, default=2.0,
                        help="horizon of the ct.input_output_response run")
    parser.add_argument("--skip-mc", action="store_true",
                        help="skip the Table 1 Monte Carlo")
    args = parser.parse_args()

    T = fb.paper_time(60.0, DT)
    d = fb.paper_disturbance(T)
    loop = fb.closed_loop("flc-sldo", dt=DT)
    X0 = fb.initial_state(loop)
    P = loop.params
    rows = []

    info = fb.program_info(loop)
    rows.append(("compile FLC-SLDO program", info["seconds"],
                 f"{info['origin']}"))

    hand_args = (T, d, X0, P["k1"], P["k2"], P["l1"], P["eta"], P["wf"],
                 P["zeta"], P["alpha"], P["sgn_delta"])
    start = time.perf_counter()
    hand_run(*hand_args)
    rows.append(("compile hand-fused reference", time.perf_counter() - start,
                 "numba"))
    t_hand, Y = best_of(lambda: hand_run(*hand_args))
    t_fused, resp = best_of(lambda: fb.simulate(loop, T, d, X0))
    agree = np.max(np.abs(resp.outputs[:4] - Y.T))

    Tc = fb.paper_time(args.ct_seconds, DT)
    start = time.perf_counter()
    ct.input_output_response(loop, Tc, fb.paper_disturbance(Tc), X0)
    t_ct = (time.perf_counter() - start) * (T.size / Tc.size)

    rows.append(("60 s FLC-SLDO, hand-fused (reference)", t_hand, "1.0"))
    rows.append(("60 s FLC-SLDO, fb.simulate", t_fused,
                 f"{t_fused / t_hand:.1f} x hand-fused"))
    rows.append((f"60 s FLC-SLDO, ct.input_output_response "
                 f"(timed on {args.ct_seconds:g} s, scaled)", t_ct,
                 f"{t_ct / t_fused:.0f} x fb.simulate"))

    if not args.skip_mc:
        clean = np.vstack([resp.outputs["x1"], resp.outputs["x2"]])
        loops = {t2: fb.closed_loop("flc-sldo", type2=t2, noise=True, dt=DT)
                 for t2 in (False, True)}
        start = time.perf_counter()
        for noisy in loops.values():
            fb.program_info(noisy)
        rows.append(("compile the two noisy programs",
                     time.perf_counter() - start, "excluded below"))
        rng = np.random.default_rng(2019)
        Us = [np.vstack([d, noise_for(clean, snr, rng)])
              for snr in (20, 40, 80) for _ in range(20)]
        start = time.perf_counter()
        mse = {}
        for t2, noisy in loops.items():
            runs = fb.simulate_batch(noisy, T, Us, fb.initial_state(noisy))
            mse[t2] = [np.mean([np.mean((r.outputs["dhat"] - d) ** 2)
                                for r in runs[k * 20:(k + 1) * 20]])
                       for k in range(3)]
        t_mc = time.perf_counter() - start
        rows.append(("Table 1 Monte Carlo, 2 x 3 x 20 runs of 60 s", t_mc,
                     f"{t_mc / 120 * 1e3:.0f} ms a run"))
        # the same first 10 runs in one thread and in one per core
        few, noisy = Us[:10], loops[True]
        X0n = fb.initial_state(noisy)
        t_one, _ = best_of(lambda: fb.simulate_batch(noisy, T, few, X0n,
                                                     chunks=1), 1)
        t_all, _ = best_of(lambda: fb.simulate_batch(noisy, T, few, X0n), 1)
        rows.append(("10 of those runs, one thread", t_one, "1.0"))
        rows.append((f"10 of those runs, {os.cpu_count()} threads", t_all,
                     f"{t_one / t_all:.1f} x faster"))

    width = max(len(r[0]) for r in rows)
    print(f"numba {numba.__version__}, control {ct.__version__}; "
          f"hand-fused and fb.simulate agree to {agree:.1e}")
    print(f"| {'what':<{width}} | seconds | ratio |")
    print(f"| {'-' * width} | ------: | ----- |")
    for what, seconds, note in rows:
        print(f"| {what:<{width}} | {seconds:7.3f} | {note} |")
    if not args.skip_mc:
        for t2, values in mse.items():
            print(f"MSE of dhat, {'type-2' if t2 else 'type-1'} at 20/40/80 "
                  f"dB: " + " / ".join(f"{v:.4f}" for v in values))


if __name__ == "__main__":
    main()
