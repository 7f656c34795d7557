"""Fast simulation: a diagram of blocks run as one fused, compiled loop.

`simulate` takes the same arguments as `control.input_output_response` and
returns the same `control.TimeResponseData`; `simulate_batch` runs many
inputs, initial states or parameter sets at once.  Both turn the system into
one fused program, once per structure:

* a block with a ``kernel`` (every elementary block of this toolbox)
  contributes the functions of ``kernel.make(jit)``, the single place its
  equations are written, which write its output straight into the work
  vector and its derivative straight into the RK4 stage; where the kernel
  gives the optional ``both`` (the T2NFS learner) and the block's inputs
  are all known when its output is computed, the pass calls it once for
  the two;
* a discrete realization (`flc_blocks.discretize`, leaf or whole diagram)
  contributes the classical RK4 step of its fused continuous system (the
  formula of `flc_blocks.realization.rk4_step`), its inputs held over the
  step, as python-control computes it;
* a `control.StateSpace` (`ss`, `summing_junction`, ...) contributes
  :math:`A x + B u`, :math:`C x + D u`; a static one (a summing junction, a
  gain) is only wiring, :math:`y = D u`;
* a `control.InterconnectedSystem` (nested to any depth) contributes its
  wiring, resolved once from ``connect_map``, ``input_map`` and
  ``output_map``.  Nested interconnects are flattened: the maps are composed
  down to the elementary blocks (the leaves), so the whole diagram is one
  pass that evaluates every leaf's output once, in an order found by a
  topological sort of which outputs depend on which inputs, into one work
  vector, and then the leaves' updates.  A discretization nested inside a
  diagram stays one leaf with its own RK4 step.

Per step of a discrete realization of a diagram this is four such passes:
the output's pass at :math:`(t_k, x_k, u_k)` is also the first RK4 stage.

The program is Python source generated from that description.  With numba
installed (the extra ``flc_blocks[fast]``) it is compiled with
``numba.njit``; without it, or with ``compile=False``, the very same source
runs as plain Python and gives the same numbers, slowly.

Parameters are not compiled in: they are packed into a float array at each
call exactly as python-control merges them (for every block,
``block.params | diagram.params | params``, recursively), so a new
``params=`` or new inputs never recompile.

Integration
-----------
A discrete system is stepped as `control.input_output_response` steps it:
:math:`y_k = g(x_k, u_k)`, :math:`x_{k+1} = f(x_k, u_k)`, with the same RK4
steps inside each discrete realization; the two agree to rounding (tests
check 1e-12).

A continuous system is integrated by the classical fixed-step RK4 method on
the grid ``T`` (``substeps`` RK4 steps per interval), with the input
interpolated linearly between samples as python-control does.  Its answer
equals `control.input_output_response` (scipy's adaptive RK45) to the
integrators' accuracy: the tests check 1e-6 against RK45 run with
``rtol=1e-8, atol=1e-10, max_step=0.01`` at 1 ms steps.  Choose ``substeps``
so that RK4 is accurate on your grid; signals that jump between samples
(a step disturbance) are smoothed by the linear interpolation in both.

Dependencies of outputs on inputs
---------------------------------
python-control finds the signals of a diagram by iterating all outputs to a
fixed point.  The fused program evaluates each block once, so it needs the
order: a block whose ``kernel.feedthrough`` is False depends on no input; a
`StateSpace` depends on the inputs with non-zero columns of D; for the other
kernels the dependence is probed once, at build time, by putting NaN in one
input at a time at a few points and seeing whether the output turns NaN (or
the kernel raises).  A cycle of such dependencies is an algebraic loop and
raises `ValueError`.

Caching
-------
Compiled programs are kept in memory, keyed by a fingerprint of the
generated source, of the code (and closure constants) of every kernel it
calls and of how the kernels are compiled (inlined); with numba they are
also cached on disk (``numba`` ``cache=True``) in the directory
``$FLC_BLOCKS_CACHE`` (default ``~/.cache/flc_blocks``), so a new process
loads instead of compiling.  `program_info` tells whether a
system's program was compiled, loaded from disk, or reused.

Numerical faults
----------------
Kernels raise `FloatingPointError` (the feedback-linearizing laws when
:math:`b(x)` vanishes); the simulation re-raises it with the time.  A
non-finite state or output stops the run with a `FloatingPointError` naming
the time and the signal; a NaN is never returned silently.
"""

import hashlib
import importlib.util
import os
import sys as _sys
import threading
import time
import types
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, is_dataclass, fields
from pathlib import Path
from typing import Callable

import numpy as np
import control as ct

from .realization import no_jit

try:
    import numba
except ImportError:                         # the fallback: plain Python
    numba = None

__all__ = ["simulate", "simulate_batch", "program_info"]

#: (fingerprint, compiled) -> (None, _Program), or, for a system without a
#: fingerprint, (id, compiled) -> (system, _Program); see `program_info`.
_PROGRAMS = {}
_LOCK = threading.Lock()


# ---------------------------------------------------------------- public API


