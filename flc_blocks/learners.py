"""Learners for the SLDO besides the paper's T2NFS: its reduction and variants.

Every block here has the learner's interface of `flc_blocks.t2nfs` (inputs
``xi1``, ``xi2``, ``s``; outputs ``tau_n``, ``q``, ``guard``, ``guard_time``,
`flc_blocks.t2nfs.LEARNER_OUTPUTS`) and goes into
``sldo(model, l1, eta, learner=...)`` and
``closed_loop("flc-sldo", learner=...)`` (`flc_blocks.learner_loop` is
that call with the study's keywords).  Like every block of the toolbox,
they take python-control's ``inputs``, ``outputs``, ``states``, ``name``,
``params`` and ``dt``, check their run-time parameters by the factories'
rule (`check_rates`) and pickle.

The reduction (`sign_integrator`)
---------------------------------
Write :math:`g = \\alpha\\,\\mathrm{sgn}(s)` with the smoothed sign (56) and
:math:`N = (\\xi - c)/\\sigma` for any membership function.  The centre rules
`eq_c_1i` (27), `eq_c_2j` (28) give :math:`\\dot N\\sigma = \\dot\\xi -
\\dot c - N\\dot\\sigma = -\\xi g - N\\dot\\sigma`, and the spread rules
`eq_sigma_1i_lower` (29)-(32), :math:`\\dot\\sigma = -\\frac{\\sigma}{\\xi -
c}(\\xi + \\frac{\\sigma^2}{\\xi - c})g = -\\frac{1}{N}(\\xi +
\\frac{\\sigma}{N})g`, make :math:`N\\dot\\sigma = -(\\xi + \\sigma/N)g`, so

.. math:: \\sigma\\dot N = \\frac{\\sigma}{N} g, \\qquad
          \\frac{d}{dt} N^2 = 2 g

for every membership function of either input, lower and upper.  Each
firing strength :math:`w_{ij} = \\exp(-N_{1i}^2 - N_{2j}^2)` (23) is then
multiplied by the same :math:`e^{-4\\int g}`, which cancels in the
normalization (25): the normalized firing strengths are constant,
whatever :math:`\\xi_1, \\xi_2` do.  The output (24), :math:`\\tau_n = F
M^T` with :math:`M = q\\tilde{\\underline W} + (1 - q)\\tilde{\\overline W}`
constant in W, moves only through the consequents and q:

.. math:: \\dot\\tau_n = \\dot F M^T + \\dot q\\, D, \\qquad
          D = F(\\tilde{\\underline W} - \\tilde{\\overline W})^T,

where (33) gives :math:`\\dot F M^T = -g` and (34), :math:`\\dot q = -g/D`,
gives :math:`\\dot q D = -g`.  Hence the appendix's result (the paper's
``dotVc4``, used in `eq_sldo_Lyapunov_dot4` (38) and `eq_obs_error_self_3`
(46)): :math:`\\dot\\tau_n = -2\\alpha\\,\\mathrm{sgn}(s)` for the type-2
learner with q adapting, and :math:`-\\alpha\\,\\mathrm{sgn}(s)` when q is
held or for the type-1 learner (no q).  The T2NFS with the paper's rules is
an integrator of the smoothed sign; its fuzzy structure never enters.  In
`flc_blocks.t2nfs` the q rule is held by a guard where :math:`|D| <
D_{min}` (docs/deviations.md, 'Guards on the singular rules'); while it is,
the T2NFS moves at :math:`-\\alpha\\,\\mathrm{sgn}(s)`, so the type-2 T2NFS
with q free lies between the two rates of `sign_integrator`.

Variants in which the fuzzy structure matters
---------------------------------------------
`consequent_learner`
    Premises (centres, spreads) fixed, consequents learned by (33):
    :math:`\\tau_n = F M(\\xi)^T` is a genuine function of the inputs, and
    type 2 differs from type 1 through the footprint of uncertainty (lower
    and upper spreads).  q by a bounded rule (``q_rule``) or held.
`adaptive_integrator`
    `sign_integrator` with the learning rate a state, :math:`\\dot\\alpha =
    \\gamma|s|`, projected onto :math:`[\\alpha_{min}, \\alpha_{max}]`, so
    that Theorem 2's condition :math:`\\alpha > \\ddot d^*` is reached
    without knowing :math:`\\ddot d^*` (docs/deviations.md, 'Learning rate
    and Theorem 2').  By the reduction above this is also the T2NFS with the
    paper's rules and a time-varying rate (every rule scales with
    :math:`\\alpha(t)`, so the normalized firing stays constant).
"""

