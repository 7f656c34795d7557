"""The n-th order class (docs/nth_order.md): each block at points computed
by hand from the chain x_i' = x_{i+1} + d_i, x_n' = a + b u + d_n, and the
paper's n = 2 as its first case."""

import numpy as np
import pytest

import flc_blocks as fb
from flc_blocks.bndo import bndo_gain_names
from flc_blocks.realization import initial_state


def a3(x1, x2, x3):
    return -x1 - 0.5 * x2 * x3 + 0.3 * np.cos(x1)


def b3(x1, x2, x3):
    return 2.0 + 0.5 * np.sin(x2)


#: n = 3 with a mismatched disturbance in channel 1 and a matched one in 3
M3 = fb.Model(a=a3, b=b3, n=3, disturbances={"d1": 1, "d3": 3}, name="m3")
X = np.array([0.4, -0.3, 0.7])


def test_model_rules():
    with pytest.raises(ValueError, match="n: the order"):
        fb.Model(a=a3, b=b3, n=1)
    with pytest.raises(ValueError, match="channel of 'w'"):
        fb.Model(a=a3, b=b3, n=3, disturbances={"w": 4})
    with pytest.raises(ValueError, match="one disturbance per channel"):
        fb.Model(a=a3, b=b3, n=3, disturbances={"v": 1, "w": 1})
    with pytest.raises(TypeError, match="3 floats"):
        fb.Model(a=lambda x1, x2: x1, b=b3, n=3)
    m = fb.paper_model()
    assert (m.n, m.names, m.channels, m.estimates) == (2, ("d",), (1,),
                                                       ("dhat",))


def test_plant_chain():
    p = fb.plant(M3)
    assert p.input_labels == ["u", "d1", "d3"]
    assert p.state_labels == p.output_labels == ["x1", "x2", "x3"]
    u, d1, d3 = 0.8, 0.25, -0.4
    dx = p.dynamics(0, X, [u, d1, d3])
    np.testing.assert_allclose(
        dx, [X[1] + d1, X[2], a3(*X) + b3(*X) * u + d3], rtol=1e-15)


def test_measurement_noise_of_order_n():
    s = fb.measurement_noise(3)
    assert s.input_labels == ["x1", "x2", "x3", "n1", "n2", "n3"]
    np.testing.assert_allclose(s.output(0, [], [1, 2, 3, .1, .2, .3]),
                               [1.1, 2.2, 3.3])


@pytest.mark.parametrize("name, j", [("d1", 1), ("d3", 3)])
def test_bndo_per_channel_rate(name, j):
    """dhat_j' = l (d_j - dhat_j) along the plant, with the row l e_j (only
    channel j's disturbance enters its own rate)."""
    l = 4.0
    own = bndo_gain_names(3, j)[j - 1]            # l1, or l3_3 for d3
    obs = fb.bndo(M3, disturbance=name, params={own: l})
    plant = fb.plant(M3)
    assert obs.output_labels == [f"{name}_hat"]
    assert obs.params == {k: (l if k == bndo_gain_names(3, j)[j - 1]
                              else 0.0) for k in bndo_gain_names(3, j)}
    p, u, d = 0.9, 0.3, np.array([0.25, -0.4])
    dx = plant.dynamics(0, X, [u, *d])
    rate = obs.dynamics(0, [p], [*X, u])[0] + l * dx[j - 1]
    dhat = obs.output(0, [p], [*X, u])[0]
    assert dhat == pytest.approx(p + l * X[j - 1], rel=1e-15)
    assert rate == pytest.approx(l * (d[0 if j == 1 else 1] - dhat),
                                 rel=1e-13)
    np.testing.assert_allclose(initial_state(obs, *X), [-l * X[j - 1]])


def test_bndo_row_couples_other_channels():
    """An off-diagonal entry l_ji adds l_ji d_i to dhat_j' (docs)."""
    row = [4.0, 0.0, 0.5]
    obs = fb.bndo(M3, params=dict(zip(bndo_gain_names(3, 1), row)))
    plant = fb.plant(M3)
    p, u, d = 0.2, -0.6, np.array([0.25, -0.4])
    dx = plant.dynamics(0, X, [u, *d])
    rate = obs.dynamics(0, [p], [*X, u])[0] + np.dot(row, dx)
    dhat = obs.output(0, [p], [*X, u])[0]
    assert rate == pytest.approx(4.0 * (d[0] - dhat) + 0.5 * d[1], rel=1e-13)


