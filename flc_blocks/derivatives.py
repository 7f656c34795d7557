"""Derivative realizations for the SLDO that do not high-pass measured noise.

The SLDO's conventional law (17) and surface (26) need
:math:`\\xi_1 = \\dot{\\hat d}_{BN}` and :math:`\\xi_2 = \\ddot{\\hat d}_{BN}`,
which the paper does not say how to obtain (docs/deviations.md, 'Derivatives
of the BNDO's estimate').  The default, `flc_blocks.differentiator`, is a
linear second-order filter of :math:`\\hat d_{BN}`; since
:math:`\\hat d_{BN} = p + l_1 x_{1m}` carries the measurement noise
:math:`l_1 n_1` unfiltered, the estimate :math:`\\hat d_{SL} \\approx
\\hat d_{BN} + \\eta\\dot{\\hat d}_{BN}` carries :math:`\\eta l_1 \\dot n_1`
through the filter's band, and its noise grows with the filter's bandwidth.
This module gives two other realizations, each a block of its own.

``levant_differentiator``: the robust exact differentiator
    Levant's second-order sliding-mode differentiator of the signal ``v``
    (it replaces `flc_blocks.differentiator`, same input and outputs).
    Its gains grow with the error only as :math:`|e|^{2/3}`,
    :math:`|e|^{1/2}`, :math:`\\mathrm{sign}`, not linearly.

``hodo``: the higher-order disturbance observer
    Estimates d, d' and d'' from (x1, x2, u) through the plant model, so
    the SLDO's xi1, xi2 follow from its states without differentiating any
    signal (it replaces the BNDO *and* the differentiator inside the SLDO:
    ``fb.sldo(..., front=hodo(model))``).

How the observer replaces the BNDO and the differentiator
----------------------------------------------------------
With the SLDO's estimate in the inner BNDO's innovation (docs/deviations.md,
'The BNDO inside the SLDO'), (7) gives
:math:`\\dot{\\hat d}_{BN} = l_1 (d - \\hat d_{SL})`, hence
:math:`\\ddot{\\hat d}_{BN} = l_1 (\\dot d - \\tau)` with
:math:`\\tau = \\dot{\\hat d}_{SL} = \\xi_1 + \\eta\\xi_2 - \\tau_n`
((16), (17)).  The last is implicit in :math:`\\xi_2`; solved,

.. math:: \\xi_1 = l_1 (d - \\hat d_{SL}), \\qquad
          \\xi_2 = \\frac{l_1 (\\dot d - \\xi_1 + \\tau_n)}{1 + \\eta l_1}

Both are known functions of d and d', which the observer estimates; with
:math:`\\hat d_0 \\approx d`, :math:`\\hat d_1 \\approx \\dot d`:

.. math:: \\xi_1 = l_1 (\\hat d_0 - \\hat d_{SL}), \\qquad
          \\xi_2 = \\frac{l_1 (\\hat d_1 - \\xi_1 + w)}{1 + \\eta l_1},
          \\qquad \\dot w = (\\tau_n - w) / T_n

where w stands for the learner's output :math:`\\tau_n`.  Taking
:math:`\\tau_n` itself would close an algebraic loop through the learner's
block (which reads xi1, xi2); w follows it with the time constant
:math:`T_n` (``tau_lag``, 0.01 s).  A lag on :math:`\\tau` instead would
not do: :math:`\\tau` contains :math:`-\\eta l_1` times the lagged signal,
which turns a lag T into an error of :math:`\\eta l_1 T/(1 + \\eta l_1)`
times :math:`\\dot\\tau`, 0.05 s of lead for T = 0.05 s (tried: the late
max ``|x1|`` doubled).  The lag on :math:`\\tau_n` enters :math:`\\tau` only as
:math:`T_n \\dot\\tau_n / (1 + \\eta l_1)`, and
:math:`|\\dot\\tau_n| \\le 2\\alpha` (the appendix), under 1e-5 with
the paper's numbers.  With exact estimates the SLDO's error then obeys
(43), :math:`(1 + \\eta l_1)\\dot e_d = -l_1 e_d + \\tau_n + \\dot d`.
The measurement noise enters only through the observer's estimates of d
and d', which are low-pass in the noise (no derivative of a measured signal
is formed), not through an :math:`\\eta`-weighted derivative.

Sampled data.  In the sampled-data loop at 1 ms (`flc_blocks.closed_loop`
``sampled=True``: the observer sees the plant's states only at the samples)
the BNDO's estimate is a staircase, and a differentiator of it, linear or
Levant's, sees its steps: over a 30 s scenario the late max ``|x1|`` (25-30 s)
is 0.34 with the filter (wf = 50) and 0.89 with Levant's (L = 30), against
0.0035 with the observer (wo = 20), which differentiates nothing
(tests/test_derivatives.py, ``test_sampled_loop_at_1ms``).

References
----------
A. Levant, "Higher-order sliding modes, differentiation and output-feedback
control", Int. J. Control 76(9-10), 924-941, 2003: the arbitrary-order
robust exact differentiator, here of order n = 2 (three states).

K.-S. Kim, K.-H. Rew and S. Kim, "Disturbance observer for estimating
higher order disturbances in time series expansion", IEEE Trans. Automatic
Control 55(8), 1905-1911, 2010: the higher-order disturbance observer, the
nonlinear disturbance observer (the paper's (7)) extended to estimate the
disturbance's derivatives, d being modelled as a polynomial in time.
"""

