"""python-control parity (issue 11): each call a python-control user makes,
checked against the python-control-consistent answer, not only for not
raising.

Expected values and where they come from:

- Names: the lists given, and python-control's own rules for them.
- Poles: roots of the paper's characteristic polynomials, s^2 + k2 s + k1
  (3), s^3 + k2 s^2 + k1 s + ki (5 corrected), (s + l1)(s^2 + k2 s + k1)
  (10 + 13), and for FLC-SLDO (s^2 + k2 s + k1) Delta_o(s) with Delta_o as
  derived in tests/test_analysis.py; relative tolerance 1e-6 (the
  linearization's finite differences are exact to rounding for these
  loops, tests/test_analysis.py's header).
- Discrete poles: an RK4 step of x' = A x is x -> P(hA) x with
  P(M) = I + M + M^2/2 + M^3/6 + M^4/24, so z = P(h lambda) for each
  continuous pole lambda (whole-loop discretization); the sampled-data loop
  is composed here by hand from the plant's and controller's linear parts.
- Unpickled systems: the very same numbers (bitwise), the functions being
  the same code.
"""

import concurrent.futures
import pickle
import warnings

import numpy as np
import pytest
import control as ct

import flc_blocks as fb

M = fb.paper_model()
K1, K2, KI, L1 = 3.0, 5.0, 3.0, 5.0


def rk4_poly(M_):
    """P(M) = I + M + M^2/2 + M^3/6 + M^4/24 (scalar or matrix)."""
    M_ = np.atleast_2d(M_)
    P, term = np.eye(len(M_)), np.eye(len(M_))
    for k in range(1, 5):
        term = term @ M_ / k
        P = P + term
    return P


def assert_same_roots(actual, expected, rtol=1e-6):
    actual, expected = np.asarray(actual), np.asarray(expected)
    assert actual.shape == expected.shape, (actual, expected)
    for r in expected:
        assert np.min(np.abs(actual - r)) <= rtol * max(1.0, abs(r)), \
            (actual, expected)


# -- naming and parameter keywords ------------------------------------------

def test_flc_takes_python_control_naming_keywords():
    """fb.flc(m, params=..., inputs=[...]): the names are the caller's, the
    law unchanged."""
    gains = {"k1": 3.0, "k2": 5.0}
    c = fb.flc(M, params=gains, inputs=["y1", "y2"], outputs=["v"], name="c")
    assert (c.input_labels, c.output_labels, c.name) == \
        (["y1", "y2"], ["v"], "c")
    ref = fb.flc(M, params=gains)
    x = [0.3, -0.2]
    assert c.output(0, [], x)[0] == ref.output(0, [], x)[0]
    # a dict renames some signals, a count keeps them (python-control's
    # meaning of an int), a single name a one-signal list
    assert fb.flc(M, inputs={"x2": "v2"}).input_labels == ["x1", "v2"]
    assert fb.flc(M, inputs=2).input_labels == ["x1", "x2"]
    assert fb.flc(M, outputs="tau").output_labels == ["tau"]
    fi = fb.flc_i(M, states=["integral"])
    assert fi.state_labels == ["integral"]


def test_every_factory_renames():
    """Each block factory applies inputs/outputs/states/name."""
    cases = [
        (fb.plant(M, inputs=["v", "w"], states=["a", "b"], name="P"),
         ["v", "w"], None, ["a", "b"]),
        (fb.measurement_noise(2, outputs=["m1", "m2"]), None, ["m1", "m2"],
         None),
        (fb.bndo(M, outputs=["est"], states=["pp"]), None, ["est"], ["pp"]),
        (fb.flc_bndo(M, inputs={"dhat": "e"}), ["x1", "x2", "e"], None,
         None),
        (fb.flc_sldo(M, inputs={"dhat_rate": "r"}),
         ["x1", "x2", "dhat", "r"], None, None),
        (fb.differentiator(inputs="w", states=["q1", "q2"]), ["w"], None,
         ["q1", "q2"]),
        (fb.conventional_law(outputs={"s": "surface"}), None,
         ["tau_c", "surface"], None),
        (fb.t2nfs(n_mf=(2, 2), inputs=["a", "b", "c"]), ["a", "b", "c"],
         None, None),
    ]
    for sys, inputs, outputs, states in cases:
        for want, got in ((inputs, sys.input_labels),
                          (outputs, sys.output_labels),
                          (states, sys.state_labels)):
            if want is not None:
                assert got == want
    assert cases[0][0].name == "P"


