"""SMC-DO (`flc_blocks.smc_do`, Yang, Li & Yu 2013): the block against
hand-computed points, the loops against the analytic facts derived in its
docstring (reaching time, sliding dynamics, surface law, no steady-state
error, nominal performance) and their linearization against the analytic
polynomials."""

import math

import control as ct
import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

import flc_blocks as fb
from conftest import simulate as ct_simulate

C, K, PHI, L1 = 1.0, 4.0, 0.1, 5.0            # the defaults, and the BNDO's l1
GAINS = [(1.0, 4.0, 0.1), (2.0, 6.0, 0.05)]   # defaults and another set
DT = 1e-3


def a_paper(x1, x2):
    """a(x) of (55), written out again."""
    return -x1 - x2 + 0.3 * math.cos(x1) + math.exp(x1)


def params(c, k, phi):
    return {"c_s": c, "k_s": k, "phi_s": phi}


# ------------------------------------------------------------ the block


@pytest.mark.parametrize("x1, x2, dhat, sat", [
    (1.0, 1.0, 0.0, 1.0),          # s = 2: saturated
    (-0.3, -0.2, -0.1, -1.0),      # s = -0.9: saturated the other way
    (0.1, 0.0, -0.05, None),       # s = 0.15 (c = 2) inside phi = 0.2
])
def test_block_hand_computed(model, x1, x2, dhat, sat):
    """u = -(a + c (x2 + dhat) + k sat(s/phi)) / b, s = x2 + c x1 + dhat,
    at c = 2, k = 3, phi = 0.2; the sat value computed by hand (0.75 for
    the third point)."""
    c, k, phi = 2.0, 3.0, 0.2
    ctrl = fb.smc_do(model, params=params(c, k, phi))
    s = x2 + c * x1 + dhat
    sat = s / phi if sat is None else sat
    assert abs(sat) <= 1.0
    want = -(a_paper(x1, x2) + c * (x2 + dhat) + k * sat)
    got = ctrl.output(0.0, [], [x1, x2, dhat])[0]
    assert got == pytest.approx(want, rel=1e-14, abs=1e-14)


def test_block_rate_option_and_b(model):
    """rate=True adds dhat_rate to nu; a non-unit b(x) divides it:
    b = 2 + x1, a = x1 x2, at x = (0.5, -0.2), dhat = 0.1, rate 0.7,
    c = 1, k = 4, phi = 0.1: s = 0.4 (saturated),
    u = -(-0.1 + 1 (-0.1) + 0.7 + 4) / 2.5 = -1.8."""
    m = fb.Model(a=lambda x1, x2: x1 * x2, b=lambda x1, x2: 2.0 + x1)
    ctrl = fb.smc_do(m, rate=True)
    assert ctrl.input_labels == ["x1", "x2", "dhat", "dhat_rate"]
    assert ctrl.output(0, [], [0.5, -0.2, 0.1, 0.7])[0] == \
        pytest.approx(-1.8, rel=1e-14)
    plain = fb.smc_do(m)
    assert plain.input_labels == ["x1", "x2", "dhat"]
    assert plain.output(0, [], [0.5, -0.2, 0.1])[0] == \
        pytest.approx(-(-0.1 - 0.1 + 4) / 2.5, rel=1e-14)
    assert dict(plain.params) == {"c_s": 1.0, "k_s": 4.0, "phi_s": 0.1}


def test_block_guards_b():
    """b(x) = 1 - x1 vanishes at x1 = 1: a FloatingPointError naming the
    block, not an infinite input."""
    m = fb.Model(a=lambda x1, x2: 0.0, b=lambda x1, x2: 1.0 - x1)
    ctrl = fb.smc_do(m, name="mine")
    with pytest.raises(FloatingPointError, match="mine.*b\\(x\\) vanishes"):
        ctrl.output(0.0, [], [1.0, 0.0, 0.0])


