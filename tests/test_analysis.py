"""Linear analysis of the closed loops against the paper's closed-loop
equations (3), (5) corrected (docs/deviations.md, 'The FLC-I closed loop'),
(10) with (13), their analytic
equilibria, DC gains and Routh-Hurwitz conditions, and against simulation.

Tolerances.  The conventional loops are linear once the feedback-linearizing
law cancels a(x), so a forward-difference linearization (step 1e-6) is exact
up to rounding, about 1e-16 / 1e-6 = 1e-10 relative to the gains: 1e-6
relative (the issue's requirement) for poles and coefficients, 1e-8 for DC
gains.  Simulations use rtol 1e-8 (conftest.simulate).
"""

import warnings

import numpy as np
import pytest
import control as ct

import flc_blocks as fb
from flc_blocks.analysis import held_states

PAPER = {"k1": 3.0, "k2": 5.0, "ki": 3.0, "l1": 5.0}
# complex poles; fast and slow; FLC-I unstable (k1 k2 = 1.5 < ki = 3).
# Distinct roots only: a multiple root moves by sqrt(rounding).
OTHERS = [{"k1": 8.0, "k2": 2.0, "ki": 1.0, "l1": 0.5},
          {"k1": 0.4, "k2": 7.0, "ki": 2.0, "l1": 20.0},
          {"k1": 1.0, "k2": 1.5, "ki": 3.0, "l1": 2.0}]
KINDS = ("flc", "flc-i", "flc-bndo")


def loop_for(kind, g):
    """closed_loop with those of the gains ``g`` that ``kind`` takes."""
    p = {"k1": g["k1"], "k2": g["k2"]}
    if kind == "flc-i":
        p["ki"] = g["ki"]
    if kind == "flc-bndo":
        p["l1"] = g["l1"]
    return fb.closed_loop(kind, params=p)


def sldo_loop(kind, p):
    """The loop of an SLDO kind with the parameters of ``p`` and the
    T2NFS's structure (``type2``, ``n_mf``) where ``p`` gives it."""
    p = dict(p)
    structure = {k: p.pop(k) for k in ("type2", "n_mf") if k in p}
    learner = fb.t2nfs(**structure) if structure else None
    return fb.closed_loop(fb.controller(kind, learner=learner, params=p))


def assert_same_roots(actual, expected, rtol):
    """Each expected root has a computed one within rtol * |root|."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    assert actual.shape == expected.shape
    for r in expected:
        assert np.min(np.abs(actual - r)) <= rtol * abs(r), (actual, expected)


def steady_phasors(t, y, ws):
    """Complex amplitudes Y_k of y ~ c + sum_k Im(Y_k e^{j w_k t}), least
    squares."""
    M = np.column_stack([np.ones_like(t)] + [f(w * t) for w in ws
                                              for f in (np.sin, np.cos)])
    coef = np.linalg.lstsq(M, y, rcond=None)[0]
    return coef[1::2] + 1j * coef[2::2]


@pytest.mark.parametrize("gains", [PAPER] + OTHERS)
@pytest.mark.parametrize("kind", KINDS)
def test_poles_are_roots_of_paper_polynomial(kind, gains):
    """Eigenvalues of the linearization at the origin = roots of the paper's
    characteristic polynomial, 1e-6 relative; the whole equation (both
    sides) computed from the blocks equals the paper's, 1e-6 relative to
    its largest coefficient."""
    loop = loop_for(kind, gains)
    paper = fb.paper_equation(kind, gains)
    assert_same_roots(fb.poles(loop), np.roots(paper.den), 1e-6)
    ours = fb.closed_loop_equation(loop)
    scale = np.max(np.abs(paper.den))
    np.testing.assert_allclose(ours.den, paper.den, rtol=0, atol=1e-6 * scale)
    np.testing.assert_allclose(ours.num, paper.num, rtol=0, atol=1e-6 * scale)


def test_gain_change_moves_poles_without_rebuilding():
    """poles(loop, params=...) equals the poles of a loop built with that
    gain: the FLC's s^2 + k2 s + k1 with k1 = 8, k2 = 5 (1e-6 relative)."""
    loop = fb.closed_loop("flc")
    assert_same_roots(fb.poles(loop, params={"k1": 8.0}),
                      np.roots([1.0, 5.0, 8.0]), 1e-6)
    assert_same_roots(fb.poles(loop), np.roots([1.0, 5.0, 3.0]), 1e-6)


def test_paper_equation_takes_params_only():
    """The gains by name through params= (the paper's by default); an
    unknown name a ValueError, an unknown keyword a TypeError, the 0.1
    keywords a DeprecationWarning with the same equation."""
    assert str(fb.paper_equation("flc", {"k1": 4.0})) == \
        "x1'' + 5 x1' + 4 x1 = d' + 5 d"
    with pytest.raises(ValueError, match="params: .*'wf'"):
        fb.paper_equation("flc", {"wf": 1.0})
    with pytest.raises(TypeError, match="unexpected keyword"):
        fb.paper_equation("flc", kk=1.0)
    with pytest.warns(DeprecationWarning, match="params=\\{'k1': 4.0\\}"):
        old = fb.paper_equation("flc", k1=4.0)
    assert str(old) == str(fb.paper_equation("flc", {"k1": 4.0}))