def test_sldo_takes_naming_keywords():
    """fb.sldo(m, params=..., outputs=[...]): python-control's naming
    keywords beside the SLDO's own."""
    names = [f"o{i}" for i in range(len(fb.sldo(M).output_labels))]
    obs = fb.sldo(M, params={"l1": 5.0, "eta": 10.0}, outputs=names,
                  inputs={"u": "v"}, name="S")
    assert obs.output_labels == names and obs.name == "S"
    assert obs.input_labels == ["x1", "x2", "v"]
    obs = fb.sldo(M, states={"bndo_p": "p"})
    assert obs.state_labels[0] == "p"
    obs = fb.sldo(M, front=fb.hodo(M), states={"front_z0": "z"})
    assert obs.state_labels[0] == "z"


def test_closed_loop_takes_naming_keywords():
    loop = fb.closed_loop("flc-bndo", inputs=["w"], outputs={"x1": "y"},
                          name="L")
    assert loop.input_labels == ["w"] and loop.name == "L"
    assert loop.output_labels == ["y", "x2", "u", "dhat"]
    # and the renamed input is the disturbance: the equilibrium under w
    op = fb.operating_point(loop, d=0.5, input="w")
    np.testing.assert_allclose(op.states, [0.0, -0.5, 0.5], atol=1e-9)
    loop = fb.sample(fb.closed_loop("flc", states=["p1", "p2"]), 0.01)
    assert loop.state_labels == ["p1", "p2"] and loop.dt == 0.01


@pytest.mark.parametrize("call, error, match", [
    (lambda: fb.flc(M, inputs=["a"]), ValueError, "inputs: 'flc' has 2"),
    (lambda: fb.flc(M, inputs=3), ValueError, "inputs"),
    (lambda: fb.flc(M, inputs={"x3": "a"}), ValueError, "x3"),
    (lambda: fb.flc(M, inputs=["a", "a"]), ValueError, "distinct"),
    (lambda: fb.plant(M, states=["a.b", "c"]), ValueError, "states"),
    (lambda: fb.bndo(M, colour="red"), TypeError, "colour"),
    (lambda: fb.sldo(M, colour="red"), TypeError, "colour"),
    (lambda: fb.flc(M, params={"k3": 1.0}), ValueError, "k3"),
    (lambda: fb.flc(M, params=[1.0]), TypeError, "params"),
    (lambda: fb.flc(M, params={"k1": -1.0}), ValueError, "k1"),
    (lambda: fb.sldo(M, params={"alpha": 0.0}), ValueError, "alpha"),
    (lambda: fb.sldo(M, params={"k1": 1.0}), ValueError, "k1"),
    (lambda: fb.closed_loop("flc", params={"l1": 1.0}), ValueError, "l1"),
    (lambda: fb.closed_loop("flc", colour="red"), TypeError, "colour"),
    (lambda: fb.controller("flc-bndo", front=fb.differentiator()),
     TypeError, "front"),
])
def test_bad_keywords_are_named(call, error, match):
    with pytest.raises(error, match=match):
        call()


def test_params_keyword_overrides_gains_by_name():
    """params= is python-control's parameter dict: it sets the block's
    parameters by name, the others keep their defaults."""
    c = fb.flc(M, params={"k1": 4.0})
    assert c.params == {"k1": 4.0, "k2": 5.0}
    # u = -(a(0) + k1 x1) at x = (0.5, 0): the law uses the new gain
    x1 = 0.5
    a = M.a(x1, 0.0)
    assert c.output(0, [], [x1, 0.0])[0] == pytest.approx(-(a + 4.0 * x1))
    assert fb.bndo(M, params={"l2": 2.0}).params == {"l1": 5.0, "l2": 2.0}
    assert fb.t2nfs(params={"alpha": 0.4}).params["alpha"] == 0.4
    obs = fb.sldo(M, params={"eta": 20.0, "alpha": 0.4})
    assert obs.params["eta"] == 20.0 and obs.params["alpha"] == 0.4
    # a learner given is tuned alike: the SLDO's params reach its blocks
    obs = fb.sldo(M, learner=fb.t2nfs(n_mf=(2, 2)), params={"alpha": 0.1})
    assert obs.params["alpha"] == 0.1
    loop = fb.closed_loop("flc-i", params={"ki": 1.0})
    assert loop.params["ki"] == 1.0
    assert_same_roots(fb.poles(loop), np.roots([1, K2, K1, 1.0]))