@pytest.mark.parametrize("kw, error, match", [
    ({"params": {"c_s": 0.0}}, ValueError, "c_s: must be positive"),
    ({"params": {"k_s": -1.0}}, ValueError, "k_s: must be positive"),
    ({"params": {"phi_s": 0.0}}, ValueError, "phi_s: must be positive"),
    ({"params": {"c_s": math.inf}}, ValueError, "c_s: must be finite"),
    ({"params": {"k_s": "4"}}, TypeError, "k_s: expected a real number"),
    ({"params": {"c_s1": 1.0}}, ValueError, "c_s1"),
    ({"rate": 1}, TypeError, "rate: expected True or False"),
])
def test_block_validation(model, kw, error, match):
    with pytest.raises(error, match=match):
        fb.smc_do(model, **kw)


def test_loop_parameters_are_unique_and_named():
    """The SMC's gains do not collide with any other block's parameters."""
    loop = fb.closed_loop("smc-sldo")
    names = [n for s in loop.syslist for n in s.params]
    assert len(names) == len(set(names))
    assert {"c_s", "k_s", "phi_s"} <= set(names)
    with pytest.raises(ValueError, match=r"parameter\(s\) \['k1'\]"):
        fb.closed_loop("smc-do", params={"k1": 3.0})


# ------------------------------------------------------- reaching, sliding


@pytest.mark.parametrize("c, k, phi", GAINS)
def test_reaching_time_and_sliding_rate(c, k, phi):
    """d = 0, x(0) = (1, 1): the BNDO's estimate stays 0, so
    s' = -k sat(s/phi).  From s0 = 1 + c, s falls at the rate k and enters
    the layer at t_r = (s0 - phi)/k, then s = phi exp(-(k/phi)(t - t_r)).
    x1' = -c x1 + s solved in closed form on both pieces; x1 then decays at
    the rate c.  Tolerances: s and x1 to 1e-6 of their start (RK4 at 1 ms
    with the sat kink inside one step), t_r to one step, the rate to 1e-6."""
    loop = fb.closed_loop("smc-do")
    T = fb.paper_time(10.0, DT)
    r = fb.simulate(loop, T, 0.0, fb.initial_state(loop, 1.0, 1.0),
                    params=params(c, k, phi))
    y = r.outputs
    assert np.max(np.abs(y["dhat"])) < 1e-12
    s = y["x2"] + c * y["x1"] + y["dhat"]
    s0, lam = 1.0 + c, k / phi
    t_r = (s0 - phi) / k
    tau = T - t_r
    s_want = np.where(T <= t_r, s0 - k * T, phi * np.exp(-lam * tau))
    np.testing.assert_allclose(s, s_want, rtol=0, atol=1e-6 * s0)
    # x1 on the reaching piece: x1 = A + B t + (1 - A) e^{-ct}
    B = -k / c
    A = (s0 - B) / c
    x1_tr = A + B * t_r + (1 - A) * math.exp(-c * t_r)
    x1_want = np.where(
        T <= t_r, A + B * T + (1 - A) * np.exp(-c * T),
        x1_tr * np.exp(-c * tau)
        + phi * (np.exp(-c * tau) - np.exp(-lam * tau)) / (lam - c))
    np.testing.assert_allclose(y["x1"], x1_want, rtol=0, atol=1e-6)
    t_reach = T[np.argmax(np.abs(s) <= phi)]
    assert t_r - DT <= t_reach <= t_r + DT * (1 + 1e-9)   # within a step
    late = T >= t_r + 20 / lam                # e^{-20}: the s term is gone
    rate = np.polyfit(T[late], np.log(np.abs(y["x1"][late])), 1)[0]
    assert rate == pytest.approx(-c, rel=1e-6)


def _surface_and_law(y, T, d, c, k, phi, rate_term):
    s = y["x2"] + c * y["x1"] + y["dhat"]
    sat = np.clip(s / phi, -1.0, 1.0)
    rhs = c * (d - y["dhat"]) + rate_term - k * sat
    return s, s[0] + cumulative_trapezoid(rhs, T, initial=0.0)