def test_paper_equation_text():
    """The side-by-side text of (3) and (5) corrected, paper's gains."""
    assert str(fb.paper_equation("flc")) == "x1'' + 5 x1' + 3 x1 = d' + 5 d"
    assert str(fb.closed_loop_equation(fb.closed_loop("flc-i"))) == \
        "x1''' + 5 x1'' + 3 x1' + 3 x1 = d'' + 5 d'"


@pytest.mark.parametrize("gains", [PAPER] + OTHERS[:2])
def test_dc_gains(gains):
    """d -> x1 DC gains: k2/k1 for FLC, (3) (1e-8 relative); 0 for FLC-I, (5)
    (a zero at s = 0), and for FLC-BNDO, (10)+(13) (|G(0)| < 1e-8, the
    rounding of the finite differences)."""
    k1, k2 = gains["k1"], gains["k2"]
    G = {kind: fb.disturbance_tf(loop_for(kind, gains)) for kind in KINDS}
    assert float(ct.dcgain(G["flc"])) == pytest.approx(k2 / k1, rel=1e-8)
    assert abs(float(ct.dcgain(G["flc-i"]))) < 1e-8
    assert abs(float(ct.dcgain(G["flc-bndo"]))) < 1e-8
    # and the whole FLC transfer function is (s + k2)/(s^2 + k2 s + k1)
    for w in (0.1, 1.0, 10.0):
        s = 1j * w
        assert complex(G["flc"](s)) == pytest.approx(
            (s + k2) / (s * s + k2 * s + k1), rel=1e-8)


@pytest.mark.parametrize("gains", [PAPER, OTHERS[0]])
@pytest.mark.parametrize("d", [0.0, 0.5])
def test_operating_points_are_analytic_equilibria(d, gains):
    """Under a constant d (atol 1e-9, the solver's residual bound):
    FLC x* = (k2 d / k1, -d) (Remark 1, (3)); FLC-I x* = (0, -d) with the
    integral z* = k2 d / ki (from (4)); FLC-BNDO x* = (0, -d), dhat* = d,
    p* = dhat* - l1 x1* - l2 x2* (7).  Everywhere u* = -a(x*) (x2' = 0)."""
    k1, k2, ki = gains["k1"], gains["k2"], gains["ki"]
    a = fb.paper_model().a
    expected = {"flc": [k2 * d / k1, -d], "flc-i": [0.0, -d, k2 * d / ki],
                "flc-bndo": [0.0, -d, d]}
    for kind in KINDS:
        loop = loop_for(kind, gains)
        op = fb.operating_point(loop, d=d)
        np.testing.assert_allclose(op.states, expected[kind], atol=1e-9)
        y = dict(zip(loop.output_labels, op.outputs))
        assert y["u"] == pytest.approx(-a(op.states[0], -d), abs=1e-9)
        if kind == "flc-bndo":
            assert y["dhat"] == pytest.approx(d, abs=1e-9)
    # with l2 != 0 the BNDO's state moves, its estimate does not
    op = fb.operating_point(fb.closed_loop("flc-bndo", params={"l1": 5.0,
                                                               "l2": 2.0}),
                            d=0.5)
    np.testing.assert_allclose(op.states, [0.0, -0.5, 0.5 + 2.0 * 0.5],
                               atol=1e-9)
    np.testing.assert_allclose(op.outputs[-1], 0.5, atol=1e-9)


def test_operating_point_with_fixed_state():
    """fix= holds a state and drops its equation: the FLC-I integral held at
    z0 leaves x2' = -k1 x1 - k2 x2 - ki z0 = 0 and x1' = x2 + d = 0, so
    x* = ((k2 d - ki z0) / k1, -d) (atol 1e-9); at z0 = k2 d / ki that is
    the true equilibrium."""
    loop = fb.closed_loop("flc-i")
    for z0 in (5.0 * 0.5 / 3.0, 0.2):
        op = fb.operating_point(loop, d=0.5, fix="ctrl_z", x0=[0.0, 0.0, z0])
        np.testing.assert_allclose(
            op.states, [(5.0 * 0.5 - 3.0 * z0) / 3.0, -0.5, z0], atol=1e-9)


def test_operating_point_reports_failure():
    """A plant whose a(x) exceeds the design model's by x1^2 + 3 has no
    equilibrium under FLC at d = 0: x1' = 0 gives x2 = 0, and x2' = 0 then
    needs x1^2 - k1 x1 + 3 = 0, whose discriminant 9 - 12 is negative.
    (FLC-I's ki = 0, this test's example before, is now refused as a
    run-time parameter, as the factory refuses it.)"""
    a = fb.paper_model().a
    true = fb.Model(a=lambda x1, x2: a(x1, x2) + x1 * x1 + 3.0,
                    b=lambda x1, x2: 1.0)
    with pytest.raises(RuntimeError, match="no equilibrium"):
        fb.operating_point(fb.closed_loop(fb.controller("flc"), true))
    with pytest.raises(ValueError, match="ki: must be positive"):
        fb.operating_point(fb.closed_loop("flc-i"), d=0.5,
                           params={"ki": 0.0})


