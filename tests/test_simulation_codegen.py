"""The flattened diagram and its generated program: evaluation order,
algebraic loops, the learner's fused pass."""

import numpy as np
import pytest
import control as ct

import flc_blocks as fb
from flc_blocks.realization import no_jit
from flc_blocks.simulation import simulate, program_info
from conftest import DT, T, gain

def test_algebraic_loop_is_an_error():
    plant = fb.plant(fb.paper_model())
    loop = ct.interconnect(
        [plant, gain(2.0, "a", "b", "g1"), gain(0.5, "b", "a", "g2")],
        connections=[["g1.a", "g2.a"], ["g2.b", "g1.b"], ["plant.u", "g1.b"]],
        inplist=["plant.d"], inputs="d", outlist=["plant.x1"], outputs="y",
        name="alg", check_unused=False)
    with pytest.raises(ValueError, match=r"algebraic loop in 'alg'.*g1"):
        simulate(loop, T, 0.0, 0.0)




@pytest.mark.parametrize("options", [
    {}, {"type2": False}, {"learn_q": False}, {"n_mf": (2, 4)}])
def test_learner_both_equals_output_and_update(options):
    """The learner's fast path `both` gives exactly `output` and `update`,
    every entry written even into buffers holding stale values."""
    learner = fb.t2nfs(**options)
    update, output, both = learner.kernel.functions(no_jit)
    p = np.array(list(learner.kernel.params.values()))
    rng = np.random.default_rng(3)
    x0 = fb.initial_state(learner, 0.0, 0.0)
    for x in (x0, x0 + 0.05 * rng.standard_normal(x0.size)):
        for u in ([0.1, -0.2, 0.3], [0.0, 0.0, -1.0], [0.8, 0.9, 0.0]):
            u = np.array(u)
            y, dx = np.full(4, np.nan), np.full(x.size, np.nan)
            both(0.0, x, u, p, y, dx)
            y1, dx1 = np.full(4, np.nan), np.full(x.size, np.nan)
            output(0.0, x, u, p, y1)
            update(0.0, x, u, p, dx1)
            np.testing.assert_array_equal(y, y1)
            np.testing.assert_array_equal(dx, dx1)




def test_fused_pass_calls_both_only_with_known_inputs():
    """The learner (inputs all before it) is evaluated by `both`, once per
    pass, and has no separate update; a kernel without `both` keeps
    output and update."""
    source = program_info(fb.sample(fb.closed_loop("flc-sldo"), DT),
                              compile=False)["source"]
    calls = [line for line in source.splitlines() if "_both(" in line]
    assert len(calls) == 1
    name = calls[0].split("(")[0].strip()[:-len("_both")]
    assert name + "_upd(" not in source and name + "_out(" not in source
    assert "_upd(" in source and "_out(" in source

