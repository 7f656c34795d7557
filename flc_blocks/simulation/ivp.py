"""The solver path: `scipy.integrate.solve_ivp` on a program's own
derivative.

Where a run asks for scipy's solvers (``solve_ivp_method``, or tolerances
in ``solve_ivp_kwargs``), or the step rule finds a system too stiff for
RK4 on its grid (`flc_blocks.simulation.step`), `solve` integrates it as
`control.input_output_response` does: ``solve_ivp`` from ``T[0]`` to
``T[-1]`` with the input interpolated linearly between samples (or held),
the states at ``T`` (``t_eval``), the outputs computed there.  The
derivative and the outputs are the compiled program's (its run loop's
probe, `flc_blocks.simulation.loop`), so a step costs scipy's own
overhead and a call of the compiled loop, not a Python evaluation of the
diagram.

`check_options` accepts the options scipy's methods take and refuses any
other key by name: a misspelt option never changes the solver silently.
"""

from bisect import bisect_left, bisect_right

import numpy as np
from scipy.integrate import solve_ivp

from ..validation import check_finite, check_positive

__all__ = ["solve", "check_options", "METHODS", "OPTIONS"]

#: scipy's solve_ivp methods
METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
#: the options of solve_ivp's methods (scipy.integrate.solve_ivp); a
#: method warns of those it does not use
OPTIONS = ("rtol", "atol", "max_step", "first_step", "min_step", "jac",
           "jac_sparsity", "lband", "uband", "vectorized")


def check_options(method, solve_ivp_kwargs):
    """``(method, options)`` from python-control's solver arguments; a
    ``"method"`` key counts as the method.  Raises `ValueError` naming an
    unknown method or option."""
    kw = dict(solve_ivp_kwargs or {})
    if "method" in kw:
        if method is not None:
            raise ValueError("solve_ivp_method: given twice (and in "
                             "solve_ivp_kwargs)")
        method = kw.pop("method")
    if method is not None and method not in METHODS:
        raise ValueError(f"solve_ivp_method: {method!r} is not a solve_ivp "
                         f"method; one of {list(METHODS)}")
    unknown = sorted(set(kw) - set(OPTIONS))
    if unknown:
        raise ValueError(f"solve_ivp_kwargs: unknown option(s) {unknown}; "
                         f"scipy's solve_ivp takes {list(OPTIONS)}")
    for key in ("rtol", "max_step", "first_step", "atol", "min_step"):
        value = kw.get(key)
        if value is None or np.ndim(value):
            continue
        name = f"solve_ivp_kwargs['{key}']"
        if key in ("atol", "min_step"):
            if check_finite(name, value) < 0:
                raise ValueError(f"{name}: must be >= 0, got {value}")
        elif not (key == "max_step" and value == np.inf):
            check_positive(name, value)
    return method, kw


def solve(bound, T, U, x0, packed, hold, sel, keep, method, options):
    """Integrate from ``T[0]`` with scipy; return ``(Y, X, done, error,
    stats)`` as the RK4 path does (``stats``: solve_ivp's ``nfev``,
    ``njev``, ``nlu``)."""
    times, columns = T.tolist(), list(U.T)

    def inputs(t):
        if hold:
            j = min(max(bisect_right(times, t) - 1, 0), T.size - 1)
            return columns[j]
        j = min(max(bisect_left(times, t), 1), T.size - 1)
        frac = (t - times[j - 1]) / (times[j] - times[j - 1])
        return columns[j - 1] * (1.0 - frac) + columns[j] * frac

    f = bound.rates(packed)

    def rates(t, x):
        return f(t, x, inputs(t))

    with np.errstate(all="ignore"):
        sol = solve_ivp(rates, (T[0], T[-1]), x0, method=method or "RK45",
                        t_eval=T, **options)
    X = np.ascontiguousarray(sol.y)
    done = X.shape[1]
    error = None
    if sol.status < 0:
        error = FloatingPointError(
            f"simulate: solve_ivp ({method}) on '{bound.sys.name}' failed "
            f"near t = {T[max(done - 1, 0)]:.6g} s: {sol.message}")
    Y, _, ok, fault = bound.probe(T[:done], X, U[:, :done], packed, sel)
    if fault is not None:
        error, done = fault, ok
    stats = {"nfev": int(sol.nfev), "njev": int(sol.njev),
             "nlu": int(sol.nlu)}
    return Y, X if keep else None, done, error, stats
