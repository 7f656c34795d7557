"""A user's own plant, tried as a new user would (issue 33): the initial
state's rule, a model defined only near the origin, b(x) crossing zero
during a run, the operating point of a plant with large terms, a static
block called with a scalar, and fb shipped by cloudpickle.

Independent answers: the loops' linear closed-loop equations solved by the
matrix exponential (scipy), python-control's own static system and
describing function, the motor's holding voltage R T_L / K, the analytic
describing function of a saturation.
"""

import math
import pickle
import re
import subprocess
import sys
import warnings

import control as ct
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

import flc_blocks as fb
from flc_blocks.controllers import B_MIN_RATIO

DT = 1e-3


def _paper_a(x1, x2):
    return -x1 - x2 + 0.3 * np.cos(x1) + np.exp(x1)


def _cubic(n=3):
    return fb.Model(a=lambda x1, x2, x3: -x1 - 0.5 * x2 * x3,
                    b=lambda x1, x2, x3: 2.0, n=n)


# -- 1. initial_state: the values given, the others 0 -------------------------

@pytest.mark.parametrize("n", [2, 3])
def test_initial_state_gives_the_values_and_zeros(n):
    """The plant starts at the values given (by position or as x<i>=), its
    other states at 0; the BNDO's state is -l x so that dhat(0) = 0 (the
    loop's output dhat at the initial state is 0, to rounding)."""
    model = fb.paper_model() if n == 2 else _cubic()
    loop = fb.closed_loop("flc-bndo", model)
    plant = [loop.state_labels.index(f"plant_x{i}") for i in range(1, n + 1)]
    cases = [((0.1,), {}, [0.1] + [0.0] * (n - 1)),
             ((), {"x2": 0.4}, [0.0, 0.4] + [0.0] * (n - 2)),
             ((0.1,), {f"x{n}": -0.3}, [0.1] + [0.0] * (n - 2) + [-0.3]),
             (tuple(range(1, n + 1)), {}, list(map(float, range(1, n + 1))))]
    for values, named, want in cases:
        x0 = fb.initial_state(loop, *values, **named)
        assert x0[plant].tolist() == want
        y = dict(zip(loop.output_labels, loop.output(0.0, x0, [0.0])))
        assert abs(y["dhat"]) < 1e-15
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fb.initial_state(loop, 0.0)          # no warning with a value


@pytest.mark.parametrize("n", [2, 3])
def test_initial_state_refuses_a_state_twice_or_too_many(n):
    """A state given twice, more values than the plant has states, an
    unknown keyword: each refused, naming the rule."""
    model = fb.paper_model() if n == 2 else _cubic()
    loop = fb.closed_loop("flc", model)
    with pytest.raises(ValueError, match="x1 is given twice.*each state "
                       "once"):
        fb.initial_state(loop, 0.1, x1=0.2)
    with pytest.raises(ValueError, match=f"the plant has {n} states, got "
                       f"{n + 1} values"):
        fb.initial_state(loop, *[0.0] * (n + 1))
    with pytest.raises(ValueError, match=f"the plant has {n} states"):
        fb.initial_state(loop, **{f"x{n + 1}": 1.0})
    with pytest.raises(TypeError, match="unexpected keyword 'y1'.*x1="):
        fb.initial_state(loop, y1=1.0)


@pytest.mark.parametrize("n", [2, 3])
def test_initial_state_without_values_is_deprecated(n):
    """initial_state(loop) warns and keeps the paper's x(0) = (1, 1), the
    other states 0; both public spellings are the one function."""
    model = fb.paper_model() if n == 2 else _cubic()
    loop = fb.closed_loop("flc-bndo", model)
    with pytest.warns(DeprecationWarning, match="initial_state.*1.0, 1.0"):
        x0 = fb.initial_state(loop)
    np.testing.assert_array_equal(
        x0, fb.initial_state(loop, 1.0, 1.0))
    assert x0[:n].tolist() == [1.0, 1.0] + [0.0] * (n - 2)
    from flc_blocks import loops, realization
    assert loops.initial_state is realization.initial_state


