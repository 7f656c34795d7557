"""The SLDO and FLC-SLDO against the paper's claims and error dynamics.

Long runs use `flc_blocks.simulate` (the same blocks, fused); tests/
test_simulate.py checks it against ct.input_output_response."""

import numpy as np
import pytest
import control as ct

import flc_blocks as fb
from flc_blocks.simulate import simulate

K1, K2, L1, ETA = 3.0, 5.0, 5.0, 10.0
SLOW = L1 / (1 + ETA * L1)     # the SLDO's error pole, (43): about 0.098


def run(kind, T, d, dt=0, innovation="sldo", **params):
    """The loop of ``kind`` with the parameters given (discretized at
    ``dt`` > 0) from x(0) = (1, 1)."""
    loop = fb.closed_loop(fb.controller(kind, innovation=innovation,
                                        params=params))
    loop = fb.sample(loop, dt) if dt else loop
    return simulate(loop, T, d, fb.initial_state(loop, 1.0, 1.0),
                    return_states=True)


@pytest.fixture(scope="module")
def scenario():
    T = fb.paper_time()
    d = fb.paper_disturbance(T)
    return T, d, {k: run(k, T, d) for k in ("flc-bndo", "flc-sldo")}


def test_conventional_law_and_surface():
    """(17) tau_c = xi1 + eta xi2 and (26) s = tau_c + xi2 / l1."""
    law = fb.conventional_law(params={"eta": 10.0, "l1": 5.0})
    np.testing.assert_allclose(law.output(0, [], [0.3, -0.2]),
                               [0.3 - 2.0, 0.3 - 2.0 - 0.04])


def test_differentiator_transfer():
    """xi1 = s F v, xi2 = s^2 F v with F = wf^2/(s^2 + 2 zeta wf s + wf^2):
    the linearization's transfer functions, at 1 and 10 rad/s, to 1e-9."""
    wf, zeta = 50.0, 0.7
    G = ct.ss2tf(ct.linearize(fb.differentiator(params={"wf": wf,
                                                        "zeta": zeta}),
                              [0, 0], [0]))
    for w in (1.0, 10.0):
        s = 1j * w
        F = wf ** 2 / (s ** 2 + 2 * zeta * wf * s + wf ** 2)
        got = G(s).ravel()
        np.testing.assert_allclose(got, [s * F, s ** 2 * F], rtol=1e-9)


def test_sldo_error_dynamics_eq_43():
    """docs/deviations.md, 'The BNDO inside the SLDO': with the SLDO's
    estimate in the BNDO's innovation the error obeys (43), (1 + eta l1) e' = -l1 e + tau_n + d'.  Under a constant
    d and with learning nearly off (alpha = 1e-9, so tau_n ~ 0), after the
    filter's transient e decays as exp(-l1 t / (1 + eta l1)).  Tolerance 1 %
    of the decay ratio (the filter at wf = 50 rad/s is not ideal)."""
    T = fb.paper_time(20.0)
    r = run("flc-sldo", T, 0.5 * np.ones_like(T), alpha=1e-9)
    e = 0.5 - r.outputs["dhat"]
    i5, i15 = np.searchsorted(T, [5.0, 15.0])
    assert e[i15] / e[i5] == pytest.approx(np.exp(-SLOW * 10.0), rel=1e-2)
    # most of the step is taken at once: e ~ 0.5 / (1 + eta l1) right after
    assert e[np.searchsorted(T, 0.5)] == pytest.approx(
        0.5 / (1 + ETA * L1) * np.exp(-SLOW * 0.5), rel=0.05)


def test_literal_reading_jumps():
    """The literal reading (innovation='bndo', which needs a BNDO, so with
    the filter) makes dhat_SL = dhat_BN +
    eta dhat_BN' - int tau_n: the 0.5 step gives an estimate peak of order
    eta l1 0.5 = 25 (filtered), contradicting the paper (docs/deviations.md,
    'The BNDO inside the SLDO')."""
    T = fb.paper_time(2.0)
    d = fb.step(T, 0.5, 0.5)
    lit = run("flc-sldo", T, d, innovation="bndo")
    ours = run("flc-sldo", T, d)
    assert np.max(lit.outputs["dhat"]) > 10.0
    assert np.max(ours.outputs["dhat"]) < 1.0
    assert np.max(run("flc-sldo", T, d).outputs["dhat"]) < 1.0   # observer


def test_nominal_equals_flc():
    """Remark 5: with d = 0 the SLDO's error stays 0, sgn(0) = 0 stops the
    learning, and FLC-SLDO is FLC (to the integrator's rounding)."""
    T = fb.paper_time(20.0)
    d = np.zeros_like(T)
    r = run("flc-sldo", T, d)
    r0 = run("flc", T, d)
    np.testing.assert_allclose(r.outputs["x1"], r0.outputs["x1"], atol=1e-10)
    assert np.max(np.abs(r.outputs["dhat"])) < 1e-10


def test_states_finite_and_guards_reported(scenario):
    """Every state finite over the paper's scenario, continuous and 1 ms
    discrete; the guards' activity is reported (guard_time in [0, 60])."""
    T, d, resp = scenario
    r = resp["flc-sldo"]
    assert np.all(np.isfinite(r.states))
    gt = r.outputs["guard_time"][-1]
    assert 0.0 <= gt <= 60.0
    rd = run("flc-sldo", T, d, dt=0.001)
    assert np.all(np.isfinite(rd.states))
    # the whole-loop RK4 realization equals the continuous one up to the
    # hold of d at its jumps, 0.5 dt / 2 (see tests/test_loops.py)
    assert np.max(np.abs(rd.outputs["x1"] - r.outputs["x1"])) < 3.75e-4