@pytest.mark.parametrize("d, tol", [(0.5, 1e-4), (2.0, 5e-4)])
def test_step_rejected_and_surface_law(d, tol):
    """From rest under a constant d (d = 2 saturates the switching: (c + l1)
    e_d(0) = 12 > k = 4): x1 returns to 0, and s follows
    s' = (c + l1)(d - dhat) - k sat(s/phi) (the BNDO's dhat' = l1 e_d, (9)),
    checked in integral form: s(t) - s(0) against the trapezoidal integral
    of the right side from the simulated signals (its error about
    dt^2/12 |s'''|, ~1e-5 here; tol leaves a margin).  The rate law
    (dhat' dropped) misses by > 0.4, so the check tells the two apart."""
    loop = fb.closed_loop("smc-do")
    T = fb.paper_time(20.0, DT)
    y = fb.simulate(loop, T, d, fb.initial_state(loop, 0.0, 0.0)).outputs
    dhat_rate = L1 * (d - y["dhat"])
    s, s_law = _surface_and_law(y, T, d, C, K, PHI, dhat_rate)
    assert np.max(np.abs(s - s_law)) < tol
    _, s_other = _surface_and_law(y, T, d, C, K, PHI, 0.0)
    assert np.max(np.abs(s - s_other)) > 0.4
    if d > (K / (C + L1)):
        assert np.max(np.abs(s)) > PHI       # it did leave the layer
    # slowest pole -c = -1: after 20 s, e^{-20} ~ 2e-9 of the excursion
    assert abs(y["x1"][-1]) < 1e-7
    assert y["dhat"][-1] == pytest.approx(d, rel=1e-9)


def test_step_inside_layer_is_the_analytic_response():
    """d = 0.5 from rest stays inside the layer (max |s| = 0.056 < phi), so
    x1 is the step response of s (s + c + lam + l1) / ((s + l1)(s + c)
    (s + lam)), by partial fractions: x1 = sum over the poles p of
    0.5 (p + c + lam + l1) / prod_{q != p}(p - q) e^{pt}; 1e-8."""
    loop = fb.closed_loop("smc-do")
    T = fb.paper_time(10.0, DT)
    y = fb.simulate(loop, T, 0.5, fb.initial_state(loop, 0.0, 0.0)).outputs
    lam = K / PHI
    s = y["x2"] + C * y["x1"] + y["dhat"]
    assert np.max(np.abs(s)) < PHI
    poles = np.array([-L1, -C, -lam])
    want = sum(0.5 * (p + C + lam + L1) / np.prod(p - poles[poles != p])
               * np.exp(p * T) for p in poles)
    np.testing.assert_allclose(y["x1"], want, rtol=0, atol=1e-8)


def test_rate_law_with_the_sldo():
    """SMC-SLDO (rate=True, the SLDO's dhat_rate = tau = dhat'): the rate
    term cancels dhat', so s' = c (d - dhat) - k sat(s/phi), checked as
    above (tol 1e-4); the default law's form (with dhat' kept in s') misses
    by > 0.4."""
    loop = fb.closed_loop("smc-sldo")
    T = fb.paper_time(10.0, DT)
    y = fb.simulate(loop, T, 0.5, fb.initial_state(loop, 0.0, 0.0)).outputs
    s, s_law = _surface_and_law(y, T, 0.5, C, K, PHI, 0.0)
    assert np.max(np.abs(s - s_law)) < 1e-4
    _, s_other = _surface_and_law(y, T, 0.5, C, K, PHI, y["dhat_rate"])
    assert np.max(np.abs(s - s_other)) > 0.4


def _smc_without_observer():
    """Plant + SMC with its dhat input open, the conventional SMC of the
    surface x2 + c x1 (dhat given as 0)."""
    model = fb.paper_model()
    return ct.interconnect(
        [fb.plant(model), fb.smc_do(model, name="ctrl")],
        connections=[["plant.u", "ctrl.u"], ["ctrl.x1", "plant.x1"],
                     ["ctrl.x2", "plant.x2"]],
        inplist=[["plant.d"], ["ctrl.dhat"]], inputs=["d", "dhat"],
        outlist=["plant.x1", "plant.x2", "ctrl.u"], outputs=["x1", "x2", "u"])


