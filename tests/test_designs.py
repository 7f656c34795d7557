"""Which design each kind of `flc_blocks.closed_loop` builds: the paper's
FLC-SLDO by default, and the higher-order observer's designs beyond the
paper (`flc_blocks.DESIGN_KINDS`), each against an independent answer.
"""

import numpy as np
import pytest

import flc_blocks as fb

K1, K2, WO = 3.0, 5.0, 50.0


def test_the_papers_four_kinds_stay_the_papers():
    assert fb.KINDS == ("flc", "flc-i", "flc-bndo", "flc-sldo")
    assert fb.DESIGN_KINDS == ("flc-sldo-hodo", "flc-hodo")
    assert not set(fb.DESIGN_KINDS) & set(fb.KINDS + fb.PEER_KINDS)


def test_default_flc_sldo_is_the_papers_bndo_and_filter():
    """closed_loop("flc-sldo") holds the BNDO (7) (its state p) and the
    filter of its estimate, and outputs the BNDO's estimate as dhat_bn; its
    x1 equals that of the design given the filter as its front,
    controller("flc-sldo", front=differentiator()), bit for bit on the
    paper's scenario (both simulated by fb.simulate, RK4 at 1 ms)."""
    loop = fb.closed_loop("flc-sldo")
    assert {"obs_bndo_p", "obs_diff_z", "obs_diff_zdot"} <= \
        set(loop.state_labels)
    assert "dhat_bn" in loop.output_labels
    assert not any(s.startswith("obs_front") for s in loop.state_labels)
    T = fb.paper_time(60.0, 1e-3)
    d = fb.paper_disturbance(T)
    given = fb.closed_loop(fb.controller("flc-sldo",
                                         front=fb.differentiator()))
    runs = [fb.simulate(lp, T, d, fb.initial_state(lp, 1.0, 1.0))
            for lp in (loop, given)]
    assert np.array_equal(runs[0].outputs["x1"], runs[1].outputs["x1"])


def test_flc_sldo_hodo_has_no_bndo():
    """The SLDO on the higher-order observer: the observer's states in
    place of the BNDO's and the filter's, and its estimate of d named
    dhat0, not dhat_bn; the same as the design "flc-sldo" given the
    observer as its front, controller("flc-sldo", front=hodo(model)), but
    for its name."""
    loop = fb.closed_loop("flc-sldo-hodo")
    assert loop.name == "flc-sldo-hodo"
    assert not any("bndo" in s or "diff" in s for s in loop.state_labels)
    assert {"obs_front_z0", "obs_front_z1", "obs_front_z2"} <= \
        set(loop.state_labels)
    assert "dhat0" in loop.output_labels
    assert "dhat_bn" not in loop.output_labels
    same = fb.closed_loop(fb.controller("flc-sldo",
                                        front=fb.hodo(fb.paper_model())))
    assert same.state_labels == loop.state_labels
    x = np.linspace(-0.2, 0.3, loop.nstates)
    np.testing.assert_array_equal(loop.dynamics(0, x, [0.1]),
                                  same.dynamics(0, x, [0.1]))


def hodo_x1_over_d(s, k1=K1, k2=K2, wo=WO):
    """FLC-HODO's d -> x1, derived by hand: (53) with dhat = H0 d,
    dhat_rate = H1 d gives (s^2 + k2 s + k1) x1 = k2 (1 - H0) d + (s - H1) d;
    with Ph = s^3 + a0 s^2 + a1 s + a2, 1 - H0 = s^3 / Ph and s - H1 =
    s^3 (s + a0) / Ph, so x1/d = s^3 (s + a0 + k2) / (Ph (s^2 + k2 s + k1))."""
    a0, a1, a2 = 3 * wo, 3 * wo * wo, wo ** 3
    Ph = s ** 3 + a0 * s * s + a1 * s + a2
    return s ** 3 * (s + a0 + k2) / (Ph * (s * s + k2 * s + k1))


def test_flc_hodo_is_the_observer_in_the_law():
    """FLC-HODO: no SLDO, no learner; its d -> x1 equals the derived
    `hodo_x1_over_d` at 0.1-100 rad/s to 1e-6 relative or 1e-10 absolute
    (1e-8 of the peak gain 0.013; at 0.1 rad/s, where |x1/d| = 4e-7, the
    linearization's rounding in the numerator's s^0-s^2 coefficients, about
    1e-6 beside a2 = 1.25e5, is 5e-12 of it); order 5: the loop's 2 and the
    observer's 3.  Its poles are the FLC's and the observer's (s + wo)^3
    (characteristic polynomial's coefficients to 1e-6 relative)."""
    loop = fb.closed_loop("flc-hodo")
    assert loop.output_labels == ["x1", "x2", "u", "dhat", "dhat_rate"]
    assert not any("t2nfs" in s or "int" in s for s in loop.state_labels)
    G = fb.disturbance_tf(loop)
    assert len(G.poles()) == 5
    for w in (0.1, 0.5, 1.5, 10.0, 100.0):
        s = 1j * w
        assert complex(G(s)) == pytest.approx(hodo_x1_over_d(s), rel=1e-6,
                                              abs=1e-10)
    want = np.polymul([1.0, K2, K1], np.poly(-WO * np.ones(3)))
    np.testing.assert_allclose(np.poly(fb.poles(loop)).real, want,
                               rtol=1e-6)


def test_flc_hodo_takes_its_parameters():
    """The observers' bandwidth wo sets their rows when the design is
    built (a2 = wo^3); eta (the SLDO's) and a learner are not this
    design's."""
    loop = fb.closed_loop(fb.controller("flc-hodo", params={"wo": 20.0,
                                                            "k1": 4.0}))
    assert loop.params["a2"] == 8000.0 and loop.params["k1"] == 4.0
    assert "wo" not in loop.params
    with pytest.raises(ValueError, match="eta"):
        fb.closed_loop("flc-hodo", params={"eta": 5.0})
    with pytest.raises(TypeError, match="learner"):
        fb.controller("flc-hodo", learner=fb.sign_integrator())


#: The layers below `loops`: the blocks and what they are built on.
BLOCK_MODULES = ("model", "plant", "realization", "bndo", "controllers",
                 "smc", "t2nfs", "learners", "sldo", "derivatives")


@pytest.mark.parametrize("name", BLOCK_MODULES)
def test_no_block_module_imports_loops(name):
    """Layers: loops -> observers/controllers/learners -> realization ->
    model; the verbs that build designs and loops are `flc_blocks.loops`'s
    (and `learner_loop`, kept for 0.1's code)."""
    import ast
    import importlib
    module = importlib.import_module(f"flc_blocks.{name}")
    with open(module.__file__, encoding="utf-8") as f:
        tree = ast.parse(f.read())
    imported = {n.module for n in ast.walk(tree)
                if isinstance(n, ast.ImportFrom) and n.module} | \
        {a.name for n in ast.walk(tree) if isinstance(n, ast.Import)
         for a in n.names}
    assert not {m for m in imported if m.split(".")[-1] == "loops"}
    for verb in (fb.controller, fb.closed_loop, fb.sample, fb.learner_loop):
        assert verb.__module__ == "flc_blocks.loops"
