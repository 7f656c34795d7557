"""The exported C in the simulated loop.

`c_in_the_loop` exports a loop's controller side (`flc_blocks.export.
export_c`), compiles it into a shared library, and puts it back in the loop
in place of the Python blocks it came from, as one discrete block whose
kernel calls the C through `ctypes`: numba compiles those calls into the
fast simulator's program (nopython mode calls a ctypes function pointer
directly), so `flc_blocks.simulate`, `flc_blocks.simulate_batch` and the
studies run the real code in the loop without calling back into Python
per step; without numba the same kernel runs as plain Python.

The block (states: the controller's, then ``c_phase`` and the outputs held
between samples, ``c_<output>``) runs the C at every sample: at the step
where its phase is 0 its output is ``NAME_output`` of the state and the
measurements, and its next state ``NAME_update`` with the fed signals the
loop gives it (the command after the hold, the applied input); between
samples it holds its outputs, as the target's do.  A non-finite
measurement gives non-finite outputs (so the simulator names it), and an
error code of the C raises `FloatingPointError` with the code and its
message.
"""

import ctypes
from functools import partial
import threading

import numpy as np
import control as ct

from ..realization import Kernel, as_block, block, discretize, picklable
from .side import from_loop

__all__ = ["c_in_the_loop", "plugged"]

_LIBS = {}
_LOCK = threading.Lock()


def _library(path):
    with _LOCK:
        if path not in _LIBS:
            _LIBS[path] = ctypes.CDLL(path)
        return _LIBS[path]


def _function(lib, name, n):
    fn = getattr(lib, name)
    fn.argtypes = [ctypes.c_void_p] * n
    fn.restype = ctypes.c_int
    return fn


def _cblock_make(path, name, layout, jit):
    """The kernel of the C block: ``layout`` = (NX, NM, NF, NY, substeps)
    (module notes)."""
    NX, NM, NF, NY, substeps = layout
    lib = _library(path)
    out_c = _function(lib, f"{name}_loop_output", 4)
    upd_c = _function(lib, f"{name}_loop_update", 4)
    held = NX + 1
    end = NX + 1 + NY

    @jit
    def measured(u):
        for i in range(NM):
            if not np.isfinite(u[i]):
                return False
        return True

    @jit
    def output(t, x, u, p, y):
        if not measured(u):
            for i in range(NY):
                y[i] = np.nan
        elif x[NX] == 0.0:
            code = out_c(x.ctypes, p.ctypes, u.ctypes, y.ctypes)
            if code != 0:
                raise FloatingPointError(
                    "the exported C returned error code", code)
        else:
            for i in range(NY):
                y[i] = x[held + i]

    @jit
    def update(t, x, u, p, dx):
        for i in range(end):
            dx[i] = x[i]
        if x[NX] == 0.0:
            code = out_c(x.ctypes, p.ctypes, u.ctypes, dx[held:end].ctypes)
            if code == 0:
                code = upd_c(dx.ctypes, p.ctypes, u.ctypes,
                             u[NM:NM + NF].ctypes)
            if code != 0:
                raise FloatingPointError(
                    "the exported C returned error code", code)
        dx[NX] = x[NX] + 1.0 if x[NX] + 1.0 < substeps else 0.0

    # ctypes functions have no fingerprint (flc_blocks.simulation.cache.
    # digest), so no program holding their addresses is cached on disk
    return update, output


def _cblock_x0(side, ny, *state):
    *x, _ = state
    return np.concatenate([side.initial_state(*x), np.zeros(1 + ny)])


def _cblock_rule(kernels, substeps, values):
    if values["n_hold"] != substeps:
        raise ValueError(f"n_hold: the exported C runs {substeps} step(s) "
                         f"per sample; n_hold = {values['n_hold']:g} needs a "
                         "new export")
    for kernel in kernels:
        kernel.check(values)


def _cblock(side, generated, library):
    """The block of the exported controller (module notes)."""
    g = generated
    NX, NM, NF, NY = len(g.state_labels), len(g.measured), len(g.fed), \
        len(g.outputs)
    kernels = _kernels(side.diagram)
    params = dict(g.params) | {"n_hold": float(side.substeps)}
    kernel = Kernel(partial(_cblock_make, str(library), g.name,
                            (NX, NM, NF, NY, side.substeps)),
                    params=params, x0=partial(_cblock_x0, side, NY),
                    feedthrough=True,
                    validate=partial(_cblock_rule, kernels, side.substeps))
    states = list(g.state_labels) + ["c_phase"] + [f"c_{o}" for o in
                                                   g.outputs]
    cont = block(kernel, inputs=g.measured + g.fed, outputs=g.outputs,
                 states=states, name=f"{g.name}_c")
    # the kernel's update is the next state (as flc_blocks.sample_hold's)
    sys = ct.nlsys(cont.updfcn, cont.outfcn, inputs=cont.input_labels,
                   outputs=cont.output_labels, states=cont.state_labels,
                   name=cont.name, params=dict(cont.params), dt=side.h)
    return picklable(as_block(sys, cont.kernel))


