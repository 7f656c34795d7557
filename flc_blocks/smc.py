"""Sliding-mode control with the disturbance estimate in the sliding surface.

The paper's peer for mismatched disturbances (its reference Yang2013):
J. Yang, S. Li and X. Yu, "Sliding-mode control for systems with mismatched
uncertainties via a disturbance observer", *IEEE Trans. Industrial
Electronics* 60(1), 160-169, 2013.  For the plant (1),
:math:`\\dot x_1 = x_2 + d`, :math:`\\dot x_2 = a(x) + b(x) u`, the sliding
surface contains the disturbance estimate,

.. math:: s = x_2 + c\\,x_1 + \\hat d,

so that on :math:`s = 0` the mismatched disturbance is cancelled where it
enters, :math:`\\dot x_1 = -c\\,x_1 + (d - \\hat d)`.  `smc_do` is that
controller as a block; it takes ``dhat`` from the BNDO (7) (`closed_loop`
kind ``"smc-do"``) or, with ``rate=True``, ``dhat`` and ``dhat_rate`` from
the SLDO (kind ``"smc-sldo"``).
"""

from functools import partial

import numpy as np

from .controllers import _estimates, _inverse
from .parameters import PARAMETERS, check, defaults
from .plant import _check_model, _model_params
from .realization import Kernel, block, moved_to_params, naming
from .validation import check_vector

__all__ = ["smc_do", "surface_gain_names"]


