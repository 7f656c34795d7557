"""The fused simulator against control.input_output_response on the same
systems, called as python-control is called (tolerances: tests/conftest.py).
No timing here: speed is measured in benchmarks/.
"""

import warnings

import numpy as np
import pytest
import control as ct

import flc_blocks as fb
from flc_blocks.simulation import simulate
from conftest import (simulate as ct_simulate, DT, T, D, T_SL, D_SL, T_SLD,
                      D_SLD, inputs, assert_discrete_equal,
                      assert_continuous_close)

CONVENTIONAL = [(k, n) for k in ("flc", "flc-i", "flc-bndo")
                for n in (False, True)]
# ct's discrete runs are slow (Python per step); a discrete loop equals ct
# to rounding at every step, so the quick selection checks the nominal part
# and the step at 2 s (2.5 s), the slow one the whole 6 s scenario.  The
# tests of the call itself (names, aliases, initial states) run on 0.5 s.
T_Q, D_Q = T[:2501], D[:2501]
T_CALL, D_CALL = T[:501], D[:501]


def _loop(kind, noisy):
    """The paper's loop of ``kind``, with measurement noise if ``noisy``."""
    return fb.closed_loop(kind, sensor=fb.measurement_noise(2)
                          if noisy else None)


@pytest.mark.parametrize("horizon", [
    "2.5 s", pytest.param("6 s", marks=pytest.mark.slow)])
@pytest.mark.parametrize("kind, noisy", CONVENTIONAL)
def test_discrete_loops_match_ct(kind, noisy, horizon):
    Th, Dh = (T_Q, D_Q) if horizon == "2.5 s" else (T, D)
    loop = fb.sample(_loop(kind, noisy), DT)
    U, X0 = inputs(loop, Th, Dh, seed=1), fb.initial_state(loop, 1.0, 1.0)
    ref = ct_simulate(loop, Th, U, x0=(1.0, 1.0))
    assert_discrete_equal(simulate(loop, Th, U, X0, return_x=True), ref)
    assert_discrete_equal(simulate(loop, Th, U, X0, compile=False), ref)


@pytest.mark.slow
@pytest.mark.parametrize("kind, noisy", CONVENTIONAL)
def test_continuous_loops_match_ct(kind, noisy):
    """The whole 6 s scenario without noise; with noise, whose kinks at
    every sample make ct's RK45 step at each (minutes for 6 s), the first
    0.5 s: 500 noise samples, the scenario's other parts being checked
    without noise here and with it on the discrete loops."""
    loop = _loop(kind, noisy)
    T_, D_ = (T_CALL, D_CALL) if noisy else (T, D)
    U, X0 = inputs(loop, T_, D_, seed=2), fb.initial_state(loop, 1.0, 1.0)
    ref = ct_simulate(loop, T_, U)
    fast = simulate(loop, T_, U, X0)
    # noise, interpolated linearly, has a kink at every sample: RK45 steps
    # across them (max_step 0.01), RK4 steps between them
    assert_continuous_close(fast, ref, 1e-4 if noisy else 2e-5)
    # the Python fallback runs the same program
    slow = simulate(loop, T_, U, X0, compile=False)
    np.testing.assert_allclose(slow.outputs, fast.outputs, rtol=0,
                               atol=1e-12)


@pytest.mark.parametrize("noisy", [False, pytest.param(
    True, marks=pytest.mark.slow)])
def test_discrete_flc_sldo_matches_ct(noisy):
    """The SLDO is an interconnect discretized as one block, nested in the
    loop: one RK4 step of the whole observer per sample."""
    loop = fb.sample(_loop("flc-sldo", noisy), DT)
    U, X0 = inputs(loop, T_SLD, D_SLD, seed=3), fb.initial_state(loop, 1.0, 1.0)
    ref = ct_simulate(loop, T_SLD, U)
    assert_discrete_equal(simulate(loop, T_SLD, U, X0, return_x=True), ref)


