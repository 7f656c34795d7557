"""The real plants (flc_blocks.plants): their parameters against the cited
sources, their chain-form maps against the physical equations, the DC
motor's open-loop response against its analytic transfer function, and the
vessel's closed loops against their analytic steady states."""

import control as ct
import numpy as np
import pytest

import flc_blocks as fb
from flc_blocks import plants
from flc_blocks.plants import dc_motor, supply_vessel
from flc_blocks.reproduce.plants import design, kinds, plant_study, \
    vessel_current
from flc_blocks.reproduce.study import Study

# The sources' numbers, typed from them (module docstring of plants.py).
FOSSEN_1996 = {"m": 6000e3, "L": 76.2, "g": 9.81, "M11bis": 1.1274,
               "D11bis": 0.0358}
CTMS = {"J": 3.2284e-6, "b": 3.5077e-6, "K": 0.0274, "R": 4.0, "L": 2.75e-6}
#: The motor's parameter of each CTMS symbol.
MOTOR_NAMES = {"J": "J_m", "b": "B_m", "K": "K_m", "R": "R_m", "L": "L_m"}
#: The vessel's main propellers in MSS SIMsupply.m and PythonVehicleSimulator
#: supply.py: thrust coefficient [N/rpm^2], top speed [rpm], time constant [s].
PROPELLER = {"K": 31.2, "n_max": 160.0, "T_n": 1.0}


def _design(kind, plant, bandwidth, scale, **loop):
    """The plant study's parameters (flc_blocks.reproduce.plants.design,
    whose rule scales every parameter of a loop built on the plant's model
    without run-time parameters, `RealPlant.model`)."""
    with pytest.warns(DeprecationWarning, match="model\\(\\) is deprecated"):
        model = plant.model()
    return design(kind, model, bandwidth, scale, **loop)


def test_parameters_are_the_cited_ones():
    """Each number of each source appears in the module docstring beside
    its source, and the plants hold exactly those numbers as their
    run-time parameters, each with a unit and a source (the vessel's
    through the bis scaling M11 = m M'', D11 = m sqrt(g/L) D'')."""
    doc = " ".join(plants.__doc__.split())
    for cite in ("Fossen, S. I. Sagatun", "Control Engineering Practice",
                 "CRAFT/SHIP/models/supply.m", "CRAFT/SHIP/SIMsupply.m",
                 "vehicles/supply.py", "DC Motor Position: System Modeling",
                 "Handbook of Marine Craft"):
        assert cite in doc
    for text in ("1.1274", "0.0358", "76.2", "3.2284", "3.5077", "0.0274",
                 "2.75", "31.2", "160"):
        assert text in doc
    v = supply_vessel()
    f = FOSSEN_1996
    assert v.params == {"M11": v.parameters["M11"].value,
                        "D11": v.parameters["D11"].value}
    assert v.params["M11"] == f["m"] * f["M11bis"]
    assert v.params["D11"] == pytest.approx(
        f["m"] * np.sqrt(f["g"] / f["L"]) * f["D11bis"], rel=1e-15)
    assert f"g = {f['g']} m/s^2" in v.parameters["D11"].source
    m = dc_motor()
    assert m.params == {MOTOR_NAMES[k]: c for k, c in CTMS.items()}
    for p in (v, m):
        assert list(p.parameters) == list(p.params)
        assert all(q.unit and q.source for q in p.parameters.values())
        assert p.u_max > 0 and len(p.noise) == p.order
    assert "assumed" in m.sources["u_max"]
    assert "SIMsupply.m" in v.sources["u_max"] and \
        "assumed" not in v.sources["u_max"]