@pytest.mark.parametrize("kind", KINDS)
def test_sinusoid_amplitude_matches_bode(kind):
    """Steady response of x1 to d = 0.1 (sin 0.5t + sin 1.5t), the band of
    the paper's multi-sine, simulated over 60 s from the origin and fitted
    over the last 25 s (two periods of 0.5 rad/s): each component equals
    0.1 G(jw) of the linearization in magnitude and phase to 1e-3 relative.
    Source of the tolerance: the slowest pole (FLC-I, -0.26 rad/s) leaves a
    transient of exp(-0.26 * 35) ~ 1e-4 of the response at the window's
    start; the simulation (`flc_blocks.simulate`, RK4 at 1 ms, checked
    against ct in tests/test_simulate.py) is exact to far better than that
    (|lambda| h <= 0.005 for the fastest pole, -5)."""
    loop = fb.closed_loop(kind)
    G = fb.disturbance_tf(loop)
    T = fb.paper_time(60.0, 0.01)
    ws = (0.5, 1.5)
    d = 0.1 * (np.sin(ws[0] * T) + np.sin(ws[1] * T))
    resp = fb.simulate(loop, T, d, np.zeros(loop.nstates), substeps=10)
    window = T >= 35.0
    Y = steady_phasors(T[window], resp.outputs["x1"][window], ws)
    for w, y in zip(ws, Y):
        expected = 0.1 * complex(G(1j * w))
        assert abs(y - expected) <= 1e-3 * abs(expected), (w, y, expected)


def test_routh_array_textbook():
    """s^4 + 2 s^3 + 3 s^2 + 4 s + 5: first column 1, 2, 1, -6, 5 (Ogata,
    Modern Control Engineering, Routh's stability criterion example): two
    sign changes, two roots in the right half-plane."""
    table = fb.routh_array([1, 2, 3, 4, 5])
    np.testing.assert_allclose(table[:, 0], [1, 2, 1, -6, 5], atol=1e-12)
    assert not fb.is_hurwitz([1, 2, 3, 4, 5])
    assert np.sum(np.roots([1, 2, 3, 4, 5]).real > 0) == 2


def test_is_hurwitz_agrees_with_roots():
    """Routh-Hurwitz vs the sign of the roots' real parts, for random
    polynomials of degree 1-6 whose roots keep off the imaginary axis
    (|Re| > 1e-3, so the two answers cannot differ by rounding)."""
    rng = np.random.default_rng(5)
    checked = 0
    while checked < 300:
        coeffs = rng.uniform(-1.0, 3.0, size=rng.integers(2, 8))
        roots = np.roots(coeffs)
        if coeffs[0] == 0 or np.min(np.abs(roots.real)) < 1e-3:
            continue
        assert fb.is_hurwitz(coeffs) == bool(np.all(roots.real < 0)), coeffs
        checked += 1


def test_stability_region_flc_i():
    """FLC-I with k2 = 5: stable iff k1 k2 > ki (Routh-Hurwitz on (5)
    corrected).  The grid keeps |k1 k2 - ki| >= 0.35, off the boundary."""
    k1 = 0.13 + 0.2 * np.arange(10)          # 5 k1 - ki = 0.65 + integer
    ki = np.arange(1.0, 10.0)
    stable = fb.stability_region(fb.closed_loop("flc-i"), ("k1", k1),
                                 ("ki", ki))
    product = 5.0 * k1[None, :] - ki[:, None]
    assert np.min(np.abs(product)) > 0.34
    np.testing.assert_array_equal(stable, product > 0)


def test_stability_region_flc_bndo():
    """FLC-BNDO: (s + l1)(s^2 + k2 s + k1) is Hurwitz iff k1, k2, l1 > 0;
    gains changed through params may be negative."""
    k1 = np.array([-1.0, -0.2, 0.3, 2.0])
    l1 = np.array([-2.0, 0.5, 4.0])
    stable = fb.stability_region(fb.closed_loop("flc-bndo"), ("k1", k1),
                                 ("l1", l1))
    np.testing.assert_array_equal(stable, (k1[None, :] > 0) & (l1[:, None] > 0))


def test_bad_input_names_the_parameter():
    loop = fb.closed_loop("flc")
    with pytest.raises(TypeError, match="^d:"):
        fb.operating_point(loop, d="0.5")
    with pytest.raises(ValueError, match="^fix:"):
        fb.operating_point(loop, fix=["ctrl_z"])
    with pytest.raises(ValueError, match="^x0:"):
        fb.operating_point(loop, x0=[0.0])
    with pytest.raises(ValueError, match="^input:"):
        fb.operating_point(loop, d=0.5, input="n1")
    with pytest.raises(ValueError, match="^loop:"):
        fb.closed_loop_equation(fb.sample(fb.closed_loop("flc"), 0.01))
    with pytest.raises(ValueError, match="^output:"):
        fb.disturbance_tf(loop, output="dhat")
    with pytest.raises(ValueError, match="^input:"):
        fb.closed_loop_equation(loop, input="n1")
    with pytest.raises(ValueError, match="^kind:"):
        fb.paper_equation("pid")
    with pytest.raises(ValueError, match="^x:"):
        fb.stability_region(loop, ("ki", [1.0]), ("k2", [1.0]))
    with pytest.raises(ValueError, match="^y:"):
        fb.stability_region(loop, ("k1", [1.0]), "k2")
    with pytest.raises(ValueError, match="^coeffs:"):
        fb.routh_array([0.0, 0.0])
    with pytest.raises(ValueError, match="^den:"):
        fb.ClosedLoopEquation([0.0, 1.0], [1.0])
    with pytest.raises(ValueError, match="^eps:"):
        fb.linearize(loop, eps=0.0)


