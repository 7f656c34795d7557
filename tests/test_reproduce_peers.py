"""The peers study (`flc_blocks.reproduce.peers`) on a short horizon: its
rows recomputed independently from direct simulations, its segments
half-open, its noise the reproduction's convention, its markdown's verdicts
and its claim the rows'."""

import math

import numpy as np
import pytest

import flc_blocks as fb
from flc_blocks.reproduce import Study, scenario
from flc_blocks.reproduce import peers
from flc_blocks.reproduce.figures import legend_overlaps
from flc_blocks.reproduce.peers import (CONTROLLERS, SNR, figure, markdown,
                                        peer_metrics,
                                        smc_do_against_flc_sldo)
from flc_blocks.reproduce.runner import run_cases

STUDY = Study.quick(t_end=0.6)               # segments of 0.2 s, 2 seeds
HOLD = STUDY.input_hold                      # how the study holds d, noise


@pytest.fixture(scope="module")
def results():
    return run_cases(STUDY, peers.cases(STUDY))


@pytest.fixture(scope="module")
def rows(results):
    return peers.rows(STUDY, results)


def _row(rows, controller, segment):
    (r,) = [r for r in rows if r["controller"] == controller
            and r["segment"] == segment]
    return r


def test_rows_cover_every_controller_and_segment(rows):
    labels = [c[0] for c in CONTROLLERS]
    assert [r["controller"] for r in rows] == [c for c in labels
                                               for _ in range(3)]
    assert [r["segment"] for r in rows[:3]] == ["[0, 0.2)", "[0.2, 0.4)",
                                                "[0.4, 0.6]"]
    assert {"FLC", "FLC-I", "FLC-BNDO", "FLC-SLDO", "FLC-SLDO (alpha = 1)",
            "SMC-DO"} <= set(labels)
    for r in rows:
        for snr in SNR:
            assert r[f"snr{snr:g}_diverged"] == 0


@pytest.mark.parametrize("label, kind, override", [
    ("SMC-DO", "smc-do", {}), ("FLC-SLDO (alpha = 1)", "flc-sldo",
                               {"alpha": 1.0})])
def test_noise_free_numbers_from_a_direct_simulation(rows, label, kind,
                                                     override):
    """The same loop simulated here, its metrics sliced by hand: peak |x1|
    and |u| on [a, b) (the last segment closed), the late max over
    [t_late, t_end], the effort by the trapezoidal rule on [a, b]; 1e-12."""
    T, d = scenario(STUDY)
    loop = fb.closed_loop(kind, params=override)
    y = fb.simulate(loop, T, d, fb.initial_state(loop, 1.0, 1.0),
                    input_hold=HOLD).outputs
    for k, (a, b) in enumerate(STUDY.segments):
        last = k == 2
        on = (T >= a - 1e-12) & ((T <= b + 1e-12) if last else
                                 (T < b - 1e-12))
        closed = (T >= a - 1e-12) & (T <= b + 1e-12)
        r = rows[[i for i, r in enumerate(rows)
                  if r["controller"] == label][k]]
        assert r["peak_abs_x1"] == pytest.approx(np.abs(y["x1"][on]).max(),
                                                 rel=1e-12)
        assert r["peak_abs_u"] == pytest.approx(np.abs(y["u"][on]).max(),
                                                rel=1e-12)
        effort = np.trapezoid(y["u"][closed] ** 2, T[closed])
        assert r["effort_u2"] == pytest.approx(effort, rel=1e-12)
        if last:
            late = T >= STUDY.late[0] - 1e-12
            assert r["late_max_abs_x1"] == pytest.approx(
                np.abs(y["x1"][late]).max(), rel=1e-12)
        else:
            assert r["late_max_abs_x1"] is None


def test_alpha_row_is_another_learner(rows):
    """The alpha = 1 row is not the paper's alpha = 0.03 run again: its
    step segment differs (the learner acts from the step on)."""
    seg = "[0.2, 0.4)"
    a = _row(rows, "FLC-SLDO", seg)["effort_u2"]
    b = _row(rows, "FLC-SLDO (alpha = 1)", seg)["effort_u2"]
    assert a != b


