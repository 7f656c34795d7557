"""The real loop's blocks (flc_blocks.actuators) against analytic answers,
FLC-I's back-calculation against its closed form, and the loops with the
blocks inserted against today's loops, bit for bit."""

import numpy as np
import pytest
import control as ct

import flc_blocks as fb
from flc_blocks.actuators import (actuator, model_error, pade_coefficients,
                                  quantizer, sample_hold, transport_delay)


def test_saturation_of_a_sine_is_its_clip():
    """sat_U(3 sin t) = clip(3 sin t, -2, 2), exactly."""
    T = np.linspace(0, 10, 1001)
    u = 3 * np.sin(T)
    y = fb.simulate(actuator(2.0), T, u).outputs
    assert np.array_equal(y, np.clip(u, -2.0, 2.0))


def test_rate_limited_step_is_ramp_then_exponential():
    """u_a' = sat_R(w (1 - u_a)) from 0: u_a = R t until t1 = (1 - R/w)/R,
    then 1 - (R/w) exp(-w (t - t1)); RK4 at 0.1 ms, 1e-6."""
    R, w = 10.0, 200.0
    T = np.linspace(0, 0.2, 2001)
    y = fb.simulate(actuator(5.0, rate_max=R, params={"w_act": w}), T,
                    np.ones_like(T), 0.0).outputs
    t1 = (1 - R / w) / R
    exact = np.where(T < t1, R * T, 1 - R / w * np.exp(-w * (T - t1)))
    assert np.max(np.abs(y - exact)) < 1e-6
    with pytest.raises(ValueError, match="rate_max: must be positive"):
        actuator(1.0, rate_max=-1.0)


@pytest.mark.parametrize("k", [1, 3])
@pytest.mark.parametrize("compile", [False, True])
def test_delay_of_a_sampled_sine_is_exactly_k_samples(k, compile):
    T = np.arange(0, 1, 0.001)
    u = np.sin(7 * T)
    y = fb.simulate(sample_hold(1, n_delay=k, dt=0.001), T, u,
                    compile=compile).outputs
    assert np.array_equal(y[k:], u[:-k]) and not y[:k].any()