def simulate(sys, T, U=0., X0=0., params=None, *, substeps=1, compile=None,
             return_states=False, squeeze=None, transpose=False):
    """Simulate a diagram of blocks like `control.input_output_response`.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        A block of this toolbox, a `control.StateSpace`, a discrete
        realization made by `flc_blocks.discretize`, or an interconnect of
        these (nested to any depth).
    T : array_like
        Increasing time points; evenly spaced with step ``sys.dt`` for a
        discrete system.  The response is returned at these times.
    U : array_like or number, optional
        Inputs at the times ``T``, as for `control.input_output_response`:
        shape ``(ninputs, len(T))``, a 1-D array for a single input, a number,
        or a list of per-input rows or numbers.
    X0 : array_like or number, optional
        Initial state (padded with zeros if shorter, as python-control does).
    params : dict, optional
        Parameter values, merged into every block's parameters exactly as
        python-control merges them.
    substeps : int
        RK4 steps per interval of ``T`` (continuous systems only).
    compile : bool, optional
        Compile with numba (True), run the same program as plain Python
        (False), or compile when numba is installed (None, the default).
    return_states, squeeze, transpose : optional
        As for `control.input_output_response`.

    Returns
    -------
    control.TimeResponseData
        With the system's input, output and state names, as
        `control.input_output_response` returns it.

    Raises
    ------
    FloatingPointError
        If a kernel raises it, or a state or output becomes non-finite.
    ValueError, TypeError
        For bad arguments (named in the message), unsupported blocks or
        algebraic loops.

    Examples
    --------
    >>> import flc_blocks as fb
    >>> loop = fb.closed_loop("flc", dt=0.001)
    >>> T = fb.paper_time(1.0, 0.001)
    >>> resp = simulate(loop, T, 0.0, fb.initial_state(loop), compile=False)
    >>> round(float(resp.outputs["x1"][-1]), 6)
    0.726001
    """
    program = _program(sys, compile)
    T = _check_times(sys, T)
    Ut = _check_inputs(sys, T, U)
    x0 = _check_state(sys, X0)
    p = program.pack(params)
    substeps = _check_substeps(sys, substeps)
    Y, X = program.run(T, Ut, x0, p, substeps, keep_states=True)
    return ct.TimeResponseData(
        T, Y, X, Ut.T.copy(), params=params, issiso=sys.issiso(),
        output_labels=sys.output_labels, input_labels=sys.input_labels,
        state_labels=sys.state_labels, sysname=sys.name,
        title="Input/output response for " + sys.name,
        transpose=transpose, return_x=return_states, squeeze=squeeze,
        success=True, message=None)


def simulate_batch(sys, T, Us, X0s=0., params=None, *, substeps=1,
                   compile=None, keep_states=False, executor=None,
                   chunks=None):
    """Simulate many runs of one diagram: noise seeds, sweeps, Monte Carlo.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        As for `simulate`.
    T : array_like
        Time points shared by all runs.
    Us : sequence
        One input per run, each as `simulate` takes ``U`` (or a 3-D array
        ``(nruns, ninputs, len(T))``).
    X0s : array_like, optional
        One initial state for all runs (1-D or a number) or one per run
        (2-D, ``(nruns, nstates)``).
    params : dict or sequence of dict, optional
        One parameter dict for all runs, or one per run.
    substeps, compile : optional
        As for `simulate`.
    keep_states : bool
        Keep the state trajectories (they can be large: ``nruns * nstates *
        len(T)`` floats); False returns responses without states
        (``resp.x`` is None).
    executor : concurrent.futures.Executor, optional
        Where to run the chunks of runs: anything with ``submit`` returning
        futures, e.g. a ``ThreadPoolExecutor`` or a Dask
        ``distributed.Client``.  Each task is
        ``simulate_batch(sys, T, chunk...)`` itself, so the system and the
        arrays must be serializable by the executor (Dask's cloudpickle
        handles the blocks; the standard library's process pool cannot
        pickle their closures).  Without an executor the compiled program
        runs in one thread per core (it releases the GIL); the Python
        fallback runs in the calling thread.
    chunks : int, optional
        Number of tasks; the executor's worker count, or the number of cores,
        by default.

    Returns
    -------
    control.TimeResponseList
        One `control.TimeResponseData` per run, in the order of the runs.

    Examples
    --------
    A sweep of k1 on the discrete FLC loop, one chunk per core:

    >>> import numpy as np, flc_blocks as fb
    >>> loop = fb.closed_loop("flc", dt=0.001)
    >>> T = fb.paper_time(1.0, 0.001)
    >>> runs = simulate_batch(loop, T, [0.0] * 3, fb.initial_state(loop),
    ...                       [{"k1": k} for k in (2.0, 3.0, 4.0)],
    ...                       compile=False)
    >>> [round(float(r.outputs["x1"][-1]), 4) for r in runs]
    [0.8664, 0.726, 0.6009]

    The same sweep on a cluster: ``from dask.distributed import Client``,
    then ``simulate_batch(..., executor=Client(...))``.
    """
    runs = _batch_arguments(Us, X0s, params)
    n = len(runs[0])
    if executor is not None:
        workers = getattr(executor, "_max_workers", None)
        if workers is None and hasattr(executor, "ncores"):   # dask Client
            workers = sum(executor.ncores().values())
        k = _check_chunks(chunks, workers or os.cpu_count() or 1, n)
        parts = np.array_split(np.arange(n), k)
        futures = [executor.submit(
            simulate_batch, sys, T, [runs[0][i] for i in part],
            np.array([runs[1][i] for i in part]),
            [runs[2][i] for i in part], substeps=substeps, compile=compile,
            keep_states=keep_states, chunks=1) for part in parts]
        return ct.TimeResponseList(
            [r for f in futures for r in f.result()])

    program = _program(sys, compile)
    T = _check_times(sys, T)
    substeps = _check_substeps(sys, substeps)
    inputs = [_check_inputs(sys, T, U, f"Us[{i}]")
              for i, U in enumerate(runs[0])]
    states = [_check_state(sys, x0, f"X0s[{i}]")
              for i, x0 in enumerate(runs[1])]
    packed = [program.pack(p) for p in runs[2]]

    def one(i):
        Y, X = program.run(T, inputs[i], states[i], packed[i], substeps,
                           keep_states)
        return ct.TimeResponseData(
            T, Y, X if keep_states else None, inputs[i].T.copy(),
            params=runs[2][i], issiso=sys.issiso(),
            output_labels=sys.output_labels, input_labels=sys.input_labels,
            state_labels=sys.state_labels if keep_states else None,
            sysname=sys.name, title="Input/output response for " + sys.name)

    k = _check_chunks(chunks, os.cpu_count() or 1, n)
    if k == 1 or not program.compiled:
        return ct.TimeResponseList([one(i) for i in range(n)])
    with ThreadPoolExecutor(k) as pool:
        return ct.TimeResponseList(list(pool.map(one, range(n))))


def program_info(sys, compile=None):
    """How the fused program of a system was obtained, and its source.

    Returns
    -------
    dict
        ``compiled`` (bool), ``origin`` (``"compiled"``, ``"disk cache"``
        or ``"python"``), ``seconds`` (time to build, compile or load),
        ``fingerprint`` and ``source`` (the generated Python).
    """
    program = _program(sys, compile)
    program.ensure_ready()
    return {"compiled": program.compiled, "origin": program.origin,
            "seconds": program.seconds, "fingerprint": program.fingerprint,
            "source": program.source}


