"""The interval type-2 neuro-fuzzy learner (T2NFS) with SMC learning, (18)-(34).

Structure (Section 3.1.1).  Rules :math:`R_{ij}`: if :math:`\\xi_1` is
:math:`\\tilde 1_i` and :math:`\\xi_2` is :math:`\\tilde 2_j` then
:math:`f_{ij}` (18), constant consequents.  Gaussian lower and upper membership
functions (19)-(22), :math:`\\mu = \\exp(-N^2)`, :math:`N = (\\xi - c)/\\sigma`;
firing strengths :math:`\\underline w_{ij} = \\underline\\mu_{1i}\\underline\\mu_{2j}`
and likewise upper (23); normalized :math:`\\tilde w = w / \\sum w` (25); output

.. math:: \\tau_n = q \\sum f_{ij} \\tilde{\\underline w}_{ij}
          + (1 - q) \\sum f_{ij} \\tilde{\\overline w}_{ij}     \\qquad (24)

Learning (Section 3.1.2), with :math:`\\mathrm{sgn}(s) := s/(|s| + \\delta)`,
:math:`\\delta = 0.05` (56):

- centres (27)-(28), :math:`\\dot c = \\dot\\xi + \\xi\\alpha\\,\\mathrm{sgn}(s)`.
  The state is the offset :math:`r = \\xi - c` (docs/deviations.md,
  'Learner states: centre offsets'), which needs no :math:`\\dot\\xi`: :math:`\\dot r = -\\xi\\alpha\\,\\mathrm{sgn}(s)`.  The lower
  and upper centres have the same rate; both are states.
- spreads (29)-(32), :math:`\\dot\\sigma = -\\frac{\\sigma}{r}
  \\big(\\xi + \\frac{\\sigma^2}{r}\\big)\\alpha\\,\\mathrm{sgn}(s)`.
- consequents (33), :math:`\\dot f_{ij} = -\\frac{M_{ij}}{M^T M}
  \\alpha\\,\\mathrm{sgn}(s)`, :math:`M = q\\tilde{\\underline W} + (1-q)
  \\tilde{\\overline W}`.
- weight (34), :math:`\\dot q = -\\frac{\\alpha\\,\\mathrm{sgn}(s)}{D}`,
  :math:`D = F(\\tilde{\\underline W} - \\tilde{\\overline W})^T`.

The rules make :math:`(N^2)' = 2\\alpha\\,\\mathrm{sgn}(s)` for every membership
function, so the normalized firing strengths never change and
:math:`\\dot\\tau_n = -2\\alpha\\,\\mathrm{sgn}(s)` (appendix); (33) and (34) each
give :math:`-\\alpha\\,\\mathrm{sgn}(s)`.  The type-1 structure (lower = upper,
no q) gives :math:`\\dot\\tau_n = -\\alpha\\,\\mathrm{sgn}(s)` (docs/deviations.md, 'The learning rules'
invariants').

Guards (docs/deviations.md, 'Guards on the singular rules').  The rules are
singular; each guard below is counted
in the output ``guard`` (how many act now) and the state ``guard_time`` (how
long any has acted):

1. (29)-(32) divide by :math:`r = \\xi - c`, and :math:`N^2` reaches 0 in
   finite time while sgn(s) keeps its sign: where :math:`|N| = |r|/\\sigma <
   N_{min}`, r in the denominators is replaced by :math:`\\pm N_{min}\\sigma`
   (its sign kept), counted.  This bounds the spread's rate by
   :math:`\\alpha(|\\xi|/N_{min} + \\sigma/N_{min}^2)`.
2. Spreads are kept in :math:`[\\sigma_{min}, \\sigma_{max}]`: the rate is set
   to zero at a bound when it points outward (counted), and memberships use
   the spread clipped to that range.
3. (34) divides by D, zero whenever F = 0 (at the start) or the lower and
   upper firing coincide: where :math:`|D| < D_{min}` q is held
   (:math:`\\dot q = 0`), counted.
4. q is kept in [0, 1] by the same projection (counted), and used (and
   output) clipped to [0, 1] should an integration step overshoot.
5. The normalization (25) is computed with the smallest exponent removed,
   :math:`\\tilde w_{ij} = e^{-(E_{ij} - E_{min})} / \\sum e^{-(E - E_{min})}`,
   the same value without underflow when every membership is tiny (as the
   product of the two inputs' normalized memberships,
   `normalize_memberships`).

Initial values (docs/deviations.md, 'Learner initial values'; the paper
gives only q(0) = 0.5): centres
evenly spaced on [-1, 1], shifted by half a spacing when their number is odd,
so that none sits at the initial input 0 where (29)-(32) divide by zero;
upper spreads equal to the spacing, lower spreads 0.8 of it; consequents 0,
so :math:`\\tau_n(0) = 0`.  The offsets start at :math:`r(0) = -c(0)`, i.e.
for inputs that start at 0, as they do in the SLDO.
"""