def test_noise_inputs_are_held_at_zero():
    """A loop with noise inputs linearizes to the same d -> x1 transfer
    function as without (1e-8 relative, at 1 rad/s)."""
    G = fb.disturbance_tf(fb.closed_loop("flc-bndo"))
    Gn = fb.disturbance_tf(fb.closed_loop("flc-bndo",
                                          sensor=fb.measurement_noise(2)))
    assert complex(Gn(1j)) == pytest.approx(complex(G(1j)), rel=1e-8)


# ---------------------------------------------------------------- FLC-SLDO

# FLC-SLDO as the paper builds it, the default: the BNDO and the linear
# filter of its estimate.  The SLDO on the higher-order observer
# ("flc-sldo-hodo", beyond the paper) is tested further below.
SLDO_SETS = [
    # the paper's (Section 4) and the filter wf = 50, zeta = 0.7
    {"k1": 3.0, "k2": 5.0, "l1": 5.0, "l2": 0.0, "eta": 10.0, "alpha": 0.03,
     "wf": 50.0, "zeta": 0.7},
    # slower, lightly damped filter; smaller eta; sgn_delta = 0.1 by params
    {"k1": 8.0, "k2": 2.0, "l1": 2.0, "l2": 0.0, "eta": 3.0, "alpha": 0.1,
     "wf": 20.0, "zeta": 0.4},
    # overdamped filter, l2 != 0, a type-1 learner with 2 x 4 rules
    {"k1": 0.4, "k2": 7.0, "l1": 3.0, "l2": 1.5, "eta": 5.0, "alpha": 0.01,
     "wf": 30.0, "zeta": 1.2, "type2": False, "n_mf": (2, 4)},
]
SLDO_DELTA = [0.05, 0.1, 0.05]


def sldo_polynomials(k1, k2, l1, eta, alpha, wf, zeta, delta=0.05, **_):
    """(s^2 + k2 s + k1, Delta_o(s), Pf(s)) of the linearized FLC-SLDO; see
    `test_sldo_poles_are_roots_of_derived_polynomial`."""
    g = alpha / delta
    Pf = np.array([1.0, 2.0 * zeta * wf, wf * wf])
    Do = np.polyadd(np.polymul([1.0, 0.0, 0.0], Pf),
                    wf * wf * np.array([eta * l1, l1 + g * (1.0 + eta * l1),
                                        g * l1]))
    return np.array([1.0, k2, k1]), Do, Pf


def sldo_tf(s, k1, k2, l1, eta, alpha, wf, zeta, delta=0.05, **_):
    """The derived d -> x1 transfer function of the linearized FLC-SLDO,
    (s + k2) s^2 Pf(s) / ((s^2 + k2 s + k1) Delta_o(s))."""
    P, Do, Pf = sldo_polynomials(k1, k2, l1, eta, alpha, wf, zeta, delta)
    return (s + k2) * s * s * np.polyval(Pf, s) / (
        np.polyval(P, s) * np.polyval(Do, s))


