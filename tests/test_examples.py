"""Every example runs headless, in the 0.2 API (a toolbox DeprecationWarning
is an error), and saves its figure.  Each runs as a copy in a temporary
folder, where it saves its figure beside itself: no test writes into the
source tree."""

import runpy
import shutil
import sys
import warnings
from pathlib import Path

import matplotlib
import numpy as np
import pytest

import flc_blocks as fb
from conftest import simulate as ct_simulate

matplotlib.use("Agg")

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.py"))


#: examples that take over 20 s (they run with the slow tests)
SLOW = {"linear_stability_region.py", "export_c.py"}
def _run(path, monkeypatch, tmp_path):
    copy = Path(shutil.copy(path, tmp_path))
    monkeypatch.setattr(sys, "argv", [str(copy)])
    monkeypatch.chdir(tmp_path)
    with warnings.catch_warnings():
        warnings.filterwarnings("error", ".*goes in flc_blocks 0.3",
                                DeprecationWarning)
        runpy.run_path(str(copy), run_name="__main__")
    return copy


@pytest.mark.parametrize("path", [
    pytest.param(p, marks=pytest.mark.slow) if p.name in SLOW else p
    for p in EXAMPLES], ids=lambda p: p.name)
def test_example_runs(path, monkeypatch, tmp_path):
    copy = _run(path, monkeypatch, tmp_path)
    png = copy.with_suffix(".png")
    assert png.exists() and png.stat().st_size > 1000



@pytest.fixture(scope="module")
def own_block(tmp_path_factory):
    """The namespace of examples/own_block.py, a user-written block (run
    as a copy in a temporary folder, where it saves its figure)."""
    path = Path(__file__).parent.parent / "examples" / "own_block.py"
    copy = shutil.copy(path, tmp_path_factory.mktemp("own_block"))
    return runpy.run_path(str(copy), run_name="own_block")


@pytest.mark.parametrize("tau, k1, k2", [(0.02, 3.0, 5.0), (0.3, 10.0, 2.0),
                                         (0.1, 6.0, 1.0)])
def test_own_block_poles_are_the_derived_polynomial(own_block, tau, k1, k2):
    """Linearized, the lagged FLC-BNDO loop has the roots of
    tau s^3 + (1 + tau) s^2 + k2 s + k1 (derived in the example from the
    plant's a_x1 = 0, a_x2 = -1 at the origin) and the BNDO's -l1 = -5;
    1e-6 relative."""
    loop, P = own_block["loop"], {"tau": tau, "k1": k1, "k2": k2}
    got = fb.poles(loop, fb.operating_point(loop, params=P), params=P)
    want = np.concatenate([np.roots([tau, 1 + tau, k2, k1]), [-5.0]])
    want = want[np.lexsort((want.imag, want.real))]
    np.testing.assert_allclose(got, want, rtol=1e-6)


def test_own_block_fuses_like_ct(own_block):
    """fb.simulate runs the user's kernel with the toolbox's blocks and
    agrees with ct.input_output_response (tight RK45) to 2e-5 of the
    peak, as the toolbox's own continuous loops do."""
    loop = own_block["loop"]
    T = fb.paper_time(3.0, 0.001)
    d = fb.step(T, 1.0, 0.5)
    ref = ct_simulate(loop, T, d)
    fast = fb.simulate(loop, T, d, fb.initial_state(loop, 1.0, 1.0))
    peak = np.maximum(1.0, np.abs(ref.outputs).max(axis=1))
    assert np.all(np.abs(fast.outputs - ref.outputs).max(axis=1)
                  < 2e-5 * peak)