# -- 2. a model defined only near the origin ----------------------------------

def test_model_defined_near_the_origin_builds_and_runs():
    """a = -x1 - x2 + log(0.5 - x1) - log(0.5) is defined for x1 < 0.5
    only: the model builds, the FLC loop runs from 0 under d = 0.05, and a
    is never called outside its domain (nor at (1, 1)).  With the model
    exact the loop is x1'' + k2 x1' + k1 x1 = k2 d: x1 equals its solution
    by the matrix exponential to 1e-9."""
    calls = []

    def a(x1, x2):
        calls.append((x1, x2))
        return -x1 - x2 + math.log(0.5 - x1) - math.log(0.5)

    model = fb.Model(a=a, b=lambda x1, x2: 1.0 + x1)
    assert calls == []                                # not probed
    loop = fb.sample(fb.closed_loop("flc", model), DT)
    T = np.arange(0, 2001) * DT
    r = fb.simulate(loop, T, 0.05, fb.initial_state(loop, 0.0, 0.0),
                    compile=False)
    assert calls and max(x1 for x1, _ in calls) < 0.5
    assert (1.0, 1.0) not in calls
    A = np.array([[0.0, 1.0], [-3.0, -5.0]])
    E = np.array([0.05, 0.0])
    want = [(np.linalg.solve(A, (scipy.linalg.expm(A * t) - np.eye(2))
                             @ E))[0] for t in T]
    np.testing.assert_allclose(r.outputs["x1"], want, rtol=0, atol=1e-9)


def test_model_checks_signatures_not_values():
    """a and b are checked by their signatures (the states, then the
    parameters), with one line naming the function and the arguments; b
    alone is evaluated, at the origin: vanishing or undefined there it is
    refused, as the laws divide by it."""
    with pytest.raises(TypeError, match=r"a: must take 2 floats, "
                       r"a\(x1, x2\).*it is a\(x\)"):
        fb.Model(a=lambda x: x, b=lambda x1, x2: 1.0)
    with pytest.raises(TypeError, match=r"b: must take 4 floats, "
                       r"b\(x1, x2, x3, k\)"):
        fb.Model(a=lambda x1, x2, x3, k: 0.0, b=lambda x1, x2, x3: 1.0,
                 n=3, params={"k": 1.0})
    with pytest.raises(ValueError, match="b: vanishes at the origin"):
        fb.Model(a=lambda x1, x2: 0.0, b=lambda x1, x2: x1)
    with pytest.raises(ValueError, match="b: must be defined at the origin"):
        fb.Model(a=lambda x1, x2: 0.0, b=lambda x1, x2: 1.0 / x1)
    with pytest.raises(ValueError, match="b: not finite at the origin"):
        fb.Model(a=lambda x1, x2: 0.0, b=lambda x1, x2: np.inf)
    m = fb.Model(a=lambda *x: 0.0, b=lambda x1, x2, k: k, params={"k": 2.5})
    assert m.b_ref == 2.5


# -- 3. b(x) crossing zero during a run ---------------------------------------

def _crossing_model():
    return fb.Model(a=_paper_a, b=lambda x1, x2: x1 - 0.3, name="crossing")


def _crossing_time(threshold):
    """When FLC's x1 (x1'' + 5 x1' + 3 x1 = 5 d, d = 0.5, from rest) first
    reaches ``threshold``: the linear loop solved exactly."""
    A = np.array([[0.0, 1.0], [-3.0, -5.0]])
    E = np.array([0.5, 0.0])

    def x1(t):
        return np.linalg.solve(A, (scipy.linalg.expm(A * t) - np.eye(2))
                               @ E)[0] - threshold

    return scipy.optimize.brentq(x1, 0.0, 2.0, xtol=1e-12)


