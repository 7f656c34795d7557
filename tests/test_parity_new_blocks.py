"""python-control parity of the learners (flc_blocks.learners) and the
derivative realizations (flc_blocks.derivatives), as tests/test_parity.py
checks the established blocks: naming keywords, ``params=``, unknown
keywords, run-time parameter rules, pickling, and the design
(`flc_blocks.controller`) taking these blocks through ``learner=`` and
``front=``.

Expected values and where they come from:

- Renamed or unpickled blocks: the very same numbers (bitwise) as the block
  with its own names, the functions being the same code.
- ``params=``: the same numbers as the default block given the value at
  run time (bitwise), and the parameter in ``sys.params``.
- Hand-computed rates: the reduction's tau_n' = -k alpha s / (|s| + delta)
  (`sign_integrator`, k = 1 with q held); Levant's z1' = nu1 = xi2 (its
  output by construction); the front end's w' = (tau_n - w) / T_n; to
  rounding (1e-12 relative).
- The RK4 step of a state-independent rate f is x + h f exactly (all four
  stages equal), to rounding.
"""

import pickle

import numpy as np
import pytest
import control as ct

import flc_blocks as fb
from flc_blocks.loops import learner_loop

M = fb.paper_model()
ALPHA, DELTA = 0.03, 0.05


def _over(own, params):
    """The variant's parameters with ``params`` over them (``params`` as
    given when not a dict, for the factory to refuse)."""
    return own | params if isinstance(params, dict) else \
        own if params is None else params


def factories():
    """Each factory of the new blocks, with a variant or two."""
    return {
        "sign_integrator": lambda params=None, **kw: fb.sign_integrator(
            params=_over({"alpha": ALPHA}, params), **kw),
        "adaptive_integrator": lambda params=None, **kw:
            fb.adaptive_integrator(0.05, alpha_bounds=(0.01, 0.08),
                                   params=_over({"gamma": 0.5}, params),
                                   **kw),
        "consequent_learner": lambda params=None, **kw:
            fb.consequent_learner(
                n_mf=(3, 2), initial={"consequents": np.arange(6.0).reshape(
                    3, 2) / 5 - 0.5}, params=_over({"alpha": ALPHA}, params),
                **kw),
        "consequent_learner-type1": lambda params=None, **kw:
            fb.consequent_learner(n_mf=(2, 2), type2=False,
                                  params=_over({"alpha": ALPHA}, params),
                                  **kw),
        "levant_differentiator": lambda params=None, **kw:
            fb.levant_differentiator(
                params=_over({"L": 10.0, "h": 0.01}, params), **kw),
        "hodo": lambda params=None, **kw: fb.hodo(
            M, 7.0, params=_over({"tau_lag": 0.02}, params), **kw),
    }


FACTORIES = factories()


def points(sys, n=4, seed=3):
    """(x, u) pairs near the block's initial state."""
    rng = np.random.default_rng(seed)
    x0 = fb.initial_state(sys, 0.2, -0.1)
    return [(x0 + rng.normal(0, 0.3, sys.nstates),
             rng.normal(0, 0.4, sys.ninputs)) for _ in range(n)]


def assert_same_equations(a, b):
    """Same derivative and output at the test points, bitwise."""
    for x, u in points(a):
        np.testing.assert_array_equal(a.dynamics(0.1, x, u),
                                      b.dynamics(0.1, x, u))
        np.testing.assert_array_equal(a.output(0.1, x, u),
                                      b.output(0.1, x, u))


# -- pickling -----------------------------------------------------------------

@pytest.mark.parametrize("kind", list(FACTORIES))
@pytest.mark.parametrize("dt", [0, 0.001], ids=["continuous", "discrete"])
def test_blocks_pickle(kind, dt):
    """pickle.dumps once failed ("Can't pickle local object ... make")."""
    sys = FACTORIES[kind](dt=dt)
    back = pickle.loads(pickle.dumps(sys))
    assert back.state_labels == sys.state_labels
    assert back.params == sys.params
    assert back.dt == sys.dt
    np.testing.assert_array_equal(fb.initial_state(back, 0.2, -0.1),
                                  fb.initial_state(sys, 0.2, -0.1))
    assert_same_equations(back, sys)