from functools import partial
import math

import numpy as np

from .parameters import PARAMETERS, defaults
from .realization import Kernel, block, moved_to, moved_to_params, naming, \
    scratch
from .validation import (check_count, check_in_range, check_pair,
                         check_positive, check_vector)

__all__ = ["t2nfs", "sgn", "default_centres", "normalize_memberships",
           "LEARNER_OUTPUTS", "INITIAL_KEYS", "GUARD_KEYS"]

LEARNER_OUTPUTS = ["tau_n", "q", "guard", "guard_time"]


def sgn(s, delta=PARAMETERS["sgn_delta"].default):
    """The smoothed sign (56), :math:`s / (|s| + \\delta)`.

    Parameters
    ----------
    s : float or ndarray
        The sliding surface (26).
    delta : float
        The smoothing constant, > 0 (the paper: 0.05).

    Returns
    -------
    float or ndarray
        A value in (-1, 1), linear, :math:`s / \\delta`, for
        :math:`|s| \\ll \\delta`.

    Examples
    --------
    >>> sgn(0.05), round(sgn(-1e-6) / (-1e-6 / 0.05), 6)
    (0.5, 0.99998)
    """
    return s / (abs(s) + delta)


def default_centres(n):
    """Evenly spaced on [-1, 1], shifted half a spacing for odd n."""
    n = check_count("n_mf", n)
    h = 2.0 / (n - 1) if n > 1 else 1.0
    c = np.linspace(-1.0, 1.0, n) if n > 1 else np.zeros(1)
    return c + h / 2 if n % 2 else c


def _layout(I, J, type2):
    """Offsets of the state blocks; lower and upper sets only for type 2."""
    nset = 2 if type2 else 1
    r1, r2 = 0, nset * I
    s1 = nset * (I + J)
    s2 = s1 + nset * I
    f = 2 * nset * (I + J)
    q = f + I * J
    g = q + (1 if type2 else 0)
    return nset, r1, r2, s1, s2, f, q, g, g + 1


def _state_labels(I, J, type2):
    sets = ("lo", "up") if type2 else ("",)
    lab = []
    for kind in ("r", "sigma"):
        for k, n in ((1, I), (2, J)):
            for st in sets:
                lab += [f"{kind}{k}{'_' + st if st else ''}[{i}]"
                        for i in range(n)]
    lab += [f"f[{i},{j}]" for i in range(I) for j in range(J)]
    return lab + (["q"] if type2 else []) + ["guard_time"]


#: The keys of `t2nfs`'s ``initial=`` and ``guards=``.
INITIAL_KEYS = ("q0", "centres", "sigma_upper", "sigma_lower", "consequents")
GUARD_KEYS = ("sigma_bounds", "N_min", "D_min")


