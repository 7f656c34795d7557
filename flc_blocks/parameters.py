"""Every tuning parameter of the toolbox, declared once.

A parameter is a python-control run-time parameter: a float by name in a
block's ``params``, set through ``params=`` of a block, a design, a loop or
a run (`flc_blocks.simulate`).  python-control's parameters are not
namespaced (every key reaches every block of a diagram), so a name means one
thing everywhere: the gain ``k1`` of every law, the BNDO's ``l1`` in the
BNDO and in the SLDO's (26) alike.

Each `Parameter` holds its default, its rule, its unit, the designs that
take it and a line of doc; the blocks take their defaults and rules from
here (`defaults`, `check`), and the docs' parameter table is made from
`PARAMETERS` (`table`).  Some names come in families, resolved by
`lookup`:

==================  =========================================================
name                meaning
==================  =========================================================
``k1`` ... ``kn``   the laws' gains, the designed polynomial's coefficients
``l1`` ... ``ln``   the BNDO's gain row of channel 1; ``l{j}_{i}`` channel j's
``<name>_<j>``      an SLDO parameter in the SLDO of channel j >= 2
                    (`flc_blocks.sldo.channel_param`)
``a0``, ``b1``...   the higher-order observer's gain rows
                    (`flc_blocks.derivatives.observer_gain_names`)
``c_s1`` ...        the sliding surface's gains for n >= 3
==================  =========================================================

A design's structure is set by blocks (`flc_blocks.controller`'s
``front=``, ``learner=``): where a study or the command line names it with
a word (``--set derivative=levant``, ``--set type2=false``), the word is a
`Setting` (`SETTINGS`), declared here the same way.

This module imports nothing but the standard library, so that the command
line checks its arguments without importing numpy.
"""

from dataclasses import dataclass
import math
import numbers
import re
from typing import Callable

from .sldo_options import DERIVATIVES, INNOVATIONS

__all__ = ["Parameter", "Rule", "PARAMETERS", "Setting", "SETTINGS",
           "lookup", "check", "check_setting", "finite", "defaults", "table", "POSITIVE", "REAL", "ABOVE_MINUS_ONE", "WHOLE",
           "UNIT_INTERVAL"]


@dataclass(frozen=True)
class Rule:
    """A rule a parameter's value obeys: its text and its test."""
    text: str
    test: Callable[[float], bool]


POSITIVE = Rule("positive", lambda v: v > 0)
REAL = Rule("any real number", lambda v: True)
ABOVE_MINUS_ONE = Rule("greater than -1", lambda v: v > -1)
WHOLE = Rule("a positive integer", lambda v: v >= 1 and v == int(v))
UNIT_INTERVAL = Rule("in [0, 1]", lambda v: 0 <= v <= 1)


@dataclass(frozen=True)
class Parameter:
    """One parameter: its name (or a family's pattern), default, rule,
    unit, the designs that take it and a line of doc.

    ``default`` None: the parameter has no default (a block's defining
    constant, given to its factory), or its default depends on the model
    (the gains of n != 2, the observers' rows).
    """
    name: str
    default: float | None
    rule: Rule
    unit: str
    designs: str
    doc: str


_P = Parameter
_LAWS = "FLC, FLC-I, FLC-BNDO, FLC-SLDO (and their n-th order forms)"
_SLDO = "FLC-SLDO, FLC-SLDO-HODO, SMC-SLDO"
_BNDO = "FLC-BNDO, SMC-DO, the SLDO's BNDO"