from functools import partial

import numpy as np

from .parameters import defaults
from .realization import Kernel, block, moved_to, moved_to_params, naming, \
    scratch
from .t2nfs import INITIAL_KEYS, LEARNER_OUTPUTS, normalize_memberships
from .validation import (check_count, check_in_range, check_pair,
                         check_positive, check_vector)

__all__ = ["sign_integrator", "adaptive_integrator", "consequent_learner",
           "reduction_rate", "Q_RULES"]

#: The q rules of `consequent_learner`.
Q_RULES = ("normalized", "fixed")


def reduction_rate(type2=True, learn_q=True):
    """The factor k of the reduction, :math:`\\dot\\tau_n = -k\\alpha\\,
    \\mathrm{sgn}(s)`: 2 for type 2 with q adapting, else 1.

    Examples
    --------
    >>> reduction_rate(True, True), reduction_rate(True, False), \\
    ...     reduction_rate(False)
    (2.0, 1.0, 1.0)
    """
    return 2.0 if type2 and learn_q else 1.0


def _q0(type2, q0):
    return check_in_range("q0", q0, 0.0, 1.0) if type2 else 1.0


def _constant_x0(x0, *state):
    """A learner's initial state, whatever the plant's."""
    return x0.copy()


def _sign_integrator_make(k, q_out, jit):
    """The kernel of `sign_integrator`: rate factor k, output q = q_out."""
    @jit
    def update(t, x, u, p, dx):
        dx[0] = -k * p[0] * u[2] / (abs(u[2]) + p[1])    # the reduction
        dx[1] = 0.0                                      # no guard acts

    @jit
    def output(t, x, u, p, y):
        y[0] = x[0]
        y[1] = q_out
        y[2] = 0.0
        y[3] = x[1]

    return update, output


def sign_integrator(*args, type2=True, learn_q=True, q0=0.5, name="learner",
                    params=None, **kwargs):
    """The T2NFS with the paper's rules, reduced: an integrator of sgn(s).

    .. math:: \\dot\\tau_n = -k\\,\\alpha\\,\\frac{s}{|s| + \\delta},
              \\qquad k = 2 \\text{ (type 2, q free)}, \\quad
              k = 1 \\text{ (type 1, or q held)}

    derived from (27)-(34) in the module notes (the appendix's
    :math:`\\dot\\tau_n`): the rules keep every normalized firing strength
    constant, so the learner's output is the integral of its rate.  Starts
    at :math:`\\tau_n(0) = 0`, as the T2NFS does with its consequents 0.

    Parameters
    ----------
    type2, learn_q : bool
        Which T2NFS it reduces (`reduction_rate`).
    *args
        The 0.1 positional spellings of the parameters (deprecated; give
        them in ``params=``, docs/migration.md).
    q0 : float in [0, 1]
        The constant output ``q`` (the T2NFS's q(0); 1 for type 1, where q
        has no role; the T2NFS outputs q0 there, so does this block).
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword: the learning rate ``alpha``
        (the paper's 0.03) and ``sgn_delta`` (0.05, (56)), both > 0,
        checked at run time too.
    **kwargs
        python-control's naming keywords and time base (`flc_blocks.plant`);
        `flc_blocks.sldo` takes the continuous learner and discretizes the
        whole observer.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``xi1``, ``xi2``, ``s`` (only ``s`` enters); states
        ``tau_n``, ``guard_time``; outputs ``tau_n``, ``q`` (= q0),
        ``guard`` (0: nothing is singular), ``guard_time`` (0).
        Parameters ``alpha``, ``sgn_delta``.

    Examples
    --------
    >>> nf = sign_integrator()
    >>> nf.output_labels
    ['tau_n', 'q', 'guard', 'guard_time']
    >>> float(nf.dynamics(0, [0.0, 0.0], [0.0, 0.0, 0.05])[0])  # -2 a 1/2
    -0.03
    >>> sign_integrator(params={"alpha": 0.1}, name="nf").params
    {'alpha': 0.1, 'sgn_delta': 0.05}
    """
    params = moved_to_params("sign_integrator", kwargs, params,
                             ("alpha", "sgn_delta"), args)
    q_out = check_in_range("q0", q0, 0.0, 1.0)
    k = reduction_rate(bool(type2), bool(learn_q))
    kernel = Kernel(partial(_sign_integrator_make, k, q_out),
                    params=defaults("alpha", "sgn_delta"), feedthrough=False)
    return _learner_block("sign_integrator", kernel, ["tau_n", "guard_time"],
                          kwargs, name, params)


