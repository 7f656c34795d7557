"""Time-response metrics of a segment of a response.

A segment runs from ``y[0]`` to the final value ``y_final`` (given, or the
last sample).  Its *reference amplitude* is :math:`A = |y_0 - y_f|`; where the
segment starts at its final value (a disturbance that is rejected and the
response comes back) the peak deviation :math:`\\max|y - y_f|` is used
instead, so every metric stays defined.

=====================  =========================================================
metric                 definition
=====================  =========================================================
`overshoot`            percent of A by which y passes y_f on the far side
                       from y_0 (0 if it never does)
`rise_time`            time from leaving the 10 % band to entering the 90 %
                       band of the move from y_0 to y_f (peak time for a
                       response that comes back)
`settling_time`        last time :math:`|y - y_f| > 2\\% A`, from the start
`iae`, `ise`           :math:`\\int |y - y_f|\\,dt`, :math:`\\int (y - y_f)^2 dt`
                       (trapezoidal rule), with y_f = 0 for regulation
`mse`, `rms`           mean of :math:`(y - r)^2` over the samples, its root
=====================  =========================================================

``response="auto"`` (the default) picks between the two readings above from
the data; ``response="step"`` forces the move from y_0
(:math:`A = |y_0 - y_f|`) and ``response="return"`` the returning reading
(A = the peak deviation), for a segment whose start is known to be a step or
a disturbance being rejected.
"""

import numpy as np

__all__ = ["overshoot", "rise_time", "settling_time", "iae", "ise",
           "peak", "segment", "mse", "rms"]

RESPONSES = ("auto", "step", "return")


