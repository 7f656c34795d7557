"""The simulator is never silently wrong, and stops when asked.

* The step rule (flc_blocks/simulation/step.py) on a stiff plant: the DC
  motor's electrical pole, -R/L = -1.45e6 rad/s, needs RK4 steps under
  1.9 us.  Its open-loop plant (the chain-form inputs u, d2, d3) and its
  FLC-BNDO loop saturating at the 12 V limit under a 0.07 N m load are
  compared with python-control's LSODA at rtol 1e-10, atol 1e-12, the
  reference, or refused with one line; the tolerances are stated at each
  test (measured errors are 10 to 100 times below them).
* A plant numba cannot compile runs as plain Python with one warning.
* An unknown solve_ivp option is refused by name.
* Ctrl-C stops a compiled run within 0.5 s (a subprocess).
"""

import os
import signal
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest
import control as ct
from scipy.special import erf

import flc_blocks as fb
from flc_blocks.validation import FlcBlocksWarning

REFERENCE = {"method": "LSODA", "rtol": 1e-10, "atol": 1e-12}


def _run(sys_, T, U, x0, **kw):
    """simulate, with the FlcBlocksWarnings it gives."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        resp = fb.simulate(sys_, T, U, x0, **kw)
    return resp, [str(w.message) for w in caught
                  if issubclass(w.category, FlcBlocksWarning)]


def _motor_plant():
    return fb.plant(fb.dc_motor())


@pytest.mark.parametrize("dt, t_end", [(1e-3, 0.05), (1e-5, 0.003)])
def test_the_motor_plant_on_a_coarse_and_a_fine_grid(dt, t_end):
    """12 V from rest.  On 1 ms the pole needs 1,045 RK4 steps an interval:
    refused before the run with one line naming the mode and what to pass,
    and with that (LSODA at rtol 1e-8) within 1e-5 of each state's peak
    (measured 8e-9); on 10 us, 11 RK4 steps an interval, no warning, within
    1e-5 of the peak (measured 9e-7 in x3, the fast state)."""
    plant = _motor_plant()
    T = np.arange(0.0, t_end + dt / 2, dt)
    U = np.vstack([np.full(T.size, 12.0 if name == "u" else 0.0)
                   for name in plant.input_labels])
    x0 = np.zeros(plant.nstates)
    ref = ct.input_output_response(plant, T, U, x0,
                                   solve_ivp_kwargs=REFERENCE)
    if dt == 1e-3:
        with pytest.raises(FloatingPointError) as caught:
            fb.simulate(plant, T, U, x0)
        line = str(caught.value)
        assert len(line.splitlines()) == 1 and "-1.454e+06" in line and \
            "solve_ivp_method='LSODA'" in line
        resp, said = _run(plant, T, U, x0, solve_ivp_method="LSODA",
                          solve_ivp_kwargs={"rtol": 1e-8, "atol": 1e-10})
    else:
        resp, said = _run(plant, T, U, x0)
    assert said == []
    peak = np.abs(ref.outputs).max(axis=1, keepdims=True)
    assert np.all(np.abs(resp.outputs - ref.outputs) <= 1e-5 * peak)


def _motor_loop(kind):
    """The plants study's loop (flc_blocks/reproduce/plants.py): the
    design at bandwidth 250 rad/s, the actuator limit in the loop, the
    designs fed the applied input."""
    from flc_blocks.reproduce.plants import design, plant_loop, scales, \
        setups
    motor = fb.dc_motor()
    setup = setups()["dc_motor"]
    real = {"actuator": motor.u_max, "applied_u": True}
    loop = plant_loop(kind, motor, **real)
    params = design(kind, motor, setup.bandwidth, scales(motor, setup),
                    **real)
    return motor, loop, params


@pytest.mark.parametrize("dt", [1e-3, 1e-4])
def test_the_motor_loop_saturating_under_load(dt):
    """FLC-BNDO under a 0.07 N m load saturates at 12 V near t = 4 ms,
    where the law's cancellation of the electrical pole ends: RK4 would
    need more than 100 steps an interval there, so the run stops with one
    line saying so and what to pass (its outputs up to there kept with
    ignore_errors, within 1e-6 rad of the reference); with that,
    solve_ivp_method="LSODA", x1 is within 1e-6 rad of the reference (peak
    0.217 rad; measured 2e-8) and the applied u within 1e-3 V."""
    motor, loop, params = _motor_loop("flc-bndo")
    T = np.arange(0.0, 0.3 + dt / 2, dt)
    signals = motor.inputs(np.full(T.size, 0.07))
    U = np.vstack([signals[name] for name in loop.input_labels])
    x0 = fb.initial_state(loop, 0.0, 0.0, 0.0)
    ref = ct.input_output_response(loop, T, U, x0, params=params,
                                   solve_ivp_kwargs=REFERENCE)
    assert np.abs(ref.outputs["u"]).max() > 11.99        # at the limit
    with pytest.raises(FloatingPointError) as caught:
        fb.simulate(loop, T, U, x0, params=params)
    line = str(caught.value)
    assert len(line.splitlines()) == 1
    assert "near t = 0.004" in line and "too stiff for RK4" in line and \
        "solve_ivp_method='LSODA'" in line
    part = fb.simulate(loop, T, U, x0, params=params, ignore_errors=True)
    assert part.success is False and 0 < part.time.size < T.size
    assert np.abs(part.outputs["x1"] - ref.outputs["x1"][:part.time.size]
                  ).max() <= 1e-6
    resp, said = _run(loop, T, U, x0, params=params,
                      solve_ivp_method="LSODA",
                      solve_ivp_kwargs={"rtol": 1e-8, "atol": 1e-10})
    assert said == []
    assert np.abs(resp.outputs["x1"] - ref.outputs["x1"]).max() <= 1e-6
    assert np.abs(resp.outputs["u"] - ref.outputs["u"]).max() <= 1e-3


def test_a_stopped_run_is_the_same_on_every_tier():
    """A run that stops on a fault is stepped again from its chunk's first
    sample; the chunks are the same ranges on every tier, so the run stops
    at the same sample with the same line from tables as fused.  The case:
    the actuation study's FLC-SLDO with its limit at 2, on the quick
    scenario (fused: too stiff near t = 1.008 s; from tables with chunks
    of their own it ran on to a non-finite state at 1.908 s)."""
    from flc_blocks.reproduce import Study
    from flc_blocks.reproduce.simulation import scenario
    T, d = scenario(Study.quick())
    loop = fb.closed_loop(fb.controller("flc-sldo", applied_u=True),
                          fb.perturbed_plant(fb.paper_model()),
                          actuator=fb.actuator(1e12))
    x0 = fb.initial_state(loop, 1.0, 1.0)
    got = {}
    for tier in ("fused", "tables"):
        r = fb.simulate(loop, T, d, x0, params={"u_max": 2.0},
                        compile=tier, ignore_errors=True)
        got[tier] = r.message, r.time, r.outputs
    assert "near t = 1.008 s" in got["fused"][0]
    assert got["fused"][0] == got["tables"][0]
    assert np.array_equal(got["fused"][1], got["tables"][1])
    assert np.array_equal(got["fused"][2], got["tables"][2])


def test_the_paper_loop_keeps_its_grid():
    """The paper's modes are slow (the filter's poles near -35 +- 357j,
    h |lambda| = 0.36 at 1 ms): no warning, and the run is the grid's own
    RK4 steps, equal to an explicit substeps=1."""
    loop = fb.closed_loop("flc-sldo")
    T = fb.paper_time(2.0, 0.001)
    d = fb.paper_disturbance(T)
    x0 = fb.initial_state(loop, 1.0, 1.0)
    resp, said = _run(loop, T, d, x0)
    assert said == []
    np.testing.assert_array_equal(
        resp.outputs, fb.simulate(loop, T, d, x0, substeps=1).outputs)


# ------------------------------------------- a plant numba cannot compile

def _helper(v):
    return -v


def a_with_helper(x1, x2):
    return _helper(x1) - x2


def a_with_erf(x1, x2):
    return -x1 - x2 + 0.3 * erf(x1)


GAINS = {"c": 0.3}


def a_with_global(x1, x2):
    return -x1 - x2 + GAINS["c"] * np.cos(x1)


@pytest.mark.parametrize("name, names", [
    ("a_with_helper", "'_helper'"), ("a_with_erf", "'erf'"),
    ("a_with_global", "'GAINS'")])
def test_a_plant_numba_cannot_compile_runs_as_python(name, names):
    """a(x) calling a module-level helper, scipy.special.erf, or reading a
    global dict: one FlcBlocksWarning naming what numba cannot type and
    the function, then the plain-Python run, equal to compile=False."""
    a = globals()[name]
    model = fb.Model(a=a, b=lambda x1, x2: 1.0)
    loop = fb.closed_loop("flc-bndo", model)
    T = fb.paper_time(0.5, 0.001)
    x0 = fb.initial_state(loop, 1.0, 1.0)
    resp, said = _run(loop, T, 0.5, x0)
    assert len(said) == 1
    assert names in said[0] and f"in {name}" in said[0] and \
        "plain Python" in said[0] and len(said[0].splitlines()) == 1
    np.testing.assert_array_equal(
        resp.outputs, fb.simulate(loop, T, 0.5, x0, compile=False).outputs)
    info = fb.program_info(loop)
    assert info["tier"] == "python" and names in info["why"]


# ------------------------------------------------------ solver arguments

def test_a_misspelt_solver_option_is_refused_by_name():
    loop = fb.closed_loop("flc-sldo")
    T = fb.paper_time(0.1, 0.001)
    with pytest.raises(ValueError, match=r"solve_ivp_kwargs: unknown "
                                         r"option\(s\) \['rtl'\]"):
        fb.simulate(loop, T, 0.0, fb.initial_state(loop, 1.0, 1.0),
                    solve_ivp_kwargs={"rtl": 1e-6})


def test_tolerances_run_scipys_solver_on_the_compiled_program():
    """rtol given: solve_ivp's RK45 on the program's derivative, as
    python-control runs it, within 1e-8 of ct.input_output_response
    with the same options (the same solver on the same equations)."""
    loop = fb.closed_loop("flc-bndo")
    T = fb.paper_time(3.0, 0.001)
    d = fb.paper_disturbance(T)
    x0 = fb.initial_state(loop, 1.0, 1.0)
    kw = {"rtol": 1e-9, "atol": 1e-11}
    ref = ct.input_output_response(loop, T, d, x0, solve_ivp_kwargs=kw)
    resp = fb.simulate(loop, T, d, x0, solve_ivp_kwargs=kw)
    assert np.abs(resp.outputs - ref.outputs).max() <= 1e-8
    assert resp.solver_stats["nfev"] > 0


# ----------------------------------------------------------------- Ctrl-C

CHILD = """
import sys, time
start = time.perf_counter()
import numpy as np
import flc_blocks as fb
startup = time.perf_counter() - start
how = sys.argv[1]
loop = fb.closed_loop("flc-sldo")
T = fb.paper_time(600.0, 0.001)
d = np.zeros(T.size)
x0 = fb.initial_state(loop, 1.0, 1.0)
fb.simulate(loop, T[:2001], d[:2001], x0, substeps=20)      # warm
print("running", startup, flush=True)
if how == "none":
    sys.exit(0)
