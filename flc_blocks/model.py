"""The model: a chain of n integrators with mismatched disturbances, the
paper's `eq_nonlinearsystem` (1) its case n = 2 (docs/nth_order.md).

.. math::
    \\dot x_i = x_{i+1} + d_i \\ (i < n), \\qquad
    \\dot x_n = a(x) + b(x)\\,u + d_n, \\qquad y = x_1

with any subset of the :math:`d_i` present; the paper: n = 2, d_1 = d,
d_2 = 0.  A `Model` holds ``a(x1, ..., xn)`` and ``b(x1, ..., xn)``, the
order n and the disturbed channels, each by name.  The plant takes one; the
controllers and observers take one too, which may differ from the plant's
(model-mismatch studies).  Keep ``a`` and ``b`` to plain arithmetic and
`math` functions or numpy ufuncs on floats so that the fast simulator can
compile them (`math`'s round as the compiled code does).
"""

from dataclasses import dataclass, field
import inspect
import math
from typing import Callable

import numpy as np

__all__ = ["Model", "paper_model", "estimate_name"]


def estimate_name(name):
    """The name of a disturbance's estimate: ``dhat`` for the paper's ``d``,
    ``<name>_hat`` otherwise.

    Parameters
    ----------
    name : str
        The disturbance's name.

    Returns
    -------
    str

    Examples
    --------
    >>> estimate_name("d"), estimate_name("tau_load")
    ('dhat', 'tau_load_hat')
    """
    return "dhat" if name == "d" else f"{name}_hat"


def _channels(disturbances, n):
    """((name, channel), ...) from a dict {name: channel}, checked."""
    if not isinstance(disturbances, dict) or not disturbances:
        raise TypeError(f"disturbances: expected a dict {{name: channel}} "
                        f"with at least one entry, got {disturbances!r}")
    pairs = []
    for name, j in disturbances.items():
        if not isinstance(name, str) or not name.isidentifier():
            raise ValueError(f"disturbances: names must be identifiers, got "
                             f"{name!r}")
        if isinstance(j, bool) or not isinstance(j, (int, np.integer)) \
                or not 1 <= j <= n:
            raise ValueError(f"disturbances: channel of {name!r} must be an "
                             f"integer in 1..n = 1..{n}, got {j!r}")
        pairs.append((name, int(j)))
    channels = [j for _, j in pairs]
    if len(set(channels)) != len(channels):
        raise ValueError(f"disturbances: one disturbance per channel, got "
                         f"channels {channels}")
    names = {estimate_name(s) for s, _ in pairs} | {s for s, _ in pairs}
    if names & ({"u"} | {f"x{i}" for i in range(1, n + 1)}):
        raise ValueError(f"disturbances: names {sorted(s for s, _ in pairs)}"
                         f" clash with the signals u, x1, ..., x{n}")
    return tuple(pairs)


def _check_arity(key, f, names):
    """``f`` callable with the positional arguments ``names``, by its
    signature (one python cannot read, as numpy's ufuncs have, is taken)."""
    expected = f"{key}({', '.join(names)})"
    if not callable(f):
        raise TypeError(f"{key}: must be a callable {expected}, got {f!r}")
    try:
        signature = inspect.signature(f)
    except (TypeError, ValueError):
        return
    try:
        signature.bind(*names)
    except TypeError:
        raise TypeError(f"{key}: must take {len(names)} floats, "
                        f"{expected} (the states, then the parameters), "
                        f"positionally; it is {key}{signature}") from None


def _b_at_origin(b, n, params):
    """b(0, ..., 0) at the parameters, checked finite and nonzero."""
    x = (0.0,) * n
    try:
        value = b(*x, *params.values())
    except Exception as err:
        raise ValueError(f"b: must be defined at the origin x = {x}, the "
                         f"laws' regulation target; b{x} raised "
                         f"{err!r}") from err
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"b: must return a float; b{x} returned "
                        f"{value!r}") from None
    if not np.isfinite(value):
        raise ValueError(f"b: not finite at the origin, b{x} = {value}")
    if value == 0.0:
        raise ValueError(f"b: vanishes at the origin x = {x}; the "
                         "feedback-linearizing laws (2), (4), (12), (53) "
                         "divide by b(x)")
    return value


