"""`fb.simulate` as a drop-in for `control.input_output_response`: each
idiom of the five causes of the drop-in issue run through both, the results
compared (values, shapes, names, warnings).

python-control 0.10.2 (the version ``pyproject.toml`` floors and the venv
has).  Tolerances: a discrete loop equals python-control to rounding
(1e-12, as tests/test_simulate.py); a continuous one is compared with a
tight python-control run (RK45, rtol 1e-10, atol 1e-12) at the tolerance
each test states.
"""

import warnings

import numpy as np
import pytest
import control as ct

import flc_blocks as fb
from flc_blocks.simulation import simulate
from conftest import DT

T_S = fb.paper_time(0.5, DT)
D_S = fb.step(T_S, 0.2, 0.5)


def both(loop, T, U, X0, **kw):
    """The same call through python-control and fb.simulate."""
    return (ct.input_output_response(loop, T, U, X0, **kw),
            simulate(loop, T, U, X0, **kw))


# ---------------------------------------------- 1. states kept by default


def test_states_kept_as_python_control_keeps_them():
    loop = fb.sample(fb.closed_loop("flc-bndo"), DT)
    X0 = fb.initial_state(loop, 1.0, 1.0)
    ref, r = both(loop, T_S, D_S, X0)
    assert r.nstates == ref.nstates == loop.nstates
    assert r.state_labels == ref.state_labels
    np.testing.assert_allclose(r.states, ref.states, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.x, ref.x, rtol=0, atol=1e-12)
    # unpacking: two values by default, three with return_x (as ct)
    assert len(tuple(r)) == len(tuple(ref)) == 2
    t, y, x = r(return_x=True)
    np.testing.assert_allclose(x, ref(return_x=True)[2], rtol=0, atol=1e-12)
    pytest.importorskip("pandas")
    assert list(r.to_pandas().columns) == list(ref.to_pandas().columns)
    np.testing.assert_allclose(r.to_pandas().to_numpy(),
                               ref.to_pandas().to_numpy(), rtol=0,
                               atol=1e-12)


def test_a_system_without_states_has_none():
    gain = ct.ss([], [], [], [[2.0]], inputs="u", outputs="y", name="g")
    ref, r = both(gain, T_S, D_S, 0.0)
    assert r.x is None and ref.x is None
    assert r.nstates == ref.nstates == 0
    for resp in (r, ref):       # python-control 0.10.2 fails the same way
        with pytest.raises(AttributeError):
            resp.states
    np.testing.assert_allclose(r.outputs, ref.outputs, rtol=0, atol=1e-15)


def test_combined_responses_keep_states():
    loop = fb.sample(fb.closed_loop("flc"), DT)
    X0 = fb.initial_state(loop, 1.0, 1.0)
    refs = [ct.input_output_response(loop, T_S, s * D_S, X0)
            for s in (1.0, 2.0)]
    mine = [simulate(loop, T_S, s * D_S, X0) for s in (1.0, 2.0)]
    ref, r = ct.combine_time_responses(refs), ct.combine_time_responses(mine)
    assert r.x.shape == ref.x.shape
    np.testing.assert_allclose(r.x, ref.x, rtol=0, atol=1e-12)


def test_lean_runs_ask_for_it():
    loop = fb.sample(fb.closed_loop("flc-bndo"), DT)
    X0 = fb.initial_state(loop, 1.0, 1.0)
    full = simulate(loop, T_S, D_S, X0)
    lean = simulate(loop, T_S, D_S, X0, return_states=False)
    assert lean.x is None and lean.nstates == 0
    with pytest.raises(AttributeError, match="memory-lean"):
        lean.states
    np.testing.assert_array_equal(lean.outputs, full.outputs)
    some = simulate(loop, T_S, D_S, X0, outputs=["x1", "dhat"])
    assert some.output_labels == ["x1", "dhat"] and some.x is None
    np.testing.assert_array_equal(some.outputs["dhat"], full.outputs["dhat"])
    kept = simulate(loop, T_S, D_S, X0, outputs="x1", return_states=True)
    np.testing.assert_array_equal(kept.states, full.states)
    with pytest.raises(ValueError, match="outputs: 'nope'"):
        simulate(loop, T_S, D_S, X0, outputs=["nope"])


