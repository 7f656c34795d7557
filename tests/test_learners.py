"""The learners of flc_blocks.learners: the reduction of the paper's T2NFS to
an integrator of sgn(s), and the variants in which the fuzzy structure
matters, against invariants derived here and hand-computed points."""

import numpy as np
import pytest
import control as ct

import flc_blocks as fb
from flc_blocks.learners import (adaptive_integrator, consequent_learner,
                                 reduction_rate, sign_integrator)
from flc_blocks.realization import Kernel, block

ALPHA, DELTA = 0.03, 0.05
T = fb.paper_time()
D = fb.paper_disturbance(T)
DT = T[1] - T[0]


def run(loop, t=T, d=D, **kw):
    return fb.simulate(loop, t, d, fb.initial_state(loop, 1.0, 1.0), **kw)


def with_learner(learner, front=None):
    """FLC-SLDO's loop with the learner given (and the front, the paper's
    filter by default)."""
    return fb.closed_loop(fb.controller("flc-sldo", learner=learner,
                                        front=front))


def sg(s):
    return s / (np.abs(s) + DELTA)


def cumtrapz(y):
    return np.concatenate([[0.0], np.cumsum((y[1:] + y[:-1]) / 2 * DT)])


# ------------------------------------------------------------ the reduction


def scaled_spread_rate(learner, scale):
    """The T2NFS `learner` with its spread rules (29)-(32) multiplied by
    `scale`, built as a kernel around the learner's own equations: every
    other rule, the output and the guards are the T2NFS's (scale 1 is the
    T2NFS)."""
    kern = learner.kernel
    spread = np.array([i for i, s in enumerate(learner.state_labels)
                       if s.startswith("sigma")])

    def make(jit):
        update0, output, _ = kern.functions(jit)

        @jit
        def update(t, x, u, p, dx):
            update0(t, x, u, p, dx)
            for i in spread:
                dx[i] *= scale

        return update, output

    return block(Kernel(make, params=kern.params, x0=kern.x0),
                 inputs=learner.input_labels, outputs=learner.output_labels,
                 states=learner.state_labels, name=learner.name)


@pytest.fixture(scope="module")
def reduced():
    """FLC-SLDO on the paper's scenario with the reduced learner (k = 1)."""
    return run(with_learner(sign_integrator(learn_q=False,
                                            params={"alpha": ALPHA})))


def test_the_t2nfs_given_is_the_default_loop():
    """controller("flc-sldo", learner=t2nfs()) is closed_loop("flc-sldo"),
    to rounding."""
    a = run(fb.closed_loop("flc-sldo"), t=T[:2001], d=D[:2001])
    b = run(with_learner(fb.t2nfs()), t=T[:2001], d=D[:2001])
    for k in ("x1", "u", "dhat", "tau_n", "s", "q"):
        np.testing.assert_allclose(b.outputs[k], a.outputs[k], rtol=0,
                                   atol=1e-12)


@pytest.mark.parametrize("type2", [False, True], ids=["type1", "type2-q-held"])
def test_t2nfs_equals_sign_integrator(reduced, type2):
    """The paper's T2NFS (type 1, and type 2 with q held) in FLC-SLDO on the
    paper's 60 s scenario is the integrator tau_n' = -alpha sgn(s): the two
    closed loops agree to 1e-9 in tau_n and 1e-10 in x1, dhat (RK4 at 1 ms
    keeps the invariant "normalized firing constant" only to its own
    accuracy; measured 2e-13).  No guard acts (guard_time = 0), so the rules
    are the paper's exactly."""
    full = run(with_learner(fb.t2nfs(type2=type2, learn_q=False,
                                     params={"alpha": ALPHA})))
    assert full.outputs["guard_time"][-1] == 0.0
    assert np.ptp(full.outputs["tau_n"]) > 0.05     # it did learn something
    np.testing.assert_allclose(full.outputs["tau_n"], reduced.outputs["tau_n"],
                               rtol=0, atol=1e-9)
    for k in ("x1", "dhat", "s"):
        np.testing.assert_allclose(full.outputs[k], reduced.outputs[k],
                                   rtol=0, atol=1e-10)