@pytest.mark.slow
def test_continuous_flc_sldo_matches_ct():
    """The SLDO's fast loop (poles near -35 +- 357j, u peaks near 150 after
    the step) needs RK4 substeps: 4 per 1 ms sample."""
    loop = fb.closed_loop("flc-sldo")
    X0 = fb.initial_state(loop, 1.0, 1.0)
    ref = ct_simulate(loop, T_SL, D_SL)
    assert_continuous_close(simulate(loop, T_SL, D_SL, X0, substeps=4),
                            ref)


def test_type1_learner_discrete_matches_ct():
    loop = fb.sample(fb.closed_loop(fb.controller(
        "flc-sldo", learner=fb.t2nfs(type2=False))), DT)
    ref = ct_simulate(loop, T_SLD, D_SLD)
    assert_discrete_equal(
        simulate(loop, T_SLD, D_SLD, fb.initial_state(loop, 1.0, 1.0),
                 return_states=True), ref)


@pytest.mark.slow
def test_rk4_beats_the_reference_tolerance():
    """Against solve_ivp at rtol 1e-11, atol 1e-13, max_step 1e-3, RK4 at
    1 ms is within 1e-8 on FLC-BNDO: the 2e-5 bound above is ct's error."""
    loop = fb.closed_loop("flc-bndo")
    X0 = fb.initial_state(loop, 1.0, 1.0)
    ref = ct.input_output_response(
        loop, T, D, X0, solve_ivp_kwargs={"rtol": 1e-11, "atol": 1e-13,
                                          "max_step": 1e-3})
    r = simulate(loop, T, D, X0)
    np.testing.assert_allclose(r.outputs, ref.outputs, rtol=0, atol=1e-8)


def user_loop(dt):
    """Plant + FLC with a first-order ss filter on the measured x1 and a
    summing junction adding an input v to the control, all wired by name."""
    model = fb.paper_model()
    a = np.exp(-20.0 * dt) if dt else -20.0      # exact ZOH when discrete
    filt = ct.ss(a, 1.0 - a if dt else 20.0, 1.0, 0.0, inputs="x1",
                 outputs="x1f", states="xf", name="filt", dt=dt)
    blocks = [fb.plant(model, dt=dt), fb.flc(model, name="ctrl", dt=dt),
              filt, ct.summing_junction(["uc", "v"], "u", name="add",
                                        dt=dt)]
    return ct.interconnect(
        blocks, connections=[["plant.u", "add.u"], ["add.uc", "ctrl.u"],
                             ["filt.x1", "plant.x1"], ["ctrl.x1", "filt.x1f"],
                             ["ctrl.x2", "plant.x2"]],
        inplist=[["plant.d"], ["add.v"]], inputs=["d", "v"],
        outlist=["plant.x1", "plant.x2", "add.u", "add.v"],
        outputs=["x1", "x2", "u", "v_out"], name="user", dt=dt)


@pytest.mark.parametrize("dt", [0, DT])
def test_user_interconnect_with_linear_blocks(dt):
    loop = user_loop(dt)
    U = np.vstack([D, 0.2 * np.sin(3 * T)])
    X0 = [1.0, 1.0, 1.0]
    ref = ct.input_output_response(
        loop, T, U, X0, **({} if dt else {"solve_ivp_kwargs": {
            "rtol": 1e-8, "atol": 1e-10, "max_step": 0.01}}))
    r = simulate(loop, T, U, X0)
    if dt:
        assert_discrete_equal(r, ref)
    else:
        assert_continuous_close(r, ref)
    # outputs may name a block's input (output_map spans sub-inputs)
    np.testing.assert_allclose(r.outputs["v_out"], U[1], atol=1e-12)