def test_vessel_thrust_and_lag_are_the_sources():
    """The vessel's limit is its two main propellers' thrust at top speed,
    2 K n_max^2 = 2 x 31.2 x 160^2 N (exactly), and its actuator the
    first-order lag of the propellers' time constant: at any command u and
    thrust u_a, u_a' = (sat(u) - u_a) / T_n, the block's rate limit never
    acting (exact); the motor's actuator is the static 12 V limit."""
    v = supply_vessel()
    U = 2 * PROPELLER["K"] * PROPELLER["n_max"] ** 2
    assert v.u_max == U == 1597440.0 and v.lag == PROPELLER["T_n"]
    act = v.actuator()
    assert (act.input_labels, act.output_labels, act.nstates) == \
        (["u"], ["ua"], 1)
    rng = np.random.default_rng(0)
    for u, ua in zip(rng.uniform(-3 * U, 3 * U, 50),
                     rng.uniform(-U, U, 50)):
        want = (min(max(u, -U), U) - ua) / PROPELLER["T_n"]
        assert act.dynamics(0.0, [ua], [u])[0] == want
    assert act.output(0.0, [0.3 * U], [U])[0] == 0.3 * U
    motor = dc_motor().actuator()
    assert motor.nstates == 0 and motor(20.0) == 12.0 and motor(-3.0) == -3.0


def _motor_physical(x, V, TL):
    """(theta, omega, i)' of the CTMS equations, typed independently."""
    theta, omega, i = x
    c = CTMS
    return np.array([omega,
                     (-c["b"] * omega + c["K"] * i - TL) / c["J"],
                     (-c["R"] * i - c["K"] * omega + V) / c["L"]])


def _chain_rate(p, x, u, w):
    """x' of the chain form: x_i' = x_{i+1} + d_i, x_n' = a + b u + d_n."""
    n = p.order
    d = np.zeros(n)
    for i, di in p.chain_disturbances(w).items():
        d[i - 1] = di
    k = tuple(p.params.values())
    return np.append(x[1:], p.a(*x, *k) + p.b(*x, *k) * u) + d


def test_dc_motor_map_carries_the_physical_equations():
    """Along any state, voltage and load torque, the chain form's x' equals
    the physical equations' rate mapped by the (linear) map's Jacobian:
    d_2 = -T_L/J, the load's coupling d_3 = b T_L / J^2 through friction,
    the voltage in channel 3 only; 1e-9 relative."""
    p = dc_motor()
    rng = np.random.default_rng(1)
    jac = np.column_stack([p.to_chain(e) for e in np.eye(3)])
    for _ in range(20):
        xp = rng.normal(size=3) * [1.0, 50.0, 0.5]
        V, TL = rng.normal() * 6, rng.normal() * 0.01
        want = jac @ _motor_physical(xp, V, TL)
        got = _chain_rate(p, p.to_chain(xp), V, TL)
        np.testing.assert_allclose(got, want, rtol=1e-9,
                                   atol=1e-9 * np.abs(want).max())
        np.testing.assert_allclose(p.to_physical(p.to_chain(xp)), xp,
                                   rtol=1e-12)
    assert p.channel_factors[3] == pytest.approx(-CTMS["b"] / CTMS["J"]
                                          * p.channel_factors[2], rel=1e-15)


def _step_analytic(num, t):
    """Response to a unit step of num(s) / (s ((Js+b)(Ls+R) + K^2)), the
    CTMS transfer function with numerator num (a polynomial, highest power
    first), by partial fractions over its poles 0, p1, p2:
    y = A t + B + C1 e^{p1 t} + C2 e^{p2 t}."""
    c = CTMS
    den = np.polymul([c["J"], c["b"]], [c["L"], c["R"]]) + [0, 0, c["K"] ** 2]
    p1, p2 = np.roots(den)
    lead = den[0]
    N = np.poly1d(num) / lead            # num / (lead s^2 (s-p1)(s-p2))
    dN = N.deriv()
    A = N(0) / (p1 * p2)
    B = dN(0) / (p1 * p2) + N(0) * (p1 + p2) / (p1 * p2) ** 2
    C1 = N(p1) / (p1 ** 2 * (p1 - p2))
    C2 = N(p2) / (p2 ** 2 * (p2 - p1))
    return A * t + B + C1 * np.exp(p1 * t) + C2 * np.exp(p2 * t)


def _physical_ss():
    c = CTMS
    A = [[0, 1, 0], [0, -c["b"] / c["J"], c["K"] / c["J"]],
         [0, -c["K"] / c["L"], -c["R"] / c["L"]]]
    B = [[0, 0], [0, -1 / c["J"]], [1 / c["L"], 0]]
    return ct.ss(A, B, [[1, 0, 0]], 0)


