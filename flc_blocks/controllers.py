"""The feedback-linearizing control laws of the paper, for a model of any
order n (docs/nth_order.md).

All share the form :math:`u = -b^{-1}(x)\\,\\big(a(x) + \\nu\\big)` and differ
in the term :math:`\\nu`.  With the gains :math:`p_m = k_{m+1}` of the
designed polynomial :math:`P(s) = s^n + k_n s^{n-1} + \\dots + k_1`
(:math:`p_n = 1`) and the estimates :math:`\\hat d_{j,i}` of
:math:`d_j^{(i)}` that a law uses,

.. math::
    \\nu = \\sum_{m=0}^{n-1} p_m \\hat z_{m+1} + \\sum_j \\hat d_{j,n-j},
    \\qquad \\hat z_{m+1} = x_{m+1} + \\sum_{j \\le m} \\hat d_{j,m-j}

(terms without an estimate left out).  For the paper's n = 2:

=========  ==============================================================  =====
block      :math:`\\nu`                                                     label
=========  ==============================================================  =====
FLC        :math:`k_1 x_1 + k_2 x_2`                                       (2)
FLC-I      :math:`k_1 x_1 + k_2 x_2 + k_i \\int_0^t x_1`                    (4)
FLC-BNDO   :math:`k_1 x_1 + k_2 (x_2 + \\hat d)`                            (12)
FLC-SLDO   :math:`k_1 x_1 + k_2 (x_2 + \\hat d) + \\dot{\\hat d}`              (53)
=========  ==============================================================  =====

FLC uses no estimate, FLC-BNDO each disturbance's estimate (order 0),
FLC-SLDO by default also its rate (order 1, where the channel's
n - j >= 1), and ``orders="full"`` every derivative the law needs
(order n - j: the laws fed by the higher-order observer).  The blocks
compute :math:`\\nu` in this z-form, in the paper's order of operations.

Gains are python-control parameters (``k1``, ..., ``kn``, ``ki``), set
through ``params=`` and checked at build and at run time by the same rule,
positive (`flc_blocks.parameters`; positive gains are necessary for a
Hurwitz polynomial and for n = 2 sufficient, for n >= 3 and FLC-I
`pole_placement` ensures more by construction and `flc_blocks.poles`
shows it); for n = 2 the paper's k1 = 3, k2 = 5 (ki = 3) are the defaults,
for other n the gains of :math:`(s + 2)^n` (FLC-I: :math:`(s + 2)^{n+1}`),
given as a set (`check_gain_set`); `pole_placement` gives those of any
Hurwitz polynomial.

Guard: the law is singular where b(x) vanishes: on the way to the origin a
trajectory along which b(x) changes sign crosses b = 0, where |u| grows
without bound, and a simulation step may jump over that zero, where |b(x)|
is never small.  So the guard is relative to the model's
:math:`b_{ref} = b(0)` (`flc_blocks.Model.b_ref`, at the model's
parameters when the block is built; the model requires it finite and
nonzero) and catches the sign change: where

.. math:: b(x) / b_{ref} < 10^{-6}

(``B_MIN_RATIO``) the block raises `FloatingPointError` naming itself, the
time and the state, instead of returning a huge or wrong-signed input.  A
state on the other side of b = 0 from the origin raises at once.  The guard
only compares: u is computed as in the equation above, bit for bit (the
paper's b = 1 included).  A run-time ``params`` value that scales b(x)
against the model's moves the threshold with it (by a factor 10^6 it would
reach b = 0); build the model with such values instead.
"""

from functools import partial

import numpy as np

from .parameters import defaults
from .plant import _check_model, _model_functions, _model_params
from .realization import Kernel, block, moved_to_params, naming

__all__ = ["flc", "flc_i", "flc_bndo", "flc_sldo", "B_MIN_RATIO",
           "pole_placement", "gain_names", "default_gains", "check_gain_set",
           "derivative_name", "DEFAULT_ROOT"]

#: The guard's threshold on b(x) / b(0) (module notes).
B_MIN_RATIO = 1e-6

#: The root of the default polynomial for n != 2, (s + 2)^n.
DEFAULT_ROOT = -2.0


