"""The conventional closed loops against the paper's remarks and closed-loop
equations (3), (5), (11), (13); analytic answers stated in each test.

Short runs use ct.input_output_response (conftest.simulate); the long ones
(20 s and more) use `fast`, `flc_blocks.simulate` with RK4 at 1 ms, which
tests/test_simulate.py checks against ct on these loops.
"""

import numpy as np
import pytest
import control as ct

import flc_blocks as fb
from flc_blocks.metrics import settling_time
from conftest import simulate

K1, K2, KI, L1 = 3.0, 5.0, 3.0, 5.0


def fast(loop, T, d):
    """`flc_blocks.simulate` from x(0) = [1, 1], RK4 at 1 ms on the 10 ms
    grid T."""
    return fb.simulate(loop, T, d, fb.initial_state(loop, 1.0, 1.0),
                       substeps=10)


def test_loop_signals():
    for kind in ("flc", "flc-i"):
        loop = fb.closed_loop(kind)
        assert loop.input_labels == ["d"]
        assert loop.output_labels == ["x1", "x2", "u"]
    noisy = fb.closed_loop("flc-bndo", sensor=fb.measurement_noise(2))
    assert noisy.input_labels == ["d", "n1", "n2"]
    assert noisy.output_labels == ["x1", "x2", "u", "dhat"]


def test_flc_steady_state_error_under_constant_d():
    """Remark 1, (3): x1 -> k2 d / k1 under a constant d."""
    T = fb.paper_time(20.0, 0.01)
    resp = fast(fb.closed_loop("flc"), T, 0.5 * np.ones_like(T))
    assert resp.outputs["x1"][-1] == pytest.approx(K2 * 0.5 / K1, rel=1e-6)
    # the same with other gains, to show the formula and not a number
    resp = fast(fb.closed_loop("flc", params={"k1": 8.0, "k2": 3.0}), T,
                0.5 * np.ones_like(T))
    assert resp.outputs["x1"][-1] == pytest.approx(3.0 * 0.5 / 8.0, rel=1e-6)


@pytest.mark.slow
def test_flc_i_removes_step_error_but_settles_slower():
    """Remark 2: FLC-I settles at 0 under the step; nominally it settles
    slower than FLC (2 % settling time from x(0) = [1, 1], d = 0)."""
    T = fb.paper_time(80.0, 0.01)
    d = fb.step(T, 20.0, 0.5)
    r_i = fast(fb.closed_loop("flc-i"), T, d)
    # slowest pole of s^3 + 5 s^2 + 3 s + 3 has real part -0.26: 60 s after
    # the step the error has decayed by exp(-15.6) ~ 2e-7
    assert abs(r_i.outputs["x1"][-1]) < 1e-5
    r = fast(fb.closed_loop("flc"), T, d)
    nominal = T <= 20.0
    ts_flc = settling_time(T[nominal], r.outputs["x1"][nominal], 0.0)
    ts_i = settling_time(T[nominal], r_i.outputs["x1"][nominal], 0.0)
    assert ts_i > 1.5 * ts_flc, (ts_i, ts_flc)


@pytest.mark.slow
def test_flc_bndo_nominal_equals_flc():
    """Remark 3: with d = 0 the BNDO estimate stays 0 and FLC-BNDO is FLC."""
    T = fb.paper_time(20.0, 0.01)
    d = np.zeros_like(T)
    r_b = fast(fb.closed_loop("flc-bndo"), T, d)
    r = fast(fb.closed_loop("flc"), T, d)
    np.testing.assert_allclose(r_b.outputs["x1"], r.outputs["x1"], atol=1e-7)
    assert np.max(np.abs(r_b.outputs["dhat"])) < 1e-7


def test_bndo_error_decays_at_l1():
    """(11): under a constant d, e_d(t) = d exp(-l1 t)."""
    T = fb.paper_time(2.0, 0.001)
    r = simulate(fb.closed_loop("flc-bndo"), T, 0.5 * np.ones_like(T))
    e = 0.5 - r.outputs["dhat"]
    np.testing.assert_allclose(e, 0.5 * np.exp(-L1 * T), atol=1e-6)


