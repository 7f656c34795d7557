"""The paper's scenario (Section 4), the noise of the Monte Carlo, and the
statistics of its seeds.

Noise (docs/deviations.md, "Measurement noise"): white Gaussian noise on
the measured x1 and x2, one sample per simulation step, with
:math:`\\sigma_k = \\sqrt{P_k / 10^{SNR/10}}`, :math:`P_k` the mean power of
x_k over a noise-free run of the same loop (MATLAB ``awgn(...,
'measured')``).  Seed i draws the same standard normal sequence for every
loop, SNR and parameter (common random numbers), so differences between
designs are paired.
"""

import math

import numpy as np

from ..signals import multisine, paper_time, step
from .study import STEP

__all__ = ["scenario", "sigma", "normal", "interval", "ci",
           "paired_improvement"]


def scenario(study):
    """Time grid and disturbance of Section 4 on the study's horizon.

    d = 0, then the step 0.5 from ``t_end/3``, then the multi-sine
    0.25 + 0.15 (sin 0.5t + sin 1.5t) from ``2 t_end/3``.

    Parameters
    ----------
    study : Study
        The reproduction's settings.

    Returns
    -------
    T, d : numpy.ndarray
        Time points (step ``study.step``) and the disturbance at them.

    Examples
    --------
    >>> from flc_blocks.reproduce import Study
    >>> T, d = scenario(Study())
    >>> T.size, float(d[19999]), float(d[20000])
    (60001, 0.0, 0.5)
    """
    T = paper_time(study.t_end, study.step)
    t1, t2 = study.switches
    return T, step(T, t1, STEP, until=t2) + multisine(T, start=t2)


def sigma(power, snr):
    """The noise's standard deviations for the channel powers ``power`` at
    ``snr`` dB.

    Examples
    --------
    >>> sigma((1.0, 4.0), 20.0)
    [0.1, 0.2]
    """
    return [math.sqrt(p / 10 ** (snr / 10)) for p in power]


def normal(study, i, n):
    """Seed i's standard normal noise, shape (2, n): the same for every
    loop, SNR and parameter of the study.

    Examples
    --------
    >>> from flc_blocks.reproduce import Study
    >>> normal(Study(), 0, 3).shape
    (2, 3)
    """
    rng = np.random.default_rng(np.random.SeedSequence([study.seed, i]))
    return rng.standard_normal((2, n))


def interval(values):
    """Mean and 95 % Student-t interval of the mean.

    Parameters
    ----------
    values : sequence of float
        The samples.

    Returns
    -------
    mean, low, high : float
        NaN for the interval with fewer than 2 values.

    Examples
    --------
    >>> [round(v, 3) for v in interval([1.0, 2.0, 3.0])]
    [2.0, -0.484, 4.484]
    """
    from scipy import stats
    v = np.asarray(values, dtype=float)
    if v.size < 2:
        return (float(v.mean()) if v.size else math.nan), math.nan, math.nan
    h = stats.t.ppf(0.975, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size)
    return float(v.mean()), float(v.mean() - h), float(v.mean() + h)


def ci(name, values, mean=None):
    """The interval columns of ``values`` (None, a diverged run, left out):
    ``<mean>`` (``<name>_mean`` by default), ``<name>_ci_low``,
    ``<name>_ci_high``: the one naming of every study's intervals.

    Examples
    --------
    >>> sorted(ci("mse", [1.0, None, 3.0]))
    ['mse_ci_high', 'mse_ci_low', 'mse_mean']
    """
    m, lo, hi = interval([v for v in values if v is not None])
    return {mean or f"{name}_mean": m, f"{name}_ci_low": lo,
            f"{name}_ci_high": hi}


def paired_improvement(first, second, base):
    """Improvement of ``second`` over ``first``, paired over seeds, in %.

    Parameters
    ----------
    first, second : sequence of float or None
        Per seed, e.g. the type-1 and type-2 MSEs (None where a run
        diverged; such a seed is left out of the pairs).
    base : float
        What 100 % is, e.g. the mean of ``first``.

    Returns
    -------
    mean, low, high : float
        100 (first - second) / base, mean over the pairs and its 95 %
        Student-t interval (`interval`).

    Examples
    --------
    >>> [round(v, 3) for v in paired_improvement([2.0, 2.2, 2.4],
    ...                                           [1.0, 1.3, 1.5], 2.2)]
    [42.424, 35.905, 48.943]
    """
    diff, lo, hi = interval([a - b for a, b in zip(first, second)
                             if a is not None and b is not None])
    return 100 * diff / base, 100 * lo / base, 100 * hi / base