def _inverse(model, jit, offset):
    """u = -(a(x) + nu) / b(x), with the guard on b described above; the
    law takes a vector whose first n entries are x1, ..., xn and the
    block's parameters, the model's from ``p[offset]`` on."""
    fa, fb = _model_functions(model, jit, offset)
    scale = 1.0 / model.b_ref
    message = (f"b(x) vanishes or changes sign (b(x)/b(0) < "
               f"{B_MIN_RATIO:g}, b(0) = {model.b_ref:.6g}) in u = -(a(x) + "
               f"nu)/b(x); x1, x2, b =")

    @jit
    def law(v, p, nu):
        bx = fb(v, p)
        if not bx * scale >= B_MIN_RATIO:
            raise FloatingPointError(message, v[0], v[1], bx)
        return -(fa(v, p) + nu) / bx

    return law


def pole_placement(roots=None, *, coefficients=None, integral=False):
    """The gains of a Hurwitz polynomial, by its roots or its coefficients.

    .. math:: s^n + k_n s^{n-1} + \\dots + k_2 s + k_1
              \\qquad (\\text{integral: } s^{n+1} + k_n s^n + \\dots
              + k_1 s + k_i)

    Parameters
    ----------
    roots : sequence of complex, optional
        The closed-loop poles, complex ones in conjugate pairs, all with a
        negative real part.
    coefficients : sequence of float, optional
        Instead of ``roots``: the monic polynomial's coefficients, highest
        power first (the leading 1 included).
    integral : bool
        Gains of FLC-I: the polynomial has degree n + 1, its constant term
        is ``ki``.

    Returns
    -------
    dict
        ``{"k1": ..., "kn": ...}`` (and ``"ki"``), keywords of the laws and
        of `flc_blocks.closed_loop`.

    Examples
    --------
    >>> pole_placement(coefficients=[1, 5, 3])           # the paper's
    {'k1': 3.0, 'k2': 5.0}
    >>> pole_placement([-2, -2, -2])                     # (s + 2)^3
    {'k1': 8.0, 'k2': 12.0, 'k3': 6.0}
    >>> pole_placement([-1, -1, -1], integral=True)      # n = 2, FLC-I
    {'k1': 3.0, 'k2': 3.0, 'ki': 1.0}
    """
    if (roots is None) == (coefficients is None):
        raise TypeError("pole_placement: give either roots or coefficients")
    if roots is not None:
        r = np.atleast_1d(np.asarray(roots, dtype=complex))
        if r.ndim != 1 or not np.all(np.isfinite(r)):
            raise ValueError(f"roots: expected finite numbers, got {roots!r}")
        c = np.poly(r)
        if np.max(np.abs(c.imag)) > 1e-9 * np.max(np.abs(c)):
            raise ValueError(f"roots: complex roots must come in conjugate "
                             f"pairs, got {roots!r}")
        c = c.real
    else:
        c = np.atleast_1d(np.asarray(coefficients, dtype=float))
        if c.ndim != 1 or not np.all(np.isfinite(c)) or c[0] != 1.0:
            raise ValueError(f"coefficients: expected a monic polynomial's "
                             f"finite coefficients, highest power first, got "
                             f"{coefficients!r}")
        r = np.roots(c)
    degree = c.size - 1
    if degree < (3 if integral else 2):
        raise ValueError(f"{'roots' if roots is not None else 'coefficients'}"
                         f": the polynomial needs degree n{' + 1' * integral}"
                         f" >= {3 if integral else 2}, got {degree}")
    if not np.all(r.real < 0):
        raise ValueError(f"{'roots' if roots is not None else 'coefficients'}"
                         f": the polynomial must be Hurwitz (every root with "
                         f"a negative real part), its roots are "
                         f"{np.sort_complex(r).tolist()}")
    n = degree - 1 if integral else degree
    gains = {f"k{m}": float(c[degree - m + 1 - integral]) for m in
             range(1, n + 1)}
    if integral:
        gains["ki"] = float(c[degree])
    return gains