#: Every parameter, by name (families by their pattern).
PARAMETERS = {p.name: p for p in (
    # the laws (2), (4), (12), (53)
    _P("k1", 3.0, POSITIVE, "1/s^n", _LAWS,
       "coefficient of x1 in P(s) = s^n + k_n s^(n-1) + ... + k_1; "
       "the paper's 3 (n = 2), else (s + 2)^n's"),
    _P("k2", 5.0, POSITIVE, "1/s^(n-1)", _LAWS,
       "coefficient of x2; the paper's 5 (n = 2), else (s + 2)^n's"),
    _P("k{m}", None, POSITIVE, "1/s^(n-m+1)", _LAWS + " for n >= 3",
       "coefficient of x_m in P(s), (s + 2)^n's by default"),
    _P("ki", 3.0, POSITIVE, "1/s^(n+1)", "FLC-I",
       "integral gain of (4); the paper's 3 (n = 2), else (s + 2)^(n+1)'s"),
    _P("t_aw", 1.0, POSITIVE, "s", "FLC-I with anti-windup",
       "back-calculation tracking time constant"),
    # the BNDO (7)
    _P("l1", 5.0, POSITIVE, "1/s", _BNDO,
       "the BNDO's own gain l1 of (7) (Lemma 1: > 0) and of the SLDO's "
       "(26); the paper's 5"),
    _P("l2", 0.0, REAL, "1/s", _BNDO, "the BNDO's gain on x2 in (7); the "
       "paper's 0"),
    _P("l{i}", 0.0, REAL, "1/s", _BNDO + " for n >= 3",
       "the BNDO's gain on x_i"),
    _P("l{j}_{i}", None, REAL, "1/s", _BNDO + ", channel j >= 2",
       "channel j's BNDO gain on x_i; its own gain l{j}_{j} (5 by default) "
       "> 0, the others 0 by default"),
    # the SLDO (16)-(34), (56)
    _P("eta", 10.0, POSITIVE, "s", _SLDO, "coefficient of (17); the "
       "paper's 10"),
    _P("alpha", 0.03, POSITIVE, "1/s", _SLDO + ", the learners",
       "learning rate of (27)-(34); the paper's 0.03"),
    _P("sgn_delta", 0.05, POSITIVE, "as s", _SLDO + ", the learners, SMC",
       "smoothing constant delta of sgn(s) = s/(|s| + delta), (56)"),
    _P("wf", 50.0, POSITIVE, "rad/s", _SLDO + " (filter front)",
       "bandwidth of the filter differentiating the BNDO's estimate"),
    _P("zeta", 0.7, POSITIVE, "1", _SLDO + " (filter front)",
       "damping of that filter"),
    _P("wo", 50.0, POSITIVE, "rad/s", "FLC-HODO, FLC-SLDO-HODO",
       "bandwidth of the higher-order observers: all their poles at -wo; a "
       "design parameter, setting their gain rows when they are built"),
    _P("L", 10.0, POSITIVE, "d'' bound", "the Levant front",
       "Lipschitz constant of Levant's differentiator"),
    _P("h", 0.01, POSITIVE, "s", "the Levant front",
       "boundary-layer time of Levant's differentiator"),
    _P("lam0", 1.1, POSITIVE, "1", "the Levant front",
       "Levant's lambda_0"),
    _P("lam1", 1.5, POSITIVE, "1", "the Levant front",
       "Levant's lambda_1"),
    _P("lam2", 2.0, POSITIVE, "1", "the Levant front",
       "Levant's lambda_2"),
    _P("tau_lag", 0.01, POSITIVE, "s", "the HODO front",
       "time constant of the lag on the learner's output in the HODO front"),
    _P("xi1_scale", 1.0, POSITIVE, "as xi1", "the scaled learner",
       "S_1: the learner sees xi1 / S_1"),
    _P("xi2_scale", 1.0, POSITIVE, "as xi2", "the scaled learner",
       "S_2: the learner sees xi2 / S_2"),
    _P("tau_scale", 1.0, POSITIVE, "as tau", "the scaled learner",
       "S_tau: the learner sees s / S_tau, its tau_n is multiplied by it"),
    _P("{name}_{j}", None, POSITIVE, "as the name's", _SLDO + ", channel j",
       "the SLDO parameter <name> in the SLDO of channel j >= 2"),
    # the higher-order observers
    _P("{row}{i}", None, REAL, "1/s^(i+1)", "the higher-order observers",
       "entry of the i-th estimate's gain row on x1 (a), x2 (b), ...; "
       "from the bandwidth wo by default"),
    # the learners beyond the paper
    _P("gamma", 0.3, POSITIVE, "1/s per unit of |s|",
       "the adaptive integrator", "adaptation gain of the learning rate"),
    _P("q_eps", 1e-4, POSITIVE, "1", "the consequent learner",
       "the smallest |M_lower - M_upper|^2 the q rule divides by"),
    # the peer, SMC-DO
    _P("c_s", 1.0, POSITIVE, "1/s", "SMC-DO, SMC-SLDO",
       "the sliding surface's gain, s = x2 + c_s x1 + dhat; the peer's 1"),
    _P("c_s{m}", None, POSITIVE, "1/s^(n-m)", "SMC-DO, SMC-SLDO, n >= 3",
       "the surface polynomial's coefficients, (s + 1)^(n-1)'s by default"),
    _P("k_s", 4.0, POSITIVE, "as u", "SMC-DO, SMC-SLDO",
       "the switching gain; the peer's 4"),
    _P("phi_s", 0.1, POSITIVE, "as s", "SMC-DO, SMC-SLDO",
       "the boundary layer; the peer's 0.1"),
    # the real loop's hardware
    _P("u_max", None, POSITIVE, "as u", "the actuator", "the limit |u| <= "
       "u_max"),
    _P("rate_max", None, POSITIVE, "as u per s", "the rate-limited actuator",
       "the limit |u'| <= rate_max"),
    _P("w_act", 200.0, POSITIVE, "rad/s", "the rate-limited actuator",
       "bandwidth of the actuator's servo"),
    _P("t_delay", None, POSITIVE, "s", "the transport delay",
       "the delay of the Pade approximation"),
    _P("n_hold", 1.0, WHOLE, "steps", "the sample-and-hold",
       "the loop's steps per sample"),
    _P("n_delay", None, WHOLE, "samples", "the sample-and-hold",
       "the delay in samples, at most the register's length"),
    _P("q_step", None, POSITIVE, "as x", "the quantizer",
       "the measurement's resolution"),
    _P("eps_a", 0.0, REAL, "1", "the model error", "relative error of a(x)"),
    _P("eps_b", 0.0, ABOVE_MINUS_ONE, "1", "the model error",
       "relative error of b(x)"),
)}