def test_nested_interconnect_discretized_as_one_block():
    """BNDO + FLC-BNDO wired as one interconnect, discretized as a whole
    (as the SLDO is), inside a loop with a discrete plant."""
    model = fb.paper_model()
    inner = ct.interconnect(
        [fb.bndo(model, name="obs"), fb.flc_bndo(model, name="ctrl")],
        connections=[["obs.u", "ctrl.u"], ["ctrl.dhat", "obs.dhat"]],
        inplist=[["obs.x1", "ctrl.x1"], ["obs.x2", "ctrl.x2"]],
        inputs=["x1", "x2"], outlist=["ctrl.u", "obs.dhat"],
        outputs=["u", "dhat"], name="oc")
    oc = fb.discretize(inner, DT)
    loop = ct.interconnect(
        [fb.plant(model, dt=DT), oc],
        connections=[["plant.u", "oc.u"], ["oc.x1", "plant.x1"],
                     ["oc.x2", "plant.x2"]],
        inplist=["plant.d"], inputs="d", outlist=["plant.x1", "oc.dhat"],
        outputs=["x1", "dhat"], name="nested")
    X0 = fb.initial_state(loop, 1.0, 1.0)
    ref = ct.input_output_response(loop, T_Q, D_Q, X0)
    assert_discrete_equal(simulate(loop, T_Q, D_Q, X0, return_x=True), ref)


def test_response_has_ct_names_and_shapes():
    loop = fb.sample(fb.closed_loop("flc-bndo", sensor=fb.measurement_noise(2)), DT)
    U, X0 = inputs(loop, T_CALL, D_CALL), fb.initial_state(loop, 1.0, 1.0)
    ref = ct.input_output_response(loop, T_CALL, U, X0)
    r = simulate(loop, T_CALL, U, X0, return_states=True)
    assert isinstance(r, ct.TimeResponseData)
    for attr in ("output_labels", "input_labels", "state_labels", "sysname"):
        assert getattr(r, attr) == getattr(ref, attr)
    assert r.outputs.shape == ref.outputs.shape
    assert r.states.shape == ref.states.shape
    # a memory-lean run asks for it
    lean = simulate(loop, T_CALL, U, X0, return_states=False)
    assert lean.x is None
    with pytest.raises(AttributeError, match="return_states=True"):
        lean.states
    t, y = lean
    np.testing.assert_array_equal(y, r.outputs)
    np.testing.assert_array_equal(r.inputs, ref.inputs)
    t, y, x = simulate(loop, T_CALL, U, X0, return_states=True)
    assert x.shape == ref.states.shape
    assert r.outputs["dhat"].shape == T_CALL.shape
    # a single-output system squeezes like ct
    model = fb.paper_model()
    one = ct.interconnect(
        [fb.plant(model, dt=DT), fb.flc(model, name="ctrl", dt=DT)],
        connections=[["plant.u", "ctrl.u"], ["ctrl.x1", "plant.x1"],
                     ["ctrl.x2", "plant.x2"]], inplist=["plant.d"],
        inputs="d", outlist=["plant.x1"], outputs="x1", name="siso")
    assert simulate(one, T, D, [1, 1]).outputs.shape == T.shape


@pytest.mark.parametrize("tier", ["fused", "tables"])
@pytest.mark.parametrize("kind, options", [
    ("flc-bndo", dict),
    ("flc-sldo", dict),                                 # T2NFS, hodo
    ("flc-sldo", lambda: {"front": fb.levant_differentiator()}),
    ("flc-sldo", lambda: {"learner": fb.consequent_learner()})],
    ids=["flc-bndo", "flc-sldo", "levant", "consequent"])
def test_steps_allocate_nothing(kind, options, tier):
    """A compiled step allocates nothing: numba's own count of heap
    allocations (NRT statistics) is the same for a run of 0.2 s as for one
    of 0.4 s, so the run's allocations (its result arrays) do not grow
    with the number of steps (the learners' memberships live on the stack,
    `flc_blocks.realization.scratch`)."""
    nrt = pytest.importorskip("numba.core.runtime._nrt_python")
    loop = fb.sample(fb.closed_loop(fb.controller(kind, **options())), DT)
    X0 = fb.initial_state(loop, 1.0, 1.0)

    def allocations(n):
        simulate(loop, T[:n], D[:n], X0, compile=tier)          # compiled
        before = nrt.memsys_get_stats_alloc()
        simulate(loop, T[:n], D[:n], X0, compile=tier)
        return nrt.memsys_get_stats_alloc() - before

    enabled = nrt.memsys_stats_enabled()
    nrt.memsys_enable_stats()
    try:
        short, long = allocations(201), allocations(401)
    finally:
        if not enabled:
            nrt.memsys_disable_stats()
    assert long == short, (short, long)