def gain_names(n, integral=False):
    """The gains of an n-th order law: ``k1``, ..., ``kn`` (and ``ki``).

    Examples
    --------
    >>> gain_names(3, integral=True)
    ['k1', 'k2', 'k3', 'ki']
    """
    return [f"k{m}" for m in range(1, n + 1)] + ["ki"] * integral


def default_gains(n, integral=False):
    """The laws' gains by default: the paper's k1 = 3, k2 = 5 (ki = 3) for
    n = 2 (`flc_blocks.parameters`), those of (s + 2)^n (FLC-I: (s +
    2)^(n+1)) otherwise.

    Examples
    --------
    >>> default_gains(2), default_gains(3)
    ({'k1': 3.0, 'k2': 5.0}, {'k1': 8.0, 'k2': 12.0, 'k3': 6.0})
    """
    if n == 2:
        return defaults(*gain_names(2, integral))
    return pole_placement([DEFAULT_ROOT] * (n + integral), integral=integral)


def check_gain_set(n, params, integral=False):
    """Gains given for an order n >= 3 come as a set: all of k1, ..., kn.

    For n = 2 any of the paper's gains may be given alone (the others keep
    the paper's values); for n >= 3 a gain given alone would join those of
    the default (s + 2)^n, a polynomial nobody designed, so it is refused,
    as are the gains of a polynomial of another degree (`pole_placement`
    of too few or too many roots).

    Parameters
    ----------
    n : int
        The law's order.
    params : dict or None
        The parameters given.
    integral : bool
        FLC-I, whose set includes ``ki``.

    Raises
    ------
    ValueError
        Naming the missing gains.
    """
    names = gain_names(n, integral)
    given = [k for k in (params or {}) if k in names]
    if n > 2 and given and len(given) < len(names):
        missing = [k for k in names if k not in given]
        raise ValueError(
            f"params: an order-{n} law takes its gains {names} as a set; "
            f"got {given}, missing {missing} (pole_placement of "
            f"{len(names)} roots{', integral=True' if integral else ''} "
            f"gives them)")


def _old_gains(n, integral, values):
    """The gains from the 0.1 spelling ``gains=`` (a dict or a sequence)."""
    names = gain_names(n, integral)
    if isinstance(values, dict):
        return dict(values)
    if np.shape(values) != (len(names),):
        raise ValueError(f"gains: expected {len(names)} values {names}, got "
                         f"{values!r}")
    return dict(zip(names, values))


def _gain_params(factory, model, args, kwargs, params, integral=False):
    """A law's ``params=`` with the 0.1 spellings (positional k1, k2, ki;
    ``gains=``) moved in, the gain set checked."""
    n = model.n
    params = moved_to_params(
        factory, kwargs, params, ("k1", "k2", "ki") if integral else
        ("k1", "k2"), args,
        convert={"gains": partial(_old_gains, n, integral)})
    check_gain_set(n, params, integral)
    return params


def derivative_name(estimate, order):
    """The input name of an estimate of a disturbance's derivative:
    ``dhat``, ``dhat_rate``, ``dhat_d2``, ... for orders 0, 1, 2, ...

    Parameters
    ----------
    estimate : str
        The estimate's name (`flc_blocks.model.estimate_name`).
    order : int
        The derivative's order.

    Returns
    -------
    str

    Examples
    --------
    >>> [derivative_name("dhat", i) for i in range(3)]
    ['dhat', 'dhat_rate', 'dhat_d2']
    """
    return estimate if order == 0 else \
        f"{estimate}_rate" if order == 1 else f"{estimate}_d{order}"


def _estimates(model, orders):
    """The law's estimate inputs, in order, and the slot m of each (it adds
    to z_{m+1}, or to the last term for m = n): dhat_{j,i} at m = i + j."""
    names, slots = [], []
    for k, (estimate, j) in enumerate(zip(model.estimates, model.channels)):
        r = orders(j)
        for i in range(r + 1):
            names.append(derivative_name(estimate, i))
            slots.append(i + j)
    return names, np.array(slots, dtype=np.int64)