from functools import partial

import numpy as np

from .parameters import defaults
from .plant import _check_model, _model_functions, _model_params, _start
from .realization import Kernel, block, moved_to_params, naming, scratch
from .validation import check_positive

__all__ = ["levant_differentiator", "hodo", "check_hodo", "LEVANT_LAMBDAS",
           "LAMBDA_NAMES", "levant_layer_polynomial", "hodo_polynomial",
           "higher_order_observer", "observer_gain_names", "check_observer"]

#: The parameters of Levant's (2003) gains (lambda_0, lambda_1, lambda_2)
#: for n = 2, and their values (`flc_blocks.parameters`).
LAMBDA_NAMES = ("lam0", "lam1", "lam2")
LEVANT_LAMBDAS = tuple(defaults(*LAMBDA_NAMES).values())


def levant_layer_polynomial(h, lambdas=LEVANT_LAMBDAS):
    """Error polynomial of the Levant differentiator inside its boundary
    layers, where it is linear (see `levant_differentiator`).

    .. math:: s^3 + \\frac{\\lambda_2}{h} s^2
              + \\frac{\\lambda_1\\lambda_2}{h^2} s
              + \\frac{\\lambda_0\\lambda_1\\lambda_2}{h^3}

    Examples
    --------
    >>> levant_layer_polynomial(1.0).tolist()
    [1.0, 2.0, 3.0, 3.3000000000000003]
    """
    l0, l1, l2 = lambdas
    return np.array([1.0, l2 / h, l1 * l2 / h ** 2, l0 * l1 * l2 / h ** 3])


def _levant_make(jit):
    """The kernel of `levant_differentiator`."""
    @jit
    def power(e, gamma, eps):
        """|e|^gamma sign(e), linear inside |e| < eps."""
        if abs(e) < eps:
            return eps ** (gamma - 1.0) * e
        return abs(e) ** gamma * (1.0 if e > 0 else -1.0)

    @jit
    def rates(x, u, p, dx):
        L, h = p[0], p[1]
        nu0 = -p[4] * L ** (1 / 3) * power(x[0] - u[0], 2 / 3,
                                           L * h ** 3) + x[1]
        nu1 = -p[3] * L ** 0.5 * power(x[1] - nu0, 0.5,
                                       L * h ** 2) + x[2]
        dx[0] = nu0
        dx[1] = nu1
        dx[2] = -p[2] * L * power(x[2] - nu1, 0.0, L * h)

    @jit
    def update(t, x, u, p, dx):
        rates(x, u, p, dx)

    @jit
    def output(t, x, u, p, y):
        dx = scratch(3)
        rates(x, u, p, dx)
        y[0] = x[1]                    # xi1 = z1
        y[1] = dx[1]                   # xi2 = nu1 = z1'

    return update, output