# --------------------------------- 4. the toolbox's warnings, by category


def _user_lag():
    return ct.nlsys(lambda t, x, u, p: x + DT * (u - x) / 0.05,
                    lambda t, x, u, p: x,
                    inputs="u", outputs="ua", states="v", name="lag",
                    dt=DT)


def test_warnings_have_their_own_category():
    """Under "error" for every other warning, a diagram with a user's
    ct.nlsys runs in both once FlcBlocksWarning is ignored, and gives the
    same numbers; the warning is a UserWarning of the toolbox's class."""
    model = fb.paper_model()
    lag = _user_lag()
    loop = ct.interconnect(
        [fb.plant(model, dt=DT), fb.flc(model, name="ctrl", dt=DT), lag],
        connections=[["lag.u", "ctrl.u"], ["plant.u", "lag.ua"],
                     ["ctrl.x1", "plant.x1"], ["ctrl.x2", "plant.x2"]],
        inplist=["plant.d"], inputs="d", outlist=["plant.x1"],
        outputs=["x1"], name="with_lag", dt=DT)
    with pytest.warns(fb.FlcBlocksWarning, match="'lag'") as caught:
        simulate(loop, T_S, D_S, [1.0, 1.0, 0.0], compile=False)
    assert issubclass(caught[0].category, UserWarning)
    assert not issubclass(caught[0].category, RuntimeWarning)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", fb.FlcBlocksWarning)
        ref = ct.input_output_response(loop, T_S, D_S, [1.0, 1.0, 0.0])
        r = simulate(loop, T_S, D_S, [1.0, 1.0, 0.0], compile=False)
    np.testing.assert_allclose(r.outputs, ref.outputs, rtol=0, atol=1e-12)


@pytest.mark.parametrize("kind", fb.KINDS)
def test_the_toolboxs_own_diagrams_do_not_warn(kind):
    loop = fb.closed_loop(kind)
    T = fb.paper_time(0.2, DT)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        simulate(loop, T, fb.step(T, 0.1, 0.5),
                 fb.initial_state(loop, 1.0, 1.0))


# --------------------------------------------- 5. a list of systems


def test_a_list_of_systems_gives_a_response_list():
    loops = [fb.sample(fb.closed_loop("flc"), DT), fb.sample(fb.closed_loop("flc-bndo"), DT)]
    X0 = 0.5                # every state of each loop, as ct reads it
    refs = ct.input_output_response(loops, T_S, D_S, X0)
    mine = simulate(loops, T_S, D_S, X0)
    assert type(mine) is type(refs) is ct.TimeResponseList
    assert len(mine) == len(refs) == 2
    for r, ref in zip(mine, refs):
        assert r.sysname == ref.sysname
        assert r.output_labels == ref.output_labels
        np.testing.assert_allclose(r.outputs, ref.outputs, rtol=0,
                                   atol=1e-12)
        np.testing.assert_allclose(r.states, ref.states, rtol=0, atol=1e-12)


# ------------------------------- 2. accuracy that does not depend on T

TIGHT = {"rtol": 1e-10, "atol": 1e-12}


@pytest.mark.parametrize("T", [np.linspace(0, 10, 21), np.linspace(0, 60, 61)],
                         ids=["h=0.5", "h=1"])
