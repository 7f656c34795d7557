"""Closed-loop equations P(D) y = Q(D) w of the linearized loops, and the
paper's, to set side by side (`flc_blocks.analysis`)."""

from dataclasses import dataclass

import numpy as np
import scipy.signal

from ..parameters import check, defaults
from ..realization import moved_to_params
from ..validation import check_finite
from .linearization import linearize
from .operating import _check_signal

__all__ = ["ClosedLoopEquation", "closed_loop_equation", "paper_equation",
           "chain_equation"]


@dataclass(frozen=True)
class ClosedLoopEquation:
    """A linear closed-loop equation :math:`P(D)\\, y = Q(D)\\, w`, D = d/dt.

    Parameters
    ----------
    den : array_like
        Coefficients of the characteristic polynomial P, highest power
        first; stored monic.
    num : array_like
        Coefficients of Q, highest power first; stored divided by the
        leading coefficient of ``den`` and padded to its length.
    output, input : str
        The names of y and w.

    Examples
    --------
    >>> print(ClosedLoopEquation([1, 5, 3], [0, 1, 5]))
    x1'' + 5 x1' + 3 x1 = d' + 5 d
    """
    den: np.ndarray
    num: np.ndarray
    output: str = "x1"
    input: str = "d"

    def __post_init__(self):
        den = np.atleast_1d(np.asarray(self.den, dtype=float))
        num = np.atleast_1d(np.asarray(self.num, dtype=float))
        if den.ndim != 1 or den[0] == 0:
            raise ValueError(f"den: expected coefficients with a non-zero "
                             f"leading one, got {self.den!r}")
        if num.ndim != 1 or num.size > den.size:
            raise ValueError(f"num: expected at most {den.size} "
                             f"coefficients, got {self.num!r}")
        num = np.concatenate([np.zeros(den.size - num.size), num]) / den[0]
        object.__setattr__(self, "den", den / den[0])
        object.__setattr__(self, "num", num)

    def roots(self):
        """The closed-loop poles, roots of P, sorted as `poles`."""
        return np.sort_complex(np.roots(self.den))

    def __str__(self):
        return f"{_side(self.den, self.output)} = {_side(self.num, self.input)}"


def _side(coeffs, name, tol=1e-9):
    n = len(coeffs) - 1
    terms = []
    for k, c in enumerate(coeffs):
        if abs(c) <= tol * max(1.0, np.max(np.abs(coeffs))):
            continue
        gain = "" if np.isclose(abs(c), 1.0) else f"{abs(c):.6g} "
        sign = "-" if c < 0 else "+"
        terms.append((sign, f"{gain}{name}{chr(39) * (n - k)}"))
    if not terms:
        return "0"
    text = ("-" if terms[0][0] == "-" else "") + terms[0][1]
    return text + "".join(f" {s} {t}" for s, t in terms[1:])


def closed_loop_equation(loop, output="x1", *, input="d", op=None,
                         params=None):
    """The closed-loop equation of the linearized loop, from its blocks.

    With the linearization :math:`(A, B, C, D)` (`linearize`),

    .. math:: P(s) = \\det(sI - A), \\qquad
              Q(s) = C\\,\\mathrm{adj}(sI - A)\\,B + D\\,P(s)

    for the chosen input and output, so that
    :math:`P(D)\\,y = Q(D)\\,w`.  Compare with `paper_equation`.

    Parameters
    ----------
    loop : control.InputOutputSystem
        A continuous closed loop (`flc_blocks.closed_loop`) or any
        continuous system.
    op : OperatingPoint, array_like or (array_like, array_like), optional
        Where to linearize (`linearize`); the origin by default.
    params : dict, optional
        Parameter values, e.g. other gains, without rebuilding the loop.
    output, input : str
        The signals y and w of the equation.

    Returns
    -------
    ClosedLoopEquation
        :math:`P(D)\\, y = Q(D)\\, w`, printable.

    Examples
    --------
    >>> from flc_blocks import closed_loop
    >>> print(closed_loop_equation(closed_loop("flc-i")))
    x1''' + 5 x1'' + 3 x1' + 3 x1 = d'' + 5 d'
    """
    if loop.isdtime(strict=True):
        raise ValueError(f"loop: '{loop.name}' is discrete; the equation in "
                         f"D = d/dt is its continuous loop's "
                         f"(loop.continuous); its poles in z: poles(loop)")
    lin = linearize(loop, op, params=params)
    j = _check_signal(loop, input, "input", lin.input_labels)
    i = _check_signal(loop, output, "output", lin.output_labels)
    num, den = scipy.signal.ss2tf(lin.A, lin.B, lin.C[[i]], lin.D[[i]], j)
    return ClosedLoopEquation(den, num[0], output, input)