def levant_differentiator(*args, name="diff", params=None, **kwargs):
    """Levant's (2003) second-order robust exact differentiator of ``v``.

    Levant's differentiator of order n = 2, with
    :math:`\\lfloor e \\rceil^{\\gamma} = |e|^{\\gamma}\\,\\mathrm{sign}(e)`
    and :math:`|\\dddot v| \\le L`:

    .. math::
        \\dot z_0 = \\nu_0, \\quad
        \\nu_0 = -\\lambda_2 L^{1/3} \\lfloor z_0 - v \\rceil^{2/3} + z_1,

        \\dot z_1 = \\nu_1, \\quad
        \\nu_1 = -\\lambda_1 L^{1/2} \\lfloor z_1 - \\nu_0 \\rceil^{1/2} + z_2,

        \\dot z_2 = -\\lambda_0 L \\lfloor z_2 - \\nu_1 \\rceil^{0}

    In continuous time, after a finite time, :math:`z_i = v^{(i)}` exactly
    when :math:`|\\dddot v| \\le L` and there is no noise; with noise of
    size :math:`\\epsilon` the errors are of order
    :math:`L^{i/3}\\epsilon^{(3-i)/3}` (Levant 2003).

    Outputs: :math:`\\xi_1 = z_1` and :math:`\\xi_2 = \\nu_1 = \\dot z_1`,
    Levant's own estimate of :math:`\\ddot v` from the second equation,
    rather than :math:`z_2`.  Inside the SLDO the estimate of
    :math:`\\ddot v` feeds back into v'' with the gain :math:`-\\eta l_1`
    (-50 with the paper's numbers); through :math:`z_2`, one integration
    later, that loop is unstable (linearized in the boundary layers below,
    with the paper's numbers and h = 0.01 s, it has poles near
    :math:`+204 \\pm 486j`), while through :math:`\\nu_1` it is stable
    (tested).  As with the linear filter,
    :math:`\\xi_2` is then exactly the derivative of :math:`\\xi_1`.

    Discretization (the paper's 1 ms).  The right-hand side is discontinuous
    (sign) and not Lipschitz at 0 (the roots); an explicit step of it
    chatters.  Here each power is smoothed inside a boundary layer of
    width :math:`\\varepsilon_k`, where it is replaced by the linear
    function that meets it at :math:`|e| = \\varepsilon_k`:

    .. math:: \\lfloor e \\rceil^{\\gamma} \\to
              \\varepsilon^{\\gamma - 1} e \\ \\text{ for } |e| < \\varepsilon,
              \\qquad \\varepsilon_0 = L h^3,\\ \\varepsilon_1 = L h^2,\\
              \\varepsilon_2 = L h

    for the three equations (the layers scale with the differentiator's
    homogeneity, so one time h sets them).  Inside the layers the
    differentiator is linear with error polynomial
    `levant_layer_polynomial` (roots of size about 1/h), outside them its
    gains are smaller than these, so the continuous block is Lipschitz with
    a constant of order 1/h and RK4 at step dt is stable for h well above
    dt: with h = 0.01 s the linearized SLDO loop has the poles
    :math:`-44.6 \\pm 1232j`, -111 and -0.098 rad/s, so
    :math:`|\\lambda|\\,dt \\le 1.24` at 1 ms, inside RK4's stability
    region (it ends near 2.8 on the imaginary axis); h = 0.005 s doubles
    them, to its edge.  The price: for
    :math:`|\\dddot v| \\le L` the errors are no longer 0 but of order
    :math:`L h^{3-i}` (:math:`L h^2` for :math:`\\xi_1`, :math:`L h` for
    :math:`\\xi_2`), the same order as Levant's accuracy under sampling with
    step :math:`\\tau = h`.  The same continuous block then serves the
    continuous, discrete and sampled-data loops.

    Parameters
    ----------
    *args
        The 0.1 positional spellings of the parameters (deprecated; give
        them in ``params=``, docs/migration.md).
    name : str
        The block's name in a diagram (``"diff"``, as the filter's).
    params : dict, optional
        python-control's parameter keyword, by name: ``L`` (10), the
        Lipschitz constant of :math:`\\ddot v`, the tuning parameter;
        ``h`` (0.01 s), the boundary-layer time (keep it several steps of
        the simulation: at 1 ms, 0.005 s or more); ``lam0``, ``lam1``,
        ``lam2``, Levant's :math:`(\\lambda_0, \\lambda_1, \\lambda_2)` =
        (1.1, 1.5, 2); all > 0, checked at run time too.
    **kwargs
        python-control's naming keywords and time base (`flc_blocks.plant`);
        `flc_blocks.sldo` takes the continuous block and discretizes the
        whole observer.

    Returns
    -------
    control.NonlinearIOSystem
        Input ``v``; states ``z0``, ``z1``, ``z2`` (starting at 0, as the
        BNDO's estimate does); outputs ``xi1``, ``xi2``; parameters ``L``,
        ``h``, ``lam0``, ``lam1``, ``lam2``, all positive (checked at run
        time too).

    Examples
    --------
    A parabola v = t^2 at t = 1 with the states on it: xi1 = 2, xi2 = 2.

    >>> diff = levant_differentiator()
    >>> diff.output(1.0, [1.0, 2.0, 2.0], [1.0]).round(12).tolist()
    [2.0, 2.0]
    """
    params = moved_to_params(
        "levant_differentiator", kwargs, params, ("L", "h", "lambdas"), args,
        convert={"lambdas": lambda v: dict(zip(LAMBDA_NAMES, v))})
    own = defaults("L", "h", *LAMBDA_NAMES)
    return block(Kernel(_levant_make, params=own),
                 **naming("levant_differentiator", kwargs, name,
                          inputs=["v"], outputs=["xi1", "xi2"],
                          states=["z0", "z1", "z2"]),
                 name=name, params=params)


