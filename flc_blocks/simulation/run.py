"""`simulate`: one run of a diagram, called as `control.input_output_response`.

The argument checks here are shared with `flc_blocks.simulation.batch`.
"""

import warnings

import numpy as np
import control as ct

from ..validation import FlcBlocksWarning, check_params, check_positive
from .ivp import check_options, solve
from .loop import ODE
from .programs import Stiff, program
from .step import Rule

__all__ = ["simulate"]

#: python-control's names and aliases of the time-response arguments
_ALIASES = {"timepts": "T", "inputs": "U", "initial_state": "X0",
            "return_states": "return_x", "evaluation_times": "t_eval"}
_HOLDS = {"linear": 0, "zoh": 1}


def simulate(sys, timepts=None, inputs=0., initial_state=0., params=None,
             ignore_errors=False, transpose=False, return_states=None,
             squeeze=None, solve_ivp_kwargs=None, evaluation_times="T", *,
             substeps=None, compile=None, input_hold="linear", outputs=None,
             **kwargs):
    """Simulate a diagram of blocks like `control.input_output_response`.

    The system runs as one program (`flc_blocks.simulation`), compiled
    with numba when it is installed: a discrete system stepped as
    python-control steps it (the two agree to rounding), a continuous one
    by classical RK4 in steps the step rule chooses from the system
    (docs/simulation.md, 'The step rule'), or by scipy's ``solve_ivp`` on
    the compiled program when a method or tolerances are given.

    Parameters
    ----------
    sys : control.NonlinearIOSystem or list of them
        A block of this toolbox, a `control.StateSpace`, a discrete
        realization made by `flc_blocks.discretize`, any other
        `control.NonlinearIOSystem`, or an interconnect of these (nested to
        any depth).  A block without a kernel (a plain ``updfcn`` /
        ``outfcn``) is called back in Python at every evaluation, with a
        `flc_blocks.FlcBlocksWarning` of the cost.  A list of systems gives
        a `control.TimeResponseList` of their responses, as
        python-control does.
    timepts : array_like
        Increasing time points (alias ``T``); evenly spaced with step
        ``sys.dt`` for a discrete system.
    inputs : array_like, list or number, optional
        Inputs at the time points (alias ``U``), as for
        `control.input_output_response`: shape ``(ninputs, len(T))``, a 1-D
        array for a single input, a number, or a list of per-input rows or
        numbers.
    initial_state : array_like, list or number, optional
        Initial state (alias ``X0``).  A list is flattened and concatenated
        (``[[1, 1], -5]``); a shorter state is padded with zeros, with a
        warning when its last value is not zero, as python-control does.
    params : dict, optional
        Parameter values, merged into every block's parameters exactly as
        python-control merges them, and checked by each kernel's rules.
    ignore_errors : bool, optional
        False (default): a numerical fault raises.  True: return the
        response up to the fault, with ``success`` False and the fault in
        ``message``, as python-control does with a failing solver.
    transpose, squeeze : optional
        As for `control.input_output_response`.
    return_states : bool, optional
        (alias ``return_x``) None (default): keep the states, as
        python-control does (``resp.states``, ``resp.x``), the response
        unpacking as ``t, y``; True: the same, unpacking as ``t, y, x``;
        False: a memory-lean run that keeps only the outputs
        (``resp.states`` raises `AttributeError`, ``resp.x`` is None).
    solve_ivp_kwargs : dict, optional
        python-control's solver options, for continuous systems:
        ``{"max_step": h}`` alone bounds fixed-step RK4's step; any other
        option of `scipy.integrate.solve_ivp`'s methods (``rtol``,
        ``atol``, ``first_step``, ``min_step``, ``jac``, ...) or a
        ``solve_ivp_method`` ("RK45", "RK23", "DOP853", "Radau", "BDF",
        "LSODA"; "RK45" where only options are given, as python-control)
        runs ``solve_ivp`` on the compiled program, with python-control's
        input interpolation and its outputs at ``T`` (the response's
        ``solver_stats``: ``nfev``, ``njev``, ``nlu``).  An unknown method
        or option raises `ValueError` naming it.  Discrete systems ignore
        them, as python-control does.
    evaluation_times : array_like, optional
        Times of the response (alias ``t_eval``) (default: ``timepts``).
        Continuous: within ``[T[0], T[-1]]``, integrated on the union of
        both grids.  Discrete: the grid the system is stepped on, inputs
        interpolated from ``timepts``, as python-control does.
    substeps : int, optional
        At least this many RK4 steps per interval of ``T`` (continuous
        systems only); by default the step rule chooses the step
        (docs/simulation.md, 'The step rule').
    compile : bool or {"tables", "fused"}, optional
        Compile with numba (True), run the same program as plain Python
        (False), or compile when numba is installed (None, the default),
        the tier by docs/simulation.md, 'Tiers'; "tables" or "fused" asks
        for one (numba needed).  All give the same numbers (bit for bit where
        a model's functions round as numba's: docs/simulation.md).
    input_hold : {"linear", "zoh"}, optional
        A continuous system's input between samples: interpolated linearly
        (default, as python-control) or held at the sample (zero-order
        hold) (docs/deviations.md, 'Inputs between samples').  A discrete
        system sees its inputs only at the samples.
    outputs : list of str, optional
        The outputs kept (default: all), a memory-lean run: the states are
        not kept unless ``return_states=True``.
    **kwargs
        python-control's aliases, ``T``, ``U``, ``X0``, ``return_x``,
        ``t_eval``, and ``solve_ivp_method`` (or ``method``); any other
        keyword raises `TypeError`.

    Returns
    -------
    control.TimeResponseData or control.TimeResponseList
        With the system's input, output and state names, as
        `control.input_output_response` returns it (a list for a list of
        systems).

    Raises
    ------
    FloatingPointError
        If a kernel raises it, or a state or output becomes non-finite
        (with the time and the signal), unless ``ignore_errors``.
    KeyboardInterrupt
        On Ctrl-C, within a fraction of a second (the run returns to Python
        between chunks of a few thousand steps).
    ValueError, TypeError
        For bad arguments (named in the message), bad parameter values,
        unsupported blocks or algebraic loops.

    Examples
    --------
    >>> import flc_blocks as fb
    >>> loop = fb.sample(fb.closed_loop("flc"), 0.001)
    >>> T = fb.paper_time(1.0, 0.001)
    >>> resp = simulate(loop, T, 0.0, fb.initial_state(loop, 1.0, 1.0), compile=False)
    >>> round(float(resp.outputs["x1"][-1]), 6)
    0.726001

    The python-control call, by keyword:

    >>> t, y, x = simulate(loop, timepts=T, initial_state=[1, 1],
    ...                    return_x=True, compile=False)
    >>> x.shape
    (2, 1001)
    """
    T, U, X0, return_states, t_eval = _aliases(
        kwargs, timepts, inputs, initial_state, return_states,
        evaluation_times)
    if isinstance(sys, (list, tuple)):
        return ct.TimeResponseList([simulate(
            one, T, U, X0, params, ignore_errors, transpose, return_states,
            squeeze, solve_ivp_kwargs, t_eval, substeps=substeps,
            compile=compile, input_hold=input_hold, outputs=outputs,
            **kwargs) for one in sys])
    method = kwargs.pop("solve_ivp_method", None)
    if "method" in kwargs:
        if method is not None:
            raise ValueError("solve_ivp_method: given twice (as method)")
        method = kwargs.pop("method")
    if kwargs:
        raise TypeError(f"simulate: unrecognized keyword(s) "
                        f"{sorted(kwargs)}")
    if not isinstance(sys, ct.NonlinearIOSystem):
        raise TypeError(f"sys: expected a control.NonlinearIOSystem, got "
                        f"{type(sys).__name__}")
    check_params(sys, params)
    method, options = check_options(method, solve_ivp_kwargs)
    continuous = not sys.isdtime(strict=True) and sys.nstates > 0
    max_step = None
    if continuous and method is None and set(options) <= {"max_step"}:
        max_step = options.pop("max_step", None)     # RK4's maximum step
        if max_step is not None:
            max_step = check_positive("solve_ivp_kwargs['max_step']",
                                      max_step)
    solver = continuous and (method is not None or bool(options))
    if solver and substeps is not None:
        raise ValueError("substeps: fixed-step RK4's; scipy's solvers "
                         "choose their own steps (max_step bounds them)")
    prog = program(sys, compile)
    hold = check_hold(input_hold)
    T = check_times(sys, T)
    U = check_inputs(sys, T, U)
    x0 = check_state(sys, X0)
    packed = prog.pack(params)
    substeps = check_substeps(sys, substeps)
    T, U, pick = _evaluation(sys, T, U, t_eval, hold)
    sel, labels = check_outputs(sys, outputs)
    keep = return_states or (return_states is None and outputs is None)
    if solver:
        Y, X, steps, error, stats = solve(prog, T, U, x0, packed, hold, sel,
                                          keep, method, options)
    else:
        stats = None
        Y, X, steps, error = integrate(sys, prog, T, U, x0, packed, substeps,
                                       max_step, hold, sel, keep)
    if error is not None and not ignore_errors:
        raise error
    if pick is not None:
        pick = pick[pick < steps] if error is not None else pick
        T, U, Y = T[pick], U[:, pick], Y[:, pick]
        X = X[:, pick] if X is not None else None
    elif error is not None:
        T, U, Y = T[:steps], U[:, :steps], Y[:, :steps]
        X = X[:, :steps] if X is not None else None
    resp = response(sys, T, Y, X, U, params, labels,
                    transpose=transpose, return_x=bool(return_states),
                    squeeze=squeeze, error=error)
    if stats is not None:
        resp.solver_stats = stats
    return resp