# ------------------------------------------------------ argument checking


def _check_times(sys, T):
    T = np.asarray(T, dtype=float)
    if T.ndim != 1 or T.size < 2:
        raise ValueError(f"T: expected a 1-D array of at least two time "
                         f"points, got shape {T.shape}")
    steps = np.diff(T)
    if not np.all(np.isfinite(T)) or np.any(steps <= 0):
        raise ValueError("T: time points must be finite and increasing")
    if sys.isdtime(strict=True):
        if not np.allclose(steps, steps[0]):
            raise ValueError("T: time values must be equally spaced for a "
                             "discrete system")
        if sys.dt is not True and not np.isclose(steps[0], sys.dt):
            raise ValueError(f"T: time step {steps[0]} must equal the "
                             f"sampling time sys.dt = {sys.dt}")
    return T


def _check_inputs(sys, T, U, name="U"):
    """Inputs as a C-contiguous (len(T), ninputs) array, like ct reads U."""
    n, m = T.size, sys.ninputs
    if isinstance(U, (tuple, list)) and len(U) != n:
        rows = []
        for i, u in enumerate(U):
            u = np.asarray(u, dtype=float)
            if u.ndim == 0 or (u.ndim == 1 and u.shape[0] != n):
                u = np.outer(u, np.ones(n))
            elif not (u.ndim == 1 or (u.ndim == 2 and u.shape[1] == n)):
                raise ValueError(f"{name}: element {i} has shape {u.shape}, "
                                 f"expected a number or {n} samples")
            rows.append(np.atleast_2d(u))
        U = np.vstack(rows) if rows else np.zeros((0, n))
    U = np.asarray(U, dtype=float)
    if U.ndim == 0 or (U.size == 1 and m == 1):
        U = np.full((m, n), float(U.ravel()[0]) if U.size else 0.0)
    elif U.ndim == 1 and m == 1 and U.shape[0] == n:
        U = U.reshape(1, n)
    if U.shape != (m, n):
        raise ValueError(f"{name}: expected shape ({m}, {n}) for the inputs "
                         f"{sys.input_labels} at {n} time points, got "
                         f"{U.shape}")
    return np.ascontiguousarray(U.T)


def _check_state(sys, X0, name="X0"):
    x0 = np.atleast_1d(np.asarray(X0, dtype=float)).ravel()
    if x0.size == 1 and sys.nstates != 1:
        x0 = np.full(sys.nstates, x0[0])
    if x0.size > sys.nstates:
        raise ValueError(f"{name}: {x0.size} values for {sys.nstates} "
                         f"states {sys.state_labels}")
    if not np.all(np.isfinite(x0)):
        raise ValueError(f"{name}: initial state must be finite, got {x0}")
    return np.concatenate([x0, np.zeros(sys.nstates - x0.size)])


def _check_substeps(sys, substeps):
    if isinstance(substeps, bool) or not isinstance(substeps, (int,
                                                               np.integer)) \
            or substeps < 1:
        raise ValueError(f"substeps: must be a positive integer, got "
                         f"{substeps!r}")
    if substeps != 1 and sys.isdtime(strict=True):
        raise ValueError("substeps: only continuous systems take substeps; "
                         f"'{sys.name}' is discrete (dt = {sys.dt})")
    return int(substeps)


def _check_chunks(chunks, default, n):
    if chunks is None:
        return max(1, min(default, n))
    if isinstance(chunks, bool) or not isinstance(chunks, (int, np.integer)) \
            or chunks < 1:
        raise ValueError(f"chunks: must be a positive integer, got "
                         f"{chunks!r}")
    return min(int(chunks), n)


def _batch_arguments(Us, X0s, params):
    """Per-run lists (inputs, initial states, params) of a common length."""
    if isinstance(Us, np.ndarray) and Us.ndim == 3:
        Us = list(Us)
    if not isinstance(Us, (list, tuple)) or not Us:
        raise ValueError("Us: expected a non-empty sequence with one input "
                         "per run (or a 3-D array)")
    X0 = np.asarray(X0s, dtype=float)
    if X0.ndim > 2:
        raise ValueError(f"X0s: expected one state (1-D) or one per run "
                         f"(2-D), got shape {X0.shape}")
    X0 = list(X0) if X0.ndim == 2 else [X0]
    if params is None or isinstance(params, dict):
        P = [params]
    elif isinstance(params, (list, tuple)) and all(
            p is None or isinstance(p, dict) for p in params):
        P = list(params)
    else:
        raise TypeError("params: expected a dict or a sequence of dicts, "
                        f"got {type(params).__name__}")
    sizes = {"Us": len(Us), "X0s": len(X0), "params": len(P)}
    n = max(sizes.values())
    for key, size in sizes.items():
        if size not in (1, n):
            raise ValueError(f"{key}: {size} runs where the other arguments "
                             f"give {n}")
    return tuple(list(v) * n if len(v) == 1 else list(v)
                 for v in (Us, X0, P))


# ------------------------------------------------------ the fused program


def _affine_into(p, om, rows, n, x, xo, on, m, u, uo, out, oo):
    """``out[oo:oo + rows] = M x[xo:xo + n] + N u[uo:uo + m]``, with M
    (rows x n) and N (rows x m) stored in p from offsets om and on."""
    for i in range(rows):
        acc = 0.0
        for j in range(n):
            acc += p[om + i * n + j] * x[xo + j]
        for j in range(m):
            acc += p[on + i * m + j] * u[uo + j]
        out[oo + i] = acc


def _first_nonfinite(v):
    """Index of the first non-finite entry of v, or -1."""
    for k in range(v.size):
        if not np.isfinite(v[k]):
            return k
    return -1


@dataclass
class _Leaf:
    """One elementary block of a flattened diagram."""
    name: str
    nx: int
    nu: int
    ny: int
    npar: int
    out: str | None         # kernel function (t, x, u, p, y): y written
    upd: str | None         # (t, x, u, p, dx): dx (continuous) or x_next
    deps: frozenset         # inputs the output is known to depend on
    soft: frozenset         # ... and those it may depend on (a superset)
    affine: tuple | None = None     # StateSpace: offsets (oB, oC, oD) in p
    both: str | None = None   # (t, x, u, p, y, dx): output and update at once