@pytest.mark.parametrize("given", [
    {"learner": fb.sign_integrator(learn_q=False)},
    {"learner": fb.adaptive_integrator(0.03)},
    {"learner": fb.consequent_learner(n_mf=(2, 2))},
    {"front": fb.levant_differentiator(params={"L": 30.0})},
    {"front": fb.hodo(M, 20.0)},
], ids=["sign", "adaptive", "consequent", "levant", "hodo"])
def test_loops_with_the_new_blocks_pickle(given):
    cont = fb.closed_loop(fb.controller("flc-sldo", **given))
    for loop in (cont, fb.sample(cont, 0.001)):
        back = pickle.loads(pickle.dumps(loop))
        assert back.params == loop.params
        x = fb.initial_state(loop, 1.0, 1.0) + 0.01
        for d in (0.1, -0.3):
            np.testing.assert_array_equal(back.dynamics(0.1, x, [d]),
                                          loop.dynamics(0.1, x, [d]))
            np.testing.assert_array_equal(back.output(0.1, x, [d]),
                                          loop.output(0.1, x, [d]))


# -- naming keywords, params=, unknown keywords --------------------------------

@pytest.mark.parametrize("kind", list(FACTORIES))
def test_naming_keywords_rename_and_keep_the_equations(kind):
    own = FACTORIES[kind]()
    ins = [f"i{k}" for k in range(own.ninputs)]
    outs = [f"o{k}" for k in range(own.noutputs)]
    sts = [f"s{k}" for k in range(own.nstates)]
    sys = FACTORIES[kind](inputs=ins, outputs=outs, states=sts, name="B")
    assert (sys.input_labels, sys.output_labels, sys.state_labels,
            sys.name) == (ins, outs, sts, "B")
    assert_same_equations(sys, own)
    # a dict renames some, a count keeps them (python-control's meanings)
    first = own.input_labels[0]
    part = FACTORIES[kind](inputs={first: "w"})
    assert part.input_labels == ["w"] + own.input_labels[1:]
    assert FACTORIES[kind](outputs=own.noutputs).output_labels == \
        own.output_labels
    with pytest.raises(ValueError, match="outputs"):
        FACTORIES[kind](outputs=own.noutputs + 1)


#: factory, params= over the variant's
OVERRIDES = [
    ("sign_integrator", {"alpha": 0.1}),
    ("adaptive_integrator", {"gamma": 2.0, "sgn_delta": 0.1}),
    ("consequent_learner", {"q_eps": 0.01, "alpha": 0.1}),
    ("levant_differentiator", {"L": 30.0, "lam1": 1.4}),
    ("hodo", {"a0": 30.0, "a1": 300.0, "a2": 1000.0, "l1": 6.0}),
]


@pytest.mark.parametrize("kind, params", OVERRIDES,
                         ids=[o[0] for o in OVERRIDES])
def test_params_keyword_overrides_by_name(kind, params):
    sys = FACTORIES[kind](params=params)
    ref = FACTORIES[kind]()
    assert sys.params == ref.params | params
    for x, u in points(ref):
        np.testing.assert_array_equal(
            sys.dynamics(0.1, x, u), ref.dynamics(0.1, x, u, params=params))
        np.testing.assert_array_equal(
            sys.output(0.1, x, u), ref.output(0.1, x, u, params=params))
        assert not np.array_equal(sys.dynamics(0.1, x, u),
                                  ref.dynamics(0.1, x, u))
    with pytest.raises(ValueError, match="not_a_param"):
        FACTORIES[kind](params={"not_a_param": 1.0})
    with pytest.raises(TypeError, match="params"):
        FACTORIES[kind](params=[1.0])


@pytest.mark.parametrize("fn", [
    fb.sign_integrator, fb.adaptive_integrator, fb.consequent_learner,
    fb.levant_differentiator, fb.hodo], ids=lambda f: f.__name__)