def integrate(sys, bound, T, U, x0, packed, substeps, max_step, hold, sel,
              keep, stop=None):
    """One run by fixed-step RK4 (or a discrete system's steps), the step
    by `flc_blocks.simulation.step.Rule`, in chunks
    (`flc_blocks.simulation.programs`); ``(Y, X, samples done, error)``.
    Where the system is too stiff for RK4 on its grid at the start, no
    sample is done and the error is the rule's one line; a run that
    becomes so later stops there with that error, its outputs up to there
    kept (the caller raises it, or with ``ignore_errors`` returns them)."""
    n, nx = T.size, sys.nstates
    Y = np.empty((sel.size, n))
    X = np.empty((nx, n if keep else 0))
    x = x0.copy()
    rule = Rule(sys, bound, T, packed, substeps, max_step) \
        if bound.program.mode == ODE else None
    substeps, opts = substeps or 1, np.array([np.inf])
    if rule is not None:
        substeps, opts[0], stiff = rule.start(T[0], x, U[:, 0], bound.trial(
            T, U, packed, 0, substeps, hold))
        if stiff is not None:
            return Y[:, :0], X[:, :0] if keep else None, 0, \
                FloatingPointError(stiff)
    done, error = bound.execute(
        T, U, x, packed, 0, n, substeps, hold, sel, Y, X, opts, stop,
        retry=rule, span=None if rule is None else rule.span)
    if isinstance(error, Stiff):
        error = FloatingPointError(error.args[0])
    return Y, X if keep else None, done, error


