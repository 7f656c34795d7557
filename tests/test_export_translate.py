"""The translator, kernel by kernel: the C function of every block kind of
the toolbox gives the Python kernel's values at random points.

Independent answer: the kernel's own Python functions (built with
`no_jit`, as python-control runs them), called on the same arrays.
Tolerance: 1e-13 relative per entry (floor 1e-300); what may differ is
the rounding of numpy's scalar functions, where a test's model uses them,
against libm's (3e-15 at most seen).
The C is compiled with the strict flags into a shared library in a
temporary folder and called through ctypes.
"""

import ctypes
import math

import numpy as np
import pytest

import flc_blocks as fb
from flc_blocks.derivatives import higher_order_observer
from flc_blocks.export.build import CompilerNotFound, compile_shared, \
    compiler
from flc_blocks.export.translate import CProgram, ExportError, c_float
from flc_blocks.realization import Kernel, block, no_jit

try:
    compiler()
except CompilerNotFound:                        # pragma: no cover
    pytest.skip("no C compiler", allow_module_level=True)

RTOL = 1e-13
P = ctypes.POINTER(ctypes.c_double)


def _ptr(a):
    return a.ctypes.data_as(P)


class Compiled:
    """A block's kernel translated, compiled and callable: ``call(key, t,
    x, u, p)`` -> (error code, y) or (code, y, dx) for ``both``."""

    def __init__(self, sys, tmp_path, precision="double"):
        k = sys.kernel
        self.sys, self.kernel = sys, k
        self.n = (sys.nstates, sys.ninputs, sys.noutputs, len(k.params))
        prog = CProgram("t", precision)
        self.names = prog.kernel(k, *self.n, sys.name)
        self.prog = prog
        roots = [n for n in self.names.values() if n]
        R = prog.real
        src = ["#include <math.h>", prog.source(roots)]
        for key, name in self.names.items():
            if name is None:
                continue
            extra = ", double *dx" if key == "both" else ""
            args = ", dx" if key == "both" else ""
            conv = "" if R == "double" else (
                f"    {R} xs[64], us[64], ps[64], ys[64], ds[64]; int i;\n"
                "    for (i = 0; i < 64; ++i) { xs[i] = i < NX ? (float)x[i]"
                " : 0; us[i] = i < NU ? (float)u[i] : 0; ps[i] = i < NP ? "
                "(float)p[i] : 0; ys[i] = 0; ds[i] = 0; }\n    (void)ds;\n")
            if R == "double":
                src.append(f"int w_{key}(double t, double *x, double *u, "
                           f"double *p, double *y{extra})\n{{ int st = 0; "
                           f"{name}(t, x, u, p, y{args}, &st); return st; }}")
            else:
                nx, nu, ny, npar = self.n
                src.append(
                    f"#define NX {nx}\n#define NU {nu}\n#define NP {npar}\n"
                    f"int w_{key}(double t, double *x, double *u, double *p,"
                    f" double *y{extra})\n{{\n    int st = 0;\n{conv}"
                    f"    {name}((float)t, xs, us, ps, ys"
                    f"{', ds' if extra else ''}, &st);\n"
                    f"    for (i = 0; i < {ny if key != 'upd' else nx}; ++i) "
                    f"y[i] = ys[i];\n"
                    + (f"    for (i = 0; i < {nx}; ++i) dx[i] = ds[i];\n"
                       if extra else "")
                    + "    return st;\n}\n#undef NX\n#undef NU\n#undef NP")
        path = tmp_path / f"{sys.name}_{precision}.c"
        path.write_text("\n".join(src) + "\n")
        self.source = path.read_text()
        self.lib = ctypes.CDLL(str(compile_shared([path], tmp_path,
                                                  name=sys.name)))

    def call(self, key, t, x, u, p):
        nx, nu, ny, _ = self.n
        fn = getattr(self.lib, f"w_{key}")
        x, u, p = (np.ascontiguousarray(a, dtype=float) for a in (x, u, p))
        y = np.zeros(nx if key == "upd" else max(ny, 1))
        args = [ctypes.c_double(t), _ptr(x), _ptr(u), _ptr(p), _ptr(y)]
        if key == "both":
            dx = np.zeros(nx)
            return fn(*args, _ptr(dx)), y, dx
        return fn(*args), y


