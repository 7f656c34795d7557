"""The fused simulator against control.input_output_response on the same
systems.

Tolerances: discrete systems 1e-12 (absolute; same RK4 steps and ZOH, only
rounding differs).  Continuous systems: ct's solve_ivp (RK45, rtol 1e-8,
atol 1e-10, max_step 0.01) against fixed-step RK4 at the 1 ms grid; each
signal within 2e-5 times max(1, its peak), a bound set by solve_ivp's own
error at these tolerances (test_rk4_beats_the_reference_tolerance shows RK4's
error is far smaller); 1e-4 with measurement noise, whose kinks at every
sample RK45 steps across.  No timing here: speed is measured in benchmarks/.
"""

import importlib
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
import control as ct

import flc_blocks as fb
# the module (the package attribute `simulate` is the function)
sim = importlib.import_module("flc_blocks.simulate")
from conftest import simulate as ct_simulate

DT = 0.001
T = fb.paper_time(6.0, DT)
# the paper's scenario compressed: nominal, a step at 2 s, multi-sine at 4 s
D = fb.step(T, 2.0, 0.5, until=4.0) + fb.multisine(T, start=4.0)
# the SLDO's ct reference is slow: 1.5 s with the step at 1 s
T_SL = fb.paper_time(1.5, DT)
D_SL = fb.step(T_SL, 1.0, 0.5)


def noise(T, seed, level=0.01):
    rng = np.random.default_rng(seed)
    return level * rng.standard_normal((2, T.size))


def inputs(loop, T, d, seed=0):
    return np.vstack([d, noise(T, seed)]) if loop.ninputs == 3 else d


def assert_discrete_equal(r, ref):
    np.testing.assert_allclose(r.outputs, ref.outputs, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.states, ref.states, rtol=0, atol=1e-12)


def assert_continuous_close(r, ref, tol=2e-5):
    peak = np.maximum(1.0, np.abs(ref.outputs).max(axis=1))
    err = np.abs(r.outputs - ref.outputs).max(axis=1)
    bad = {k: (e, tol * p) for k, e, p in zip(ref.output_labels, err, peak)
           if e > tol * p}
    assert not bad, bad


CONVENTIONAL = [(k, n) for k in ("flc", "flc-i", "flc-bndo")
                for n in (False, True)]


@pytest.mark.parametrize("kind, noisy", CONVENTIONAL)
def test_discrete_loops_match_ct(kind, noisy):
    loop = fb.closed_loop(kind, noise=noisy, dt=DT)
    U, X0 = inputs(loop, T, D, seed=1), fb.initial_state(loop)
    ref = ct_simulate(loop, T, U, x0=(1.0, 1.0))
    assert_discrete_equal(sim.simulate(loop, T, U, X0), ref)
    assert_discrete_equal(sim.simulate(loop, T, U, X0, compile=False), ref)


@pytest.mark.parametrize("kind, noisy", CONVENTIONAL)
def test_continuous_loops_match_ct(kind, noisy):
    loop = fb.closed_loop(kind, noise=noisy)
    U, X0 = inputs(loop, T, D, seed=2), fb.initial_state(loop)
    ref = ct_simulate(loop, T, U)
    fast = sim.simulate(loop, T, U, X0)
    # noise, interpolated linearly, has a kink at every sample: RK45 steps
    # across them (max_step 0.01), RK4 steps between them
    assert_continuous_close(fast, ref, 1e-4 if noisy else 2e-5)
    # the Python fallback runs the same program
    slow = sim.simulate(loop, T, U, X0, compile=False)
    np.testing.assert_allclose(slow.outputs, fast.outputs, rtol=0,
                               atol=1e-12)


@pytest.mark.parametrize("noisy", [False, True])
def test_discrete_flc_sldo_matches_ct(noisy):
    """The SLDO is an interconnect discretized as one block, nested in the
    loop: one RK4 step of the whole observer per sample."""
    loop = fb.closed_loop("flc-sldo", noise=noisy, dt=DT)
    U, X0 = inputs(loop, T_SL, D_SL, seed=3), fb.initial_state(loop)
    ref = ct_simulate(loop, T_SL, U)
    assert_discrete_equal(sim.simulate(loop, T_SL, U, X0), ref)