def hodo_polynomial(wo):
    """Error polynomial of `hodo` with its default gains,
    :math:`(s + \\omega_o)^3`.

    Examples
    --------
    >>> hodo_polynomial(2.0).tolist()
    [1.0, 6.0, 12.0, 8.0]
    """
    return np.poly(-wo * np.ones(3))


def observer_gain_names(n, order, channel=1):
    """The parameter names of the higher-order observer's gain rows: the
    entry multiplying x_k in the row of the i-th estimate is
    ``<letter k><i>`` (``a0``, ``b0``, ... for x1, x2, ...), with the suffix
    ``_<j>`` for channel j >= 2.

    Parameters
    ----------
    n : int
        The model's order.
    order : int
        The observer's order m (estimates of d_j, ..., d_j^(m-1)).
    channel : int
        The disturbed channel j.

    Returns
    -------
    list of str
        n m names, the rows' entries state by state (``p[k m + i]``).

    Examples
    --------
    >>> observer_gain_names(2, 3)
    ['a0', 'a1', 'a2', 'b0', 'b1', 'b2']
    >>> observer_gain_names(3, 1, channel=3)
    ['a0_3', 'b0_3', 'c0_3']
    """
    suffix = "" if channel == 1 else f"_{channel}"
    return [f"{chr(ord('a') + k)}{i}{suffix}" for k in range(n)
            for i in range(order)]