def _learner_block(factory, kernel, own_states, kwargs, name, params):
    """The learner's block: its signals under the caller's names."""
    return block(kernel, **naming(factory, kwargs, name,
                                  inputs=["xi1", "xi2", "s"],
                                  outputs=LEARNER_OUTPUTS, states=own_states),
                 name=name, params=params)


def _adaptive_make(k, a_min, a_max, q_out, jit):
    """The kernel of `adaptive_integrator`: rate factor k, alpha's bounds,
    output q = q_out."""
    @jit
    def rates(x, u, p, dx):
        """The two rules into dx; the number of guards acting."""
        a = min(max(x[1], a_min), a_max)
        dx[0] = -k * a * u[2] / (abs(u[2]) + p[1])
        da = p[0] * abs(u[2])                   # alpha' = gamma |s|
        if x[1] >= a_max and da > 0:
            dx[1] = 0.0                          # projection, counted
            return 1
        dx[1] = da
        return 0

    @jit
    def update(t, x, u, p, dx):
        dx[2] = 1.0 if rates(x, u, p, dx) > 0 else 0.0

    @jit
    def output(t, x, u, p, y):
        y[0] = x[0]
        y[1] = q_out
        y[2] = 1.0 if x[1] >= a_max else 0.0      # at its bound
        y[3] = x[2]

    return update, output


def adaptive_integrator(alpha0=0.03, *args, alpha_bounds=(0.01, 3.0),
                        type2=True, learn_q=True, q0=0.5, name="learner",
                        params=None, **kwargs):
    """`sign_integrator` whose learning rate adapts, as :math:`\\gamma |s|`.

    .. math:: \\dot\\tau_n = -k\\,\\alpha\\,\\mathrm{sgn}(s), \\qquad
              \\dot\\alpha = \\mathrm{Proj}_{[\\alpha_{min}, \\alpha_{max}]}
              \\big(\\gamma |s|\\big)

    with k of `reduction_rate`.  Theorem 2 asks for :math:`\\alpha > \\ddot
    d^*` (docs/deviations.md, 'Learning rate and Theorem 2'); while the
    learner cannot follow d' the surface stays away from 0 and alpha grows,
    at a rate that falls as s does.  alpha never decreases (it has no
    forgetting term), so it ends at the smallest rate that kept
    :math:`|s|` small, or at its bound :math:`\\alpha_{max}` (default 3, the
    largest rate of the learner study; in the full T2NFS the paper's spread
    rule runs to a non-finite spread at alpha = 10 on the paper's scenario,
    and not at 5), which keeps the rate finite under noise, where
    :math:`|s|` never vanishes.  The projection at :math:`\\alpha_{max}` is
    a guard: ``guard`` is 1 and ``guard_time`` grows while alpha sits at its
    bound.

    Parameters
    ----------
    alpha0 : float
        alpha(0), inside ``alpha_bounds``.
    *args
        The 0.1 positional spellings of the parameters (deprecated; give
        them in ``params=``, docs/migration.md).
    alpha_bounds : (float, float)
        (alpha_min, alpha_max), 0 < min < max.
    type2, learn_q : bool
        The rate factor k, as `sign_integrator`.
    q0 : float in [0, 1]
        The constant output ``q``.
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword: the adaptation gain ``gamma``
        (0.3, 1/s per unit of :math:`|s|`) and ``sgn_delta`` (0.05, (56)),
        both > 0, checked at run time too.
    **kwargs
        python-control's naming keywords and time base (`flc_blocks.plant`).

    Returns
    -------
    control.NonlinearIOSystem
        States ``tau_n``, ``alpha``, ``guard_time``; the learner's outputs.
        Parameters ``gamma``, ``sgn_delta``.

    Examples
    --------
    >>> nf = adaptive_integrator(0.03, params={"gamma": 2.0})
    >>> [float(v) for v in nf.dynamics(0, [0.0, 0.03, 0.0], [0, 0, -0.05])]
    [0.03, 0.1, 0.0]
    """
    a_min, a_max = check_pair("alpha_bounds", alpha_bounds, "(min, max)")
    a_min = check_positive("alpha_bounds[0]", a_min)
    a_max = check_positive("alpha_bounds[1]", a_max)
    if a_min >= a_max:
        raise ValueError(f"alpha_bounds: min must be < max, got "
                         f"{alpha_bounds!r}")
    alpha0 = check_in_range("alpha0", alpha0, a_min, a_max)
    params = moved_to_params("adaptive_integrator", kwargs, params,
                             ("gamma", "sgn_delta"), args)
    q_out = check_in_range("q0", q0, 0.0, 1.0)
    k = reduction_rate(bool(type2), bool(learn_q))
    kernel = Kernel(partial(_adaptive_make, k, a_min, a_max, q_out),
                    params=defaults("gamma", "sgn_delta"),
                    x0=partial(_constant_x0, np.array([0.0, alpha0, 0.0])),
                    feedthrough=False)
    return _learner_block("adaptive_integrator", kernel,
                          ["tau_n", "alpha", "guard_time"], kwargs, name,
                          params)


