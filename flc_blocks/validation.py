"""Argument checks: each error names the parameter and the rule it breaks."""

import numbers
import os
import sys
import warnings

import numpy as np

from .parameters import finite

__all__ = ["FlcBlocksWarning", "check_dt", "check_positive",
           "check_finite", "check_vector", "check_in_range", "check_count",
           "check_pair", "check_params", "check_params_dict", "deprecated"]


class FlcBlocksWarning(UserWarning):
    """The toolbox's own warnings (a `UserWarning`), filtered by category.

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore", FlcBlocksWarning)
    ...     warnings.warn("hidden", FlcBlocksWarning)
    """


def deprecated(old, new):
    """Warn that the spelling ``old`` is deprecated, naming the new call;
    the warning points at the first caller outside the toolbox.

    The old spellings of 0.1 keep working through 0.2 and go in 0.3
    (docs/migration.md).

    Parameters
    ----------
    old, new : str
        The old call and the one to write instead.
    """
    level, frame = 2, sys._getframe(1)
    while frame is not None and frame.f_code.co_filename.startswith(_HERE):
        level, frame = level + 1, frame.f_back
    warnings.warn(f"{old} is deprecated and goes in flc_blocks 0.3; write "
                  f"{new}", DeprecationWarning, stacklevel=level)


#: The package's folder: frames from its files are the toolbox's own.
_HERE = os.path.dirname(os.path.abspath(__file__)) + os.sep


check_finite = finite


def check_params_dict(params):
    """``params=``: a dict of values by name, or None; returned as a dict.

    Examples
    --------
    >>> check_params_dict(None), check_params_dict({"k1": 4.0})
    ({}, {'k1': 4.0})
    """
    if params is not None and not isinstance(params, dict):
        raise TypeError(f"params: expected a dict, got "
                        f"{type(params).__name__}")
    return dict(params or {})


def check_positive(name, value):
    """A finite number > 0, returned as float."""
    value = check_finite(name, value)
    if value <= 0:
        raise ValueError(f"{name}: must be positive, got {value}")
    return value


def check_in_range(name, value, low, high):
    """A finite number in the closed interval [low, high]."""
    value = check_finite(name, value)
    if not low <= value <= high:
        raise ValueError(f"{name}: must lie in [{low}, {high}], got {value}")
    return value


def check_count(name, value):
    """A positive integer."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name}: expected an integer, got {value!r}")
    if value < 1:
        raise ValueError(f"{name}: must be a positive integer, got {value!r}")
    return int(value)


def check_pair(name, value, what):
    """Two values, e.g. the gains [l1, l2]; ``what`` names them."""
    if np.ndim(value) == 0:
        raise TypeError(f"{name}: expected two values {what}, got "
                        f"{value!r}")
    if np.shape(value) != (2,):
        raise ValueError(f"{name}: expected two values {what}, got "
                         f"{value!r}")
    return value[0], value[1]


def check_vector(name, value, size):
    """A finite float vector of the given length."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise ValueError(f"{name}: expected shape ({size},), got "
                         f"{arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: entries must be finite, got {arr}")
    return arr


def check_dt(dt):
    """Sample time, as python-control's ``dt``: 0 or None (continuous),
    True (discrete, unspecified period) or a positive finite number.

    Returns 0.0 for None (the toolbox's blocks are continuous unless told
    otherwise, `flc_blocks.realization`), True for True, else a float.
    """
    if dt is None:
        return 0.0
    if dt is True:
        return True
    if dt is False:
        return 0.0
    dt = check_finite("dt", dt)
    if dt < 0:
        raise ValueError(f"dt: must be 0 (continuous), True or positive, "
                         f"got {dt}")
    return dt


def _parameter_names(sys):
    """Every parameter name a block of ``sys`` declares (its ``params``),
    through interconnects (``syslist``) and discretizations
    (``continuous``)."""
    names = set(getattr(sys, "params", None) or ())
    for sub in getattr(sys, "syslist", ()):
        names |= _parameter_names(sub)
    inner = getattr(sys, "continuous", None)
    return names if inner is None else names | _parameter_names(inner)


def check_params(sys, params):
    """Run-time parameters: every key is a parameter some block declares.

    python-control merges ``params`` into every block's own and lets a
    block ignore a key it does not read, so a misspelt key runs with the
    default unchanged; here it is an error (docs/reliability.md).

    Parameters
    ----------
    sys : control.InputOutputSystem
        The system run or linearized.
    params : dict, sequence of dict or None
        A dict, or one per run (`flc_blocks.simulate_batch`); other types
        are left to the caller's own check.

    Returns
    -------
    dict, sequence of dict or None
        ``params``, unchanged.

    Raises
    ------
    ValueError
        Naming the unknown keys and the valid ones.

    Examples
    --------
    >>> import control as ct
    >>> sys = ct.nlsys(lambda t, x, u, p: -p["k1"] * x, None, states=1,
    ...                inputs=1, outputs=1, params={"k1": 3.0, "k2": 5.0},
    ...                name="lag")
    >>> check_params(sys, {"kk1": 4})
    Traceback (most recent call last):
    ...
    ValueError: params: no block of 'lag' has parameter(s) ['kk1']; valid: ['k1', 'k2']
    """
    runs = params if isinstance(params, (list, tuple)) else [params]
    runs = [p for p in runs if isinstance(p, dict) and p]
    known = _parameter_names(sys) if runs else set()   # once for all runs
    for p in runs:
        unknown = sorted(set(p) - known, key=str)
        if unknown:
            raise ValueError(f"params: no block of '{sys.name}' has "
                             f"parameter(s) {unknown}; valid: "
                             f"{sorted(known, key=str)}")
    return params