def test_type2_with_q_free_is_the_integrator_plus_d_dq():
    """Type 2 with q adapting, along its own run on the paper's scenario.

    (a) The normalized firing strengths stay at their initial values W (to
    1e-9), and tau_n = F M^T with M = q W_lower + (1 - q) W_upper to 1e-9:
    the reduction's premise holds with q free too.
    (b) tau_n(t) = -alpha int sgn(s) dt + int D dq, D = F (W_lower -
    W_upper)^T: checked to 3e-4, the accuracy of Simpson's rule for
    int sgn(s) dt on the 1 ms grid through the step's fast transient (the
    same quadrature is 9.5e-5 off in the q-held run, where the identity is
    exact by the previous test); the D dq term itself reaches 2.4e-3.
    (c) Where the q rule acts, D dq = -alpha sgn(s) dt; the guard holds it
    the rest of the time, so |int D dq| <= alpha (60 - guard_time), no
    spread guard acting here (the held runs have guard_time 0)."""
    from scipy.integrate import cumulative_simpson
    nf = fb.t2nfs(params={"alpha": ALPHA})
    loop = with_learner(nf)
    r = run(loop, return_states=True)
    labels = loop.state_labels
    x = r.states[[labels.index(f"obs_t2nfs_{s}") for s in nf.state_labels]]
    I = J = 3                     # state layout: r1, r2, sigma1, sigma2, f, q

    def firing(k):
        """(19)-(25) written again from the states, set k (0 lower)."""
        r1 = x[[k * I + i for i in range(I)]]
        s1 = x[[12 + k * I + i for i in range(I)]]
        r2 = x[[6 + k * J + j for j in range(J)]]
        s2 = x[[18 + k * J + j for j in range(J)]]
        w = np.exp(-(r1 / s1)[:, None] ** 2 - (r2 / s2)[None, :] ** 2)
        return w / w.sum(axis=(0, 1))

    Wl, Wu = np.asarray(firing(0)), np.asarray(firing(1))
    assert np.max(np.abs(Wl - Wl[:, :, :1])) < 1e-9
    assert np.max(np.abs(Wu - Wu[:, :, :1])) < 1e-9
    F, q = x[24:33], np.clip(x[33], 0.0, 1.0)      # q as (24) uses it
    wl, wu = Wl[:, :, 0].ravel(), Wu[:, :, 0].ravel()
    np.testing.assert_allclose(r.outputs["tau_n"],
                               (wl @ F) * q + (wu @ F) * (1 - q), atol=1e-9)
    Dk = (wl - wu) @ F
    DdQ = np.concatenate([[0.0], np.cumsum((Dk[1:] + Dk[:-1]) / 2
                                           * np.diff(q))])
    integ = cumulative_simpson(ALPHA * sg(r.outputs["s"]), x=T, initial=0.0)
    np.testing.assert_allclose(r.outputs["tau_n"], -integ + DdQ, atol=3e-4)
    assert np.max(np.abs(DdQ)) > 1e-3
    held = r.outputs["guard_time"][-1]
    assert 55.0 < held < 60.0                       # 58.6 s, as the issue says
    assert np.max(np.abs(DdQ)) <= ALPHA * (60.0 - held) + 1e-6


def test_a_perturbed_premise_rule_breaks_the_reduction(reduced):
    """The same comparison with the spread rules scaled by 1.5: the normalized
    firing now moves with xi and the equality fails by 1000 times its
    tolerance 1e-9 (measured 1.06e-6: at alpha = 0.03 the consequents, and
    so what the firing weighs, stay small); the kernel with scale 1 passes
    it (so the wrapper is sound)."""
    base = fb.t2nfs(type2=False, params={"alpha": ALPHA})
    same = run(with_learner(scaled_spread_rate(base, 1.0)))
    np.testing.assert_allclose(same.outputs["tau_n"],
                               reduced.outputs["tau_n"], rtol=0, atol=1e-9)
    off = run(with_learner(scaled_spread_rate(base, 1.5)))
    gap = np.max(np.abs(off.outputs["tau_n"] - reduced.outputs["tau_n"]))
    assert gap > 1e-7, gap