def _prepare(t, y, y_final):
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if t.ndim != 1 or t.shape != y.shape or t.size < 2:
        raise ValueError(f"t, y: expected two 1-D arrays of the same length "
                         f">= 2, got shapes {t.shape}, {y.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError("t, y: must be finite")
    yf = y[-1] if y_final is None else float(y_final)
    return t, y, yf


def _amplitude(y, yf, response="auto"):
    move = abs(y[0] - yf)
    dev = np.max(np.abs(y - yf))
    if response == "auto":
        moving = move > 1e-3 * dev and move > 0
    elif response in ("step", "return"):
        moving = response == "step"
    else:
        raise ValueError(f"response: must be one of {RESPONSES}, got "
                         f"{response!r}")
    return (move, True) if moving else (dev, False)


def overshoot(t, y, y_final=None, response="auto"):
    """Overshoot in percent of the reference amplitude.

    Parameters
    ----------
    t, y : array_like
        Times and values of the segment, 1-D, the same length >= 2.
    y_final : float, optional
        Final value; the last sample by default.
    response : {"auto", "step", "return"}
        Reading of the segment (module notes).

    Returns
    -------
    float
        Percent of A; 0 if y never passes y_f.

    Examples
    --------
    >>> round(overshoot([0, 1, 2, 3], [0.0, 1.2, 1.0, 1.0], 1.0), 9)
    20.0
    """
    t, y, yf = _prepare(t, y, y_final)
    amp, moving = _amplitude(y, yf, response)
    if amp == 0:
        return 0.0
    if moving:
        beyond = np.sign(yf - y[0]) * (y - yf)
        return float(max(0.0, beyond.max()) / amp * 100)
    # response that comes back: the excursion opposite to the first peak
    first = y[np.argmax(np.abs(y - yf))] - yf
    return float(max(0.0, (-np.sign(first) * (y - yf)).max()) / amp * 100)


def rise_time(t, y, y_final=None, low=0.1, high=0.9, response="auto"):
    """10-90 % rise time (the time to the peak for a returning response).

    Parameters
    ----------
    t, y : array_like
        Times and values of the segment.
    y_final : float, optional
        Final value; the last sample by default.
    low, high : float
        Fractions of the move that bound the rise.
    response : {"auto", "step", "return"}

    Returns
    -------
    float
        Seconds.

    Examples
    --------
    >>> rise_time([0, 1, 2, 3, 4], [0.0, 0.05, 0.5, 0.95, 1.0], 1.0)
    1.0
    """
    t, y, yf = _prepare(t, y, y_final)
    amp, moving = _amplitude(y, yf, response)
    if amp == 0:
        return 0.0
    if not moving:
        return float(t[np.argmax(np.abs(y - yf))] - t[0])
    progress = (y - y[0]) / (yf - y[0])
    t_low = t[np.argmax(progress >= low)]
    t_high = t[np.argmax(progress >= high)] if np.any(progress >= high) \
        else t[-1]
    return float(t_high - t_low)


def settling_time(t, y, y_final=None, band=0.02, response="auto"):
    """Time after which y stays within ``band`` (2 %) of A around y_f.

    A response still outside the band at its last sample gets the segment's
    length: it does not settle within the segment.

    Parameters
    ----------
    t, y : array_like
        Times and values of the segment.
    y_final : float, optional
        Final value; the last sample by default.
    band : float
        Fraction of A.
    response : {"auto", "step", "return"}

    Returns
    -------
    float
        Seconds from the segment's start.

    Examples
    --------
    >>> settling_time([0, 1, 2, 3], [1.0, 0.5, 0.01, 0.0], 0.0)
    2.0
    """
    t, y, yf = _prepare(t, y, y_final)
    amp, _ = _amplitude(y, yf, response)
    outside = np.nonzero(np.abs(y - yf) > band * amp)[0]
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    return float(t[min(last + 1, t.size - 1)] - t[0])


def iae(t, y, y_final=0.0):
    """Integral of the absolute error, trapezoidal rule.

    Parameters
    ----------
    t, y : array_like
        Times and values of the segment.
    y_final : float
        The reference (0 for regulation).

    Returns
    -------
    float
        The value.

    Examples
    --------
    >>> iae([0.0, 1.0], [1.0, -1.0])
    1.0
    """
    t, y, yf = _prepare(t, y, y_final)
    return float(np.trapezoid(np.abs(y - yf), t))


def ise(t, y, y_final=0.0):
    """Integral of the squared error, trapezoidal rule.

    Parameters
    ----------
    t, y : array_like
        Times and values of the segment.
    y_final : float
        The reference (0 for regulation).

    Returns
    -------
    float
        The value.

    Examples
    --------
    >>> ise([0.0, 1.0], [1.0, 1.0])
    1.0
    """
    t, y, yf = _prepare(t, y, y_final)
    return float(np.trapezoid((y - yf) ** 2, t))


def peak(y):
    """Largest absolute value.

    Parameters
    ----------
    y : array_like
        The samples.

    Returns
    -------
    float
        The value.

    Examples
    --------
    >>> peak([0.5, -2.0, 1.0])
    2.0
    """
    y = np.asarray(y, dtype=float)
    return float(np.max(np.abs(y)))


def segment(t, y, start, stop, include_stop=False):
    """The samples of (t, y) in the half-open segment [start, stop).

    The sample at ``stop`` belongs to the next segment (where a disturbance
    has switched); ``include_stop=True`` keeps it, for a run's last segment.

    Parameters
    ----------
    t, y : array_like
        Times and values.
    start, stop : float
        The segment's bounds.
    include_stop : bool
        Keep the sample at ``stop``.

    Returns
    -------
    t, y : numpy.ndarray
        The segment's samples.

    Examples
    --------
    >>> segment([0.0, 1.0, 2.0], [5.0, 6.0, 7.0], 0.0, 2.0)[1].tolist()
    [5.0, 6.0]
    """
    t, y = np.asarray(t), np.asarray(y)
    tol = 1e-9 * max(1.0, abs(stop))
    on = (t >= start - tol) & ((t <= stop + tol) if include_stop
                               else (t < stop - tol))
    return t[on], y[on]


def mse(y, reference=0.0):
    """Mean squared error of the samples ``y`` against ``reference``.

    Parameters
    ----------
    y : array_like
        The samples.
    reference : float or array_like
        The reference, 0 by default.

    Returns
    -------
    float
        The value.

    Examples
    --------
    >>> mse([1.0, 2.0, 3.0], [1.0, 1.0, 1.0])
    1.6666666666666667
    """
    y = np.asarray(y, dtype=float)
    e = y - np.broadcast_to(np.asarray(reference, dtype=float), y.shape)
    if e.size == 0 or not np.all(np.isfinite(e)):
        raise ValueError("y, reference: must be non-empty and finite")
    return float(np.mean(e ** 2))


def rms(y, reference=0.0):
    """Root mean square of ``y - reference`` over the samples, sqrt(`mse`).

    Parameters
    ----------
    y : array_like
        The samples.
    reference : float or array_like
        The reference, 0 by default.

    Returns
    -------
    float
        The value.

    Examples
    --------
    >>> rms([3.0, -3.0])
    3.0
    """
    return float(np.sqrt(mse(y, reference)))
