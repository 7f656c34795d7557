"""The four feedback-linearizing control laws of the paper.

All share the form :math:`u = -b^{-1}(x)\\,\\big(a(x) + \\nu\\big)` and differ
in the term :math:`\\nu`:

=========  ==============================================================  =====
block      :math:`\\nu`                                                     label
=========  ==============================================================  =====
FLC        :math:`k_1 x_1 + k_2 x_2`                                       (2)
FLC-I      :math:`k_1 x_1 + k_2 x_2 + k_i \\int_0^t x_1`                    (4)
FLC-BNDO   :math:`k_1 x_1 + k_2 (x_2 + \\hat d)`                            (12)
FLC-SLDO   :math:`k_1 x_1 + k_2 (x_2 + \\hat d) + \\dot{\\hat d}`              (53)
=========  ==============================================================  =====

Guard: where :math:`|b(x)| < 10^{-12}` the law is singular and the block raises
`FloatingPointError` naming itself, the time and the state, instead of
returning an infinite input.
"""

from .plant import _check_model
from .realization import Kernel, block
from .validation import check_positive

__all__ = ["flc", "flc_i", "flc_bndo", "flc_sldo", "B_MIN"]

B_MIN = 1e-12


def _inverse(model, jit):
    """u = -(a(x) + nu) / b(x), with the guard on b described above."""
    a, b = jit(model.a), jit(model.b)

    @jit
    def law(x1, x2, nu):
        bx = b(x1, x2)
        if not abs(bx) >= B_MIN:
            raise FloatingPointError(
                "b(x) vanishes (|b| < 1e-12) in u = -(a(x) + nu)/b(x); "
                "x1, x2, b =", x1, x2, bx)
        return -(a(x1, x2) + nu) / bx

    return law


def _gains(k1, k2):
    return {"k1": check_positive("k1", k1), "k2": check_positive("k2", k2)}


def _static_law(model, params, inputs, nu, name, dt, kwargs):
    """A memoryless controller u = -(a + nu(u, p)) / b."""
    model = _check_model(model)

    def make(jit):
        law, nu_ = _inverse(model, jit), jit(nu)

        @jit
        def output(t, x, u, p, y):
            y[0] = law(u[0], u[1], nu_(u, p))

        return None, output

    return block(Kernel(make, params=params), inputs=inputs, outputs=["u"],
                 name=name, dt=dt, **kwargs)


def _nu_flc(u, p):
    return p[0] * u[0] + p[1] * u[1]


def _nu_flc_bndo(u, p):
    return p[0] * u[0] + p[1] * (u[1] + u[2])


def _nu_flc_sldo(u, p):
    return p[0] * u[0] + p[1] * (u[1] + u[2]) + u[3]


def flc(model, k1=3.0, k2=5.0, *, name="flc", dt=0, **kwargs):
    """Traditional FLC, `eq_tflc_controllaw` (2).

    .. math:: u = -b^{-1}(x)\\,\\big(a(x) + k_1 x_1 + k_2 x_2\\big)

    Inputs ``x1``, ``x2``; output ``u``.  Closed loop (3):
    :math:`\\ddot x_1 + k_2 \\dot x_1 + k_1 x_1 = k_2 d + \\dot d`.

    Parameters
    ----------
    model : Model
        The design model a(x), b(x).
    k1, k2 : float
        Positive gains.
    name : str
        The block's name in a diagram.
    dt : float
        0 (continuous) or a sample time for the discrete realization
        (`flc_blocks.discretize`).
    **kwargs
        Passed to `control.nlsys` (which rejects unknown keywords).

    Examples
    --------
    >>> from flc_blocks import paper_model
    >>> float(flc(paper_model()).output(0, [], [0.0, 0.0])[0])   # -a(0)
    -1.3
    """
    return _static_law(model, _gains(k1, k2), ["x1", "x2"], _nu_flc, name,
                       dt, kwargs)


