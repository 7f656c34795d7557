"""The teaching notebooks run top to bottom in a fresh kernel (nbclient, no
widget front end), and the numbers they print are the independent ones:
analytic steady states, polynomial roots, transfer-function magnitudes
and bounds, and `fb.poles` computed here, outside the notebook.

Each notebook takes about 10 s with the compiled programs cached (a
120 s limit per cell covers a cold compile).  Tolerances: 1e-6 where the
notebook prints 6 decimals of an exact or root-solved value; looser ones
are explained where they are used.
"""

import re
from pathlib import Path

import numpy as np
import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

import flc_blocks as fb
from flc_blocks.learners import reduction_rate

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "examples" / "notebooks"
NUMBER = r"[-+]?\d+(?:\.\d*)?(?:e[-+]?\d+)?"
COMPLEX = NUMBER + r"[-+]\d+\.\d*j"


#: Run first in each kernel: a 0.1 spelling of the toolbox (its
#: DeprecationWarning, `flc_blocks.validation.deprecated`) fails the cell, so
#: that the notebooks use the 0.2 API only.
STRICT = ('import warnings\n'
          'warnings.filterwarnings("error", ".*goes in flc_blocks 0.3", '
          'DeprecationWarning)')


def execute(name):
    """Run a notebook in a kernel started in the repository root, the
    toolbox's deprecated spellings errors; return its printed text (the
    stdout streams, in order)."""
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    for cell in nb.cells:               # stored without outputs
        assert cell.get("outputs", []) == [], (name, "stored with outputs")
    nb.cells.insert(0, nbformat.v4.new_code_cell(STRICT))
    nbclient.NotebookClient(nb, timeout=120, kernel_name="python3",
                            resources={"metadata": {"path": str(ROOT)}}
                            ).execute()
    return "".join(out.get("text", "") for cell in nb.cells
                   for out in cell.get("outputs", [])
                   if out.get("output_type") == "stream"
                   and out.get("name") == "stdout")


def grab(text, pattern):
    """The groups of the one line matching ``pattern`` (NUMBER and COMPLEX
    stand for a printed float and a printed complex number)."""
    regex = (re.escape(pattern).replace("NUMBER", f"({NUMBER})")
             .replace("COMPLEX", f"((?:{COMPLEX}(?:, )?)+)"))
    found = re.findall(regex, text)
    assert len(found) == 1, (pattern, found)
    return found[0] if isinstance(found[0], tuple) else (found[0],)


def line(text, prefix):
    """The one printed line starting with ``prefix``, without it."""
    found = [ln[len(prefix):] for ln in text.splitlines()
             if ln.startswith(prefix)]
    assert len(found) == 1, (prefix, found)
    return found[0]


def complexes(text):
    return np.array([complex(z) for z in text.split(", ")])


def floats(text):
    return np.array([float(v) for v in re.findall(NUMBER, text)])


def sorted_roots(coefficients):
    r = np.roots(coefficients)
    return r[np.lexsort((r.imag, r.real))]


@pytest.fixture(scope="module")
def offset():
    return execute("01_mismatched_offset.ipynb")


@pytest.fixture(scope="module")
def bndo():
    return execute("02_bndo_error_dynamics.ipynb")


@pytest.fixture(scope="module")
def learner():
    return execute("03_sldo_learner.ipynb")


K1, K2, L1, D0 = 3.0, 5.0, 5.0, 0.5      # the paper's gains and step


def test_flc_offset_is_the_analytic_steady_state(offset):
    """FLC's equilibrium, simulated end value and DC gain equal (3)'s
    steady state x1* = k2 d / k1 and G(0) = k2 / k1.  The simulation ends
    30 s after the step; its slowest pole -0.697 leaves e^-21 of the
    transient, and RK4 at 10 ms errs far below 1e-6."""
    found, _ = map(float, grab(
        offset, "x1* from the blocks: NUMBER; k2 d / k1 = NUMBER"))
    assert found == pytest.approx(K2 * D0 / K1, abs=1e-6)
    end, = map(float, grab(offset, "FLC: x1 at t = 40 s: NUMBER"))
    assert end == pytest.approx(K2 * D0 / K1, abs=1e-6)
    dc, _ = map(float, grab(offset, "G(0) = NUMBER; k2 / k1 = NUMBER"))
    assert dc == pytest.approx(K2 / K1, abs=1e-6)