def _orders(model, orders, default):
    """r_j for channel j: ``default(j)`` for None, n - j for "full", or one
    integer for every channel (capped at n - j)."""
    n = model.n
    if orders is None:
        return default
    if orders == "full":
        return lambda j: n - j
    if isinstance(orders, bool) or not isinstance(orders, (int, np.integer)) \
            or orders < 0:
        raise ValueError(f"orders: expected None, 'full' or an integer >= 0,"
                         f" got {orders!r}")
    return lambda j: min(int(orders), n - j)


def _nu(n, slots, jit):
    """nu of the laws (module notes) from u = [x1..xn, estimates] and the
    gains p."""
    ne = slots.size

    @jit
    def nu(u, p):
        total = 0.0
        for m in range(n):
            z = u[m]
            for e in range(ne):
                if slots[e] == m:
                    z += u[n + e]
            total = p[m] * z if m == 0 else total + p[m] * z
        for e in range(ne):
            if slots[e] == n:
                total += u[n + e]
        return total

    return nu


def _static_make(model, slots, jit):
    """A memoryless controller u = -(a + nu(u, p)) / b."""
    law, nu = _inverse(model, jit, model.n), _nu(model.n, slots, jit)

    @jit
    def output(t, x, u, p, y):
        y[0] = law(u, p, nu(u, p))

    return None, output


def _law(factory, model, orders, args, kwargs, name, params):
    """The block of a static law u = -(a + nu(u, p)) / b, its estimates by
    their orders r_j (a function of the channel)."""
    model = _check_model(model)
    params = _gain_params(factory, model, args, kwargs, params)
    own, slots = _estimates(model, orders)
    values, _ = _model_params(model, default_gains(model.n))
    kernel = Kernel(partial(_static_make, model, slots), params=values)
    return block(kernel, **naming(factory, kwargs, name,
                                  inputs=list(model.states) + own,
                                  outputs=["u"]),
                 name=name, params=params)


def flc(model, *args, name="flc", params=None, **kwargs):
    """Traditional FLC, `eq_tflc_controllaw` (2), of any order.

    .. math:: u = -b^{-1}(x)\\,\\big(a(x) + k_1 x_1 + \\dots + k_n x_n\\big)

    Inputs ``x1``, ..., ``xn``; output ``u``.  Closed loop (3):
    :math:`\\ddot x_1 + k_2 \\dot x_1 + k_1 x_1 = k_2 d + \\dot d`; for any
    n, :math:`P(D) x_1 = \\sum_j Q_j(D) d_j` (docs/nth_order.md).

    Parameters
    ----------
    model : Model
        The design model a(x), b(x).
    *args
        The 0.1 positional spellings of the parameters (deprecated; give
        them in ``params=``, docs/migration.md).
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword: the gains ``k1``, ..., ``kn``
        by name (the paper's k1 = 3, k2 = 5 by default; for n >= 3 those of
        :math:`(s + 2)^n`, given as a set, e.g. `pole_placement` of
        roots), and the model's.
    **kwargs
        python-control's naming keywords and time base (`flc_blocks.plant`).

    Returns
    -------
    control.NonlinearIOSystem
        The static controller block.

    Examples
    --------
    >>> from flc_blocks import paper_model
    >>> float(flc(paper_model()).output(0, [], [0.0, 0.0])[0])   # -a(0)
    -1.3
    >>> flc(paper_model(), params={"k1": 4.0}).params
    {'k1': 4.0, 'k2': 5.0}
    """
    return _law("flc", model, lambda j: -1, args, kwargs, name, params)