def flc_bndo(model, k1=3.0, k2=5.0, *, name="flc_bndo", dt=0, **kwargs):
    """FLC based on the BNDO, `eq_flcdo_controllaw` (12).

    .. math:: u = -b^{-1}(x)\\,\\big(a(x) + k_1 x_1 + k_2 (x_2 + \\hat d)\\big)

    Inputs ``x1``, ``x2``, ``dhat``; output ``u``.  Closed loop (13):
    :math:`\\ddot x_1 + k_2 \\dot x_1 + k_1 x_1 = k_2 e_d + \\dot d`.

    Parameters
    ----------
    model : Model
        The design model a(x), b(x).
    k1, k2 : float
        Positive gains.
    name : str
        The block's name in a diagram.
    dt : float
        0 (continuous) or a sample time for the discrete realization
        (`flc_blocks.discretize`).
    **kwargs
        Passed to `control.nlsys` (which rejects unknown keywords).
    """
    return _static_law(model, _gains(k1, k2), ["x1", "x2", "dhat"],
                       _nu_flc_bndo, name, dt, kwargs)


def flc_sldo(model, k1=3.0, k2=5.0, *, name="flc_sldo", dt=0, **kwargs):
    """FLC based on the SLDO, `eq_flcsldo_controllaw` (53).

    .. math:: u = -b^{-1}(x)\\,\\big(a(x) + k_1 x_1 + k_2 (x_2 + \\hat d)
              + \\dot{\\hat d}\\big)

    Inputs ``x1``, ``x2``, ``dhat``, ``dhat_rate``; output ``u``.  Closed
    loop (54): :math:`\\ddot x_1 + k_2 \\dot x_1 + k_1 x_1 = k_2 e_d + \\dot e_d`.

    Parameters
    ----------
    model : Model
        The design model a(x), b(x).
    k1, k2 : float
        Positive gains.
    name : str
        The block's name in a diagram.
    dt : float
        0 (continuous) or a sample time for the discrete realization
        (`flc_blocks.discretize`).
    **kwargs
        Passed to `control.nlsys` (which rejects unknown keywords).
    """
    return _static_law(model, _gains(k1, k2),
                       ["x1", "x2", "dhat", "dhat_rate"], _nu_flc_sldo, name,
                       dt, kwargs)


def flc_i(model, k1=3.0, k2=5.0, ki=3.0, *, name="flc_i", dt=0, **kwargs):
    """FLC with integral action, `eq_flci_controllaw` (4).

    .. math:: u = -b^{-1}(x)\\,\\big(a(x) + k_1 x_1 + k_2 x_2 + k_i z\\big),
              \\qquad \\dot z = x_1

    Inputs ``x1``, ``x2``; state ``z`` (the integral of x1, zero at t = 0);
    output ``u``.  Closed loop, (5) with its typo corrected (NOTES item 7):
    :math:`\\dddot x_1 + k_2 \\ddot x_1 + k_1 \\dot x_1 + k_i x_1 =
    k_2 \\dot d + \\ddot d`.  Stable iff :math:`k_1 k_2 > k_i` (Routh-Hurwitz).

    Parameters
    ----------
    model : Model
        The design model a(x), b(x).
    k1, k2 : float
        Positive gains.
    ki : float
        Positive integral gain.
    name : str
        The block's name in a diagram.
    dt : float
        0 (continuous) or a sample time for the discrete realization
        (`flc_blocks.discretize`).
    **kwargs
        Passed to `control.nlsys` (which rejects unknown keywords).
    """
    model = _check_model(model)
    params = _gains(k1, k2) | {"ki": check_positive("ki", ki)}

    def make(jit):
        law = _inverse(model, jit)

        @jit
        def update(t, x, u, p, dx):
            dx[0] = u[0]

        @jit
        def output(t, x, u, p, y):
            y[0] = law(u[0], u[1], p[0] * u[0] + p[1] * u[1] + p[2] * x[0])

        return update, output

    return block(Kernel(make, params=params), inputs=["x1", "x2"],
                 outputs=["u"], states=["z"], name=name, dt=dt, **kwargs)