def test_factories_take_python_control_keywords(fn):
    """As tests/test_api.py asks of the established factories: name and
    params keyword-only, python-control's naming keywords and dt through
    **kwargs."""
    import inspect
    pars = inspect.signature(fn).parameters
    for k in ("name", "params"):
        assert pars[k].kind is inspect.Parameter.KEYWORD_ONLY, k
    assert not {"inputs", "outputs", "states", "dt"} & set(pars)
    assert any(p.kind is p.VAR_KEYWORD for p in pars.values())


@pytest.mark.parametrize("kind", list(FACTORIES))
def test_unknown_keywords_rejected(kind):
    """The factories name a keyword they do not take."""
    with pytest.raises(TypeError, match="colour"):
        FACTORIES[kind](colour="red")


# -- run-time parameters ------------------------------------------------------

#: factory, a run-time value breaking its rule, the name in the message
RULES = [
    ("sign_integrator", {"alpha": -1.0}, "alpha"),
    ("sign_integrator", {"sgn_delta": 0.0}, "sgn_delta"),
    ("adaptive_integrator", {"gamma": -1.0}, "gamma"),
    ("adaptive_integrator", {"sgn_delta": -0.05}, "sgn_delta"),
    ("consequent_learner", {"alpha": 0.0}, "alpha"),
    ("consequent_learner", {"q_eps": -1e-4}, "q_eps"),
    ("levant_differentiator", {"L": -1.0}, "L"),
    ("levant_differentiator", {"h": 0.0}, "h"),
    ("levant_differentiator", {"lam1": -1.5}, "lam1"),
    ("hodo", {"a0": -1.0}, "a0"),
    ("hodo", {"a2": 1e9}, "a2"),             # a0 a1 = 21 * 147 < a2
    ("hodo", {"l1": -5.0}, "l1"),
    ("hodo", {"eta": 0.0}, "eta"),
    ("hodo", {"tau_lag": 0.0}, "tau_lag"),
    ("hodo", {"b1": np.nan}, "b1"),
]


@pytest.mark.parametrize("kind, params, name", RULES,
                         ids=[f"{r[0]}-{r[2]}" for r in RULES])
def test_run_time_params_checked_as_the_factories(kind, params, name):
    sys = FACTORIES[kind]()
    x, u = points(sys, 1)[0]
    for call in (sys.dynamics, sys.output):
        with pytest.raises(ValueError, match=f"^{name}: "):
            call(0.0, x, u, params=params)
    with pytest.raises(ValueError, match=f"^{name}: "):
        FACTORIES[kind](params=params)
    # good values at run time pass and act: the same as params= at build
    sys.dynamics(0.0, x, u)


def test_factory_arguments_by_the_same_rules():
    """The arguments that are not parameters (a block's structure, its
    initial state) are checked when it is built, naming them; a row that
    is not Hurwitz is refused by the parameter it breaks."""
    for call, name in (
            (lambda: fb.adaptive_integrator(-1.0), "alpha0"),
            (lambda: fb.adaptive_integrator(alpha_bounds=(0.1, 0.01)),
             "alpha_bounds"),
            (lambda: fb.sign_integrator(q0=1.5), "q0"),
            (lambda: fb.consequent_learner(initial={"q0": 2.0}), "q0"),
            (lambda: fb.consequent_learner(initial={"consequents": [1.0]}),
             "consequents"),
            (lambda: fb.hodo(M, -1.0), "wo"),
            (lambda: fb.hodo(M, params={"a0": 1.0, "a1": 1.0, "a2": 2.0}),
             "a2")):
        with pytest.raises(ValueError, match=name):
            call()


def test_run_time_rule_in_a_loop():
    """A learner's parameter given at run time to the loop it sits in is
    checked by the learner's rule, continuous and discrete."""
    def at(loop, dt):
        return fb.sample(loop, dt) if dt else loop

    for dt in (0, 0.001):
        loop = at(fb.closed_loop(fb.controller(
            "flc-sldo", learner=fb.adaptive_integrator(0.03))), dt)
        assert loop.params["gamma"] == 0.3
        x = fb.initial_state(loop, 1.0, 1.0)
        with pytest.raises(ValueError, match="gamma: must be positive"):
            loop.dynamics(0.0, x, [0.0], params={"gamma": -1.0})
        loop = at(fb.closed_loop(fb.controller(
            "flc-sldo", front=fb.hodo(M, 20.0))), dt)
        with pytest.raises(ValueError, match="a2: must be < a0 a1"):
            loop.dynamics(0.0, fb.initial_state(loop, 1.0, 1.0), [0.0],
                          params={"a2": 1e9})