def test_unowned_views_the_same_memory():
    """Compiled, `unowned` of an array is a view of its memory (a write
    through a slice of it lands in the array) and of a typed list its
    items; in plain Python it is the object itself."""
    numba = pytest.importorskip("numba")
    import numba.typed
    from flc_blocks.realization import unowned, _compiled_scratch
    _compiled_scratch()

    @numba.njit
    def through(a, items):
        v = unowned(a)
        v[1:3][0] = 7.0
        return v.size, unowned(items)[1]

    a, items = np.zeros(4), numba.typed.List([1.0, 2.5])
    assert through(a, items) == (4, 2.5)
    np.testing.assert_array_equal(a, [0.0, 7.0, 0.0, 0.0])
    assert unowned(a) is a


def test_scratch_needs_a_constant_size():
    """`scratch` puts the array on the stack only for a size fixed at
    compile time; a kernel asking for a run-time size is refused with the
    rule when it is compiled."""
    numba = pytest.importorskip("numba")
    from flc_blocks.realization import scratch

    def make(jit):
        @jit
        def output(t, x, u, p, y):
            y[0] = scratch(int(p[0])).size              # a run-time size
        return None, output

    _, output, _ = fb.Kernel(make, params={"n": 4.0}).functions(numba.njit)
    with pytest.raises(TypeError, match="n must be a constant"):
        output(0.0, np.zeros(0), np.zeros(0), np.array([4.0]), np.zeros(1))
    assert scratch(4).shape == (4,)                     # plain Python


def test_run_arrays_on_the_stack_or_the_heap(monkeypatch):
    """The fused run keeps its work arrays on the stack up to
    `codegen.STACK_FLOATS` floats and allocates them above; both give the
    same numbers, bit for bit."""
    from flc_blocks.simulation import codegen
    runs = {}
    for where, limit in (("stack", codegen.STACK_FLOATS), ("heap", 0)):
        monkeypatch.setattr(codegen, "STACK_FLOATS", limit)
        loop = fb.sample(fb.closed_loop("flc-bndo"), DT)   # its program generated
        source = fb.program_info(loop, compile="fused")["source"]
        assert ("_scratch(" in source) == (where == "stack")
        assert ("np.empty(" in source) == (where == "heap")
        runs[where] = simulate(loop, T_Q, D_Q, fb.initial_state(loop, 1.0, 1.0),
                               compile="fused").outputs
    np.testing.assert_array_equal(runs["stack"], runs["heap"])


@pytest.mark.parametrize("compile", [True, False])
def test_non_finite_state_raises_with_time_and_name(compile):
    unstable = ct.ss(800.0, 1.0, 1.0, 0.0, inputs="w", outputs="y",
                     states="blowup", name="unstable")
    T1 = fb.paper_time(2.0, DT)
    with pytest.raises(FloatingPointError, match=r"'blowup'.*t = "):
        simulate(unstable, T1, 0.0, 1.0, compile=compile)


@pytest.mark.parametrize("compile", [True, False])
def test_kernel_fault_raises_with_time(compile):
    """The FLC law raises where b(x) vanishes (here at x1 = 0.5)."""
    model = fb.Model(a=lambda x1, x2: -x1, b=lambda x1, x2: x1 - 0.5)
    loop = fb.sample(fb.closed_loop("flc", model), DT)
    with pytest.raises(FloatingPointError, match=r"t = 0 s.*b\(x\) vanishes"):
        simulate(loop, T, 0.0, [0.5, 0.0], compile=compile)