class Response(ct.TimeResponseData):
    """A `control.TimeResponseData` whose ``states`` say when they were not
    kept (a memory-lean run: ``return_states=False`` or ``outputs=``)."""

    lean = False            # states not kept, though the system has some

    @property
    def states(self):
        if self.lean:
            raise AttributeError("states: not kept (a memory-lean run); "
                                 "simulate without return_states=False or "
                                 "outputs=, or with return_states=True")
        return ct.TimeResponseData.states.fget(self)


def response(sys, T, Y, X, U, params, output_labels, error=None, **kw):
    """The `control.TimeResponseData` of a run, holding the arrays given
    (python-control's constructor copies them; here it checks the shapes
    on the first time point and the full arrays are then put in place).
    A system without states has none (None), as python-control's."""
    if X is not None and X.shape[0] == 0:
        X = None
    resp = Response(
        T[:1], Y[:, :1], None if X is None else X[:, :1], U[:, :1],
        params=params, issiso=sys.issiso(),
        output_labels=list(output_labels), input_labels=sys.input_labels,
        state_labels=sys.state_labels if X is not None else None,
        sysname=sys.name, title="Input/output response for " + sys.name,
        success=error is None, message=None if error is None else
        str(error), **kw)
    resp.t, resp.y, resp.u = T, Y, U
    if X is not None:
        resp.x = X
    resp.lean = X is None and sys.nstates > 0
    return resp


def _aliases(kwargs, timepts, inputs, initial_state, return_states,
             evaluation_times):
    given = {"timepts": timepts, "inputs": inputs,
             "initial_state": initial_state, "return_states": return_states,
             "evaluation_times": evaluation_times}
    defaults = {"timepts": None, "inputs": 0., "initial_state": 0.,
                "return_states": None, "evaluation_times": "T"}
    for name, alias in _ALIASES.items():
        if alias in kwargs:
            value = kwargs.pop(alias)
            if not _same(given[name], defaults[name]):
                raise TypeError(f"simulate: {name} and its alias {alias} "
                                "both given")
            given[name] = value
    if given["timepts"] is None:
        raise TypeError("simulate: timepts (or T) is required")
    return tuple(given[k] for k in ("timepts", "inputs", "initial_state",
                                    "return_states", "evaluation_times"))


def _same(value, default):
    return value is default or (isinstance(value, (str, float, bool))
                                and type(value) is type(default)
                                and value == default)