def test_laws_at_a_point():
    """nu = sum_m p_m zhat_{m+1} + sum_j dhat_{j,n-j}, zhat_{m+1} = x_{m+1}
    + sum_{j<=m} dhat_{j,m-j}, written out for n = 3, d1 and d3."""
    k = {"k1": 6.0, "k2": 11.0, "k3": 6.0}
    e = {"d1_hat": 0.3, "d1_hat_rate": -0.2, "d1_hat_d2": 0.7, "d3_hat": 0.1}
    x1, x2, x3 = X
    a, b = a3(*X), b3(*X)
    full = fb.flc_sldo(M3, orders="full", params=k)
    assert full.input_labels == ["x1", "x2", "x3", *e]
    nu = (k["k1"] * x1 + k["k2"] * (x2 + e["d1_hat"])
          + k["k3"] * (x3 + e["d1_hat_rate"]) + e["d1_hat_d2"]
          + e["d3_hat"])
    assert full.output(0, [], [*X, *e.values()])[0] == \
        pytest.approx(-(a + nu) / b, rel=1e-14)
    ctrl = fb.flc_bndo(M3, params=k)
    assert ctrl.input_labels == ["x1", "x2", "x3", "d1_hat", "d3_hat"]
    nu = k["k1"] * x1 + k["k2"] * (x2 + 0.3) + k["k3"] * x3 + 0.1
    assert ctrl.output(0, [], [*X, 0.3, 0.1])[0] == \
        pytest.approx(-(a + nu) / b, rel=1e-14)
    sl = fb.flc_sldo(M3, params=k)         # the SLDO's orders: dhat, rate
    assert sl.input_labels == ["x1", "x2", "x3", "d1_hat", "d1_hat_rate",
                               "d3_hat"]
    plain = fb.flc(M3, params=k)
    nu = k["k1"] * x1 + k["k2"] * x2 + k["k3"] * x3
    assert plain.output(0, [], X)[0] == pytest.approx(-(a + nu) / b,
                                                      rel=1e-14)
    integ = fb.flc_i(M3, params=k | {"ki": 2.0})
    assert integ.output(0, [0.5], X)[0] == \
        pytest.approx(-(a + nu + 2.0 * 0.5) / b, rel=1e-14)


def test_default_gains():
    """n = 2: the paper's; otherwise those of (s + 2)^n, (s + 2)^(n+1)."""
    assert fb.flc(fb.paper_model()).params == {"k1": 3.0, "k2": 5.0}
    assert fb.flc_i(fb.paper_model()).params == {"k1": 3.0, "k2": 5.0,
                                                 "ki": 3.0}
    assert fb.flc(M3).params == {"k1": 8.0, "k2": 12.0, "k3": 6.0}
    assert fb.flc_i(M3).params == {"k1": 32.0, "k2": 24.0, "k3": 8.0,
                                   "ki": 16.0}
    with pytest.raises(ValueError, match=r"an order-3 law takes its gains "
                       r"\['k1', 'k2', 'k3'\] as a set; got \['k1'\]"):
        fb.flc(M3, params={"k1": 2.0})
    with pytest.raises(ValueError, match=r"missing \['k3'\]"):
        fb.flc(M3, params={"k1": 1.0, "k2": 2.0})
    with pytest.raises(ValueError, match="k4"):
        fb.flc(M3, params={"k1": 1.0, "k2": 2.0, "k3": 3.0, "k4": 4.0})


def test_pole_placement():
    roots = [-1.0, -2.0 + 1j, -2.0 - 1j, -3.0]
    gains = fb.pole_placement(roots)
    c = np.poly(roots).real             # s^4 + c1 s^3 + ... + c4
    assert gains == pytest.approx({"k1": c[4], "k2": c[3], "k3": c[2],
                                   "k4": c[1]}, rel=1e-14)
    assert fb.pole_placement(coefficients=c) == pytest.approx(gains)
    with pytest.raises(ValueError, match="Hurwitz"):
        fb.pole_placement([-1.0, 0.5])
    with pytest.raises(ValueError, match="conjugate pairs"):
        fb.pole_placement([-1.0, -1.0 + 1j])


# -- n = 2: the paper's loops against its equations, written out again -----

def _a55(x1, x2):
    return -x1 - x2 + 0.3 * np.cos(x1) + np.exp(x1)