@pytest.mark.parametrize("compile", [True, False])
def test_b_changing_sign_raises_in_simulate(compile):
    """b = x1 - 0.3 (b(0) = -0.3) under d = 0.5 from rest: x1 heads for
    k2 d / k1 = 0.83 and crosses 0.3, where the law is singular.  The run
    raises FloatingPointError naming the loop, the step where a stage's
    b(x)/b(0) fell below 1e-6 (within one step before the exact crossing
    of x1 = 0.3 - 0.3e-6) and the state there."""
    loop = fb.sample(fb.closed_loop("flc", _crossing_model()), DT)
    T = np.arange(0, 2001) * DT
    with pytest.raises(FloatingPointError) as err:
        fb.simulate(loop, T, 0.5, fb.initial_state(loop, 0.0, 0.0),
                    compile=compile)
    text = str(err.value)
    assert "'flc' at t = " in text and "b(x) vanishes or changes sign" in text
    t = float(re.search(r"t = ([0-9.e+-]+) s", text)[1])
    cross = _crossing_time(0.3 - 0.3 * B_MIN_RATIO)
    assert cross - DT <= t <= cross
    x1 = float(re.search(r"x1, x2, b =', (?:np\.float64\()?([0-9.e+-]+)",
                         text)[1])
    assert 0.3 - 0.3 * B_MIN_RATIO <= x1 < 0.31


def test_b_changing_sign_raises_in_python_control():
    """The same through ct.input_output_response of the continuous loop:
    the block 'ctrl' named, the time within RK45's step (max_step 0.01 s)
    after the crossing."""
    loop = fb.closed_loop("flc", _crossing_model())
    T = np.arange(0, 2001) * DT
    with pytest.raises(FloatingPointError,
                       match="block 'ctrl' at t = .*b\\(x\\) vanishes or "
                             "changes sign") as err:
        ct.input_output_response(loop, T, 0.5, fb.initial_state(loop, 0.0,
                                                                0.0),
                                 solve_ivp_kwargs={"max_step": 0.01})
    t = float(re.search(r"t = ([0-9.e+-]+) s", str(err.value))[1])
    cross = _crossing_time(0.3 - 0.3 * B_MIN_RATIO)
    assert cross - 1e-6 <= t <= cross + 0.01


def test_state_across_b_zero_raises_at_once():
    """A state on the other side of b = 0 from the origin (b(1, 0) = 0.7,
    b(0) = -0.3) raises where |b| is not small: FLC's and SMC-DO's law."""
    m = _crossing_model()
    with pytest.raises(FloatingPointError, match="block 'flc' at t = 0 s.*"
                       "changes sign"):
        fb.flc(m).output(0.0, [], [1.0, 0.0])
    with pytest.raises(FloatingPointError, match="'smc'.*changes sign"):
        fb.smc_do(m, name="smc").output(0.0, [], [1.0, 0.0, 0.0])
    assert fb.flc(m).output(0.0, [], [0.2, 0.0])[0] == pytest.approx(
        -(_paper_a(0.2, 0.0) + 3.0 * 0.2) / (0.2 - 0.3), rel=1e-15)


# -- 4. an operating point of a plant with large terms ------------------------

@pytest.mark.parametrize("kind", ["flc", "flc-i", "flc-bndo", "flc-hodo",
                                  "flc-sldo"])
def test_motor_operating_point_is_the_holding_voltage(kind):
    """The DC motor under 0.02 N m (terms of 1e10 in its current equation):
    the loop's equilibrium holds the voltage u* = R T_L / K (at rest the
    current carries the load), to 1e-6 relative."""
    p = fb.dc_motor()
    loop = fb.closed_loop(kind, p)
    d = {f"d{i}": c for i, c in p.chain_disturbances(0.02).items()}
    op = fb.operating_point(loop, d)
    u = dict(zip(loop.output_labels, op.outputs))["u"]
    assert u == pytest.approx(p.params["R_m"] * 0.02 / p.params["K_m"],
                              rel=1e-6)