def _estimator(model, channel, m, offset, jit):
    """The higher-order observer's equations for channel ``channel``, order
    ``m``: the estimates dhat_i = z_i + L_i x and the rates of z
    (`higher_order_observer`); ``p[k m + i]`` the entry at x_{k+1} of row
    i, ``u`` = [x1, ..., xn, u, ...]; the model's parameters from
    ``p[offset]`` on."""
    fa, fb = _model_functions(model, jit, offset)
    n, j = model.n, channel - 1

    @jit
    def estimate(x, u, p, i):
        """dhat_i = z_i + L_i x."""
        e = x[i]
        for k in range(n):
            e += p[k * m + i] * u[k]
        return e

    @jit
    def rates(x, u, p, dx):
        """z_i' = -c_i dhat_0 - L_i f(x, u) + dhat_{i+1}, dhat_m := 0."""
        d0 = estimate(x, u, p, 0)
        g = fa(u, p) + fb(u, p) * u[n]
        for i in range(m):
            nxt = estimate(x, u, p, i + 1) if i < m - 1 else 0.0
            r = -p[j * m + i] * d0
            for k in range(n):
                r -= p[k * m + i] * (u[k + 1] if k < n - 1 else g)
            dx[i] = r + nxt

    return estimate, rates


def _hodo_make(model, channel, jit):
    """The kernel of `hodo` for the design model ``model``: the estimator
    of order 3 for channel ``channel``, and the SLDO's xi1, xi2, w."""
    n = model.n
    estimate, rates = _estimator(model, channel, 3, 3 * n + 3, jit)
    k = 3 * n                     # p: the rows, then l1, eta, tau_lag

    @jit
    def update(t, x, u, p, dx):
        rates(x, u, p, dx)
        dx[3] = (u[n + 2] - x[3]) / p[k + 2]

    @jit
    def output(t, x, u, p, y):
        l1 = p[k]
        y[0] = l1 * (estimate(x, u, p, 0) - u[n + 1])
        y[1] = l1 * (estimate(x, u, p, 1) - y[0] + x[3]) / (
            1.0 + p[k + 1] * l1)
        for i in range(3):
            y[2 + i] = estimate(x, u, p, i)

    return update, output


def check_hodo(p, gains=("a0", "a1", "a2")):
    """The observer's run-time rule: a Hurwitz error polynomial.

    :math:`s^3 + a_0 s^2 + a_1 s + a_2` is Hurwitz iff :math:`a_0, a_1, a_2
    > 0` and :math:`a_0 a_1 > a_2` (Routh-Hurwitz); the :math:`b_i` are any
    reals.  ``l1``, ``eta`` and ``tau_lag`` are positive by their declared
    rules (`flc_blocks.parameters`).

    Parameters
    ----------
    p : dict
        The values of ``a0``, ``a1``, ``a2`` (others are ignored).
    gains : tuple of str
        The names of the polynomial's coefficients: the rows' entries at
        the observed channel's state (``a0``, ``a1``, ``a2`` at x1,
        `observer_gain_names`).

    Raises
    ------
    ValueError
        Naming the parameter that breaks the rule.

    Examples
    --------
    >>> p = {"a0": 3.0, "a1": 3.0, "a2": 1.0}
    >>> check_hodo(p)                        # (s + 1)^3
    >>> check_hodo(p | {"a2": 10.0})
    Traceback (most recent call last):
    ...
    ValueError: a2: must be < a0 a1 = 9.0 (a Hurwitz polynomial), got 10.0
    """
    a = [p[k] for k in gains]
    for k, v in zip(gains, a):
        if not v > 0:
            raise ValueError(f"{k}: must be positive (a Hurwitz "
                             f"polynomial), got {v}")
    if not a[0] * a[1] > a[2]:
        raise ValueError(f"{gains[2]}: must be < {gains[0]} {gains[1]} = "
                         f"{a[0] * a[1]} (a Hurwitz polynomial), got {a[2]}")