def test_continuous_flc_sldo_matches_ct():
    """The SLDO's fast loop (poles near -35 +- 357j, u peaks near 150 after
    the step) needs RK4 substeps: 4 per 1 ms sample."""
    loop = fb.closed_loop("flc-sldo")
    X0 = fb.initial_state(loop)
    ref = ct_simulate(loop, T_SL, D_SL)
    assert_continuous_close(sim.simulate(loop, T_SL, D_SL, X0, substeps=4),
                            ref)


def test_type1_learner_discrete_matches_ct():
    loop = fb.closed_loop("flc-sldo", type2=False, dt=DT)
    ref = ct_simulate(loop, T_SL, D_SL)
    assert_discrete_equal(
        sim.simulate(loop, T_SL, D_SL, fb.initial_state(loop)), ref)


def test_rk4_beats_the_reference_tolerance():
    """Against solve_ivp at rtol 1e-11, atol 1e-13, max_step 1e-3, RK4 at
    1 ms is within 1e-8 on FLC-BNDO: the 2e-5 bound above is ct's error."""
    loop = fb.closed_loop("flc-bndo")
    X0 = fb.initial_state(loop)
    ref = ct.input_output_response(
        loop, T, D, X0, solve_ivp_kwargs={"rtol": 1e-11, "atol": 1e-13,
                                          "max_step": 1e-3})
    r = sim.simulate(loop, T, D, X0)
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
    r = sim.simulate(loop, T, U, X0)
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
    X0 = fb.initial_state(loop)
    ref = ct.input_output_response(loop, T, D, X0)
    assert_discrete_equal(sim.simulate(loop, T, D, X0), ref)


def test_params_merged_as_ct_and_not_compiled_in():
    loop = fb.closed_loop("flc-bndo", dt=DT)
    X0 = fb.initial_state(loop)
    sim.simulate(loop, T, D, X0)
    programs = len(sim._PROGRAMS)
    params = {"k1": 4.0, "k2": 6.0, "l1": 8.0}
    ref = ct.input_output_response(loop, T, D, X0, params=params)
    r = sim.simulate(loop, T, D, X0, params=params)
    assert_discrete_equal(r, ref)
    assert r.params == params
    # a rebuilt loop with the same structure reuses the program
    again = fb.closed_loop("flc-bndo", dt=DT, k1=2.0)
    sim.simulate(again, T, D, X0)
    assert len(sim._PROGRAMS) == programs
    assert sim.program_info(again)["fingerprint"] == \
        sim.program_info(loop)["fingerprint"]


def test_response_has_ct_names_and_shapes():
    loop = fb.closed_loop("flc-bndo", noise=True, dt=DT)
    U, X0 = inputs(loop, T, D), fb.initial_state(loop)
    ref = ct.input_output_response(loop, T, U, X0)
    r = sim.simulate(loop, T, U, X0)
    assert isinstance(r, ct.TimeResponseData)
    for attr in ("output_labels", "input_labels", "state_labels", "sysname"):
        assert getattr(r, attr) == getattr(ref, attr)
    assert r.outputs.shape == ref.outputs.shape
    assert r.states.shape == ref.states.shape
    np.testing.assert_array_equal(r.inputs, ref.inputs)
    t, y, x = sim.simulate(loop, T, U, X0, return_states=True)
    assert x.shape == ref.states.shape
    assert r.outputs["dhat"].shape == T.shape
    # a single-output system squeezes like ct
    model = fb.paper_model()
    one = ct.interconnect(
        [fb.plant(model, dt=DT), fb.flc(model, name="ctrl", dt=DT)],
        connections=[["plant.u", "ctrl.u"], ["ctrl.x1", "plant.x1"],
                     ["ctrl.x2", "plant.x2"]], inplist=["plant.d"],
        inputs="d", outlist=["plant.x1"], outputs="x1", name="siso")
    assert sim.simulate(one, T, D, [1, 1]).outputs.shape == T.shape


