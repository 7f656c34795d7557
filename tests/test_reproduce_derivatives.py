"""The derivative study (`flc_blocks.reproduce.derivatives`) on a short
horizon."""

import numpy as np
import pytest

import flc_blocks as fb
from flc_blocks.reproduce import Study, derivatives as ds, scenario
from flc_blocks.reproduce.runner import run_cases
from flc_blocks.reproduce.simulation import interval, normal, sigma
from flc_blocks.simulate import simulate

GRID = {"filter": ("wf", (20.0, 50.0)), "hodo": ("wo", (20.0,)),
        "levant": ("L", (30.0,))}


@pytest.fixture(scope="module")
def study():
    return Study.quick()                # 3 s, 2 seeds a cell


@pytest.fixture(scope="module")
def rows(study):
    return ds.rows(study, run_cases(study, ds.cases(study, GRID)))


def test_filter_loop_is_closed_loops(study):
    """sldo_loop('filter', wf) is FLC-SLDO with the filter at wf, built
    with the toolbox's verbs: the same states and, noise-free over the
    quick horizon, the same outputs."""
    T, d = scenario(study)
    a = fb.closed_loop(fb.controller("flc-sldo", params={"wf": 20.0}),
                       sensor=fb.measurement_noise(2))
    b = ds.sldo_loop("filter", 20.0, noise=True)
    assert a.state_labels == b.state_labels
    U = [d, 0.0, 0.0]
    ra = simulate(a, T, U, fb.initial_state(a, 1.0, 1.0))
    rb = simulate(b, T, U, fb.initial_state(b, 1.0, 1.0))
    np.testing.assert_array_equal(ra.outputs, rb.outputs)


def test_rows_are_the_monte_carlo_of_reproduce(rows, study):
    """The filter's 20 dB cell equals direct simulations of
    closed_loop('flc-sldo') with the noise of the convention (seed i's
    standard normals, sigma from the loop's own noise-free powers), to
    rounding; its paired improvement is the interval of the per-seed
    differences of the type-1 and type-2 loops."""
    T, d = scenario(study)
    res = {}
    for type2 in (True, False):
        loop = fb.closed_loop(
            fb.controller("flc-sldo", learner=fb.t2nfs(type2=type2),
                          params={"wf": 50.0}),
            sensor=fb.measurement_noise(2))
        x0 = fb.initial_state(loop, 1.0, 1.0)
        y = simulate(loop, T, [d, 0 * d, 0 * d], x0,
                     input_hold="zoh").outputs
        s1, s2 = sigma((np.mean(y["x1"] ** 2), np.mean(y["x2"] ** 2)), 20.0)
        res[type2] = []
        for i in range(study.study_seeds):
            z = normal(study, i, T.size)
            yi = simulate(loop, T, [d, s1 * z[0], s2 * z[1]], x0,
                          input_hold="zoh").outputs
            res[type2].append(np.mean((yi["dhat"] - d) ** 2))
        if type2:
            floor = np.mean((y["dhat"] - d) ** 2)
    row = next(r for r in rows if r["kind"] == "filter" and r["value"] == 50)
    assert row["mse_floor"] == pytest.approx(floor, rel=1e-12)
    assert row["mse_20_type2"] == pytest.approx(np.mean(res[True]),
                                                rel=1e-12)
    diff, lo, hi = interval([a - b for a, b in zip(res[False], res[True])])
    base = np.mean(res[False])
    assert row["improvement_20"] == pytest.approx(100 * diff / base,
                                                  rel=1e-9)
    assert row["improvement_20_ci_low"] == pytest.approx(100 * lo / base,
                                                         rel=1e-9)


def test_rows_complete(rows, study):
    assert [(r["kind"], r["value"]) for r in rows] == [
        ("filter", 20.0), ("filter", 50.0), ("hodo", 20.0), ("levant", 30.0)]
    for r in rows:
        assert r["diverged_total"] == 0
        for s in (20, 40):
            for tag in ("type1", "type2"):
                lo, mid, hi = (r[f"mse_{s}_{tag}{x}"]
                               for x in ("_ci_low", "", "_ci_high"))
                assert lo <= mid <= hi
        # the filter's own points lie on its curve
        if r["kind"] == "filter":
            assert r["gain_20"] == pytest.approx(1.0, rel=1e-9)
            assert r["counts"] is False


def test_hodo_beats_the_curve_on_the_quick_horizon(rows):
    """Even on 3 s the observer's 20 dB MSE is more than 3x below the
    filter's at its floor (measured 73x)."""
    r = next(r for r in rows if r["kind"] == "hodo")
    assert r["gain_20"] > 3.0


def test_loglog_interpolation_is_exact_on_a_power_law():
    xs = [1e-5, 1e-4, 1e-3]
    ys = [3.0 * x ** -2.5 for x in xs]
    for x in (2e-5, 5e-4, 3e-3, 5e-6):
        assert ds._loglog(x, xs, ys) == pytest.approx(3.0 * x ** -2.5,
                                                      rel=1e-12)


def test_choose_default():
    """Lowest 20 dB MSE among the rows that count with the step peak within
    1.2x; the filter if none."""
    rows = [{"kind": "filter", "value": 50.0, "counts": False,
             "mse_20_type2": 20.0, "step_ratio": 1.0},
            {"kind": "hodo", "value": 20.0, "counts": True,
             "mse_20_type2": 0.003, "step_ratio": 1.8},
            {"kind": "hodo", "value": 50.0, "counts": True,
             "mse_20_type2": 0.04, "step_ratio": 1.0},
            {"kind": "hodo", "value": 70.0, "counts": True,
             "mse_20_type2": 0.05, "step_ratio": 1.0},
            {"kind": "levant", "value": 3.0, "counts": False,
             "mse_20_type2": 0.001, "step_ratio": 1.0}]
    assert ds.choose_default(rows)[:2] == ("hodo", 50.0)
    assert ds.choose_default(rows[:2] + rows[4:])[:2] == ("filter", 50.0)


def test_markdown_and_figure(rows, study, tmp_path):
    md = ds.derivative_markdown(rows)
    assert md.count("\n") == len(rows) + 1 and "| hodo | wo = 20 |" in md
    assert md in ds.markdown(rows, study)
    (name, fig), = ds.figure(rows, study).items()
    from flc_blocks.reproduce.figures import legend_overlaps
    assert legend_overlaps(fig) == []
    path = tmp_path / name
    fig.savefig(path, dpi=110)
    assert path.stat().st_size > 1000


def test_claims_follow_the_rows(rows):
    """'Beats the filter' holds exactly when a row counts; Table 1's search
    over realizations is a table (no verdict) naming those within a factor
    2 of the paper's MSE."""
    beat = ds.beats_the_filter(rows)
    assert (beat["holds"] == "yes") == any(r.get("counts") for r in rows)
    assert beat["source"] == "project"
    table = ds.table1_by_realization(rows)
    assert [r["snr_db"] for r in table] == [20.0, 40.0]
    assert not any("holds" in r for r in table)
    paper = {20: 0.5542, 40: 0.0129}
    for r, s in zip(table, (20, 40)):
        inside = [x for x in rows
                  if 0.5 < x[f"mse_{s}_type2"] / paper[s] < 2]
        assert (r["within_2x_of_the_paper"] == "none") == (not inside)


def test_bad_kind():
    with pytest.raises(ValueError, match="kind"):
        ds.sldo_loop("spline", 1.0)
    with pytest.raises(ValueError, match="sampled"):
        ds.sldo_loop("hodo", 10.0, sampled=True)