@dataclass(frozen=True)
class Model:
    """Nonlinear dynamics ``a(x)`` and input gain ``b(x)`` of the chain
    form, (1) for n = 2.

    Parameters
    ----------
    a, b : callable
        Functions of the n states as floats, ``a(x1, ..., xn)``, returning a
        float.  ``b`` must not vanish: the feedback-linearizing laws divide
        by it.  The model checks that both take the n states (and the
        parameters) by their signatures, and evaluates ``b`` at the origin
        alone, the laws' regulation target, where it must be finite and
        nonzero (`b_ref`); ``a`` is evaluated where a run takes the state,
        so a plant defined only near the origin is a model.
    name : str
        A label for reports.
    n : int
        The order, >= 2 (the paper's 2).
    disturbances : dict
        The disturbed channels by name, ``{name: channel}`` with channel in
        1..n, one disturbance per channel; the paper's ``{"d": 1}`` by
        default.  The loops' disturbance inputs carry these names, their
        estimates `estimate_name` of them.
    params : dict
        Physical parameters by name (none for the paper's), passed to ``a``
        and ``b`` after the states, in this order: ``a(x1, ..., xn, p1,
        ..., pk)``.  Every block built from the model takes them as
        python-control parameters, so a change is a run-time ``params``
        value, not a new function (the fast simulator compiles nothing
        anew).

    Attributes
    ----------
    b_ref : float
        :math:`b(0)` at the model's parameters: the scale of the laws'
        guard on b(x) (`flc_blocks.controllers`).

    Examples
    --------
    >>> m = Model(a=lambda x1, x2: -x1, b=lambda x1, x2: 2.0, name="linear")
    >>> m.a(1.0, 0.0), m.b(1.0, 0.0), m.n, m.disturbances
    (-1.0, 2.0, 2, {'d': 1})
    >>> m3 = Model(a=lambda x1, x2, x3: -x3, b=lambda x1, x2, x3: 1.0, n=3,
    ...            disturbances={"d1": 1, "d3": 3})
    >>> m3.channels, m3.estimates
    ((1, 3), ('d1_hat', 'd3_hat'))
    >>> spring = Model(a=lambda x1, x2, k: -k * x1, b=lambda x1, x2, k: 1.0,
    ...                params={"k": 4.0})
    >>> spring.a(0.5, 0.0, *spring.params.values())
    -2.0
    """
    a: Callable
    b: Callable
    name: str = "model"
    n: int = 2
    disturbances: dict = field(default_factory=lambda: {"d": 1})
    params: dict = field(default_factory=dict)

    def __post_init__(self):
        n = self.n
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) \
                or n < 2:
            raise ValueError(f"n: the order must be an integer >= 2, got "
                             f"{n!r}")
        object.__setattr__(self, "n", int(n))
        object.__setattr__(self, "_pairs", _channels(self.disturbances, n))
        object.__setattr__(self, "disturbances", dict(self._pairs))
        if not isinstance(self.params, dict):
            raise TypeError(f"params: expected a dict {{name: value}}, got "
                            f"{self.params!r}")
        values = {}
        for key, v in self.params.items():
            if not isinstance(key, str) or not key.isidentifier():
                raise ValueError(f"params: names must be identifiers, got "
                                 f"{key!r}")
            try:
                values[key] = float(v)
            except (TypeError, ValueError):
                raise TypeError(f"{key}: expected a real number, got "
                                f"{v!r}") from None
            if not np.isfinite(values[key]):
                raise ValueError(f"{key}: must be finite, got {v!r}")
        object.__setattr__(self, "params", values)
        names = self.states + tuple(values)
        for key in ("a", "b"):
            _check_arity(key, getattr(self, key), names)
        object.__setattr__(self, "b_ref", _b_at_origin(self.b, n, values))

    def __hash__(self):
        return hash((self.a, self.b, self.name, self.n, self._pairs,
                     tuple(self.params.items())))

    @property
    def states(self):
        """The state names ``x1``, ..., ``xn``."""
        return tuple(f"x{i}" for i in range(1, self.n + 1))

    @property
    def names(self):
        """The disturbances' names, in order."""
        return tuple(s for s, _ in self._pairs)

    @property
    def channels(self):
        """The disturbed channels, in the order of `names`."""
        return tuple(j for _, j in self._pairs)

    def pick(self, disturbance=None):
        """One disturbance, by name (the first by default): its name,
        channel and estimate's name.

        Parameters
        ----------
        disturbance : str, optional
            The disturbance's name.

        Returns
        -------
        (str, int, str)
        """
        name = self.names[0] if disturbance is None else disturbance
        if name not in self.disturbances:
            raise ValueError(f"disturbance: the model has no disturbance "
                             f"{name!r}; it has {list(self.names)}")
        return name, self.disturbances[name], estimate_name(name)

    @property
    def estimates(self):
        """The names of the disturbances' estimates (`estimate_name`)."""
        return tuple(estimate_name(s) for s in self.names)


def _paper_a(x1, x2):
    return -x1 - x2 + 0.3 * math.cos(x1) + math.exp(x1)


def _paper_b(x1, x2):
    return 1.0


def paper_model():
    """The simulation plant of Section 4, `eq_chaotic` (55).

    .. math:: a(x) = -x_1 - x_2 + 0.3\\cos x_1 + e^{x_1}, \\qquad b(x) = 1

    n = 2, the disturbance ``d`` in the first channel.

    Returns
    -------
    Model
        The plant's a(x), b(x).

    Examples
    --------
    >>> m = paper_model()
    >>> round(float(m.a(0.0, 0.0)), 12), m.b(0.0, 0.0)
    (1.3, 1.0)
    """
    return Model(a=_paper_a, b=_paper_b, name="eq_chaotic (55)")