@pytest.mark.parametrize("case", range(len(SLDO_SETS)))
def test_sldo_poles_are_roots_of_derived_polynomial(case):
    """FLC-SLDO linearized at the origin (d = 0, learner at its initial
    state), against the characteristic polynomial derived by hand from the
    blocks' equations; nonzero poles to 1e-6 relative.

    Derivation.  Plant (1) with the law (53), b = 1 cancelling a(x):
    x1' = x2 + d, x2' = -k1 x1 - k2 (x2 + dhat) - tau, with tau = dhat' (the
    SLDO's rate) so that, with e_d = d - dhat, (54):
    (s^2 + k2 s + k1) x1 = (s + k2) e_d.  Inside the SLDO: the BNDO fed the
    SLDO's estimate (docs/deviations.md, 'The BNDO inside the SLDO') gives
    dhat_bn' = l1 (d - dhat) whatever
    l2; the filter gives xi1 = s F(s) dhat_bn, xi2 = s^2 F(s) dhat_bn,
    F = wf^2 / Pf, Pf(s) = s^2 + 2 zeta wf s + wf^2; the law (17), (26):
    tau_c = xi1 + eta xi2, s_ = xi1 + (eta + 1/l1) xi2; dhat' = tau_c - tau_n.

    The learner at its initial state has consequents F = 0, inputs xi = 0
    and s_ = 0, so sgn(s_) = 0 with slope 1/delta (56).  Its rules there:
    the centres (27)-(28), r' = -xi alpha sgn(s_), are a product of two
    vanishing factors (no linear term); the spreads (29)-(32) move,
    sigma' = -(sigma^3 / r^2) (alpha/delta) s_ (guard 1 inactive: |r|/sigma
    >= 0.5 > N_min; guard 2 inactive: sigma inside its bounds), but tau_n =
    F . M does not depend on sigma, r or q while F = 0; the consequents (33)
    give F' = -M/(M.M) (alpha/delta) s_, so tau_n' = M . F' =
    -(alpha/delta) s_ = -g s_; the q rule (34) acts not: D = F (W_lo -
    W_up)^T = 0 < D_min, guard 3 holds q (q' = 0, the output guard = 1;
    type 1 has no q and guard = 0).  So g = alpha/delta (0.6 for the paper),
    not the appendix's 2 alpha/delta.

    Eliminating, s^2 dhat = wf^2 l1 K(s) / Pf(s) (d - dhat) with
    K = eta s^2 + (1 + g (eta + 1/l1)) s + g, hence
    Delta_o(s) dhat = wf^2 l1 K(s) d,
    Delta_o(s) = s^2 Pf(s) + wf^2 (eta l1 s^2 + (l1 + g (1 + eta l1)) s
    + g l1), and det(sI - A) = (s^2 + k2 s + k1) Delta_o(s) s^n_L, n_L the
    number of learner states: one s for the level of dhat_bn (seen only
    through its derivatives: dhat_bn, z, p shift together, a line of
    equilibria), and n_L - 1 from the learner, all of whose states but the
    one direction M of the consequents have zero columns in A (they do not
    reach tau_n at F = 0, nor any rate while sgn(s_) = 0).

    Zero eigenvalues: |lambda| < 1e-8 (measured ~2e-12; semisimple, so they
    are not spread by sqrt(rounding)); the others are > 1e-2.
    """
    p, delta = SLDO_SETS[case], SLDO_DELTA[case]
    loop = sldo_loop("flc-sldo", p)
    params = {"sgn_delta": delta}
    op = fb.operating_point(loop, params=params)
    y = dict(zip(loop.output_labels, op.outputs))
    assert y["guard"] == (1.0 if p.get("type2", True) else 0.0)
    assert y["s"] == 0.0 and y["tau_n"] == 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")     # no block has a corner here
        lam = fb.poles(loop, op, params=params)
    n_learner = sum(s.startswith("obs_t2nfs_") for s in loop.state_labels)
    zero = np.abs(lam) < 1e-8
    assert np.sum(zero) == n_learner
    assert np.min(np.abs(lam[~zero])) > 1e-2
    P, Do, _ = sldo_polynomials(**p, delta=delta)
    assert_same_roots(lam[~zero], np.roots(np.polymul(P, Do)), 1e-6)


def test_sldo_paper_poles():
    """The paper's FLC-SLDO, the default (the BNDO and the filter):
    observer poles -34.65 +- 355.32j (the filter's pair, moved by the loop
    through eta l1 = 50), -0.6002, -0.0980 and the FLC's -4.3028, -0.6972
    (4 decimals; roots of the polynomials above)."""
    lam = fb.poles(fb.closed_loop("flc-sldo"))
    lam = lam[np.abs(lam) > 1e-8]
    np.testing.assert_allclose(
        lam, [-34.6509 - 355.3180j, -34.6509 + 355.3180j, -4.3028, -0.6972,
              -0.6002, -0.0980], atol=1e-4)


@pytest.mark.parametrize("case", [0, 2])
@pytest.mark.parametrize("d", [0.0, 0.5])
def test_sldo_operating_point_is_analytic(d, case):
    """FLC-SLDO under a constant d, with the held states (`held_states`:
    the learner's, and the filter's z) at their values in x0: x1* = 0,
    x2* = -d (x1' = 0), dhat* = d (dhat_bn' = l1 (d - dhat) = 0), zdot* = 0
    and z* = z0 (the filter at rest, so dhat_bn* = z0: xi = 0, tau_c = s =
    0), p* = dhat_bn* - l1 x1* - l2 x2* = z0 + l2 d (7); tau_n = 0 at F = 0;
    u* = -a(0, -d) (x2' = 0).  atol 1e-9, the solver's residual bound.
    Holding nothing fails for the type-2 learner: guard_time' = 1 where the
    q rule's guard acts."""
    p = SLDO_SETS[case]
    loop = sldo_loop("flc-sldo", p)
    l2 = p["l2"]
    names = loop.state_labels
    held = held_states(loop)
    assert held == ["obs_diff_z"] + [s for s in names
                                     if s.startswith("obs_t2nfs_")]
    for z0 in (0.0, 0.3):
        x0 = fb.initial_state(loop, 0.0, 0.0)
        x0[names.index("obs_diff_z")] = z0
        op = fb.operating_point(loop, d=d, x0=x0)
        x = dict(zip(names, op.states))
        expected = {"plant_x1": 0.0, "plant_x2": -d, "obs_bndo_p":
                    z0 + l2 * d, "obs_diff_z": z0, "obs_diff_zdot": 0.0,
                    "obs_int_dhat": d}
        for s, v in expected.items():
            assert x[s] == pytest.approx(v, abs=1e-9), s
        learner = [names.index(s) for s in held[1:]]
        np.testing.assert_array_equal(op.states[learner], x0[learner])
        y = dict(zip(loop.output_labels, op.outputs))
        expected = {"dhat": d, "dhat_rate": 0.0, "tau_c": 0.0, "tau_n": 0.0,
                    "s": 0.0, "xi1": 0.0, "xi2": 0.0, "dhat_bn": z0,
                    "u": -fb.paper_model().a(0.0, -d)}
        for s, v in expected.items():
            assert y[s] == pytest.approx(v, abs=1e-9), s
    if p.get("type2", True):
        with pytest.raises(RuntimeError, match="no equilibrium"):
            fb.operating_point(loop, d=d, fix=())


