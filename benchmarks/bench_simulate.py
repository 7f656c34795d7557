"""Speed and memory of `flc_blocks.simulate`, as ratios measured in this one
process (and in child processes where a fresh interpreter is the point).

Run:  python benchmarks/bench_simulate.py            # the full table
      python benchmarks/bench_simulate.py --quick    # scaled down (~2 min)
      python benchmarks/bench_simulate.py --dropin   # the drop-in rows
      python benchmarks/bench_simulate.py --cold     # cold starts (~3 min)

FLC-SLDO here is the BNDO with the linear filter (``front=
differentiator()``, `sldo_loop`): the realization whose equations the floor, the hand-fused
reference and the numpy right-hand side write out (the default observer
has the same learner, the larger part of the work).

Rows, each checked for agreement before it is timed:

- floor: an allocation-free scalar loop of the FLC-SLDO equations, written
  here (``floor_run``), RK4 of the whole loop per 1 ms sample, d held;
- the hand-fused reference (``hand_run``: the same equations, with the
  small per-step arrays a straightforward numba port allocates);
- ``fb.simulate`` on ``sample(closed_loop(controller("flc-sldo",
  front=differentiator())), 0.001)``, 60 s: min and median of 5 runs (a median far above the min
  means page-fault spikes), its fused program and its tables (the two
  tiers, `flc_blocks.simulation.programs.Program`; equal outputs checked);
- 60 s FLC-BNDO (the small loop; the JAX ``lax.scan`` RK4 port of the issue
  took 0.009 s on this machine class), against its own allocation-free
  scalar loop (``bndo_floor_run``, the JAX port's equations, a(x) once per
  stage), and with a(x) = -x1 - x2 (the program's cost without the
  model's exp and cos, which the compiled program evaluates once a stage
  for the plant and the law: ``model_calls.py`` counts them);
- memory: peak traced by ``tracemalloc`` (child process, after the
  compile) of a 600 s run without states (the lean call,
  ``return_states=False``) and with them (the default), against the
  arrays' own size;
- the adaptive integrator (``solve_ivp_kwargs={"rtol": 1e-6, "atol":
  1e-9}``: scipy's RK45 on the compiled program) on the continuous 60 s
  FLC-SLDO and FLC-BNDO loops, against fixed-step ``fb.simulate`` (RK4 at
  1 ms) and, for FLC-SLDO, ``solve_ivp`` RK45 with the same tolerances on
  the numpy right-hand side; accuracy of each against RK4 with 8 substeps,
  evaluations, and where solve_ivp's steps of the
  same method go (``--dropin`` runs only these rows and the warm FLC-SLDO
  with and without states);
- a Monte Carlo of ``--mc-runs`` runs x 60 s (10,000 by default, 200 with
  ``--quick``) of the noisy FLC-SLDO loop reduced to a table of summaries
  (``simulate_batch(..., reduce=...)``), inputs made per run: peak memory
  and throughput against single-run time x runs / cores;
- cold start: the first ``fb.simulate`` of FLC-SLDO in a fresh process with
  an empty ``FLC_BLOCKS_CACHE`` (compile), then that of the noisy FLC-SLDO
  (a second program sharing the compiled kernels), then both again in a
  second process (disk-cache load); with ``--reproduce``, ``flc-blocks
  reproduce --quick`` and the default reproduction cold and warm;
- ``--cold`` (only these rows and the warm FLC-SLDO): each in a fresh
  process with empty ``FLC_BLOCKS_CACHE`` and ``NUMBA_CACHE_DIR``
  (``cold_start.py``), medians of ``--cold-repeat`` (3): the first
  ``fb.simulate`` of 60 s FLC-SLDO and of FLC-BNDO (imports, build,
  compile, run), the hand-written single numba function of the same
  equations (``floors.floor_run``, ``floors.bndo_floor_run``, no
  python-control) and ``import control`` apart; the ratio against the
  target (first ``fb.simulate`` within 1.5 x the hand-written function
  plus the control import) and where the compile time goes, by numba's
  event API (``numba.core.event``); then ``flc-blocks warmup --dt 0.001``
  on empty caches and the first ``fb.simulate`` of each loop in a new
  process after it; numba's ahead-of-time build (``numba.pycc``) of the
  hand-written functions, and their first run loaded from it;
- peers: ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-6) on a numpy
  right-hand side of the continuous FLC-SLDO loop (``numpy_rhs``),
  ``ct.input_output_response`` timed on a short horizon and scaled by the
  number of steps, when JAX is installed, a ``lax.scan`` RK4 port of
  the 60 s FLC-BNDO loop (``jax_flc_bndo``), and, when bdsim is installed,
  the continuous 60 s FLC-BNDO loop as a bdsim block diagram of the loop's
  own blocks (``bdsim_flc_bndo``), integrated by bdsim's solve_ivp (RK45,
  rtol 1e-6, atol 1e-8) with x1 recorded at every 1 ms sample, against
  ``fb.simulate`` of the same continuous loop (5 runs; 1 with
  ``--quick``).  ``pip install ".[bench]"`` installs both.
"""


import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np
import numba
import control as ct
from scipy.integrate import solve_ivp

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import flc_blocks as fb                                    # noqa: E402
from floors import (a_model, bndo_floor_run, floor_run,    # noqa: E402
                    rhs_into)

DT = 1e-3
#: The FLC-SLDO realization the floor's equations are written for.
def sldo_loop(noise=False):
    """FLC-SLDO with the paper's filter front (the realization the floor
    writes out), discretized at DT, with measurement noise if asked."""
    return fb.sample(fb.closed_loop(fb.controller(
        "flc-sldo", front=fb.differentiator()), sensor=fb.measurement_noise(2)
        if noise else None), DT)
I = J = 3                       # membership functions (the paper: 3, 3)


# ------------------------------------------------- hand-fused reference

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


def cheap_a(x1, x2):
    """a(x) without the exponential and the cosine (framework cost row)."""
    return -x1 - x2


def unit_b(x1, x2):
    return 1.0


# ------------------------------------------ a JAX port (optional peer)