def test_coarse_grid_matches_a_tight_python_control_run(T):
    """The issue's cases: FLC-BNDO, d = 0.5, a grid of 0.5 s and 1 s, no
    substeps chosen.  Before: max |x1 error| 0.132, and a non-finite state
    at 5 s; python-control at its default tolerances: 4.8e-4, 3.1e-4.  The
    acceptance asks for 1e-3; measured 1.7e-6 and 8.6e-7 (the step chosen
    from the fastest mode, |lambda| = 5: h = 0.05 s)."""
    loop = fb.closed_loop("flc-bndo")
    X0 = fb.initial_state(loop, 1.0, 1.0)
    d = np.full(T.size, 0.5)
    ref = ct.input_output_response(loop, T, d, X0, solve_ivp_kwargs=TIGHT)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = simulate(loop, T, d, X0, compile=False)
    assert r.outputs.shape == ref.outputs.shape
    assert r.output_labels == ref.output_labels
    np.testing.assert_allclose(r.outputs["x1"], ref.outputs["x1"], rtol=0,
                               atol=1e-5)
    # every output and state (u reaches -4.1: 1.8e-5 measured on it)
    np.testing.assert_allclose(r.outputs, ref.outputs, rtol=0, atol=1e-4)
    np.testing.assert_allclose(r.states, ref.states, rtol=0, atol=1e-4)
    # python-control's max_step sets the internal step
    fine = simulate(loop, T, d, X0, compile=False,
                    solve_ivp_kwargs={"max_step": 0.05})
    np.testing.assert_array_equal(fine.outputs, r.outputs)


def test_batch_runs_choose_the_step_as_simulate_does():
    loop = fb.closed_loop("flc-bndo")
    X0 = fb.initial_state(loop, 1.0, 1.0)
    T = np.linspace(0, 10, 21)
    Us = [np.full(T.size, 0.5), np.full(T.size, 0.25)]
    runs = fb.simulate_batch(loop, T, Us, X0, compile=False)
    for U, r in zip(Us, runs):
        np.testing.assert_array_equal(
            r.outputs, simulate(loop, T, U, X0, compile=False).outputs)
    table = fb.simulate_batch(loop, T, Us, X0, compile=False,
                              reduce={"x1_end": ("final", "x1")})
    np.testing.assert_array_equal(
        table["x1_end"], [r.outputs["x1"][-1] for r in runs])


def test_a_forced_step_that_is_wrong_says_so():
    loop = fb.closed_loop("flc-bndo")
    X0 = fb.initial_state(loop, 1.0, 1.0)
    T = np.linspace(0, 10, 21)
    d = np.full(T.size, 0.5)
    with pytest.warns(fb.FlcBlocksWarning, match=r"inaccurate.*\|lambda\| "
                      r"= 5\b"):
        simulate(loop, T, d, X0, substeps=1, compile=False)
    T = np.linspace(0, 60, 61)
    with pytest.warns(fb.FlcBlocksWarning, match="outside RK4's stability "
                      "region for the mode -5"), \
            np.errstate(over="ignore", invalid="ignore"):   # as Python
        with pytest.raises(FloatingPointError, match="not finite"):
            simulate(loop, T, np.full(T.size, 0.5), X0, compile=False,
                     solve_ivp_kwargs={"max_step": 1.0})