def _paper_rates(kind):
    """x' of the paper's closed loops, (1) with (2), (4) or (7) and (12),
    at the paper's gains, in the order of operations of the equations."""
    k1, k2, ki, l1, l2 = 3.0, 5.0, 3.0, 5.0, 0.0

    def flc(x, d):
        x1, x2 = x
        u = -(_a55(x1, x2) + (k1 * x1 + k2 * x2)) / 1.0
        return np.array([x2 + d, _a55(x1, x2) + 1.0 * u])

    def flc_i(x, d):
        x1, x2, z = x
        u = -(_a55(x1, x2) + (k1 * x1 + k2 * x2 + ki * z)) / 1.0
        return np.array([x2 + d, _a55(x1, x2) + 1.0 * u, x1])

    def flc_bndo(x, d):
        x1, x2, p = x
        dhat = p + l1 * x1 + l2 * x2
        u = -(_a55(x1, x2) + (k1 * x1 + k2 * (x2 + dhat))) / 1.0
        return np.array([x2 + d, _a55(x1, x2) + 1.0 * u,
                         -l1 * dhat - l1 * x2])

    return {"flc": flc, "flc-i": flc_i, "flc-bndo": flc_bndo}[kind]


@pytest.mark.parametrize("compile", [False, True])
@pytest.mark.parametrize("kind", ["flc", "flc-i", "flc-bndo"])
def test_paper_loops_equal_their_equations(kind, compile):
    """The n-th order code path at n = 2 gives exactly (array_equal) the
    states of the paper's equations stepped by the classical RK4 at 1 ms
    with the disturbance held: 0 then the step 0.5 of Section 4."""
    h = 0.001
    T = np.arange(0, 3001) * h
    d = np.where(T >= 1.0, 0.5, 0.0)
    loop = fb.sample(fb.closed_loop(kind), h)
    x = fb.initial_state(loop, 1.0, 1.0)
    resp = fb.simulate(loop, T, d, x, compile=compile, return_states=True)
    f, X = _paper_rates(kind), [x]
    for k in range(T.size - 1):
        s1 = f(x, d[k])
        s2 = f(x + h / 2 * s1, d[k])
        s3 = f(x + h / 2 * s2, d[k])
        s4 = f(x + h * s3, d[k])
        x = x + h / 6 * (s1 + 2 * s2 + 2 * s3 + s4)
        X.append(x)
    np.testing.assert_array_equal(resp.states, np.array(X).T)