def jax_flc_bndo(P):
    """60 s FLC-BNDO as a JAX ``lax.scan`` of RK4 steps at 1 ms, d held
    over each step (the discretized loop): plant (55), BNDO (7) with
    l2 = 0, law (12); returns ``run(x0, d) -> x1`` at the samples.
    Raises ImportError without JAX."""
    import jax
    import jax.numpy as jnp
    jax.config.update("jax_enable_x64", True)
    k1, k2, l1, h = P["k1"], P["k2"], P["l1"], DT

    def f(x, di):
        x1, x2, p = x[0], x[1], x[2]
        a = -x1 - x2 + 0.3 * jnp.cos(x1) + jnp.exp(x1)
        dhat = p + l1 * x1
        u = -(a + k1 * x1 + k2 * (x2 + dhat))
        return jnp.stack([x2 + di, a + u, -l1 * (dhat + x2)])

    def step(x, di):
        s1 = f(x, di)
        s2 = f(x + h / 2 * s1, di)
        s3 = f(x + h / 2 * s2, di)
        s4 = f(x + h * s3, di)
        return x + h / 6 * (s1 + 2 * s2 + 2 * s3 + s4), x[0]

    scan = jax.jit(lambda x0, d: jax.lax.scan(step, x0, d)[1])

    def run(x0, d):
        return np.asarray(scan(jnp.asarray(x0), jnp.asarray(d))
                          .block_until_ready())
    return run


# ------------------------------------ a bdsim diagram (optional peer)

#: The inputs each block's output reads, by name: the plant's outputs are
#: its states (the kernel has no feedthrough), the BNDO's (7) is
#: dhat = p + l1 x1 + l2 x2 (not u), the law (12) reads all three.
BDSIM_READS = {"plant": (), "obs": ("x1", "x2"),
               "ctrl": ("x1", "x2", "dhat")}
#: The tolerances asked of bdsim's solver (rtol as the solve_ivp peer's),
#: and the agreement asserted: max |x1 diff| <= BDSIM_FACTOR (atol + rtol
#: max |x1|).  solve_ivp keeps each step's estimated local error below
#: atol + rtol |x|; the global error sums the local errors, each damped by
#: the loop (closed loop (13): poles -0.70, -4.30; the BNDO's -l1 = -5), so
#: it stays a small multiple of the local tolerance: 0.5 to 1.1 times it
#: measured for rtol 1e-5 to 1e-8 (atol rtol / 100).  Below that the
#: interpolated d's kinks at the samples, which the error estimate does not
#: see, set a floor (2.6e-9 at rtol 1e-10, 23 times the tolerance).  A
#: wrong equation or input is far outside (a held d instead of the
#: interpolated one: 2.5e-4).
BDSIM_RTOL, BDSIM_ATOL, BDSIM_FACTOR = 1e-6, 1e-8, 10.0


def _bdsim_dynamics(t, x, *u, block, p):
    """A block's state derivative for a bdsim FUNCTION: its own
    ``updfcn``."""
    return block.updfcn(t, np.atleast_1d(x), np.array(u), p)


def _bdsim_output(t, x, *u, block, p, reads):
    """A block's outputs for a bdsim FUNCTION: its own ``outfcn``, given
    the inputs at ``reads``; the others are NaN, which the block's checked
    call turns into a FloatingPointError if its output read one."""
    v = np.full(block.ninputs, np.nan)
    v[list(reads)] = u
    x = np.atleast_1d(x) if block.nstates else np.zeros(0)
    y = block.outfcn(t, x, v, p)
    return list(y) if block.noutputs > 1 else y[0]


def bdsim_flc_bndo(loop, T, d, x0, rtol, atol, method="RK45"):
    """The continuous FLC-BNDO loop as a bdsim block diagram, integrated by
    bdsim (``scipy.integrate.solve_ivp``, ``method`` at ``rtol``, ``atol``,
    bdsim's default max step T/100), x1 recorded at the times ``T``.

    The loop's own blocks, plant (1), BNDO (7) and law (12)
    (``loop.syslist``), become bdsim blocks wired as in the paper's
    diagram: each block with states an INTEGRATOR of them fed by a FUNCTION
    of the block's ``updfcn``, each block's outputs a FUNCTION of its
    ``outfcn``; a TIME block gives t; d is an INTERPOLATE of the samples
    ``d`` over ``T``, linear (as ``fb.simulate``'s default
    ``input_hold="linear"``; a hold would put a jump in front of the
    adaptive solver at every sample).  The equations are the blocks',
    called in Python.  The BNDO's output FUNCTION is not given u (it does
    not read it, `BDSIM_READS`): with it, output (7) and law (12) would
    form an algebraic loop, which bdsim rejects.  The reference is x1 = 0,
    as in the paper's regulation.  Returns ``run(samples=True) -> (t, x1,
    stats)``: x1 at the times ``T`` (bdsim's ``dt``, solve_ivp's
    ``t_eval``: bdsim evaluates the diagram again at each), or with
    ``samples=False`` at the solver's own steps only (the same steps: the
    output times do not change them); stats are bdsim's integration
    statistics.  Raises ImportError without bdsim.
    """
    import bdsim
    sim = bdsim.BDSim(sysargs=False, banner=False, toolboxes=False,
                      graphics=False, progress=False, quiet=True)
    bd = sim.blockdiagram(name=loop.name)
    clock = bd.TIME(name="t")
    signals = {"d": bd.INTERPOLATE(x=T, y=d, time=True, name="d")}
    wires, offset = [], 0
    for block in loop.syslist:
        p = block.params | loop.params
        reads = [block.input_labels.index(s)
                 for s in BDSIM_READS[block.name]]
        if block.nstates:
            state = bd.INTEGRATOR(x0=x0[offset:offset + block.nstates],
                                  name=block.name)
            offset += block.nstates
            f = bd.FUNCTION(_bdsim_dynamics, nin=2 + block.ninputs,
                            fkwargs={"block": block, "p": p},
                            name=f"{block.name} dynamics")
            bd.connect(clock, f[0])
            bd.connect(state, f[1])
            bd.connect(f, state)
            wires += [(f[2 + i], s)
                      for i, s in enumerate(block.input_labels)]
        else:
            state = bd.CONSTANT(np.zeros(0),
                                name=f"{block.name} (no state)")
        g = bd.FUNCTION(_bdsim_output, nin=2 + len(reads),
                        nout=block.noutputs,
                        fkwargs={"block": block, "p": p, "reads": reads},
                        name=f"{block.name} output")
        bd.connect(clock, g[0])
        bd.connect(state, g[1])
        wires += [(g[2 + k], block.input_labels[i])
                  for k, i in enumerate(reads)]
        signals |= {s: g[k] for k, s in enumerate(block.output_labels)}
    assert offset == loop.nstates
    for port, s in wires:
        bd.connect(signals[s], port)
    bd.compile(verbose=False)

    def run(samples=True):
        out = sim.run(bd, T[-1], dt=T[1] - T[0] if samples else None,
                      solver=method, solver_args={"rtol": rtol, "atol": atol},
                      watch=[signals["x1"]])
        if samples and (out.t.shape != T.shape
                        or np.abs(out.t - T).max() > 1e-9):
            raise RuntimeError("bdsim: its output times are not T")
        return out.t, out.y[:, 0], out.stats
    return run