def _chain_ss():
    A, B, E = dc_motor().linear()
    return ct.ss(A, np.hstack([B, E]), [[1, 0, 0]], 0)


@pytest.mark.parametrize("system", [_physical_ss, _chain_ss],
                         ids=["physical", "chain form"])
def test_dc_motor_open_loop_step_is_the_transfer_function(system):
    """Step in V (1 V) and in T_L (1 mN m) from rest, 0-0.2 s: theta of the
    system built from the physical equations and of the one built from the
    chain form's a, b and channels both equal the analytic responses of
    K / (s((Js+b)(Ls+R)+K^2)) and -(Ls+R) / (s((Js+b)(Ls+R)+K^2))
    (partial fractions, no python-control); 1e-10 of the peak."""
    sys = system()
    t = np.linspace(0.0, 0.2, 2001)
    for k, (num, size) in enumerate([([CTMS["K"]], 1.0),
                                     ([-CTMS["L"], -CTMS["R"]], 1e-3)]):
        U = np.zeros((2, t.size))
        U[k] = size
        got = ct.forced_response(sys, t, U).outputs
        want = size * _step_analytic(num, t)
        assert np.abs(got - want).max() < 1e-10 * np.abs(want).max()


def test_dc_motor_plant_block_open_loop_step():
    """The same steps through the toolbox's own plant block, fb.plant of
    the motor (a Model; inputs u, d2, d3 fed V and c_i T_L),
    simulated by fb.simulate (RK4) at 1 us, below the electrical pole's
    1/(R/L) = 0.69 us times RK4's stability bound 2.8: theta equals the
    analytic responses to 1e-10 of the peak."""
    p = dc_motor()
    block = fb.plant(p)
    assert block.input_labels == ["u", "d2", "d3"]
    T = fb.paper_time(0.2, 1e-6)
    for k, (num, size) in enumerate([([CTMS["K"]], 1.0),
                                     ([-CTMS["L"], -CTMS["R"]], 1e-3)]):
        w = np.full(T.size, size)
        signals = p.inputs(w) if k else {"d2": 0 * w, "d3": 0 * w}
        U = [w if k == 0 else 0 * w, signals["d2"], signals["d3"]]
        got = fb.simulate(block, T, U, np.zeros(3)).outputs["x1"]
        want = size * _step_analytic(num, T)
        assert np.abs(got - want).max() < 1e-10 * np.abs(want).max()


def test_dc_motor_poles_are_the_tutorials():
    """The chain form's poles: 0, about -59.226 and -1.4545e6 rad/s, the
    values the tutorial prints (its 'System Analysis' page)."""
    poles = np.sort(np.linalg.eigvals(dc_motor().linear()[0]).real)
    np.testing.assert_allclose(poles, [-1.4545e6, -59.226, 0.0],
                               rtol=5e-5, atol=1e-9)


def test_vessel_map_is_the_paper_form():
    """The vessel's chain form is (1): x1' = x2 + V_c, x2' = -(D11/M11) x2 +
    tau / M11, the current in channel 1 only."""
    p = supply_vessel()
    A, B, E = p.linear()
    M, D = p.params["M11"], p.params["D11"]
    np.testing.assert_array_equal(E, [[1.0], [0.0]])
    np.testing.assert_allclose(A, [[0, 1], [0, -D / M]], rtol=1e-15)
    np.testing.assert_allclose(B, [[0], [1 / M]], rtol=1e-15)


@pytest.fixture(scope="module")
def vessel_runs():
    """FLC, FLC-I, FLC-BNDO, FLC-HODO on the vessel under a constant 0.4 m/s current
    from rest, 800 s at 0.05 s, gains by the study's rule (omega = 0.1)."""
    p = supply_vessel()
    T = fb.paper_time(800.0, 0.05)
    d = np.full(T.size, 0.4)
    out = {}
    for kind in ("flc", "flc-i", "flc-bndo", "flc-hodo"):
        loop = fb.closed_loop(kind, p)
        params = _design(kind, p, 0.1, 0.5)
        r = fb.simulate(loop, T, d, fb.initial_state(loop, 0.0, 0.0),
                        params=params)
        out[kind] = r, params
    return p, out