def test_bad_arguments_are_named():
    loop = fb.sample(fb.closed_loop("flc"), DT)
    X0 = fb.initial_state(loop, 1.0, 1.0)
    with pytest.raises(ValueError, match="substeps"):
        simulate(loop, T, 0.0, X0, substeps=2)
    with pytest.raises(ValueError, match="substeps"):
        simulate(fb.closed_loop("flc"), T, 0.0, X0, substeps=0)
    with pytest.raises(ValueError, match="T: time step"):
        simulate(loop, fb.paper_time(1.0, 0.01), 0.0, X0)
    with pytest.raises(ValueError, match=r"U: expected shape \(1, "):
        simulate(loop, T, np.zeros((2, T.size)), X0)
    with pytest.raises(ValueError, match="X0"):
        simulate(loop, T, 0.0, np.zeros(5))
    with pytest.raises(TypeError, match="params"):
        simulate(loop, T, 0.0, X0, params=[("k1", 1.0)])
    with pytest.raises(TypeError, match="params: 'k1'"):
        simulate(loop, T, 0.0, X0, params={"k1": "fast"})
    with pytest.raises(TypeError, match="compile"):
        simulate(loop, T, 0.0, X0, compile="yes")
    with pytest.raises(TypeError, match="sys: expected a control"):
        simulate(ct.tf(1, [1, 1]), T)
    with pytest.raises(ValueError, match="input_hold"):
        simulate(loop, T, 0.0, X0, input_hold="cubic")
    with pytest.raises(TypeError, match="unrecognized keyword"):
        simulate(loop, T, 0.0, X0, rtol=1e-3)
    with pytest.raises(TypeError, match="timepts and its alias T"):
        simulate(loop, T, T=T)
    with pytest.raises(TypeError, match="timepts"):
        simulate(loop)
    with pytest.raises(ValueError, match="'Euler' is not a solve_ivp "
                       "method.*'LSODA'"):
        simulate(fb.closed_loop("flc"), T, 0.0, X0, solve_ivp_method="Euler")
    with pytest.raises(ValueError, match=r"solve_ivp_kwargs\['rtol'\]: "
                       "must be positive"):
        simulate(fb.closed_loop("flc"), T, 0.0, X0,
                 solve_ivp_kwargs={"rtol": -1e-3})
    with pytest.raises(ValueError, match=r"solve_ivp_kwargs\['max_step'\]"):
        simulate(fb.closed_loop("flc"), T, 0.0, X0,
                 solve_ivp_kwargs={"max_step": 0.0})
    with pytest.raises(ValueError, match="evaluation_times: must lie"):
        simulate(fb.closed_loop("flc"), T, 0.0, X0, t_eval=[0.5, 7.0])


# ------------------------------------------------ python-control parity


def test_called_as_input_output_response():
    """Positional and keyword calls of ct.input_output_response give ct's
    answer (discrete loop: to 1e-12): timepts/inputs/initial_state by
    name, T/U/X0 and return_x aliases, params by position."""
    loop = fb.sample(fb.closed_loop("flc-bndo"), DT)
    X0 = fb.initial_state(loop, 1.0, 1.0)
    p = {"k1": 4.0}
    ref = ct.input_output_response(loop, T_CALL, D_CALL, X0, p, return_x=True)
    calls = [
        simulate(loop, T_CALL, D_CALL, X0, p, return_x=True),
        simulate(loop, timepts=T_CALL, inputs=D_CALL, initial_state=X0,
                 params=p, return_states=True),
        simulate(loop, T=T_CALL, U=D_CALL, X0=X0, params=p, return_x=True),
        simulate(loop, T_CALL, D_CALL, X0, p, False, False, True),
    ]
    for r in calls:
        assert_discrete_equal(r, ref)
        t, y, x = r
        np.testing.assert_allclose(x, ref.states, rtol=0, atol=1e-12)
    # transpose and squeeze as ct
    r = simulate(loop, T_CALL, D_CALL, X0, p, transpose=True)
    assert r.outputs.shape == ref.outputs.T.shape