def test_noise_is_the_reproductions_convention(rows):
    """FLC at 40 dB recomputed here: sigma_k = sqrt(P_k / 10^(SNR/10)),
    P_k the noise-free mean power of x_k of the noise loop, seed i's normals
    from SeedSequence([seed, i]); the row is the mean over the seeds of the
    RMS of the true x1 over [0, 0.2) (1e-12)."""
    T, d = scenario(STUDY)
    loop = fb.closed_loop("flc", sensor=fb.measurement_noise(2))
    x0 = fb.initial_state(loop, 1.0, 1.0)
    y0 = fb.simulate(loop, T, [d, 0.0, 0.0], x0, input_hold=HOLD).outputs
    sig = [math.sqrt(np.mean(y0[s] ** 2) / 10 ** 4.0) for s in ("x1", "x2")]
    on = T < 0.2 - 1e-12
    rms = []
    assert STUDY.study_seeds == 2
    for i in range(STUDY.study_seeds):
        z = np.random.default_rng(np.random.SeedSequence(
            [STUDY.seed, i])).standard_normal((2, T.size))
        y = fb.simulate(loop, T, [d, sig[0] * z[0], sig[1] * z[1]],
                        x0, input_hold=HOLD).outputs
        rms.append(math.sqrt(np.mean(y["x1"][on] ** 2)))
    assert _row(rows, "FLC", "[0, 0.2)")["snr40_rms_x1"] == \
        pytest.approx(np.mean(rms), rel=1e-12)


def test_segments_are_half_open():
    """A spike at t = 1 (a segment boundary) counts in the second segment
    only; the last segment includes its end."""
    T = np.linspace(0.0, 2.0, 201)
    x1 = np.zeros_like(T)
    x1[100], x1[-1] = 5.0, 3.0
    r = peer_metrics(T, x1, np.zeros_like(T), [(0, 1), (1, 2)], (1.5, 2))
    assert r[0]["peak_abs_x1"] == 0.0
    assert r[1]["peak_abs_x1"] == 5.0
    assert r[1]["late_max_abs_x1"] == 3.0


def test_markdown_verdicts_follow_the_rows(rows):
    """Every comparison of SMC-DO with FLC-SLDO lands on the side the rows
    say (a tie within 1 %), with both numbers."""
    md = markdown(rows, STUDY)
    body = md.split("## SMC-DO against FLC-SLDO")[1]
    wins, rest = body.split("### Where SMC-DO beats FLC-SLDO")[1].split(
        "### Where they are within 1 %")
    ties, losses = rest.split("### Where it does not")
    for seg in ("[0, 0.2)", "[0.2, 0.4)", "[0.4, 0.6]"):
        a, b = _row(rows, "SMC-DO", seg), _row(rows, "FLC-SLDO", seg)
        for col, what in (("peak_abs_u", "peak |u|"),
                          ("peak_abs_x1", "peak |x1|")):
            line = (f"{what}, {seg}: SMC-DO {a[col]:.4g}, FLC-SLDO "
                    f"{b[col]:.4g}")
            if abs(a[col] - b[col]) <= 0.01 * max(a[col], b[col]):
                assert line in ties
            else:
                assert line in (wins if a[col] < b[col] else losses)
    assert "| SMC-DO | [0.2, 0.4) |" in md


def test_claim_and_figure(rows, results):
    """The claim holds exactly when the markdown lists no win of SMC-DO;
    the figure draws |x1| of every controller in a panel of its own, from
    every sample (floored at 1e-6 on its log scale), no legend on data."""
    claim = smc_do_against_flc_sldo(rows)
    wins = markdown(rows).split("### Where SMC-DO beats FLC-SLDO")[1].split(
        "###")[0]
    assert (claim["holds"] == "yes") == ("- nowhere" in wins)
    (name, fig), = figure(rows, STUDY, results).items()
    assert name == "fig_peers_x1.png"
    lines = {l.get_gid(): l for ax in fig.axes for l in ax.lines
             if l.get_gid()}
    assert sorted(lines) == sorted(f"{c[0]}:x1" for c in CONTROLLERS)
    T, d = scenario(STUDY)
    loop = fb.closed_loop("smc-do")
    x1 = fb.simulate(loop, T, d, fb.initial_state(loop, 1.0, 1.0),
                     input_hold=HOLD).outputs["x1"]
    np.testing.assert_array_equal(lines["SMC-DO:x1"].get_ydata(),
                                  np.maximum(np.abs(x1), 1e-6))
    assert legend_overlaps(fig) == []
