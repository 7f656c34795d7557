"""The derivative realizations of flc_blocks.derivatives, alone and in loops.

Alone: against inputs whose derivatives are known (polynomials, sines) and
against the error dynamics derived from the gains.  In the loop: the
linearized FLC-SLDO against polynomials derived by hand, and runs of the
discrete (1 ms) and sampled-data loops."""

import numpy as np
import pytest
import control as ct

import flc_blocks as fb
from flc_blocks.derivatives import (hodo, hodo_polynomial,
                                    levant_differentiator,
                                    levant_layer_polynomial)
from flc_blocks.simulate import simulate

K1, K2, L1, ETA = 3.0, 5.0, 5.0, 10.0
FINE = 1e-4      # grid of the tests alone: the input's linear interpolation
LATE = 5.0       # between samples is then 100x smaller than at 1 ms


def sldo_loop(kind, value, *, dt=0, sampled=False, h=0.01, tau_lag=0.01):
    """FLC-SLDO (the paper's gains, the T2NFS) with the derivative
    realization ``kind`` tuned to ``value`` as the design's ``front``: the
    filter (wf), Levant's (L), the HODO in front (wo); discretized at
    ``dt`` as one block, or block by block (``sampled``)."""
    front = {"filter": lambda: fb.differentiator(params={"wf": value}),
             "levant": lambda: levant_differentiator(params={"L": value,
                                                             "h": h}),
             "hodo": lambda: hodo(fb.paper_model(), value,
                                  params={"tau_lag": tau_lag})}[kind]()
    loop = fb.closed_loop(fb.controller("flc-sldo", front=front))
    return fb.sample(loop, dt, per_block=sampled) if dt else loop


def levant_run(v, T, L=10.0, h=0.01):
    return simulate(levant_differentiator(params={"L": L, "h": h}), T, v,
                    [0.0, 0.0, 0.0])


# ------------------------------------------------------------------ Levant


def test_levant_exact_on_a_parabola():
    """v = 0.3 + 0.2 t - 0.1 t^2 (v''' = 0), from z = 0: after the finite
    convergence and inside the boundary layers the differentiator is linear
    and exact for quadratics, xi1 = v' to 1e-9.  xi2 = nu1 carries the
    layers' gain (lambda1 lambda2 / h^2 = 3e4 at h = 0.01) times the
    interpolation error of v between the 0.1 ms samples (0.1 dt^2 / 8 =
    1.25e-10): bound 1e-5."""
    T = np.arange(0.0, 8.0, FINE)
    r = levant_run(0.3 + 0.2 * T - 0.1 * T ** 2, T)
    late = T > LATE
    assert np.abs(r.outputs["xi1"] - (0.2 - 0.2 * T))[late].max() < 1e-9
    assert np.abs(r.outputs["xi2"] + 0.2)[late].max() < 1e-5


@pytest.mark.parametrize("h", [0.02, 0.01])
def test_levant_sine_error_is_the_layers_analytic_one(h):
    """v = A sin(w t) with |v'''| = A w^3 = 1.69 <= L = 10.  In steady state
    the states stay inside the layers, where the error of z1 is
    -s^3 (s + lambda2/h) / P(s) applied to v, P the layer polynomial:
    amplitude A w^3 |jw + lambda2/h| / |P(jw)| (about A w^3 h^2 /
    (lambda0 lambda1), O(L h^2)).  The largest error over 5-8 s equals it
    to 1 %; xi2 = z1' stays below w times it (the same error
    differentiated) plus 5 %."""
    A, w = 0.5, 1.5
    T = np.arange(0.0, 8.0, FINE)
    r = levant_run(A * np.sin(w * T), T, h=h)
    late = T > LATE
    P = levant_layer_polynomial(h)
    s = 1j * w
    amp = A * abs(s ** 3 * (s + P[1]) / np.polyval(P, s))
    e1 = np.abs(r.outputs["xi1"] - A * w * np.cos(w * T))[late].max()
    e2 = np.abs(r.outputs["xi2"] + A * w * w * np.sin(w * T))[late].max()
    assert e1 == pytest.approx(amp, rel=1e-2)
    assert e2 <= 1.05 * w * amp