def test_batch_equals_single_runs():
    loop = fb.closed_loop("flc-bndo", noise=True, dt=DT)
    X0 = fb.initial_state(loop)
    Us = [inputs(loop, T, D, seed) for seed in range(3)]
    params = [{"k1": 3.0}, {"k1": 4.0}, {"l1": 7.0}]
    runs = sim.simulate_batch(loop, T, Us, X0, params, keep_states=True)
    assert isinstance(runs, ct.TimeResponseList) and len(runs) == 3
    for r, U, p in zip(runs, Us, params):
        single = sim.simulate(loop, T, U, X0, params=p)
        np.testing.assert_array_equal(r.outputs, single.outputs)
        np.testing.assert_array_equal(r.states, single.states)
        assert r.params == p
    # shared U, one X0 per run; states dropped by default
    X0s = np.array([X0, 0.5 * X0])
    runs = sim.simulate_batch(loop, T, [Us[0]], X0s)
    assert runs[0].x is None
    np.testing.assert_array_equal(
        runs[1].outputs, sim.simulate(loop, T, Us[0], 0.5 * X0).outputs)


def test_batch_with_an_executor():
    """Any concurrent.futures executor takes the chunks (a Dask Client
    works the same way); the Python fallback gives the same numbers."""
    loop = fb.closed_loop("flc", noise=True, dt=DT)
    X0 = fb.initial_state(loop)
    Us = [inputs(loop, T, D, seed) for seed in range(5)]
    inline = sim.simulate_batch(loop, T, Us, X0)
    with ThreadPoolExecutor(2) as pool:
        spread = sim.simulate_batch(loop, T, Us, X0, executor=pool,
                                    chunks=3)
        python = sim.simulate_batch(loop, T, Us, X0, executor=pool,
                                    compile=False)
    for a, b, c in zip(inline, spread, python):
        np.testing.assert_array_equal(a.outputs, b.outputs)
        np.testing.assert_allclose(a.outputs, c.outputs, rtol=0, atol=1e-12)


def test_disk_cache_loads_instead_of_compiling(tmp_path, monkeypatch):
    monkeypatch.setenv("FLC_BLOCKS_CACHE", str(tmp_path))
    loop = fb.closed_loop("flc", dt=DT)
    monkeypatch.setattr(sim, "_PROGRAMS", {})
    first = sim.program_info(loop)
    assert first["origin"] == "compiled"
    assert list(tmp_path.glob("fused_*.py"))
    monkeypatch.setattr(sim, "_PROGRAMS", {})           # a "new process"
    assert sim.program_info(loop)["origin"] == "disk cache"
    assert sim.program_info(loop, compile=False)["origin"] == "python"


@pytest.mark.parametrize("compile", [True, False])
def test_non_finite_state_raises_with_time_and_name(compile):
    unstable = ct.ss(800.0, 1.0, 1.0, 0.0, inputs="w", outputs="y",
                     states="blowup", name="unstable")
    T1 = fb.paper_time(2.0, DT)
    with pytest.raises(FloatingPointError, match=r"'blowup'.*t = "):
        sim.simulate(unstable, T1, 0.0, 1.0, compile=compile)


@pytest.mark.parametrize("compile", [True, False])
def test_kernel_fault_raises_with_time(compile):
    """The FLC law raises where b(x) vanishes (here at x1 = 0.5)."""
    model = fb.Model(a=lambda x1, x2: -x1, b=lambda x1, x2: x1 - 0.5)
    loop = fb.closed_loop("flc", model=model, dt=DT)
    with pytest.raises(FloatingPointError, match=r"t = 0 s.*b\(x\) vanishes"):
        sim.simulate(loop, T, 0.0, [0.5, 0.0], compile=compile)


def gain(k, inp, out, name):
    """A static kernel block y = k u (direct feedthrough)."""
    def make(jit):
        @jit
        def output(t, x, u, p, y):
            y[0] = p[0] * u[0]

        return None, output

    return fb.block(fb.Kernel(make, params={name: k}), inputs=[inp],
                    outputs=[out], name=name)