@pytest.mark.parametrize("name, j", [("d1", 1), ("d3", 3)])
def test_higher_order_observer_rates(name, j):
    """dhat_i' = c_i (d_j - dhat_0) + dhat_{i+1} along the plant, so the
    errors obey the observer's error polynomial (docs/nth_order.md)."""
    from flc_blocks.derivatives import higher_order_observer
    obs, plant = higher_order_observer(M3, disturbance=name, wo=3.0), \
        fb.plant(M3)
    m = 3 - j + 2
    assert obs.output_labels[:2] == [f"{name}_hat", f"{name}_hat_rate"]
    assert len(obs.output_labels) == obs.nstates == m
    c = np.poly(-3.0 * np.ones(m))[1:]
    z, u, d = np.linspace(0.3, -0.4, m), 0.3, np.array([0.25, -0.4])
    dx = plant.dynamics(0, X, [u, *d])
    dhat = obs.output(0, z, [*X, u])
    rates = obs.dynamics(0, z, [*X, u]) + c * dx[j - 1]
    expected = c * (d[0 if j == 1 else 1] - dhat[0]) + np.r_[dhat[1:], 0.0]
    np.testing.assert_allclose(rates, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(obs.output(0, initial_state(obs, *X),
                                          [*X, u]), np.zeros(m), atol=1e-15)


def test_chain_equation_is_the_papers_at_n_2():
    from flc_blocks.analysis import chain_equation
    for kind in ("flc", "flc-i", "flc-bndo"):
        ours = chain_equation(kind, [3.0, 5.0], l=5.0, ki=3.0)
        paper = fb.paper_equation(kind)
        np.testing.assert_allclose(ours.den, paper.den, rtol=1e-15)
        np.testing.assert_allclose(ours.num, paper.num, rtol=1e-15)


# -- closed loops of order 3 and 4 against the derived equations -----------

def a4(x1, x2, x3, x4):
    return -x1 + 0.2 * np.sin(x2) - 0.1 * x3 * x4


def b4(x1, x2, x3, x4):
    return 1.5 + 0.3 * np.cos(x1)


#: n = 4, mismatched disturbances in channels 1 and 3
M4 = fb.Model(a=a4, b=b4, n=4, disturbances={"w1": 1, "w3": 3}, name="m4")
MODELS = {3: M3, 4: M4}


def _k(loop, n):
    return [loop.params[f"k{m}"] for m in range(1, n + 1)] + [1.0]


@pytest.mark.parametrize("n", [3, 4])
def test_flc_offset_and_flc_bndo_without_error(n):
    """Constant d_j: FLC's equilibrium x1* = k_{j+1} d_j / k1 (k_{n+1} =
    1), x_k* = -d_{k-1} (docs/nth_order.md, the generalized (3)); FLC-BNDO's
    x1* = 0.  Equilibria by the root finder, to 1e-9."""
    model = MODELS[n]
    flc = fb.closed_loop("flc", model)
    bn = fb.closed_loop("flc-bndo", model)
    assert flc.input_labels == list(model.names)
    assert bn.output_labels == [*model.states, "u", *model.estimates]
    k = _k(flc, n)
    for name, j in model.disturbances.items():
        op = fb.operating_point(flc, d=0.4, input=name)
        want = np.zeros(n)
        want[0] = k[j] * 0.4 / k[0]
        if j < n:
            want[j] = -0.4                    # x_{j+1}* = -d_j
        np.testing.assert_allclose(op.states, want, atol=1e-9)
        op = fb.operating_point(bn, d=0.4, input=name, root_method="lm")
        assert abs(op.states[0]) < 1e-9
        assert op.outputs[bn.output_labels.index(
            model.estimates[model.names.index(name)])] == \
            pytest.approx(0.4, abs=1e-9)


def test_flc_offset_in_simulation():
    """n = 3, both disturbances at once: x1(40 s) equals the derived
    offset (k2 d1 + d3) / k1 to 1e-9 (poles (s + 2)^3: the transient has
    decayed by e^-80), and FLC-BNDO's x1 is 0 to 1e-9."""
    T = np.arange(0, 40001) * 1e-3
    U = np.vstack([0.5 * np.ones_like(T), -0.2 * np.ones_like(T)])
    flc = fb.closed_loop("flc", M3)
    x1 = fb.simulate(flc, T, U, fb.initial_state(flc, 1.0, 0.0)).outputs[0]
    k = _k(flc, 3)
    assert x1[-1] == pytest.approx((k[1] * 0.5 - 0.2) / k[0], abs=1e-9)
    bn = fb.closed_loop("flc-bndo", M3)
    x1 = fb.simulate(bn, T, U, fb.initial_state(bn, 1.0, 0.0)).outputs[0]
    assert abs(x1[-1]) < 1e-9


def _poly_inputs(T):
    """d1 a cubic in t (below the order 4 of its observer), d3 a ramp
    (below 2)."""
    return np.vstack([0.2 + 0.1 * T - 0.02 * T ** 2 + 0.001 * T ** 3,
                      -0.1 + 0.05 * T])


def test_flc_hodo_rejects_polynomials_below_its_order():
    """n = 3, FLC-HODO (the full law, observers of orders 4 and 2): a d1
    cubic and a d3 ramp leave no error in steady state; their degrees are
    below the observers' orders.  The residual over 25-30 s is the
    simulation's: the input is interpolated linearly between the 1 ms
    samples, so the cubic is off by up to h^2 |d1''| / 8 < 3e-9 between
    them (bound 1e-7).  A d3 = 0.5 t^2, of the degree of its observer's
    order, leaves the derived x1* = 2 * 0.5 / (E(0) P(0)) = 1 / (2500 * 8)
    = 5e-5, to 1e-3 relative."""
    loop = fb.closed_loop("flc-hodo", M3)
    assert [s.split("_")[1] for s in loop.state_labels
            if s.startswith("obs")] == ["d1"] * 4 + ["d3"] * 2
    T = np.arange(0, 30001) * 1e-3
    x1 = fb.simulate(loop, T, _poly_inputs(T),
                     fb.initial_state(loop, 1.0, 0.0)).outputs[0]
    assert np.max(np.abs(x1[T >= 25])) < 1e-7
    U = np.vstack([np.zeros_like(T), 0.5 * T ** 2])
    x1 = fb.simulate(loop, T, U, fb.initial_state(loop, 1.0, 1.0)).outputs[0]
    assert x1[-1] == pytest.approx(1.0 / (2500 * 8), rel=1e-3)
    flc = fb.closed_loop("flc", M3)
    x1 = fb.simulate(flc, T, _poly_inputs(T),
                     fb.initial_state(flc, 1.0, 1.0)).outputs[0]
    assert np.max(np.abs(x1[T >= 25])) > 0.1      # FLC does not


def _same(eq, derived, tol=1e-9):
    """P_a Q_b = P_b Q_a: the same transfer function, whatever common
    factors (the other channels' observers) the loop's equation holds."""
    lhs = np.polymul(eq.num, derived.den)
    rhs = np.polymul(derived.num, eq.den)
    scale = max(np.max(np.abs(lhs)), np.max(np.abs(rhs)))
    assert np.max(np.abs(np.polysub(lhs, rhs))) <= tol * scale


@pytest.mark.parametrize("n", [3, 4])
def test_equations_and_poles_against_the_derived_ones(n):
    """The linearized loops' equations d_j -> x1 equal `chain_equation`'s
    (FLC, FLC-I, FLC-BNDO to 1e-9 of their coefficients; FLC-HODO's
    frequency response to 1e-6 relative), and `fb.poles` are the roots of the
    designed polynomial times each observer's error polynomial, to 1e-8
    relative (distinct roots chosen, so that the roots are well
    conditioned)."""
    from flc_blocks.analysis import chain_equation
    model = MODELS[n]
    P = np.linspace(-1.0, -2.5, n)
    gains = fb.pole_placement(P)
    k = [gains[f"k{m}"] for m in range(1, n + 1)]
    ls = dict(zip(model.channels, (7.0, 9.0)))
    rows = {}
    for j, l in ls.items():
        names = bndo_gain_names(n, j)
        rows[names[j - 1]] = l
    bn = fb.closed_loop("flc-bndo", model, params=gains | rows)
    want = np.r_[P, [-ls[j] for j in model.channels]]
    _check_roots(fb.poles(bn), want)
    integ = fb.closed_loop("flc-i", model, params=fb.pole_placement(
        np.linspace(-1, -3, n + 1), integral=True))
    _check_roots(fb.poles(integ), np.linspace(-1, -3, n + 1))
    flc = fb.closed_loop("flc", model, params=gains)
    hodo = fb.closed_loop("flc-hodo", model, params=gains)
    from flc_blocks.derivatives import observer_gain_names
    obs_roots, params = [], {}
    for j, base in zip(model.channels, (-10.0, -30.0)):
        m = n - j + 2
        r = base - 4.0 * np.arange(m)
        c = np.poly(r)[1:]
        names = observer_gain_names(n, m, j)
        params |= {names[(j - 1) * m + i]: c[i] for i in range(m)}
        obs_roots.append((j, r, c))
    _check_roots(fb.poles(hodo, params=params),
                 np.r_[P, np.concatenate([r for _, r, _ in obs_roots])])
    for name, j in model.disturbances.items():
        _same(fb.closed_loop_equation(flc, input=name),
              chain_equation("flc", k, j))
        _same(fb.closed_loop_equation(integ, input=name),
              chain_equation("flc-i", [integ.params[f"k{m}"] for m in
                                       range(1, n + 1)], j,
                             ki=integ.params["ki"]))
        _same(fb.closed_loop_equation(bn, input=name),
              chain_equation("flc-bndo", k, j, l=ls[j]))
        # FLC-HODO's loop spans gains 1 to 1e7: compared by the
        # linearization's C (sI - A)^-1 B at 0.3-30 rad/s
        c = [c for jj, _, c in obs_roots if jj == j][0]
        derived = chain_equation("flc-hodo", k, j, observer=c)
        lin = fb.linearize(hodo, params=params)[["x1"], [name]]
        for w in (0.3, 1.0, 3.0, 10.0, 30.0):
            s = 1j * w
            got = (lin.C @ np.linalg.solve(s * np.eye(lin.nstates) - lin.A,
                                           lin.B))[0, 0]
            want = np.polyval(derived.num, s) / np.polyval(derived.den, s)
            assert got == pytest.approx(want, rel=1e-6)


def _check_roots(got, want, rtol=1e-8):
    got, want = np.sort_complex(got), np.sort_complex(np.asarray(want,
                                                                 complex))
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=rtol)