def _points(sys, rng, n=40):
    """Random states around the block's initial state (and at a larger
    scale), random inputs of unit scale."""
    nx = sys.nstates
    x0 = fb.initial_state(sys, 0.4, -0.3) if nx else np.zeros(0)
    for k in range(n):
        scale = 0.3 if k % 2 else 2.0
        x = x0 + scale * rng.standard_normal(nx) * (0.5 + np.abs(x0))
        u = scale * rng.standard_normal(sys.ninputs)
        yield x, u


def _close(c, p):
    c, p = np.asarray(c), np.asarray(p)
    return np.all(np.abs(c - p) <= RTOL * np.maximum(np.abs(p), 1e-300))


def _assert_equal(sys, tmp_path, points=40, seed=0):
    lib = Compiled(sys, tmp_path)
    update, output, both = sys.kernel.functions(no_jit)
    p = np.array([sys.params[k] for k in sys.kernel.params], dtype=float)
    rng = np.random.default_rng(seed)
    checked = 0
    for x, u in _points(sys, rng, points):
        y = np.zeros(sys.noutputs)
        output(0.0, x.copy(), u.copy(), p.copy(), y)
        code, yc = lib.call("out", 0.0, x, u, p)
        assert code == 0
        assert _close(yc[:sys.noutputs], y), (x, u, yc, y)
        if update is not None:
            dx = np.zeros(sys.nstates)
            update(0.0, x.copy(), u.copy(), p.copy(), dx)
            code, dxc = lib.call("upd", 0.0, x, u, p)
            assert code == 0 and _close(dxc, dx), (x, u, dxc, dx)
        if both is not None:
            yb, db = np.zeros(sys.noutputs), np.zeros(sys.nstates)
            both(0.0, x.copy(), u.copy(), p.copy(), yb, db)
            code, yc, dc = lib.call("both", 0.0, x, u, p)
            assert code == 0 and _close(yc, yb) and _close(dc, db)
        checked += 1
    assert checked == points
    return lib


M = fb.paper_model()
MOTOR = fb.dc_motor()


def _scaled_parts():
    """The scaled learner's two static blocks (scales 2, 3, 0.5)."""
    return fb.scaled_learner(params={"xi1_scale": 2.0, "xi2_scale": 3.0,
                                     "tau_scale": 0.5}).parts