def flc_bndo(model, *args, name="flc_bndo", params=None, **kwargs):
    """FLC based on the BNDO, `eq_flcdo_controllaw` (12), of any order.

    .. math:: u = -b^{-1}(x)\\,\\big(a(x) + k_1 x_1 + k_2 (x_2 + \\hat d)\\big)

    and for any n :math:`\\nu = \\sum_m p_m \\hat z_{m+1} + \\hat d_n` with
    each disturbance's estimate only (module notes).  Inputs ``x1``, ...,
    ``xn`` and one estimate per disturbance (``dhat``); output ``u``.
    Closed loop (13):
    :math:`\\ddot x_1 + k_2 \\dot x_1 + k_1 x_1 = k_2 e_d + \\dot d`.

    Parameters
    ----------
    model : Model
        The design model a(x), b(x).
    *args
        The 0.1 positional spellings of the parameters (deprecated; give
        them in ``params=``, docs/migration.md).
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword: the gains ``k1``, ..., ``kn``
        by name (the paper's k1 = 3, k2 = 5 by default; for n >= 3 those of
        :math:`(s + 2)^n`, given as a set, e.g. `pole_placement` of
        roots), and the model's.
    **kwargs
        python-control's naming keywords and time base (`flc_blocks.plant`).

    Returns
    -------
    control.NonlinearIOSystem
        The static controller block.

    Examples
    --------
    >>> from flc_blocks import paper_model
    >>> ctrl = flc_bndo(paper_model())
    >>> float(ctrl.output(0, [], [0.0, 0.0, 0.2])[0])   # -(a(0) + k2 dhat)
    -2.3
    """
    return _law("flc_bndo", model, lambda j: 0, args, kwargs, name, params)


def flc_sldo(model, *args, orders=None, name="flc_sldo", params=None,
             **kwargs):
    """FLC based on the SLDO, `eq_flcsldo_controllaw` (53), of any order.

    .. math:: u = -b^{-1}(x)\\,\\big(a(x) + k_1 x_1 + k_2 (x_2 + \\hat d)
              + \\dot{\\hat d}\\big)

    and for any n :math:`\\nu` of the module notes with the estimates of
    the derivatives up to ``orders``.  Inputs ``x1``, ..., ``xn``, then per
    disturbance its estimate and its derivatives' (``dhat``, ``dhat_rate``,
    ``dhat_d2``, ..., `derivative_name`); output ``u``.  Closed loop (54):
    :math:`\\ddot x_1 + k_2 \\dot x_1 + k_1 x_1 = k_2 e_d + \\dot e_d`.

    Parameters
    ----------
    model : Model
        The design model a(x), b(x).
    *args
        The 0.1 positional spellings of the parameters (deprecated; give
        them in ``params=``, docs/migration.md).
    orders : None, "full" or int
        The highest derivative of d_j the law takes: by default the SLDO's,
        min(1, n - j) (the estimate and its rate); ``"full"`` n - j, every
        one the law needs (docs/nth_order.md); an integer, capped at n - j.
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword: the gains ``k1``, ..., ``kn``
        by name (the paper's k1 = 3, k2 = 5 by default; for n >= 3 those of
        :math:`(s + 2)^n`, given as a set, e.g. `pole_placement` of
        roots), and the model's.
    **kwargs
        python-control's naming keywords and time base (`flc_blocks.plant`).

    Returns
    -------
    control.NonlinearIOSystem
        The static controller block.

    Examples
    --------
    >>> from flc_blocks import paper_model
    >>> ctrl = flc_sldo(paper_model())
    >>> float(ctrl.output(0, [], [0.0, 0.0, 0.2, 0.5])[0])
    -2.8
    """
    n = _check_model(model).n
    return _law("flc_sldo", model,
                _orders(model, orders, lambda j: min(1, n - j)), args,
                kwargs, name, params)


def _flc_i_make(model, anti_windup, offset, jit):
    """The kernel of (4): z' = x1, u = -(a + nu + ki z) / b; with
    back-calculation z' = x1 - b(x) du / (ki t_aw)."""
    law, n = _inverse(model, jit, offset), model.n
    nu = _nu(n, np.zeros(0, dtype=np.int64), jit)
    fb = _model_functions(model, jit, offset)[1]

    @jit
    def update(t, x, u, p, dx):
        dx[0] = u[0]
        if anti_windup:
            dx[0] -= fb(u, p) * u[n] / (p[n] * p[n + 1])

    @jit
    def output(t, x, u, p, y):
        y[0] = law(u, p, nu(u, p) + p[n] * x[0])

    return update, output


