"""The basic nonlinear disturbance observer (BNDO), `eq_disturbanceobserver` (7)."""

import numpy as np

from .plant import _check_model
from .realization import Kernel, block
from .validation import check_finite, check_pair

__all__ = ["bndo"]


def bndo(model, l=(5.0, 0.0), *, innovation="own", name="bndo", dt=0,
         **kwargs):
    """The BNDO of (7) with gain vector l = [l1, l2] and z = [1, 0].

    .. math::
        \\dot p = -l z\\,\\hat e - l\\big(g_1(x) + g_2(x)\\,u\\big), \\qquad
        \\hat d_{BN} = p + l x

    with :math:`g_1 = [x_2, a(x)]^T`, :math:`g_2 = [0, b(x)]^T`, so
    :math:`l z = l_1` and
    :math:`\\dot p = -l_1 \\hat e - l_1 x_2 - l_2 (a(x) + b(x) u)`.

    ``innovation='own'`` is the paper's (7): :math:`\\hat e = \\hat d_{BN}`,
    which gives :math:`\\dot{\\hat d}_{BN} = l_1 (d - \\hat d_{BN})`, (9).
    ``innovation='input'`` adds an input ``dhat_in`` used instead, so that
    :math:`\\dot{\\hat d}_{BN} = l_1 (d - \\hat d_{in})`; the SLDO feeds its own
    estimate there (NOTES item 1).

    Inputs ``x1``, ``x2``, ``u`` (and ``dhat_in``); state ``p``; output
    ``dhat``.  Parameters ``l1`` > 0 and ``l2`` (any real).  The initial state
    :math:`p(0) = -l x(0)` gives :math:`\\hat d(0) = 0` (NOTES item 9).

    Parameters
    ----------
    model : Model
        The design model a(x), b(x).
    l : (float, float)
        The gain vector [l1, l2]; l1 > 0 (Lemma 1).
    innovation : {"own", "input"}
        The estimate subtracted in the innovation, see above.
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
    >>> obs = bndo(paper_model())
    >>> obs.output(0, [-5.0], [1.0, 0.0, 0.0]).tolist()   # p + l1 x1
    [0.0]
    """
    model = _check_model(model)
    l1, l2 = check_pair("l", l, "[l1, l2]")
    l1, l2 = check_finite("l[0] (l1)", l1), check_finite("l[1] (l2)", l2)
    if l1 <= 0:
        raise ValueError(f"l[0] (l1): must be positive (Lemma 1), got {l1}")
    if innovation not in ("own", "input"):
        raise ValueError(f"innovation: must be 'own' or 'input', got "
                         f"{innovation!r}")
    external = innovation == "input"

    def make(jit):
        a, b = jit(model.a), jit(model.b)

        @jit
        def output(t, x, u, p, y):
            y[0] = x[0] + p[0] * u[0] + p[1] * u[1]

        @jit
        def update(t, x, u, p, dx):
            l1, l2 = p[0], p[1]
            x1, x2, v = u[0], u[1], u[2]
            est = u[3] if external else x[0] + l1 * x1 + l2 * x2
            dx[0] = -l1 * est - l1 * x2 - l2 * (a(x1, x2) + b(x1, x2) * v)

        return update, output

    def x0(x1, x2, params):
        return np.array([-(params["l1"] * x1 + params["l2"] * x2)])

    kernel = Kernel(make, params={"l1": l1, "l2": l2}, x0=x0)
    inputs = ["x1", "x2", "u"] + (["dhat_in"] if external else [])
    return block(kernel, inputs=inputs, outputs=["dhat"], states=["p"],
                 name=name, dt=dt, **kwargs)
