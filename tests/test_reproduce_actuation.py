"""The actuation study (flc_blocks.reproduce.actuation): its verdicts on
signals of known shape, and a reduced study against direct simulations."""

import numpy as np
import pytest

import flc_blocks as fb
from flc_blocks.reproduce import Study
from flc_blocks.reproduce import actuation as A
from flc_blocks.reproduce.runner import run_part
from flc_blocks.reproduce.simulation import scenario

PLANTS = A.PLANTS                   # before the reduced study patches it


def test_verdict_finds_sustained_oscillations_only():
    t = np.linspace(0, 5, 5001)
    assert A.verdict(0.01 * np.sin(6 * t)) == pytest.approx(0.02, rel=1e-3)
    assert A.verdict(np.exp(-t)) == 0.0                       # no crossing
    assert A.verdict(np.exp(-3 * t) * np.sin(20 * t)) == 0.0  # decaying
    assert A.verdict(1e-4 * np.sin(6 * t)) == 0.0             # below LC_TOL


@pytest.mark.parametrize("kind", A.kinds())
def test_no_observer_of_the_designs_uses_u(kind):
    """With the paper's l2 = 0 (and the observer's b_i = 0) the observers
    estimate the mismatched d from x1' = x2 + d alone: fed the command or
    the limited u, the loop is the same, bit for bit, while the limit acts
    (so the study runs applied_u=True only, and FLC-I both ways)."""
    T = fb.paper_time(3.0, 0.001)
    d = 0.5 * (T >= 1.0)
    x1 = []
    for applied in (True, False):
        loop = fb.closed_loop(fb.controller(kind, applied_u=applied),
                              actuator=4.0)
        r = fb.simulate(loop, T, d, fb.initial_state(loop, 1.0, 1.0),
                        input_hold="zoh")
        x1.append(r.outputs["x1"])
        assert np.any(np.abs(r.outputs["u"]) > 4.0)
    assert np.array_equal(*x1)


def test_thresholds_pick_the_last_stable_value():
    rows = [{"design": "x", "sweep": "limit", "value": u, "applied_u": True,
             "verdict": v, "late_max_x1": 0.1, "peak_u_free": 9.0}
            for u, v in ((10.0, "stable"), (5.0, "stable"),
                         (2.0, "limit cycle"), (1.0, "diverged"))]
    got = A.thresholds(rows)[0]
    assert (got["min_stable_u_max"], got["below"]) == (5.0, "limit cycle")
    assert got["peak_u_free"] == 9.0


@pytest.fixture(scope="module")
def reduced():
    """FLC-BNDO through every sweep, two values each, on the quick
    horizon."""
    patch = pytest.MonkeyPatch()
    for name, value in (("DESIGNS", ("flc-bndo",)), ("WINDUP", ()),
                        ("LIMITS", (2.5, 5.0)),
                        ("RATES", (1000, 100)), ("DELAYS", (1, 20)),
                        ("RESOLUTIONS", (1e-3, 5e-2)),
                        ("MODEL_ERRORS", (0.0, 0.5))):
        patch.setattr(A, name, value)
    patch.setattr(A, "PLANTS", ())
    study = Study.quick()
    rows = run_part(A.PART, study)
    yield study, rows
    patch.undo()