# ------------------------------------------------------ hand-computed points


@pytest.mark.parametrize("type2, learn_q, k", [(True, True, 2.0),
                                                (True, False, 1.0),
                                                (False, True, 1.0)])
def test_sign_integrator_rate(type2, learn_q, k):
    """tau_n' = -k alpha s/(|s| + delta): at s = 0.05, -k alpha / 2; outputs
    tau_n = state, q = q0, guard 0."""
    nf = sign_integrator(type2=type2, learn_q=learn_q, q0=0.25,
                         params={"alpha": ALPHA})
    assert reduction_rate(type2, learn_q) == k
    np.testing.assert_allclose(nf.dynamics(0, [0.7, 0.0], [9.0, -9.0, 0.05]),
                               [-k * ALPHA / 2, 0.0], rtol=1e-14)
    np.testing.assert_allclose(nf.output(0, [0.7, 0.0], [0, 0, 0.05]),
                               [0.7, 0.25, 0.0, 0.0])


def test_adaptive_rate_rule_and_bound():
    """alpha' = gamma |s| below the bound; at alpha_max the rate is 0 and the
    guard counted; tau_n' = -k alpha sgn(s) with the state's alpha."""
    nf = adaptive_integrator(0.03, alpha_bounds=(0.01, 2.0), learn_q=False,
                             params={"gamma": 0.5})
    np.testing.assert_allclose(nf.dynamics(0, [0, 0.4, 0], [0, 0, -0.15]),
                               [0.4 * 0.75, 0.5 * 0.15, 0.0], rtol=1e-14)
    np.testing.assert_allclose(nf.dynamics(0, [0, 2.0, 0], [0, 0, 0.05]),
                               [-1.0, 0.0, 1.0], rtol=1e-14)
    assert nf.output(0, [0, 2.0, 0], [0, 0, 0.05])[2] == 1.0
    with pytest.raises(ValueError, match="alpha0"):
        adaptive_integrator(5.0, alpha_bounds=(0.01, 3.0))
    with pytest.raises(ValueError, match="alpha_bounds"):
        adaptive_integrator(0.1, alpha_bounds=(1.0, 0.5))


def test_adaptive_rate_trajectory_by_hand():
    """s = 0.1 held: alpha(t) = alpha0 + gamma 0.1 t until alpha_max, then
    alpha_max; tau_n(t) = -k sgn(0.1) int alpha dt, a parabola then a line
    (k = 2: type 2 with q free).  python-control, tight tolerances."""
    a0, g, amax = 0.05, 0.5, 0.3          # the bound is reached at t = 5 s
    nf = adaptive_integrator(a0, alpha_bounds=(0.01, amax),
                             params={"gamma": g})
    t = np.linspace(0, 8, 81)
    r = ct.input_output_response(nf, t, [0 * t, 0 * t, 0.1 + 0 * t],
                                 fb.initial_state(nf, 0, 0),
                                 solve_ivp_kwargs={"rtol": 1e-10,
                                                   "atol": 1e-12,
                                                   "max_step": 0.01})
    alpha = np.minimum(a0 + g * 0.1 * t, amax)
    t_b = (amax - a0) / (g * 0.1)
    integral = np.where(t < t_b, a0 * t + g * 0.05 * t ** 2,
                        a0 * t_b + g * 0.05 * t_b ** 2 + amax * (t - t_b))
    np.testing.assert_allclose(r.states[1], alpha, atol=1e-6)
    np.testing.assert_allclose(r.outputs[0], -2 * sg(0.1) * integral,
                               atol=1e-5)
    np.testing.assert_allclose(r.outputs[3], np.maximum(t - t_b, 0),
                               atol=0.02)     # guard time, to a solver step