# ------------------------------------- a numpy right-hand side (peers)

def numpy_rhs(T, d, P):
    """The continuous FLC-SLDO loop's right-hand side in numpy, d(t)
    interpolated linearly: the same equations as `loop_rhs`."""
    k1, k2, l1, eta, wf, zeta = (P[k] for k in ("k1", "k2", "l1", "eta",
                                                "wf", "zeta"))
    alpha, delta = P["alpha"], P["sgn_delta"]
    s_min, s_max, N_min, D_min = 1e-3, 10.0, 0.05, 1e-3

    def spread_rate(r, sig, xi, sg):
        small = np.abs(r) < N_min * sig
        rr = np.where(small, np.where(r >= 0, N_min * sig, -N_min * sig), r)
        ds = -sig / rr * (xi + sig * sig / rr) * alpha * sg
        ds[((sig >= s_max) & (ds > 0)) | ((sig <= s_min) & (ds < 0))] = 0.0
        return ds, small.sum()

    def rhs(t, x):
        dt = np.interp(t, T, d)
        x1, x2, p, z, zd, dh = x[0], x[1], x[2], x[3], x[4], x[40]
        xi1 = zd
        xi2 = wf * wf * (p + l1 * x1 - z) - 2.0 * zeta * wf * zd
        tau_c = xi1 + eta * xi2
        s = tau_c + xi2 / l1
        sg = s / (abs(s) + delta)
        L = x[5:40]
        r1, r2 = L[0:6].reshape(2, 3), L[6:12].reshape(2, 3)
        s1, s2 = L[12:18].reshape(2, 3), L[18:24].reshape(2, 3)
        F, q = L[24:33].reshape(3, 3), min(max(L[33], 0.0), 1.0)
        ds1, c1 = spread_rate(r1, s1, xi1, sg)
        ds2, c2 = spread_rate(r2, s2, xi2, sg)
        E = (r1 / np.clip(s1, s_min, s_max))[:, :, None] ** 2 + \
            (r2 / np.clip(s2, s_min, s_max))[:, None, :] ** 2
        W = np.exp(-(E - E.min(axis=(1, 2), keepdims=True)))
        W /= W.sum(axis=(1, 2), keepdims=True)
        M = q * W[0] + (1.0 - q) * W[1]
        tau_n, D = np.sum(F * M), np.sum(F * (W[0] - W[1]))
        dq = 0.0 if abs(D) < D_min else -alpha * sg / D
        if (q >= 1.0 and dq > 0) or (q <= 0.0 and dq < 0):
            dq = 0.0
        tau = tau_c - tau_n
        ax = -x1 - x2 + 0.3 * np.cos(x1) + np.exp(x1)
        u = -(ax + k1 * x1 + k2 * (x2 + dh) + tau)
        dl = np.concatenate([np.full(6, -xi1 * alpha * sg),
                             np.full(6, -xi2 * alpha * sg), ds1.ravel(),
                             ds2.ravel(), (-M / np.sum(M * M) * alpha
                                           * sg).ravel(),
                             [dq, 1.0 if c1 + c2 > 0 else 0.0]])
        return np.concatenate([[x2 + dt, ax + u, -l1 * dh - l1 * x2, zd,
                                xi2], dl, [tau]])
    return rhs


# ------------------------------------------------------------ helpers

def timed(fn, repeat=5):
    """(min, median) seconds over ``repeat`` calls, and the last result."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return min(times), float(np.median(times)), out


class MonteCarloInput:
    """Run i's input: the scenario's d and noise of seed i at 20 dB of the
    nominal run's state powers (picklable, made when the run starts)."""

    def __init__(self, d, power, snr_db=20.0):
        self.d, self.std = d, np.sqrt(power / 10 ** (snr_db / 10))

    def __call__(self, i):
        rng = np.random.default_rng(i)
        return np.vstack([self.d, self.std[:, None]
                          * rng.standard_normal((2, self.d.size))])


SUMMARY = {"mse_dhat": ("mse", "dhat", "d"), "peak_x1": ("peak", "x1"),
           "peak_x1_late": ("peak", "x1", (40.0, 60.0)),
           "rms_u": ("rms", "u")}


# ------------------------------------- child processes (fresh interpreter)

def child_cold():
    """The first fb.simulate of 60 s FLC-SLDO (wall and CPU seconds, from
    the call, control's import included), then that of the noisy FLC-SLDO
    (another program, the same kernels but the noise's)."""
    T = fb.paper_time(60.0, DT)
    d = fb.paper_disturbance(T)
    out = {}
    for key, noise in (("first", False), ("second", True)):
        wall, cpu = time.perf_counter(), time.process_time()
        loop = sldo_loop(noise)
        U = np.vstack([d, np.zeros((2, T.size))]) if noise else d
        fb.simulate(loop, T, U, fb.initial_state(loop, 1.0, 1.0))
        info = fb.program_info(loop)
        out[key] = {"wall": time.perf_counter() - wall,
                    "cpu": time.process_time() - cpu,
                    "origin": f"{info['origin']}, {info['tier']}",
                    "program": info["seconds"]}
    return out


def reproduce_cold_warm(quick):
    """``flc-blocks reproduce [--quick]`` in a fresh process with an empty
    FLC_BLOCKS_CACHE, then again with the cache it filled: wall and CPU
    (children's) seconds of each."""
    out = {}
    with tempfile.TemporaryDirectory() as cache, \
            tempfile.TemporaryDirectory() as folder:
        env = dict(os.environ, FLC_BLOCKS_CACHE=cache, MPLBACKEND="Agg")
        for key in ("cold", "warm"):
            before = os.times()
            wall = time.perf_counter()
            subprocess.run([sys.executable, "-m", "flc_blocks", "reproduce",
                            "--out", str(Path(folder) / key), "--no-progress"]
                           + (["--quick"] if quick else []), env=env,
                           cwd=ROOT, check=True, capture_output=True)
            after = os.times()
            out[key] = (time.perf_counter() - wall,
                        after.children_user - before.children_user
                        + after.children_system - before.children_system)
    return out