def test_disturbance_tf_per_channel():
    """One transfer function per disturbance input, minimal: d1 -> x1 of
    FLC at n = 3 is Q_1 / P, third order."""
    loop = fb.closed_loop("flc", M3)
    k = _k(loop, 3)
    for name, j in M3.disturbances.items():
        G = fb.disturbance_tf(loop, input=name)
        assert G.input_labels == [name]
        for w in (0.1, 1.0, 10.0):
            s = 1j * w
            P = s ** 3 + k[2] * s ** 2 + k[1] * s + k[0]
            Q = {1: s ** 2 + k[2] * s + k[1], 3: 1.0}[j]
            assert complex(G(s)) == pytest.approx(Q / P, rel=1e-9)


def test_stability_region_of_order_3():
    """FLC at n = 3 in the plane (k1, k2), k3 = 6: stable iff k1, k2 > 0
    and k3 k2 > k1 (Routh-Hurwitz of s^3 + k3 s^2 + k2 s + k1)."""
    loop = fb.closed_loop("flc", M3)
    xs, ys = np.array([-1.0, 1.0, 10.0, 30.0, 50.0]), \
        np.array([-1.0, 1.0, 4.0, 8.0])
    got = fb.stability_region(loop, ("k1", xs), ("k2", ys))
    K1, K2 = np.meshgrid(xs, ys)
    np.testing.assert_array_equal(got, (K1 > 0) & (K2 > 0) & (6 * K2 > K1))


