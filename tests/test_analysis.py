"""Linear analysis of the closed loops against the paper's closed-loop
equations (3), (5) corrected (NOTES item 7), (10) with (13), their analytic
equilibria, DC gains and Routh-Hurwitz conditions, and against simulation.

Tolerances.  The conventional loops are linear once the feedback-linearizing
law cancels a(x), so a forward-difference linearization (step 1e-6) is exact
up to rounding, about 1e-16 / 1e-6 = 1e-10 relative to the gains: 1e-6
relative (the issue's requirement) for poles and coefficients, 1e-8 for DC
gains.  Simulations use rtol 1e-8 (conftest.simulate).
"""

import numpy as np
import pytest
import control as ct

import flc_blocks as fb
from conftest import simulate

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
        p["l"] = (g["l1"], 0.0)
    return fb.closed_loop(kind, **p)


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
    paper = fb.paper_equation(kind, **gains)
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
    op = fb.operating_point(fb.closed_loop("flc-bndo", l=(5.0, 2.0)), d=0.5)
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
    """FLC-I with ki = 0 (through params) has no equilibrium under d = 0.5:
    x1' = 0 and x2' = 0 force x1 = k2 d / k1, then z' = x1 != 0."""
    with pytest.raises(RuntimeError, match="no equilibrium"):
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
    start; the solver's rtol is 1e-8."""
    loop = fb.closed_loop(kind)
    G = fb.disturbance_tf(loop)
    T = fb.paper_time(60.0, 0.01)
    ws = (0.5, 1.5)
    d = 0.1 * (np.sin(ws[0] * T) + np.sin(ws[1] * T))
    resp = ct.input_output_response(
        loop, T, d, np.zeros(loop.nstates),
        solve_ivp_kwargs={"rtol": 1e-8, "atol": 1e-10})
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
    with pytest.raises(ValueError, match="^loop:"):
        fb.operating_point(fb.closed_loop("flc", dt=0.01))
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


def test_noise_inputs_are_held_at_zero():
    """A loop with noise inputs linearizes to the same d -> x1 transfer
    function as without (1e-8 relative, at 1 rad/s)."""
    G = fb.disturbance_tf(fb.closed_loop("flc-bndo"))
    Gn = fb.disturbance_tf(fb.closed_loop("flc-bndo", noise=True))
    assert complex(Gn(1j)) == pytest.approx(complex(G(1j)), rel=1e-8)
