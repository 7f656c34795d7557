"""Blocks from equations written once, in continuous or discrete time.

Every block of the toolbox keeps its equations in one `Kernel`: a function
``make(jit)`` returning ``(update, output)``, two plain functions
``update(t, x, u, p, dx)`` and ``output(t, x, u, p, y)`` that write the
derivative into ``dx`` and the output into ``y``, where ``p`` holds the
block's parameters as a float array in the order of ``Kernel.params``; and
optionally a third, ``both``, that computes the two together.  `block` wraps
a kernel as a `control.NonlinearIOSystem` (allocating the arrays that
python-control expects returned); the fast simulator (`flc_blocks.simulate`)
builds the very same functions again with ``jit=numba.njit`` and lets them
write straight into its own arrays, so a compiled step allocates nothing
for them.

A discrete realization is made by `discretize`: the classical fourth-order
Runge-Kutta step of the continuous dynamics, inputs held over the step
(zero-order hold).  It applies to single blocks and to whole interconnects
alike, so a diagram with a fast inner loop (the SLDO) is discretized as one
block and keeps no one-step delay inside that loop (NOTES item 2).
"""

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import control as ct

from .validation import check_dt

__all__ = ["Kernel", "block", "discretize", "initial_state", "no_jit",
           "rk4_step"]


def no_jit(fn):
    """Identity 'compiler': the kernels run as plain Python."""
    return fn


@dataclass(frozen=True)
class Kernel:
    """The equations of one block.

    Parameters
    ----------
    make : callable
        ``make(jit) -> (update, output)`` or ``(update, output, both)``;
        ``update`` is None for a static block.  ``update(t, x, u, p, dx)``
        writes the state derivative into ``dx``, ``output(t, x, u, p, y)``
        the output into ``y``; both write every entry (the arrays may hold
        stale values) and return nothing.  The optional
        ``both(t, x, u, p, y, dx)`` does the two at once, with the same
        values, computing what they share once; give it only when they share
        work worth saving, and write the equations once, in helpers that all
        three call.
    params : dict
        Parameter names and values, in the order in which ``p`` holds them.
    x0 : callable, optional
        ``x0(x1, x2, params) -> ndarray``: the block's initial state when the
        plant starts at ``(x1, x2)``.  Defaults to zeros.
    feedthrough : bool
        Whether the output depends on the input (used to order evaluation).
    """
    make: Callable
    params: dict = field(default_factory=dict)
    x0: Callable | None = None
    feedthrough: bool = True

    def functions(self, jit):
        """``(update, output, both)`` of ``make(jit)``; ``both`` is None
        when the kernel gives no fast path."""
        made = tuple(self.make(jit))
        if len(made) not in (2, 3):
            raise TypeError(f"Kernel.make must return (update, output) or "
                            f"(update, output, both), got {len(made)} "
                            "functions")
        return made if len(made) == 3 else made + (None,)


def _pack(params, names):
    return np.array([params[k] for k in names], dtype=float)


def _guarded(fn, name, what, labels):
    """The kernel function ``fn`` (writing into an array) as python-control
    calls it (returning one), naming the block, the time and the signal of
    a numerical fault.

    A kernel's own `FloatingPointError` (b(x) vanishing) is re-raised with
    the block and the time; a non-finite result (``what`` = 'output' or
    'derivative', of the signals ``labels``) raises one, rather than letting
    NaN or inf flow on into the diagram and the response.  The array starts
    as NaN, so an entry the kernel forgets to write raises here too.
    """
    def call(t, x, u, p):
        value = np.full(len(labels), np.nan)
        try:
            fn(t, x, u, p, value)
        except FloatingPointError as err:
            raise FloatingPointError(
                f"block '{name}' at t = {t:.6g} s: {err.args[0]}"
                + (f" {err.args[1:]}" if len(err.args) > 1 else "")) from err
        bad = ~np.isfinite(value)
        if bad.any():
            k = int(np.argmax(bad))
            raise FloatingPointError(
                f"block '{name}' at t = {t:.6g} s: non-finite {what} of "
                f"'{labels[k]}' ({value[k]}) from state {list(x)} and input "
                f"{list(u)}")
        return value
    return call


