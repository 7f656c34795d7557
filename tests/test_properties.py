"""Property-based tests (hypothesis) of the learner's structure and of the
closed loops' stability inside the Routh-Hurwitz region."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import control as ct
import flc_blocks as fb
from flc_blocks.simulate import simulate

I, J = 3, 2
spread = st.floats(1e-3, 10.0)
centre = st.floats(-50.0, 50.0)


def learner(c1, c2, su, sl, F, q0, **kw):
    return fb.t2nfs(n_mf=(I, J), initial={
        "centres": (c1, c2), "sigma_upper": (su[:I], su[I:]),
        "sigma_lower": (sl[:I], sl[I:]), "consequents": F, "q0": q0},
        params={"alpha": 0.03}, **kw)


@settings(max_examples=60, deadline=None)
@given(c1=st.lists(centre, min_size=I, max_size=I),
       c2=st.lists(centre, min_size=J, max_size=J),
       su=st.lists(spread, min_size=I + J, max_size=I + J),
       sl=st.lists(spread, min_size=I + J, max_size=I + J),
       q0=st.sampled_from([0.0, 1.0]))
def test_normalized_firing_is_a_partition_of_unity(c1, c2, su, sl, q0):
    """With one-hot consequents and q0 = 1 (0), tau_n reads one lower
    (upper) normalized firing strength, (24)-(25): each lies in [0, 1] and
    they sum to 1 to 1e-12.  (Each is > 0 in exact arithmetic; an entry
    whose exponent exceeds the smallest by more than ~745 underflows to 0,
    so positivity is checked for the largest only.)"""
    su, sl = np.array(su), np.array(sl)
    W = np.empty((I, J))
    for i in range(I):
        for j in range(J):
            F = np.zeros((I, J))
            F[i, j] = 1.0
            nf = learner(c1, c2, su, sl, F, q0)
            W[i, j] = nf.output(0, fb.initial_state(nf, 0, 0), [0, 0, 0])[0]
    assert np.all((W >= 0) & (W <= 1))
    assert W.sum() == pytest.approx(1.0, abs=1e-12)
    assert W.max() > 0


@settings(max_examples=40, deadline=None)
@given(c1=st.lists(centre, min_size=I, max_size=I),
       c2=st.lists(centre, min_size=J, max_size=J),
       su=st.lists(spread, min_size=I + J, max_size=I + J),
       F=st.lists(st.floats(-1e3, 1e3), min_size=I * J, max_size=I * J),
       q0=st.floats(0.0, 1.0),
       u=st.lists(st.floats(-1e3, 1e3), min_size=3, max_size=3))
def test_type2_with_equal_sets_and_fixed_q_is_type1(c1, c2, su, F, q0, u):
    """tau_n is finite, lies between min f and max f (a convex combination),
    and the type-2 learner with lower = upper and q held gives the type-1
    output, also after one RK4 step of 10 ms under the inputs u."""
    su, F = np.array(su), np.array(F).reshape(I, J)
    t2 = learner(c1, c2, su, su, F, q0, learn_q=False)
    t1 = fb.t2nfs(n_mf=(I, J), type2=False, initial={
        "centres": (c1, c2), "sigma_upper": (su[:I], su[I:]),
        "consequents": F}, params={"alpha": 0.03})
    x2, x1 = fb.initial_state(t2, 0, 0), fb.initial_state(t1, 0, 0)
    y2, y1 = t2.output(0, x2, u)[0], t1.output(0, x1, u)[0]
    assert np.isfinite(y2)
    assert F.min() - 1e-9 <= y2 <= F.max() + 1e-9
    assert y2 == pytest.approx(y1, rel=1e-12, abs=1e-12)
    s2 = fb.discretize(t2, 0.01)
    s1 = fb.discretize(t1, 0.01)
    n2 = s2.dynamics(0, x2, u)
    n1 = s1.dynamics(0, x1, u)
    assert t2.output(0, n2, u)[0] == pytest.approx(
        t1.output(0, n1, u)[0], rel=1e-9, abs=1e-9)


# -- closed loops inside the stability region -------------------------------

T = fb.paper_time(20.0, 0.001)
LOOPS = {kind: fb.closed_loop(kind) for kind in ("flc", "flc-i", "flc-bndo")}


def l1_norm(G):
    """||h||_1 of the impulse response of a stable SISO system: the peak
    |x1| any |d| <= 1 can cause from rest.  Trapezoidal rule on 1 ms up to
    20 s, then on a coarser grid up to 40 time constants of the slowest
    pole (the tail beyond is below 1e-17 of the total)."""
    sys = ct.ss(G)
    lam, V = np.linalg.eig(sys.A)              # distinct poles (generic)
    coef = (sys.C @ V).ravel() * np.linalg.solve(V, sys.B).ravel()
    horizon = max(40.0 / min(-lam.real), 20.0)
    t = np.concatenate([np.linspace(0.0, 20.0, 20001),
                        np.linspace(20.0, horizon, 200001)[1:]])
    h = np.real(np.exp(np.outer(t, lam)) @ coef)   # h(t) = C exp(At) B
    return float(np.trapezoid(np.abs(h), t))


gain = st.floats(0.2, 20.0)


@settings(max_examples=15, deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(kind=st.sampled_from(sorted(LOOPS)), k1=gain, k2=gain,
       frac=st.floats(0.05, 0.95), l1=gain,
       w=st.lists(st.floats(0.1, 5.0), min_size=2, max_size=2))
def test_stable_gains_keep_loops_bounded(kind, k1, k2, frac, l1, w):
    """Inside the Routh-Hurwitz region (k1, k2 > 0; ki = frac k1 k2 < k1 k2;
    l1 > 0) the loops are linear once a(x) is cancelled, so from rest and
    under |d| <= 1 the response obeys |x1| <= ||h_dx1||_1 (plus 1e-6 for
    the integrator)."""
    loop = LOOPS[kind]
    params = {k: v for k, v in {"k1": k1, "k2": k2, "ki": frac * k1 * k2,
                                "l1": l1}.items() if k in loop.params}
    d = 0.5 * (np.sin(w[0] * T) + np.sign(np.sin(w[1] * T)))
    r = simulate(loop, T, d, fb.initial_state(loop, 0.0, 0.0),
                    params=params)
    x1 = r.outputs["x1"]
    s = ct.tf("s")
    G = {"flc": (s + k2) / (s ** 2 + k2 * s + k1),
         "flc-i": s * (s + k2) / (s ** 3 + k2 * s ** 2 + k1 * s
                                  + frac * k1 * k2),
         "flc-bndo": s * (s + k2 + l1) / ((s ** 2 + k2 * s + k1)
                                          * (s + l1))}[kind]
    assert np.max(np.abs(x1)) <= l1_norm(G) * np.max(np.abs(d)) + 1e-6