try:
    if how == "simulate":
        fb.simulate(loop, T, d, x0, substeps=20)
    else:
        fb.simulate_batch(loop, T, [d, d, d, d], x0, substeps=20,
                          reduce={"x1": ("final", "x1")})
except KeyboardInterrupt:
    print("interrupted", time.time(), flush=True)
    sys.exit(130)
print("finished", flush=True)
"""


def _child(how):
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.Popen([sys.executable, "-c", CHILD, how], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


@pytest.mark.parametrize("how", ["simulate", "simulate_batch"])
def test_ctrl_c_stops_a_long_compiled_run(how):
    """SIGINT 0.5 s into a warm 600 s FLC-SLDO run (substeps=20: seconds
    of compiled work; the batch four of them on threads): the
    KeyboardInterrupt is raised within 0.5 s of the signal, and the
    process has exited within 0.5 s plus Python's start-up and exit with
    flc_blocks loaded (measured here: the same child, stopped before its
    long run; the exit of a process holding numba's compiled code takes
    0.3 to 2 s on a loaded machine)."""
    start = time.perf_counter()
    reference = _child("none")
    reference.communicate(timeout=300)
    overhead = time.perf_counter() - start
    proc = _child(how)
    word, _ = proc.stdout.readline().split()
    assert word == "running", proc.stderr.read()
    time.sleep(0.5)
    sent, wall = time.perf_counter(), time.time()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    took = time.perf_counter() - sent
    assert proc.returncode == 130, err
    word, caught = out.split()
    assert word == "interrupted"
    assert float(caught) - wall <= 0.5
    assert took <= 0.5 + overhead, (took, overhead)


@pytest.mark.slow
def test_ctrl_c_stops_the_command_line(tmp_path):
    """`flc-blocks reproduce --quick` interrupted during its FLC-SLDO runs
    (warm: the programs loaded from the disk cache): status 130, its one
    line, and gone within 0.5 s plus the start-up and exit of a process
    with flc_blocks loaded (as above)."""
    env = dict(os.environ, MPLBACKEND="Agg")
    warm = subprocess.run([sys.executable, "-m", "flc_blocks", "reproduce",
                           "--quick", "--out", str(tmp_path / "warm")],
                          env=env, capture_output=True, text=True,
                          timeout=1200)
    assert warm.returncode == 0, warm.stderr[-2000:]
    start = time.perf_counter()
    _child("none").communicate(timeout=300)
    overhead = time.perf_counter() - start
    proc = subprocess.Popen(
        [sys.executable, "-m", "flc_blocks", "reproduce", "--quick",
         "--out", str(tmp_path / "run")], env=env, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True)
    for line in proc.stderr:
        if "FLC-SLDO grid" in line:
            break
    else:
        raise AssertionError(proc.wait())
    time.sleep(0.2)
    sent = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    _, rest = proc.communicate(timeout=60)
    took = time.perf_counter() - sent
    assert proc.returncode == 130, rest
    assert rest.strip().splitlines()[-1] == \
        "flc-blocks: interrupted; nothing written"
    assert took <= 0.5 + overhead, (took, overhead)