# -- the equations, by hand ---------------------------------------------------

def test_rates_at_hand_computed_points():
    """tau_n' = -k alpha s / (|s| + delta) for the reduction, k by
    `reduction_rate`; Levant's xi2 = z1'; the front end's w' = (tau_n -
    w) / T_n and dhat_i = z_i + a_i x1 + b_i x2."""
    for learn_q, k in ((True, 2.0), (False, 1.0)):
        nf = fb.sign_integrator(learn_q=learn_q, name="nf",
                                inputs=["a", "b", "c"],
                                params={"alpha": ALPHA})
        for s in (-0.3, 0.02, 0.5):
            got = nf.dynamics(0, [0.1, 0.0], [0.7, -0.2, s])[0]
            assert got == pytest.approx(-k * ALPHA * s / (abs(s) + DELTA),
                                        rel=1e-12)
    diff = fb.levant_differentiator(states=["p", "q", "r"],
                                    params={"L": 10.0})
    x, v = np.array([0.3, -0.2, 0.5]), [0.25]
    assert diff.output(0, x, v)[1] == diff.dynamics(0, x, v)[1]
    assert diff.output(0, x, v)[0] == x[1]
    obs = fb.hodo(M, 7.0, params={"tau_lag": 0.04, "b0": 0.5, "b1": 0.0,
                                  "b2": -1.0})
    z = np.array([0.1, -0.2, 0.3, 0.05])
    u = np.array([0.4, -0.1, 0.2, 0.0, 0.45])        # x1, x2, u, dhat, tau_n
    assert obs.dynamics(0, z, u)[3] == pytest.approx((0.45 - 0.05) / 0.04,
                                                     rel=1e-12)
    a, b = (21.0, 147.0, 343.0), (0.5, 0.0, -1.0)
    np.testing.assert_allclose(
        obs.output(0, z, u)[2:],
        [z[i] + a[i] * u[0] + b[i] * u[1] for i in range(3)], rtol=1e-12)


@pytest.mark.parametrize("dt", [0.01, True], ids=["h", "True"])
def test_discrete_learner_is_the_rk4_step(dt):
    """dt as python-control's: an RK4 step of length h (1 for True); the
    reduction's rate does not depend on its state, so the step is
    x + h f exactly."""
    h = 1.0 if dt is True else dt
    cont = fb.sign_integrator(params={"alpha": ALPHA})
    disc = fb.sign_integrator(params={"alpha": ALPHA}, dt=dt)
    assert disc.dt == dt
    x, u = np.array([0.2, 0.0]), np.array([0.0, 0.0, 0.1])
    np.testing.assert_allclose(disc.dynamics(0, x, u),
                               x + h * cont.dynamics(0, x, u), rtol=1e-14)


# -- controller(learner=, front=) ---------------------------------------------

def loop_by_hand(**given):
    """FLC-SLDO wired here with ct.interconnect: plant (1), the SLDO with
    the given blocks, FLC-SLDO (53)."""
    obs = fb.sldo(M, name="obs", **given)
    extra = [s for s in obs.output_labels if s != "dhat"]
    blocks = [fb.plant(M), obs, fb.flc_sldo(M, name="ctrl")]
    return ct.interconnect(
        blocks,
        connections=[["plant.u", "ctrl.u"],
                     ["ctrl.x1", "plant.x1"], ["ctrl.x2", "plant.x2"],
                     ["obs.x1", "plant.x1"], ["obs.x2", "plant.x2"],
                     ["obs.u", "ctrl.u"], ["ctrl.dhat", "obs.dhat"],
                     ["ctrl.dhat_rate", "obs.dhat_rate"]],
        inplist=["plant.d"], inputs=["d"],
        outlist=["plant.x1", "plant.x2", "ctrl.u", "obs.dhat"]
        + [f"obs.{s}" for s in extra],
        outputs=["x1", "x2", "u", "dhat"] + extra, check_unused=False)