#: The SLDO's parameters that `lookup` resolves as ``<name>_<j>``.
_CHANNEL = ("eta", "alpha", "sgn_delta", "wf", "zeta", "L", "h", "lam0",
            "lam1", "lam2", "tau_lag", "xi1_scale", "xi2_scale", "tau_scale",
            "gamma", "q_eps")

_FAMILIES = (
    (re.compile(r"k([3-9]|[1-9]\d+)$"), "k{m}"),
    (re.compile(r"l([3-9]|[1-9]\d+)$"), "l{i}"),
    (re.compile(r"l(\d+)_(\d+)$"), "l{j}_{i}"),
    (re.compile(r"[a-z](\d+)(_\d+)?$"), "{row}{i}"),
    (re.compile(r"c_s(\d+)$"), "c_s{m}"),
    (re.compile(rf"({'|'.join(_CHANNEL)})_([2-9]|[1-9]\d+)$"), "{name}_{j}"),
)


def lookup(name):
    """The declaration of parameter ``name``, families resolved; None for a
    name the toolbox does not declare (a user's own block's).

    Parameters
    ----------
    name : str
        A parameter's name.

    Returns
    -------
    Parameter or None

    Examples
    --------
    >>> lookup("k4").name, lookup("eta_2").name, lookup("l3_1").name
    ('k{m}', '{name}_{j}', 'l{j}_{i}')
    >>> lookup("my_gain") is None
    True
    """
    if name in PARAMETERS:
        return PARAMETERS[name]
    for pattern, family in _FAMILIES:
        if pattern.match(name):
            return PARAMETERS[family]
    return None


def _rule(name):
    """The rule of ``name``: its declaration's, a channel's own BNDO gain
    positive (Lemma 1), a channel's SLDO parameter its base's."""
    found = re.match(r"l(\d+)_(\d+)$", name)
    if found and found.group(1) == found.group(2):
        return POSITIVE
    found = _FAMILIES[-1][0].match(name)
    if found:
        return PARAMETERS[found.group(1)].rule
    p = lookup(name)
    return None if p is None else p.rule