def test_integral_and_observer_remove_the_offset(offset):
    """FLC-I and FLC-BNDO: G(0) = 0 (a zero at s = 0), x1 near 0 at the
    end (FLC-I's slowest poles -0.26 +- 0.78j leave about
    0.5 e^(-0.26 * 30) = 2e-4 of the transient: 1e-3), and the poles are
    the roots of s^3 + k2 s^2 + k1 s + ki and of
    (s^2 + k2 s + k1)(s + l1), and fb.poles of the loops built here."""
    for kind, poly in (("flc-i", [1.0, K2, K1, 3.0]),
                       ("flc-bndo", np.polymul([1.0, K2, K1], [1.0, L1]))):
        dc, end, poles = grab(offset, f"{kind}: G(0) = NUMBER, x1 at t = "
                              "40 s: NUMBER, poles COMPLEX")
        assert abs(float(dc)) < 1e-9
        assert abs(float(end)) < 1e-3
        poles = complexes(poles)
        np.testing.assert_allclose(poles, sorted_roots(poly), atol=1e-6)
        np.testing.assert_allclose(poles, fb.poles(fb.closed_loop(kind)),
                                   atol=1e-6)


@pytest.mark.parametrize("k1, k2", [(3.0, 5.0), (10.0, 5.0)])
def test_design_prints_the_poles_and_offset_of_its_gains(offset, k1, k2):
    """design(k1, k2): the roots of s^2 + k2 s + k1, fb.poles of FLC with
    those gains (computed here), and the offset k2 d / k1, simulated."""
    poles, want, simulated = grab(
        offset, f"k1 = {k1:g}, k2 = {k2:g}: poles COMPLEX; offset "
        "k2 d / k1 = NUMBER, simulated NUMBER")
    poles = complexes(poles)
    np.testing.assert_allclose(poles, sorted_roots([1.0, k2, k1]),
                               atol=1e-6)
    np.testing.assert_allclose(
        poles, fb.poles(fb.closed_loop("flc"), params={"k1": k1, "k2": k2}),
        atol=1e-6)
    assert float(want) == pytest.approx(k2 * D0 / k1, abs=1e-6)
    assert float(simulated) == pytest.approx(k2 * D0 / k1, abs=1e-6)


def test_bndo_error_is_the_first_order_decay(bndo):
    """(9): after a step 0.5 at 5 s, e_d = 0.5 exp(-l1 (t - 5)) exactly;
    the notebook's largest deviation is RK4's error at 1 ms (~1e-12)."""
    deviation, = grab(
        bndo, "max |e_d - 0.5 exp(-l1 (t - 5))| = NUMBER")
    assert float(deviation) < 1e-8


def test_bndo_loop_poles_separate(bndo):
    """The printed poles of the linearized FLC-BNDO are fb.poles of the
    loop (computed here) and the roots of (s^2 + k2 s + k1)(s + l1)."""
    poles = floats(line(bndo, "poles of the linearized loop: ["))
    want = np.sort(sorted_roots(np.polymul([1.0, K2, K1], [1.0, L1])).real)
    np.testing.assert_allclose(poles, want, atol=1e-6)
    np.testing.assert_allclose(
        poles, np.sort(fb.poles(fb.closed_loop("flc-bndo")).real), atol=1e-6)


@pytest.mark.parametrize("w", [0.5, 1.5])
def test_bndo_frequency_response(bndo, w):
    """|dhat/d| = l1 / |jw + l1|, |e_d/d| = w / |jw + l1| and FLC-BNDO's
    |x1/d| = |jw (jw + l1 + k2) / ((jw + l1)((jw)^2 + k2 jw + k1))|, by
    hand, at the multi-sine's frequencies."""
    dhat, err, x1 = map(float, grab(
        bndo, f"w = {w} rad/s: |dhat/d| = NUMBER, |e_d/d| = NUMBER, "
        "|x1/d| = NUMBER"))
    s = 1j * w
    assert dhat == pytest.approx(L1 / abs(s + L1), abs=1e-6)
    assert err == pytest.approx(w / abs(s + L1), abs=1e-6)
    assert x1 == pytest.approx(
        abs(s * (s + L1 + K2) / ((s + L1) * (s * s + K2 * s + K1))),
        abs=1e-6)


