"""The exported controller: it compiles with the strict flags for every
design kind, its harness reproduces a Python run, and in the loop it equals
the sampled loop it came from.

Independent answers: the sampled loop ``sample(closed_loop(kind), h,
rate=1/h)`` run by `flc_blocks.simulate` (numba's compile of the Python
kernels), and the u it logged.  Tolerances: the issue's, 1e-9 of the peak
of x1 in the loop and 1e-12 on u for the harness (both are met with
room: the runs agree to the last bit or within a few ulps).
"""

import ctypes
import subprocess

import numpy as np
import pytest

import flc_blocks as fb
from flc_blocks import export
from flc_blocks.export import build
from flc_blocks.export.build import STRICT_FLAGS, CompilerNotFound, \
    compile_program, compile_shared
from flc_blocks.export.translate import ExportError
from flc_blocks.realization import Kernel, block

try:
    build.compiler()
except CompilerNotFound:                        # pragma: no cover
    pytest.skip("no C compiler", allow_module_level=True)

KINDS = fb.KINDS + fb.DESIGN_KINDS + fb.PEER_KINDS


@pytest.mark.parametrize("precision", ["double", "single"])
@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_compiles_strictly(kind, precision, tmp_path):
    """cc -std=c99 -Wall -Wextra -Werror -pedantic -O2, the controller, its
    harness and its binding; only <math.h> in the controller."""
    g = export.export_c(fb.closed_loop(kind), tmp_path, rate=1000,
                        precision=precision)
    assert STRICT_FLAGS == ("-std=c99", "-Wall", "-Wextra", "-Werror",
                            "-pedantic", "-O2")
    compile_program([g.files["main"], g.files["source"]], tmp_path / "main")
    compile_shared([g.files["source"], g.files["binding"]], tmp_path)
    includes = [line for line in g.source.splitlines()
                if line.startswith("#include")]
    assert includes == ["#include <math.h>", f'#include "{g.name}.h"']
    assert "malloc" not in g.source
    real = "float" if precision == "single" else "double"
    assert f"typedef {real} {g.name}_real;" in g.header
    if precision == "single":
        assert "double" not in g.source.split("_error_message")[0]


def test_no_globals(tmp_path):
    """Nothing at file scope but functions: no variable outside them."""
    g = export.export_c(fb.closed_loop("flc-sldo"), tmp_path, rate=1000)
    depth, outside = 0, []
    for line in g.source.splitlines():
        if depth == 0 and line.strip().endswith(";") and "(" not in line:
            outside.append(line)
        depth += line.count("{") - line.count("}")
    assert outside == []


def _loop(kind, rate, model=None, dt=0.001, learner=None, applied_u=False,
          **hardware):
    """The sampled loop of ``kind`` at ``rate`` (steps of ``dt``), its
    design seeing the applied input with ``applied_u``."""
    ctrl = fb.controller(kind, model, learner=learner, applied_u=applied_u)
    return fb.sample(fb.closed_loop(ctrl, **hardware), dt, rate=rate)


def _python_run(kind, t_end, **loop):
    sampled = _loop(kind, 1000, **loop)
    T = fb.paper_time(t_end)
    r = fb.simulate(sampled, T, fb.paper_disturbance(T),
                    fb.initial_state(sampled, 1.0, 1.0))
    return sampled, r


@pytest.mark.parametrize("kind", ["flc-sldo", "flc-i", "smc-do"])
def test_main_reproduces_a_python_run(kind, tmp_path):
    """main.c on the measurements of a Python run (x1, x2 at each sample)
    writes that run's u to 1e-12."""
    sampled, r = _python_run(kind, 3.0)
    g = export.export_c(sampled, tmp_path, rate=1000)
    exe = compile_program([g.files["main"], g.files["source"]],
                          tmp_path / "main")
    x = r.outputs[[sampled.output_labels.index(s) for s in g.measured]]
    csv = ",".join(g.measured) + "\n" + "\n".join(
        ",".join(f"{v:.17g}" for v in row) for row in x.T) + "\n"
    done = subprocess.run([str(exe)], input=csv, capture_output=True,
                          text=True, check=True)
    u_c = np.array([float(line) for line in done.stdout.split()])
    u = r.outputs[sampled.output_labels.index("u")]
    assert u_c.shape == u.shape
    assert np.max(np.abs(u_c - u)) <= 1e-12 * max(1.0, np.max(np.abs(u)))