def _evaluation(sys, T, U, t_eval, hold):
    """The grid to run on, its inputs, and the columns to return."""
    if isinstance(t_eval, str) and t_eval == "T":
        return T, U, None
    if t_eval is None:
        return T, U, None
    te = np.asarray(t_eval, dtype=float).ravel()
    if te.size < 1 or not np.all(np.isfinite(te)) or np.any(np.diff(te)
                                                             <= 0):
        raise ValueError("evaluation_times: expected finite, increasing "
                         "times")
    if sys.isdtime(strict=True):
        # as python-control: step on t_eval, inputs read from (T, U)
        check_times(sys, te if te.size > 1 else np.append(te, te + (
            sys.dt if sys.dt is not True else 1.0)))
        return te, np.ascontiguousarray(interpolate(T, U, te, hold)), None
    if te[0] < T[0] - 1e-12 * abs(T[-1]) or te[-1] > T[-1] * (1 + 1e-12) \
            + 1e-12:
        raise ValueError(f"evaluation_times: must lie within [T[0], T[-1]] "
                         f"= [{T[0]:g}, {T[-1]:g}]")
    # times within rounding of a sample are that sample
    near = np.searchsorted(T, te)
    for i, t in enumerate(te):
        for j in (near[i] - 1, near[i]):
            if 0 <= j < T.size and abs(T[j] - t) <= 1e-12 * max(1.0,
                                                                abs(t)):
                te[i] = T[j]
    grid = np.union1d(T, te)
    Ug = np.ascontiguousarray(interpolate(T, U, grid, hold))
    return grid, Ug, np.searchsorted(grid, te)


def interpolate(T, U, t, hold):
    """U (ninputs, len(T)) at the times t: python-control's linear
    interpolation (extrapolating at the ends) or the held sample."""
    if hold:
        idx = np.clip(np.searchsorted(T, t, side="right") - 1, 0,
                      T.size - 1)
        return U[:, idx]
    idx = np.clip(np.searchsorted(T, t, side="left"), 1, T.size - 1)
    frac = (t - T[idx - 1]) / (T[idx] - T[idx - 1])
    return U[:, idx - 1] * (1.0 - frac) + U[:, idx] * frac


# ------------------------------------------------------ argument checking


def check_hold(input_hold):
    if input_hold not in _HOLDS:
        raise ValueError(f"input_hold: expected 'linear' or 'zoh', got "
                         f"{input_hold!r}")
    return _HOLDS[input_hold]


def check_times(sys, T):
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


def check_inputs(sys, T, U, name="U"):
    """Inputs as a C-contiguous (ninputs, len(T)) array, read as
    python-control reads U."""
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
    return np.ascontiguousarray(U)


def check_state(sys, X0, name="X0"):
    """The initial state as python-control's _process_vector_argument
    reads it: a list flattened and concatenated, a number repeated, an
    array flattened; padded with zeros (warning when the last value given
    is not zero)."""
    n = sys.nstates
    if isinstance(X0, (tuple, list)):
        parts = [np.asarray(v, dtype=float).reshape(-1) for v in X0]
        x0 = np.concatenate(parts) if parts else np.zeros(0)
    elif np.isscalar(X0):
        try:
            x0 = np.full(n, float(X0))
        except (TypeError, ValueError):
            raise TypeError(f"{name}: expected numbers, got {X0!r}") \
                from None
    else:
        x0 = np.asarray(X0, dtype=float).reshape(-1)
    if x0.size > n:
        raise ValueError(f"{name}: {x0.size} values for {n} states "
                         f"{sys.state_labels}")
    if not np.all(np.isfinite(x0)):
        raise ValueError(f"{name}: initial state must be finite, got {x0}")
    if x0.size < n:
        if x0.size and x0[-1] != 0:
            warnings.warn(f"{name} too short; padding with zeros "
                          f"(python-control's warning, a UserWarning)",
                          FlcBlocksWarning, stacklevel=3)
        x0 = np.concatenate([x0, np.zeros(n - x0.size)])
    return np.ascontiguousarray(x0)


def check_outputs(sys, outputs):
    """Indices and names of the outputs kept (all by default)."""
    if outputs is None:
        return np.arange(sys.noutputs, dtype=np.int64), sys.output_labels
    if isinstance(outputs, str):
        outputs = [outputs]
    sel = []
    for name in outputs:
        if name not in sys.output_labels:
            raise ValueError(f"outputs: '{name}' is not an output of "
                             f"'{sys.name}' ({sys.output_labels})")
        sel.append(sys.output_labels.index(name))
    return np.array(sel, dtype=np.int64), list(outputs)


def check_substeps(sys, substeps):
    if substeps is None:
        return None
    if isinstance(substeps, bool) or not isinstance(substeps, (int,
                                                               np.integer)) \
            or substeps < 1:
        raise ValueError(f"substeps: must be a positive integer, got "
                         f"{substeps!r}")
    if substeps != 1 and sys.isdtime(strict=True):
        raise ValueError("substeps: only continuous systems take substeps; "
                         f"'{sys.name}' is discrete (dt = {sys.dt})")
    return int(substeps)