def test_list_initial_state_and_short_state_warning():
    """[[1, 1], -5] is flattened and padded as ct does, and a short state
    whose last value is not zero warns as ct warns."""
    loop = fb.sample(fb.closed_loop("flc-i"), DT)           # states x1, x2, z
    with pytest.warns(UserWarning, match="X0 too short"):
        ref = ct.input_output_response(loop, T_CALL, D_CALL, [[1, 1]],
                                       return_x=True)
    with pytest.warns(UserWarning, match="X0 too short"):
        r = simulate(loop, T_CALL, D_CALL, [[1, 1]], return_x=True)
    assert_discrete_equal(r, ref)
    ref = ct.input_output_response(loop, T_CALL, D_CALL, [[1, 1], -5],
                                   return_x=True)
    r = simulate(loop, T_CALL, D_CALL, [[1, 1], -5], return_x=True)
    assert r.states[:, 0].tolist() == [1.0, 1.0, -5.0]
    assert_discrete_equal(r, ref)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = simulate(loop, T_CALL, D_CALL, [1.0, 0.0])   # last value 0: silent
    np.testing.assert_allclose(r.outputs, ct.input_output_response(
        loop, T_CALL, D_CALL, [1.0, 0.0]).outputs, rtol=0, atol=1e-12)


def test_evaluation_times():
    """t_eval: continuous, the response at those times (a subset of the
    grid or between samples, where the integration grid is refined);
    discrete, the grid ct steps on."""
    loop = fb.closed_loop("flc")
    X0 = fb.initial_state(loop, 1.0, 1.0)
    full = simulate(loop, T, D, X0)
    te = T[::500]
    r = simulate(loop, T, D, X0, t_eval=te)
    np.testing.assert_array_equal(r.time, te)
    np.testing.assert_array_equal(r.outputs, full.outputs[:, ::500])
    # off the grid: ct's answer (RK45, tight) at those times
    te = np.array([0.0, 0.1234, 2.5005, 5.9999])
    r = simulate(loop, T, D, X0, evaluation_times=te)
    ref = ct.input_output_response(loop, T, D, X0, t_eval=te,
                                   solve_ivp_kwargs={"rtol": 1e-10,
                                                     "atol": 1e-12})
    np.testing.assert_allclose(r.outputs, ref.outputs, rtol=0, atol=1e-7)
    np.testing.assert_allclose(r.inputs, ref.inputs, rtol=0, atol=1e-15)
    # discrete: stepped on t_eval, inputs read from (T, U)
    dloop = fb.sample(fb.closed_loop("flc"), DT)
    te = T[:2000]
    ref = ct.input_output_response(dloop, T, D, X0, t_eval=te)
    r = simulate(dloop, T, D, X0, t_eval=te)
    np.testing.assert_allclose(r.outputs, ref.outputs, rtol=0, atol=1e-12)


def test_ignore_errors_returns_the_run_up_to_the_fault():
    """ignore_errors=True: no exception, success False, the message names
    the signal, and the response ends before the fault (ct's meaning).
    The run that faulted is stepped again after the fault, interval by
    interval until one RK4 step and two half steps agree to 1e-6
    (flc_blocks/simulation/step.py): what it returns is e^{800 t} to
    RK4's 1e-6 a step, 1e-4 over its first 50 samples."""
    unstable = ct.ss(800.0, 1.0, 1.0, 0.0, inputs="w", outputs="y",
                     states="blowup", name="unstable")
    T1 = fb.paper_time(2.0, DT)
    r = simulate(unstable, T1, 0.0, 1.0, ignore_errors=True)
    assert r.success is False and "'blowup'" in r.message
    assert 0 < r.time.size < T1.size
    assert np.all(np.isfinite(r.outputs))
    np.testing.assert_allclose(r.outputs[:50], np.exp(800 * r.time[:50]),
                               rtol=1e-4)


def integrator():
    return ct.ss(0.0, 1.0, 1.0, 0.0, inputs="v", outputs="y", states="z",
                 name="integrator")


