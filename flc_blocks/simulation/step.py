"""The internal step of a continuous run: the step rule of
docs/simulation.md ('The step rule'), where it is stated.

`Rule` chooses the maximum RK4 step of a run from the eigenvalues of the
system's linearization (`Rule.modes`: central differences of the compiled
derivative) so that every decaying or undamped mode lies within `MARGIN`
of RK4's stability region (`stability_radius`), with the accuracy limit
`ACCURACY` on grids coarser than `FINEST_DEFAULT`; finds a system too
stiff for explicit steps where that takes more than `STIFF` steps an
interval (the run is refused, or stopped, with one line); confirms a
stiff start,
and chooses the step again after a fault, by one step against two half
steps (`Rule.settle`); and warns of a forced step that does not fit.
"""

import warnings

import numpy as np

from ..validation import FlcBlocksWarning
from .programs import outside

__all__ = ["Rule", "rk4_growth", "stability_radius", "ACCURACY",
           "FINEST_DEFAULT", "MARGIN", "STIFF", "INACCURATE"]

#: h * max |lambda| of the default step on grids coarser than 1 ms
ACCURACY = 0.25
#: the finest default step of the accuracy rule (s): the paper's sampling
FINEST_DEFAULT = 1e-3
#: the fraction of RK4's stability boundary a default step may reach
MARGIN = 0.5
#: RK4 steps in one interval of T beyond which a system is stiff there
STIFF = 100
#: h * max |lambda| above which a forced step is reported inaccurate
INACCURATE = 1.0
#: relative and absolute agreement of one RK4 step and two half steps in
#: each state, when a run is stepped again after a fault
AGREE, AGREE_ABS = 1e-6, 1e-9
#: the same at the start, where the linearization says the system is stiff:
#: a step beyond the stability region misses it by orders of magnitude
START_AGREE = 1e-2
#: relative finite-difference step of the linearization
_EPS = 1e-6


def rk4_growth(z):
    """RK4's growth factor :math:`R(z)` a step for :math:`x' = \\lambda x`,
    :math:`z = h\\lambda`.

    Examples
    --------
    >>> round(abs(rk4_growth(-2.785)), 3)
    1.0
    """
    return 1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24


def stability_radius(theta):
    """The distance from 0 to the boundary of RK4's stability region in the
    directions ``theta`` (radians): the first crossing of a scan in steps
    of 1/16, refined by bisection to 1e-9.

    Examples
    --------
    >>> stability_radius(np.array([np.pi, np.pi / 2])).round(3).tolist()
    [2.785, 2.828]
    """
    theta = np.atleast_1d(np.asarray(theta, dtype=float))
    ray = np.exp(1j * theta)[:, None]
    r = np.linspace(0.0, 4.0, 65)
    grows = np.abs(rk4_growth(ray * r[1:])) > 1 + 1e-12
    first = np.where(grows.any(axis=1), grows.argmax(axis=1) + 1, r.size - 1)
    lo, hi = r[first - 1], r[first]
    for _ in range(30):
        mid = (lo + hi) / 2
        out = np.abs(rk4_growth(ray[:, 0] * mid)) > 1 + 1e-12
        lo, hi = np.where(out, lo, mid), np.where(out, mid, hi)
    return lo


#: the smallest distance from 0 to the boundary of RK4's stability region
#: in the left half-plane (at 0.682 pi; `stability_radius`)
_NEAREST = 2.615


def _stable_step(lam, span):
    """The longest step with every decaying or undamped mode in RK4's
    stability region, or inf where each fits with a step of MARGIN times
    it at a step of ``span`` (the others need no closer look)."""
    lam = lam[(lam.real <= 1e-9 * np.abs(lam))
              & (np.abs(lam) * span > MARGIN * _NEAREST)]
    if not lam.size:
        return np.inf, None
    h = stability_radius(np.angle(lam)) / np.abs(lam)
    return float(h.min()), lam[np.argmin(h)]