@dataclass
class _Flat:
    """A diagram flattened to its leaves and two linear maps.

    With L the leaves' outputs (concatenated in leaf order) and v the
    diagram's inputs, the leaves' inputs are ``Gin @ [L; v]`` and the
    diagram's outputs ``Gout @ [L; v]``.  Leaves are in python-control's
    state order, so states and parameters are concatenated in that order.
    """
    name: str
    leaves: list
    nin: int
    Gin: np.ndarray
    Gout: np.ndarray
    pack: Callable          # params passed to it -> list of floats

    def offsets(self, attr):
        sizes = [getattr(leaf, attr) for leaf in self.leaves]
        return np.concatenate([[0], np.cumsum(sizes)]).astype(int)

    @property
    def nl(self):
        return sum(leaf.ny for leaf in self.leaves)

    @property
    def ni(self):
        return sum(leaf.nu for leaf in self.leaves)

    @property
    def nx(self):
        return sum(leaf.nx for leaf in self.leaves)


@dataclass
class _Builder:
    """Collects the generated source and the kernels it calls."""
    lines: list = field(default_factory=list)
    kernels: list = field(default_factory=list)   # (prefix, kernel)
    python: dict = field(default_factory=dict)    # name -> Python function
    count: int = 0

    def name(self, prefix):
        self.count += 1
        return f"{prefix}{self.count}"

    def emit(self, text):
        self.lines.append(text)


def _single(leaf, pack):
    """The diagram of one leaf: its inputs are the diagram's, and so on."""
    nu, ny = leaf.nu, leaf.ny
    return _Flat(leaf.name, [leaf], nu,
                 np.hstack([np.zeros((nu, ny)), np.eye(nu)]),
                 np.hstack([np.eye(ny), np.zeros((ny, nu))]), pack)


def _flatten(sys, b):
    """Flatten a system into leaves and wiring; return its `_Flat`."""
    if hasattr(sys, "continuous"):
        return _flatten_discretized(sys, b)
    if hasattr(sys, "kernel"):
        return _flatten_kernel(sys, b)
    if isinstance(sys, ct.InterconnectedSystem):
        return _flatten_interconnect(sys, b)
    if isinstance(sys, ct.StateSpace):
        return _flatten_statespace(sys, b)
    raise TypeError(
        f"sys: cannot fuse '{sys.name}' ({type(sys).__name__}); simulate "
        "takes blocks with a kernel, control.StateSpace systems, "
        "discretize() results and interconnects of these")


def _values(params, names, block):
    out = []
    for key in names:
        if key not in params:
            raise ValueError(f"params: block '{block}' needs parameter "
                             f"'{key}'")
        try:
            out.append(float(params[key]))
        except (TypeError, ValueError):
            raise TypeError(f"params: '{key}' must be a real number, got "
                            f"{params[key]!r}") from None
    return out


def _flatten_kernel(sys, b):
    kernel, names = sys.kernel, tuple(sys.kernel.params)
    update, output, both = kernel.functions(no_jit)
    if (update is None) != (sys.nstates == 0):
        has = "has no" if update is None else "an"
        raise TypeError(f"sys: block '{sys.name}' has {sys.nstates} states "
                        f"but its kernel {has} update function")
    k = b.name("k")
    b.kernels.append((k, kernel))
    b.python[k + "_out"] = output
    if update is not None:
        b.python[k + "_upd"] = update
    if both is not None and update is not None:
        b.python[k + "_both"] = both

    def pack(passed):
        return _values(sys.params | passed, names, sys.name)

    soft = frozenset(range(sys.ninputs) if kernel.feedthrough else ())
    deps = _probe(output, sys, pack({})) if soft else soft
    leaf = _Leaf(sys.name, sys.nstates, sys.ninputs, sys.noutputs,
                 len(names), k + "_out",
                 k + "_upd" if update is not None else None, deps, soft,
                 both=k + "_both" if k + "_both" in b.python else None)
    return _single(leaf, pack)


def _probe(output, sys, p):
    """Inputs a kernel's output depends on: NaN in, NaN (or an error) out."""
    p, deps = np.array(p, dtype=float), set()
    with np.errstate(all="ignore"):
        for base in (0.3, -0.7, 1.9):
            x = base + 0.1 * np.arange(sys.nstates)
            for j in set(range(sys.ninputs)) - deps:
                u = base - 0.2 * np.arange(sys.ninputs)
                u[j] = np.nan
                y = np.zeros(sys.noutputs)
                try:
                    output(0.0, x, u, p, y)
                except Exception:
                    deps.add(j)
                    continue
                if np.any(np.isnan(y)):
                    deps.add(j)
    return frozenset(deps)


def _flatten_statespace(sys, b):
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float))
                  for M in (sys.A, sys.B, sys.C, sys.D))
    nx, nu, ny = sys.nstates, sys.ninputs, sys.noutputs
    D = D.reshape(ny, nu)
    if nx == 0:
        # static (summing junctions, gains): y = D u is wiring, no leaf
        return _Flat(sys.name, [], nu, np.zeros((0, nu)), D.copy(),
                     lambda passed: [])
    data = np.concatenate([A.ravel()[:nx * nx], B.ravel()[:nx * nu],
                           C.ravel()[:ny * nx], D.ravel()]).tolist()
    oB, oC = nx * nx, nx * nx + nx * nu
    oD = oC + ny * nx
    deps = frozenset(j for j in range(nu) if np.any(D[:, j] != 0))
    leaf = _Leaf(sys.name, nx, nu, ny, len(data), None, None, deps, deps,
                 affine=(oB, oC, oD))
    return _single(leaf, lambda passed: data)


