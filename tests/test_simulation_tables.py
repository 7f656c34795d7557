"""The table interpreter against the fused program, and the tiers.

A table program runs the same operations in the same order as the
generated source, so the two must agree bit for bit (no tolerance):
``np.testing.assert_array_equal`` on outputs and states.
"""

import numpy as np
import pytest
import control as ct

import flc_blocks as fb
from flc_blocks.simulation import simulate, program_info
from flc_blocks.simulation import cache, programs, tables
from conftest import DT, T, D

numba = pytest.importorskip("numba")


def lag_loop():
    """Plant + FLC with a first-order StateSpace lag on u (an affine leaf
    with a state) and a static gain (wiring only)."""
    model = fb.paper_model()
    lag = ct.ss(-20.0, 20.0, 1.0, 0.0, inputs="u", outputs="ua",
                states="v", name="lag")
    gain = ct.ss([], [], [], 0.9, inputs="ua", outputs="ug", name="gain")
    return ct.interconnect(
        [fb.plant(model), fb.flc(model, name="ctrl"), lag, gain],
        connections=[["lag.u", "ctrl.u"], ["gain.ua", "lag.ua"],
                     ["plant.u", "gain.ug"], ["ctrl.x1", "plant.x1"],
                     ["ctrl.x2", "plant.x2"]],
        inplist=["plant.d"], inputs="d", outlist=["plant.x1", "gain.ug"],
        outputs=["x1", "u"], name="lagged")


def discrete_loop():
    """Two discrete StateSpace blocks in feedback (a map, no kernel)."""
    G = ct.ss([[0.9, 0.1], [-0.2, 0.95]], [[0.0], [0.1]], [[1.0, 0.0]],
              0.0, inputs="u", outputs="y", name="G", dt=DT)
    K = ct.ss(0.5, 1.0, -0.3, -0.2, inputs="e", outputs="u", name="K",
              dt=DT)
    return ct.interconnect(
        [G, K], connections=[["K.e", "-G.y"], ["G.u", "K.u"]],
        inplist=["K.e"], inputs="r", outlist=["G.y", "K.u"],
        outputs=["y", "u"], name="discrete", dt=DT)


def cases():
    """(system, inputs, options): every mode of the run loop."""
    noisy = fb.closed_loop("flc-i", sensor=fb.measurement_noise(2))
    U = np.vstack([D, 0.01 * np.sin(40 * T), 0.02 * np.cos(30 * T)])
    static = ct.interconnect(
        [fb.flc(fb.paper_model(), name="ctrl")], inplist=["ctrl.x1",
                                                          "ctrl.x2"],
        inputs=["x1", "x2"], outlist=["ctrl.u"], outputs=["u"],
        name="static")
    return [
        ("ode", fb.closed_loop("flc-bndo"), D, {}),
        ("ode-substeps-zoh", fb.closed_loop("flc-bndo"), D,
         {"substeps": 2, "input_hold": "zoh"}),
        ("ode-noise", noisy, U, {}),
        ("rk4-sldo", fb.sample(fb.closed_loop("flc-sldo"), DT), D, {}),
        ("rk4-sldo-filter", fb.sample(fb.closed_loop(fb.controller(
            "flc-sldo", front=fb.differentiator())), DT), D, {}),
        ("ode-affine", lag_loop(), D, {}),
        ("map-affine", discrete_loop(), D, {}),
        ("static", static, np.vstack([np.sin(T), np.cos(T)]), {}),
    ]


@pytest.mark.parametrize("name, sys, U, options", cases(),
                         ids=[c[0] for c in cases()])
def test_tables_equal_the_fused_program_bit_for_bit(name, sys, U, options):
    X0 = [1.0, 1.0, 0.0] if name == "ode-affine" else [0.3, -0.2, 0.1] \
        if name == "map-affine" else fb.initial_state(sys, 1.0, 1.0) if sys.nstates \
        else 0.0
    assert programs.program(sys, True).program.table is not None
    runs = {tier: simulate(sys, T, U, X0, return_states=True,
                           compile=tier, **options)
            for tier in ("tables", "fused")}
    assert program_info(sys, compile="tables")["tier"] == "tables"
    assert program_info(sys, compile="fused")["tier"] == "fused"
    np.testing.assert_array_equal(runs["tables"].outputs,
                                  runs["fused"].outputs)
    if sys.nstates:
        np.testing.assert_array_equal(runs["tables"].states,
                                      runs["fused"].states)


