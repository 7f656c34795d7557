"""The paper's scenario (Section 4), the Monte Carlo's noise (seed i the
same for every loop, SNR and parameter) and the statistics of its seeds.
"""

import math

import numpy as np

from ..signals import multisine, paper_time, step
from .study import STEP

__all__ = ["scenario", "sigma", "normal", "interval", "ci",
           "paired_improvement"]


def scenario(study):
    """Time grid (step ``study.step``) and disturbance of Section 4: the
    step from ``t_end/3``, the multi-sine from ``2 t_end/3``.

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
    """The noise's standard deviations at ``snr`` dB for the channel
    powers P_k: sqrt(P_k / 10^(SNR/10))."""
    return [math.sqrt(p / 10 ** (snr / 10)) for p in power]


def normal(study, i, n):
    """Seed i's standard normal noise, shape (2, n)."""
    rng = np.random.default_rng(np.random.SeedSequence([study.seed, i]))
    return rng.standard_normal((2, n))


def interval(values):
    """Mean and 95 % Student-t interval of the mean (NaN for fewer than 2).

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
    """The interval columns of ``values`` (None left out): ``mean`` or
    ``<name>_mean``, ``<name>_ci_low``, ``_ci_high``."""
    m, lo, hi = interval([v for v in values if v is not None])
    return {mean or f"{name}_mean": m, f"{name}_ci_low": lo,
            f"{name}_ci_high": hi}


def paired_improvement(first, second, base):
    """100 (first - second) / base, paired over seeds (None left out): its
    mean and 95 % interval.

    Examples
    --------
    >>> [round(v, 3) for v in paired_improvement([2.0, 2.2, 2.4],
    ...                                           [1.0, 1.3, 1.5], 2.2)]
    [42.424, 35.905, 48.943]
    """
    diff, lo, hi = interval([a - b for a, b in zip(first, second)
                             if a is not None and b is not None])
    return 100 * diff / base, 100 * lo / base, 100 * hi / base