def child_memory(seconds, states):
    """Peak memory above the warmed interpreter's for one long run."""
    T = fb.paper_time(seconds, DT)
    d = fb.paper_disturbance(T % 60.0)
    loop = sldo_loop()
    X0 = fb.initial_state(loop, 1.0, 1.0)
    fb.simulate(loop, T[:1000], d[:1000], X0, return_states=states)
    # the compile's own peak hides the run's in ru_maxrss: trace instead
    tracemalloc.start()
    start = time.perf_counter()
    r = fb.simulate(loop, T, d, X0, return_states=states)
    took = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1] / 2 ** 20
    tracemalloc.stop()
    return {"peak": peak, "seconds": took,
            "outputs": r.y.nbytes / 2 ** 20,
            "states": 0.0 if r.x is None else r.x.nbytes / 2 ** 20}


def child_monte_carlo(runs):
    """A Monte Carlo reduced to a table: memory and throughput."""
    T = fb.paper_time(60.0, DT)
    d = fb.paper_disturbance(T)
    clean = fb.simulate(sldo_loop(), T, d,
                        fb.initial_state(sldo_loop()))
    power = np.array([np.mean(clean.outputs["x1"] ** 2),
                      np.mean(clean.outputs["x2"] ** 2)])
    loop = sldo_loop(True)
    X0 = fb.initial_state(loop, 1.0, 1.0)
    make = MonteCarloInput(d, power)
    # the fused program for both (a batch of runs promotes it after 2 s)
    one, one_median, _ = timed(lambda: fb.simulate(loop, T, make(0), X0,
                                                   compile="fused"), 3)
    rss = _rss()
    start, cpu = time.perf_counter(), time.process_time()
    table = fb.simulate_batch(loop, T, make, X0, nruns=runs, reduce=SUMMARY,
                              compile="fused")
    took, cpu = time.perf_counter() - start, time.process_time() - cpu
    # the peak resident size over the whole process, above the size before
    # the batch (the compile's peak, earlier, is included when larger)
    rss_peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2 ** 10
    rss_peak -= rss
    # memory in a second pass, traced (tracing slows the Python side)
    tracemalloc.start()
    fb.simulate_batch(loop, T, make, X0, nruns=min(runs, 20), reduce=SUMMARY)
    peak = tracemalloc.get_traced_memory()[1] / 2 ** 20
    tracemalloc.stop()
    return {"peak": peak, "seconds": took, "cpu": cpu, "single": one_median,
            "rss_before": rss, "rss_peak_above": rss_peak,
            "cores": os.cpu_count(), "ok": int(table["success"].sum()),
            "mse": float(np.mean(table["mse_dhat"][table["success"]]))}


def _rss():
    """The resident size of this process now, MiB."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20


class _Rows(list):
    """The table's rows, each also printed to stderr as it is measured."""

    def append(self, row):
        print(" | ".join(str(v if not isinstance(v, float) else f"{v:.3f}")
                         for v in row), file=sys.stderr, flush=True)
        super().append(row)


def in_child(args, env=None):
    out = subprocess.run([sys.executable, __file__, "--child"] + args,
                         capture_output=True, text=True, env=env,
                         cwd=ROOT, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


# ----------------------------------------------------- cold starts

COLD = Path(__file__).resolve().parent / "cold_start.py"


def cold_child(*what, caches=None):
    """`cold_start.py` in a fresh process with FLC_BLOCKS_CACHE and
    NUMBA_CACHE_DIR the folders ``caches`` (default: empty ones): its JSON
    and the process's wall seconds."""
    with tempfile.TemporaryDirectory() as flc, \
            tempfile.TemporaryDirectory() as nb:
        flc, nb = caches or (flc, nb)
        env = dict(os.environ, FLC_BLOCKS_CACHE=flc, NUMBA_CACHE_DIR=nb)
        start = time.perf_counter()
        out = subprocess.run([sys.executable, str(COLD), *what],
                             capture_output=True, text=True, env=env,
                             cwd=ROOT, check=True)
        wall = time.perf_counter() - start
    result = json.loads(out.stdout.strip().splitlines()[-1])
    result["wall"] = wall
    return result


def after_warmup():
    """``flc-blocks warmup --dt 0.001`` on empty caches (wall seconds),
    then the first fb.simulate of each loop in fresh processes sharing the
    caches it filled."""
    with tempfile.TemporaryDirectory() as flc, \
            tempfile.TemporaryDirectory() as nb:
        env = dict(os.environ, FLC_BLOCKS_CACHE=flc, NUMBA_CACHE_DIR=nb,
                   PYTHONPATH=str(ROOT))
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "flc_blocks", "warmup", "--dt",
                        str(DT), "--quiet"], env=env, cwd=ROOT, check=True)
        out = {"warmup": time.perf_counter() - start}
        for kind in ("flc-sldo", "flc-bndo"):
            out[kind] = cold_child("simulate", kind, caches=(flc, nb))
    return out


def _median(runs, key):
    return float(np.median([r[key] for r in runs]))


def _min(runs, key):
    return float(min(r[key] for r in runs))