def hodo(model, wo=50.0, *args, disturbance=None, name="front", params=None,
         **kwargs):
    """Higher-order disturbance observer as the SLDO's front end.

    The time-series-expansion observer of Kim, Rew & Kim (2010) for the
    plant (1), :math:`\\dot x = f(x) + g_1(x) u + g_2 d` with
    :math:`f = [x_2, a(x)]^T`, :math:`g_1 = [0, b(x)]^T`,
    :math:`g_2 = [1, 0]^T`,
    d modelled by :math:`\\dddot d = 0`; written, like the BNDO (7), with
    auxiliary states :math:`z_i` and gain rows :math:`L_i = [a_i, b_i]`:

    .. math::
        \\hat d_i = z_i + a_i x_1 + b_i x_2, \\qquad i = 0, 1, 2,

        \\dot z_i = -a_i \\hat d_0 - a_i x_2 - b_i\\,(a(x) + b(x) u)
                    + \\hat d_{i+1} \\quad (\\hat d_3 := 0)

    so that :math:`\\dot{\\hat d}_i = a_i (d - \\hat d_0) + \\hat d_{i+1}`,
    and the errors :math:`e_i = d^{(i)} - \\hat d_i` obey
    :math:`\\dot e_i = e_{i+1} - a_i e_0` (:math:`e_3 = \\dddot d`), with the
    characteristic polynomial :math:`s^3 + a_0 s^2 + a_1 s + a_2`: exact in
    steady state for a d quadratic in time.  By default
    :math:`(a_0, a_1, a_2) = (3\\omega_o, 3\\omega_o^2, \\omega_o^3)`, all
    three poles at :math:`-\\omega_o` (`hodo_polynomial`); the second-channel
    gains :math:`b_i` (0 by default, as the paper's l2 = 0) change only how
    x2's noise enters, not the error dynamics.

    The SLDO's derivatives follow algebraically from the states (module
    notes):

    .. math:: \\xi_1 = l_1 (\\hat d_0 - \\hat d_{SL}), \\qquad
              \\xi_2 = \\frac{l_1 (\\hat d_1 - \\xi_1 + w)}{1 + \\eta l_1},
              \\qquad \\dot w = (\\tau_n - w) / T_n

    Parameters
    ----------
    model : Model
        The design model a(x), b(x).
    wo : float
        Observer bandwidth, rad/s, > 0 (sets the default gains).  50 by
        default, the choice of `flc_blocks.reproduce.derivatives.choose_default`
        (docs/reproduction/derivatives.md).
    *args
        The 0.1 positional spellings of the parameters (deprecated; give
        them in ``params=``, docs/migration.md).
    disturbance : str, optional
        The model's disturbance it estimates, by name (its first by
        default).  For a disturbance in channel j >= 2 the rows are
        named by `observer_gain_names` (suffix ``_j``), the polynomial's
        gains are the entries at x_j and the others stay 0;
        docs/nth_order.md, 'The SLDO'.
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword, by name: the rows ``a0``,
        ``a1``, ``a2`` (:math:`(a_0, a_1, a_2)`, those from ``wo`` by
        default; the error polynomial Hurwitz, all > 0 and :math:`a_0 a_1
        > a_2`, `check_hodo`) and ``b0``, ``b1``, ``b2`` (any reals, 0);
        ``l1`` (5, the SLDO's BNDO gain, shared with (26)), ``eta`` (10,
        the coefficient of (17), shared with it), ``tau_lag`` (:math:`T_n`
        = 0.01 s, how fast w follows the learner's output); checked at run
        time too.  The initial state z_i(0) = -(a_i x1 + b_i x2) depends on
        the gains: to run other gains from dhat_i(0) = 0, build the block
        with them and take `flc_blocks.initial_state` of that.
    **kwargs
        python-control's naming keywords and time base (`flc_blocks.plant`);
        `flc_blocks.sldo` takes the continuous block and discretizes the
        whole observer.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``x1``, ``x2``, ``u``, ``dhat_in`` (the SLDO's estimate),
        ``tau_n`` (the learner's output, read by the update only, so no
        algebraic loop); states ``z0``, ``z1``, ``z2``, ``w``; outputs
        ``xi1``, ``xi2``, ``dhat0``, ``dhat1``, ``dhat2``; parameters
        ``a0``, ``a1``, ``a2``, ``b0``, ``b1``, ``b2``, ``l1``, ``eta``,
        ``tau_lag``.  Initial state :math:`\\hat d_i(0) = 0`, w(0) = 0
        (as :math:`\\tau_n(0) = 0`).

    Examples
    --------
    >>> from flc_blocks import paper_model
    >>> obs = hodo(paper_model(), wo=2.0)
    >>> [obs.params[k] for k in ("a0", "a1", "a2")]
    [6.0, 12.0, 8.0]
    """
    model = _check_model(model)
    wo = check_positive("wo", wo)
    _, channel, _ = model.pick(disturbance)
    names = observer_gain_names(model.n, 3, channel)
    main = names[3 * (channel - 1):3 * channel]
    params = moved_to_params(
        "hodo", kwargs, params, ("l1", "eta", "gains", "gains2", "tau_lag"),
        args, convert={"gains": lambda v: dict(zip(main, v)),
                       "gains2": lambda v: dict(zip(names[3:6], v))})
    rows = dict.fromkeys(names, 0.0) | dict(zip(main, (3 * wo, 3 * wo * wo,
                                                       wo ** 3)))
    own, _ = _model_params(model, rows | defaults("l1", "eta", "tau_lag"))
    kernel = Kernel(partial(_hodo_make, model, channel), params=own,
                    x0=partial(_observer_x0, model.n, 3, tuple(rows), 1),
                    validate=partial(check_hodo, gains=tuple(main)))
    return block(kernel, **naming("hodo", kwargs, name,
                                  inputs=[*model.states, "u", "dhat_in",
                                          "tau_n"],
                                  outputs=["xi1", "xi2", "dhat0", "dhat1",
                                           "dhat2"],
                                  states=["z0", "z1", "z2", "w"]),
                 name=name, params=params)