def test_bndo_faster_observer(bndo):
    """observer(20): the observer's pole moves to -20, the controller's
    stay, and |e_d/d| at 1.5 rad/s is 1.5 / |1.5j + 20|."""
    text = line(bndo, "l1 = 20: poles [")
    poles = floats(text.split("]", 1)[0])
    want = np.sort(np.r_[sorted_roots([1.0, K2, K1]).real, -20.0])
    np.testing.assert_allclose(poles, want, atol=1e-6)
    err, = grab(text, "|e_d/d| at 1.5 rad/s = NUMBER")
    assert float(err) == pytest.approx(1.5 / abs(1.5j + 20.0), abs=1e-6)


def test_learner_bound_of_the_multisine(learner):
    """max |d''| of the sampled multi-sine (second differences at 1 ms)
    equals max over theta of 0.15 |0.25 sin theta + 2.25 sin 3 theta| (the
    notebook's window covers more than a period of 4 pi), below the bound
    0.375; 1e-5 for the finite differences and the grid."""
    found, bound = map(float, grab(
        learner, "max |d''| over 41-60 s: NUMBER; 0.15 (0.5^2 + 1.5^2) = "
        "NUMBER"))
    theta = np.linspace(0.0, 2.0 * np.pi, 2_000_001)
    peak = 0.15 * np.abs(0.25 * np.sin(theta) + 2.25 * np.sin(3 * theta))
    assert found == pytest.approx(peak.max(), abs=1e-5)
    assert bound == 0.375 and found < bound


def test_learner_rate_and_takeover(learner):
    """The printed RMS of d' over 45-60 s is that of
    0.15 (0.5 cos 0.5t + 1.5 cos 1.5t), by hand; for every alpha the
    learner's fastest change is at most k alpha (k = 2, type 2 with q
    learning: its rule is tau_n' = -k alpha sgn(s), |sgn| <= 1); below
    Theorem 2's bound (alpha = 0.03) the conventional law carries the
    estimate and tau_n does not follow -d' (RMS(tau_n + d') above 0.8 of
    RMS d'), above it (alpha = 1) tau_n carries it and follows -d'
    (RMS(tau_n + d') below 0.2 of RMS d')."""
    rms_dd, = map(float, grab(learner, "RMS d' over 45-60 s: NUMBER"))
    t = fb.paper_time()
    t = t[t >= 45.0]
    want = np.sqrt(np.mean((0.15 * (0.5 * np.cos(0.5 * t)
                                    + 1.5 * np.cos(1.5 * t))) ** 2))
    # np.gradient's central differences at 1 ms: relative 1e-6
    assert rms_dd == pytest.approx(want, rel=1e-5)
    assert reduction_rate(True, True) == 2.0
    rows = {}
    for alpha in (0.03, 0.1, 0.4, 1.0):
        tau_c, tau_n, miss, rate, _ = map(float, grab(
            learner, f"alpha = {alpha:g}: RMS tau_c NUMBER, RMS tau_n "
            "NUMBER, RMS (tau_n + d') NUMBER, max |tau_n'| / (k alpha) "
            "NUMBER, late max |x1| NUMBER"))
        assert 0.0 < rate <= 1.0 + 1e-3     # printed to 3 decimals
        rows[alpha] = tau_c, tau_n, miss
    tau_c, tau_n, miss = rows[0.03]
    assert tau_c > tau_n and miss > 0.8 * rms_dd
    tau_c, tau_n, miss = rows[1.0]
    assert tau_n > tau_c and miss < 0.2 * rms_dd


def test_a_deprecated_spelling_fails_a_notebook(tmp_path, monkeypatch):
    """The STRICT cell turns the toolbox's DeprecationWarning into an error
    in the kernel (a notebook in the old spelling does not pass)."""
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(
        "import flc_blocks as fb\nfb.closed_loop('flc', k1=4.0)")])
    nbformat.write(nb, tmp_path / "old.ipynb")
    monkeypatch.setitem(globals(), "NOTEBOOKS", tmp_path)
    with pytest.raises(nbclient.exceptions.CellExecutionError,
                       match="DeprecationWarning"):
        execute("old.ipynb")
