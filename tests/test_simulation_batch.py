"""simulate_batch: equal to single runs, output selection, per-run
reductions to a table (checked against the same numbers computed from full
responses), streaming, inputs as a function of the run, executors."""

from concurrent.futures import ThreadPoolExecutor, ProcessPoolExecutor

import numpy as np
import pytest
import control as ct

import flc_blocks as fb
from flc_blocks.simulation import simulate, simulate_batch
from conftest import DT, T, D, inputs

def test_batch_equals_single_runs():
    loop = fb.sample(fb.closed_loop("flc-bndo", sensor=fb.measurement_noise(2)), DT)
    X0 = fb.initial_state(loop, 1.0, 1.0)
    Us = [inputs(loop, T, D, seed) for seed in range(3)]
    params = [{"k1": 3.0}, {"k1": 4.0}, {"l1": 7.0}]
    runs = simulate_batch(loop, T, Us, X0, params, keep_states=True)
    assert isinstance(runs, ct.TimeResponseList) and len(runs) == 3
    for r, U, p in zip(runs, Us, params):
        single = simulate(loop, T, U, X0, params=p, return_states=True)
        np.testing.assert_array_equal(r.outputs, single.outputs)
        np.testing.assert_array_equal(r.states, single.states)
        assert r.params == p
    # shared U, one X0 per run; states kept by default, as simulate keeps
    # them, and not with outputs= (a memory-lean batch) unless asked
    X0s = np.array([X0, 0.5 * X0])
    runs = simulate_batch(loop, T, [Us[0]], X0s)
    assert runs[1].states.shape == (loop.nstates, T.size)
    lean = simulate_batch(loop, T, [Us[0]], X0s, outputs=["x1"])
    assert lean[0].x is None and lean[0].output_labels == ["x1"]
    np.testing.assert_array_equal(lean[1].outputs["x1"], runs[1].outputs["x1"])
    kept = simulate_batch(loop, T, [Us[0]], X0s, outputs=["x1"],
                          keep_states=True)
    np.testing.assert_array_equal(kept[1].states, runs[1].states)
    np.testing.assert_array_equal(
        runs[1].outputs, simulate(loop, T, Us[0], 0.5 * X0).outputs)




def test_batch_with_an_executor():
    """Any concurrent.futures executor takes the chunks (a Dask Client
    works the same way); the Python fallback gives the same numbers."""
    loop = fb.sample(fb.closed_loop("flc", sensor=fb.measurement_noise(2)), DT)
    X0 = fb.initial_state(loop, 1.0, 1.0)
    Us = [inputs(loop, T, D, seed) for seed in range(5)]
    inline = simulate_batch(loop, T, Us, X0)
    with ThreadPoolExecutor(2) as pool:
        spread = simulate_batch(loop, T, Us, X0, executor=pool,
                                    chunks=3)
        python = simulate_batch(loop, T, Us, X0, executor=pool,
                                    compile=False)
    for a, b, c in zip(inline, spread, python):
        np.testing.assert_array_equal(a.outputs, b.outputs)
        np.testing.assert_allclose(a.outputs, c.outputs, rtol=0, atol=1e-12)




def noisy_input(i):
    """Run i's input: the scenario's d and seed i's noise (module-level, so
    a process pool can pickle it)."""
    rng = np.random.default_rng(i)
    return np.vstack([D, 0.01 * rng.standard_normal((2, T.size))])


SUMMARY = {"peak_x1": ("peak", "x1"),
           "rms_x1_late": ("rms", "x1", (4.0, 6.0)),
           "mse_dhat": ("mse", "dhat", "d"),
           "mse_dhat_step": ("mse", "dhat", "d", (2.0, 4.0)),
           "final_u": ("final", "u"),
           "mean_x2": ("mean", "x2")}


def expected_row(r, d):
    """The same summaries computed by hand from a full response."""
    t, y = r.time, r.outputs
    late, step = (t >= 4.0) & (t <= 6.0), (t >= 2.0) & (t <= 4.0)
    err = y["dhat"] - d
    return {"peak_x1": np.max(np.abs(y["x1"])),
            "rms_x1_late": np.sqrt(np.mean(y["x1"][late] ** 2)),
            "mse_dhat": np.mean(err ** 2),
            "mse_dhat_step": np.mean(err[step] ** 2),
            "final_u": y["u"][-1], "mean_x2": np.mean(y["x2"])}