def test_step_then_multisine_against_bndo(scenario):
    """Section 4: the peak |x1| after the step is below FLC-BNDO's; under the
    multi-sine (45-60 s) max |x1| is at most a fifth of FLC-BNDO's."""
    T, d, resp = scenario
    x_sl, x_bn = resp["flc-sldo"].outputs["x1"], resp["flc-bndo"].outputs["x1"]
    step = (T >= 20) & (T < 40)
    assert np.max(np.abs(x_sl[step])) < np.max(np.abs(x_bn[step]))
    late = T >= 45
    assert np.max(np.abs(x_sl[late])) <= np.max(np.abs(x_bn[late])) / 5


def test_step_settles_at_observer_rate():
    """x1 settles at 0 after the step, at the SLDO's slow error pole: under
    (54) x1 ~ k2 e / k1 once the fast modes are gone, and e decays as
    exp(-SLOW t).  A step held for 80 s leaves |x1| < 1e-4 (analytic:
    0.012 exp(-0.098 * 75) ~ 8e-6)."""
    T = fb.paper_time(100.0)
    r = run("flc-sldo", T, fb.step(T, 20.0, 0.5))
    x1 = r.outputs["x1"]
    assert abs(x1[-1]) < 1e-4
    i40, i60 = np.searchsorted(T, [40.0, 60.0])
    assert x1[i60] / x1[i40] == pytest.approx(np.exp(-SLOW * 20), rel=0.1)


def _a0(x1, x2):
    return 0.0


def _b1(x1, x2):
    return 1.0


def test_scaled_learner_of_unit_scales_is_the_paper():
    """``scaled_learner`` with every scale 1 divides and multiplies by 1.0,
    exact in floating point: the paper's FLC-SLDO bit for bit (10 s of
    its scenario)."""
    T = fb.paper_time(10.0)
    d = fb.paper_disturbance(T)
    a = fb.closed_loop("flc-sldo")
    b = fb.closed_loop(fb.controller("flc-sldo",
                                     learner=fb.scaled_learner()))
    assert {"xi1_scale", "xi2_scale", "tau_scale"} <= set(b.params)
    ra = simulate(a, T, d, fb.initial_state(a, 1.0, 1.0))
    rb = simulate(b, T, d, fb.initial_state(b, 1.0, 1.0))
    np.testing.assert_array_equal(ra.outputs, rb.outputs)


def test_scaled_learner_maps_the_paper_design_to_another_scale():
    """Time and amplitude scaling (`flc_blocks.sldo.scaled_learner`): on a
    double integrator (a = 0, b = 1), d_S(t) = A d(sigma t) with the rates
    times sigma (k1 sigma^2, k2, l1, wf, alpha sigma), eta / sigma, and the
    learner's scales S1 = A sigma, S2 = A sigma^2, S_tau = A sigma, gives
    x1_S(t) = (A / sigma) x1(sigma t), u_S = A sigma u, dhat_S = A dhat and
    tau_n,S = A sigma tau_n, learner included, on the RK4 grids h and
    h / sigma (the same steps in scaled time); 1e-9 of each signal's peak
    (rounding only).  Without the scales (the paper's learner at alpha
    sigma^2 A, sgn_delta sigma A) the learner is not the paper's: its
    tau_n misses the map by more than 10 % of its peak (23 % measured)."""
    A, sigma = 40.0, 6.0
    model = fb.Model(a=_a0, b=_b1)
    T = fb.paper_time(30.0)
    d = fb.step(T, 5.0, 0.5, until=15.0) + fb.multisine(T, start=15.0)
    base = dict(k1=3.0, k2=5.0, l1=5.0, eta=10.0, wf=50.0, alpha=0.03)
    paper = fb.closed_loop("flc-sldo", model, params=base)
    P = simulate(paper, T, d, fb.initial_state(paper, 1.0, 1.0))
    scaled = dict(k1=3.0 * sigma ** 2, k2=5.0 * sigma, l1=5.0 * sigma,
                  eta=10.0 / sigma, wf=50.0 * sigma)
    runs = {}
    for name, extra in (("scaled", dict(
            alpha=0.03 * sigma, xi1_scale=A * sigma,
            xi2_scale=A * sigma ** 2, tau_scale=A * sigma)),
            ("unscaled", dict(alpha=0.03 * sigma ** 2 * A,
                              sgn_delta=0.05 * sigma * A))):
        learner = fb.scaled_learner() if name == "scaled" else None
        loop = fb.closed_loop(fb.controller("flc-sldo", model,
                                            learner=learner,
                                            params=scaled | extra))
        runs[name] = simulate(loop, T / sigma, A * d, fb.initial_state(
            loop, A / sigma, A), substeps=1)
    factor = {"x1": A / sigma, "u": A * sigma, "dhat": A,
              "tau_n": A * sigma}
    S = runs["scaled"]
    for k, f in factor.items():
        want = f * P.outputs[k]
        np.testing.assert_allclose(S.outputs[k], want,
                                   atol=1e-9 * np.abs(want).max(), rtol=0)
    U = runs["unscaled"]
    want = factor["tau_n"] * P.outputs["tau_n"]
    assert np.abs(U.outputs["tau_n"] - want).max() > 0.1 * np.abs(want).max()