def _default_premises(n):
    """Centres evenly spaced on [-1, 1] (one at 0 for n = 1) and spreads
    equal to the spacing.  Unlike the T2NFS's defaults they are not shifted:
    with the premises fixed nothing divides by xi - c."""
    n = check_count("n_mf", n)
    if n == 1:
        return np.zeros(1), np.ones(1)
    return np.linspace(-1.0, 1.0, n), np.full(n, 2.0 / (n - 1))


def _consequent_make(layout, jit):
    """The kernel of `consequent_learner`; ``layout`` holds its sizes, the
    fixed premises (set 0 lower, set nset - 1 upper), the state offsets of
    q and guard_time, whether q learns and q0."""
    I, J, nset, C1, C2, S1, S2, o_q, o_g, learn_q, q0 = layout

    # the normalized firing of set k is W[k (I + J) + i] W[k (I + J) + I + j]
    normalize, up = jit(normalize_memberships), (nset - 1) * (I + J)
    size = nset * (I + J)       # a work array on the stack (`scratch`)

    @jit
    def firing(xi1, xi2, m):
        """The normalized memberships at the inputs into m, sets k = 0
        (lower) and nset - 1 (upper), (19)-(25)
        (`flc_blocks.t2nfs.normalize_memberships`, shared with the T2NFS)."""
        for k in range(nset):
            for i in range(I):
                N = (xi1 - C1[k, i]) / S1[k, i]
                m[k * (I + J) + i] = N * N
            for j in range(J):
                N = (xi2 - C2[k, j]) / S2[k, j]
                m[k * (I + J) + I + j] = N * N
        normalize(m, nset, I, J)

    @jit
    def weight_q(x):
        """q, clipped to [0, 1] (1 for type 1, where it has no role)."""
        return min(max(x[o_q], 0.0), 1.0) if nset == 2 else 1.0

    @jit
    def learn(x, u, p, W, dx, fill):
        """(33) and the q rule; the number of guards acting, with
        ``fill`` the derivative in dx."""
        g = p[0] * u[2] / (abs(u[2]) + p[1])          # alpha sgn(s)
        q = weight_q(x)
        count = 0
        if fill:
            norm = 0.0
            for i in range(I):
                for j in range(J):
                    m = q * W[i] * W[I + j] + \
                        (1.0 - q) * W[up + i] * W[up + I + j]
                    norm += m * m
            for i in range(I):
                for j in range(J):
                    m = q * W[i] * W[I + j] + \
                        (1.0 - q) * W[up + i] * W[up + I + j]
                    dx[i * J + j] = -m / norm * g             # (33)
        if nset == 2:
            dq = 0.0
            if learn_q:
                D = 0.0
                for i in range(I):
                    for j in range(J):
                        D += x[i * J + j] * (
                            W[i] * W[I + j] - W[up + i] * W[up + I + j])
                dq = -g * D / (D * D + p[2])      # normalized (34)
                if (q >= 1.0 and dq > 0) or (q <= 0.0 and dq < 0):
                    dq = 0.0
                    count += 1
            if fill:
                dx[o_q] = dq
        if fill:
            dx[o_g] = 1.0 if count > 0 else 0.0
        return count

    @jit
    def signals(x, u, p, W, y, dx, fill):
        q = weight_q(x)
        tau = 0.0
        for i in range(I):
            for j in range(J):
                tau += x[i * J + j] * (
                    q * W[i] * W[I + j]
                    + (1.0 - q) * W[up + i] * W[up + I + j])
        y[0] = tau                                       # (24)
        y[1] = q if nset == 2 else q0
        y[2] = learn(x, u, p, W, dx, fill)
        y[3] = x[o_g]

    @jit
    def update(t, x, u, p, dx):
        W = scratch(size)
        firing(u[0], u[1], W)
        learn(x, u, p, W, dx, True)

    @jit
    def output(t, x, u, p, y):
        W = scratch(size)
        firing(u[0], u[1], W)
        signals(x, u, p, W, y, x, False)

    @jit
    def both(t, x, u, p, y, dx):
        W = scratch(size)
        firing(u[0], u[1], W)
        signals(x, u, p, W, y, dx, True)

    return update, output, both