def t2nfs(*args, n_mf=(3, 3), type2=True, learn_q=True, initial=None,
          guards=None, name="t2nfs", params=None, **kwargs):
    """The T2NFS learner block (18)-(34), guards as in the module notes.

    Parameters
    ----------
    *args
        The 0.1 positional spellings of the parameters (deprecated; give
        them in ``params=``, docs/migration.md).
    n_mf : (int, int)
        Membership functions per input, I and J (the paper: 3, 3).
    type2 : bool
        False gives the type-1 downgrade of Section 4 (one set of membership
        functions, no q).
    learn_q : bool
        Adapt q by (34); False holds it at q0.
    initial : dict, optional
        The initial values (module notes, 'Initial values'), any of:
        ``q0`` (in [0, 1], the paper's 0.5); ``centres``, (array, array),
        of the two inputs (`default_centres` otherwise); ``sigma_upper``,
        ``sigma_lower``, (array, array), the spreads (the centre spacing
        and 0.8 of it otherwise; type 1 uses only ``sigma_upper``);
        ``consequents``, the (I, J) array f (zeros otherwise).
    guards : dict, optional
        The guards' bounds (module notes), any of: ``sigma_bounds``, the
        spreads' (1e-3, 10) (guard 2); ``N_min`` (0.05) and ``D_min``
        (1e-3), the thresholds of guards 1 and 3.
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword: the learning rate ``alpha``
        (the paper's 0.03) and ``sgn_delta`` (0.05, delta of (56)), both
        > 0, checked at run time too.
    **kwargs
        python-control's naming keywords and time base (`flc_blocks.plant`).

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``xi1``, ``xi2``, ``s``; outputs ``tau_n``, ``q``,
        ``guard``, ``guard_time``; parameters ``alpha``, ``sgn_delta``.

    Examples
    --------
    >>> nf = t2nfs()
    >>> nf.input_labels, nf.output_labels
    (['xi1', 'xi2', 's'], ['tau_n', 'q', 'guard', 'guard_time'])
    >>> t2nfs(type2=False, params={"alpha": 0.1}).params
    {'alpha': 0.1, 'sgn_delta': 0.05}
    """
    if len(args) == 2 or (args and np.ndim(args[0]) == 0):
        kwargs.setdefault("alpha", args[0])       # the 0.1 t2nfs(alpha, n_mf)
        if len(args) == 2:
            n_mf = args[1]
        args = ()
    params = moved_to_params("t2nfs", kwargs, params, ("alpha", "sgn_delta"),
                             args)
    initial = moved_to("t2nfs", kwargs, "initial", INITIAL_KEYS, initial)
    guards = moved_to("t2nfs", kwargs, "guards", GUARD_KEYS, guards)
    start = {"q0": 0.5, "centres": None, "sigma_upper": None,
             "sigma_lower": None, "consequents": None} | initial
    bounds = {"sigma_bounds": (1e-3, 10.0), "N_min": 0.05,
              "D_min": 1e-3} | guards
    I, J = check_pair("n_mf", n_mf, "(I, J)")
    I, J = check_count("n_mf[0]", I), check_count("n_mf[1]", J)
    q0 = check_in_range("q0", start["q0"], 0.0, 1.0)
    s_min, s_max = check_pair("sigma_bounds", bounds["sigma_bounds"],
                              "(min, max)")
    s_min = check_positive("sigma_bounds[0]", s_min)
    s_max = check_positive("sigma_bounds[1]", s_max)
    if s_min >= s_max:
        raise ValueError(f"sigma_bounds: min must be < max, got "
                         f"{bounds['sigma_bounds']!r}")
    N_min = check_positive("N_min", bounds["N_min"])
    D_min = check_positive("D_min", bounds["D_min"])
    type2, learn_q = bool(type2), bool(learn_q)
    x0 = _initial(I, J, type2, q0, start["centres"], start["sigma_upper"],
                  start["sigma_lower"], start["consequents"], s_min, s_max)
    nset, o_r1, o_r2, o_s1, o_s2, o_f, o_q, o_g, _ = _layout(I, J, type2)
    layout = (I, J, nset, o_r1, o_r2, o_s1, o_s2, o_f, o_q, o_g, s_min, s_max,
              N_min, D_min, learn_q, q0)
    kernel = Kernel(partial(_t2nfs_make, layout),
                    params=defaults("alpha", "sgn_delta"),
                    x0=partial(_t2nfs_x0, x0))
    return block(kernel, **naming("t2nfs", kwargs, name,
                                  inputs=["xi1", "xi2", "s"],
                                  outputs=LEARNER_OUTPUTS,
                                  states=_state_labels(I, J, type2)),
                 name=name, params=params)


def _t2nfs_x0(x0, *state):
    """The learner's initial state, whatever the plant's."""
    return x0.copy()