@pytest.mark.parametrize("kind", fb.PEER_KINDS)
def test_nominal_performance_is_the_disturbance_free_smc(kind):
    """d = 0: the observers' estimates stay 0 and SMC-DO / SMC-SLDO give the
    conventional SMC's response (no observer), to 1e-9."""
    T = fb.paper_time(10.0, DT)
    ref = _smc_without_observer()
    r0 = fb.simulate(ref, T, [0.0, 0.0], fb.initial_state(ref, 1.0, 1.0))
    loop = fb.closed_loop(kind)
    r = fb.simulate(loop, T, 0.0, fb.initial_state(loop, 1.0, 1.0))
    for sig in ("x1", "x2", "u"):
        np.testing.assert_allclose(r.outputs[sig], r0.outputs[sig],
                                   rtol=0, atol=1e-9)
    assert np.max(np.abs(r.outputs["dhat"])) < 1e-12


def test_fast_simulation_matches_input_output_response():
    """Short cross-check: fb.simulate (RK4, 1 ms) against
    ct.input_output_response (RK45, rtol 1e-8) over the reaching phase and
    the start of a step, to 1e-5 of the peak."""
    loop = fb.closed_loop("smc-do")
    T = fb.paper_time(1.5, DT)
    d = fb.step(T, 1.0, 0.5)
    ref = ct_simulate(loop, T, d)
    fast = fb.simulate(loop, T, d, fb.initial_state(loop, 1.0, 1.0))
    peak = np.maximum(1.0, np.abs(ref.outputs).max(axis=1))
    assert np.all(np.abs(fast.outputs - ref.outputs).max(axis=1)
                  < 1e-5 * peak)


# ------------------------------------------------------- linear analysis


def _sorted(z):
    z = np.asarray(z, dtype=complex)
    return z[np.lexsort((z.imag, z.real))]


@pytest.mark.parametrize("c, k, phi", GAINS)
def test_poles_and_disturbance_tf_inside_the_layer(c, k, phi):
    """At the origin s = 0 lies inside the layer, where the law is
    u = -(a + c x2 + c dhat + lam s), lam = k/phi.  With the BNDO
    (e_d' = d' - l1 e_d) the loop is s' = (c + l1) e_d - lam s,
    x1' = -c x1 + s + e_d, so its poles are -c, -lam, -l1 and
    d -> x1 is s (s + c + lam + l1) / ((s + l1)(s + c)(s + lam));
    roots to 1e-6."""
    loop = fb.closed_loop("smc-do")
    P = params(c, k, phi)
    lam = k / phi
    want = _sorted([-c, -lam, -L1])
    np.testing.assert_allclose(_sorted(fb.poles(loop, params=P)), want,
                               rtol=1e-6)
    G = fb.disturbance_tf(loop, params=P)
    np.testing.assert_allclose(_sorted(G.poles()), want, rtol=1e-6)
    zeros = _sorted(G.zeros())
    np.testing.assert_allclose(zeros, _sorted([-(c + lam + L1), 0.0]),
                               rtol=1e-6, atol=1e-6)
    # high-frequency gain: numerator s^2 + ..., over s^3: G s -> 1
    num, den = G.num[0][0], G.den[0][0]
    assert num[0] / den[0] == pytest.approx(1.0, rel=1e-6)


@pytest.mark.parametrize("c, k, phi", GAINS)
def test_inside_the_layer_smc_is_flc_with_k1_c_lam_k2_c_plus_lam(c, k, phi):
    """Inside the layer SMC-DO is FLC-BNDO (12) and SMC-SLDO is FLC-SLDO
    (53) with k1 = c lam, k2 = c + lam: the same poles (1e-6)."""
    lam = k / phi
    flc_gains = {"k1": c * lam, "k2": c + lam}
    for smc, flc in (("smc-do", "flc-bndo"), ("smc-sldo", "flc-sldo")):
        got = fb.poles(fb.closed_loop(smc), params=params(c, k, phi))
        want = fb.poles(fb.closed_loop(flc), params=flc_gains)
        np.testing.assert_allclose(_sorted(got), _sorted(want), rtol=1e-6,
                                   atol=1e-6)