BLOCKS = {
    "plant": lambda: fb.plant(M),
    "plant_motor": lambda: fb.plant(MOTOR),
    "bndo": lambda: fb.bndo(M, params={"l1": 5.0, "l2": 0.7}),
    "bndo_motor_d3": lambda: fb.bndo(MOTOR, disturbance="d3"),
    "differentiator": lambda: fb.differentiator(),
    "conventional_law": lambda: fb.conventional_law(),
    "t2nfs_type2": lambda: fb.t2nfs(),
    "t2nfs_type1": lambda: fb.t2nfs(type2=False),
    "t2nfs_q_held": lambda: fb.t2nfs(learn_q=False),
    "sign_integrator": lambda: fb.sign_integrator(),
    "adaptive_integrator": lambda: fb.adaptive_integrator(),
    "consequent_learner": lambda: fb.consequent_learner(),
    "consequent_learner_type1": lambda: fb.consequent_learner(type2=False),
    "levant_differentiator": lambda: fb.levant_differentiator(),
    "hodo": lambda: fb.hodo(M),
    "higher_order_observer": lambda: higher_order_observer(M, 3),
    "higher_order_observer_motor": lambda: higher_order_observer(
        MOTOR, disturbance="d2"),
    "flc": lambda: fb.flc(M),
    "flc_motor": lambda: fb.flc(MOTOR),
    "flc_i": lambda: fb.flc_i(M),
    "flc_i_anti_windup": lambda: fb.flc_i(M, anti_windup=True),
    "flc_bndo": lambda: fb.flc_bndo(M),
    "flc_sldo": lambda: fb.flc_sldo(M),
    "flc_sldo_full_motor": lambda: fb.flc_sldo(MOTOR, orders="full"),
    "smc_do": lambda: fb.smc_do(M),
    "smc_do_motor": lambda: fb.smc_do(MOTOR),
    "actuator": lambda: fb.actuator(2.0),
    "actuator_rate": lambda: fb.actuator(2.0, rate_max=5.0),
    "transport_delay": lambda: fb.transport_delay(0.05),
    "sample_hold": lambda: fb.sample_hold(3, dt=True),
    "sample_hold_delay": lambda: fb.sample_hold(2, n_delay=2, dt=True),
    "quantizer": lambda: fb.quantizer(0.01),
    "learner_scaling_in": lambda: _scaled_parts()[0],
    "learner_scaling_out": lambda: _scaled_parts()[-1],
    "model_error": lambda: fb.model_error(
        M, params={"eps_a": 0.1, "eps_b": -0.2}),
    "sensor": lambda: fb.measurement_noise(),
}


@pytest.mark.parametrize("kind", sorted(BLOCKS))
def test_kernel_equals_python(kind, tmp_path):
    _assert_equal(BLOCKS[kind](), tmp_path)


def test_sample_hold_at_its_phases(tmp_path):
    """The hold's branches on the phase (integers stored as floats)."""
    sys = fb.sample_hold(3, n_delay=1, dt=True)
    lib = Compiled(sys, tmp_path)
    update, output, _ = sys.kernel.functions(no_jit)
    p = np.array([sys.params[k] for k in sys.kernel.params])
    for phase in (0.0, 1.0, 2.0):
        x = np.array([phase, 0.5, -0.25])
        u = np.array([1.5])
        y, dx = np.zeros(1), np.zeros(3)
        output(0.0, x, u, p, y)
        update(0.0, x, u, p, dx)
        assert lib.call("out", 0.0, x, u, p)[1][0] == y[0]
        assert np.array_equal(lib.call("upd", 0.0, x, u, p)[1], dx)


def test_guard_becomes_an_error_code(tmp_path):
    """b(x) vanishing: the kernel raises FloatingPointError; the C returns
    the error code whose message is the raise's text, never NaN."""
    model = fb.Model(a=_zero_a, b=_b_x1, name="vanishing b")
    sys = fb.flc(model)
    lib = Compiled(sys, tmp_path)
    p = np.array([sys.params[k] for k in sys.kernel.params])
    with pytest.raises(FloatingPointError, match="b.x. vanishes"):
        sys.kernel.functions(no_jit)[1](0.0, [], np.array([0.3, 1.0]), p,
                                        np.zeros(1))
    code, y = lib.call("out", 0.0, np.zeros(0), np.array([0.3, 1.0]), p)
    assert code == 1
    assert "b(x) vanishes" in lib.prog.errors[0]
    assert "controllers.py" in lib.prog.errors[0]
    code, y = lib.call("out", 0.0, np.zeros(0), np.array([0.5, 1.0]), p)
    assert code == 1                # b = 0.2: the other sign than b(0)
    code, y = lib.call("out", 0.0, np.zeros(0), np.array([0.1, 1.0]), p)
    assert code == 0 and y[0] == pytest.approx(-(0.0 + 3 * 0.1 + 5.0) / -0.2,
                                               rel=1e-15)


def _zero_a(x1, x2):
    return 0.0


def _b_x1(x1, x2):
    return x1 - 0.3