def test_flc_sldo_of_order_3():
    """The SLDO kinds take any n and any disturbed channels, one SLDO per
    disturbance: at n = 3 the equilibrium under constant disturbances has
    x1* = 0 and z_k = x_k + sum_j d_j^(k-1-j) = 0 (docs/nth_order.md):
    (0, -d1, 0) with d1, d3 and (0, 0, -d2) with d2, d3 (the DC motor's
    channels); each SLDO's estimate equals its disturbance; to 1e-9.  The
    solver starts from the plant at the expected point (the observers at
    dhat = 0), the SLDO's equilibria being a continuum in its learner."""
    one = fb.Model(a=a3, b=b3, n=3)
    m23 = fb.Model(a=a3, b=b3, n=3, disturbances={"d2": 2, "d3": 3})
    for kind in ("flc-sldo", "flc-sldo-hodo", "smc-sldo"):
        loop = fb.closed_loop(kind, one)
        assert loop.output_labels[:6] == ["x1", "x2", "x3", "u", "dhat",
                                          "dhat_rate"]
        op = fb.operating_point(loop, d=0.3)
        np.testing.assert_allclose(op.states[:3], [0.0, -0.3, 0.0],
                                   atol=1e-9)
        for model, d, want in ((M3, {"d1": 0.3, "d3": -0.2}, [0, -0.3, 0]),
                               (m23, {"d2": 0.3, "d3": -0.2}, [0, 0, -0.3])):
            loop = fb.closed_loop(kind, model)
            assert loop.input_labels == list(d)
            op = fb.operating_point(loop, d=d,
                                    x0=fb.initial_state(loop, *want))
            np.testing.assert_allclose(op.states[:3], want, atol=1e-9)
            y = dict(zip(loop.output_labels, op.outputs))
            np.testing.assert_allclose([y[f"{k}_hat"] for k in d],
                                       list(d.values()), atol=1e-9)


def test_sldo_per_channel_names():
    """Channel j's SLDO names its parameters for the channel
    (`channel_param`), so that a run-time value reaches that SLDO alone:
    ``params={"eta_3": 4}`` gives exactly (array_equal) the loop built with
    eta_3 = 4, and leaves channel 1's SLDO as it was; a rule's error and a
    base name where the channel has its own name the channel's."""
    loop = fb.closed_loop("flc-sldo", M3)
    assert {"l1", "l2", "eta", "alpha", "l3_3", "eta_3", "alpha_3",
            "wf_3"} <= set(loop.params) and "l2_3" not in loop.params
    assert loop.output_labels[4:7] == ["d1_hat", "d1_hat_rate", "tau_c_d1"]
    ref = fb.closed_loop("flc-sldo", M3, params={"eta_3": 4.0})
    T = np.arange(0, 1001) * 1e-3
    d = np.vstack([np.where(T >= 0.2, 0.3, 0.0), -0.2 * np.sin(3 * T)])
    x0 = fb.initial_state(loop, 0.5, 1.0)
    got = fb.simulate(loop, T, d, x0, params={"eta_3": 4.0})
    want = fb.simulate(ref, T, d, x0)
    base = fb.simulate(loop, T, d, x0)
    np.testing.assert_array_equal(got.outputs, want.outputs)
    assert not np.array_equal(got.outputs, base.outputs)
    # at one point, eta_3 moves the rates of channel 3's SLDO only
    x = np.random.default_rng(1).uniform(-1, 1, loop.nstates)
    moved = loop.dynamics(0, x, [0.3, -0.2], params={"eta_3": 4.0}) != \
        loop.dynamics(0, x, [0.3, -0.2])
    names = np.array(loop.state_labels)
    assert moved.any() and all(s.startswith("obs_d3_") for s in
                               names[moved])
    with pytest.raises(ValueError, match="eta_3: must be positive"):
        fb.closed_loop("flc-sldo", M3, params={"eta_3": -1.0})
    with pytest.raises(ValueError, match=r"names its parameters \['eta_3'\]"):
        fb.sldo(M3, disturbance="d3", params={"eta": 2.0})