def _observer_x0(n, m, names, extra, *state):
    """z_i(0) = -L_i x(0), so that dhat_i(0) = 0; then ``extra`` zeros
    (hodo's w(0) = 0)."""
    params, x = state[-1], _start(state[:-1], n)
    return np.array([-sum(params[names[k * m + i]] * x[k] for k in range(n))
                     for i in range(m)] + [0.0] * extra)


def check_observer(p, names, m, channel):
    """The higher-order observer's run-time rule: its error polynomial
    :math:`s^m + c_0 s^{m-1} + \\dots + c_{m-1}` Hurwitz, the c_i the
    rows' entries at the channel (the others any real).

    Parameters
    ----------
    p : dict
        The gains by name.
    names : sequence of str
        `observer_gain_names` of the block.
    m, channel : int
        Its order and channel.

    Raises
    ------
    ValueError
        Naming the gains and the polynomial's roots.
    """
    main = [names[(channel - 1) * m + i] for i in range(m)]
    roots = np.roots([1.0] + [p[k] for k in main])
    if not np.all(roots.real < 0):
        raise ValueError(f"{', '.join(main)}: s^{m} + ... must be Hurwitz "
                         f"(the observer's error polynomial), its roots are "
                         f"{np.sort_complex(roots).tolist()}")


def _observer_make(model, channel, m, jit):
    """The kernel of `higher_order_observer`."""
    estimate, rates = _estimator(model, channel, m, model.n * m, jit)

    @jit
    def update(t, x, u, p, dx):
        rates(x, u, p, dx)

    @jit
    def output(t, x, u, p, y):
        for i in range(m):
            y[i] = estimate(x, u, p, i)

    return update, output


