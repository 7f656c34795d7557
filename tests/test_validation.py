"""Bad parameters raise errors that name the parameter."""

import warnings

import numpy as np
import pytest

import flc_blocks as fb

M = fb.paper_model()




CASES = [
    (lambda: fb.flc(M, params={"k1": -1.0}), ValueError, "k1"),
    (lambda: fb.flc(M, params={"k2": 0.0}), ValueError, "k2"),
    (lambda: fb.flc(M, params={"k1": np.nan}), ValueError, "k1"),
    (lambda: fb.flc(M, params={"k1": "3"}), TypeError, "k1"),
    (lambda: fb.flc_i(M, params={"ki": -3.0}), ValueError, "ki"),
    (lambda: fb.bndo(M, params={"l1": 0.0}), ValueError, "l1"),
    (lambda: fb.bndo(M, params={"l2": np.inf}), ValueError, "l2"),
    (lambda: fb.bndo(M, params={"l1": "5"}), TypeError, "l1"),
    (lambda: fb.bndo(M, params={"l3": 1.0}), ValueError, "l3"),
    (lambda: fb.bndo(M, innovation="x"), ValueError, "innovation"),
    (lambda: fb.plant("not a model"), TypeError, "model"),
    (lambda: fb.flc(M, dt=-0.1), ValueError, "dt"),
    (lambda: fb.flc(M, dt="fast"), TypeError, "dt"),
    (lambda: fb.flc(M, colour="red"), TypeError, "colour"),
    (lambda: fb.controller("pid"), ValueError, "kind"),
    (lambda: fb.closed_loop("pid"), ValueError, "kind"),
    (lambda: fb.closed_loop("flc", params={"ki": 3.0}), ValueError, "ki"),
    (lambda: fb.closed_loop("flc", params={"k1": -3.0}), ValueError, "k1"),
    (lambda: fb.closed_loop("flc", params=[("k1", 3.0)]), TypeError,
     "params"),
    (lambda: fb.Model(a=lambda x1, x2: 0.0, b=lambda x1, x2: 0.0),
     ValueError, "b"),
    (lambda: fb.Model(a=1.0, b=lambda x1, x2: 1.0), TypeError, "a"),
    (lambda: fb.Model(a=lambda x: x, b=lambda x1, x2: 1.0), TypeError, "a"),
    (lambda: fb.paper_time(-1.0), ValueError, "t_end"),
    (lambda: fb.paper_time(1.0, 0.3), ValueError, "t_end"),
    (lambda: fb.multisine([0.0], frequencies=[np.nan]), ValueError,
     "frequencies"),
    (lambda: fb.step([0.0], at=np.inf, size=1.0), ValueError, "at"),
    (lambda: fb.step([0.0], at=0.0, size="big"), TypeError, "size"),
    # the SLDO and its parts
    (lambda: fb.sldo(M, params={"l1": -5.0}), ValueError, "l1"),
    (lambda: fb.sldo(M, params={"eta": 0.0}), ValueError, "eta"),
    (lambda: fb.sldo(M, params={"l2": np.nan}), ValueError, "l2"),
    (lambda: fb.sldo(M, innovation="both"), ValueError, "innovation"),
    (lambda: fb.sldo(M, dt=-1.0), ValueError, "dt"),
    (lambda: fb.sldo(M, learner=fb.flc(M)), ValueError, "learner"),
    (lambda: fb.sldo(M, learner=fb.t2nfs(dt=0.001)), ValueError, "learner"),
    (lambda: fb.sldo(M, front="levant"), TypeError, "front"),
    (lambda: fb.differentiator(params={"wf": 0.0}), ValueError, "wf"),
    (lambda: fb.differentiator(params={"zeta": -0.7}), ValueError, "zeta"),
    (lambda: fb.conventional_law(params={"eta": -1.0}), ValueError, "eta"),
    (lambda: fb.conventional_law(params={"l1": 0.0}), ValueError, "l1"),
    (lambda: fb.t2nfs(params={"alpha": -0.03}), ValueError, "alpha"),
    (lambda: fb.t2nfs(params={"alpha": np.inf}), ValueError, "alpha"),
    (lambda: fb.t2nfs(n_mf=(3, 1.5)), TypeError, "n_mf"),
    (lambda: fb.t2nfs(n_mf=(3, True)), TypeError, "n_mf"),
    (lambda: fb.t2nfs(n_mf=(3, 0)), ValueError, "n_mf"),
    (lambda: fb.t2nfs(initial={"q0": -0.1}), ValueError, "q0"),
    (lambda: fb.t2nfs(initial={"q_0": 0.1}), ValueError, "initial"),
    (lambda: fb.t2nfs(guards={"N_min": 0.0}), ValueError, "N_min"),
    (lambda: fb.t2nfs(guards={"D_min": -1.0}), ValueError, "D_min"),
    (lambda: fb.t2nfs(guards={"sigma_bounds": (0.0, 1.0)}), ValueError,
     "sigma_bounds"),
    (lambda: fb.t2nfs(guards={"sigma_bounds": (1.0,)}), ValueError,
     "sigma_bounds"),
    (lambda: fb.t2nfs(guards={"n_min": 1.0}), ValueError, "guards"),
    (lambda: fb.t2nfs(initial={"sigma_lower": ([0.5] * 3, [1e-5] * 3)}),
     ValueError, "sigma_lower"),
    (lambda: fb.t2nfs(initial={"centres": ([0.0, np.nan, 1.0], [0.0] * 3)}),
     ValueError, "centres"),
    (lambda: fb.t2nfs(dt=-0.001), ValueError, "dt"),
    # designs and closed loops
    (lambda: fb.closed_loop("flc-sldo", params={"l1": -5.0}), ValueError,
     "l1"),
    (lambda: fb.closed_loop("flc-sldo", params={"sgn_delta": 0.0}),
     ValueError, "sgn_delta"),
    (lambda: fb.closed_loop("flc-bndo", params={"l1": 0.0}), ValueError,
     "l1"),
    (lambda: fb.closed_loop("flc-sldo", params={"alpha": 0.0}), ValueError,
     "alpha"),
    (lambda: fb.closed_loop("flc-sldo", params={"wf": -50.0}), ValueError,
     "wf"),
    (lambda: fb.controller("flc-sldo-hodo", params={"wo": -50.0}),
     ValueError, "wo"),
    (lambda: fb.controller("flc-hodo", params={"wo": -50.0}), ValueError,
     "wo"),
    (lambda: fb.controller("flc-sldo", params={"wo": 50.0}), ValueError,
     "wo"),
    (lambda: fb.controller("flc-sldo", learner=fb.t2nfs(n_mf=(3, 0))),
     ValueError, "n_mf"),
    (lambda: fb.controller("flc-bndo", learner=fb.t2nfs()), TypeError,
     "learner"),
    (lambda: fb.controller("flc", applied_u=1), TypeError, "applied_u"),
    (lambda: fb.closed_loop("flc-bndo", params={"eta": 10.0}), ValueError,
     "eta"),
    (lambda: fb.closed_loop("flc", "paper"), TypeError, "plant"),
    (lambda: fb.controller("flc", "paper"), TypeError, "model"),
    (lambda: fb.closed_loop(fb.flc(M)), TypeError, "controller"),
    (lambda: fb.closed_loop("flc", delay=-0.01), ValueError, "delay"),
    (lambda: fb.closed_loop("flc", sensor="adc"), TypeError, "sensor"),
    (lambda: fb.sample(fb.closed_loop("flc"), np.nan), ValueError, "dt"),
    (lambda: fb.sample(fb.closed_loop("flc"), 0.0), ValueError, "dt"),
    (lambda: fb.sample(fb.closed_loop("flc"), 0.001, rate=0.0), ValueError,
     "rate"),
    (lambda: fb.sample(fb.flc(M), 0.001, rate=100), TypeError, "rate"),
    pytest.param(lambda: fb.initial_state(fb.closed_loop("flc"), x1="one"),
                 TypeError, "x1"),
    pytest.param(lambda: fb.initial_state(fb.closed_loop("flc"), x2=np.inf),
                 ValueError, "x2"),
    pytest.param(lambda: fb.initial_state(fb.closed_loop("flc"), 1.0,
                                          x2=np.inf),
                 ValueError, "x2"),
    pytest.param(lambda: fb.initial_state(fb.closed_loop("flc"), "one", 1.0),
                 TypeError, "x1"),
    (lambda: fb.discretize(fb.plant(M), 0.0), ValueError, "dt"),
    (lambda: fb.discretize(fb.plant(M, dt=0.1), 0.1), ValueError, "sys"),
]