@pytest.mark.parametrize("case", range(len(SLDO_SETS)))
def test_sldo_disturbance_tf_is_derived(case):
    """fb.disturbance_tf of FLC-SLDO equals the derived
    (s + k2) s^2 Pf(s) / ((s^2 + k2 s + k1) Delta_o(s)) at 0.1-100 rad/s,
    1e-6 relative (the pole tolerance; measured <= 3e-8).  Below, the
    double zero at s = 0 makes the relative error grow as 1/w^2 from the
    linearization's absolute rounding (1e-7 at 0.01 rad/s).  The transfer
    function is minimal: sixth order, the degree of the derived
    denominator (the learner's consequents other than the direction of
    the firing weights M are unreachable and unobservable)."""
    p, delta = SLDO_SETS[case], SLDO_DELTA[case]
    loop = sldo_loop("flc-sldo", p)
    G = fb.disturbance_tf(loop, params={"sgn_delta": delta})
    assert len(G.poles()) == 6
    for w in (0.1, 0.5, 1.5, 10.0, 100.0):
        expected = sldo_tf(1j * w, **p, delta=delta)
        assert complex(G(1j * w)) == pytest.approx(expected, rel=1e-6), w


# ------------------------ FLC-SLDO-HODO: the SLDO on the higher-order observer

HODO_SETS = [
    # the paper's gains, the default observer wo = 50 (a triple pole)
    {"k1": 3.0, "k2": 5.0, "l1": 5.0, "eta": 10.0, "alpha": 0.03},
    # distinct observer poles (s + 20)(s + 50)(s + 80) by gains; sgn_delta
    # 0.1, a slower rate lag T_n = 0.05 s; a type-1 learner with 2 x 4 rules
    {"k1": 8.0, "k2": 2.0, "l1": 2.0, "eta": 3.0, "alpha": 0.1,
     "gains": (150.0, 6600.0, 80000.0), "tau_lag": 0.05, "delta": 0.1,
     "type2": False, "n_mf": (2, 4)},
]


def hodo_loop(k1, k2, l1, eta, alpha, gains=None, tau_lag=0.01, delta=0.05,
              **learner):
    """FLC-SLDO-HODO: the SLDO with the higher-order observer `hodo` in
    front (the kind's own, or a retuned one as ``front``)."""
    front = None if gains is None and tau_lag == 0.01 else fb.hodo(
        fb.paper_model(), 50.0, params={"tau_lag": tau_lag} | (
            {} if gains is None else dict(zip(("a0", "a1", "a2"), gains))))
    return fb.closed_loop(fb.controller(
        "flc-sldo-hodo", front=front,
        learner=fb.t2nfs(**learner) if learner else None,
        params={"k1": k1, "k2": k2, "l1": l1, "eta": eta, "alpha": alpha,
                "sgn_delta": delta}))


def hodo_polynomials(k1, k2, l1, eta, alpha, gains=None, tau_lag=0.01,
                     delta=0.05, **_):
    """(s^2 + k2 s + k1, Ph(s), (1 + eta l1) s + l1, T_n s^2 + s + g):
    the factors of the linearized loop's characteristic polynomial; see
    `test_hodo_sldo_poles_factor`."""
    a = gains or (150.0, 7500.0, 125000.0)
    g = alpha / delta
    return (np.array([1.0, k2, k1]), np.array([1.0, *a]),
            np.array([1.0 + eta * l1, l1]), np.array([tau_lag, 1.0, g]))


def hodo_dhat_over_d(s, k1, k2, l1, eta, alpha, gains=None, tau_lag=0.01,
                     delta=0.05, **_):
    """dhat(s)/d(s) of the linearized SLDO with the observer, from the
    blocks' equations by hand (`test_hodo_sldo_poles_factor`), solved at
    one complex frequency as a 3 x 3 linear system in (dhat, tau_n, w)."""
    a0, a1, a2 = gains or (150.0, 7500.0, 125000.0)
    g = alpha / delta
    Ph = s ** 3 + a0 * s * s + a1 * s + a2
    H0, H1 = (a0 * s * s + a1 * s + a2) / Ph, s * (a1 * s + a2) / Ph
    c = l1 / (1.0 + eta * l1)
    # xi1 = l1 (H0 d - D), xi2 = c (H1 d - xi1 + W), each as (d, D, N, W)
    xi1 = np.array([l1 * H0, -l1, 0.0, 0.0])
    xi2 = c * (np.array([H1, 0.0, 0.0, 1.0]) - xi1)
    surface = xi1 + (eta + 1.0 / l1) * xi2
    rows = [np.array([0.0, 0.0, -1.0, 1.0 + tau_lag * s]),   # w lags tau_n
            np.array([0.0, 0.0, s, 0.0]) + g * surface,      # tau_n' = -g s_
            np.array([0.0, s, 1.0, 0.0]) - xi1 - eta * xi2]  # dhat' = tau
    M = np.array(rows, dtype=complex)
    return np.linalg.solve(M[:, 1:], -M[:, 0])[0]


