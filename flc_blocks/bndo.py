"""The basic nonlinear disturbance observer (BNDO), `eq_disturbanceobserver` (7)."""

from functools import partial
import warnings

import numpy as np

from .plant import _check_model
from .realization import Kernel, block, rename
from .validation import check_finite, check_pair

__all__ = ["bndo", "check_bndo_gains", "deprecated_l"]


def check_bndo_gains(p):
    """The rule of (7)'s gains: l1 > 0 (Lemma 1), l2 any real.

    Parameters
    ----------
    p : dict
        Values of ``l1`` and ``l2``.
    """
    if not p["l1"] > 0:
        raise ValueError(f"l1: must be positive (Lemma 1), got {p['l1']}")


def deprecated_l(l, where):
    """``(l1, l2)`` from the old spelling ``l=(l1, l2)``, with a
    `DeprecationWarning`.

    Parameters
    ----------
    l : (float, float)
        The old gain vector.
    where : str
        The function it was given to.

    Returns
    -------
    (float, float)
        ``l1, l2``.
    """
    warnings.warn(f"{where}: l=(l1, l2) is deprecated; give l1=..., l2=... "
                  f"(the names of the parameters)", DeprecationWarning,
                  stacklevel=3)
    l1, l2 = check_pair("l", l, "[l1, l2]")
    return check_finite("l[0] (l1)", l1), check_finite("l[1] (l2)", l2)


def _bndo_make(model, external, jit):
    """The kernel of (7) (innovation as `bndo` explains)."""
    a, b = jit(model.a), jit(model.b)

    @jit
    def output(t, x, u, p, y):
        y[0] = x[0] + p[0] * u[0] + p[1] * u[1]

    @jit
    def update(t, x, u, p, dx):
        l1, l2 = p[0], p[1]
        x1, x2, v = u[0], u[1], u[2]
        est = u[3] if external else x[0] + l1 * x1 + l2 * x2
        dx[0] = -l1 * est - l1 * x2
        if l2 != 0.0:       # the paper's l2 = 0 needs no model evaluation
            dx[0] -= l2 * (a(x1, x2) + b(x1, x2) * v)

    return update, output


def _bndo_x0(x1, x2, params):
    """p(0) = -l x(0), so that dhat(0) = 0."""
    return np.array([-(params["l1"] * x1 + params["l2"] * x2)])


def bndo(model, l1=5.0, l2=0.0, *, innovation="own", inputs=None,
         outputs=None, states=None, name="bndo", params=None, dt=0, l=None):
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
    estimate there (docs/deviations.md, 'The BNDO inside the SLDO').

    Inputs ``x1``, ``x2``, ``u`` (and ``dhat_in``); state ``p``; output
    ``dhat``.  Parameters ``l1`` > 0 and ``l2`` (any real), checked at run
    time too.  The initial state :math:`p(0) = -l x(0)` gives
    :math:`\\hat d(0) = 0` (docs/deviations.md, 'BNDO initial state').

    Parameters
    ----------
    model : Model
        The design model a(x), b(x).
    l1 : float
        The gain l1 > 0 (Lemma 1).
    l2 : float
        The gain l2.
    innovation : {"own", "input"}
        The estimate subtracted in the innovation, see above.
    inputs, outputs, states : list of str, dict or int, optional
        python-control's naming keywords (`flc_blocks.plant`).
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword: ``{"l1": ..., "l2": ...}``
        overrides the arguments by name.
    dt : float, True or None
        python-control's time base (`flc_blocks.plant`).
    l : (float, float), optional
        Deprecated spelling of ``l1, l2``.

    Returns
    -------
    control.NonlinearIOSystem
        The observer block.

    Examples
    --------
    >>> from flc_blocks import paper_model
    >>> obs = bndo(paper_model(), l1=5.0, l2=0.0)
    >>> obs.output(0, [-5.0], [1.0, 0.0, 0.0]).tolist()   # p + l1 x1
    [0.0]
    >>> obs.params
    {'l1': 5.0, 'l2': 0.0}
    """
    model = _check_model(model)
    if l is not None:
        l1, l2 = deprecated_l(l, "bndo")
    elif np.ndim(l1) == 1:                    # the old bndo(model, (l1, l2))
        l1, l2 = deprecated_l(l1, "bndo")
    if innovation not in ("own", "input"):
        raise ValueError(f"innovation: must be 'own' or 'input', got "
                         f"{innovation!r}")
    external = innovation == "input"
    kernel = Kernel(partial(_bndo_make, model, external),
                    params={"l1": check_finite("l1", l1),
                            "l2": check_finite("l2", l2)},
                    x0=_bndo_x0, validate=check_bndo_gains)
    own = ["x1", "x2", "u"] + (["dhat_in"] if external else [])
    return block(kernel, inputs=rename("inputs", own, inputs, name),
                 outputs=rename("outputs", ["dhat"], outputs, name),
                 states=rename("states", ["p"], states, name), name=name,
                 params=params, dt=dt)