def test_nested_discretization_and_foreign_leaves_run_fused():
    sampled = fb.sample(fb.closed_loop("flc"), DT, per_block=True)
    assert programs.program(sampled, True).program.table is None
    assert program_info(sampled, compile="tables")["tier"] == "fused"


def test_kernel_fault_raises_from_tables():
    """The FLC law raises where b(x) vanishes (at x1 = 0.5), through the
    interpreter's call of the kernel."""
    model = fb.Model(a=lambda x1, x2: -x1, b=lambda x1, x2: x1 - 0.5)
    loop = fb.sample(fb.closed_loop("flc", model), DT)
    with pytest.raises(FloatingPointError, match=r"t = 0 s.*b\(x\) vanishes"):
        simulate(loop, T, 0.0, [0.5, 0.0], compile="tables")
    unstable = ct.ss(800.0, 1.0, 1.0, 0.0, inputs="w", outputs="y",
                     states="blowup", name="unstable")
    with pytest.raises(FloatingPointError, match=r"'blowup'.*t = "):
        simulate(unstable, fb.paper_time(2.0, DT), 0.0, 1.0,
                 compile="tables")


def _new_process(monkeypatch, loop, interpreter=False):
    """What a new process knows: no program in memory, none compiled, the
    interpreter compiled or not (its disk marker decides)."""
    monkeypatch.setattr(programs, "PROGRAMS", {})
    monkeypatch.setattr(programs, "COMPILED", [0])
    monkeypatch.setattr(cache, "_INTERPRETER",
                        cache._INTERPRETER if interpreter else [])
    programs.forget(loop)


def test_the_tier_rule(tmp_path, monkeypatch):
    """docs/simulation.md, 'Tiers': on an empty cache a process's first new
    structure is compiled fused at once, its second runs from tables (the
    interpreter compiled); with the interpreter on disk the first starts
    from tables too; a structure is promoted after PROMOTE_AFTER seconds
    of table runs in the process (the run after the one that crosses it),
    and then runs fused in this process and, from the disk cache, in the
    next."""
    monkeypatch.setenv("FLC_BLOCKS_CACHE", str(tmp_path))
    loop = fb.sample(fb.closed_loop("flc-bndo"), DT)
    X0 = fb.initial_state(loop, 1.0, 1.0)
    _new_process(monkeypatch, loop)
    assert not cache.interpreter_ready()
    assert program_info(loop)["tier"] == "fused"
    assert programs.COMPILED == [1]
    other = fb.sample(fb.closed_loop("flc-i"), DT)                # not on disk
    assert program_info(other)["tier"] == "tables"
    assert list(tmp_path.glob("tables_*.ready"))
    _new_process(monkeypatch, other)
    assert cache.interpreter_ready()        # from its disk marker
    assert program_info(other)["tier"] == "tables"
    monkeypatch.setattr(programs, "PROMOTE_AFTER", 0.0)
    first = simulate(other, T, D, X0)
    assert program_info(other)["tier"] == "fused"   # after 0 s of tables
    np.testing.assert_array_equal(simulate(other, T, D, X0).outputs,
                                  first.outputs)
    _new_process(monkeypatch, other, interpreter=True)
    info = program_info(other)
    assert (info["tier"], info["origin"]) == ("fused", "disk cache")


def test_tables_cover_the_schedule():
    """Every input row, leaf output and update of the schedule is one
    operation; the sums' coefficients are the wiring's non-zeros."""
    from flc_blocks.simulation.codegen import generate
    from flc_blocks.simulation.flatten import schedule
    loop = fb.sample(fb.closed_loop("flc-sldo"), DT)
    _, _, flat, _ = generate(loop)
    plan, _ = schedule(flat)
    tab = tables.tables(flat, plan)
    assert len(tab.signals) == len(plan.signals)
    assert len(tab.outputs) == flat.Gout.shape[0]
    assert len(tab.updates) == len(plan.updates)
    nonzero = sum(np.count_nonzero(op[2]) for op in plan.signals
                  if op[0] == "in") + np.count_nonzero(flat.Gout)
    assert tab.idx.size == tab.val.size == nonzero


def test_bad_compile_argument_is_named():
    loop = fb.sample(fb.closed_loop("flc"), DT)
    with pytest.raises(TypeError, match="compile: expected True, False, "
                                        "None, 'tables' or 'fused'"):
        simulate(loop, T, 0.0, [1, 1], compile="fast")