def consequent_learner(*args, n_mf=(3, 3), type2=True, q_rule="normalized",
                       initial=None, name="learner", params=None, **kwargs):
    """Fuzzy learner with fixed premises: only the consequents learn, by (33).

    Structure as the T2NFS (18)-(25): Gaussian memberships with fixed
    centres c and spreads, lower (narrower) and upper, firing strengths
    :math:`w_{ij} = e^{-N_{1i}^2 - N_{2j}^2}`, :math:`N = (\\xi - c)/
    \\sigma`, normalized (25) (with the smallest exponent removed, as in
    `flc_blocks.t2nfs`), output (24)

    .. math:: \\tau_n = F M^T, \\qquad M = q\\tilde{\\underline W} + (1 - q)
              \\tilde{\\overline W}

    (type 1: one set of spreads, M = W).  Learning, `eq_f_ij` (33):

    .. math:: \\dot F = -\\frac{M}{M^T M}\\,\\alpha\\,\\mathrm{sgn}(s)

    so :math:`\\dot F M^T = -\\alpha\\,\\mathrm{sgn}(s)`, the learned part of
    :math:`\\dot\\tau_n`; the rest, :math:`F\\dot M^T`, comes from the
    inputs moving through the fixed memberships.  :math:`M^T M \\ge 1/(IJ)`
    (M is a convex combination of partitions of unity), so (33) is never
    singular here.  q (type 2), by ``q_rule``:

    ``"normalized"``
        :math:`\\dot q = -\\alpha\\,\\mathrm{sgn}(s)\\,D / (D^2 +
        \\varepsilon)`, :math:`D = F(\\tilde{\\underline W} -
        \\tilde{\\overline W})^T = \\partial\\tau_n/\\partial q`, kept in
        [0, 1] by projection (counted in ``guard``).  It is (34),
        :math:`\\dot q = -\\alpha\\,\\mathrm{sgn}(s)/D`, wherever
        :math:`D^2 \\gg \\varepsilon`, and a gradient step where D is small:
        :math:`\\dot q D = -\\alpha\\,\\mathrm{sgn}(s) D^2/(D^2 +
        \\varepsilon)`, of the sign of (34)'s with a magnitude in
        :math:`[0, \\alpha|\\mathrm{sgn}(s)|)`, so q never pushes
        :math:`\\tau_n` against the sliding-mode direction nor faster than
        (34) does, and :math:`|\\dot q| \\le \\alpha / (2\\sqrt\\varepsilon)`
        everywhere: no 1/D singularity, no guard and no switching when D
        crosses 0 (docs/deviations.md, 'Guards on the singular rules').
    ``"fixed"``
        q held at q0.

    How much the structure matters depends on how far the inputs move
    through the memberships.  In the SLDO the inputs are the estimation
    error's own signals, :math:`\\xi_1 = l_1 e_d`, :math:`\\xi_2 = l_1
    \\dot e_d` (`flc_blocks.sldo`), which stay within about 0.035 of 0 over
    the last 15 s of the paper's scenario: with the default memberships
    (spreads 1 on [-1, 1]) the firing hardly moves there, and this learner
    stays close to the integrator.  The defaults are not scaled to the
    signals (no premise is tuned to a result).

    Parameters
    ----------
    *args
        The 0.1 positional spellings of the parameters (deprecated; give
        them in ``params=``, docs/migration.md).
    n_mf : (int, int)
        Membership functions per input, I and J.
    type2 : bool
        Lower and upper memberships and q; False: type 1.
    q_rule : {"normalized", "fixed"}
        The q rule (type 2).
    initial : dict, optional
        Any of ``q0`` (q(0) in [0, 1], 0.5); ``centres``, (array, array), of
        the two inputs (evenly spaced on [-1, 1] otherwise);
        ``sigma_upper``, ``sigma_lower``, (array, array) of spreads > 0
        (the spacing and 0.8 of it otherwise, the T2NFS's ratio; type 1
        uses ``sigma_upper``); ``consequents``, F(0) (zeros otherwise).
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword: the learning rate ``alpha``
        (0.03), ``sgn_delta`` (0.05, (56)) and ``q_eps`` (1e-4, the
        regularization of the normalized q rule), all > 0, checked at run
        time too.
    **kwargs
        python-control's naming keywords and time base (`flc_blocks.plant`).

    Returns
    -------
    control.NonlinearIOSystem
        States ``f[i,j]``, ``q`` (type 2), ``guard_time``; the learner's
        outputs.  Parameters ``alpha``, ``sgn_delta``, ``q_eps``.

    Examples
    --------
    One rule per input: the firing is 1 whatever xi, tau_n = f.

    >>> nf = consequent_learner(n_mf=(1, 1), type2=False,
    ...                         initial={"consequents": [[2.0]]})
    >>> float(nf.output(0, [2.0, 0.0], [0.4, -0.3, 0.0])[0])
    2.0
    """
    if len(args) == 2 or (args and np.ndim(args[0]) == 0):
        kwargs.setdefault("alpha", args[0])   # the 0.1 (alpha, n_mf)
        if len(args) == 2:
            n_mf = args[1]
        args = ()
    params = moved_to_params("consequent_learner", kwargs, params,
                             ("alpha", "sgn_delta", "q_eps"), args)
    start = {"q0": 0.5, "centres": None, "sigma_upper": None,
             "sigma_lower": None, "consequents": None} | moved_to(
        "consequent_learner", kwargs, "initial", INITIAL_KEYS, initial)
    q0, centres, consequents = (start[k] for k in ("q0", "centres",
                                                   "consequents"))
    sigma_upper, sigma_lower = start["sigma_upper"], start["sigma_lower"]
    I, J = check_pair("n_mf", n_mf, "(I, J)")
    I, J = check_count("n_mf[0]", I), check_count("n_mf[1]", J)
    if q_rule not in Q_RULES:
        raise ValueError(f"q_rule: must be one of {Q_RULES}, got {q_rule!r}")
    type2 = bool(type2)
    q0 = _q0(type2, q0)
    learn_q = type2 and q_rule == "normalized"
    (c1d, s1d), (c2d, s2d) = _default_premises(I), _default_premises(J)
    c1, c2 = (c1d, c2d) if centres is None else (
        check_vector("centres[0]", centres[0], I),
        check_vector("centres[1]", centres[1], J))
    su = (s1d, s2d) if sigma_upper is None else sigma_upper
    su1 = check_vector("sigma_upper[0]", su[0], I)
    su2 = check_vector("sigma_upper[1]", su[1], J)
    sl = (0.8 * su1, 0.8 * su2) if sigma_lower is None else sigma_lower
    sl1 = check_vector("sigma_lower[0]", sl[0], I)
    sl2 = check_vector("sigma_lower[1]", sl[1], J)
    for nm, s in (("sigma_upper", su1), ("sigma_upper", su2),
                  ("sigma_lower", sl1), ("sigma_lower", sl2)):
        if np.any(s <= 0):
            raise ValueError(f"{nm}: spreads must be positive, got {s}")
    F0 = np.zeros((I, J)) if consequents is None else \
        np.asarray(consequents, dtype=float)
    if F0.shape != (I, J) or not np.all(np.isfinite(F0)):
        raise ValueError(f"consequents: expected a finite ({I}, {J}) array")
    nset = 2 if type2 else 1
    # premises as constants of the kernel: set 0 lower, set nset-1 upper
    C1, C2 = np.array([c1] * nset), np.array([c2] * nset)
    S1 = np.array([sl1, su1] if type2 else [su1])
    S2 = np.array([sl2, su2] if type2 else [su2])
    o_q, o_g = I * J, I * J + (1 if type2 else 0)
    layout = (I, J, nset, C1, C2, S1, S2, o_q, o_g, learn_q, q0)
    x0 = np.concatenate([F0.ravel()] + ([np.array([q0])] if type2 else [])
                        + [np.zeros(1)])
    labels = [f"f[{i},{j}]" for i in range(I) for j in range(J)] + \
        (["q"] if type2 else []) + ["guard_time"]
    kernel = Kernel(partial(_consequent_make, layout),
                    params=defaults("alpha", "sgn_delta", "q_eps"),
                    x0=partial(_constant_x0, x0))
    return _learner_block("consequent_learner", kernel, labels, kwargs, name,
                          params)