# -- one spelling of the gains ----------------------------------------------

def test_gains_spelled_as_loop_params():
    """bndo(model, params={"l1": ...}), closed_loop(..., params=): the
    names of loop.params, and they act."""
    obs = fb.bndo(M, params={"l1": 7.0, "l2": 0.5})
    assert obs.params == {"l1": 7.0, "l2": 0.5}
    loop = fb.closed_loop("flc-bndo", params={"l1": 6})
    assert loop.params["l1"] == 6.0
    assert_same_roots(fb.poles(loop),
                      np.roots(np.polymul([1, 6.0], [1, K2, K1])))
    assert set(fb.closed_loop("flc-sldo").params) == \
        {"k1", "k2", "l1", "l2", "eta", "alpha", "wf", "zeta", "sgn_delta"}
    assert set(fb.closed_loop("flc-sldo-hodo").params) == \
        {"k1", "k2", "l1", "eta", "alpha", "sgn_delta", "a0", "a1", "a2",
         "b0", "b1", "b2", "tau_lag"}


def test_sgn_delta_reaches_the_learner():
    """closed_loop('flc-sldo', params={'sgn_delta': 0.1}): the learner's
    g = alpha / delta = 0.3 moves the observer's poles to the roots of
    Delta_o(s) = s^2 Pf(s) + wf^2 (eta l1 s^2 + (l1 + g(1 + eta l1)) s
    + g l1), Pf = s^2 + 2 zeta wf s + wf^2 (tests/test_analysis.py); with
    the higher-order
    observer ('flc-sldo-hodo'), to the roots of T_n s^2 + s + g."""
    lam = fb.poles(fb.closed_loop("flc-sldo-hodo",
                                  params={"sgn_delta": 0.1}))
    rest = lam[(np.abs(lam + 50.0) > 0.5) & (np.abs(lam) > 1e-8)]
    assert_same_roots(rest, np.r_[np.roots([1, K2, K1]),    # not the -50s
                                  np.roots([0.01, 1.0, 0.3]),
                                  -L1 / (1 + 10.0 * L1)], 1e-6)
    loop = fb.closed_loop("flc-sldo", params={"sgn_delta": 0.1})
    assert loop.params["sgn_delta"] == 0.1
    eta, wf, zeta, g = 10.0, 50.0, 0.7, 0.03 / 0.1
    Pf = [1, 2 * zeta * wf, wf ** 2]
    delta_o = np.polyadd(np.polymul([1, 0, 0], Pf),
                         wf ** 2 * np.array([eta * L1, L1 + g * (1 + eta * L1),
                                             g * L1]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        G = fb.disturbance_tf(loop)
    assert_same_roots(G.poles(), np.roots(np.polymul([1, K2, K1], delta_o)),
                      1e-6)


def test_old_spellings_warn_and_agree():
    with pytest.warns(DeprecationWarning,
                      match=r"params=\{'l1': 6.0, 'l2': 0.5\}"):
        old = fb.bndo(M, l=(6.0, 0.5))
    with pytest.warns(DeprecationWarning):
        positional = fb.bndo(M, (6.0, 0.5))
    new = fb.bndo(M, params={"l1": 6.0, "l2": 0.5})
    x, u = [0.1], [0.3, -0.2, 0.4]
    for sys in (old, positional):
        assert sys.params == new.params
        assert sys.dynamics(0, x, u)[0] == new.dynamics(0, x, u)[0]
    with pytest.warns(DeprecationWarning):
        loop = fb.closed_loop("flc-bndo", l=(6.0, 0.0))
    assert loop.params["l1"] == 6.0


def test_old_l_in_params_warns_and_agrees():
    with pytest.warns(DeprecationWarning):
        loop = fb.closed_loop("flc-sldo", derivative="filter",
                              params={"l": (4.0, 0.0)})
    assert loop.params["l1"] == 4.0


# -- time bases --------------------------------------------------------------

def test_dt_true_and_none_as_python_control():
    """dt=None: the continuous block (python-control's unspecified time
    base, which a discrete diagram would read as a next-state map, is kept
    only for static blocks); dt=True: discrete, unspecified period, one RK4
    step of length 1 per sample."""
    cont = fb.plant(M, dt=None)
    assert cont.dt == 0 and cont.isctime(strict=True)
    assert fb.flc(M, dt=None).dt is None
    disc = fb.plant(M, dt=True)
    assert disc.dt is True
    x, u = np.array([0.1, -0.2]), np.array([0.3, 0.05])
    f = lambda z: cont.dynamics(0, z, u)
    k1 = f(x); k2 = f(x + k1 / 2); k3 = f(x + k2 / 2); k4 = f(x + k3)
    np.testing.assert_allclose(disc.dynamics(0, x, u),
                               x + (k1 + 2 * k2 + 2 * k3 + k4) / 6,
                               rtol=1e-15)
    # python-control combines dt=True with another dt=True system
    lag = ct.ss(0.5, 1, 1, 0, dt=True, inputs="a", outputs="d", name="lag")
    sys = ct.interconnect([disc, lag], inplist=["plant.u", "lag.a"],
                          outlist=["plant.x1"], check_unused=False)
    assert sys.dt is True
    loop = fb.sample(fb.closed_loop("flc"), True)
    assert loop.dt is True
    assert_same_roots(fb.poles(loop),
                      np.linalg.eigvals(rk4_poly(np.array([[0, 1],
                                                           [-K1, -K2]]))))


# -- analysis on what python-control takes -----------------------------------

def test_poles_and_linearize_take_arrays_pairs_and_operating_points():
    loop = fb.closed_loop("flc")
    want = np.roots([1, K2, K1])
    assert_same_roots(fb.poles(loop, np.zeros(2)), want)
    assert_same_roots(fb.poles(loop, (np.zeros(2), [0.0])), want)
    assert_same_roots(fb.poles(loop, [0.0, 0.0], 0.0), want)
    lin = fb.linearize(loop, np.zeros(2))
    np.testing.assert_allclose(lin.A, [[0, 1], [-K1, -K2]], atol=1e-9)
    assert lin.state_labels == loop.state_labels
    op = ct.find_operating_point(loop, np.zeros(2), [0.5])
    assert_same_roots(fb.poles(loop, op), want)
    with pytest.raises(ValueError, match="op: 'flc' has 2 states"):
        fb.poles(loop, np.zeros(3))
    with pytest.raises(ValueError, match="u: 'flc' has 1 inputs"):
        fb.linearize(loop, np.zeros(2), [0.0, 1.0])


def _lag_make(jit):
    """The README's actuator lag, ua' = (u - ua) / tau."""
    @jit
    def update(t, x, u, p, dx):
        dx[0] = (u[0] - x[0]) / p[0]

    @jit
    def output(t, x, u, p, y):
        y[0] = x[0]

    return update, output


def _positive_tau(p):
    if not p["tau"] > 0:
        raise ValueError(f"tau: must be positive, got {p['tau']}")


def lag(tau=0.02):
    return fb.block(fb.Kernel(_lag_make, params={"tau": tau},
                              feedthrough=False, validate=_positive_tau),
                    inputs=["u"], outputs=["ua"], states=["ua"],
                    name="actuator")


def test_analysis_without_an_input_named_d():
    """The README's actuator lag (input u): pole -1/tau; a
    ct.create_statefbk_iosystem loop (inputs xd, ud): u = ud - K (x - xd) on
    the plant with a(x) = -x1, b = 1, K = [[k1, k2], [0, 0]] (d not
    actuated) has A = [[0, 1], [-1 - k1, -k2]]."""
    assert_same_roots(fb.poles(lag(0.02)), [-50.0])
    op = fb.operating_point(lag(0.02))
    assert op.states.tolist() == [0.0]
    linear = fb.Model(a=lambda x1, x2: -x1, b=lambda x1, x2: 1.0)
    P = fb.plant(linear)
    K = np.array([[K1, K2], [0.0, 0.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ctrl, cl = ct.create_statefbk_iosystem(P, K)
    assert "d" not in cl.input_labels
    assert_same_roots(fb.poles(cl), np.roots([1, K2, 1 + K1]))
    op = fb.operating_point(cl)
    np.testing.assert_allclose(op.states, [0.0, 0.0], atol=1e-12)
    # the disturbance named explicitly: ud[1] is the plant's d
    op = fb.operating_point(cl, d=0.5, input="ud[1]")
    # x1' = x2 + d = 0, x2' = -x1 - k1 x1 - k2 x2 = 0
    np.testing.assert_allclose(op.states, [K2 * 0.5 / (1 + K1), -0.5],
                               atol=1e-9)
    with pytest.raises(ValueError, match="no input 'd'"):
        fb.operating_point(cl, d=0.5)


def test_discrete_loops_analysed_in_z():
    """Whole-loop RK4 discretization: z = P(h lambda); sampled: the plant's
    RK4 step with u held, x+ = P(hA_p) x + h Q(hA_p) B_p u, Q(M) = I + M/2
    + M^2/6 + M^3/24, closed by u = K x, A_p = [[0, 1], [a_x1, a_x2]] =
    [[0, 1], [0, -1]] for (55) at 0 and K = -[k1 + a_x1, k2 + a_x2]."""
    h = 0.05
    lam = np.roots([1, K2, K1])
    loop = fb.sample(fb.closed_loop("flc"), h)
    assert_same_roots(fb.poles(loop), rk4_poly(np.diag(h * lam)).diagonal())
    lin = fb.linearize(loop)
    assert lin.dt == h
    # the continuous loop it keeps gives the s-plane
    assert_same_roots(fb.poles(loop.continuous), lam)

    Ap, Bp = np.array([[0.0, 1.0], [0.0, -1.0]]), np.array([[0.0], [1.0]])
    Kx = -np.array([[K1 + 0.0, K2 - 1.0]])
    M_ = h * Ap
    Q = np.eye(2) + M_ / 2 + M_ @ M_ / 6 + M_ @ M_ @ M_ / 24
    Az = rk4_poly(M_) + h * Q @ Bp @ Kx
    sampled = fb.sample(fb.closed_loop("flc"), h, per_block=True)
    assert_same_roots(fb.poles(sampled), np.linalg.eigvals(Az))

    # FLC-BNDO in z: equilibrium under d, and G(z) at DC equals G(s) at 0
    loop = fb.sample(fb.closed_loop("flc-bndo"), h)
    op = fb.operating_point(loop, d=0.5)
    np.testing.assert_allclose(op.states, [0.0, -0.5, 0.5], atol=1e-9)
    G = fb.disturbance_tf(loop)
    assert G.dt == h and G.input_labels == ["d"]
    assert abs(complex(G(1.0))) < 1e-8              # zero at z = 1 (s = 0)
    assert len(G.den[0][0]) - 1 == 3


def test_disturbance_tf_keeps_names_and_is_minimal():
    """The README's table: orders 2, 3, 3, 6 (FLC-SLDO-HODO, the SLDO on
    the higher-order observer: 8), and the FLC-BNDO's
    s (s + l1 + k2) / ((s + l1)(s^2 + k2 s + k1)), equal to
    ct.minreal(ct.tf(lin)['x1', 'd']) (python-control's own way)."""
    orders = {"flc": 2, "flc-i": 3, "flc-bndo": 3, "flc-sldo": 6,
              "flc-sldo-hodo": 8}
    for kind, n in orders.items():
        loop = fb.closed_loop(kind)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            G = fb.disturbance_tf(loop, output="x1")
        assert G.input_labels == ["d"] and G.output_labels == ["x1"]
        assert len(G.den[0][0]) - 1 == n, kind
    loop = fb.closed_loop("flc-bndo")
    G = fb.disturbance_tf(loop)
    ref = ct.minreal(ct.tf(fb.linearize(loop))["x1", "d"], verbose=False)
    for w in (0.1, 1.0, 10.0):
        s = 1j * w
        exact = s * (s + L1 + K2) / ((s + L1) * (s * s + K2 * s + K1))
        assert complex(G(s)) == pytest.approx(exact, rel=1e-8)
        assert complex(ref(s)) == pytest.approx(exact, rel=1e-8)
    G = fb.disturbance_tf(fb.closed_loop("flc-bndo",
                                         sensor=fb.measurement_noise(2)),
                          output="u", input="n1")
    assert G.input_labels == ["n1"] and G.output_labels == ["u"]


def test_operating_point_prints_by_name():
    op = fb.operating_point(fb.closed_loop("flc-i"), d=0.5)
    text = repr(op)
    assert text.startswith("OperatingPoint of 'flc-i'")
    # x1* = 0, x2* = -d, z* = k2 d / ki = 0.833333, printed to 6 digits
    lines = text.splitlines()
    assert [ln.split(":")[0].strip() for ln in lines[1:]] == \
        ["states", "inputs", "outputs"]
    values = dict(pair.split(" = ") for ln in lines[1:3]
                  for pair in ln.split(":", 1)[1].strip().split(", "))
    assert list(values) == ["plant_x1", "plant_x2", "ctrl_z", "d"]
    np.testing.assert_allclose([float(v) for v in values.values()],
                               [0.0, -0.5, K2 * 0.5 / KI, 0.5], atol=1e-6)
    x, u = op                                  # python-control's unpacking
    assert x.shape == (3,) and u.tolist() == [0.5]
    assert str(op) == text


# -- python-control's own functions on the blocks ----------------------------

def test_find_operating_point_and_linearize():
    """ct.find_operating_point: FLC x* = (k2 d / k1, -d); ct.linearize at
    it: A = [[0, 1], [-k1, -k2]]."""
    loop = fb.closed_loop("flc")
    op = ct.find_operating_point(loop, [0.0, 0.0], [0.5])
    np.testing.assert_allclose(op.states, [K2 * 0.5 / K1, -0.5], atol=1e-9)
    lin = ct.linearize(loop, op, copy_names=True)
    np.testing.assert_allclose(lin.A, [[0, 1], [-K1, -K2]], atol=1e-5)
    assert lin.input_labels == ["d"]
    assert lin.output_labels == loop.output_labels


def test_phase_plane_plot():
    """ct.phase_plane_plot of the FLC loop (d = 0): the equilibrium it
    finds is the origin, and its arrows point along the loop's dynamics."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    loop = fb.closed_loop("flc")
    _, ax = plt.subplots()      # its own axes, not one an earlier test left
    cp = ct.phase_plane_plot(loop, [-1, 1, -1, 1], plot_streamlines=False,
                             plot_separatrices=False, plot_vectorfield=True,
                             plot_equilpoints=True, ax=ax)
    lines = list(np.ravel(cp.lines))
    quiver = next(x for x in lines
                  if isinstance(x, matplotlib.quiver.Quiver))
    equil = next(x for x in lines if isinstance(x, list) and x)
    np.testing.assert_allclose(equil[0].get_xydata(), [[0.0, 0.0]],
                               atol=1e-9)
    X, Y = np.ravel(quiver.X), np.ravel(quiver.Y)
    U, V = np.ravel(quiver.U), np.ravel(quiver.V)
    for x1, x2, u, v in list(zip(X, Y, U, V))[:: 7]:
        f = loop.dynamics(0, [x1, x2], [0.0])
        # parallel and in the same sense (the plot may scale the arrows)
        assert abs(f[0] * v - f[1] * u) <= 1e-9 * (1 + np.hypot(*f) ** 2)
        assert f[0] * u + f[1] * v >= 0
    plt.close("all")


def test_input_output_response_params():
    """ct.input_output_response(params=): the FLC under d = 0.5 settles at
    x1 = k2 d / k1 with the k1 given at run time (4: 0.625)."""
    loop = fb.closed_loop("flc")
    T = np.linspace(0.0, 15.0, 301)
    r = ct.input_output_response(loop, T, 0.5, [0.0, 0.0],
                                 params={"k1": 4.0},
                                 solve_ivp_kwargs={"rtol": 1e-9,
                                                   "atol": 1e-11})
    # slowest pole -1: e^-15 ~ 3e-7 of the transient left
    assert r.outputs["x1"][-1] == pytest.approx(K2 * 0.5 / 4.0, rel=1e-5)


def test_mixing_with_ss_summing_junction():
    """plant + FLC + a summing junction d = d1 + d2 + a first-order ct.ss
    filter on d2: poles roots of s^2 + k2 s + k1 and -2 (the filter's), and
    d1 -> x1 is the FLC's (s + k2)/(s^2 + k2 s + k1)."""
    filt = ct.ss(-2.0, 2.0, 1.0, 0.0, inputs="w", outputs="wf",
                 states="wf_state", name="filt")
    sj = ct.summing_junction(["d1", "wf"], "dsum", name="sum")
    sys = ct.interconnect(
        [fb.plant(M), fb.flc(M), filt, sj],
        connections=[["plant.u", "flc.u"], ["flc.x1", "plant.x1"],
                     ["flc.x2", "plant.x2"], ["sum.wf", "filt.wf"],
                     ["plant.d", "sum.dsum"]],
        inplist=["sum.d1", "filt.w"], inputs=["d1", "w"],
        outlist=["plant.x1"], outputs=["x1"], name="mix")
    assert_same_roots(fb.poles(sys), np.r_[np.roots([1, K2, K1]), -2.0])
    G = fb.disturbance_tf(sys, input="d1")
    for w in (0.3, 3.0):
        s = 1j * w
        assert complex(G(s)) == pytest.approx((s + K2) / (s * s + K2 * s + K1),
                                              rel=1e-8)
    # python-control's linearize agrees
    lin = ct.linearize(sys, np.zeros(3), [0.0, 0.0])
    assert_same_roots(np.linalg.eigvals(lin.A), np.r_[np.roots([1, K2, K1]),
                                                       -2.0], 1e-5)


# -- run-time parameters ------------------------------------------------------

BAD = [
    ("flc", {"k1": -1.0}, ValueError, "k1"),
    ("flc", {"k2": 0.0}, ValueError, "k2"),
    ("flc", {"k1": np.nan}, ValueError, "k1"),
    ("flc", {"k1": "3"}, TypeError, "k1"),
    ("flc-i", {"ki": -3.0}, ValueError, "ki"),
    ("flc-bndo", {"l1": 0.0}, ValueError, "l1"),
    ("flc-bndo", {"l2": np.inf}, ValueError, "l2"),
    ("flc-sldo", {"eta": -1.0}, ValueError, "eta"),
    ("flc-sldo", {"alpha": 0.0}, ValueError, "alpha"),
    ("flc-sldo", {"sgn_delta": -0.05}, ValueError, "sgn_delta"),
    ("flc-sldo", {"wf": 0.0}, ValueError, "wf"),
    ("flc-sldo", {"zeta": -0.7}, ValueError, "zeta"),
    ("flc-sldo-hodo", {"a2": 1e9}, ValueError, "a2"),
    ("flc-sldo-hodo", {"tau_lag": 0.0}, ValueError, "tau_lag"),
    ("flc-hodo", {"a0": -1.0}, ValueError, "a0"),
    ("flc-sldo", {"l1": -5.0}, ValueError, "l1"),
]


@pytest.mark.parametrize("kind, params, error, name", BAD)
@pytest.mark.parametrize("dt", [0, 0.01], ids=["continuous", "discrete"])
def test_run_time_params_checked_as_the_factories(kind, params, error, name,
                                                  dt):
    """The factories' rules, at run time, naming the parameter."""
    loop = fb.closed_loop(kind)
    loop = fb.sample(loop, dt) if dt else loop
    x0 = fb.initial_state(loop, 1.0, 1.0)
    with pytest.raises(error, match=name):
        loop.dynamics(0.0, x0, [0.0], params=params)
    # the same values are refused by the design
    with pytest.raises(error, match=name):
        fb.controller(kind, params=params)


@pytest.mark.parametrize("kind, params, error, name", BAD)
def test_loop_params_checked_as_the_factories(kind, params, error, name):
    with pytest.raises(error, match=name):
        fb.closed_loop(kind, params=params)


def test_run_time_params_in_input_output_response():
    loop = fb.closed_loop("flc-bndo")
    T = np.linspace(0.0, 1.0, 11)
    with pytest.raises(ValueError, match="k1: must be positive"):
        ct.input_output_response(loop, T, 0.0,
                                 fb.initial_state(loop, 1.0, 1.0),
                                 params={"k1": -1})
    # good values still pass, and act: one Euler-free check, the derivative
    # of x2 at x = (1, 1), dhat = 0 is -(k1 + k2) with k1 = 4
    x0 = fb.initial_state(loop, 1.0, 1.0)
    assert loop.dynamics(0, x0, [0.0], params={"k1": 4.0})[1] == \
        pytest.approx(-(4.0 + K2))


def test_kernel_check_and_own_block_rules():
    k = lag().kernel
    k.check({"tau": 0.1, "k1": -5.0})       # other blocks' values ignored
    with pytest.raises(ValueError, match="tau"):
        k.check({"tau": 0.0})
    with pytest.raises(ValueError, match="tau"):
        lag(-1.0)
    with pytest.raises(ValueError, match="tau"):
        lag().dynamics(0, [0.0], [1.0], params={"tau": -0.1})


# -- pickling -----------------------------------------------------------------

LOOPS = [(kind, kw) for kind in fb.KINDS
         for kw in ({}, {"dt": 0.001}, {"dt": 0.001, "per_block": True})]


def _loop(kind, dt=None, **kw):
    loop = fb.closed_loop(kind)
    return loop if dt is None else fb.sample(loop, dt, **kw)


@pytest.mark.parametrize("kind, kw", LOOPS,
                         ids=lambda v: v if isinstance(v, str) else
                         "-".join(map(str, v.values())) or "continuous")
def test_loops_pickle(kind, kw):
    loop = _loop(kind, **kw)
    back = pickle.loads(pickle.dumps(loop))
    assert back.state_labels == loop.state_labels
    assert back.params == loop.params
    rng = np.random.default_rng(1)
    for _ in range(3):
        x = fb.initial_state(loop, 1.0, 1.0) + \
            0.05 * rng.standard_normal(loop.nstates)
        d = [float(rng.uniform(-0.5, 0.5))]
        np.testing.assert_array_equal(back.dynamics(0.1, x, d),
                                      loop.dynamics(0.1, x, d))
        np.testing.assert_array_equal(back.output(0.1, x, d),
                                      loop.output(0.1, x, d))


def test_unpickled_loop_gives_the_same_response():
    """A short ct.input_output_response: FLC-BNDO over 1 s, and the
    discrete FLC-SLDO over 20 samples (its continuous one is slow under
    scipy)."""
    for loop, T in ((fb.closed_loop("flc-bndo"), np.linspace(0, 1, 21)),
                    (fb.sample(fb.closed_loop("flc-sldo"), 0.001),
                     np.arange(21) * 0.001)):
        back = pickle.loads(pickle.dumps(loop))
        d = fb.paper_disturbance(T + 19.99)
        X0 = fb.initial_state(loop, 1.0, 1.0)
        a = ct.input_output_response(loop, T, d, X0)
        b = ct.input_output_response(back, T, d, X0)
        np.testing.assert_array_equal(a.outputs, b.outputs)
        np.testing.assert_array_equal(a.states, b.states)


def test_blocks_and_user_diagrams_pickle():
    for sys in (fb.plant(M), fb.measurement_noise(2), fb.bndo(M), fb.flc_i(M),
                fb.t2nfs(), fb.differentiator(), fb.conventional_law(),
                fb.sldo(M), fb.sldo(M, dt=0.001), fb.plant(M, dt=True)):
        back = pickle.loads(pickle.dumps(sys))
        x = fb.initial_state(sys, 0.2, -0.1) + 0.01
        u = np.linspace(-0.3, 0.4, sys.ninputs)
        np.testing.assert_array_equal(back.output(0, x, u),
                                      sys.output(0, x, u))
        if sys.nstates:
            np.testing.assert_array_equal(back.dynamics(0, x, u),
                                          sys.dynamics(0, x, u))
    # a diagram wired with ct.interconnect holds python-control's closures
    # until `picklable` replaces them
    from flc_blocks.realization import picklable
    own = ct.interconnect([fb.plant(M), fb.flc(M)],
                          inplist=["plant.d"], outlist=["plant.x1"],
                          check_unused=False)
    with pytest.raises(Exception):
        pickle.dumps(own)
    back = pickle.loads(pickle.dumps(picklable(own)))
    np.testing.assert_array_equal(back.dynamics(0, [0.3, 0.1], [0.2]),
                                  own.dynamics(0, [0.3, 0.1], [0.2]))


def _derivative(loop, x, d):
    return loop.dynamics(0.0, x, [d])


def test_process_pool_executor():
    """concurrent.futures.ProcessPoolExecutor sends the loop to the workers
    by pickle: their derivatives equal the local ones."""
    loop = fb.closed_loop("flc-sldo")
    x = fb.initial_state(loop, 1.0, 1.0) + 0.01
    with concurrent.futures.ProcessPoolExecutor(2) as pool:
        got = list(pool.map(_derivative, [loop] * 2, [x] * 2, [0.1, 0.5]))
    for value, d in zip(got, [0.1, 0.5]):
        np.testing.assert_array_equal(value, _derivative(loop, x, d))