GIVEN = {
    "sign": lambda: {"learner": fb.sign_integrator(learn_q=False)},
    "consequent": lambda: {"learner": fb.consequent_learner(n_mf=(2, 3))},
    "levant": lambda: {"front": fb.levant_differentiator(
        params={"L": 30.0})},
    "hodo": lambda: {"front": fb.hodo(M, 20.0)},
    "adaptive+levant": lambda: {"learner": fb.adaptive_integrator(0.03),
                                "front": fb.levant_differentiator(
                                    params={"L": 3.0})},
}


def flc_sldo(**given):
    return fb.closed_loop(fb.controller("flc-sldo", **given))


@pytest.mark.parametrize("case", list(GIVEN))
def test_closed_loop_takes_the_blocks_as_wired_by_hand(case):
    loop = flc_sldo(**GIVEN[case]())
    hand = loop_by_hand(**GIVEN[case]())
    assert loop.state_labels == hand.state_labels
    assert loop.output_labels == hand.output_labels
    assert loop.params == hand.params
    rng = np.random.default_rng(5)
    for _ in range(3):
        x = fb.initial_state(loop, 1.0, 1.0) + \
            rng.normal(0, 0.05, loop.nstates)
        d = [float(rng.uniform(-0.5, 0.5))]
        np.testing.assert_allclose(loop.dynamics(0.2, x, d),
                                   hand.dynamics(0.2, x, d), rtol=1e-13,
                                   atol=1e-13)
        np.testing.assert_allclose(loop.output(0.2, x, d),
                                   hand.output(0.2, x, d), rtol=1e-13,
                                   atol=1e-13)


def test_closed_loop_learner_against_the_reduction_by_hand():
    """In the loop, the learner's state moves at -alpha s / (|s| + delta),
    s the loop's own output; the derivative realization's z1' is its xi2;
    the front end's w' = (tau_n - w) / T_n."""
    loop = flc_sldo(learner=fb.sign_integrator(learn_q=False),
                    front=fb.levant_differentiator(params={"L": 30.0}))
    x = fb.initial_state(loop, 1.0, 1.0) + 0.02
    dx, y = loop.dynamics(0, x, [0.3]), loop.output(0, x, [0.3])
    out = dict(zip(loop.output_labels, y))
    rate = dict(zip(loop.state_labels, dx))
    s = out["s"]
    assert rate["obs_learner_tau_n"] == pytest.approx(
        -ALPHA * s / (abs(s) + DELTA), rel=1e-12)
    assert rate["obs_diff_z1"] == pytest.approx(out["xi2"], rel=1e-12)
    loop = flc_sldo(front=fb.hodo(M, 20.0))
    x = fb.initial_state(loop, 1.0, 1.0) + 0.02
    out = dict(zip(loop.output_labels, loop.output(0, x, [0.3])))
    rate = dict(zip(loop.state_labels, loop.dynamics(0, x, [0.3])))
    w = x[loop.state_labels.index("obs_front_w")]
    assert rate["obs_front_w"] == pytest.approx((out["tau_n"] - w) / 0.01,
                                                rel=1e-12)


def test_closed_loop_with_blocks_discrete_and_sampled():
    """sample(loop, h): the loop's continuous part is the continuous loop
    with the same blocks; per block: the SLDO (with them) discretized as
    one block."""
    nf = fb.sign_integrator()
    cont = flc_sldo(learner=nf)
    disc = fb.sample(cont, 0.001)
    assert disc.dt == 0.001 and disc.params == cont.params
    x = fb.initial_state(cont, 1.0, 1.0) + 0.01
    np.testing.assert_array_equal(disc.continuous.dynamics(0, x, [0.2]),
                                  cont.dynamics(0, x, [0.2]))
    sampled = fb.sample(cont, 0.001, per_block=True)
    assert sampled.state_labels == cont.state_labels
    obs = next(s for s in sampled.syslist if s.name == "obs")
    assert obs.dt == 0.001
    assert "learner_tau_n" in obs.state_labels