def normalize_memberships(m, nset, I, J):
    """The normalized firing strengths (23), (25) in product form, in place.

    With :math:`\\underline w_{ij} = \\underline\\mu_{1i}
    \\underline\\mu_{2j}` (23) (likewise upper),
    :math:`\\sum_{ij} w_{ij} = \\sum_i \\mu_{1i} \\sum_j \\mu_{2j}`, so
    the normalized firing strength (25) is the product of the two inputs'
    normalized memberships, :math:`\\tilde w_{ij} = \\tilde\\mu_{1i}
    \\tilde\\mu_{2j}`, :math:`\\tilde\\mu_{1i} = \\mu_{1i} / \\sum_i
    \\mu_{1i}`: I + J exponentials per set instead of I J.  Each is
    computed with its input's smallest exponent removed, :math:`\\tilde
    \\mu_{1i} = e^{-(N_{1i}^2 - \\min_i N_{1i}^2)} / \\sum`, which removes
    :math:`E_{min} = \\min N_1^2 + \\min N_2^2` from the firing strengths
    (guard 5 of the module notes).  The interval type-2 learners share it
    (`t2nfs`, `flc_blocks.learners.consequent_learner`); their kernels
    compile it (numba) or run it as it is.

    Parameters
    ----------
    m : ndarray, shape (nset * (I + J),)
        For each set k (0 lower, ``nset - 1`` upper), the squared distances
        :math:`N^2 = ((\\xi - c) / \\sigma)^2` (19)-(22) of input 1's I
        membership functions, then of input 2's J; replaced by the
        normalized memberships.
    nset, I, J : int
        Sets (2 for type 2, 1 for type 1) and membership functions per
        input.

    Examples
    --------
    >>> m = np.array([0.0, 1.0, 0.5, 0.5])
    >>> normalize_memberships(m, 1, 2, 2)
    >>> np.round(m, 4).tolist()
    [0.7311, 0.2689, 0.5, 0.5]
    >>> w = np.exp(-(np.add.outer([0.0, 1.0], [0.5, 0.5])))
    >>> bool(np.allclose(np.outer(m[:2], m[2:]), w / w.sum()))
    True
    """
    for k in range(nset):
        for o, n in ((k * (I + J), I), (k * (I + J) + I, J)):
            low = m[o]
            for i in range(1, n):
                low = min(low, m[o + i])
            total = 0.0
            for i in range(n):
                m[o + i] = math.exp(low - m[o + i])
                total += m[o + i]
            for i in range(n):
                m[o + i] /= total


def _t2nfs_make(layout, jit):
    """The learner's kernel; ``layout`` holds its sizes, state offsets and
    guard constants (`t2nfs`)."""
    (I, J, nset, o_r1, o_r2, o_s1, o_s2, o_f, o_q, o_g, s_min, s_max, N_min,
     D_min, learn_q, q0) = layout

    # Written with loops over scalars and one small work array per call
    # (the normalized memberships, `normalize_memberships`), on the stack
    # when compiled (`scratch`), so the compiled kernel allocates nothing
    # (the fast simulator calls it four times a step); `both` computes the
    # memberships and the learning pass (guard count and derivative) once
    # for the output and the update.
    # the normalized firing of set k is W[k (I + J) + i] W[k (I + J) + I + j]
    normalize, up = jit(normalize_memberships), (nset - 1) * (I + J)
    size = nset * (I + J)

    @jit
    def firing(x, m):
        """The normalized memberships of both inputs into m, sets k = 0
        (lower) and 1 (upper), (19)-(25) (`normalize_memberships`)."""
        for k in range(nset):
            for i in range(I):
                s = min(max(x[o_s1 + k * I + i], s_min), s_max)
                N = x[o_r1 + k * I + i] / s
                m[k * (I + J) + i] = N * N
            for j in range(J):
                s = min(max(x[o_s2 + k * J + j], s_min), s_max)
                N = x[o_r2 + k * J + j] / s
                m[k * (I + J) + I + j] = N * N
        normalize(m, nset, I, J)

    @jit
    def weight_q(x):
        """q, clipped to [0, 1] (1 for type 1, where it has no role)."""
        return min(max(x[o_q], 0.0), 1.0) if nset == 2 else 1.0

    @jit
    def mix(W, q, i, j):
        """M_ij = q W_lower + (1 - q) W_upper, the weight of (24), (33)."""
        return q * W[i] * W[I + j] + \
            (1.0 - q) * W[up + i] * W[up + I + j]

    @jit
    def learn(x, u, p, W, dx, fill):
        """The learning rules (27)-(34) with the guards: the number of
        guards acting, and with ``fill`` the state derivative in dx."""
        alpha, sg = p[0], u[2] / (abs(u[2]) + p[1])
        count = 0
        for k in range(nset):
            for base_r, base_s, n, xi in ((o_r1, o_s1, I, u[0]),
                                          (o_r2, o_s2, J, u[1])):
                for i in range(n):
                    r, sig = x[base_r + k * n + i], x[base_s + k * n + i]
                    if abs(r) < N_min * sig:
                        r = N_min * sig if r >= 0 else -N_min * sig
                        count += 1
                    ds = -sig / r * (xi + sig * sig / r) * alpha * sg
                    if (sig >= s_max and ds > 0) or \
                            (sig <= s_min and ds < 0):
                        ds = 0.0
                        count += 1
                    if fill:
                        dx[base_r + k * n + i] = -xi * alpha * sg
                        dx[base_s + k * n + i] = ds
        q = weight_q(x)
        if fill:
            norm = 0.0
            for i in range(I):
                for j in range(J):
                    M = mix(W, q, i, j)
                    norm += M * M
            for i in range(I):
                for j in range(J):
                    dx[o_f + i * J + j] = -mix(W, q, i, j) / norm \
                        * alpha * sg
        if nset == 2 and learn_q:
            D = 0.0
            for i in range(I):
                for j in range(J):
                    D += x[o_f + i * J + j] * (
                            W[i] * W[I + j] - W[up + i] * W[up + I + j])
            if abs(D) < D_min:
                dq = 0.0
                count += 1
            else:
                dq = -alpha * sg / D
            if (q >= 1.0 and dq > 0) or (q <= 0.0 and dq < 0):
                dq = 0.0
                count += 1
            if fill:
                dx[o_q] = dq
        elif nset == 2 and fill:
            dx[o_q] = 0.0                   # q held at q0
        if fill:
            dx[o_g] = 1.0 if count > 0 else 0.0
        return count

    @jit
    def signals(x, u, p, W, y, dx, fill):
        """The output (24) into y (the guard count by `learn`, which
        with ``fill`` also writes the state derivative into dx)."""
        q = weight_q(x)
        tau = 0.0
        for i in range(I):
            for j in range(J):
                tau += x[o_f + i * J + j] * mix(W, q, i, j)
        y[0] = tau
        y[1] = q if nset == 2 else q0
        y[2] = learn(x, u, p, W, dx, fill)
        y[3] = x[o_g]

    @jit
    def update(t, x, u, p, dx):
        W = scratch(size)
        firing(x, W)
        learn(x, u, p, W, dx, True)

    @jit
    def output(t, x, u, p, y):
        W = scratch(size)
        firing(x, W)
        signals(x, u, p, W, y, x, False)

    @jit
    def both(t, x, u, p, y, dx):
        # the firing strengths and the learning pass once for both
        W = scratch(size)
        firing(x, W)
        signals(x, u, p, W, y, dx, True)

    return update, output, both