def test_main_with_fed_signals(tmp_path):
    """FLC-I with back-calculation behind a 4.0 limit: the rows carry the
    fed signals (the applied input and the command) after the
    measurements, and main.c takes output then update."""
    sampled, r = _python_run("flc-i", 5.0, actuator=4.0, applied_u=True)
    g = export.export_c(sampled, tmp_path, rate=1000)
    assert g.fed == ["ua", "u"]
    exe = compile_program([g.files["main"], g.files["source"]],
                          tmp_path / "main")
    cols = [sampled.output_labels.index(s) for s in g.measured + g.fed]
    csv = "\n".join(",".join(f"{v:.17g}" for v in row)
                    for row in r.outputs[cols].T) + "\n"
    done = subprocess.run([str(exe), "1", "1"], input=csv,
                          capture_output=True, text=True, check=True)
    u_c = np.array([float(line) for line in done.stdout.split()])
    u = r.outputs[sampled.output_labels.index("u")]
    assert np.max(np.abs(u)) > 4.0                  # the limit acts
    assert np.max(np.abs(u_c - u)) <= 1e-12 * np.max(np.abs(u))


def _assert_loop_equal(loop, cloop, T, U, x0, params=None):
    """x1 at every step; u at the samples (between them the sampled loop's
    controller output moves, unused: the hold gives the plant the sample's
    value, as the C block does)."""
    every = int(round(loop.params.get("n_hold", 1.0)))
    r = fb.simulate(loop, T, U, fb.initial_state(loop, *x0), params=params)
    rc = fb.simulate(cloop, T, U, fb.initial_state(cloop, *x0),
                     params=params)
    assert set(cloop.output_labels) <= set(loop.output_labels)
    for s in ("x1", "u"):
        a = r.outputs[loop.output_labels.index(s)]
        b = rc.outputs[cloop.output_labels.index(s)]
        if s == "u":
            a, b = a[::every], b[::every]
        peak = np.max(np.abs(a))
        assert np.max(np.abs(b - a)) <= 1e-9 * peak, (s, peak)
    return r, rc


@pytest.mark.parametrize("kind", KINDS)
def test_c_in_the_loop_equals_the_sampled_loop(kind):
    """Every kind on the paper's plant and scenario (60 s) at 1 kHz."""
    loop = fb.sample(fb.closed_loop(kind), 0.001, rate=1000)
    cloop = export.c_in_the_loop(loop, rate=1000)
    T = fb.paper_time()
    _assert_loop_equal(loop, cloop, T, fb.paper_disturbance(T), (1.0, 1.0))


def test_c_in_the_loop_of_a_continuous_loop():
    """A continuous loop: its plant discretized at 1/rate, so the result is
    the sampled loop at that step."""
    cloop = export.c_in_the_loop(fb.closed_loop("flc-sldo"), rate=1000)
    loop = fb.sample(fb.closed_loop("flc-sldo"), 0.001, rate=1000)
    T = fb.paper_time(5.0)
    _assert_loop_equal(loop, cloop, T, fb.paper_disturbance(T), (1.0, 1.0))


def test_run_time_parameters_reach_the_c():
    """params= of a run changes the C's parameter struct: the same as the
    Python loop with them (and different from the design's)."""
    loop = fb.sample(fb.closed_loop("flc-bndo"), 0.001, rate=1000)
    cloop = export.c_in_the_loop(loop, rate=1000)
    T = fb.paper_time(5.0)
    d = fb.paper_disturbance(T)
    r, rc = _assert_loop_equal(loop, cloop, T, d, (1.0, 1.0),
                               params={"k1": 6.0, "l1": 8.0})
    r0 = fb.simulate(loop, T, d, fb.initial_state(loop, 1.0, 1.0))
    assert np.max(np.abs(r0.outputs[0] - r.outputs[0])) > 1e-3