@pytest.mark.parametrize("scale", [1.0, 1e10])
@pytest.mark.parametrize("kind", ["flc", "flc-bndo", "flc-i"])
def test_operating_point_is_scale_free(kind, scale):
    """The paper's plant with a and b both times 1e10 has the paper's
    equilibrium: x1* = k2 d / k1 (FLC), 0 (FLC-I, FLC-BNDO), x2* = -d.  To
    the resolution of the computed x2' = a + b u there: its terms, of size
    S = 2 |a(x*)| 1e10, round to eps S, which moves x1* by eps S / k1
    (3e-6 at 1e10); tolerance 4 times that, 1e-12 at least."""
    m = fb.Model(a=lambda x1, x2: scale * _paper_a(x1, x2),
                 b=lambda x1, x2: scale * 1.0)
    op = fb.operating_point(fb.closed_loop(kind, m), d=0.5)
    x1 = 5.0 * 0.5 / 3.0 if kind == "flc" else 0.0
    size = 2 * scale * abs(_paper_a(x1, -0.5))
    tol = max(1e-12, 4 * np.finfo(float).eps * size / 3.0)
    assert op.states[:2] == pytest.approx([x1, -0.5], abs=tol)


# -- 5. a static block called with a scalar -----------------------------------

def test_static_block_takes_a_scalar_as_python_control_does():
    """fb.actuator(2.0)(3.0) is what python-control's own static system
    gives, np.float64(2.0); describing_function of the block equals ct's of
    that system (1e-12) and the saturation's analytic one, (2/pi)(asin r +
    r sqrt(1 - r^2)), r = 2/A, to ct's quadrature error (1e-3)."""
    block = fb.actuator(2.0)
    ref = ct.nlsys(None, lambda t, x, u, p: np.clip(u, -2.0, 2.0),
                   inputs=1, outputs=1)
    for u in (3.0, -5.0, 0.5, np.array([3.0])):
        got, want = block(u), ref(u)
        assert type(got) is type(want) and got == want
    A = np.array([1.0, 3.0, 4.0, 10.0])
    got = ct.describing_function(block, A)
    np.testing.assert_allclose(got, ct.describing_function(ref, A),
                               rtol=0, atol=1e-12)
    r = np.minimum(1.0, 2.0 / A)
    analytic = 2 / np.pi * (np.arcsin(r) + r * np.sqrt(1 - r ** 2))
    np.testing.assert_allclose(got.real, analytic, atol=1e-3)


# -- 6. fb shipped by cloudpickle ---------------------------------------------

def test_fb_pickles_by_name():
    """The package pickles as a module does: by name."""
    assert pickle.loads(pickle.dumps(fb)) is fb


def test_cloudpickle_ships_a_function_that_uses_fb():
    """A function defined as in a notebook (module __main__, pickled by
    value, as joblib, Dask and Ray ship one) that calls fb runs in a fresh
    interpreter: its value there equals the value here."""
    cloudpickle = pytest.importorskip("cloudpickle")
    space = {"__name__": "__main__", "fb": fb}
    exec("def work(k):\n"
         "    loop = fb.closed_loop('flc', params={'k1': k})\n"
         "    return float(fb.operating_point(loop, d=0.5).states[0])\n",
         space)
    blob = cloudpickle.dumps(space["work"])
    run = subprocess.run(
        [sys.executable, "-c", "import pickle, sys; "
         "print(repr(pickle.loads(sys.stdin.buffer.read())(4.0)))"],
        input=blob, capture_output=True, check=True, timeout=300)
    assert float(run.stdout) == space["work"](4.0) == pytest.approx(
        5.0 * 0.5 / 4.0, rel=1e-12)


def test_plant_and_design_sharing_a_name_share_its_value():
    """A mismatched plant whose physical parameter has the design's name
    but another value is refused: the loop would run both with one."""
    design = fb.dc_motor()
    heavier = fb.dc_motor(params={"J_m": 2 * design.params["J_m"]})
    with pytest.raises(ValueError, match="plant: its parameter J_m"):
        fb.closed_loop(fb.controller("flc-bndo", design), heavier)
    loop = fb.closed_loop(fb.controller("flc-bndo", design), fb.dc_motor())
    assert loop.params["J_m"] == design.params["J_m"]