@pytest.mark.parametrize("compile", [True, False])
def test_input_hold_linear_and_zoh_on_an_integrator(compile):
    """z' = v with v a ramp sampled at 0.1 s: linear interpolation gives
    z = t^2 / 2 exactly (RK4 integrates the piecewise-linear input
    exactly); a zero-order hold gives the staircase integral
    sum_k v_k h = h^2 k (k - 1) / 2 at t = k h."""
    Tc = np.linspace(0.0, 2.0, 21)
    h = Tc[1] - Tc[0]
    lin = simulate(integrator(), Tc, Tc, 0.0, compile=compile)
    np.testing.assert_allclose(lin.outputs, Tc ** 2 / 2, rtol=0, atol=1e-13)
    zoh = simulate(integrator(), Tc, Tc, 0.0, compile=compile,
                   input_hold="zoh")
    k = np.arange(Tc.size)
    np.testing.assert_allclose(zoh.outputs, h * h * k * (k - 1) / 2,
                               rtol=0, atol=1e-13)
    # a step at t = 1 between samples 0.9 and 1.0 of a 0.3 s grid
    Ts = np.array([0.0, 0.3, 0.6, 0.9, 1.2, 1.5])
    step = (Ts >= 1.0).astype(float)
    zoh = simulate(integrator(), Ts, step, 0.0, input_hold="zoh",
                   compile=compile)
    np.testing.assert_allclose(zoh.outputs, [0, 0, 0, 0, 0, 0.3],
                               atol=1e-14)
    lin = simulate(integrator(), Ts, step, 0.0, compile=compile)
    # the ramp from 0.9 to 1.2: 0.3 / 2, then 0.3
    np.testing.assert_allclose(lin.outputs, [0, 0, 0, 0, 0.15, 0.45],
                               atol=1e-14)


def plain_lag():
    """A user block with a Python updfcn: v' = (u - v) / tau."""
    return ct.nlsys(lambda t, x, u, p: (u - x) / p["tau"],
                    lambda t, x, u, p: x, inputs=["u"], outputs=["ua"],
                    states=["v"], params={"tau": 0.05}, name="lag")


def loop_with_plain_block(dt):
    model = fb.paper_model()
    lag = plain_lag()
    if dt:
        lag = ct.nlsys(lambda t, x, u, p: x + dt * (u - x) / p["tau"],
                       lambda t, x, u, p: x, inputs=["u"], outputs=["ua"],
                       states=["v"], params={"tau": 0.05}, name="lag",
                       dt=dt)
    return ct.interconnect(
        [fb.plant(model, dt=dt), fb.flc(model, name="ctrl", dt=dt), lag],
        connections=[["lag.u", "ctrl.u"], ["plant.u", "lag.ua"],
                     ["ctrl.x1", "plant.x1"], ["ctrl.x2", "plant.x2"]],
        inplist=["plant.d"], inputs="d",
        outlist=["plant.x1", "plant.x2", "lag.ua"],
        outputs=["x1", "x2", "ua"], name="with_lag", dt=dt)


@pytest.mark.parametrize("compile", [True, False])
def test_plain_nlsys_leaf_is_called_back(compile):
    """A user ct.nlsys without a kernel runs inside the fused program,
    called back in Python (warned once): discrete, equal to ct to 1e-12,
    with run-time params reaching it."""
    loop = loop_with_plain_block(DT)
    X0 = [1.0, 1.0, 0.0]
    with pytest.warns(fb.FlcBlocksWarning, match="'lag'.*called back in Python"):
        r = simulate(loop, T_SL, D_SL, X0, params={"tau": 0.1},
                     compile=compile, return_x=True)
    ref = ct.input_output_response(loop, T_SL, D_SL, X0,
                                   params={"tau": 0.1}, return_x=True)
    assert_discrete_equal(r, ref)
    assert not np.allclose(ref.outputs, ct.input_output_response(
        loop, T_SL, D_SL, X0).outputs)            # tau did matter


def test_plain_nlsys_leaf_continuous():
    loop = loop_with_plain_block(0)
    Tc = fb.paper_time(2.0, DT)
    Dc = fb.step(Tc, 1.0, 0.5)
    with pytest.warns(fb.FlcBlocksWarning, match="called back"):
        r = simulate(loop, Tc, Dc, [1.0, 1.0, 0.0])
    ref = ct_simulate(loop, Tc, Dc, x0=(1.0, 1.0))
    assert_continuous_close(r, ref)
    # a plain system alone
    plain = plain_lag()
    with pytest.warns(fb.FlcBlocksWarning):
        r = simulate(plain, Tc, 1.0, 0.0)
    np.testing.assert_allclose(r.outputs, 1 - np.exp(-Tc / 0.05),
                               rtol=0, atol=1e-7)