def test_simulate_batch_runs_the_c():
    loop = fb.sample(fb.closed_loop("flc-sldo"), 0.001, rate=1000)
    cloop = export.c_in_the_loop(loop, rate=1000)
    T = fb.paper_time(2.0)
    d = fb.paper_disturbance(T)
    x0 = fb.initial_state(cloop, 1.0, 1.0)
    batch = fb.simulate_batch(cloop, T, [d, 2 * d], [x0, x0])
    for U, res in zip([d, 2 * d], batch):
        one = fb.simulate(loop, T, U, fb.initial_state(loop, 1.0, 1.0))
        assert np.max(np.abs(res.outputs[0] - one.outputs[0])) <= \
            1e-9 * np.max(np.abs(one.outputs[0]))


def test_anti_windup_and_delay_in_the_loop():
    """FLC-I behind a limit (its back-calculation fed the applied input),
    and FLC-BNDO at 100 Hz (10 steps of 1 ms per sample) with one sample
    of delay."""
    T = fb.paper_time(10.0)
    d = fb.paper_disturbance(T)
    for kind, kw, rate in (("flc-i", {"actuator": 4.0, "applied_u": True},
                            1000),
                           ("flc-bndo", {"actuator": 4.0, "applied_u": True,
                                         "delay": 0.01}, 100)):
        loop = _loop(kind, rate, **kw)
        cloop = export.c_in_the_loop(loop, rate=rate)
        _assert_loop_equal(loop, cloop, T, d, (1.0, 1.0))


def _motor(kind, t_end):
    from flc_blocks.reproduce.plants import design, motor_load, setups, \
        scales
    plant = fb.dc_motor()
    setup = setups()["dc_motor"]
    scaled = "sldo" in kind
    # 1 us: RK4 on the motor's electrical pole (-1.45e6 rad/s) under a
    # held input needs h < 1.9 us
    loop = _loop(kind, 1e4, plant, dt=1e-6,
                 learner=fb.scaled_learner() if scaled else None)
    params = design(kind, plant, setup.bandwidth, scales(plant, setup),
                    learner="scaled" if scaled else "t2nfs")
    T = fb.paper_time(t_end, 1e-6)
    signals = plant.inputs(motor_load(T * (setup.t_end / T[-1])), None)
    U = np.vstack([signals[n] for n in loop.input_labels])
    return loop, T, U, params


@pytest.mark.parametrize("kind", ["flc-bndo", "flc-sldo"])
def test_dc_motor_at_10_khz(kind):
    """FLC-BNDO and FLC-SLDO (scaled learner) on the DC motor at 10 kHz,
    100 RK4 steps of 1 us per sample, 20 ms of the load profile."""
    loop, T, U, params = _motor(kind, 0.02)
    cloop = export.c_in_the_loop(loop, rate=1e4)
    _assert_loop_equal(loop, cloop, T, U, (0.0, 0.0, 0.0), params=params)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["flc-bndo", "flc-sldo"])
def test_dc_motor_at_10_khz_whole_profile(kind):
    loop, T, U, params = _motor(kind, 0.6)
    cloop = export.c_in_the_loop(loop, rate=1e4)
    _assert_loop_equal(loop, cloop, T, U, (0.0, 0.0, 0.0), params=params)


# -- the C's own guards -------------------------------------------------

def _zero_a(x1, x2):
    return 0.0


def _b_vanishing(x1, x2):
    return x1 - 0.3


def _binding(g, library):
    lib = ctypes.CDLL(str(library))
    fn = lib[f"{g.name}_loop_output"]
    fn.argtypes = [ctypes.c_void_p] * 4
    return fn