def test_design_takes_the_parameters_of_the_blocks_it_holds():
    """params= reaches the blocks given (python-control's parameters are not
    namespaced: the learner's alpha is the loop's); a name none of the
    design's blocks has is refused, naming it, and so is a block where the
    kind has none."""
    nf = fb.sign_integrator()
    ctrl = fb.controller("flc-sldo", learner=nf, params={"alpha": 0.1,
                                                         "sgn_delta": 0.1})
    assert (ctrl.params["alpha"], ctrl.params["sgn_delta"]) == (0.1, 0.1)
    obs = next(b for b in ctrl.parts if b.name == "obs")
    learner = next(b for b in obs.syslist if b.name == "learner")
    assert learner.params["alpha"] == 0.1
    with pytest.raises(ValueError, match="wf"):
        fb.controller("flc-sldo", front=fb.levant_differentiator(),
                      params={"wf": 20.0})
    with pytest.raises(ValueError, match="l2"):
        fb.controller("flc-sldo", front=fb.hodo(M), params={"l2": 1.0})
    with pytest.raises(ValueError, match="l2"):
        fb.closed_loop(fb.controller("flc-sldo", front=fb.hodo(M)),
                       params={"l2": 1.0})
    with pytest.raises(TypeError, match="learner"):
        fb.controller("flc-bndo", learner=nf)
    with pytest.raises(ValueError, match="learner"):
        fb.controller("flc-sldo", learner=fb.conventional_law())
    with pytest.raises(ValueError, match="learner"):
        fb.controller("flc-sldo", learner=fb.sign_integrator(dt=0.01))
    # the SLDO's own parameters still reach the loop with a learner given
    loop = fb.closed_loop(fb.controller("flc-sldo", learner=nf),
                          params={"eta": 20.0, "wf": 30.0})
    assert (loop.params["eta"], loop.params["wf"]) == (20.0, 30.0)
    assert loop.params["alpha"] == ALPHA
    with pytest.raises(ValueError, match="wo"):       # the filter's is wf
        fb.controller("flc-sldo", params={"wo": 30.0})
    with pytest.raises(ValueError, match="wf"):       # the observer's is wo
        fb.controller("flc-sldo-hodo", params={"wf": 30.0})
    with pytest.raises(TypeError, match="front"):     # the kind fixes it
        fb.controller("flc-sldo-hodo", front=fb.differentiator())
    with pytest.raises(ValueError, match="wf"):
        fb.controller("flc-sldo", front=fb.hodo(M), params={"wf": 30.0})


def test_smc_sldo_takes_a_learner():
    loop = fb.closed_loop(fb.controller(
        "smc-sldo", learner=fb.adaptive_integrator(0.03)))
    assert "obs_learner_alpha" in loop.state_labels
    assert {"c_s", "k_s", "gamma"} <= set(loop.params)


def test_learner_loop_is_closed_loop_with_the_learner():
    """learner_loop, kept for 0.1's callers (deprecated), is the thin call
    of closed_loop(controller("flc-sldo", learner=...))."""
    nf = fb.consequent_learner(n_mf=(2, 2))
    with pytest.warns(DeprecationWarning, match="learner=learner"):
        a = learner_loop(nf, noise=True, l1=6.0, wf=40.0)
    b = fb.closed_loop(fb.controller("flc-sldo", learner=nf,
                                     params={"l1": 6.0, "wf": 40.0}),
                       sensor=fb.measurement_noise(2))
    assert a.state_labels == b.state_labels and a.params == b.params
    assert a.input_labels == ["d", "n1", "n2"]
    x = fb.initial_state(a, 1.0, 1.0) + 0.01
    w = [0.1, 0.01, -0.02]
    np.testing.assert_array_equal(a.dynamics(0, x, w), b.dynamics(0, x, w))


def test_learner_loop_takes_its_old_derivative_keyword():
    nf = fb.consequent_learner(n_mf=(2, 2))
    with pytest.warns(DeprecationWarning):
        a = learner_loop(nf, derivative="filter", wf=40.0)
    assert a.params["wf"] == 40.0