def test_single_precision(tmp_path):
    """precision="single": the same code in float; the T2NFS's output
    within float's rounding of the double one (5e-6 relative at these
    points: several hundred operations of 6e-8 each)."""
    sys = fb.t2nfs()
    single = Compiled(sys, tmp_path, precision="single")
    assert "double" not in single.source.split("#define NX")[0]
    assert "expf(" in single.source
    update, output, _ = sys.kernel.functions(no_jit)
    p = np.array([sys.params[k] for k in sys.kernel.params])
    rng = np.random.default_rng(3)
    for x, u in _points(sys, rng, 10):
        y = np.zeros(4)
        output(0.0, x.copy(), u.copy(), p, y)
        code, ys = single.call("out", 0.0, x, u, p)
        assert code == 0
        assert np.allclose(ys[:2], y[:2], rtol=5e-6, atol=1e-6)


# -- a user's own kernels --------------------------------------------

def _lag_make(jit):
    @jit
    def update(t, x, u, p, dx):
        dx[0] = (u[0] - x[0]) / p[0]

    @jit
    def output(t, x, u, p, y):
        y[0] = math.tanh(x[0]) if x[0] > 0 else -abs(x[0]) ** 1.5
    return update, output


def test_users_kernel(tmp_path):
    """The README's lag with math and a conditional: translated."""
    sys = block(Kernel(_lag_make, params={"tau": 0.02}), inputs=["u"],
                outputs=["y"], states=["z"], name="lag")
    _assert_equal(sys, tmp_path)


def _dict_make(jit):
    table = {"a": 1.0}

    def output(t, x, u, p, y):
        y[0] = table["a"] * u[0]
    return None, output


def _print_make(jit):
    def output(t, x, u, p, y):
        y[0] = u[0]
        print(y[0])
    return None, output


def _try_make(jit):
    def output(t, x, u, p, y):
        try:
            y[0] = 1.0 / u[0]
        except ZeroDivisionError:
            y[0] = 0.0
    return None, output


def _time_make(jit):
    def output(t, x, u, p, y):
        y[0] = np.sin(t) * u[0]
    return None, output


@pytest.mark.parametrize("make, construct", [
    (_dict_make, "the object dict 'table'"),
    (_print_make, "calling print"),
    (_try_make, "the statement 'Try'"),
])
def test_unsupported_construct_is_refused_in_one_line(make, construct):
    sys = block(Kernel(make), inputs=["u"], outputs=["y"], name="mine")
    with pytest.raises(ExportError) as err:
        CProgram("t").kernel(sys.kernel, 0, 1, 1, 0, "mine")
    text = str(err.value)
    assert "\n" not in text
    assert construct in text
    assert "test_export_translate.py:" in text     # where it is


def test_time_is_read_where_it_is(tmp_path):
    """A kernel reading t translates (t is a C argument); the controller
    export refuses it separately (test_export)."""
    sys = block(Kernel(_time_make), inputs=["u"], outputs=["y"], name="tm")
    prog = CProgram("t")
    names = prog.kernel(sys.kernel, 0, 1, 1, 0, "tm")
    assert prog.uses_time([names["out"]])
    lib = Compiled(sys, tmp_path)
    code, y = lib.call("out", 0.7, np.zeros(0), np.array([2.0]),
                       np.zeros(0))
    assert code == 0 and y[0] == pytest.approx(np.sin(0.7) * 2.0, rel=1e-15)


def test_lambda_models_on_one_line(tmp_path):
    """a and b as two lambdas on one line: each found by its code."""
    model = fb.Model(a=lambda x1, x2: -x1 - 2.0 * x2, b=lambda x1, x2: 2.0)
    _assert_equal(fb.flc(model), tmp_path)


def test_c_float_round_trips():
    for v in (0.1, 1e-12, -3.5, 2.0 ** -1074, 1.7976931348623157e308):
        assert float(c_float(v).strip("()")) == v