def test_hold_holds_the_last_sample_k_samples_late():
    """N = 4 steps a sample: y_i = u_{(floor(i/N) - k) N}, 0 before."""
    N, k = 4, 2
    T = np.arange(0, 0.2, 0.001)
    u = np.cos(30 * T)
    y = fb.simulate(sample_hold(N, n_delay=k, dt=0.001), T, u).outputs
    j = np.arange(T.size) // N - k
    assert np.array_equal(y, np.where(j >= 0, u[np.maximum(j, 0) * N], 0.0))
    held = fb.simulate(sample_hold(N, dt=0.001), T, u).outputs
    assert np.array_equal(held, u[np.arange(T.size) // N * N])
    with pytest.raises(ValueError, match="n_delay"):
        sample_hold(N, n_delay=2, params={"n_delay": 3}, dt=0.001)
    with pytest.raises(ValueError, match="dt: sample_hold is discrete"):
        sample_hold(N, dt=0)


def test_quantization_error_is_at_most_half_a_step():
    rng = np.random.default_rng(1)
    x = rng.uniform(-5, 5, (2, 5000))
    q = 0.013
    T = np.arange(x.shape[1]) * 1e-3
    y = fb.simulate(quantizer(q), T, x).outputs
    assert np.max(np.abs(y - x)) <= q / 2 * (1 + 1e-9)
    assert np.allclose(y / q, np.round(y / q), atol=1e-9, rtol=0)


@pytest.mark.parametrize("order", [1, 3, 5])
def test_pade_delay_is_the_all_pass_pade_in_steady_state(order):
    """Input sin(w t), w T = 1: after the transient, y = sin(w t + phi) with
    phi the phase of N(jwT)/D(jwT) of the Pade coefficients (magnitude 1),
    within 1e-6 (the input is interpolated linearly between samples,
    (w h)^2 / 8 = 5e-7); the coefficients are python-control's."""
    Td, w = 0.05, 20.0
    c = pade_coefficients(order)
    num, den = ct.pade(Td, order)
    assert np.allclose(np.array(den) / den[0], (c * Td ** np.arange(
        order + 1))[::-1] / (c[-1] * Td ** order))
    s = 1j * w * Td
    phi = np.angle(np.polyval((c * (-1.0) ** np.arange(order + 1))[::-1], s)
                   / np.polyval(c[::-1], s))
    T = np.linspace(0, 3, 30001)
    y = fb.simulate(transport_delay(Td, order), T, np.sin(w * T),
                    np.zeros(order)).outputs
    late = T > 2
    assert np.max(np.abs(y[late] - np.sin(w * T[late] + phi))) < 1e-6
    assert abs(phi + w * Td) < np.deg2rad(10 if order == 1 else 1)


def test_back_calculation_integrator_against_its_closed_form():
    """FLC-I with a limit U, x constant: z' = -z/Tt + c, so z(t) = z_inf +
    (z0 - z_inf) exp(-t/Tt) with z_inf = Tt e - (b U + a + k1 e + k2 x2)/ki
    (flc_i's notes); 1e-9 at RK4 1 ms."""
    model = fb.paper_model()
    k1, k2, ki, Tt, U = 3.0, 5.0, 3.0, 0.5, 1.0
    e, x2 = -0.8, -0.5          # u = 2.94 at z = 0, beyond U
    ctrl = fb.flc_i(model, anti_windup=True, name="ctrl",
                    params={"k1": k1, "k2": k2, "ki": ki, "t_aw": Tt})
    diagram = ct.interconnect(
        [ctrl, actuator(U), ct.summing_junction(["ua", "-u"], "du",
                                                 name="excess")],
        connections=[["act.u", "ctrl.u"], ["excess.ua", "act.ua"],
                     ["excess.u", "ctrl.u"], ["ctrl.du", "excess.du"]],
        inplist=["ctrl.x1", "ctrl.x2"], inputs=["x1", "x2"],
        outlist=["ctrl.u", "act.ua"], outputs=["u", "ua"])
    T = np.linspace(0, 3, 3001)
    resp = fb.simulate(diagram, T, np.vstack([e + 0 * T, x2 + 0 * T]),
                       [0.0], return_x=True)
    a = model.a(e, x2)
    z_inf = Tt * e - (U + a + k1 * e + k2 * x2) / ki
    z = z_inf + (0.0 - z_inf) * np.exp(-T / Tt)
    assert np.all(resp.outputs[1] == U)             # at the limit throughout
    assert np.max(np.abs(resp.states[0] - z)) < 1e-9
    # the windup it prevents: without it z grows as e t
    plain = fb.flc_i(model, params={"k1": k1, "k2": k2, "ki": ki})
    assert plain.dynamics(0, [5.0], [e, x2])[0] == e


def test_model_error_is_the_perturbed_plant():
    """Plant + model_error(eps_a, eps_b) = the plant of (1 + eps_a) a,
    (1 + eps_b) b, to rounding."""
    base = fb.paper_model()
    eps_a, eps_b = 0.3, -0.2
    true = fb.Model(lambda x1, x2: 1.3 * base.a(x1, x2),
                    lambda x1, x2: 0.8 * base.b(x1, x2))
    T = fb.paper_time(10.0, 0.001)
    d = fb.paper_disturbance(T)
    error = fb.perturbed_plant(base, params={"eps_a": eps_a,
                                             "eps_b": eps_b})
    design = fb.controller("flc-bndo", base)
    runs = [fb.sample(fb.closed_loop(design, plant), 0.001)
            for plant in (error, true)]
    x1 = [fb.simulate(r, T, d, fb.initial_state(r, 1.0, 1.0), compile=False)
          .outputs[0] for r in runs]
    assert np.max(np.abs(x1[0] - x1[1])) < 1e-12
    with pytest.raises(ValueError, match="eps_b: must be greater than -1"):
        model_error(base, params={"eps_b": -1.0})


KINDS = ("flc", "flc-i", "flc-bndo", "flc-sldo", "flc-sldo-hodo", "flc-hodo",
         "smc-do")


def _run(loop, T, d):
    return fb.simulate(loop, T, d, fb.initial_state(loop, 1.0, 1.0))


@pytest.mark.parametrize("kind", KINDS)
def test_unreached_limit_is_todays_loop_bit_for_bit(kind):
    """U_max above every peak, no delay, exact sensor, the design's model,
    the designs fed the applied u: the same numbers as the paper's loop,
    continuous and sampled at the plant's step."""
    T = fb.paper_time(30.0, 0.001)
    d = fb.paper_disturbance(T)
    paper = fb.closed_loop(kind)
    real = fb.closed_loop(fb.controller(kind, applied_u=True), actuator=1e6)
    for ref, new in ((fb.sample(paper, 0.001), fb.sample(real, 0.001)),
                     (fb.sample(paper, 0.001, per_block=True),
                      fb.sample(real, 0.001, rate=1000))):
        ref, new = _run(ref, T, d), _run(new, T, d)
        for s in ref.output_labels:
            assert np.array_equal(ref.outputs[s], new.outputs[s]), s
        assert np.array_equal(new.outputs["u"], new.outputs["ua"])


def test_sampled_loop_delay_and_hold():
    """rate = 100 Hz at dt = 1 ms: the applied u is the command held over
    10 steps, one sample (10 ms) late; the designs see x held alike."""
    T = fb.paper_time(10.0, 0.001)
    loop = fb.sample(fb.closed_loop(fb.controller("flc-bndo", applied_u=True),
                                    delay=0.01), 0.001, rate=100)
    assert loop.params["n_hold"] == 10 and loop.params["n_delay"] == 1
    r = _run(loop, T, 0 * T)
    u, ua = r.outputs["u"], r.outputs["ua"]
    i = np.arange(T.size)
    sample = (i // 10 - 1) * 10
    assert np.array_equal(ua, np.where(sample >= 0,
                                       u[np.maximum(sample, 0)], 0.0))
    assert np.all(np.abs(r.outputs["x1"][-200:]) < 0.01)


def test_insertion_arguments_checked():
    loop = fb.closed_loop("flc")
    with pytest.raises(ValueError, match="rate: 1/\\(rate dt\\)"):
        fb.sample(loop, 0.001, rate=300)
    with pytest.raises(ValueError, match="dt: sample needs a step"):
        fb.sample(loop, 0, rate=100)
    with pytest.raises(ValueError, match="delay: must be a whole number"):
        fb.sample(fb.closed_loop("flc", delay=0.015), 0.001, rate=100)
    with pytest.raises(TypeError, match="actuator: expected a block"):
        fb.closed_loop("flc", actuator="5")
    with pytest.raises(ValueError, match="t_aw"):
        fb.closed_loop("flc-i", params={"t_aw": 2.0})
    loop = fb.closed_loop(fb.controller("flc-i", applied_u=True),
                          actuator=2.0, params={"t_aw": 2.0})
    assert loop.params["t_aw"] == 2.0 and "excess" in [
        s.name for s in loop.syslist]
    cont = fb.closed_loop("flc-bndo", delay=0.01)
    assert [s for s in cont.state_labels if s.startswith("delay")] == [
        "delay_z0", "delay_z1", "delay_z2"]