def _flatten_discretized(sys, b):
    """A discretization nested in a diagram: one leaf, its own RK4."""
    inner = _flatten(sys.continuous, b)
    f, order = _emit_flat(inner, b)
    nw, ny = max(1, inner.nl + inner.ni), inner.Gout.shape[0]
    d = b.name("dsc")
    code = (f"@_jit\ndef {d}_out(t, x, u, p, y):\n"
            f"    w = np.zeros({nw})\n"
            f"    dx = np.empty({inner.nx})\n"
            f"    {f}_sig(t, x, u, p, w, dx)\n    {f}_y(w, u, y)\n")
    upd = None
    if inner.nx:
        nx = inner.nx
        code += (f"\n\n@_jit\ndef {d}_upd(t, x, u, p, xn):\n"
                 f"    w = np.zeros({nw})\n    k = np.empty((4, {nx}))\n"
                 f"    xs = np.empty({nx})\n"
                 f"    {f}_sig(t, x, u, p, w, k[0])\n"
                 f"    {f}_step(t, x, u, u, u, p, {float(sys.dt)!r}, w, k, "
                 f"xs, xn)\n")
        upd = d + "_upd"
    b.emit(code)

    def pack(passed):
        return inner.pack(sys.params | passed)

    leaf = _Leaf(sys.name, inner.nx, inner.nin, ny,
                 sum(sub.npar for sub in inner.leaves),
                 d + "_out", upd, _reach(inner, order, "deps"),
                 _reach(inner, order, "soft"))
    return _single(leaf, pack)


def _flatten_interconnect(sys, b):
    """Compose the subsystems' maps with the diagram's connection maps.

    With yy = A L + B uu the subsystems' outputs (in terms of their
    leaves' outputs L and their inputs uu) and uu = CM yy + IM v, the
    inputs are uu = P L + Q v with P = S CM A, Q = S IM, S = (I - CM B)^-1
    (a finite sum: CM B only passes inputs straight on to outputs).
    """
    subs = [_flatten(s, b) for s in sys.syslist]
    CM, IM, OM = (np.asarray(M, dtype=float) for M in
                  (sys.connect_map, sys.input_map, sys.output_map))
    NU, NY = CM.shape
    uo, yo = sys.input_offset, sys.output_offset
    lo = np.concatenate([[0], np.cumsum([f.nl for f in subs])]).astype(int)
    io = np.concatenate([[0], np.cumsum([f.ni for f in subs])]).astype(int)
    NL, NI = int(lo[-1]), int(io[-1])
    A, B = np.zeros((NY, NL)), np.zeros((NY, NU))
    GL, GU = np.zeros((NI, NL)), np.zeros((NI, NU))
    for i, f in enumerate(subs):
        nl, nu, ny = f.nl, f.nin, f.Gout.shape[0]
        rows, cols = slice(yo[i], yo[i] + ny), slice(lo[i], lo[i + 1])
        ins, irows = slice(uo[i], uo[i] + nu), slice(io[i], io[i + 1])
        A[rows, cols], B[rows, ins] = f.Gout[:, :nl], f.Gout[:, nl:]
        GL[irows, cols], GU[irows, ins] = f.Gin[:, :nl], f.Gin[:, nl:]
    M = CM @ B
    S, power = np.eye(NU), M
    for _ in range(NU):
        if not power.any():
            break
        S, power = S + power, power @ M
    if power.any():
        raise ValueError(f"sys: algebraic loop in '{sys.name}': signals "
                         "pass from inputs straight to outputs in a cycle")
    P, Q = S @ CM @ A, S @ IM
    Gin = np.hstack([GL + GU @ P, GU @ Q])
    Gout = OM[:, :NY] @ np.hstack([A + B @ P, B @ Q]) + \
        OM[:, NY:] @ np.hstack([P, Q])

    def pack(passed):
        values = []
        for sub, f in zip(sys.syslist, subs):
            values += f.pack(sub.params | sys.params | passed)
        return values

    return _Flat(sys.name, [leaf for f in subs for leaf in f.leaves],
                 sys.ninputs, Gin, Gout, pack)


def _owners(F):
    """The leaf of each entry of L."""
    return np.array([j for j, leaf in enumerate(F.leaves)
                     for _ in range(leaf.ny)], dtype=int)


def _order(F):
    """Leaves in an order where each output is computed after its inputs.

    Dependencies found by probing (``deps``) must be honoured; those that
    are only possible (``soft``: a feedthrough kernel's other inputs) are
    honoured where they form no cycle.
    """
    owner, io, NL = _owners(F), F.offsets("nu"), F.nl

    def needs(kind):
        return [set().union(*[owner[np.flatnonzero(F.Gin[io[j] + r, :NL])]
                              .tolist() for r in getattr(leaf, kind)])
                for j, leaf in enumerate(F.leaves)]

    hard, soft = needs("deps"), needs("soft")
    n = len(F.leaves)
    order, done = [], set()
    while len(order) < n:
        ready = [j for j in range(n) if j not in done and hard[j] <= done]
        if not ready:
            loop = [F.leaves[j].name for j in range(n) if j not in done]
            raise ValueError(f"sys: algebraic loop in '{F.name}': the "
                             f"outputs of {loop} depend on each other "
                             "through inputs with direct feedthrough")
        best = [j for j in ready if soft[j] <= done] or ready
        order.append(best[0])
        done.add(best[0])
    return order


def _reach(F, order, kind):
    """Outer inputs that reach the outputs, by the dependencies ``kind``."""
    NL, io, lo = F.nl, F.offsets("nu"), F.offsets("ny")
    dep_out = np.zeros((NL, F.nin), dtype=bool)

    def reached(row):
        return (row[NL:] != 0) | dep_out[row[:NL] != 0].any(axis=0)

    for j in order:
        leaf, hit = F.leaves[j], np.zeros(F.nin, dtype=bool)
        for r in getattr(leaf, kind):
            hit |= reached(F.Gin[io[j] + r])
        dep_out[lo[j]:lo[j + 1]] = hit
    out = np.zeros(F.nin, dtype=bool)
    for row in F.Gout:
        out |= reached(row)
    return frozenset(np.flatnonzero(out).tolist())


def _terms(row, names):
    """Source of sum_j row[j] * names(j) over the non-zero entries."""
    out = []
    for j in np.flatnonzero(row):
        g = float(row[j])
        out.append(names(j) if g == 1 else f"-{names(j)}" if g == -1
                   else f"{g!r} * {names(j)}")
    return " + ".join(out)


