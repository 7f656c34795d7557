"""Segment metrics and signal extremes over the paper's three segments,
[a, b), the last one closed at the horizon.
"""

import numpy as np

from .. import metrics as m
from .simulation import scenario
from .study import LABEL

__all__ = ["segment_mask", "segment_metrics", "signal_extremes",
           "METRIC_NOTES", "EXTREME_SIGNALS"]

#: Columns of the metrics table, with their meaning (written as notes).
METRIC_NOTES = {
    "overshoot_pct": "segment 1: % of x1(0) by which x1 passes 0; segments "
                     "2-3: the excursion opposite to the peak, % of the peak",
    "rise_time_s": "segment 1: 10-90 % of the move from x1(0) to 0; "
                   "segments 2-3: time from the segment's start to the peak",
    "settling_time_s": "last time |x1| > 2 % of the reference amplitude "
                       "(x1(0), or the segment's peak |x1|), from the "
                       "segment's start; the segment's length = does not "
                       "settle",
    "peak_abs_x1": "max |x1| in the segment",
    "iae_x1": "integral of |x1| over the segment",
    "ise_x1": "integral of x1^2 over the segment",
    "peak_abs_u": "max |u| in the segment",
    "t_peak_u_s": "time of that max |u|",
    "rms_est_error": "observers only: RMS of dhat - d over the segment",
    "x1_end": "x1 at the segment's last sample (just before the switch)",
}

#: Signals whose extremes `signal_extremes` lists, per loop output.
EXTREME_SIGNALS = ("x1", "x2", "u", "dhat", "tau_c", "tau_n", "q")


def segment_mask(T, a, b, last=False):
    """The samples of the segment [a, b) of ``T``, or [a, b] if ``last``.

    Examples
    --------
    >>> T = np.arange(5.0)
    >>> segment_mask(T, 1.0, 3.0).tolist()
    [False, True, True, False, False]
    >>> segment_mask(T, 3.0, 4.0, last=True).tolist()
    [False, False, False, True, True]
    """
    tol = 1e-9 * max(1.0, abs(b))
    on = T >= a - tol
    return on & ((T <= b + tol) if last else (T < b - tol))


def segment_metrics(responses, study):
    """The metrics table of ``responses`` (kind -> response): a row per
    controller and segment, the columns of `METRIC_NOTES`."""
    T, d = scenario(study)
    rows = []
    for kind, r in responses.items():
        for k, (a, b) in enumerate(study.segments):
            on = segment_mask(T, a, b, last=k == 2)
            t, x1, u = T[on], r.outputs["x1"][on], r.outputs["u"][on]
            how = "step" if k == 0 else "return"
            i = int(np.argmax(np.abs(u)))
            rows.append({
                "controller": LABEL[kind], "segment": f"{a:g}-{b:g} s",
                "overshoot_pct": m.overshoot(t, x1, 0.0, response=how),
                "rise_time_s": m.rise_time(t, x1, 0.0, response=how),
                "settling_time_s": m.settling_time(t, x1, 0.0, response=how),
                "peak_abs_x1": m.peak(x1), "iae_x1": m.iae(t, x1),
                "ise_x1": m.ise(t, x1), "peak_abs_u": m.peak(u),
                "t_peak_u_s": float(t[i]),
                "rms_est_error": m.rms(r.outputs["dhat"][on], d[on])
                if "dhat" in r.output_labels else None,
                "x1_end": float(x1[-1])})
    return rows


def signal_extremes(responses, study):
    """Smallest and largest value, with their times, of every plotted
    signal (`EXTREME_SIGNALS`) and of d (controller "-")."""
    T, d = scenario(study)
    rows = []

    def add(name, signal, y):
        i, j = int(np.argmin(y)), int(np.argmax(y))
        rows.append({"controller": name, "signal": signal,
                     "min": float(y[i]), "t_min_s": float(T[i]),
                     "max": float(y[j]), "t_max_s": float(T[j])})

    add("-", "d", d)
    for kind, r in responses.items():
        for signal in EXTREME_SIGNALS:
            if signal in r.output_labels:
                add(LABEL[kind], signal, r.outputs[signal])
    return rows