def test_levant_layer_polynomial_is_hurwitz_and_scales():
    """The roots of the layer polynomial are those at h = 1 divided by h."""
    r1 = np.sort_complex(np.roots(levant_layer_polynomial(1.0)))
    r = np.sort_complex(np.roots(levant_layer_polynomial(0.01)))
    assert np.all(r1.real < 0)
    np.testing.assert_allclose(r, r1 / 0.01, rtol=1e-9)


def test_levant_converges_from_far_in_finite_time():
    """A large initial error (v(0) = 2, v'(0) = 3, z = 0), L = 100 >= |v'''|
    = 0.5 * 27 = 13.5: Levant's nonlinear terms bring the errors into the
    layers; from 2 s on xi1's error is the layers' steady one, at most its
    analytic amplitude (as in the sine test, 8e-4 here) plus 5 %."""
    A, w, h = 0.5, 3.0, 0.01
    T = np.arange(0.0, 3.0, FINE)
    v = 2.0 + A * np.sin(w * T) + 1.5 * T
    r = levant_run(v, T, L=100.0, h=h)
    e1 = np.abs(r.outputs["xi1"] - (1.5 + A * w * np.cos(w * T)))
    P, s = levant_layer_polynomial(h), 1j * w
    amp = A * abs(s ** 3 * (s + P[1]) / np.polyval(P, s))
    assert e1[0] == pytest.approx(3.0)
    assert e1[T > 2.0].max() <= 1.05 * amp


def test_levant_discrete_1ms_is_stable():
    """The discrete realization at the paper's 1 ms (RK4, input held) of a
    sine: bounded, and xi1 off by at most the half-sample delay of the
    held input, w^2 A dt / 2 = 5.6e-4, plus the layers' error, < 1e-3."""
    A, w, dt = 0.5, 1.5, 1e-3
    T = np.arange(0.0, 10.0, dt)
    diff = levant_differentiator(params={"L": 10.0, "h": 0.01}, dt=dt)
    r = simulate(diff, T, A * np.sin(w * T), [0.0, 0.0, 0.0])
    late = T > LATE
    e1 = np.abs(r.outputs["xi1"] - A * w * np.cos(w * T))[late].max()
    assert e1 < 1e-3


def test_levant_bad_arguments():
    with pytest.raises(ValueError, match="^L: must be positive"):
        levant_differentiator(params={"L": 0.0})
    with pytest.raises(ValueError, match="^h: must be positive"):
        levant_differentiator(params={"L": 1.0, "h": -1.0})
    with pytest.raises(ValueError, match="^lam1: must be positive"):
        levant_differentiator(params={"L": 1.0, "lam1": -1.5})
    with pytest.raises(TypeError, match="^lam0: expected a real number"):
        levant_differentiator(params={"lam0": "1.1"})


def levant_loop_quartic(L, h, l1=L1, eta=ETA):
    """The SLDO's fast loop with Levant inside its layers (xi1 = z1, xi2 =
    z1', v = dhat_BN, v' = l1 (d - dhat_SL), dhat_SL' = xi1 + eta xi2):
    s P(s) + l1 (1 + eta s)(a1 s + a0), P = levant_layer_polynomial."""
    P = levant_layer_polynomial(h)
    return np.polyadd(np.polymul([1.0, 0.0], P),
                      l1 * np.polymul([eta, 1.0], [P[2], P[3]]))


def test_levant_in_the_sldo_linearized():
    """FLC-SLDO with Levant's differentiator linearized at the origin
    (inside the layers; learning off, alpha = 1e-12): its nonzero poles
    are the roots of (s^2 + k2 s + k1) and of the quartic above, to 1e-6.
    The zero poles: the learner's states and the level of dhat_BN."""
    loop = sldo_loop("levant", 30.0, h=0.01)
    lam = fb.poles(loop, params={"alpha": 1e-12})
    lam = np.sort_complex(lam[np.abs(lam) > 1e-6])
    want = np.sort_complex(np.concatenate([
        np.roots([1.0, K2, K1]), np.roots(levant_loop_quartic(30.0, 0.01))]))
    np.testing.assert_allclose(lam, want, rtol=1e-6)
    assert np.all(want.real < 0)