def test_vessel_flc_offset_is_k2_d_over_k1(vessel_runs):
    """FLC under a constant current: x1* = k2 d / k1 (= 8 m here), x2* = -d
    (the vessel moves through the water as fast as the current, its ground
    speed zero), thrust tau* = -D11 d; 1e-9 relative."""
    p, out = vessel_runs
    r, k = out["flc"]
    d, D = 0.4, p.params["D11"]
    assert r.outputs["x1"][-1] == pytest.approx(k["k2"] * d / k["k1"],
                                                rel=1e-9)
    assert r.outputs["x2"][-1] == pytest.approx(-d, rel=1e-9)
    assert r.outputs["u"][-1] == pytest.approx(-D * d, rel=1e-9)


@pytest.mark.parametrize("kind", ["flc-i", "flc-bndo", "flc-hodo"])
def test_vessel_integral_and_observers_remove_the_offset(vessel_runs, kind):
    """FLC-I, FLC-BNDO and FLC-HODO: zero steady-state position error under the
    constant current (|x1| < 1e-9 m), the same holding thrust -D11 d."""
    p, out = vessel_runs
    r, _ = out[kind]
    assert abs(r.outputs["x1"][-1]) < 1e-9
    assert r.outputs["u"][-1] == pytest.approx(
        -p.params["D11"] * 0.4, rel=1e-9)
    if kind != "flc-i":
        assert r.outputs["dhat"][-1] == pytest.approx(0.4, rel=1e-9)


def test_design_rule():
    """Poles at -omega: FLC's polynomial s^2 + k2 s + k1 = (s + 0.1)^2,
    FLC-I's s^3 + k2 s^2 + k1 s + ki = (s + 0.1)^3; the observer's l1 the
    paper's 5 times omega / sqrt(3), the SLDO's eta the paper's 10 over it."""
    m = supply_vessel()
    p = _design("flc", m, 0.1, 0.5)
    np.testing.assert_allclose([1, p["k2"], p["k1"]], np.poly([-0.1] * 2))
    p = _design("flc-i", m, 0.1, 0.5)
    np.testing.assert_allclose([1, p["k2"], p["k1"], p["ki"]],
                               np.poly([-0.1] * 3))
    sigma = 0.1 / np.sqrt(3)
    assert _design("flc-bndo", m, 0.1, 0.5)["l1"] == pytest.approx(5 * sigma)
    s = _design("flc-sldo", m, 0.1, 1.0)
    assert s["eta"] == pytest.approx(10 / sigma)
    assert s["alpha"] == pytest.approx(0.03 * sigma ** 2 * 2.0)


def test_vessel_current_profile():
    """Steps, a ramp, a sinusoid of a current's scale (|V_c| <= 0.6 m/s)."""
    T = fb.paper_time(1800.0, 0.05)
    v = vessel_current(T)
    assert v.max() == pytest.approx(0.6) and v.min() == 0.0
    assert v[T < 150].max() == 0.0 and np.all(v[(T >= 150) & (T < 600)]
                                              == 0.3)


@pytest.fixture(scope="module")
def study_rows():
    """The study's rows by learner ("-" for the designs without one, "t2nfs"
    the paper's, "scaled", "off"), each keyed by plant, kind, noise and
    limit (60 runs in all, about 15 s once compiled)."""
    out = {}
    for r in plant_study(Study()):
        out.setdefault(r["learner"], {})[
            r["plant"], r["kind"], r["noise"] == "sensors",
            r["limit"] != "none"] = r
    return out


def _paper_rows(study_rows):
    """The rows of the designs as the paper has them (its learner)."""
    return study_rows["-"] | study_rows["t2nfs"]