@pytest.mark.parametrize("call, error, name", CASES)
def test_bad_parameter_is_named(call, error, name):
    with pytest.raises(error, match=name):
        call()


#: The deprecated 0.1 spellings, checked alike (some before they warn).
OLD_CASES = [
    (lambda: fb.bndo(M, l=(0.0, 0.0)), ValueError, "l1: must be positive"),
    (lambda: fb.bndo(M, l=(5.0,)), ValueError, r"\['l1', 'l2'\], got"),
    (lambda: fb.bndo(M, l=(5.0, np.inf)), ValueError, "l2: must be finite"),
    (lambda: fb.flc(M, k1=-1.0), ValueError, "k1: must be positive"),
    (lambda: fb.t2nfs(q0=-0.1), ValueError, "q0"),
    (lambda: fb.closed_loop("flc-bndo", l1=0.0), ValueError, "l1"),
    (lambda: fb.closed_loop("flc", sampled=True), ValueError, "sampled"),
    (lambda: fb.closed_loop("flc", dt=np.nan), ValueError, "dt"),
    (lambda: fb.closed_loop("flc-bndo", l=(5.0, 0.0), l1=5.0), TypeError,
     "either l=.*or l1, l2"),
    (lambda: fb.closed_loop("flc-sldo", l=(5.0,)), ValueError,
     r"\bl\b|'l1', 'l2'"),
]