def higher_order_observer(model, order=None, *, disturbance=None, wo=50.0,
                          name="hodo", params=None, **kwargs):
    """The higher-order disturbance observer of one channel, any order.

    For the disturbance d_j of channel j of an n-th order model
    (docs/nth_order.md), modelled as a polynomial in time of degree below
    m (:math:`d_j^{(m)} = 0`), with gain rows :math:`L_i = c_i e_j`:

    .. math::
        \\hat d_{j,i} = z_i + L_i x, \\qquad
        \\dot z_i = -c_i \\hat d_{j,0} - L_i f(x, u) + \\hat d_{j,i+1}
        \\quad (\\hat d_{j,m} := 0)

    with :math:`f_k = x_{k+1}` (k < n), :math:`f_n = a(x) + b(x) u`.  Then
    :math:`\\dot e_i = e_{i+1} - c_i e_0` for
    :math:`e_i = d_j^{(i)} - \\hat d_{j,i}` (:math:`e_m = d_j^{(m)}`): the
    error polynomial :math:`s^m + c_0 s^{m-1} + \\dots + c_{m-1}`, so a
    d_j polynomial of degree below m is estimated exactly in steady state,
    with its m - 1 derivatives.  By default :math:`(s + \\omega_o)^m`.
    The full law (`flc_blocks.flc_sldo` ``orders="full"``) needs the
    estimates of d_j, ..., :math:`d_j^{(n-j)}`, m >= n - j + 1; the order
    defaults to one more, n - j + 2, so that ramps reach even the last
    estimate exactly (for the paper's n = 2 the m = 3 of `hodo`, whose
    estimator this is: `hodo` adds the SLDO's outputs).

    Parameters
    ----------
    model : Model
        The design model a(x), b(x).
    order : int, optional
        m >= 1; n - j + 2 by default.
    disturbance : str, optional
        The model's disturbance, by name; its first by default.
    wo : float
        Bandwidth, rad/s, > 0: the default gains, all m poles at -wo (50,
        as `hodo`'s).
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword: the rows' entries by name
        (`observer_gain_names`; the entries at x_j are
        :math:`(c_0, \\dots, c_{m-1})`, a Hurwitz polynomial's, those of
        ``wo`` by default), checked by `check_observer` at run time too.
    **kwargs
        python-control's naming keywords and time base (`flc_blocks.plant`).

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``x1``, ..., ``xn``, ``u``; states ``z0``, ..., ``z{m-1}``
        (from :math:`\\hat d_{j,i}(0) = 0`); outputs the estimates by
        `flc_blocks.controllers.derivative_name` (``dhat``, ``dhat_rate``,
        ``dhat_d2``, ...), the inputs of the law of the same names.

    Examples
    --------
    >>> from flc_blocks import paper_model
    >>> obs = higher_order_observer(paper_model(), wo=2.0)
    >>> obs.output_labels
    ['dhat', 'dhat_rate', 'dhat_d2']
    >>> [obs.params[k] for k in ("a0", "a1", "a2")]      # (s + 2)^3
    [6.0, 12.0, 8.0]
    """
    from .controllers import derivative_name
    model = _check_model(model)
    _, j, estimate = model.pick(disturbance)
    n = model.n
    m = n - j + 2 if order is None else order
    if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or m < 1:
        raise ValueError(f"order: must be an integer >= 1, got {order!r}")
    m = int(m)
    names = observer_gain_names(n, m, j)
    main = names[(j - 1) * m:j * m]
    params = moved_to_params("higher_order_observer", kwargs, params, (),
                             convert={"gains": lambda v: dict(zip(main, v))})
    c = np.poly(-check_positive("wo", wo) * np.ones(m))[1:]
    own = dict.fromkeys(names, 0.0) | {k: float(v) for k, v in zip(main, c)}
    own, _ = _model_params(model, own)
    kernel = Kernel(partial(_observer_make, model, j, m), params=own,
                    x0=partial(_observer_x0, n, m, tuple(names), 0),
                    validate=partial(check_observer, names=tuple(names),
                                     m=m, channel=j))
    return block(kernel, **naming("higher_order_observer", kwargs, name,
                                  inputs=[*model.states, "u"],
                                  outputs=[derivative_name(estimate, i)
                                           for i in range(m)],
                                  states=[f"z{i}" for i in range(m)]),
                 name=name, params=params)