def flc_i(model, *args, anti_windup=False, name="flc_i", params=None,
          **kwargs):
    """FLC with integral action, `eq_flci_controllaw` (4), of any order.

    .. math:: u = -b^{-1}(x)\\,\\big(a(x) + k_1 x_1 + \\dots + k_n x_n
              + k_i z\\big), \\qquad \\dot z = x_1

    Inputs ``x1``, ..., ``xn``; state ``z`` (the integral of x1, zero at
    t = 0); output ``u``.  Closed loop, (5) with its typo corrected
    (docs/deviations.md, 'The FLC-I closed loop'):
    :math:`\\dddot x_1 + k_2 \\ddot x_1 + k_1 \\dot x_1 + k_i x_1 =
    k_2 \\dot d + \\ddot d`.  Stable iff :math:`k_1 k_2 > k_i`
    (Routh-Hurwitz); for any n iff
    :math:`s^{n+1} + k_n s^n + \\dots + k_1 s + k_i` is Hurwitz.

    **Anti-windup** (not in the paper, which has no actuator limit;
    docs/deviations.md, 'The ideal loop').  With ``anti_windup=True`` the
    block takes what the actuator did not deliver,
    :math:`\\Delta u = u_a - u` (its output minus its input, ``du``), and
    integrates by back-calculation (K. J. Astrom and T. Hagglund,
    *Advanced PID Control*, ISA 2006, Sec. 3.5; K. J. Astrom and R. M.
    Murray, *Feedback Systems*, 2nd ed. 2021, Sec. 11.3): the integral term
    :math:`I = k_i z` is pulled towards the value that would have produced
    :math:`u_a`, :math:`I_a = I - b(x)\\,\\Delta u`, with tracking time
    constant :math:`T_t` (``t_aw``):

    .. math:: \\dot z = x_1 - \\frac{b(x)\\,\\Delta u}{k_i T_t}.

    While :math:`\\Delta u = 0` it is (4), bit for bit.  Fed from a limit,
    :math:`\\Delta u = \\mathrm{sat}_U(u) - u`, on a constant error e with
    u beyond the limit U (n = 2; a, b, x2 constant) z relaxes to
    :math:`T_t e - (b U + a + k_1 e + k_2 x_2)/k_i` with time constant
    :math:`T_t`, where :math:`u = U - k_i T_t e / b`.  The default
    :math:`T_t = 1` s is the integral time :math:`k_1/k_i` of the paper's
    gains.

    Parameters
    ----------
    model : Model
        The design model a(x), b(x).
    *args
        The 0.1 positional spellings of the parameters (deprecated; give
        them in ``params=``, docs/migration.md).
    anti_windup : bool
        Back-calculation, with the input ``du`` and the parameter ``t_aw``.
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword: the gains ``k1``, ..., ``kn``,
        ``ki`` by name (the paper's k1 = 3, k2 = 5, ki = 3 by default; for
        n >= 3 those of :math:`(s + 2)^{n+1}`, given as a set, e.g.
        `pole_placement` of n + 1 roots with ``integral=True``), ``t_aw``
        (with ``anti_windup``; 1 s by default) and the model's.
    **kwargs
        python-control's naming keywords (the state is ``z``) and time base
        (`flc_blocks.plant`).

    Returns
    -------
    control.NonlinearIOSystem
        The controller block, with one state.

    Examples
    --------
    >>> from flc_blocks import paper_model
    >>> ctrl = flc_i(paper_model())
    >>> float(ctrl.output(0, [0.1], [0.0, 0.0])[0])    # -(a(0) + ki z)
    -1.6
    >>> aw = flc_i(paper_model(), anti_windup=True)
    >>> round(float(aw.dynamics(0, [0.1], [0.0, 0.0, 0.6])[0]), 12)
    -0.2
    """
    model = _check_model(model)
    params = _gain_params("flc_i", model, args, kwargs, params, integral=True)
    params = moved_to_params("flc_i", kwargs, params, ("t_aw",))
    own = default_gains(model.n, integral=True) | (
        defaults("t_aw") if anti_windup else {})
    own, _ = _model_params(model, own)
    kernel = Kernel(partial(_flc_i_make, model, bool(anti_windup),
                            len(own) - len(model.params)), params=own)
    signals = list(model.states) + (["du"] if anti_windup else [])
    return block(kernel, **naming("flc_i", kwargs, name, inputs=signals,
                                  outputs=["u"], states=["z"]),
                 name=name, params=params)