def test_algebraic_loop_is_an_error():
    plant = fb.plant(fb.paper_model())
    loop = ct.interconnect(
        [plant, gain(2.0, "a", "b", "g1"), gain(0.5, "b", "a", "g2")],
        connections=[["g1.a", "g2.a"], ["g2.b", "g1.b"], ["plant.u", "g1.b"]],
        inplist=["plant.d"], inputs="d", outlist=["plant.x1"], outputs="y",
        name="alg", check_unused=False)
    with pytest.raises(ValueError, match=r"algebraic loop in 'alg'.*g1"):
        sim.simulate(loop, T, 0.0, 0.0)


def test_bad_arguments_are_named():
    loop = fb.closed_loop("flc", dt=DT)
    X0 = fb.initial_state(loop)
    with pytest.raises(ValueError, match="substeps"):
        sim.simulate(loop, T, 0.0, X0, substeps=2)
    with pytest.raises(ValueError, match="substeps"):
        sim.simulate(fb.closed_loop("flc"), T, 0.0, X0, substeps=0)
    with pytest.raises(ValueError, match="T: time step"):
        sim.simulate(loop, fb.paper_time(1.0, 0.01), 0.0, X0)
    with pytest.raises(ValueError, match=r"U: expected shape \(1, "):
        sim.simulate(loop, T, np.zeros((2, T.size)), X0)
    with pytest.raises(ValueError, match="X0"):
        sim.simulate(loop, T, 0.0, np.zeros(5))
    with pytest.raises(TypeError, match="params"):
        sim.simulate(loop, T, 0.0, X0, params=[("k1", 1.0)])
    with pytest.raises(TypeError, match="params: 'k1'"):
        sim.simulate(loop, T, 0.0, X0, params={"k1": "fast"})
    with pytest.raises(TypeError, match="compile"):
        sim.simulate(loop, T, 0.0, X0, compile="yes")
    plain = ct.nlsys(lambda t, x, u, p: -x, None, inputs=1, states=1,
                     name="plain")
    with pytest.raises(TypeError, match="sys: cannot fuse 'plain'"):
        sim.simulate(plain, T, 0.0, 1.0)
    with pytest.raises(ValueError, match="Us"):
        sim.simulate_batch(loop, T, [], X0)
    with pytest.raises(ValueError, match="params: 2 runs"):
        sim.simulate_batch(loop, T, [0.0] * 3, X0, [{}, {}])
    with pytest.raises(ValueError, match="chunks"):
        sim.simulate_batch(loop, T, [0.0], X0, chunks=0)


@pytest.mark.parametrize("options", [
    {}, {"type2": False}, {"learn_q": False}, {"n_mf": (2, 4)}])
def test_learner_both_equals_output_and_update(options):
    """The learner's fast path `both` gives exactly `output` and `update`,
    every entry written even into buffers holding stale values."""
    learner = fb.t2nfs(**options)
    update, output, both = learner.kernel.functions(sim.no_jit)
    p = np.array(list(learner.kernel.params.values()))
    rng = np.random.default_rng(3)
    x0 = fb.initial_state(learner, 0.0, 0.0)
    for x in (x0, x0 + 0.05 * rng.standard_normal(x0.size)):
        for u in ([0.1, -0.2, 0.3], [0.0, 0.0, -1.0], [0.8, 0.9, 0.0]):
            u = np.array(u)
            y, dx = np.full(4, np.nan), np.full(x.size, np.nan)
            both(0.0, x, u, p, y, dx)
            y1, dx1 = np.full(4, np.nan), np.full(x.size, np.nan)
            output(0.0, x, u, p, y1)
            update(0.0, x, u, p, dx1)
            np.testing.assert_array_equal(y, y1)
            np.testing.assert_array_equal(dx, dx1)


def test_fused_pass_calls_both_only_with_known_inputs():
    """The learner (inputs all before it) is evaluated by `both`, once per
    pass, and has no separate update; a kernel without `both` keeps
    output and update."""
    source = sim.program_info(fb.closed_loop("flc-sldo", dt=DT),
                              compile=False)["source"]
    calls = [line for line in source.splitlines() if "_both(" in line]
    assert len(calls) == 1
    name = calls[0].split("(")[0].strip()[:-len("_both")]
    assert name + "_upd(" not in source and name + "_out(" not in source
    assert "_upd(" in source and "_out(" in source