def test_outputs_selection_and_reduction_table():
    loop = fb.sample(fb.closed_loop("flc-bndo", sensor=fb.measurement_noise(2)), DT)
    X0 = fb.initial_state(loop, 1.0, 1.0)
    n = 5
    full = simulate_batch(loop, T, noisy_input, X0, nruns=n)
    kept = simulate_batch(loop, T, noisy_input, X0, nruns=n,
                          outputs=["x1", "dhat"])
    for a, b in zip(full, kept):
        assert b.output_labels == ["x1", "dhat"]
        np.testing.assert_array_equal(b.outputs["x1"], a.outputs["x1"])
        np.testing.assert_array_equal(b.outputs["dhat"], a.outputs["dhat"])
    table = simulate_batch(loop, T, noisy_input, X0, nruns=n,
                           reduce=SUMMARY)
    assert table["run"].tolist() == list(range(n))
    assert table["success"].all()
    for i, r in enumerate(full):
        for key, value in expected_row(r, D).items():
            assert table[key][i] == pytest.approx(value, rel=1e-12,
                                                  abs=1e-15), key
    # a function of the response, returning a dict or a number
    table = simulate_batch(loop, T, noisy_input, X0, nruns=n, reduce=lambda
                           r: {"end": r.outputs["x1"][-1]})
    np.testing.assert_array_equal(
        table["end"], [r.outputs["x1"][-1] for r in full])
    table = simulate_batch(loop, T, noisy_input, X0, nruns=n,
                           reduce=lambda r: np.max(r.outputs["u"]))
    np.testing.assert_array_equal(
        table["value"], [np.max(r.outputs["u"]) for r in full])


def test_streaming_yields_every_run_once():
    loop = fb.sample(fb.closed_loop("flc", sensor=fb.measurement_noise(2)), DT)
    X0 = fb.initial_state(loop, 1.0, 1.0)
    ref = simulate_batch(loop, T, noisy_input, X0, nruns=6,
                         reduce={"p": ("peak", "x1")})
    seen = {}
    for i, row in simulate_batch(loop, T, noisy_input, X0, nruns=6,
                                 reduce={"p": ("peak", "x1")}, stream=True):
        assert i not in seen
        seen[i] = row["p"]
    assert sorted(seen) == list(range(6))
    assert [seen[i] for i in range(6)] == ref["p"].tolist()


def test_failed_runs_in_a_table():
    """ignore_errors: the diverging run is a row with success False and
    NaN values (its message names the state); the others are unaffected."""
    unstable = ct.ss(-1.0, 1.0, 1.0, 0.0, inputs="w", outputs="y",
                     states="z", name="sys1")
    T1 = fb.paper_time(2.0, DT)
    params_ok = simulate_batch(unstable, T1, [0.0], [[1.0], [2.0], [1e308]],
                               reduce={"end": ("final", "y")},
                               ignore_errors=True)
    assert params_ok["success"].tolist() == [True, True, False]
    np.testing.assert_allclose(params_ok["end"][:2],
                               np.array([1.0, 2.0]) * np.exp(-2.0),
                               rtol=1e-12)
    assert np.isnan(params_ok["end"][2])
    assert "'z'" in params_ok["message"][2] or "'y'" in \
        params_ok["message"][2]
    with pytest.raises(FloatingPointError, match="run 2"):
        simulate_batch(unstable, T1, [0.0], [[1.0], [2.0], [1e308]])


def test_bad_batch_arguments_are_named():
    loop = fb.sample(fb.closed_loop("flc"), DT)
    X0 = fb.initial_state(loop, 1.0, 1.0)
    with pytest.raises(ValueError, match="Us"):
        simulate_batch(loop, T, [], X0)
    with pytest.raises(ValueError, match="params: 2 runs"):
        simulate_batch(loop, T, [0.0] * 3, X0, [{}, {}])
    with pytest.raises(ValueError, match="chunks"):
        simulate_batch(loop, T, [0.0], X0, chunks=0)
    with pytest.raises(ValueError, match="nruns"):
        simulate_batch(loop, T, lambda i: 0.0, X0)
    with pytest.raises(ValueError, match="outputs: 'dhat'"):
        simulate_batch(loop, T, [0.0], X0, outputs=["dhat"])
    with pytest.raises(ValueError, match="unknown stat 'median'"):
        simulate_batch(loop, T, [0.0], X0, reduce={"m": ("median", "x1")})
    with pytest.raises(ValueError, match="'mse' needs a reference"):
        simulate_batch(loop, T, [0.0], X0, reduce={"m": ("mse", "x1")})
    with pytest.raises(ValueError, match="'q' is not a kept output"):
        simulate_batch(loop, T, [0.0], X0, reduce={"m": ("peak", "q")})


def test_process_pool_equals_in_process():
    """ProcessPoolExecutor(2): the loop, the input function and the
    summaries are pickled to the workers, which compile their program (or
    load it from the disk cache); the numbers are identical.  Needs
    picklable blocks (kernels whose make is a module-level function)."""
    loop = fb.sample(fb.closed_loop("flc-bndo", sensor=fb.measurement_noise(2)), DT)
    X0 = fb.initial_state(loop, 1.0, 1.0)
    inline = simulate_batch(loop, T, noisy_input, X0, nruns=4,
                            reduce=SUMMARY)
    runs = simulate_batch(loop, T, noisy_input, X0, nruns=4)
    with ProcessPoolExecutor(2) as pool:
        spread = simulate_batch(loop, T, noisy_input, X0, nruns=4,
                                reduce=SUMMARY, executor=pool)
        responses = simulate_batch(loop, T, noisy_input, X0, nruns=4,
                                   executor=pool)
    for key in SUMMARY:
        np.testing.assert_array_equal(spread[key], inline[key])
    for a, b in zip(runs, responses):
        np.testing.assert_array_equal(a.outputs, b.outputs)