def _emit_flat(F, b, step=True):
    """Generate the functions of a flattened diagram; return their prefix.

    ``w`` is one work vector, the leaves' outputs then their inputs:

    * ``{f}_sig(t, x, u, p, w, dx)``: every leaf's inputs and outputs, in
      dependency order, each evaluated once; a leaf whose kernel gives
      ``both`` and whose inputs are all known when its output is computed
      (a feedthrough kernel whose inputs precede it) also writes its update
      into dx there, in the same call;
    * ``{f}_y(w, u, y)``: the diagram's outputs into y;
    * ``{f}_dx(t, x, p, w, dx)``: the other leaves' updates into dx (so
      ``_sig`` then ``_dx`` with the same dx give every leaf's update);
    * ``{f}_step(t, x, ua, ub, uc, p, h, w, k, xs, xn)``: one classical RK4
      step of ``x' = dx``, inputs ua, ub, uc at t, t + h/2, t + h, given
      that w holds the signals at (t, x, ua) and k[0] what that pass wrote
      into dx; the new state into xn.
    """
    order = _order(F)
    NL = F.nl
    xo, po, lo, io = (F.offsets(a) for a in ("nx", "npar", "ny", "nu"))
    f = b.name("f")

    def expr(row, done):
        keep = row.copy()
        for j, leaf in enumerate(F.leaves):
            if j not in done:
                keep[lo[j]:lo[j + 1]] = 0.0
        text = " + ".join(e for e in (
            _terms(keep[:NL], lambda c: f"w[{c}]"),
            _terms(keep[NL:], lambda e: f"u[{e}]")) if e)
        return text or "0.0", bool(np.any(keep != row))

    def call(j, what, into):
        leaf = F.leaves[j]
        x = f"x[{xo[j]}:{xo[j + 1]}]"
        u = f"w[{NL + io[j]}:{NL + io[j + 1]}]"
        if leaf.affine is not None:
            oB, oC, oD = leaf.affine
            if what == "out":
                return (f"    _affine_into(p, {po[j] + oC}, {leaf.ny}, "
                        f"{leaf.nx}, x, {xo[j]}, {po[j] + oD}, {leaf.nu}, "
                        f"w, {NL + io[j]}, w, {lo[j]})\n")
            return (f"    _affine_into(p, {po[j]}, {leaf.nx}, {leaf.nx}, "
                    f"x, {xo[j]}, {po[j] + oB}, {leaf.nu}, w, "
                    f"{NL + io[j]}, {into}, {xo[j]})\n")
        fn, dst, at, n = (leaf.out, "w", lo[j], leaf.ny) if what == "out" \
            else (leaf.upd, into, xo[j], leaf.nx)
        return (f"    {fn}(t, {x}, {u}, p[{po[j]}:{po[j + 1]}], "
                f"{dst}[{at}:{at + n}])\n")

    def call_both(j):
        leaf = F.leaves[j]
        return (f"    {leaf.both}(t, x[{xo[j]}:{xo[j + 1]}], "
                f"w[{NL + io[j]}:{NL + io[j + 1]}], p[{po[j]}:{po[j + 1]}], "
                f"w[{lo[j]}:{lo[j + 1]}], dx[{xo[j]}:{xo[j + 1]}])\n")

    sig, done, partial, fused = [], set(), [], set()
    for j in order:
        complete = True
        for r in range(F.leaves[j].nu):
            g = io[j] + r
            text, dropped = expr(F.Gin[g], done)
            sig.append(f"    w[{NL + g}] = {text}\n")
            if dropped:
                partial.append(g)
                complete = False
        leaf = F.leaves[j]
        if leaf.both is not None and leaf.nx and leaf.ny and complete:
            sig.append(call_both(j))
            fused.add(j)
        elif leaf.ny:
            sig.append(call(j, "out", "w"))
        done.add(j)
    everything = set(range(len(F.leaves)))
    sig += [f"    w[{NL + g}] = {expr(F.Gin[g], everything)[0]}\n"
            for g in partial]
    code = [f"@_jit\ndef {f}_sig(t, x, u, p, w, dx):\n"] + (sig or
                                                          ["    pass\n"])
    code.append(f"\n\n@_jit\ndef {f}_y(w, u, y):\n")
    code += [f"    y[{k}] = {expr(row, everything)[0]}\n"
             for k, row in enumerate(F.Gout)] or ["    pass\n"]
    dx = [call(j, "upd", "dx") for j, leaf in enumerate(F.leaves)
          if leaf.nx and j not in fused]
    code.append(f"\n\n@_jit\ndef {f}_dx(t, x, p, w, dx):\n")
    code += dx or ["    pass\n"]
    if step:
        code.append(_STEP.format(f=f))
    b.emit("".join(code))
    return f, order


_STEP = '''

@_jit
def {f}_step(t, x, ua, ub, uc, p, h, w, k, xs, xn):
    {f}_dx(t, x, p, w, k[0])
    for j in range(x.size):
        xs[j] = x[j] + h / 2 * k[0, j]
    {f}_sig(t + h / 2, xs, ub, p, w, k[1])
    {f}_dx(t + h / 2, xs, p, w, k[1])
    for j in range(x.size):
        xs[j] = x[j] + h / 2 * k[1, j]
    {f}_sig(t + h / 2, xs, ub, p, w, k[2])
    {f}_dx(t + h / 2, xs, p, w, k[2])
    for j in range(x.size):
        xs[j] = x[j] + h * k[2, j]
    {f}_sig(t + h, xs, uc, p, w, k[3])
    {f}_dx(t + h, xs, p, w, k[3])
    for j in range(x.size):
        xn[j] = x[j] + h / 6 * (k[0, j] + 2 * k[1, j] + 2 * k[2, j]
                                + k[3, j])
'''

# the run loop: y_i from the signals at (T_i, x_i, U_i); then the state
# advances by {advance}; the signals of the output are the first stage of
# the step (RK4) or the map's arguments (discrete), and the updates that
# pass computes go {into}
_RUN = '''
@_entry
def run(T, U, x0, p, substeps, Y, X, info):
    x = x0.copy()
    xn = np.empty(x.size)
    xs = np.empty(x.size)
    k = np.empty((4, x.size))
    w = np.zeros({nw})
    y = np.empty({ny})
    ua = np.empty({nu})
    ub = np.empty({nu})
    uc = np.empty({nu})
    for i in range(T.size):
        info[0] = i
        k0 = _first_nonfinite(x)
        if k0 >= 0:
            info[1] = 1
            info[2] = k0
            return
        {f}_sig(T[i], x, U[i], p, w, {into})
        {f}_y(w, U[i], y)
        k0 = _first_nonfinite(y)
        if k0 >= 0:
            info[1] = 2
            info[2] = k0
            return
        Y[i] = y
        if X.shape[0]:
            X[i] = x
{advance}'''