def block(kernel, *, inputs, outputs, states=(), name, dt=0, **kwargs):
    """Wrap a kernel as a `control.NonlinearIOSystem` with named signals.

    Parameters
    ----------
    kernel : Kernel
        The block's equations.
    inputs, outputs, states : list of str
        Signal names (no states for a static block).
    name : str
        The block's name in a diagram.
    dt : float
        0 gives the continuous block, > 0 its discrete realization by
        `discretize`.
    **kwargs
        Passed to `control.nlsys`, which rejects unknown ones.

    Examples
    --------
    A gain y = k u, its one equation writing into the array it is given:

    >>> def make(jit):
    ...     @jit
    ...     def output(t, x, u, p, y):
    ...         y[0] = p[0] * u[0]
    ...     return None, output
    >>> gain = block(Kernel(make, params={"k": 2.0}), inputs=["a"],
    ...              outputs=["b"], name="gain")
    >>> gain.output(0.0, [], [1.5]).tolist()
    [3.0]
    """
    dt = check_dt(dt)
    update, output, _ = kernel.functions(no_jit)
    names = tuple(kernel.params)
    output = _guarded(output, name, "output", list(outputs))

    def outfcn(t, x, u, params):
        return output(t, x, u, _pack(params, names))

    updfcn = None
    if update is not None:
        update = _guarded(update, name, "derivative", list(states))

        def updfcn(t, x, u, params):
            return update(t, x, u, _pack(params, names))

    sys = ct.nlsys(updfcn, outfcn, inputs=list(inputs), outputs=list(outputs),
                   states=list(states) if states else None, name=name,
                   params=dict(kernel.params), dt=0 if states else None,
                   **kwargs)
    sys.kernel = kernel
    return discretize(sys, dt) if dt else sys


def rk4_step(f, dt):
    """One classical Runge-Kutta step ``x -> x(t + dt)`` of ``x' = f(t, x)``."""
    def step(t, x):
        k1 = f(t, x)
        k2 = f(t + dt / 2, x + dt / 2 * k1)
        k3 = f(t + dt / 2, x + dt / 2 * k2)
        k4 = f(t + dt, x + dt * k3)
        return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return step


def discretize(sys, dt):
    """Discrete realization of a continuous system with sample time ``dt``.

    .. math:: x_{k+1} = \\mathrm{RK4}_{dt}(x_k;\\ u_k \\text{ held}), \\qquad
              y_k = g(x_k, u_k)

    The result keeps the names of inputs, outputs, states and parameters, and
    remembers its continuous system as ``.continuous``.
    """
    dt = check_dt(dt)
    if dt == 0:
        raise ValueError("dt: discretize needs a sample time dt > 0")
    if sys.isdtime(strict=True):
        raise ValueError(f"sys: '{sys.name}' is already discrete "
                         f"(dt = {sys.dt})")

    def outfcn(t, x, u, params):
        sys._update_params(params)
        return sys._out(t, x, u)

    updfcn = None
    if sys.nstates:
        def updfcn(t, x, u, params):
            sys._update_params(params)
            return rk4_step(lambda s, z: sys._rhs(s, z, u), dt)(t, x)

    dsys = ct.nlsys(updfcn, outfcn, inputs=sys.input_labels,
                    outputs=sys.output_labels,
                    states=sys.state_labels if sys.nstates else None,
                    name=sys.name, params=dict(sys.params), dt=dt)
    dsys.continuous = sys
    return dsys


def initial_state(sys, x1, x2):
    """Initial state of a block or diagram when the plant starts at (x1, x2).

    Each block places its own states (the BNDO so that dhat(0) = 0, NOTES
    item 9; the learner at its documented initial values); interconnects
    concatenate their blocks' states in python-control's order.
    """
    if hasattr(sys, "continuous"):
        return initial_state(sys.continuous, x1, x2)
    if hasattr(sys, "kernel"):
        if sys.kernel.x0 is None:
            return np.zeros(sys.nstates)
        return np.asarray(sys.kernel.x0(x1, x2, sys.params), dtype=float)
    if isinstance(sys, ct.InterconnectedSystem):
        parts = [initial_state(s, x1, x2) for s in sys.syslist]
        return np.concatenate(parts) if parts else np.zeros(0)
    return np.zeros(sys.nstates)