def test_levant_through_z2_would_be_unstable():
    """The docstring's reason for xi2 = nu1: with xi2 = z2 instead the same
    loop, s^2 P + l1 ((a1 + eta a0) s^2 + a0 s) divided by s, has roots in
    the right half-plane (near +204 +- 486j at h = 0.01)."""
    P = levant_layer_polynomial(0.01)
    q = np.polyadd(np.polymul([1.0, 0.0], P),
                   L1 * np.array([P[2] + ETA * P[3], P[3]]))
    r = np.roots(q)
    assert r.real.max() == pytest.approx(203.69, rel=1e-3)


# -------------------------------------------------------------------- HODO


def test_hodo_error_polynomial_from_gains():
    """The z-part of the HODO's state matrix, [[-a0, 1, 0], [-a1, 0, 1],
    [-a2, 0, 0]] (held inputs), has the characteristic polynomial
    s^3 + a0 s^2 + a1 s + a2 = (s + wo)^3; w's pole is -1/tau_lag."""
    obs = hodo(fb.paper_model(), 7.0, params={"tau_lag": 0.02})
    lin = ct.linearize(obs, np.zeros(4), np.zeros(5))
    np.testing.assert_allclose(np.poly(lin.A[:3, :3]), hodo_polynomial(7.0),
                               rtol=1e-9)
    assert lin.A[3, 3] == pytest.approx(-50.0)


def plant_and_hodo(wo, d_of_t, T):
    """The plant under FLC (2) (any input would do: the HODO's error
    dynamics do not depend on it) with the HODO reading it, from x = (0.2,
    -0.1) and estimates 0; RK4 at 1 ms (local error ~ (wo dt)^5 / 120)."""
    model = fb.paper_model()
    blocks = [fb.plant(model), hodo(model, wo, name="front"),
              fb.flc(model, params={"k1": K1, "k2": K2}, name="ctrl")]
    loop = ct.interconnect(
        blocks, connections=[["plant.u", "ctrl.u"], ["ctrl.x1", "plant.x1"],
                             ["ctrl.x2", "plant.x2"],
                             ["front.x1", "plant.x1"],
                             ["front.x2", "plant.x2"],
                             ["front.u", "ctrl.u"]],
        inplist=[["plant.d"]], inputs=["d"],
        outlist=["front.dhat0", "front.dhat1", "front.dhat2"],
        outputs=["d0", "d1", "d2"], check_unused=False)
    return simulate(loop, T, d_of_t(T), fb.initial_state(loop, 0.2, -0.1))


def test_hodo_constant_disturbance_transient_is_analytic():
    """d = 0.5 from estimates 0: E0(s) = s^2 e0(0) / (s + wo)^3, i.e.
    d - dhat0 = 0.5 e^{-wo t} (1 - 2 wo t + (wo t)^2 / 2), to 1e-6."""
    wo = 4.0
    T = fb.paper_time(3.0)
    r = plant_and_hodo(wo, lambda t: 0.5 * np.ones_like(t), T)
    x = wo * T
    want = 0.5 - 0.5 * np.exp(-x) * (1 - 2 * x + x * x / 2)
    np.testing.assert_allclose(r.outputs["d0"], want, atol=1e-6)