def smc_do(model, *args, rate=False, name="smc_do", params=None, **kwargs):
    """Sliding-mode controller with a disturbance-observer sliding surface.

    .. math::
        s = x_2 + c\\,x_1 + \\hat d, \\qquad
        u = -b^{-1}(x)\\,\\Big(a(x) + c\\,(x_2 + \\hat d)
            \\;[+\\,\\dot{\\hat d}]\\; + k\\,\\mathrm{sat}(s/\\phi)\\Big)

    with :math:`\\mathrm{sat}(v) = \\max(-1, \\min(1, v))`; the bracketed
    term only with ``rate=True``.

    **Derivation.**  Along the plant (1), with :math:`e_d = d - \\hat d`,

    .. math:: \\dot s = a(x) + b(x) u + c\\,(x_2 + d) + \\dot{\\hat d}.

    The law cancels a(x) and the estimated part of the mismatched term,
    :math:`c\\,(x_2 + \\hat d)`, and adds a switching term, so that

    .. math::
        \\dot s = c\\,e_d + \\dot{\\hat d} - k\\,\\mathrm{sat}(s/\\phi)
        \\quad \\text{(default)}, \\qquad
        \\dot s = c\\,e_d - k\\,\\mathrm{sat}(s/\\phi)
        \\quad (\\text{rate=True, } \\dot{\\hat d} \\text{ given exactly}).

    With the BNDO, :math:`\\dot{\\hat d} = l_1 e_d` (9), so by default
    :math:`\\dot s = (c + l_1)\\,e_d - k\\,\\mathrm{sat}(s/\\phi)`.

    *Reaching condition.*  Outside the boundary layer
    (:math:`|s| > \\phi`), :math:`s\\dot s \\le -|s|\\,(k - (c + l_1)
    e_d^*)`, :math:`e_d^* = \\sup|e_d|`: the layer is reached if
    :math:`k > (c + l_1) e_d^*` (``rate=True``: :math:`k > c\\,e_d^*`),
    after at most :math:`(|s(0)| - \\phi)/(k - (c + l_1) e_d^*)`; with
    :math:`e_d \\equiv 0` (d = 0, exact model) exactly after
    :math:`t_r = (|s(0)| - \\phi)/k`, s falling at the rate k.  Inside the
    layer the law is linear, :math:`\\dot s = (c + l_1) e_d - \\lambda s`,
    :math:`\\lambda = k/\\phi`: s stays in it and decays to 0 as
    :math:`e_d \\to 0`.

    *Sliding dynamics.*  From (1), :math:`x_2 = s - c\\,x_1 - \\hat d`, so

    .. math:: \\dot x_1 = -c\\,x_1 + e_d + s,

    and on :math:`s = 0` x1 decays at the rate c, driven only by the
    estimation error, which the BNDO drives to 0 under a constant d
    (:math:`\\dot e_d = -l_1 e_d`): no steady-state error.  With d = 0 the
    BNDO's estimate stays 0 and the controller is the conventional SMC of
    the surface :math:`x_2 + c\\,x_1` (nominal performance kept).

    *Inside the boundary layer* the law is
    :math:`u = -b^{-1}(a + \\lambda c\\,x_1 + (c + \\lambda)(x_2 + \\hat d)
    [+ \\dot{\\hat d}])`: FLC-BNDO (12) (with ``rate=True`` FLC-SLDO (53))
    with :math:`k_1 = c\\lambda`, :math:`k_2 = c + \\lambda`.  With the BNDO
    the loop's poles are :math:`-c, -\\lambda, -l_1` and

    .. math:: \\frac{X_1}{D} = \\frac{s\\,(s + c + \\lambda + l_1)}
              {(s + l_1)(s + c)(s + \\lambda)}.

    **Yang et al.'s law and this block.**  The surface above is Yang, Li
    and Yu's.  Their control law's text was not at hand when this block was
    written; what was is their theorem's condition on the switching gain,
    :math:`k > (c + l\\,g_2)\\,e_d^*` (the book version: S. Li, J. Yang,
    W.-H. Chen, X. Chen, *Disturbance Observer-Based Control: Methods and
    Applications*, CRC Press 2014, Theorem 9.1; :math:`l\\,g_2 = l_1`
    here).  That is the reaching condition derived above for the law
    *without* a :math:`\\dot{\\hat d}` term, whose :math:`\\dot{\\hat d} =
    l_1 e_d` the switching gain must dominate; the law with the term would
    need only :math:`k > c\\,e_d^*`.  So the default is the law without it,
    which is also the only one the BNDO allows (its estimate's rate needs
    d).  ``rate=True`` adds the rate, for an observer that outputs one (the
    SLDO's ``dhat_rate``).  A switching law proper uses
    :math:`k\\,\\mathrm{sgn}(s)`; here the switching is
    :math:`k\\,\\mathrm{sat}(s/\\phi)`, a boundary layer of width
    :math:`\\phi`, so that a fixed-step simulation at 1 ms does not chatter
    (:math:`\\lambda\\,\\Delta t = 0.04` at the defaults, well inside RK4's
    stability region); :math:`\\phi \\to 0` is the switching law.

    Guard: where :math:`|b(x)| < 10^{-12}` the block raises
    `FloatingPointError`, as the FLC laws do (`flc_blocks.controllers`).

    Parameters
    ----------
    model : Model
        The design model a(x), b(x).
    *args
        The 0.1 positional spellings of the parameters (deprecated; give
        them in ``params=``, docs/migration.md).
    rate : bool
        Add the input ``dhat_rate`` and the term :math:`\\dot{\\hat d}`
        (for any n: each disturbance's rate where n - j >= 1, as
        `flc_blocks.flc_sldo`).
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword, by name: the surface's slope
        ``c_s`` (> 0, the rate at which x1 decays on it; the peer's 1), the
        switching gain ``k_s`` (> 0; 4) and the boundary layer's width
        ``phi_s`` (> 0; 0.1).  For an n-th order model the surface is
        :math:`s = \\hat z_n + \\sum_{m<n} \\sigma_m \\hat z_m`
        (:math:`\\hat z` the estimated output coordinates,
        docs/nth_order.md), on which x1 obeys :math:`\\sigma(D) x_1 = 0` up
        to the estimation errors, :math:`\\sigma(s) = s^{n-1} +
        \\sigma_{n-1} s^{n-2} + \\dots + \\sigma_1` Hurwitz, its
        coefficients the parameters `surface_gain_names` (those of
        :math:`(s + 1)^{n-1}` by default).  The law cancels a(x) and
        :math:`\\sum_m \\sigma_m \\hat z_{m+1}`, so that :math:`\\dot s =
        -k\\,\\mathrm{sat}(s/\\phi)` plus the estimation errors, as for n =
        2 (its reaching condition for any n: docs/nth_order.md).
    **kwargs
        python-control's naming keywords and time base (`flc_blocks.plant`).

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``x1``, ``x2``, ``dhat`` (and ``dhat_rate``); output ``u``;
        parameters ``c_s``, ``k_s``, ``phi_s``.  For an n-th order model
        inputs ``x1``, ..., ``xn`` and each disturbance's estimate (and
        rate).

    Examples
    --------
    From x = (1, 1), dhat = 0 the surface is s = 2, outside the layer, so
    u = -(a(1, 1) + c x2 + k) = -(0.88037 + 1 + 4):

    >>> from flc_blocks import paper_model
    >>> ctrl = smc_do(paper_model())
    >>> round(float(ctrl.output(0, [], [1.0, 1.0, 0.0])[0]), 5)
    -5.88037

    On the surface (s = 0) only the equivalent control remains:

    >>> round(float(ctrl.output(0, [], [0.5, -0.5, 0.0])[0]), 5)  # -(a + c x2)
    -1.412
    """
    model = _check_model(model)
    n = model.n
    names = surface_gain_names(n)
    params = moved_to_params("smc_do", kwargs, params, ("c", "k", "boundary"),
                             args, convert={
                                 "c": partial(_surface, n),
                                 "k": lambda v: {"k_s": v},
                                 "boundary": lambda v: {"phi_s": v}})
    if not isinstance(rate, bool):
        raise TypeError(f"rate: expected True or False, got {rate!r}")
    estimates, slots = _estimates(
        model, (lambda j: min(1, n - j)) if rate else (lambda j: 0))
    gains = _surface(n, PARAMETERS["c_s"].default) | defaults("k_s", "phi_s")
    values, _ = _model_params(model, gains)
    kernel = Kernel(partial(_make, model, slots), params=values,
                    validate=partial(_check_surface, tuple(names)))
    return block(kernel, **naming("smc_do", kwargs, name,
                                  inputs=list(model.states) + estimates,
                                  outputs=["u"]),
                 name=name, params=params)