def paper_equation(kind, params=None, **kwargs):
    """The paper's closed-loop equation from d to x1 for one kind of loop.

    See the table of this module: (3), (5) corrected, (10) with (13).

    Parameters
    ----------
    kind : {"flc", "flc-i", "flc-bndo"}
        The loop.
    params : dict, optional
        The gains ``k1``, ``k2``, ``ki``, ``l1`` by name, the paper's
        (Section 4, `flc_blocks.parameters`) by default; those a kind does
        not use are ignored.
    **kwargs
        The 0.1 keywords ``k1=``, ... (deprecated; docs/migration.md).

    Returns
    -------
    ClosedLoopEquation
        The paper's equation.

    Examples
    --------
    >>> print(paper_equation("flc-bndo"))
    x1''' + 10 x1'' + 28 x1' + 15 x1 = d'' + 10 d'
    """
    params = moved_to_params("paper_equation", kwargs, params,
                             ("k1", "k2", "ki", "l1"))
    if kwargs:
        raise TypeError(f"paper_equation: unexpected keyword argument(s) "
                        f"{sorted(kwargs)}")
    values = defaults("k1", "k2", "ki", "l1")
    unknown = sorted(set(params or ()) - set(values))
    if unknown:
        raise ValueError(f"params: the paper's equations have no parameter(s)"
                         f" {unknown}; they take {list(values)}")
    values |= {k: check(k, v) for k, v in (params or {}).items()}
    k1, k2, ki, l1 = (values[k] for k in ("k1", "k2", "ki", "l1"))
    if kind == "flc":
        return ClosedLoopEquation([1.0, k2, k1], [1.0, k2])
    if kind == "flc-i":
        return ClosedLoopEquation([1.0, k2, k1, ki], [1.0, k2, 0.0])
    if kind == "flc-bndo":
        return ClosedLoopEquation(np.polymul([1.0, l1], [1.0, k2, k1]),
                                  [1.0, l1 + k2, 0.0])
    raise ValueError(f"kind: must be one of ('flc', 'flc-i', 'flc-bndo'), "
                     f"got {kind!r}")


def chain_equation(kind, gains, channel=1, *, l=None, observer=None,
                   ki=None, input="d"):
    """The derived closed-loop equation from d_j to x1 of an n-th order loop
    (docs/nth_order.md), design model exact.

    With :math:`P(s) = s^n + k_n s^{n-1} + \\dots + k_1 = \\sum_m p_m s^m`
    and :math:`Q_j(s) = \\sum_{m \\ge j} p_m s^{m-j}`:

    ==============  ======================================================
    kind            :math:`X_1 / D_j`
    ==============  ======================================================
    ``"flc"``       :math:`Q_j / P`
    ``"flc-i"``     :math:`s Q_j / (s P + k_i)`
    ``"flc-bndo"``  :math:`(p_j s + (Q_j - p_j)(s + l)) / ((s + l) P)`
    ``"flc-hodo"``  :math:`s^m \\sum_{i=0}^{n-j} p_{i+j} E_i / (E P)`,
                    :math:`E_i = s^i + c_0 s^{i-1} + \\dots + c_{i-1}`,
                    E = E_m the observer's error polynomial
    ==============  ======================================================

    For n = 2, j = 1 these are (3), (5) corrected and (15).

    Parameters
    ----------
    kind : {"flc", "flc-i", "flc-bndo", "flc-hodo"}
        The loop.
    gains : sequence of float
        k1, ..., kn.
    channel : int
        The disturbed channel j.
    l : float, optional
        The BNDO's gain (``"flc-bndo"``).
    observer : sequence of float, optional
        The higher-order observer's :math:`c_0, \\dots, c_{m-1}`
        (``"flc-hodo"``).
    ki : float, optional
        The integral gain (``"flc-i"``).
    input : str
        The disturbance's name, for printing.

    Returns
    -------
    ClosedLoopEquation
        :math:`P(D)\\, x_1 = Q(D)\\, d_j`.

    Examples
    --------
    >>> print(chain_equation("flc", [3.0, 5.0]))          # (3)
    x1'' + 5 x1' + 3 x1 = d' + 5 d
    >>> print(chain_equation("flc-bndo", [3.0, 5.0], l=5.0))   # (15)
    x1''' + 10 x1'' + 28 x1' + 15 x1 = d'' + 10 d'
    """
    k = [check_finite(f"gains[{i}]", v) for i, v in enumerate(gains)]
    n = len(k)
    if n < 2 or not 1 <= channel <= n:
        raise ValueError(f"channel: must be in 1..n = 1..{n} (n >= 2), got "
                         f"{channel!r}")
    P = np.array([1.0] + k[::-1])                  # highest power first
    Q = P[:n - channel + 1]                        # floor(P / s^channel)
    pj = P[n - channel]
    if kind == "flc":
        return ClosedLoopEquation(P, Q, "x1", input)
    if kind == "flc-i":
        ki = check_finite("ki", ki)
        return ClosedLoopEquation(np.polyadd(np.polymul(P, [1.0, 0.0]),
                                             [ki]),
                                  np.polymul(Q, [1.0, 0.0]), "x1", input)
    if kind == "flc-bndo":
        l = check_finite("l", l)
        num = np.polyadd([pj, 0.0], np.polymul(np.polysub(Q, [pj]),
                                                [1.0, l]))
        return ClosedLoopEquation(np.polymul(P, [1.0, l]), num, "x1", input)
    if kind == "flc-hodo":
        c = [check_finite(f"observer[{i}]", v) for i, v in
             enumerate(observer)]
        m = len(c)
        E = [np.array([1.0] + c[:i]) for i in range(m + 1)]
        total = np.zeros(1)
        for i in range(n - channel + 1):
            total = np.polyadd(total, P[n - channel - i] * E[i])
        num = np.polymul(np.r_[1.0, np.zeros(m)], total)
        return ClosedLoopEquation(np.polymul(E[m], P), num, "x1", input)
    raise ValueError(f"kind: must be one of ('flc', 'flc-i', 'flc-bndo', "
                     f"'flc-hodo'), got {kind!r}")