def test_hodo_exact_for_a_quadratic_disturbance():
    """d = 0.2 + 0.1 t - 0.05 t^2 (d''' = 0, the model of the expansion):
    after the transient (wo = 10, 3 s) dhat0, dhat1, dhat2 equal d, d', d''
    to 1e-6."""
    T = fb.paper_time(3.0)
    r = plant_and_hodo(10.0, lambda t: 0.2 + 0.1 * t - 0.05 * t * t, T)
    t = T[-1]
    np.testing.assert_allclose(
        [r.outputs["d0"][-1], r.outputs["d1"][-1], r.outputs["d2"][-1]],
        [0.2 + 0.1 * t - 0.05 * t * t, 0.1 - 0.1 * t, -0.1], atol=1e-6)


def test_hodo_bad_gains():
    with pytest.raises(ValueError, match="Hurwitz"):
        hodo(fb.paper_model(), params={"a0": 1.0, "a1": 1.0, "a2": 2.0})
    with pytest.raises(ValueError, match="wo"):
        hodo(fb.paper_model(), 0.0)


def hodo_sldo_polynomial(wo, T_n, k1=K1, k2=K2, l1=L1, eta=ETA):
    """(s^2 + k2 s + k1)(s + wo)^3 (s + l1/(1 + eta l1))(s + 1/T_n): the
    estimation errors of the HODO are autonomous, the SLDO's estimate then
    obeys (43) with tau_n = 0, and w only follows tau_n."""
    return np.polymul(np.polymul([1.0, k2, k1], hodo_polynomial(wo)),
                      np.polymul([1.0, l1 / (1 + eta * l1)], [1.0, 1 / T_n]))


def test_hodo_in_the_sldo_poles():
    """FLC-SLDO with the HODO in front, linearized at the origin (learning
    off, alpha = 1e-12): the nonzero poles are the roots of the polynomial
    above (to 1e-5: the triple root -wo is only resolved to about
    (1e-15)^(1/3) relative, so it is compared through the polynomial)."""
    wo, T_n = 8.0, 0.01
    loop = sldo_loop("hodo", wo, tau_lag=T_n)
    lam = fb.poles(loop, params={"alpha": 1e-12})
    lam = lam[np.abs(lam) > 1e-6]
    want = hodo_sldo_polynomial(wo, T_n)
    np.testing.assert_allclose(np.real(np.poly(lam)), want, rtol=1e-5)


def test_hodo_in_the_sldo_disturbance_tf():
    """d -> x1 of the linearized loop against the derived transfer function:
    dhat0 = (a0 s^2 + a1 s + a2)/P d, dhat1 = s (a1 s + a2)/P d,
    ((1 + eta l1) s + l1) dhat_SL = l1 dhat0 + eta l1 dhat1, and (54),
    x1 = (s + k2)/(s^2 + k2 s + k1) (d - dhat_SL); at 0.5 and 1.5 rad/s,
    to 1e-6."""
    wo = 8.0
    G = fb.disturbance_tf(sldo_loop("hodo", wo), params={"alpha": 1e-12})
    P = hodo_polynomial(wo)
    a0, a1, a2 = P[1:]
    for w in (0.5, 1.5):
        s = 1j * w
        H0 = (a0 * s * s + a1 * s + a2) / np.polyval(P, s)
        H1 = s * (a1 * s + a2) / np.polyval(P, s)
        D = (L1 * H0 + ETA * L1 * H1) / ((1 + ETA * L1) * s + L1)
        want = (s + K2) / (s * s + K2 * s + K1) * (1 - D)
        assert complex(G(s)) == pytest.approx(want, rel=1e-6)


# ---------------------------------------------------------- in the SLDO


def test_sldo_rejects_a_mismatched_front():
    model = fb.paper_model()
    with pytest.raises(ValueError, match="front"):
        fb.sldo(model, front=fb.bndo(model))
    with pytest.raises(ValueError, match="front"):
        fb.sldo(model, front=hodo(model), innovation="bndo")