def firing_by_hand(xi1, xi2, c1, s1, c2, s2):
    w = np.exp(-((xi1 - c1) / s1)[:, None] ** 2
               - ((xi2 - c2) / s2)[None, :] ** 2)
    return w / w.sum()


def test_consequent_learner_point():
    """Two rules per input, centres -1, 1, spreads 2 (upper), 1.6 (lower):
    at xi = (0.3, -0.2), W written again here; tau_n = F (q W_lo + (1 - q)
    W_up)^T (24); type 1 uses the upper set alone."""
    F = np.array([[1.0, -2.0], [0.5, 3.0]])
    c = np.array([-1.0, 1.0])
    up, lo = np.array([2.0, 2.0]), np.array([1.6, 1.6])
    Wu = firing_by_hand(0.3, -0.2, c, up, c, up)
    Wl = firing_by_hand(0.3, -0.2, c, lo, c, lo)
    nf2 = consequent(initial={"consequents": F, "q0": 0.3})
    nf1 = consequent(type2=False, initial={"consequents": F})
    x2 = np.concatenate([F.ravel(), [0.3, 0.0]])
    x1 = np.concatenate([F.ravel(), [0.0]])
    u = [0.3, -0.2, 0.0]
    np.testing.assert_allclose(nf2.output(0, x2, u)[0],
                               np.sum(F * (0.3 * Wl + 0.7 * Wu)), rtol=1e-13)
    np.testing.assert_allclose(nf1.output(0, x1, u)[0], np.sum(F * Wu),
                               rtol=1e-13)


def consequent(n_mf=(2, 2), **kw):
    """The consequent learner at the paper's alpha."""
    return consequent_learner(n_mf=n_mf, params={"alpha": ALPHA}, **kw)


def random_case(rng, type2, I=3, J=2):
    F = rng.uniform(-2, 2, (I, J))
    start = dict(consequents=F, centres=(rng.uniform(-1, 1, I),
                                         rng.uniform(-1, 1, J)),
                 sigma_upper=(rng.uniform(0.5, 2, I),
                              rng.uniform(0.5, 2, J)), q0=0.4)
    start["sigma_lower"] = (
        start["sigma_upper"][0] * rng.uniform(0.3, 0.9, I),
        start["sigma_upper"][1] * rng.uniform(0.3, 0.9, J))
    nf = consequent((I, J), type2=type2, initial=start)
    return nf, fb.initial_state(nf, 0, 0), F