@pytest.mark.parametrize("call, error, name", OLD_CASES)
def test_bad_parameter_in_an_old_spelling_is_named(call, error, name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        with pytest.raises(error, match=name):
            call()


_TYPO = {"kk1": 4.0}
_FLC = fb.closed_loop("flc")
_T = np.linspace(0.0, 0.1, 11)
RUN_TIME = {
    "simulate": lambda p: fb.simulate(_FLC, _T, 0.0, [1, 1], params=p,
                                      compile=False),
    "simulate_batch": lambda p: fb.simulate_batch(
        _FLC, _T, [0.0, 0.0], [1, 1], [None, p], compile=False),
    "linearize": lambda p: fb.linearize(_FLC, params=p),
    "poles": lambda p: fb.poles(_FLC, params=p),
    "disturbance_tf": lambda p: fb.disturbance_tf(_FLC, params=p),
    "operating_point": lambda p: fb.operating_point(_FLC, params=p),
}


@pytest.mark.parametrize("name", RUN_TIME)
def test_run_time_parameter_typo_is_refused(name):
    """python-control passes an unknown key to every block, which ignores
    it; here it is an error naming it and the valid keys."""
    with pytest.raises(ValueError, match=r"\['kk1'\]; valid: \['k1', 'k2'\]"):
        RUN_TIME[name](_TYPO)
    RUN_TIME[name]({"k1": 4.0})                   # a known key runs


def test_run_time_parameters_of_nested_and_discrete_loops():
    """The valid keys are every block's, through interconnects and
    discretizations: FLC-SLDO's learner rate, a discrete loop's gains."""
    T = fb.paper_time(0.01, 0.001)
    sldo = fb.sample(fb.closed_loop("flc-sldo"), 0.001, per_block=True)
    x0 = fb.initial_state(sldo, 1.0, 1.0)
    fb.simulate(sldo, T, 0.0, x0, compile=False,
                params={"alpha": 0.1, "k1": 4.0})
    with pytest.raises(ValueError, match="'alpah'.*'alpha'"):
        fb.simulate(sldo, T, 0.0, x0, compile=False, params={"alpah": 0.1})
