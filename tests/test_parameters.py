"""The parameter schema (flc_blocks.parameters): every block's parameters
declared there, with the defaults the blocks use, the rules enforced where
the values enter (factories, designs, loops, runs), and the docs' table made
from it."""

from pathlib import Path

import numpy as np
import pytest

import flc_blocks as fb
from flc_blocks import parameters as P
from flc_blocks.derivatives import hodo, higher_order_observer
from flc_blocks.learners import adaptive_integrator, consequent_learner, \
    sign_integrator

M = fb.paper_model()
M3 = fb.Model(a=lambda x1, x2, x3: -x3, b=lambda x1, x2, x3: 1.0, n=3,
              disturbances={"d1": 1, "d3": 3})

BLOCKS = [fb.plant(M), fb.bndo(M), fb.flc(M), fb.flc_i(M, anti_windup=True),
          fb.flc_bndo(M), fb.flc_sldo(M), fb.t2nfs(), fb.differentiator(),
          fb.conventional_law(), fb.levant_differentiator(), hodo(M),
          higher_order_observer(M), fb.smc_do(M), sign_integrator(),
          adaptive_integrator(), consequent_learner(), fb.actuator(1.0),
          fb.actuator(1.0, rate_max=2.0), fb.transport_delay(0.1),
          fb.sample_hold(1, n_delay=1, dt=True), fb.quantizer(0.1),
          fb.model_error(M)]
LOOPS = [fb.closed_loop(k) for k in fb.KINDS + fb.DESIGN_KINDS
         + fb.PEER_KINDS]
LOOPS3 = [fb.closed_loop(k, M3, name=f"{k}-3") for k in fb.KINDS]


@pytest.mark.parametrize("sys", BLOCKS + LOOPS + LOOPS3,
                         ids=lambda s: s.name)
def test_every_parameter_is_declared(sys):
    """Each name a block or loop carries resolves to a declaration, and a
    name with a default of its own carries that default (the paper's
    values, Section 4), but the gains of n = 3 (those of (s + 2)^3)."""
    for name, value in sys.params.items():
        p = P.lookup(name)
        assert p is not None, name
        if name in P.PARAMETERS and p.default is not None and not (
                sys in LOOPS3 and name in ("k1", "k2", "ki")):
            assert value == p.default, name


def test_order_3_gains_are_s_plus_2_cubed():
    """(s + 2)^3 = s^3 + 6 s^2 + 12 s + 8, by hand."""
    assert {k: LOOPS3[0].params[k] for k in ("k1", "k2", "k3")} == {
        "k1": 8.0, "k2": 12.0, "k3": 6.0}


def test_the_papers_values():
    """Section 4: k1 = 3, k2 = 5, ki = 3, l = [5, 0], eta = 10, alpha =
    0.03; (56)'s delta = 0.05."""
    assert P.defaults("k1", "k2", "ki", "l1", "l2", "eta", "alpha",
                      "sgn_delta") == {
        "k1": 3.0, "k2": 5.0, "ki": 3.0, "l1": 5.0, "l2": 0.0, "eta": 10.0,
        "alpha": 0.03, "sgn_delta": 0.05}


@pytest.mark.parametrize("name, value, error", [
    ("k1", -1.0, ValueError), ("k3", 0.0, ValueError),
    ("l1", 0.0, ValueError), ("l3_3", -1.0, ValueError),
    ("eta_2", -2.0, ValueError), ("eps_b", -1.0, ValueError),
    ("n_hold", 1.5, ValueError), ("alpha", np.nan, ValueError),
    ("alpha", "0.1", TypeError), ("alpha", True, TypeError)])
def test_rules_name_the_parameter(name, value, error):
    with pytest.raises(error, match=f"^{name}: "):
        P.check(name, value)


@pytest.mark.parametrize("name, value", [
    ("l2", -3.0), ("l3_1", -1.0), ("eps_a", -5.0), ("b1", -2.0),
    ("my_own", -1.0)])
def test_any_real_where_the_rule_says_so(name, value):
    assert P.check(name, value) == value


@pytest.mark.parametrize("where", ["factory", "design", "loop", "run"])
def test_a_rule_holds_wherever_the_value_enters(where):
    """eta <= 0 is refused by the factory, the design, the loop and the
    run alike, with the parameter's name."""
    with pytest.raises(ValueError, match="eta: must be positive"):
        if where == "factory":
            fb.sldo(M, params={"eta": -1.0})
        elif where == "design":
            fb.controller("flc-sldo", params={"eta": -1.0})
        elif where == "loop":
            fb.closed_loop("flc-sldo", params={"eta": -1.0})
        else:
            loop = fb.sample(fb.closed_loop("flc-sldo"), 0.01)
            fb.simulate(loop, np.arange(0, 0.05, 0.01), 0.0,
                        fb.initial_state(loop, 1.0, 1.0),
                        params={"eta": -1.0}, compile=False)


def test_unknown_names_are_value_errors():
    for build in (lambda: fb.flc(M, params={"k9": 1.0}),
                  lambda: fb.sldo(M, params={"wo": 1.0}),
                  lambda: fb.controller("flc-bndo", params={"wf": 1.0}),
                  lambda: fb.closed_loop("flc", params={"l1": 1.0})):
        with pytest.raises(ValueError, match="params: .*no parameter"):
            build()


def test_unknown_keywords_are_type_errors():
    with pytest.raises(TypeError, match="flc: unexpected keyword"):
        fb.flc(M, gian=2.0)
    with pytest.raises(TypeError, match="closed_loop: unexpected keyword"):
        fb.closed_loop("flc", actuater=2.0)


def test_the_docs_table_is_the_schema():
    page = (Path(__file__).parent.parent / "docs" / "parameters.md")
    assert page.read_text().endswith(P.table())