def cold_rows(rows, notes, repeat):
    """The first fb.simulate of FLC-SLDO and FLC-BNDO against the
    hand-written function compiled cold plus python-control's import, each
    in fresh processes (interleaved, so that the machine's load falls on
    all alike); where the compile time goes, by numba's events."""
    what = [("simulate", "flc-sldo"), ("simulate", "flc-bndo"),
            ("floor", "flc-sldo"), ("floor", "flc-bndo"), ("control",)]
    runs = {w: [] for w in what}
    for _ in range(repeat):
        for w in what:
            runs[w].append(cold_child(*w))
    control = _median(runs[("control",)], "control_import")
    rows.append((f"import control (after numpy and numba), fresh process "
                 f"({repeat} runs)", _min(runs[("control",)],
                                          "control_import"), control,
                 "measured apart"))
    for kind, name in (("flc-sldo", "FLC-SLDO"), ("flc-bndo", "FLC-BNDO")):
        floor = runs[("floor", kind)]
        sim = runs[("simulate", kind)]
        t_floor, t_sim = _median(floor, "total"), _median(sim, "total")
        rows.append((f"{name}: hand-written numba function, cold (imports, "
                     "compile, 60 s run; no python-control)", _min(floor, "total"),
                     t_floor,
                     f"compile {_median(floor, 'simulate'):.2f} s of it; "
                     f"+ import control = {t_floor + control:.2f} s"))
        tiers = ", ".join(sorted({f"{r['tier']} ({r['origin']})"
                                  for r in sim}))
        rows.append((f"{name}: first fb.simulate, empty caches (imports, "
                     "build, compile, 60 s run)", _min(sim, "total"), t_sim,
                     f"{t_sim / (t_floor + control):.2f} x the hand-written "
                     f"function + import control (target <= 1.5, "
                     "medians); "
                     f"{tiers}; process wall {_median(sim, 'wall'):.2f} s"))
        for label, group in (("fb.simulate", sim), ("hand-written", floor)):
            ev = group[len(group) // 2]["events"]
            own = sorted(ev["own"].items(), key=lambda kv: -kv[1])
            notes.append(
                f"{name} {label}, numba events (one run): compiling "
                f"{ev['compile']:.2f} s, LLVM lock {ev['llvm']:.2f} s "
                f"({ev['llvm'] / max(ev['compile'], 1e-9):.0%}); own seconds "
                "by origin: " + ", ".join(f"{k} {v:.2f}" for k, v in own))
    warm = after_warmup()
    rows.append(("flc-blocks warmup --dt 0.001, empty caches (once per "
                 "machine or image)", warm["warmup"], warm["warmup"],
                 "the paper's 4 loops with and without noise, and the table "
                 "interpreter"))
    for kind, name in (("flc-sldo", "FLC-SLDO"), ("flc-bndo", "FLC-BNDO")):
        first = warm[kind]
        t_floor = _median(runs[("floor", kind)], "total")
        rows.append((f"{name}: first fb.simulate in a new process after "
                     "the warmup", first["total"], first["total"],
                     f"{first['total'] / (t_floor + control):.2f} x the "
                     f"hand-written function cold + import control; "
                     f"{first['tier']} ({first['origin']})"))
    with tempfile.TemporaryDirectory() as folder:
        for kind, name in (("flc-sldo", "FLC-SLDO"),
                           ("flc-bndo", "FLC-BNDO")):
            build = cold_child("aot-build", kind, folder)
            first = cold_child("aot-run", kind, folder)
            rows.append((f"{name}: hand-written function, numba.pycc "
                         "ahead-of-time build (once, per platform)",
                         build["build"], build["build"],
                         "numba.pycc: pending deprecation since numba 0.57"))
            rows.append((f"{name}: that build loaded, first run (import "
                         "control included)", first["total"], first["total"],
                         f"{first['total'] - control:.2f} s beyond import "
                         "control"))
    load = os.getloadavg()[0]
    notes.append(f"load average {load:.1f} on {os.cpu_count()} cores "
                 "(a shared, loaded machine inflates all cold rows alike)")


# ----------------------------------------------- the drop-in rows


def memory_rows(rows, long_run):
    """The long run's traced peak, lean and with states, in children."""
    for states in (False, True):
        m = in_child(["memory", str(long_run), "1" if states else "0"])
        own = m["outputs"] + m["states"]
        what = "states kept (the default)" if states else \
            "lean call (return_states=False)"
        rows.append((f"{long_run:g} s FLC-SLDO run, {what}: peak MiB above "
                     "the interpreter", m["peak"], None,
                     f"{m['peak'] / own:.2f} x the arrays returned "
                     f"({own:.0f} MiB)" + ("" if states else
                                           "; target <= 1.3")))


RK45_TOL = {"rtol": 1e-6, "atol": 1e-9}


def dropin_rows(rows, notes, long_run, loop, T, d, X0, t_floor, m_floor,
                hargs):
    """Warm FLC-SLDO with states (the default) and without (the lean
    call), the long run's memory, and RK45 (solve_ivp on the compiled
    program) on the continuous loops against solve_ivp on the numpy RHS
    and against fixed-step RK4."""
    rows.append(("60 s FLC-SLDO, allocation-free scalar loop (floor)",
                 t_floor, m_floor, "1.0"))
    fb.simulate(loop, T, d, X0, compile="fused")
    t_def, m_def, _ = timed(lambda: fb.simulate(loop, T, d, X0,
                                                compile="fused"))
    t_lean, m_lean, _ = timed(lambda: fb.simulate(
        loop, T, d, X0, compile="fused", return_states=False))
    rows.append(("60 s FLC-SLDO, fb.simulate (fused), lean: "
                 "return_states=False (the former default)", t_lean, m_lean,
                 f"{t_lean / t_floor:.2f} x floor"))
    rows.append(("60 s FLC-SLDO, fb.simulate (fused), default: states "
                 "kept", t_def, m_def,
                 f"{t_def / t_lean:.3f} x the lean call (target <= 1.05); "
                 f"{t_def / t_floor:.2f} x floor"))
    memory_rows(rows, long_run)
    # the adaptive integrator, 60 s of the paper's scenario, outputs at 1 ms
    cont = fb.closed_loop(fb.controller("flc-sldo", front=fb.differentiator()))
    cbndo = fb.closed_loop("flc-bndo")
    for name, sys_ in (("FLC-SLDO", cont), ("FLC-BNDO", cbndo)):
        x0 = fb.initial_state(sys_, 1.0, 1.0)
        ref = fb.simulate(sys_, T, d, x0, substeps=8).outputs["x1"]
        fixed = fb.simulate(sys_, T, d, x0, compile="fused")
        t_rk4, m_rk4, _ = timed(lambda: fb.simulate(sys_, T, d, x0,
                                                    compile="fused"), 3)
        fb.simulate(sys_, T, d, x0, solve_ivp_kwargs=RK45_TOL)
        t_45, m_45, r45 = timed(lambda: fb.simulate(
            sys_, T, d, x0, solve_ivp_kwargs=RK45_TOL), 3)
        st = r45.solver_stats
        e_rk4 = np.abs(fixed.outputs["x1"] - ref).max()
        notes.append(
            f"{name} continuous, 60 s: max |x1 - x1 (RK4, 8 substeps)|: "
            f"fixed-step RK4 at 1 ms {e_rk4:.1e}, "
            f"RK45 rtol {RK45_TOL['rtol']:g} atol {RK45_TOL['atol']:g} "
            f"{np.abs(r45.outputs['x1'] - ref).max():.1e}; RK45 "
            f"{st['nfev']} evaluations (RK4: {4 * (T.size - 1)})")
        rows.append((f"60 s {name} continuous, fb.simulate fixed-step RK4 "
                     "(1 ms, the default; fused)", t_rk4, m_rk4, "1.0"))
        rows.append((f"60 s {name} continuous, fb.simulate RK45 (solve_ivp "
                     f"on the compiled program, rtol {RK45_TOL['rtol']:g})",
                     t_45, m_45, f"{t_45 / t_rk4:.2f} x fixed-step RK4; "
                     f"{st['nfev'] / (4 * (T.size - 1)):.2f} x its "
                     "evaluations"))
        if name != "FLC-SLDO":
            continue
        rhs = numpy_rhs(T, d, sys_.params)
        start = time.perf_counter()
        sol = solve_ivp(rhs, (T[0], T[-1]), x0, t_eval=T, **RK45_TOL)
        t_ivp = time.perf_counter() - start
        notes.append(
            f"solve_ivp RK45 (numpy RHS) vs fb.simulate RK45, the same "
            f"tolerances: max |x1 diff| "
            f"{np.abs(sol.y[0] - r45.outputs['x1']).max():.1e}; "
            f"evaluations {sol.nfev} against {st['nfev']}")
        rows.append((f"60 s {name} continuous, solve_ivp RK45 numpy RHS, "
                     "the same tolerances", t_ivp, None,
                     f"{t_ivp / t_45:.0f} x fb.simulate RK45"))
        # where the adaptive steps go: scipy's own steps (the same method)
        steps = solve_ivp(rhs, (T[0], T[-1]), x0, **RK45_TOL).t
        h = np.diff(steps)
        within = [(steps[1:] > a) & (steps[1:] <= b)
                  for a, b in ((0, 20), (20, 40), (40, 60))]
        parts = [f"{20 * k}-{20 * k + 20} s {w.sum()} steps (median "
                 f"{np.median(h[w]) * 1e3:.2f} ms)"
                 for k, w in enumerate(within)]
        short = h < 1e-4
        notes.append(f"{name} RK45 steps by phase (solve_ivp's, the same "
                     f"method): {'; '.join(parts)}; shortest "
                     f"{h.min():.2e} s at {steps[1:][np.argmin(h)]:.3f} s; "
                     f"{short.sum()} steps under 0.1 ms")


# ------------------------------------------------------------ the table

def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="scaled down: 200 Monte Carlo runs, 60 s "
                        "instead of 600 s for memory, short peers")
    parser.add_argument("--mc-runs", type=int, default=None,
                        help="Monte Carlo runs (default 10000, 200 quick)")
    parser.add_argument("--ct-seconds", type=float, default=1.0,
                        help="horizon of the ct.input_output_response run")
    parser.add_argument("--reproduce", action="store_true",
                        help="also time flc-blocks reproduce --quick and the "
                        "default reproduce, cold and warm (several minutes)")
    parser.add_argument("--dropin", action="store_true",
                        help="only the rows of the drop-in work: warm "
                        "FLC-SLDO with and without states, the long run's "
                        "memory, the adaptive integrator (RK45) against "
                        "solve_ivp and fixed-step RK4")
    parser.add_argument("--cold", action="store_true",
                        help="only the cold starts, in fresh processes with "
                        "empty caches, against the hand-written numba "
                        "function compiled cold, and the warm FLC-SLDO")
    parser.add_argument("--cold-repeat", type=int, default=3,
                        help="fresh processes per cold row (median)")
    parser.add_argument("--child", nargs="+", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        kind, *rest = args.child
        result = {"cold": lambda: child_cold(),
                  "memory": lambda: child_memory(float(rest[0]),
                                                 rest[1] == "1"),
                  "mc": lambda: child_monte_carlo(int(rest[0]))}[kind]()
        print(json.dumps(result))
        return
    runs = args.mc_runs or (200 if args.quick else 10000)
    long_run = 60.0 if args.quick else 600.0

    T = fb.paper_time(60.0, DT)
    d = fb.paper_disturbance(T)
    loop = sldo_loop()
    X0 = fb.initial_state(loop, 1.0, 1.0)
    P = loop.params
    hargs = (T, d, X0, P["k1"], P["k2"], P["l1"], P["eta"], P["wf"],
             P["zeta"], P["alpha"], P["sgn_delta"])
    rows, notes = _Rows(), []

    # --- agreement first
    r = fb.simulate(loop, T, d, X0)
    Yh = hand_run(*hargs)
    Yf = np.empty((4, T.size))
    floor_run(*hargs, Yf)
    mine = np.vstack([r.outputs[k] for k in ("x1", "x2", "u", "dhat")])
    notes.append(f"fb.simulate vs hand-fused {np.abs(mine - Yh.T).max():.1e}"
                 f", vs floor {np.abs(mine - Yf).max():.1e}")

    # the two tiers of a compiled program give the same numbers
    tiers = {tier: fb.simulate(loop, T, d, X0, compile=tier).outputs
             for tier in ("fused", "tables")}
    assert np.array_equal(tiers["fused"], tiers["tables"])

    t_floor, m_floor, _ = timed(lambda: floor_run(*hargs, Yf))
    if args.cold:
        cold_rows(rows, notes, args.cold_repeat)
        t_def, m_def, _ = timed(lambda: fb.simulate(loop, T, d, X0,
                                                    compile="fused"))
        rows.append(("60 s FLC-SLDO, warm fb.simulate (fused, states kept)",
                     t_def, m_def, f"{t_def / t_floor:.2f} x floor "
                     f"({t_floor:.3f} s)"))
        print_table(rows, notes)
        return
    if args.dropin:
        dropin_rows(rows, notes, long_run, loop, T, d, X0, t_floor, m_floor,
                    hargs)
        print_table(rows, notes)
        return
    t_hand, m_hand, _ = timed(lambda: hand_run(*hargs))
    t_sim, m_sim, _ = timed(lambda: fb.simulate(loop, T, d, X0,
                                                compile="fused",
                                                return_states=False))
    t_tab, m_tab, _ = timed(lambda: fb.simulate(loop, T, d, X0,
                                                compile="tables",
                                                return_states=False))
    rows.append(("60 s FLC-SLDO, allocation-free scalar loop (floor)",
                 t_floor, m_floor, "1.0"))
    rows.append(("60 s FLC-SLDO, hand-fused reference", t_hand, m_hand,
                 f"{t_hand / t_floor:.2f} x floor"))
    rows.append(("60 s FLC-SLDO, fb.simulate (fused program, lean: "
                 "return_states=False)", t_sim, m_sim,
                 f"{t_sim / t_floor:.2f} x floor (target <= 1.5); median/"
                 f"min {m_sim / t_sim:.2f} (target <= 1.2)"))
    rows.append(("60 s FLC-SLDO, fb.simulate (tables, a new program's "
                 "first runs)", t_tab, m_tab,
                 f"{t_tab / t_floor:.2f} x floor; {t_tab / t_sim:.2f} x "
                 "fused"))
    t_st, m_st, _ = timed(lambda: fb.simulate(loop, T, d, X0,
                                              compile="fused"))
    rows.append(("60 s FLC-SLDO, fb.simulate, states kept (the default)",
                 t_st, m_st, f"{t_st / t_sim:.2f} x without"))

    bndo = fb.sample(fb.closed_loop("flc-bndo"), DT)
    Xb = fb.initial_state(bndo, 1.0, 1.0)
    for tier in ("fused", "tables"):
        fb.simulate(bndo, T, d, Xb, compile=tier)
        t_b, m_b, _ = timed(lambda: fb.simulate(bndo, T, d, Xb,
                                                compile=tier))
        rows.append((f"60 s FLC-BNDO, fb.simulate ({tier})", t_b, m_b,
                     f"{t_b / 0.009:.1f} x the issue's JAX lax.scan 0.009 s"))
        if tier == "fused":
            t_b_fused = t_b
    P = bndo.params
    Yb = np.empty(T.size)
    bndo_floor_run(Xb, d, P["k1"], P["k2"], P["l1"], DT, Yb)
    ours = fb.simulate(bndo, T, d, Xb, compile="fused").outputs["x1"]
    notes.append(f"FLC-BNDO floor vs fb.simulate: max |x1 diff| "
                 f"{np.abs(Yb - ours).max():.1e}")
    t_bf, m_bf, _ = timed(lambda: bndo_floor_run(Xb, d, P["k1"], P["k2"],
                                                 P["l1"], DT, Yb))
    rows.append(("60 s FLC-BNDO, allocation-free scalar loop, a(x) once "
                 "per stage (the JAX port's equations)", t_bf, m_bf,
                 f"fb.simulate (fused) {t_b_fused / t_bf:.2f} x this"))
    # the plant (1) and the law (12) both evaluate a(x) (the compiled run
    # computes it once a stage, docs/simulation.md): with a cheap a(x),
    # what the rest of the program costs
    cheap = fb.sample(fb.closed_loop(
        "flc-bndo", fb.Model(a=cheap_a, b=unit_b)), DT)
    fb.simulate(cheap, T, d, Xb, compile="fused")
    t_bc, m_bc, _ = timed(lambda: fb.simulate(cheap, T, d, Xb,
                                              compile="fused"))
    rows.append(("60 s FLC-BNDO, fb.simulate (fused), a(x) = -x1 - x2 "
                 "(no exp, no cos)", t_bc, m_bc,
                 f"{t_bc / t_b_fused:.2f} x with the paper's a(x) (its "
                 "exp and cos the difference)"))

    # an optional peer: JAX lax.scan RK4 of the FLC-BNDO loop, timed here,
    # beside the fused program (later in this process, after the batches
    # and children, JAX measured up to 1.7 x slower)
    try:
        jax_run = jax_flc_bndo(bndo.params)
    except ImportError:
        notes.append("JAX not installed: no lax.scan peer")
    else:
        x1 = jax_run(Xb, d)
        ours = fb.simulate(bndo, T, d, Xb, compile="fused").outputs["x1"]
        notes.append(f"JAX lax.scan RK4 vs fb.simulate, 60 s FLC-BNDO: max "
                     f"|x1 diff| {np.abs(x1 - ours).max():.1e}")
        t_j, m_j, _ = timed(lambda: jax_run(Xb, d))
        rows.append(("60 s FLC-BNDO, JAX lax.scan RK4 (jit, CPU)", t_j, m_j,
                     f"fb.simulate (fused) {t_b_fused / t_j:.2f} x this "
                     "(target <= 1)"))

    # --- memory of a long run, in fresh processes
    memory_rows(rows, long_run)

    # --- Monte Carlo reduced to a table, in a fresh process
    mc = in_child(["mc", str(runs)])
    ideal = mc["single"] * runs / mc["cores"]
    rows.append((f"Monte Carlo {runs} x 60 s noisy FLC-SLDO, reduced: "
                 "seconds", mc["seconds"], None,
                 f"{mc['seconds'] / ideal:.2f} x single x runs / "
                 f"{mc['cores']} cores (target <= 1.3)"))
    rows.append(("Monte Carlo: peak MiB traced over 20 runs", mc["peak"],
                 None, "Python allocations"))
    rows.append((f"Monte Carlo {runs} runs: peak resident MiB above the "
                 "interpreter's before the batch", mc["rss_peak_above"], None,
                 f"interpreter {mc['rss_before']:.0f} MiB; target < 500; "
                 f"CPU {mc['cpu']:.1f} s"))
    notes.append(f"Monte Carlo: {mc['ok']} of {runs} runs finite; mean "
                 f"MSE of dhat {mc['mse']:.4g}")

    # --- cold start against disk-cache load
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, FLC_BLOCKS_CACHE=cache)
        cold = in_child(["cold"], env)
        warm = in_child(["cold"], env)
    for key, what in (("first", "first fb.simulate FLC-SLDO"),
                      ("second", "then noisy FLC-SLDO (kernels shared)")):
        for run, cache in ((cold, "empty cache"), (warm, "disk cache")):
            c = run[key]
            rows.append((f"{what}, {cache}: wall s", c["wall"], None,
                         f"{c['origin']}; program {c['program']:.2f} s, CPU "
                         f"{c['cpu']:.2f} s" + (" (target < 3 s wall)" if
                                                key == "first" and run is cold
                                                else "")))
    if args.reproduce:
        for quick in (True, False):
            rep = reproduce_cold_warm(quick)
            name = "reproduce --quick" if quick else "reproduce"
            (cw, cc), (ww, wc) = rep["cold"], rep["warm"]
            rows.append((f"flc-blocks {name}, empty cache: wall s", cw, None,
                         f"CPU {cc:.1f} s" + (" (target < 20 s)" if quick
                                              else "")))
            rows.append((f"flc-blocks {name}, disk cache: wall s", ww, None,
                         f"CPU {wc:.1f} s; cold / warm {cw / ww:.2f}" + (
                             "" if quick else " (target < 1.5)")))

    # --- peers
    horizon = 10.0 if args.quick else 60.0
    Tp = fb.paper_time(horizon, DT)
    dp = fb.paper_disturbance(Tp)
    cont = fb.closed_loop(fb.controller("flc-sldo", front=fb.differentiator()))
    rhs = numpy_rhs(Tp, dp, cont.params)
    rng = np.random.default_rng(1)
    dx = np.empty(X0.size)
    W = np.empty((2, 3, 3))
    for _ in range(5):
        x = X0 + 0.1 * rng.standard_normal(X0.size)
        rhs_into(x, dp[0], *hargs[3:], dx, W)
        assert np.allclose(rhs(0.0, x), dx, rtol=1e-12, atol=1e-12)
    notes.append("numpy RHS equals the compiled RHS at 5 random states "
                 "(1e-12)")
    ref = fb.simulate(cont, Tp, dp, X0, substeps=4)
    start = time.perf_counter()
    sol = solve_ivp(rhs, (Tp[0], Tp[-1]), X0, t_eval=Tp, rtol=1e-6)
    t_ivp = (time.perf_counter() - start) * (T.size / Tp.size)
    notes.append(f"solve_ivp RK45 rtol 1e-6 vs fb.simulate (continuous, 4 "
                 f"substeps): max |x1 diff| "
                 f"{np.abs(sol.y[0] - ref.outputs['x1']).max():.1e}")
    rows.append((f"60 s FLC-SLDO, solve_ivp RK45 numpy RHS (timed on "
                 f"{horizon:g} s, scaled)", t_ivp, None,
                 f"{t_ivp / t_sim:.0f} x fb.simulate"))
    Tc = fb.paper_time(args.ct_seconds, DT)
    dc = fb.paper_disturbance(Tc)
    start = time.perf_counter()
    rc = ct.input_output_response(loop, Tc, dc, X0)
    t_ct = (time.perf_counter() - start) * (T.size / Tc.size)
    agree = np.abs(rc.outputs - r.outputs[:, :Tc.size]).max()
    notes.append(f"ct.input_output_response vs fb.simulate on "
                 f"{args.ct_seconds:g} s: {agree:.1e}")
    rows.append((f"60 s FLC-SLDO, ct.input_output_response (timed on "
                 f"{args.ct_seconds:g} s, scaled)", t_ct, None,
                 f"{t_ct / t_sim:.0f} x fb.simulate"))

    # an optional peer: bdsim, the continuous FLC-BNDO diagram integrated
    # by solve_ivp (adaptive): checked against fb.simulate of the same loop
    # and input (d interpolated linearly), whose own RK4 error at 1 ms is
    # 1e-12 (against 16 substeps)
    cbndo = fb.closed_loop("flc-bndo")
    try:
        bd_run = bdsim_flc_bndo(cbndo, T, d, Xb, BDSIM_RTOL, BDSIM_ATOL)
    except ImportError:
        notes.append("bdsim not installed: no block-diagram peer")
    else:
        ours = fb.simulate(cbndo, T, d, Xb, compile="fused").outputs["x1"]
        _, x1, stats = bd_run()
        err = np.abs(x1 - ours).max()
        bound = BDSIM_FACTOR * (BDSIM_ATOL + BDSIM_RTOL * np.abs(ours).max())
        notes.append(f"bdsim RK45 rtol {BDSIM_RTOL:g} atol {BDSIM_ATOL:g} "
                     f"vs fb.simulate, 60 s continuous FLC-BNDO: max |x1 "
                     f"diff| {err:.1e} (bound {bound:.1e}), at "
                     f"{T[np.argmax(np.abs(x1 - ours))]:.3f} s; "
                     f"{stats.ydot_calls} RHS evaluations")
        if not err <= bound:
            raise AssertionError(f"bdsim disagrees with fb.simulate: max "
                                 f"|x1 diff| {err:.2e} > {bound:.2e}")
        # x1 at the solver's steps only: the same integration (the same
        # RHS evaluations, the same x1 at 60 s), without the output grid
        ts, xs, own = bd_run(samples=False)
        if own.ydot_calls != stats.ydot_calls or ts[-1] != T[-1] \
                or abs(xs[-1] - x1[-1]) > 1e-12:
            raise AssertionError("bdsim without the output grid integrated "
                                 "differently")
        notes.append(f"bdsim at its own steps: the same {own.ydot_calls} RHS "
                     f"evaluations, x1(60 s) differs by "
                     f"{abs(xs[-1] - x1[-1]):.1e}; {ts.size} output times")
        t_c, m_c, _ = timed(lambda: fb.simulate(cbndo, T, d, Xb,
                                                compile="fused"))
        repeat = 1 if args.quick else 5
        runs = f"{repeat} run{'s' if repeat > 1 else ''}"
        t_bd, m_bd, (_, _, stats) = timed(bd_run, repeat)
        t_bs, m_bs, _ = timed(lambda: bd_run(samples=False), repeat)
        rows.append(("60 s FLC-BNDO, continuous, d interpolated, "
                     "fb.simulate (fused)", t_c, m_c,
                     f"{t_c / t_b_fused:.2f} x the discrete loop's"))
        rows.append((f"60 s FLC-BNDO, bdsim diagram, RK45 rtol "
                     f"{BDSIM_RTOL:g}, x1 at every 1 ms sample ({runs})",
                     t_bd, m_bd,
                     f"{t_bd / t_c:.0f} x fb.simulate (continuous); "
                     f"solve_ivp with the RHS evaluations "
                     f"{stats.integrator_wall_time:.2f} s of it"))
        rows.append((f"60 s FLC-BNDO, bdsim diagram, x1 only where the "
                     f"solver stepped ({ts.size} times, {runs})", t_bs, m_bs,
                     f"{t_bs / t_c:.0f} x fb.simulate (continuous)"))

    print_table(rows, notes)


def print_table(rows, notes):
    width = max(len(row[0]) for row in rows)
    print(f"numba {numba.__version__}, numpy {np.__version__}, control "
          f"{ct.__version__}, {os.cpu_count()} cores")
    for note in notes:
        print("agreement:" if "vs" in note or "equals" in note else "note:",
              note)
    print(f"| {'what':<{width}} | min | median | ratio |")
    print(f"| {'-' * width} | --: | -----: | ----- |")
    for what, low, med, note in rows:
        print(f"| {what:<{width}} | {low:.3f} | "
              f"{'' if med is None else f'{med:.3f}'} | {note} |")


if __name__ == "__main__":
    main()
