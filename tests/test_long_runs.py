"""Long runs: the paper's 60 s scenario repeated ten times (600 s at 1 ms),
all four controllers, continuous and whole-loop discrete realizations.
Slow (minutes): deselected by default, run by .ci/run."""

import numpy as np
import pytest

import flc_blocks as fb
from flc_blocks.simulate import simulate

PERIOD, N = 60.0, 10
T = fb.paper_time(PERIOD * N)
D = fb.paper_disturbance(T % PERIOD)
n = int(round(PERIOD / 0.001))


@pytest.mark.slow
@pytest.mark.parametrize("dt", [0.0, 0.001], ids=["continuous", "discrete"])
@pytest.mark.parametrize("kind", fb.KINDS)
def test_ten_periods_stay_bounded(kind, dt):
    """Bounded: every state finite; no period's peak |x1| exceeds the second
    period's (the first holds the start from x(0) = [1, 1]) by more than
    1 %.  No drift: the linear loops (a(x) cancelled) repeat the second
    period to 1e-6 (FLC-I's slowest pole, -0.26, leaves exp(-0.26 * 60) ~
    2e-7 of the start).  FLC-SLDO keeps learning, so its periods differ
    slowly; its learner stays inside the guards: spreads in [1e-3, 10], the
    q state within one step's overshoot of [0, 1], |q'| dt <= alpha dt /
    D_min = 0.03."""
    loop = fb.closed_loop(kind)
    loop = fb.sample(loop, dt) if dt else loop
    r = simulate(loop, T, D, fb.initial_state(loop, 1.0, 1.0),
                 return_states=True)
    assert np.all(np.isfinite(r.states))
    x1 = r.outputs["x1"]
    peaks = [np.max(np.abs(x1[k * n:(k + 1) * n])) for k in range(N)]
    assert max(peaks[1:]) <= 1.01 * peaks[1], peaks
    if kind != "flc-sldo":
        assert np.max(np.abs(x1[(N - 1) * n:] - x1[n:2 * n + 1])) < 1e-6
        return
    labels = loop.state_labels
    sig = r.states[[i for i, s in enumerate(labels) if "sigma" in s]]
    q = r.states[labels.index("obs_t2nfs_q")]
    assert sig.min() >= 1e-3 and sig.max() <= 10.0
    assert q.min() >= -0.03 and q.max() <= 1.03