_ADVANCE = {
    "static": "",
    "map": '''\
        {f}_dx(T[i], x, p, w, xn)
        x, xn = xn, x
''',
    "rk4": '''\
        {f}_step(T[i], x, U[i], U[i], U[i], p, {h!r}, w, k, xs, xn)
        x, xn = xn, x
''',
    # the input interpolated linearly between samples, as python-control
    "ode": '''\
        if i + 1 < T.size:
            span = T[i + 1] - T[i]
            h = span / substeps
            for j in range(substeps):
                fa = j / substeps
                fb = (j + 0.5) / substeps
                fc = (j + 1.0) / substeps
                for e in range(U.shape[1]):
                    ua[e] = U[i, e] * (1.0 - fa) + U[i + 1, e] * fa
                    ub[e] = U[i, e] * (1.0 - fb) + U[i + 1, e] * fb
                    uc[e] = U[i, e] * (1.0 - fc) + U[i + 1, e] * fc
                t = T[i] + fa * span
                if j > 0:
                    {f}_sig(t, x, ua, p, w, k[0])
                {f}_step(t, x, ua, ub, uc, p, h, w, k, xs, xn)
                x, xn = xn, x
''',
}


def _generate(sys):
    """Source of the fused program of sys, its kernels and its packer."""
    b = _Builder()
    if hasattr(sys, "continuous"):
        flat = _flatten(sys.continuous, b)
        pack = flat.pack
        flat.pack = lambda passed: pack(sys.params | passed)
        mode = "rk4"
    else:
        flat = _flatten(sys, b)
        mode = "map" if sys.isdtime(strict=True) else "ode"
    if not flat.nx:
        mode = "static"
    f, _ = _emit_flat(flat, b, step=mode in ("rk4", "ode"))
    advance = _ADVANCE[mode].format(
        f=f, h=float(sys.dt) if mode == "rk4" else None)
    # where the output's pass writes the updates it computes: the map's
    # new state, or the first RK4 stage
    into = {"static": "xn", "map": "xn", "rk4": "k[0]", "ode": "k[0]"}[mode]
    b.emit(_RUN.format(f=f, nw=max(1, flat.nl + flat.ni),
                       ny=flat.Gout.shape[0], nu=flat.nin, advance=advance,
                       into=into))
    source = ('"""Fused program generated by flc_blocks.simulate for '
              f"'{sys.name}'.\"\"\"\n\nimport numpy as np\n\n\n"
              + "\n\n".join(b.lines))
    return source, b, flat


# ----------------------------------------------------- fingerprint, cache


class _NoFingerprint(Exception):
    pass


def _global_names(code):
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _global_names(const)
    return names


def _digest(obj, seen):
    """A text that changes whenever the behaviour of obj may change."""
    if obj is None or isinstance(obj, (bool, int, float, complex, str,
                                       bytes, np.generic)):
        return repr(obj)
    if isinstance(obj, (tuple, list, frozenset, set)):
        items = sorted(obj, key=repr) if isinstance(obj, (set, frozenset)) \
            else obj
        return "(" + ",".join(_digest(o, seen) for o in items) + ")"
    if isinstance(obj, dict):
        return "{" + ",".join(f"{k!r}:{_digest(v, seen)}"
                              for k, v in sorted(obj.items(), key=repr)) + "}"
    if isinstance(obj, np.ndarray):
        return (f"array{obj.dtype}{obj.shape}" + hashlib.sha256(
            np.ascontiguousarray(obj).tobytes()).hexdigest())
    if isinstance(obj, types.ModuleType):
        return "module " + obj.__name__
    if isinstance(obj, types.CodeType):
        return "code" + _digest((obj.co_code, obj.co_consts, obj.co_names),
                                seen)
    fn = getattr(obj, "py_func", obj)                  # numba dispatchers
    if isinstance(fn, types.FunctionType):
        if id(fn) in seen:
            return "again " + fn.__qualname__
        seen.add(id(fn))
        cells = []
        for cell in fn.__closure__ or ():
            try:
                cells.append(cell.cell_contents)
            except ValueError:                         # an empty cell
                cells.append("<empty>")
        names = sorted(_global_names(fn.__code__) & set(fn.__globals__))
        return (f"function {fn.__module__}.{fn.__qualname__}" + _digest(
            (fn.__code__, cells, fn.__defaults__,
             [(n, fn.__globals__[n]) for n in names]), seen))
    if isinstance(obj, (types.BuiltinFunctionType, np.ufunc, type)):
        return f"builtin {getattr(obj, '__module__', '')}.{obj.__name__}"
    if is_dataclass(obj):
        return type(obj).__qualname__ + _digest(
            [getattr(obj, f.name) for f in fields(obj)], seen)
    raise _NoFingerprint(type(obj).__name__)


def _fingerprint(source, b, compiled):
    try:
        # _jitted's code: how the kernels are compiled
        text = _digest([source, sorted(b.python.items()), _affine_into,
                        _first_nonfinite, _jitted.__code__, compiled,
                        numba.__version__ if numba else None], set())
    except _NoFingerprint:
        return None
    return hashlib.sha256(text.encode()).hexdigest()


def _cache_dir():
    return Path(os.environ.get("FLC_BLOCKS_CACHE",
                               Path.home() / ".cache" / "flc_blocks"))


_HELPERS = {}
_KERNELS = {}       # digest of a kernel's Python functions -> jitted ones


def _jitted(kernel, update, output, both):
    """``kernel.functions(jit)`` compiled to be inlined into the fused pass,
    shared by programs with equal kernels.

    ``inline="always"`` makes numba inline the kernels (and their helpers)
    into the generated pass, where the slices' offsets are constants; that
    runs the 60 s FLC-SLDO benchmark in 0.12 s instead of 0.17 s, at the
    same compile time.  The generated functions themselves are not inlined
    (the compile time grows five-fold for a tenth less run time).
    """
    def functions():
        return kernel.functions(numba.njit(inline="always"))

    try:
        key = _digest([update, output, both], set())
    except _NoFingerprint:
        return functions()
    with _LOCK:
        if key not in _KERNELS:
            _KERNELS[key] = functions()
        return _KERNELS[key]