def test_reduced_study_against_direct_runs(reduced):
    """The unlimited row is the ideal loop's run, the 5.0 limit row the loop
    with |u| <= 5 simulated directly (its time at the limit the share of
    samples where |u| > 5), the 100 Hz row the sampled loop built for it."""
    study, rows = reduced
    assert len(rows) == 1 + 2 + 4 + 2 + 2 + 2
    T, d = scenario(study)
    late = (T >= study.late[0])

    def direct(loop, **kw):
        return fb.simulate(loop, T, d, fb.initial_state(loop, 1.0, 1.0),
                           **({"input_hold": "zoh"} | kw)).outputs

    ideal = direct(fb.closed_loop("flc-bndo"))
    free = rows[0]
    assert free["value"] == np.inf and free["at_limit_pct"] == 0
    assert free["late_max_x1"] == np.max(np.abs(ideal["x1"][late]))
    assert free["peak_ua"] == np.max(np.abs(ideal["u"]))
    five = next(r for r in rows if r["sweep"] == "limit" and
                r["value"] == 5.0 and r["applied_u"])
    out = direct(fb.closed_loop(fb.controller("flc-bndo", applied_u=True),
                                actuator=5.0))
    assert five["late_max_x1"] == np.max(np.abs(out["x1"][late]))
    assert five["at_limit_pct"] == pytest.approx(
        100 * np.mean(np.abs(out["u"]) > 5.0))
    assert 0 < five["at_limit_pct"] < 100 and five["peak_ua"] == 5.0
    slow = next(r for r in rows if r["sweep"] == "rate" and r["value"] == 100)
    loop = fb.sample(fb.closed_loop(fb.controller("flc-bndo", applied_u=True),
                                    delay=0.01), 0.001, rate=100)
    out = fb.simulate(loop, T, d, fb.initial_state(loop, 1.0, 1.0)).outputs
    assert slow["late_max_x1"] == np.max(np.abs(out["x1"][late]))
    assert {r["verdict"] for r in rows} <= {"stable", "limit cycle",
                                            "diverged"}


def test_reduced_study_writes_its_tables_and_figure(reduced):
    study, rows = reduced
    text = A.markdown(rows, study)
    for head in ("## Where each design stops being stable",
                 "## Actuator limit", "## Model error"):
        assert head in text
    assert "Best stable design" in A.summary(rows, study)
    fig = A.figure(rows, study)["fig_actuation.png"]
    from flc_blocks.reproduce.figures import legend_overlaps
    assert legend_overlaps(fig) == []
    lines = [ln.get_gid() for ax in fig.axes for ln in ax.lines
             if ln.get_gid()]
    assert lines == ["flc-bndo:limit", "flc-bndo:rate", "flc-bndo:delay"]


def test_real_plant_rows_unlimited_are_the_plant_study(monkeypatch):
    """The plant sweep's unlimited row is the plant's loop without blocks
    simulated directly with the plant study's parameters: the same late max
    |x1|, bit for bit.  At u_max / 2 (799 kN, one of the vessel's two main
    propellers) FLC-BNDO's peak thrust stays under the limit, so its row
    is the unlimited one; FLC-SLDO's reaches it."""
    from flc_blocks.reproduce import plants as P
    for name in ("DESIGNS", "WINDUP"):
        monkeypatch.setattr(A, name, ())
    monkeypatch.setattr(A, "PLANTS", PLANTS)
    study = Study.quick()
    rows = run_part(A.PART, study)
    setup = P.setups()["supply_vessel"]
    plant = setup.make()
    assert len(rows) == sum(3 * len(P.kinds(s.make()))
                            for s in P.setups().values()) + \
        len(A.PLANT_RATES["supply_vessel"]) * len(P.kinds(plant))
    T, w = P.horizon(study, setup)
    loop = P.plant_loop("flc-bndo", plant)
    U = [plant.inputs(w)[n] for n in loop.input_labels]
    x1 = fb.simulate(loop, T, U, fb.initial_state(loop, 0.0, 0.0),
                     params=P.params("flc-bndo", plant, setup)
                     ).outputs["x1"]
    late = T >= setup.late * T[-1] / setup.t_end
    mine = [r for r in rows if r["plant"] == "supply_vessel"
            and r["design"] == "flc-bndo"]
    assert mine[0]["value"] == np.inf
    assert mine[0]["late_max_x1"] == np.max(np.abs(x1[late]))
    half = mine[2]
    assert half["value"] == plant.u_max / 2 and half["at_limit_pct"] == 0
    assert half["late_max_x1"] == mine[0]["late_max_x1"]
    sldo = [r for r in rows if r["plant"] == "supply_vessel"
            and r["design"] == "flc-sldo"][2]
    assert sldo["peak_ua"] == plant.u_max / 2 and sldo["at_limit_pct"] > 0
    assert {r["plant"] for r in rows} == set(P.setups())