@pytest.mark.slow
def test_flc_bndo_paper_scenario():
    """Remarks 3, 4: x1 -> 0 under the step, not under the multi-sine."""
    T = fb.paper_time(60.0, 0.01)
    r = fast(fb.closed_loop("flc-bndo"), T, fb.paper_disturbance(T))
    x1 = r.outputs["x1"]
    assert abs(x1[np.searchsorted(T, 39.99)]) < 1e-4
    # (13) with e_d obeying (10): the multi-sine leaves an error of order
    # (1 + k2/l1)|d'| / k1 ~ 0.1; require it to be clearly non-zero
    assert np.max(np.abs(x1[T >= 45.0])) > 0.05


@pytest.mark.parametrize("k1, k2, ki, l1", [(3.0, 5.0, 3.0, 5.0),
                                             (2.0, 7.0, 1.0, 0.5),
                                             (10.0, 1.5, 4.0, 20.0)])
def test_linearized_poles(k1, k2, ki, l1):
    """Eigenvalues at the origin: roots of s^2 + k2 s + k1 (3),
    s^3 + k2 s^2 + k1 s + ki (5, docs/deviations.md, 'The FLC-I closed
    loop'), (s^2 + k2 s + k1)(s + l1)."""
    cases = {
        "flc": ({"k1": k1, "k2": k2}, [1, k2, k1]),
        "flc-i": ({"k1": k1, "k2": k2, "ki": ki}, [1, k2, k1, ki]),
        "flc-bndo": ({"k1": k1, "k2": k2, "l1": l1},
                     np.polymul([1, k2, k1], [1, l1])),
    }
    for kind, (params, poly) in cases.items():
        loop = fb.closed_loop(kind, params=params)
        x0 = fb.initial_state(loop, 0.0, 0.0)
        lin = ct.linearize(loop, x0, [0.0], copy_names=True)
        assert lin.output_labels == loop.output_labels
        got = np.sort_complex(np.linalg.eigvals(lin.A))
        want = np.sort_complex(np.roots(poly))
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["flc", "flc-i", "flc-bndo"])
def test_discrete_agrees_with_continuous(kind):
    """The 1 ms discrete loops against the continuous one over the paper's
    scenario.  The whole-loop RK4 realization differs by the RK4 error
    (~1e-12) plus the hold of d: the continuous run interpolates d linearly
    between samples, so at the 0.5 step at 20 s the two see inputs whose
    integrals differ by 0.5 dt / 2 = 2.5e-4, which x1' = x2 + d passes on to
    x1 with gain about 1: we require 1.5 x 2.5e-4.  The
    sampled-data loop holds every block's inputs over the step, an O(dt)
    difference: we require 2e-3 (x1 is of order 1).

    The runs are `flc_blocks.simulate`'s (ct's discrete runs step in Python:
    ten minutes for these 60 s); tests/test_simulate.py checks that it
    equals ct on the discrete loops to 1e-12 and on the continuous ones to
    ct's own tolerance."""
    T = fb.paper_time(60.0, 0.001)
    d = fb.paper_disturbance(T)
    def run(loop):
        return fb.simulate(loop, T, d, fb.initial_state(loop, 1.0, 1.0),
                           return_states=True)
    loop = fb.closed_loop(kind)
    rc = run(loop)
    for sampled, tol in ((False, 1.5 * 0.5 * 0.001 / 2), (True, 2e-3)):
        rd = run(fb.sample(loop, 0.001, per_block=sampled))
        assert rd.states.shape == rc.states.shape
        err = np.max(np.abs(rd.outputs["x1"] - rc.outputs["x1"]))
        assert err < tol, (sampled, err)


def test_model_mismatch_plant():
    """A plant differing from the design model: FLC no longer cancels a(x),
    the BNDO loop still removes the step error (the mismatch acts like an
    extra disturbance in the x2 channel only at x != 0)."""
    true = fb.Model(a=lambda x1, x2: -x1 - x2 + 0.3 * np.cos(x1)
                    + np.exp(x1) + 0.2 * x1, b=lambda x1, x2: 1.0)
    loop = fb.closed_loop(fb.controller("flc-bndo"), true)
    assert loop.syslist[0].dynamics(0, [1.0, 0.0], [0.0, 0.0])[1] == \
        pytest.approx(-1 + 0.3 * np.cos(1) + np.e + 0.2)