@pytest.mark.slow
def test_motor_study_rows(study_rows):
    """The motor's rows: FLC's angle at the end of the 0.02 N m step is
    (k3 d2 + d3) / k1 (1e-9), FLC-I's, FLC-BNDO's and FLC-HODO's zero
    (1e-9 of it); the SLDO kinds run (one SLDO per channel), and with the
    learner off or scaled their runs are finite and remove more than 99 %
    of FLC's offset by the end of the step."""
    p = dc_motor()
    rows = {k[1:3]: r for k, r in _paper_rows(study_rows).items()
            if k[0] == "dc_motor" and not k[3]}
    assert {k for k, _ in rows} == {"flc", "flc-i", "flc-bndo", "flc-sldo",
                                    "flc-sldo-hodo", "flc-hodo"}
    k = _design("flc", p, 250.0, 1.0)
    d2, d3 = p.channel_factors[2] * 0.02, p.channel_factors[3] * 0.02
    offset = (k["k3"] * d2 + d3) / k["k1"]
    assert rows["flc", False]["x1_step_end"] == pytest.approx(offset,
                                                              rel=1e-9)
    for kind in ("flc-i", "flc-bndo", "flc-hodo"):
        assert abs(rows[kind, False]["x1_step_end"]) < 1e-9 * abs(offset)
    for learner in ("off", "scaled"):
        for key, r in study_rows[learner].items():
            if key[0] == "dc_motor":
                assert r["diverged"] == 0
                assert abs(r["x1_step_end"]) < 0.01 * abs(offset)


@pytest.mark.slow
def test_vessel_study_rows(study_rows):
    """The study's own rows: FLC's position at the end of the 0.3 m/s step
    is k2 d / k1 = 6 m (1e-9), FLC-I's and FLC-BNDO's zero (1e-9 m),
    noise-free; every design has a noise-free and a noisy row."""
    rows = {k[1:3]: r for k, r in _paper_rows(study_rows).items()
            if k[0] == "supply_vessel" and not k[3]}
    assert rows["flc", False]["x1_step_end"] == pytest.approx(6.0, rel=1e-9)
    for kind in ("flc-i", "flc-bndo"):
        assert abs(rows[kind, False]["x1_step_end"]) < 1e-9
    assert {k for k, _ in rows} == set(kinds(supply_vessel()))
    assert all((k, True) in rows for k, _ in rows)


@pytest.fixture(scope="module")
def motor_runs():
    """FLC, FLC-I, FLC-BNDO, FLC-HODO on the motor under a constant 0.02 N m load
    from rest, 0.2 s at 10 us, gains by the study's rule (omega = 250)."""
    p = dc_motor()
    T = fb.paper_time(0.2, 1e-5)
    signals = p.inputs(np.full(T.size, 0.02))
    out = {}
    for kind in ("flc", "flc-i", "flc-bndo", "flc-hodo"):
        loop = fb.closed_loop(kind, p)
        params = _design(kind, p, 250.0, 0.02 / CTMS["J"])
        U = [signals[name] for name in loop.input_labels]
        r = fb.simulate(loop, T, U, fb.initial_state(loop, 0.0, 0.0, 0.0),
                        params=params)
        out[kind] = r, params
    return p, out


def test_motor_flc_offset_is_the_derived_one(motor_runs):
    """FLC under a constant load: x1* = (k3 d2 + d3) / k1 (docs/nth_order:
    sum_j k_{j+1} d_j / k1), x3* = -d2, and the holding voltage
    V* = R T_L / K (at rest the current carries the load, i = T_L / K);
    1e-9 relative."""
    p, out = motor_runs
    r, k = out["flc"]
    d2, d3 = p.channel_factors[2] * 0.02, p.channel_factors[3] * 0.02
    assert r.outputs["x1"][-1] == pytest.approx((k["k3"] * d2 + d3)
                                                / k["k1"], rel=1e-9)
    assert r.outputs["x3"][-1] == pytest.approx(-d2, rel=1e-9)
    assert r.outputs["u"][-1] == pytest.approx(
        CTMS["R"] * 0.02 / CTMS["K"], rel=1e-9)