def _surface(n, c):
    """The surface's gains: ``c_s`` = c (n = 2), those of (s + c)^(n-1)
    (n >= 3, a float c) or the coefficients sigma_1..sigma_{n-1} given."""
    names = surface_gain_names(n)
    if np.ndim(c) == 0:
        sigma = np.poly(-check("c_s", c) * np.ones(n - 1))[:0:-1]
    else:
        sigma = check_vector("c", c, n - 1)
    return {k: float(v) for k, v in zip(names, sigma)}


def _check_surface(names, values):
    """The surface's polynomial Hurwitz (the n >= 3 rule; for n = 2 c_s >
    0 is the whole rule)."""
    sigma = [values[k] for k in names]
    if len(sigma) > 1 and not np.all(
            np.roots(np.r_[1.0, sigma[::-1]]).real < 0):
        raise ValueError(f"{', '.join(names)}: the surface's polynomial "
                         f"s^{len(sigma)} + ... with {list(names)} = {sigma} "
                         f"must be Hurwitz")


def surface_gain_names(n):
    """The sliding surface's gains: ``c_s`` for n = 2 (the paper's peer),
    ``c_s1``, ..., ``c_s{n-1}`` otherwise.

    Parameters
    ----------
    n : int
        The model's order.

    Returns
    -------
    list of str

    Examples
    --------
    >>> surface_gain_names(2), surface_gain_names(4)
    (['c_s'], ['c_s1', 'c_s2', 'c_s3'])
    """
    return ["c_s"] if n == 2 else [f"c_s{m}" for m in range(1, n)]


def _make(model, slots, jit):
    """The law's kernel (module notes): u = [x1..xn, estimates], the
    estimates by their slots (`flc_blocks.controllers`), p = [sigma_1..
    sigma_{n-1}, k, phi]."""
    n, ne = model.n, slots.size
    law = _inverse(model, jit, n + 1)

    @jit
    def sat(v):
        return min(1.0, max(-1.0, v))

    @jit
    def zhat(u, m):
        """x_{m+1} plus the estimates of its slot."""
        z = u[m]
        for e in range(ne):
            if slots[e] == m:
                z += u[n + e]
        return z

    @jit
    def output(t, x, u, p, y):
        k, phi = p[n - 1], p[n]
        s = u[n - 1]                      # s = x_n + sum sigma_m zhat_m
        for m in range(n - 1):            #     + the estimates of zhat_n
            s += p[m] * zhat(u, m)
        for e in range(ne):
            if slots[e] == n - 1:
                s += u[n + e]
        nu = p[0] * zhat(u, 1)
        for m in range(2, n):
            nu += p[m - 1] * zhat(u, m)
        nu += k * sat(s / phi)
        for e in range(ne):
            if slots[e] == n:
                nu += u[n + e]
        y[0] = law(u, p, nu)

    return None, output