def test_step_returns_error_codes_never_nan(tmp_path):
    model = fb.Model(a=_zero_a, b=_b_vanishing, name="vanishing b")
    side = export.from_loop(fb.closed_loop("flc-bndo", model), 1000)
    g, library = export.build_library(side, folder=tmp_path)
    out = _binding(g, library)
    x = np.zeros(1)
    p = np.array(list(g.params.values()))
    y = np.zeros(len(g.outputs))
    assert out(x.ctypes.data, p.ctypes.data, np.array([0.1, 0.0]).ctypes.data,
               y.ctypes.data) == 0              # b = -0.2, as b(0) = -0.3
    for x1 in (0.3, 0.5):       # b = 0, and b of the other sign than b(0)
        code = out(x.ctypes.data, p.ctypes.data,
                   np.array([x1, 0.0]).ctypes.data, y.ctypes.data)
        assert code == 1 and "b(x) vanishes" in g.errors[0]
    code = out(x.ctypes.data, p.ctypes.data,
               np.array([np.nan, 0.0]).ctypes.data, y.ctypes.data)
    assert code == 1                      # the guard meets the NaN first
    code = out(x.ctypes.data, p.ctypes.data,
               np.array([0.1, 1e308]).ctypes.data, y.ctypes.data)
    assert code == len(g.errors)          # u = -(a + k2 x2 ...)/b = inf
    assert g.errors[-1] == "a non-finite output or state"
    assert f"{g.name.upper()}_ERR_NONFINITE {len(g.errors)}" in g.header


def test_a_guard_in_the_loop_raises():
    """In the loop, a C error code raises FloatingPointError naming it."""
    model = fb.Model(a=_zero_a, b=_b_vanishing, name="vanishing b")
    loop = _loop("flc-bndo", 1000, model)
    cloop = export.c_in_the_loop(loop, rate=1000)
    T = fb.paper_time(2.0)
    with pytest.raises(FloatingPointError, match="error code"):
        fb.simulate(cloop, T, 0 * T, fb.initial_state(cloop, 0.3, 0.0),
                    compile=False)


# -- refusals -----------------------------------------------------------

def _timed_make(jit):
    def output(t, x, u, p, y):
        y[0] = u[0] * np.cos(t)
    return None, output


def _one_block_side(sys):
    import control as ct
    diagram = ct.interconnect([sys], inplist=[f"{sys.name}.u"],
                              outlist=[f"{sys.name}.y"], inputs=["x1"],
                              outputs=["u"], name="one")
    return export.ControllerSide(diagram, 0.001, 1, 2)


def test_a_kernel_reading_time_is_refused():
    gain = block(Kernel(_timed_make), inputs=["u"], outputs=["y"],
                 name="timed")
    with pytest.raises(ExportError, match="reads the time t"):
        export.generate(_one_block_side(gain), "timed")


def _plain_out(t, x, u, params):
    return u


def test_a_python_block_is_refused_naming_it():
    import control as ct
    plain = ct.nlsys(None, _plain_out, inputs=["u"], outputs=["y"],
                     name="plain")
    with pytest.raises(ExportError, match="block 'plain' is a control"):
        export.generate(_one_block_side(plain), "py")


def test_bad_arguments():
    loop = fb.closed_loop("flc-bndo")
    with pytest.raises(ValueError, match="rate: must be a positive"):
        export.from_loop(loop, -1.0)
    with pytest.raises(TypeError, match="rate: expected a number"):
        export.from_loop(loop, "fast")
    with pytest.raises(ValueError, match="precision"):
        export.generate(export.from_loop(loop, 1000), "x", "half")
    with pytest.raises(ValueError, match="whole loop"):
        export.from_loop(fb.sample(fb.closed_loop("flc-bndo"), 0.001), 1000)
    with pytest.raises(ValueError, match="1/\\(rate dt\\)"):
        export.from_loop(fb.sample(fb.closed_loop("flc-bndo"), 0.001,
                                   rate=1000), 300)


def test_without_a_compiler_one_line(monkeypatch):
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(build.shutil, "which", lambda name: None)
    monkeypatch.setattr(build.importlib.util, "find_spec",
                        lambda name: None)
    with pytest.raises(CompilerNotFound) as err:
        build.compiler()
    text = str(err.value)
    assert "\n" not in text and "apt-get install gcc" in text and \
        "flc_blocks[cc]" in text