def _initial(I, J, type2, q0, centres, sigma_upper, sigma_lower, consequents,
             s_min, s_max):
    """Initial state vector (module notes, 'Initial values')."""
    if centres is None:
        centres = (default_centres(I), default_centres(J))
    c1 = check_vector("centres[0]", centres[0], I)
    c2 = check_vector("centres[1]", centres[1], J)

    def spacing(c):
        return np.full(c.size, np.ptp(c) / (c.size - 1) if c.size > 1
                       else 1.0)

    if sigma_upper is None:
        sigma_upper = (spacing(c1), spacing(c2))
    if not type2:
        sigma_lower = sigma_upper        # one set of spreads, lower = upper
    elif sigma_lower is None:
        sigma_lower = (0.8 * np.asarray(sigma_upper[0], float),
                       0.8 * np.asarray(sigma_upper[1], float))
    su1 = check_vector("sigma_upper[0]", sigma_upper[0], I)
    su2 = check_vector("sigma_upper[1]", sigma_upper[1], J)
    sl1 = check_vector("sigma_lower[0]", sigma_lower[0], I)
    sl2 = check_vector("sigma_lower[1]", sigma_lower[1], J)
    for nm, s in (("sigma_upper", su1), ("sigma_upper", su2),
                  ("sigma_lower", sl1), ("sigma_lower", sl2)):
        if np.any(s < s_min) or np.any(s > s_max):
            raise ValueError(f"{nm}: spreads must lie in sigma_bounds "
                             f"[{s_min}, {s_max}], got {s}")
    F = np.zeros((I, J)) if consequents is None else \
        np.asarray(consequents, dtype=float)
    if F.shape != (I, J) or not np.all(np.isfinite(F)):
        raise ValueError(f"consequents: expected a finite ({I}, {J}) array")
    if type2:
        r = [-c1, -c1, -c2, -c2]
        s = [sl1, su1, sl2, su2]
    else:
        r, s = [-c1, -c2], [su1, su2]
    tail = [np.array([q0])] if type2 else []
    return np.concatenate(r + s + [F.ravel()] + tail + [np.zeros(1)])