class Rule:
    """The step rule of one run (module docstring).

    ``bound`` is the run's program (`flc_blocks.simulation.programs.Bound`)
    and ``packed`` its parameters; ``substeps`` and ``max_step`` as the
    caller gave them (None: the default step).
    """

    def __init__(self, sys, bound, T, packed, substeps, max_step):
        self.sys, self.bound, self.packed = sys, bound, packed
        self.forced = substeps is not None or max_step is not None
        self.substeps = 1 if substeps is None else substeps
        self.span = float(np.max(np.diff(T)))
        self.max_step = np.inf if max_step is None else max_step

    def modes(self, t, x, u):
        """The eigenvalues of the linearization at one point, or None where
        it cannot be evaluated (a kernel's fault, a non-finite value)."""
        n = x.size
        if not n:
            return np.zeros(0)
        if not np.all(np.isfinite(x)):
            return None
        e = _EPS * np.maximum(1.0, np.abs(x))
        X = np.repeat(x[:, None], 2 * n, axis=1)
        X[np.arange(n), np.arange(n)] += e
        X[np.arange(n), n + np.arange(n)] -= e
        U = np.repeat(np.asarray(u, dtype=float)[:, None], 2 * n, axis=1)
        with np.errstate(all="ignore"):
            try:
                _, D, _, error = self.bound.probe(
                    np.full(2 * n, float(t)), X, U, self.packed,
                    np.zeros(0, dtype=np.int64))
            except (FloatingPointError, ZeroDivisionError, ValueError):
                return None
            if error is not None:
                return None
            J = (D[:, :n] - D[:, n:]) / (2 * e)
        if not np.all(np.isfinite(J)):
            return None
        return np.linalg.eigvals(J)

    def start(self, t, x, u, trial):
        """``(substeps, max_step, stiff)`` at the initial point: ``stiff``
        the one line refusing the run where it is too stiff for RK4.
        Where the linearization says the system is stiff, the first
        interval decides (`settle`): a mode the linearization of a
        switching block shows (a projection, a smoothed sign at 0) that
        RK4 steps settle on is not stiffness.  ``trial`` as for
        `again`."""
        lam = self.modes(t, x, u)
        if self.forced:
            if lam is not None:
                self._check_forced(lam)
            return self.substeps, self.max_step, None
        step, stiff = self.choose(t, lam)
        if stiff is not None:
            found, too_stiff = self.settle(self.span, x, trial, START_AGREE)
            if not too_stiff:
                step, stiff = found, None
            self.max_step = step
        return self.substeps, step, stiff

    def choose(self, t, lam):
        """``(max_step, stiff)`` by the default rule for the modes ``lam``
        at time t (unchanged where they are unknown)."""
        if lam is None:
            return self.max_step, None
        fast = float(np.max(np.abs(lam))) if lam.size else 0.0
        step = np.inf
        if self.span > FINEST_DEFAULT * (1 + 1e-9) and fast > 0:
            step = max(ACCURACY / fast, FINEST_DEFAULT)
        stable, mode = _stable_step(lam, self.span)
        step = min(step, MARGIN * stable)
        self.max_step = step
        if self.span / step > STIFF:
            return step, (
                f"simulate: '{self.sys.name}': the mode {mode:.4g} of its "
                f"linearization at t = {t:.6g} s needs RK4 steps under "
                f"{stable:.3g} s ({int(np.ceil(self.span / step))} in an "
                "interval of T): too stiff for explicit steps on this grid; "
                "simulate it with solve_ivp_method='LSODA' (or 'Radau'), or "
                "force the steps with solve_ivp_kwargs={'max_step': h}")
        return step, None

    def settle(self, first, x, trial, agree=None):
        """``(step, too_stiff)``: ``first`` halved until one RK4 step of it
        and two of half of it agree over an interval to ``agree`` (default
        `AGREE`; relative, in each state, and `AGREE_ABS`), too stiff where
        that would take
        more than `STIFF` steps; where every trial faults, ``(first,
        False)`` (a divergence of the system's own, for the run to
        report).  ``trial(h, x)`` is the state at the interval's end in
        steps of at most h, or None at a fault."""
        agree = AGREE if agree is None else agree
        step, settled = first, False
        while self.span / step <= STIFF:
            h = min(step, self.span)
            one, two = trial(h, x), trial(h / 2, x)
            if one is not None and two is not None:
                settled = True
                if np.all(np.abs(one - two) <= agree * np.abs(two)
                          + AGREE_ABS):
                    return h, False
            step = h / 2
        return (step, True) if settled else (first, False)

    def again(self, t, x, u, trial):
        """``(max_step, stiff)`` for one interval of a run stepped again
        after a fault (module docstring): the rule's step at its start, as
        `settle` finds it; where the linearization there says the system
        is stiff, it is (the fault is the evidence); ``stiff`` the error's
        text where it is too stiff."""
        lam = self.modes(t, x, u)
        step, stiff = self.choose(t, lam)
        too_stiff = stiff is not None
        if not too_stiff:
            step, too_stiff = self.settle(min(step, self.span), x, trial)
        if not too_stiff:
            return step, None
        mode = _stable_step(lam, self.span)[1] if lam is not None else None
        return step, (
            f"simulate: '{self.sys.name}': near t = {t:.6g} s the system "
            f"becomes too stiff for RK4 on this grid (it would need more "
            f"than {STIFF} steps an interval"
            + (f"; the mode {mode:.4g} of its linearization there"
               if mode is not None else "")
            + "); simulate it with solve_ivp_method='LSODA' (or 'Radau'), "
            "or on a finer grid")

    def _check_forced(self, lam):
        """Warn where the forced step is unstable or inaccurate."""
        h = self.span / max(self.substeps,
                            int(np.ceil(self.span / self.max_step
                                        * (1 - 1e-9))))
        decaying = lam[lam.real < 0]
        growth = np.abs(rk4_growth(h * decaying))
        fast = float(np.max(np.abs(lam))) if lam.size else 0.0
        if growth.size and growth.max() > 1:
            why = (f"outside RK4's stability region for the mode "
                   f"{decaying[np.argmax(growth)]:.4g} (|R(h lambda)| = "
                   f"{growth.max():.3g} > 1): the result is likely wrong")
        elif h * fast > INACCURATE:
            why = (f"inaccurate for the fastest mode (|lambda| = {fast:.4g}"
                   f"): h |lambda| = {h * fast:.3g} > {INACCURATE:g}")
        else:
            return
        warnings.warn(
            f"simulate: '{self.sys.name}': the step asked for, h = {h:.4g} "
            f"s, is {why} of the linearization at the initial point; give "
            "a smaller max_step (solve_ivp_kwargs) or substeps, or omit "
            "them", FlcBlocksWarning, stacklevel=outside())