def test_default_derivative_is_the_papers_filter():
    """sldo() is sldo(front=differentiator(wf=50, zeta=0.7)), the BNDO (7)
    and the filter, and sldo(front=hodo(model)) is sldo(front=hodo(model,
    50)): the same states and, at a point, the same rates and outputs."""
    model = fb.paper_model()
    pairs = [(fb.sldo(model),
              fb.sldo(model, front=fb.differentiator(
                  params={"wf": 50.0, "zeta": 0.7}))),
             (fb.sldo(model, front=hodo(model)),
              fb.sldo(model, front=hodo(model, 50.0)))]
    u = [0.1, -0.2, 0.3]
    for a, b in pairs:
        assert a.state_labels == b.state_labels
        x = np.linspace(-0.3, 0.4, a.nstates)
        np.testing.assert_array_equal(a.dynamics(0, x, u),
                                      b.dynamics(0, x, u))
        np.testing.assert_array_equal(a.output(0, x, u), b.output(0, x, u))
    assert pairs[0][0].state_labels[0] == "bndo_p"
    assert "dhat_bn" in pairs[0][0].output_labels
    assert pairs[1][0].state_labels[0] == "front_z0"
    assert "dhat0" in pairs[1][0].output_labels
    assert "dhat_bn" not in pairs[1][0].output_labels


def test_sldo_refuses_another_realizations_tuning():
    """A parameter of a front the SLDO does not hold is refused, naming
    it: the HODO's bandwidth wo (a design parameter of hodo(model, wo)), the
    filter's wf, zeta and the BNDO's l2 beside the HODO."""
    model = fb.paper_model()
    with pytest.raises(ValueError, match=r"no parameter\(s\) \['wo'\]"):
        fb.sldo(model, params={"wo": 20.0})
    for bad in ("wf", "zeta", "l2"):
        with pytest.raises(ValueError,
                           match=rf"no parameter\(s\) \['{bad}'\]"):
            fb.sldo(model, front=hodo(model), params={bad: 1.0})
    with pytest.raises(TypeError, match="front: expected a block"):
        fb.sldo(model, front="spline")
    assert fb.sldo(model, front=hodo(model, 20.0)).params["a2"] == \
        8000.0                                              # wo^3


def late_max(loop, T, d, late):
    r = simulate(loop, T, d, fb.initial_state(loop, 1.0, 1.0))
    assert np.all(np.isfinite(r.outputs["x1"]))
    return np.abs(r.outputs["x1"][late]).max()


@pytest.fixture(scope="module")
def short_scenario():
    """The scenario on 30 s (step at 10 s, multi-sine from 20 s); late
    window 25-30 s."""
    from flc_blocks.reproduce import scenario
    T, d = scenario(fb.Study(t_end=30.0))
    return T, d, T >= 25.0


@pytest.mark.slow
@pytest.mark.parametrize("kind, value", [("levant", 30.0), ("hodo", 20.0)])
def test_discrete_loop_at_1ms(kind, value, short_scenario):
    """The discrete loop at 1 ms (one RK4 step of the whole loop): no
    divergence, noise-free late max |x1| within 3x of the continuous
    loop's."""
    T, d, late = short_scenario
    a = late_max(sldo_loop(kind, value, dt=1e-3), T, d, late)
    assert a < 3 * late_max(sldo_loop(kind, value), T, d, late)


@pytest.mark.slow
def test_sampled_loop_at_1ms(short_scenario):
    """The sampled-data loop at 1 ms (each block on its own, observers see
    held samples).  The filter's SLDO differentiates the staircase of
    dhat_BN and x1 creeps back (late max |x1| 0.34 over 25-30 s, measured);
    the HODO forms no derivative and stays within 3x of its continuous
    loop (measured 0.0035); Levant's does not diverge (measured 0.89 at
    L = 30: it is no cure for the staircase)."""
    T, d, late = short_scenario
    filt = late_max(sldo_loop("filter", 50.0, dt=1e-3, sampled=True), T, d,
                    late)
    ho = late_max(sldo_loop("hodo", 20.0, dt=1e-3, sampled=True), T, d, late)
    assert ho < 3 * late_max(sldo_loop("hodo", 20.0), T, d, late)
    assert ho < filt / 10
    late_max(sldo_loop("levant", 30.0, dt=1e-3, sampled=True), T, d, late)