@pytest.mark.parametrize("type2", [False, True])
def test_consequent_rule_gives_minus_alpha_sgn(type2):
    """(33): the learned part of tau_n', sum_ij f'_ij M_ij, is exactly
    -alpha sgn(s) (M^T M cancels), at random premises, inputs and s."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        nf, x, F = random_case(rng, type2)
        u = [rng.normal(), rng.normal(), rng.normal(0, 0.1)]
        dF = nf.dynamics(0, x, u)[:F.size]
        # M = d tau_n / d F, by perturbing each consequent
        M = np.empty(F.size)
        for n in range(F.size):
            e = np.zeros_like(x)
            e[n] = 1.0
            M[n] = nf.output(0, x + e, u)[0] - nf.output(0, x, u)[0]
        np.testing.assert_allclose(M.sum(), 1.0, rtol=1e-12)   # convex
        np.testing.assert_allclose(dF @ M, -ALPHA * sg(u[2]), rtol=1e-10)


def test_consequent_tau_n_is_a_function_of_xi():
    """With F fixed (s = 0: no learning) tau_n changes as xi moves through
    the memberships; and it stays in [min F, max F] (convex combination)."""
    rng = np.random.default_rng(4)
    nf, x, F = random_case(rng, True)
    taus = [nf.output(0, x, [a, b, 0.0])[0]
            for a in np.linspace(-1, 1, 5) for b in np.linspace(-1, 1, 5)]
    assert np.ptp(taus) > 0.1 * np.ptp(F)
    assert F.min() <= min(taus) and max(taus) <= F.max()


def test_type1_and_type2_differ_only_through_the_footprint():
    """Unequal spreads: type 2 (q = 0.4) and type 1 outputs differ; equal
    lower and upper spreads: they agree for any q (M = W)."""
    F = np.array([[1.0, -1.0, 2.0], [0.0, 3.0, -2.0], [1.5, 0.5, -1.0]])
    u = [0.35, -0.6, 0.0]
    t1 = consequent((3, 3), type2=False, initial={"consequents": F})
    y1 = t1.output(0, fb.initial_state(t1, 0, 0), u)[0]
    t2 = consequent((3, 3), initial={"consequents": F, "q0": 0.4})
    y2 = t2.output(0, fb.initial_state(t2, 0, 0), u)[0]
    assert abs(y2 - y1) > 1e-3, (y1, y2)
    sig = (np.full(3, 1.0), np.full(3, 1.0))
    for q in (0.0, 0.4, 1.0):
        eq = consequent((3, 3), initial={"consequents": F, "q0": q,
                                         "sigma_upper": sig,
                                         "sigma_lower": sig})
        np.testing.assert_allclose(eq.output(0, fb.initial_state(eq, 0, 0),
                                             u)[0], y1, rtol=1e-13)


def test_normalized_q_rule_is_bounded_and_signed():
    """q' = -alpha sgn(s) D/(D^2 + eps): |q'| <= alpha/(2 sqrt eps); D q' has
    the sign of -sgn(s) and magnitude below alpha |sgn(s)|; where D^2 >> eps
    it is (34), -alpha sgn(s)/D, to D^2/eps relative.  D by perturbing q."""
    rng = np.random.default_rng(5)
    eps = 1e-4
    for _ in range(30):
        nf, x, F = random_case(rng, True)
        x = x.copy()
        x[:F.size] *= 10 ** rng.uniform(-4, 1)      # D from tiny to large
        u = [rng.normal(), rng.normal(), rng.normal(0, 0.1)]
        dq = nf.dynamics(0, x, u)[F.size]
        xq = x.copy()
        xq[F.size] = 1.0
        x0_ = x.copy()
        x0_[F.size] = 0.0
        Dq = nf.output(0, xq, u)[0] - nf.output(0, x0_, u)[0]
        g = ALPHA * sg(u[2])
        assert abs(dq) <= ALPHA / (2 * np.sqrt(eps)) * (1 + 1e-12)
        np.testing.assert_allclose(dq, -g * Dq / (Dq ** 2 + eps), rtol=1e-8,
                                   atol=1e-15)
        assert Dq * dq * g <= 0 and abs(Dq * dq) <= abs(g)
        if Dq ** 2 > 1e4 * eps:
            np.testing.assert_allclose(dq, -g / Dq, rtol=2e-4)


def test_q_projection_and_fixed_rule():
    """At q = 1 an outward q' is set to 0 and counted; q_rule='fixed' holds
    q (q' = 0, no guard); bad q_rule is named."""
    F = np.ones((2, 2)) * np.array([[1.0], [-1.0]])
    nf = consequent(initial={"consequents": F, "q0": 1.0})
    x = fb.initial_state(nf, 0, 0)
    for s in (0.1, -0.1):
        dx, y = nf.dynamics(0, x, [0.9, 0.1, s]), nf.output(0, x, [0.9, 0.1, s])
        assert dx[4] <= 0.0 and (dx[4] < 0) == (y[2] == 0.0)
    fixed = consequent(initial={"consequents": F}, q_rule="fixed")
    xf = fb.initial_state(fixed, 0, 0)
    assert fixed.dynamics(0, xf, [0.9, 0.1, 0.1])[4] == 0.0
    with pytest.raises(ValueError, match="q_rule"):
        consequent_learner(q_rule="paper")
    with pytest.raises(ValueError, match="sigma_lower"):
        consequent_learner(initial={"sigma_lower": (np.zeros(3),
                                                    np.ones(3))})


def test_consequent_learner_at_fixed_inputs_is_an_integrator():
    """xi held constant: M is constant (q fixed), so tau_n(t) = tau_n(0) -
    alpha int sgn(s) dt exactly (python-control, tight tolerances)."""
    rng = np.random.default_rng(6)
    F = rng.uniform(-1, 1, (3, 3))
    nf = consequent((3, 3), initial={"consequents": F}, q_rule="fixed")
    t = np.linspace(0, 5, 501)
    s = 0.08 * np.sin(2 * t) + 0.02
    r = ct.input_output_response(nf, t, [np.full_like(t, 0.3),
                                         np.full_like(t, -0.4), s],
                                 fb.initial_state(nf, 0, 0),
                                 solve_ivp_kwargs={"rtol": 1e-10,
                                                   "atol": 1e-12})
    tau = r.outputs[0]
    ref = tau[0] - ALPHA * np.array([np.trapezoid(sg(s[:k + 1]), t[:k + 1])
                                     for k in range(t.size)])
    np.testing.assert_allclose(tau, ref, atol=2e-6)


# ------------------------------------------------------ adaptive acceptance


@pytest.mark.slow
@pytest.mark.parametrize("derivative", ["filter", "hodo"])
def test_adaptive_rate_takes_over_from_003_over_600_s(derivative):
    """Acceptance (issue 13): from alpha(0) = 0.03, the adaptive rate reaches
    takeover, RMS tau_c < RMS tau_n over 45-60 s, and over the paper's
    scenario repeated to 600 s stays finite, alpha within one step of its
    bounds, takeover in every period's 45-60 s window.  With the BNDO and
    the filter (the realization the issue measured) no period's late max
    |x1| is above the first's (measured: 0.00263, then 0.00261 in every
    period).  With the default observer alpha reaches its bound 3 and the
    late max rises after the first period (measured 0.00365, then 0.0040
    falling to 0.00392): asserted only to stay 10x below FLC-BNDO's 0.099
    (Remark 4's error) in every period."""
    P, N = 60.0, 10
    t = fb.paper_time(P * N)
    d = fb.paper_disturbance(t % P)
    nf = adaptive_integrator(0.03)
    loop = with_learner(nf, front=fb.hodo(fb.paper_model())
                        if derivative == "hodo" else None)
    r = run(loop, t=t, d=d, return_states=True)
    assert np.all(np.isfinite(r.states))
    a = r.states[loop.state_labels.index("obs_learner_alpha")]
    assert a.min() >= 0.03 and a.max() <= 3.0 * (1 + 1e-2)
    tc, tn, x1 = r.outputs["tau_c"], r.outputs["tau_n"], r.outputs["x1"]
    lates = []
    for k in range(N):
        w = (t >= k * P + 45.0 - 1e-9) & (t <= (k + 1) * P + 1e-9)
        rms_c, rms_n = np.sqrt(np.mean(tc[w] ** 2)), np.sqrt(np.mean(tn[w] ** 2))
        assert rms_c < rms_n, (k, rms_c, rms_n)
        lates.append(np.max(np.abs(x1[w])))
    if derivative == "filter":
        assert max(lates) <= lates[0] * 1.01, lates
    else:
        assert max(lates) < 0.099 / 10, lates


# ------------------------------------------------------------- arguments

FACTORIES = [sign_integrator, adaptive_integrator, consequent_learner]


@pytest.mark.parametrize("fn", FACTORIES, ids=lambda f: f.__name__)
def test_arguments_are_documented(fn):
    import inspect
    doc = inspect.getdoc(fn)
    for name, par in inspect.signature(fn).parameters.items():
        if par.kind not in (par.VAR_POSITIONAL, par.VAR_KEYWORD):
            assert name in doc, f"{fn.__name__}: '{name}' undocumented"


@pytest.mark.parametrize("fn", FACTORIES, ids=lambda f: f.__name__)
def test_unknown_keywords_rejected(fn):
    with pytest.raises(TypeError, match="not_a_keyword"):
        fn(not_a_keyword=1)


@pytest.mark.parametrize("fn, kwargs, name", [
    (sign_integrator, {"params": {"alpha": 0.0}}, "alpha"),
    (sign_integrator, {"params": {"sgn_delta": -1.0}}, "sgn_delta"),
    (sign_integrator, {"q0": 1.5}, "q0"),
    (adaptive_integrator, {"params": {"gamma": 0.0}}, "gamma"),
    (adaptive_integrator, {"alpha_bounds": (0.0, 1.0)}, "alpha_bounds"),
    (consequent_learner, {"params": {"alpha": np.nan}}, "alpha"),
    (consequent_learner, {"n_mf": (3, 0)}, "n_mf"),
    (consequent_learner, {"params": {"q_eps": 0.0}}, "q_eps"),
    (consequent_learner, {"initial": {"centres": (np.zeros(2),
                                                  np.zeros(3))}}, "centres"),
    (consequent_learner, {"initial": {"consequents": np.zeros((2, 2))}},
     "consequents"),
    (consequent_learner, {"initial": {"sigma": 1.0}}, "initial"),
])
def test_bad_arguments_are_named(fn, kwargs, name):
    with pytest.raises(ValueError, match=name):
        fn(**kwargs)


def test_design_rejects_a_learner_without_the_signals():
    bad = fb.conventional_law()
    with pytest.raises(ValueError, match="learner"):
        fb.controller("flc-sldo", learner=bad)


@pytest.mark.parametrize("make", [
    lambda: consequent((3, 2), initial={"consequents": np.arange(6.0)
                                        .reshape(3, 2) / 5 - 0.5}),
    lambda: consequent((3, 2), type2=False),
    lambda: adaptive_integrator(0.05, alpha_bounds=(0.01, 0.08),
                                params={"gamma": 0.5}),
    lambda: sign_integrator(params={"alpha": ALPHA}),
], ids=["consequent", "consequent-type1", "adaptive", "integrator"])
def test_compiled_kernel_equals_the_python_one(make):
    """The kernel as fb.simulate compiles it (numba, with the `both` fast
    path where it has one) and as python-control calls it give the same
    derivative and output, at random states and inputs (q and alpha also
    beyond their bounds), to 1e-12."""
    numba = pytest.importorskip("numba")
    nf = make()
    kern = nf.kernel
    upd, out, both = kern.functions(numba.njit)
    p = np.array(list(kern.params.values()), dtype=float)
    rng = np.random.default_rng(7)
    for _ in range(25):
        x = fb.initial_state(nf, 0, 0) + rng.normal(0, 0.5, nf.nstates)
        u = rng.normal(0, [0.8, 0.8, 0.1])
        dx, y = np.empty(nf.nstates), np.empty(nf.noutputs)
        upd(0.0, x, u, p, dx)
        out(0.0, x, u, p, y)
        np.testing.assert_allclose(dx, nf.dynamics(0, x, u), rtol=1e-12,
                                   atol=1e-14)
        np.testing.assert_allclose(y, nf.output(0, x, u), rtol=1e-12,
                                   atol=1e-14)
        if both is not None:
            dx2, y2 = np.empty(nf.nstates), np.empty(nf.noutputs)
            both(0.0, x, u, p, y2, dx2)
            np.testing.assert_allclose(dx2, dx, rtol=1e-12, atol=1e-14)
            np.testing.assert_allclose(y2, y, rtol=1e-12, atol=1e-14)