def _namespace(b, compiled):
    """What the generated source refers to, compiled or plain Python."""
    ns = {"np": np}
    if compiled:
        if not _HELPERS:
            _HELPERS.update(_affine_into=numba.njit(_affine_into),
                            _first_nonfinite=numba.njit(_first_nonfinite))
        ns.update(_HELPERS, _jit=numba.njit)
        for prefix, kernel in b.kernels:
            update, output, both = _jitted(
                kernel, b.python.get(prefix + "_upd"),
                b.python[prefix + "_out"], b.python.get(prefix + "_both"))
            ns[prefix + "_out"] = output
            if update is not None:
                ns[prefix + "_upd"] = update
            if prefix + "_both" in b.python:
                ns[prefix + "_both"] = both
    else:
        ns.update(_affine_into=_affine_into,
                  _first_nonfinite=_first_nonfinite,
                  _jit=no_jit, _entry=no_jit)
        ns.update(b.python)
    return ns


class _Program:
    """The fused program of one structure: generated, then made runnable."""

    def __init__(self, source, builder, fingerprint, compiled):
        self.source, self.fingerprint = source, fingerprint
        self.compiled = compiled
        self._builder = builder
        self._run = None
        self.origin, self.seconds = None, None
        self._lock = threading.Lock()

    def ensure_ready(self):
        """Execute the source and, with numba, compile (or load) `run`."""
        with self._lock:
            if self._run is None:
                start = time.perf_counter()
                ns = _namespace(self._builder, self.compiled)
                if self.compiled:
                    self._run = self._compile(ns)
                else:
                    exec(compile(self.source, "<flc_blocks fused>", "exec"),
                         ns)
                    self._run, self.origin = ns["run"], "python"
                self.seconds = time.perf_counter() - start
                self._builder = None
        return self._run

    def _compile(self, ns):
        run = self._from_disk(ns) if self.fingerprint else None
        if run is None:                 # no fingerprint or no writable cache
            ns["_entry"] = numba.njit(nogil=True)
            exec(compile(self.source, "<flc_blocks fused>", "exec"), ns)
            run = ns["run"]
        run.compile(_run_signature())
        stats = getattr(run, "stats", None)
        self.origin = "disk cache" if stats and stats.cache_hits \
            else "compiled"
        return run

    def _from_disk(self, ns):
        """Import the source from the cache folder, numba caching `run`."""
        folder = _cache_dir()
        path = folder / f"fused_{self.fingerprint}.py"
        try:
            folder.mkdir(parents=True, exist_ok=True)
            if not path.exists():
                tmp = path.with_suffix(f".{os.getpid()}.tmp")
                tmp.write_text(self.source)
                os.replace(tmp, path)
        except OSError:
            return None
        name = f"flc_blocks_fused_{self.fingerprint}"
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        module.__dict__.update(ns, _entry=numba.njit(cache=True, nogil=True))
        _sys.modules[name] = module      # numba's cache finds it by name
        spec.loader.exec_module(module)
        return module.run

    def run(self, sys, T, Ut, x0, p, substeps, keep_states):
        """Run once; return outputs (ny, n) and states (nx, n) or None."""
        run = self.ensure_ready()
        n = T.size
        Y = np.zeros((n, sys.noutputs))
        X = np.zeros((n if keep_states else 0, sys.nstates))
        info = np.array([0, 0, -1], dtype=np.int64)
        try:
            run(T, Ut, x0, p, substeps, Y, X, info)
        except (FloatingPointError, ZeroDivisionError) as err:
            raise FloatingPointError(
                f"'{sys.name}' at t = {T[info[0]]:.6g} s: {err}") from err
        if info[1]:
            kind, labels = (("state", sys.state_labels) if info[1] == 1
                            else ("output", sys.output_labels))
            raise FloatingPointError(
                f"simulate: {kind} '{labels[info[2]]}' of '{sys.name}' is "
                f"not finite at t = {T[info[0]]:.6g} s")
        return Y.T.copy(), X.T.copy() if keep_states else None


def _run_signature():
    f1, f2 = numba.float64[::1], numba.float64[:, ::1]
    return (f1, f2, f1, f1, numba.int64, f2, f2, numba.int64[::1])


@dataclass
class _Bound:
    """A program together with the parameter packer of one system."""
    program: _Program
    sys: object
    packer: Callable

    @property
    def compiled(self):
        return self.program.compiled

    def pack(self, params):
        if params is not None and not isinstance(params, dict):
            raise TypeError(f"params: expected a dict, got "
                            f"{type(params).__name__}")
        return np.array(self.packer(params or {}), dtype=float)

    def run(self, T, Ut, x0, p, substeps, keep_states):
        return self.program.run(self.sys, T, Ut, x0, p, substeps,
                                keep_states)

    def ensure_ready(self):
        return self.program.ensure_ready()

    def __getattr__(self, name):
        return getattr(self.program, name)


def _program(sys, compile):
    """The (cached) fused program of sys, bound to its parameters."""
    if not isinstance(sys, ct.NonlinearIOSystem):
        raise TypeError(f"sys: expected a control.NonlinearIOSystem, got "
                        f"{type(sys).__name__}")
    if compile is None:
        compiled = numba is not None
    elif compile is True or compile is False:
        if compile and numba is None:
            raise ImportError("compile=True needs numba: pip install "
                              "'flc_blocks[fast]'")
        compiled = compile
    else:
        raise TypeError(f"compile: expected True, False or None, got "
                        f"{compile!r}")
    source, builder, top = _generate(sys)
    fp = _fingerprint(source, builder, compiled)
    key = (fp, compiled) if fp else (id(sys), compiled)
    with _LOCK:
        owner, program = _PROGRAMS.get(key, (None, None))
        if program is None or (fp is None and owner is not sys):
            program = _Program(source, builder, fp, compiled)
            _PROGRAMS[key] = (None if fp else sys, program)
    return _Bound(program, sys, top.pack)