@pytest.mark.parametrize("case", range(len(HODO_SETS)))
def test_hodo_sldo_poles_factor(case):
    """FLC-SLDO-HODO, linearized at the origin:
    det(sI - A) = (s^2 + k2 s + k1) Ph(s) ((1 + eta l1) s + l1)
    (T_n s^2 + s + g) s^(n_L - 1).

    Derivation.  The loop gives (s^2 + k2 s + k1) x1 = (s + k2) (d - dhat)
    as for the filter (above).  The observer (`flc_blocks.derivatives.hodo`)
    with the exact model has errors e_i = d^(i) - dhat_i with
    Ph(s) e_0 = s^3 d, Ph = s^3 + a0 s^2 + a1 s + a2, so
    dhat_0 = H0 d, H0 = (a0 s^2 + a1 s + a2)/Ph, and dhat_1 = H1 d,
    H1 = s (a1 s + a2)/Ph; then xi1 = l1 (dhat_0 - dhat),
    xi2 = l1 (dhat_1 - xi1 + w)/(1 + eta l1), (1 + T_n s) w = tau_n, the
    law s_ = xi1 + (eta + 1/l1) xi2, tau_c = xi1 + eta xi2, the learner at
    its initial state tau_n' = -g s_, g = alpha/delta (as above), and
    dhat' = tau_c - tau_n.  Eliminating (by computer algebra, then checked
    here numerically) the determinant of this system factors as
    Ph(s) ((1 + eta l1) s + l1) (T_n s^2 + s + g): the observer's error
    poles, the SLDO's error pole of (43), (1 + eta l1) e_d' = -l1 e_d
    + tau_n + d', and the learner with the rate lag.  The learner's other
    n_L - 1 states have zero columns at F = 0 (as above); unlike the
    filter there is no line of equilibria (the observer's errors decay).

    Tolerances: distinct roots to 1e-6 relative; the triple root -wo of
    the paper's set moves by rounding^(1/3) (about 1e-4 relative), so
    there only the mean of the three is compared (1e-8) and their spread
    bounded (1e-2); zero eigenvalues |lambda| < 1e-8."""
    p = HODO_SETS[case]
    loop = hodo_loop(**p)
    lam = fb.poles(loop)
    n_learner = sum(s.startswith("obs_t2nfs_") for s in loop.state_labels)
    zero = np.abs(lam) < 1e-8
    assert np.sum(zero) == n_learner - 1
    P, Ph, E, L = hodo_polynomials(**p)
    rest = lam[~zero]
    if "gains" in p:
        expected = np.roots(np.polymul(np.polymul(P, Ph), np.polymul(E, L)))
        assert_same_roots(rest, expected, 1e-6)
    else:
        near = np.abs(rest + 50.0) < 0.5
        assert np.sum(near) == 3
        assert np.mean(rest[near]).real == pytest.approx(-50.0, rel=1e-8)
        assert np.max(np.abs(rest[near] + 50.0)) < 1e-2 * 50.0
        expected = np.roots(np.polymul(P, np.polymul(E, L)))
        assert_same_roots(rest[~near], expected, 1e-6)


def test_hodo_sldo_paper_poles():
    """FLC-SLDO-HODO's poles: the observer's -50 (triple), the SLDO
    error pole -l1/(1 + eta l1) = -5/51 = -0.0980, the learner with the lag,
    roots of 0.01 s^2 + s + 0.6: -0.6036 and -99.3964, and the FLC's
    -4.3028, -0.6972 (4 decimals; the triple to 1e-2, see above)."""
    lam = fb.poles(fb.closed_loop("flc-sldo-hodo"))
    lam = np.sort_complex(lam[np.abs(lam) > 1e-8])
    np.testing.assert_allclose(lam[[0, 4, 5, 6, 7]].real,
                               [-99.3964, -4.3028, -0.6972, -0.6036,
                                -0.0980], atol=1e-4)
    np.testing.assert_allclose(lam[1:4], -50.0, atol=1e-2)


@pytest.mark.parametrize("case", range(len(HODO_SETS)))
def test_hodo_sldo_disturbance_tf_is_derived(case):
    """fb.disturbance_tf of FLC-SLDO-HODO equals
    (s + k2) (1 - dhat/d) / (s^2 + k2 s + k1), dhat/d solved from the
    blocks' equations by hand (`hodo_dhat_over_d`), at 0.1-100 rad/s,
    1e-6 relative; minimal, of the degree of the derived denominator
    less the cancellations it shows (8 poles: the loop's 2, the
    observer's 3, the SLDO's 1, the learner's 2)."""
    p = HODO_SETS[case]
    G = fb.disturbance_tf(hodo_loop(**p))
    assert len(G.poles()) == 8
    for w in (0.1, 0.5, 1.5, 10.0, 100.0):
        s = 1j * w
        expected = (s + p["k2"]) * (1.0 - hodo_dhat_over_d(s, **p)) / (
            s * s + p["k2"] * s + p["k1"])
        assert complex(G(s)) == pytest.approx(expected, rel=1e-6), w