def _kernels(sys):
    if hasattr(sys, "kernel"):
        return [sys.kernel]
    if isinstance(sys, ct.InterconnectedSystem):
        return [k for s in sys.syslist for k in _kernels(s)]
    return []


def plugged(loop, side, cblock, measured, fed):
    """``loop`` with its controller blocks replaced by ``cblock``: its
    inputs ``measured + fed`` (the side's input labels) fed from where the
    controller's were, its outputs going where the controller's went;
    plant-side blocks with states of a continuous loop discretized at the
    side's h."""
    blocks, sources, leaving = side.origin
    keep = [i for i in range(len(loop.syslist)) if i not in blocks]
    in_off = np.concatenate([[0], np.cumsum([s.ninputs
                                             for s in loop.syslist])])
    out_off = np.concatenate([[0], np.cumsum([s.noutputs
                                              for s in loop.syslist])])
    rows = [r for i in keep for r in range(in_off[i], in_off[i + 1])]
    cols = [c for i in keep for c in range(out_off[i], out_off[i + 1])]
    CM, IM = np.asarray(loop.connect_map), np.asarray(loop.input_map)
    OM = np.asarray(loop.output_map)
    labels = list(side.diagram.input_labels)
    order = [labels.index(s) for s in measured + fed]
    keys = list(sources)
    nr, nc = len(rows), len(cols)
    nci, nco = cblock.ninputs, cblock.noutputs
    newCM = np.zeros((nr + nci, nc + nco))
    newCM[:nr, :nc] = CM[np.ix_(rows, cols)]
    for k, c in enumerate(leaving):
        newCM[:nr, nc + k] = CM[rows, c]
    newIM = np.zeros((nr + nci, loop.ninputs))
    newIM[:nr] = IM[rows]
    for j, src in enumerate(order):
        kind, index = keys[src]
        if kind == "out":
            newCM[nr + j, cols.index(index)] = 1.0
        else:
            newIM[nr + j, index] = 1.0
    ny = out_off[-1]
    ctrl_rows = [r for r in range(in_off[-1]) if r not in rows]
    if np.any(OM[:, ny:][:, ctrl_rows]):
        raise ValueError("loop: an output of the loop is an input of a "
                         "controller block")
    newOM = np.zeros((loop.noutputs, nc + nco + nr + nci))
    newOM[:, :nc] = OM[:, cols]
    for k, c in enumerate(leaving):
        newOM[:, nc + k] = OM[:, c]
    newOM[:, nc + nco:nc + nco + nr] = OM[:, ny:][:, rows]
    subs = []
    for i in keep:
        s = loop.syslist[i]
        if not loop.dt and s.nstates and not s.isdtime(strict=True):
            s = discretize(s, side.h)
        subs.append(s)
    first = min(blocks)
    at = sum(1 for i in keep if i < first)
    subs.insert(at, cblock)
    new = ct.InterconnectedSystem(subs, inputs=loop.input_labels,
                                  outputs=loop.output_labels,
                                  name=f"{loop.name}_c", dt=side.h,
                                  params=dict(loop.params))
    r_at = sum(s.ninputs for s in subs[:at])
    c_at = sum(s.noutputs for s in subs[:at])
    rperm = list(range(r_at)) + list(range(nr, nr + nci)) + \
        list(range(r_at, nr))
    cperm = list(range(c_at)) + list(range(nc, nc + nco)) + \
        list(range(c_at, nc))
    new.set_connect_map(newCM[np.ix_(rperm, cperm)])
    new.set_input_map(newIM[rperm])
    new.set_output_map(np.hstack([newOM[:, :nc + nco][:, cperm],
                                  newOM[:, nc + nco:][:, rperm]]))
    return picklable(new)


def c_in_the_loop(loop, *, rate, precision="double", folder=None):
    """The loop with its controller side running as the exported C.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        One of `flc_blocks.closed_loop`'s loops: sampled
        (``sample(closed_loop(kind), h, rate=rate)``, the plant side kept as it
        is) or continuous (its plant side then discretized at h = 1/rate).
    rate : float
        The controller's sample rate in Hz.
    precision : {"double", "single"}
        The C's floating-point type.
    folder : path, optional
        Where the C files and the library go (`export_c`); a temporary
        folder by default.

    Returns
    -------
    control.InterconnectedSystem
        The loop, discrete with the step h, its inputs and outputs those of
        ``loop``; its parameters include the C's (a run-time ``params``
        value reaches the C's parameter struct).

    Raises
    ------
    flc_blocks.export.CompilerNotFound
        Without a C compiler.

    Examples
    --------
    >>> import flc_blocks as fb
    >>> loop = fb.sample(fb.closed_loop("flc-bndo"), 0.001, rate=1000)
    >>> cloop = fb.c_in_the_loop(loop, rate=1000)      # compiles the C
    >>> cloop.input_labels, cloop.output_labels
    (['d'], ['x1', 'x2', 'u', 'ua', 'dhat'])
    """
    from . import build_library
    side = from_loop(loop, rate)
    generated, library = build_library(side, precision, folder)
    cblock = _cblock(side, generated, library)
    return plugged(loop, side, cblock, generated.measured, generated.fed)