def finite(name, value):
    """A finite real number, as a float.

    Parameters
    ----------
    name : str
        What the value is, named in the error.
    value : real
        The value.

    Returns
    -------
    float

    Raises
    ------
    TypeError
        ``value`` is not a real number (a bool is not).
    ValueError
        It is not finite.

    Examples
    --------
    >>> finite("x1", 1)
    1.0
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}: expected a real number, got "
                        f"{type(value).__name__}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name}: must be finite, got {value}")
    return value


def check(name, value):
    """A parameter's value checked by its rule, as a float.

    Every value must be a finite real number; a declared parameter's must
    also obey its rule (`PARAMETERS`).

    Parameters
    ----------
    name : str
        The parameter's name, named in the error.
    value : real
        Its value.

    Returns
    -------
    float

    Raises
    ------
    TypeError
        ``value`` is not a real number.
    ValueError
        It is not finite, or breaks the rule.

    Examples
    --------
    >>> check("eta", 2)
    2.0
    >>> check("eta_2", -1.0)
    Traceback (most recent call last):
    ...
    ValueError: eta_2: must be positive, got -1.0
    """
    value = finite(name, value)
    rule = _rule(name)
    if rule is not None and not rule.test(value):
        raise ValueError(f"{name}: must be {rule.text}, got {value}")
    return value


def defaults(*names):
    """The declared defaults of ``names``, in that order.

    Parameters
    ----------
    *names : str
        Parameters with a default of their own.

    Returns
    -------
    dict

    Examples
    --------
    >>> defaults("wf", "zeta")
    {'wf': 50.0, 'zeta': 0.7}
    """
    out = {}
    for name in names:
        p = PARAMETERS.get(name)
        if p is None or p.default is None:
            raise KeyError(f"{name}: not a parameter with a default of its "
                           f"own")
        out[name] = p.default
    return out


def _bool(name, v):
    if not isinstance(v, bool):
        raise TypeError(f"{name}: expected True or False, got {v!r}")
    return v


def _counts(name, v):
    if not isinstance(v, tuple) or len(v) != 2:
        raise ValueError(f"{name}: expected two values, got {v!r}")
    for x in v:
        if isinstance(x, bool) or not isinstance(x, numbers.Integral):
            raise TypeError(f"{name}: expected integers, got {v!r}")
        if x < 1:
            raise ValueError(f"{name}: must be positive integers, got {v!r}")
    return v


def _reals(name, v):
    if not isinstance(v, tuple) or len(v) != 2:
        raise ValueError(f"{name}: expected two values, got {v!r}")
    return tuple(finite(name, x) for x in v)


def _choice(*options):
    def rule(name, v):
        if v not in options:
            raise ValueError(f"{name}: must be one of {options}, got {v!r}")
        return v
    return rule


@dataclass(frozen=True)
class Setting:
    """A design's structure, or the scenario's start, named by a word: its
    default, rule (a check returning the value), the designs it concerns
    and a line of doc."""
    name: str
    default: object
    check: Callable
    rule: str
    designs: str
    doc: str


#: The settings a study and the command line name beside the parameters.
SETTINGS = {s.name: s for s in (
    Setting("x0", (1.0, 1.0), _reals, "two reals", "the scenario",
            "the plant's initial state x(0) (Section 4)"),
    Setting("derivative", "filter", _choice(*DERIVATIVES),
            f"one of {', '.join(DERIVATIVES)}", "FLC-SLDO, SMC-SLDO",
            "the SLDO's front by name: the BNDO and the filter "
            "(differentiator), the BNDO and Levant's differentiator, or the "
            "higher-order observer (hodo(model, wo))"),
    Setting("n_mf", (3, 3), _counts, "two positive integers", _SLDO,
            "membership functions per input of the T2NFS, I and J"),
    Setting("type2", True, _bool, "True or False", _SLDO,
            "the T2NFS of type 2 (the paper's), else its type-1 downgrade"),
    Setting("learn_q", True, _bool, "True or False", _SLDO,
            "q adapted by (34), else held at q(0)"),
    Setting("innovation", "sldo", _choice(*INNOVATIONS),
            f"one of {', '.join(INNOVATIONS)}", _SLDO,
            "what the SLDO's inner BNDO subtracts: its own estimate (under "
            "which (43) holds) or the BNDO's (the literal reading)"),
)}


def check_setting(name, value):
    """A value of a parameter (`check`) or of a setting (`SETTINGS`),
    checked by its rule.

    Examples
    --------
    >>> check_setting("n_mf", (2, 3)), check_setting("eta", 5)
    ((2, 3), 5.0)
    """
    if name in SETTINGS:
        return SETTINGS[name].check(name, value)
    return check(name, value)


def table():
    """The parameters as a markdown table (docs/parameters.md).

    Returns
    -------
    str
    """
    rows = ["| name | default | rule | unit | designs | meaning |",
            "| --- | --- | --- | --- | --- | --- |"]
    for p in PARAMETERS.values():
        default = "-" if p.default is None else f"{p.default:g}"
        rows.append(f"| `{p.name}` | {default} | {p.rule.text} | {p.unit} | "
                    f"{p.designs} | {p.doc} |")
    rows += ["", "| setting | default | rule | designs | meaning |",
             "| --- | --- | --- | --- | --- |"]
    for s in SETTINGS.values():
        rows.append(f"| `{s.name}` | `{s.default!r}` | {s.rule} | "
                    f"{s.designs} | {s.doc} |")
    return "\n".join(rows) + "\n"