@pytest.mark.parametrize("d", [0.0, 0.5])
def test_hodo_sldo_operating_point_is_analytic(d):
    """FLC-SLDO-HODO under a constant d, the learner's states held
    (`held_states`, the only ones): x1* = 0, x2* = -d, the observer's
    dhat_0* = d, dhat_1* = dhat_2* = 0 (errors at rest; dhat_i = z_i +
    a_i x1, b_i = 0), w* = tau_n* = 0, dhat* = d (xi1 = 0);
    u* = -a(0, -d).  atol 1e-9, the solver's residual bound (on dhat_i, not
    on z_i, which carry a_i = 7500 times x1's residual)."""
    loop = fb.closed_loop("flc-sldo-hodo")
    names = loop.state_labels
    assert held_states(loop) == [s for s in names
                                 if s.startswith("obs_t2nfs_")]
    op = fb.operating_point(loop, d=d)
    x = dict(zip(names, op.states))
    expected = {"plant_x1": 0.0, "plant_x2": -d, "obs_front_w": 0.0,
                "obs_int_dhat": d}
    for s, v in expected.items():
        assert x[s] == pytest.approx(v, abs=1e-9), s
    front = loop.syslist[-2].syslist[0]            # the observer block
    for i, v in enumerate((d, 0.0, 0.0)):          # dhat_i = z_i + a_i x1
        dhat_i = x[f"obs_front_z{i}"] + front.params[f"a{i}"] * x["plant_x1"]
        assert dhat_i == pytest.approx(v, abs=1e-9), i
    y = dict(zip(loop.output_labels, op.outputs))
    expected = {"dhat": d, "dhat0": d, "tau_n": 0.0, "xi1": 0.0,
                "xi2": 0.0, "s": 0.0, "u": -fb.paper_model().a(0.0, -d)}
    for s, v in expected.items():
        assert y[s] == pytest.approx(v, abs=1e-9), s


def test_sldo_sinusoid_amplitude_matches_bode():
    """Steady response of the paper's FLC-SLDO (the default, the BNDO and
    the filter) to d = A (sin 0.5t + sin 1.5t), A = 1e-6,
    simulated (`flc_blocks.simulate`, RK4 at 1 ms, which resolves the
    -34.65 +- 355j pair: |lambda| h = 0.36) from the origin for 150 s and
    fitted over the last 50 s: each component equals A G(jw) of the
    linearization, magnitude and phase, to 2e-4 relative.

    The amplitude keeps the smoothed sign (56) linear: max |s| = 3.4e-6,
    7e-5 of its delta = 0.05 (asserted < 1e-4 delta); the relative error of
    sgn's linear term is |s|/delta, and the measured one scales with A
    (2.6e-3 at A = 1e-4, where max |s| / delta = 7e-3; 0.24 at A = 0.01,
    where |s| reaches 0.033: no longer linear).  The transient of the
    slowest pole, -0.098, is exp(-0.098 * 100) = 6e-5 at the window's
    start.  Measured: 2.5e-5 (0.5 rad/s), 1.7e-5 (1.5 rad/s).  About 6 s
    with numba (compiled code cached on disk), skipped without it."""
    pytest.importorskip("numba", reason="the 150 s FLC-SLDO run needs the "
                        "compiled simulator (flc_blocks[fast])")
    from flc_blocks.simulate import simulate
    loop = fb.closed_loop("flc-sldo")
    G = fb.disturbance_tf(loop)
    T = np.arange(15001) * 0.01
    A, ws = 1e-6, (0.5, 1.5)
    d = A * (np.sin(ws[0] * T) + np.sin(ws[1] * T))
    resp = simulate(loop, T, d, fb.initial_state(loop, 0.0, 0.0),
                    substeps=10)
    assert np.max(np.abs(resp.outputs["s"])) < 1e-4 * 0.05
    window = T >= 100.0
    Y = steady_phasors(T[window], resp.outputs["x1"][window], ws)
    for w, y in zip(ws, Y):
        expected = A * complex(G(1j * w))
        assert abs(y - expected) <= 2e-4 * abs(expected), (w, y, expected)


def test_linearize_warns_at_a_corner():
    """A block without a derivative at the point (x' = -x + |d| at d = 0:
    one-sided slopes +1 and -1 in d) is reported, and the average, 0, is
    returned; the smooth part is exact (A = -1, 1e-9)."""
    corner = ct.nlsys(lambda t, x, u, params: -x + np.abs(u),
                      lambda t, x, u, params: x, inputs=["d"],
                      outputs=["y"], states=["x"], name="corner")
    op = ct.find_operating_point(corner, [0.0], [0.0])
    with pytest.warns(fb.FlcBlocksWarning,
                      match="'corner' is not differentiable"
                      " in 'd' at 0: d x / d d is 1 to the right and -1"):
        lin = fb.linearize(corner, op)
    assert lin.B[0, 0] == 0.0
    assert lin.A[0, 0] == pytest.approx(-1.0, abs=1e-9)