@pytest.mark.parametrize("kind", ["flc-i", "flc-bndo", "flc-hodo"])
def test_motor_integral_and_observers_remove_the_offset(motor_runs, kind):
    """FLC-I, FLC-BNDO and FLC-HODO: the shaft held at zero under the constant load
    (|x1| < 1e-9 of FLC's offset), the same holding voltage R T_L / K."""
    p, out = motor_runs
    r, _ = out[kind]
    offset = abs(out["flc"][0].outputs["x1"][-1])
    assert abs(r.outputs["x1"][-1]) < 1e-9 * offset
    assert r.outputs["u"][-1] == pytest.approx(
        CTMS["R"] * 0.02 / CTMS["K"], rel=1e-9)


@pytest.mark.slow
def test_limit_that_never_acts_changes_nothing(study_rows):
    """Where the commanded u never exceeds the limit (the motor's every
    design, the vessel's FLC and FLC-I), the run with the actuator block
    and the applied input in the loop gives the noisy run's numbers
    (1e-12 relative): the block passes u through, FLC-I's anti-windup term
    is zero."""
    for learner, rows in study_rows.items():
        quiet = [k for k, r in rows.items() if k[2] and not k[3]
                 and r.get("over_limit_pct") == 0.0]
        for key in quiet:
            free, limited = rows[key], rows[key[:3] + (True,)]
            for col in ("rms_x1", "max_x1_late", "peak_u", "rms_u"):
                assert limited[col] == pytest.approx(free[col], rel=1e-12)
        if learner in ("scaled", "off"):
            assert {k[:2] for k in quiet} >= {("dc_motor", "flc-sldo"),
                                              ("dc_motor", "flc-sldo-hodo")}
    quiet = [k[:2] for k, r in study_rows["-"].items() if k[2] and not k[3]
             and r.get("over_limit_pct") == 0.0]
    assert set(quiet) >= {("supply_vessel", "flc"),
                          ("supply_vessel", "flc-i"),
                          ("dc_motor", "flc-hodo")}


def test_motor_flc_bndo_poles_are_the_designed_ones():
    """Linearized, the motor's FLC-BNDO loop has the characteristic
    polynomial (s + omega)^3 (s + l)^2: the designed polynomial times each
    channel's BNDO error polynomial (l = 5 omega / sqrt 3, the rule's), the
    electrical pole -R/L cancelled; coefficients to 1e-10 relative (a
    triple root itself moves by eps^(1/3))."""
    p = dc_motor()
    loop = fb.closed_loop("flc-bndo", p)
    params = _design("flc-bndo", p, 250.0, 0.02 / CTMS["J"])
    got = fb.poles(loop, fb.operating_point(loop, params=params),
                   params=params)
    l = 5 * 250.0 / np.sqrt(3)
    assert params["l2_2"] == params["l3_3"] == pytest.approx(l)
    want = np.poly([-250.0] * 3 + [-l] * 2)
    np.testing.assert_allclose(np.poly(got).real, want, rtol=1e-10)


# -- the plants as models with run-time parameters ----------------------------

@pytest.mark.parametrize("make", [supply_vessel, dc_motor])
def test_real_plant_is_taken_wherever_a_model_is(make):
    """A RealPlant is a flc_blocks.Model: the plant block, an observer, the
    laws and every design's loop take it (as model and plant_model), and
    the loop's parameters hold the plant's physical ones at their values."""
    p = make()
    assert isinstance(p, fb.Model)
    name = p.names[0]
    for sys in (fb.plant(p), fb.bndo(p, disturbance=name), fb.flc(p),
                fb.flc_bndo(p), fb.smc_do(p)):
        assert p.params.items() <= sys.params.items()
    for kind in kinds(p):
        for loop in (fb.closed_loop(kind, p),
                     fb.closed_loop(fb.controller(kind, p), p)):
            assert p.params.items() <= loop.params.items(), kind