def _ap(x1, x2, x3, c, g):
    return -c * x3 - g * np.sin(x1)


def _bp(x1, x2, x3, c, g):
    return 1.0 + 0.1 * c


def test_model_params_are_run_time_parameters():
    """A model's params reach a(x), b(x) as python-control parameters of
    every block built from it: a run-time ``params`` value gives exactly
    (array_equal) the loop built with that value, compiled and plain."""
    base = fb.Model(a=_ap, b=_bp, n=3, params={"c": 1.0, "g": 2.0})
    other = fb.Model(a=_ap, b=_bp, n=3, params={"c": 3.0, "g": 2.0})
    loop = fb.closed_loop("flc-bndo", base)
    assert loop.params["c"] == 1.0 and loop.params["g"] == 2.0
    ref = fb.closed_loop("flc-bndo", other)
    T = np.arange(0, 2001) * 1e-3
    d = np.where(T >= 0.5, 0.3, 0.0)
    for compile in (False, True):
        got = fb.simulate(loop, T, d, fb.initial_state(loop, 0.5, 1.0),
                          params={"c": 3.0}, compile=compile).outputs
        want = fb.simulate(ref, T, d, fb.initial_state(ref, 0.5, 1.0),
                           compile=compile).outputs
        np.testing.assert_array_equal(got, want)
    with pytest.raises(ValueError, match="clash"):
        fb.flc(fb.Model(a=lambda x1, x2, k1: x1, b=lambda x1, x2, k1: 1.0,
                        params={"k1": 1.0}))


def test_smc_do_of_order_3():
    """SMC-DO with the surface s = zhat_3 + sigma_2 zhat_2 + sigma_1 zhat_1
    (roots -1, -2: sigma = (2, 3)) at n = 3, d1 and d3: inside the boundary
    layer the loop's poles are the surface's -1, -2, the layer's -k/phi =
    -40 and the BNDOs' -5, -5 (1e-8); a constant d1 or d3 leaves x1* = 0
    (1e-9)."""
    loop = fb.closed_loop("smc-do", M3, params={"c_s1": 2.0, "c_s2": 3.0})
    assert [k for k in loop.params if k.startswith("c_s")] == ["c_s1",
                                                               "c_s2"]
    _check_roots(fb.poles(loop), [-1.0, -2.0, -40.0, -5.0, -5.0])
    for name in M3.names:
        op = fb.operating_point(loop, d=0.2, input=name)
        assert abs(op.states[0]) < 1e-9
    ctrl = fb.smc_do(M3, params={"c_s1": 2.0, "c_s2": 3.0})
    u, e = X, (0.3, 0.1)                  # dhat_d1, dhat_d3
    zh = [X[0], X[1] + e[0], X[2]]
    s = zh[2] + 2.0 * zh[0] + 3.0 * zh[1]
    nu = 2.0 * zh[1] + 3.0 * zh[2] + 4.0 * np.clip(s / 0.1, -1, 1) + e[1]
    assert ctrl.output(0, [], [*u, *e])[0] == \
        pytest.approx(-(a3(*X) + nu) / b3(*X), rel=1e-14)


def test_flc_hodo_rejects_polynomials_at_order_4():
    """n = 4, FLC-HODO, w1 in channel 1 (observer order 5) and w3 in
    channel 3 (order 3): a w1 cubic and a w3 quadratic, both below their
    observers' orders, leave no error over 25-30 s (bound 1e-7, the
    input's interpolation between samples as at n = 3); a w3 = 0.1 t^3, of
    its observer's order, leaves the derived x1* = A (p_3 E_0(0) + p_4
    E_1(0)) / (E(0) P(0)) = 0.6 (k4 + c0) / (wo^3 k1) with A = 0.6, E =
    (s + 50)^3 (c0 = 150), P = (s + 2)^4 (k1 = 16, k4 = 8), to 1e-3."""
    loop = fb.closed_loop("flc-hodo", M4)
    T = np.arange(0, 30001) * 1e-3
    U = np.vstack([0.2 + 0.1 * T - 0.02 * T ** 2 + 0.001 * T ** 3,
                   -0.1 + 0.05 * T - 0.002 * T ** 2])
    x1 = fb.simulate(loop, T, U, fb.initial_state(loop, 1.0, 1.0)).outputs[0]
    assert np.max(np.abs(x1[T >= 25])) < 1e-7
    U = np.vstack([np.zeros_like(T), 0.1 * T ** 3])
    x1 = fb.simulate(loop, T, U, fb.initial_state(loop, 1.0, 1.0)).outputs[0]
    assert x1[-1] == pytest.approx(0.6 * (8.0 + 150.0) / (50.0 ** 3 * 16.0),
                                   rel=1e-3)


