"""Each block alone: derivative and output at points computed by hand."""

import numpy as np
import pytest

import flc_blocks as fb


def a55(x1, x2):
    """a(x) of eq_chaotic (55), typed in again as the independent answer."""
    return -x1 - x2 + 0.3 * np.cos(x1) + np.exp(x1)


POINTS = [(0.0, 0.0), (1.0, 1.0), (-0.7, 2.3)]


@pytest.mark.parametrize("x1, x2", POINTS)
def test_plant(model, x1, x2):
    p = fb.plant(model)
    u, d = 0.4, -0.3
    dx = p.dynamics(0, [x1, x2], [u, d])
    np.testing.assert_allclose(dx, [x2 + d, a55(x1, x2) + u], rtol=1e-14)
    np.testing.assert_array_equal(p.output(0, [x1, x2], [u, d]), [x1, x2])


def test_measurement_noise_adds_noise():
    s = fb.measurement_noise(2)
    np.testing.assert_allclose(s.output(0, [], [1.0, 2.0, 0.1, -0.2]),
                               [1.1, 1.8])


@pytest.mark.parametrize("x1, x2", POINTS)
def test_bndo(model, x1, x2):
    l1, l2 = 5.0, 0.7
    obs = fb.bndo(model, params={"l1": l1, "l2": l2})
    p, u = 0.3, -1.2
    dhat = p + l1 * x1 + l2 * x2
    # (7): p' = -l z p - l (z l x + g1 + g2 u), l z = l1
    expected = -l1 * p - (l1 * (l1 * x1 + l2 * x2) + l1 * x2
                          + l2 * (a55(x1, x2) + u))
    np.testing.assert_allclose(obs.dynamics(0, [p], [x1, x2, u]), [expected],
                               rtol=1e-13)
    np.testing.assert_allclose(obs.output(0, [p], [x1, x2, u]), [dhat])


def test_bndo_estimate_rate_is_l1_times_error(model):
    """(9): dhat' = l1 (d - dhat) when x' follows the plant (1)."""
    l1, l2 = 5.0, 0.7
    obs = fb.bndo(model, params={"l1": l1, "l2": l2})
    plant = fb.plant(model)
    x, p, u, d = np.array([0.4, -0.2]), 0.9, 0.3, 0.25
    dx = plant.dynamics(0, x, [u, d])
    dp = obs.dynamics(0, [p], [*x, u])[0]
    rate = dp + l1 * dx[0] + l2 * dx[1]
    dhat = obs.output(0, [p], [*x, u])[0]
    assert rate == pytest.approx(l1 * (d - dhat), rel=1e-13)


def test_bndo_external_innovation(model):
    """innovation='input': dhat' = l1 (d - dhat_in) (docs/deviations.md,
    'The BNDO inside the SLDO')."""
    l1 = 5.0
    obs = fb.bndo(model, innovation="input", params={"l1": l1, "l2": 0.0})
    plant = fb.plant(model)
    assert obs.input_labels == ["x1", "x2", "u", "dhat_in"]
    x, p, u, d, dhat_in = np.array([0.4, -0.2]), 0.9, 0.3, 0.25, 0.1
    rate = obs.dynamics(0, [p], [*x, u, dhat_in])[0] \
        + l1 * plant.dynamics(0, x, [u, d])[0]
    assert rate == pytest.approx(l1 * (d - dhat_in), rel=1e-13)


@pytest.mark.parametrize("x1, x2", POINTS)
def test_controllers(model, x1, x2):
    k1, k2, ki, z, dh, dr = 3.0, 5.0, 3.0, 0.4, 0.2, -0.1
    a = a55(x1, x2)
    gains = {"k1": k1, "k2": k2}
    assert fb.flc(model, params=gains).output(0, [], [x1, x2])[0] == \
        pytest.approx(-(a + k1 * x1 + k2 * x2), rel=1e-13, abs=1e-14)
    fi = fb.flc_i(model, params=gains | {"ki": ki})
    assert fi.output(0, [z], [x1, x2])[0] == \
        pytest.approx(-(a + k1 * x1 + k2 * x2 + ki * z), rel=1e-13, abs=1e-14)
    assert fi.dynamics(0, [z], [x1, x2])[0] == x1
    assert fb.flc_bndo(model, params=gains).output(0, [], [x1, x2, dh])[0] == \
        pytest.approx(-(a + k1 * x1 + k2 * (x2 + dh)), rel=1e-13, abs=1e-14)
    assert fb.flc_sldo(model, params=gains).output(
        0, [], [x1, x2, dh, dr])[0] == \
        pytest.approx(-(a + k1 * x1 + k2 * (x2 + dh) + dr), rel=1e-13,
                      abs=1e-14)


def test_controller_divides_by_b():
    m = fb.Model(a=lambda x1, x2: x1, b=lambda x1, x2: 2.0 + x1)
    assert fb.flc(m, params={"k1": 1.0, "k2": 1.0}).output(
        0, [], [1.0, 0.0])[0] == \
        pytest.approx(-(1.0 + 1.0) / 3.0)


def test_vanishing_b_during_run_names_block_and_time():
    m = fb.Model(a=lambda x1, x2: 0.0, b=lambda x1, x2: 1.0 - x1 / 2)
    with pytest.raises(FloatingPointError, match=r"block 'flc' at t = 2\.5"):
        fb.flc(m).output(2.5, [], [2.0, 0.0])


def test_discrete_block_is_rk4_step(model):
    """A discrete block's update is one RK4 step with inputs held."""
    dt = 1e-3
    pc, pd = fb.plant(model), fb.plant(model, dt=dt)
    assert pd.dt == dt and pd.state_labels == ["x1", "x2"]
    x, u = np.array([0.3, -0.4]), np.array([0.2, 0.1])
    f = lambda z: pc.dynamics(0, z, u)
    k1 = f(x); k2 = f(x + dt / 2 * k1); k3 = f(x + dt / 2 * k2)
    k4 = f(x + dt * k3)
    np.testing.assert_allclose(pd.dynamics(0, x, u),
                               x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4),
                               rtol=1e-15)


def test_non_finite_signal_names_block_signal_and_time():
    """A model whose a(x) overflows: the plant's derivative of x2 is inf and
    the error names the block, the state and the time."""
    m = fb.Model(a=lambda x1, x2: np.exp(x1), b=lambda x1, x2: 1.0)
    with np.errstate(over="ignore"):
        with pytest.raises(FloatingPointError,
                           match=r"block 'plant' at t = 1\.5 s: non-finite "
                                 r"derivative of 'x2'"):
            fb.plant(m).dynamics(1.5, [1000.0, 0.0], [0.0, 0.0])


def test_kernel_that_leaves_an_output_unwritten_raises():
    """A kernel must write every entry; python-control's call starts from
    NaN, so a forgotten one is named instead of returning stale memory."""
    def make(jit):
        def output(t, x, u, p, y):
            y[0] = u[0]                       # y[1] forgotten

        return None, output

    gain = fb.block(fb.Kernel(make), inputs=["a"], outputs=["b", "c"],
                    name="half")
    with pytest.raises(FloatingPointError,
                       match=r"block 'half' at t = 0 s: non-finite output "
                             r"of 'c'"):
        gain.output(0.0, [], [1.0])