def test_motor_inertia_is_a_run_time_parameter():
    """J doubled at run time (params={"J_m": 2 J}, the load's channels
    computed for it) compiles nothing new and moves FLC's offset under
    0.02 N m to (k3 d2 + d3) / k1 of the new d2 = -T_L / J, d3 = b T_L / J^2
    (1e-9 relative), the holding voltage staying R T_L / K."""
    from flc_blocks.simulation import programs
    p = dc_motor()
    loop = fb.sample(fb.closed_loop("flc", p), 1e-5)
    T = fb.paper_time(0.2, 1e-5)
    x0 = fb.initial_state(loop, 0.0)
    k = fb.pole_placement([-250.0] * 3)
    runs = {}
    for J in (CTMS["J"], 2 * CTMS["J"]):
        params = k | {"J_m": J}
        signals = p.inputs(np.full(T.size, 0.02), params={"J_m": J})
        U = [signals[s] for s in loop.input_labels]
        runs[J] = fb.simulate(loop, T, U, x0, params=params).outputs
        if J == CTMS["J"]:
            compiled = dict(programs.PROGRAMS)
    assert programs.PROGRAMS.keys() == compiled.keys()
    for J, y in runs.items():
        d2, d3 = -0.02 / J, CTMS["b"] * 0.02 / J ** 2
        assert y[0, -1] == pytest.approx((k["k3"] * d2 + d3) / k["k1"],
                                         rel=1e-9)
        assert y[-1, -1] == pytest.approx(CTMS["R"] * 0.02 / CTMS["K"],
                                          rel=1e-9)
    assert runs[CTMS["J"]][0, -1] != runs[2 * CTMS["J"]][0, -1]


def test_overrides_at_construction_and_the_channels_follow():
    """dc_motor(params=...) sets values over the source's (marked given in
    `parameters`), its channels follow them, d3 = -(b/J) d2 (1e-15); the
    vessel's mass likewise, b = 1/M11; an unknown name is refused, naming
    the plant's parameters."""
    J = 2 * CTMS["J"]
    heavy = dc_motor(params={"J_m": J})
    assert heavy.params["J_m"] == J and heavy.params["K_m"] == CTMS["K"]
    assert heavy.parameters["J_m"].source.startswith("given")
    assert heavy.channel_factors[2] == -1.0 / J
    assert heavy.channel_factors[3] == pytest.approx(-CTMS["b"] / J
                                              * heavy.channel_factors[2], rel=1e-15)
    assert dc_motor().chain_disturbances(1.0, params={"J_m": J}) == \
        heavy.chain_disturbances(1.0)
    v = supply_vessel(params={"M11": 2 * supply_vessel().params["M11"]})
    assert v.linear()[1][1, 0] == 1.0 / v.params["M11"]
    for bad in ({"J": J}, {"M11": 1.0}):
        with pytest.raises(ValueError, match="has no parameter .* its "
                           "parameters are \\['J_m'"):
            dc_motor(params=bad)


def test_model_method_is_the_old_form_bit_for_bit():
    """RealPlant.model() (flc_blocks 0.1) warns; its Model has no run-time
    parameters (a, b at the sources' values) and its loop runs bit for bit
    as the plant's; a plant of other values refuses it."""
    p = dc_motor()
    with pytest.warns(DeprecationWarning, match=r"dc_motor\(\) itself"):
        old = p.model()
    assert old.params == {} and old.n == 3 and old.disturbances == \
        p.disturbances
    T = fb.paper_time(0.02, 1e-5)
    signals = p.inputs(np.full(T.size, 0.02))
    y = []
    for model in (old, p):
        loop = fb.closed_loop("flc-bndo", model)
        U = [signals[s] for s in loop.input_labels]
        y.append(fb.simulate(loop, T, U, fb.initial_state(loop, 0.0),
                             params=fb.pole_placement([-250.0] * 3)).outputs)
    np.testing.assert_array_equal(y[0], y[1])
    with pytest.warns(DeprecationWarning), \
            pytest.raises(ValueError, match="pass the plant itself"):
        dc_motor(params={"R_m": 5.0}).model()


def test_plants_pickle():
    """A RealPlant pickles (its functions are module-level) and compares
    equal after the round trip."""
    import pickle
    for p in (supply_vessel(), dc_motor(params={"J_m": 1e-5})):
        assert pickle.loads(pickle.dumps(p)) == p