@pytest.mark.parametrize("scale", [0.01, 3.0])
def test_smc_do_reaching_identity_of_order_3(scale):
    """SMC-DO at n = 3 (docs/nth_order.md, 'The paper's peer, SMC-DO'):
    s' = Delta - k sat(s / phi) with Delta = sum_j e_{j,n-j} + sum_m
    sigma_m eps_{m+1} - eps_n' - sum_m sigma_m eps_m'.  For M3 (d1, d3)
    with BNDOs and d held, eps_2 = e_1, eps_3 = 0, so Delta = e_3 +
    sigma_1 e_1 + sigma_2 dhat_1'.  At a random loop state (inside the
    boundary layer at the small scale, outside at the large one), s' from
    the loop's own dynamics (s is affine in the states: a central
    difference along x' is exact to rounding) against Delta - k sat(s/phi),
    1e-8 of the terms' size."""
    s1, s2, k, phi = 2.0, 3.0, 4.0, 0.1
    loop = fb.closed_loop("smc-do", M3, params={"c_s1": s1, "c_s2": s2})
    x = scale * np.random.default_rng(7).uniform(-1, 1, loop.nstates)
    d = np.array([0.25, -0.4])

    def surface(x):
        y = dict(zip(loop.output_labels, loop.output(0, x, d)))
        return y["x3"] + s2 * (y["x2"] + y["d1_hat"]) + s1 * y["x1"], y

    f = loop.dynamics(0, x, d)
    h = 1e-6 / max(1.0, np.abs(f).max())
    (sp, _), (sm, _) = surface(x + h * f), surface(x - h * f)
    rate = (sp - sm) / (2 * h)
    s, y = surface(x)
    dhat1_rate = (dict(zip(loop.output_labels, loop.output(0, x + h * f, d)))
                  ["d1_hat"] - dict(zip(loop.output_labels, loop.output(
                      0, x - h * f, d)))["d1_hat"]) / (2 * h)
    delta = (d[1] - y["d3_hat"]) + s1 * (d[0] - y["d1_hat"]) + \
        s2 * dhat1_rate
    want = delta - k * np.clip(s / phi, -1.0, 1.0)
    assert abs(s) < phi if scale < 1 else abs(s) > phi
    assert rate == pytest.approx(want, abs=1e-8 * (abs(delta) + k))


def test_flc_sldo_hodo_takes_the_fronts_second_derivative():
    """At n = 3 with d in channel 1 the chain needs d'' (docs/nth_order.md,
    'The SLDO'): FLC-SLDO-HODO's law takes the SLDO's dhat, dhat_rate and
    its front's estimate of d'', u = -(a + k1 x1 + k2 (x2 + dhat) + k3 (x3 +
    dhat') + dhat'') / b at a random loop state (1e-12); FLC-SLDO's (a
    filter front, no d'' estimate) leaves the last term out."""
    one = fb.Model(a=a3, b=b3, n=3)
    for kind, second in (("flc-sldo-hodo", True), ("flc-sldo", False)):
        loop = fb.closed_loop(kind, one)
        assert ("dhat_d2" in loop.output_labels) == second
        x = np.random.default_rng(3).uniform(-0.5, 0.5, loop.nstates)
        y = dict(zip(loop.output_labels, loop.output(0, x, [0.2])))
        k = _k(loop, 3)
        nu = k[0] * y["x1"] + k[1] * (y["x2"] + y["dhat"]) + \
            k[2] * (y["x3"] + y["dhat_rate"]) + (y["dhat_d2"] if second
                                                  else 0.0)
        X = (y["x1"], y["x2"], y["x3"])
        assert y["u"] == pytest.approx(-(a3(*X) + nu) / b3(*X), rel=1e-12)