def test_the_paper_grid_is_stepped_on_its_own_points():
    """At 1 ms the default step is the grid's, bit for bit, and no
    linearization is made (nothing warns, even a loop whose filter modes
    would ask for a finer step on a coarse grid)."""
    loop = fb.closed_loop("flc-sldo")
    T = fb.paper_time(0.3, DT)
    d = fb.step(T, 0.1, 0.5)
    X0 = fb.initial_state(loop, 1.0, 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        default = simulate(loop, T, d, X0, compile=False)
    np.testing.assert_array_equal(
        default.outputs, simulate(loop, T, d, X0, substeps=1,
                                  compile=False).outputs)


# ------------------------------------------ 3. solve_ivp's arguments


def bound(kw, y):
    """10 (atol + rtol max |y|): each accepted step's estimated error is
    below atol + rtol |y|, and the stable loops damp older errors; two runs
    of the same method differ by that much where one accept-or-reject
    decision goes the other way on a rounding difference."""
    return 10 * (kw.get("atol", 1e-6) + kw.get("rtol", 1e-3)
                 * np.abs(y).max())


def test_scipys_methods_as_python_control_runs_them():
    """Tolerances or a method: scipy's solve_ivp on the compiled program's
    derivative, as python-control runs it on the diagram's: the same
    solver on the same equations, against python-control with the same
    options on the paper's FLC-BNDO loop, within `bound`."""
    loop = fb.closed_loop("flc-bndo")
    X0 = fb.initial_state(loop, 1.0, 1.0)
    T = fb.paper_time(6.0, 0.01)
    d = fb.step(T, 2.0, 0.5)
    for method, kw in (("RK45", {"rtol": 1e-6, "atol": 1e-9}),
                       ("RK45", {"rtol": 1e-3}),
                       ("RK45", {"rtol": 1e-4, "max_step": 0.05,
                                 "first_step": 1e-3}),
                       ("LSODA", {}), ("Radau", {"rtol": 1e-6})):
        ref = ct.input_output_response(loop, T, d, X0, solve_ivp_kwargs=kw,
                                       solve_ivp_method=method)
        for compile in (True, False):
            r = simulate(loop, T, d, X0, solve_ivp_kwargs=kw,
                         solve_ivp_method=method, compile=compile)
            assert r.output_labels == ref.output_labels
            np.testing.assert_allclose(r.outputs, ref.outputs, rtol=0,
                                       atol=bound(kw, ref.outputs))
            np.testing.assert_allclose(r.states, ref.states, rtol=0,
                                       atol=bound(kw, ref.states))
            assert r.solver_stats["nfev"] > 0
    # responses at other times (evaluation_times), as python-control's
    kw = {"rtol": 1e-6, "atol": 1e-9}
    te = np.linspace(0.05, 5.95, 7)
    at_ref = ct.input_output_response(loop, T, d, X0, solve_ivp_kwargs=kw,
                                      evaluation_times=te)
    at = simulate(loop, T, d, X0, solve_ivp_kwargs=kw, evaluation_times=te)
    np.testing.assert_array_equal(at.time, at_ref.time)
    np.testing.assert_allclose(at.outputs, at_ref.outputs, rtol=0,
                               atol=bound(kw, at_ref.outputs))
    # tolerances without a method: python-control's default method, RK45
    np.testing.assert_array_equal(
        simulate(loop, T, d, X0, solve_ivp_kwargs=kw).outputs,
        simulate(loop, T, d, X0, solve_ivp_kwargs=kw,
                 solve_ivp_method="RK45").outputs)


def test_rk45_on_the_sldo_against_solve_ivp():
    """FLC-SLDO (T2NFS learner, sgn with sgn_delta): against scipy's
    solve_ivp on python-control's right-hand side of the same loop; the
    same method on the same equations takes as many evaluations within
    10 % (the learner's switching makes the step sequences part where a
    rounding difference turns a decision)."""
    from scipy.integrate import solve_ivp
    loop = fb.closed_loop("flc-sldo")
    X0 = fb.initial_state(loop, 1.0, 1.0)
    T = fb.paper_time(1.0, 0.01)
    d = fb.step(T, 0.5, 0.5)
    kw = {"rtol": 1e-6, "atol": 1e-9}
    r = simulate(loop, T, d, X0, solve_ivp_kwargs=kw)
    loop._update_params({})
    sol = solve_ivp(lambda t, x: loop._rhs(t, x, [np.interp(t, T, d)]),
                    (T[0], T[-1]), X0, t_eval=T, method="RK45", **kw)
    np.testing.assert_allclose(r.states, sol.y, rtol=0,
                               atol=bound(kw, sol.y))
    assert abs(r.solver_stats["nfev"] - sol.nfev) <= 0.1 * sol.nfev


def test_solver_arguments_are_checked():
    loop = fb.closed_loop("flc")
    T = fb.paper_time(2.0, 0.01)
    d = fb.step(T, 1.0, 0.5)
    with pytest.raises(ValueError, match="'Euler' is not a solve_ivp "
                                         "method; one of.*'LSODA'"):
        simulate(loop, T, d, [1, 1], solve_ivp_method="Euler")
    with pytest.raises(ValueError, match="substeps"):
        simulate(loop, T, d, [1, 1], solve_ivp_method="RK45", substeps=2)
    with pytest.raises(ValueError, match=r"unknown option\(s\) "
                                         r"\['events'\]"):
        simulate(loop, T, d, [1, 1], solve_ivp_kwargs={"events": None})
