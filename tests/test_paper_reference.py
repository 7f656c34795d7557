"""n = 2 is the paper, bit for bit: every loop's outputs on the paper's
scenario equal the second-order code's.

Each case of tests/data/make_paper_reference.py (every kind of `KINDS`,
`DESIGN_KINDS` and `PEER_KINDS`, and FLC-SLDO with measurement noise of a
fixed seed) is run on the paper's scenario (60 s at 1 ms, the paper's
disturbance, ``initial_state(loop, 1, 1)``) and the SHA-256 of each
output's float64 bytes is compared with tests/data/paper_reference.json.
The expected values come from the second-order code before the n-th order
generalization (d4991a5): its parent 76d5b94 for every kind it had, and
b47d84b (issue 24's second-order branch, before it met the n-th order
code) for "flc-hodo", which 76d5b94 lacks.  Each case is run on the old
code as it was spelled there: issue 24's later default
``derivative="filter"`` of the SLDO kinds asked for by name, and
"flc-sldo-hodo" as 76d5b94's own default "flc-sldo" (its ``dhat_bn`` now
``dhat0``); the fixture names each case's commit and call, and the
script's docstring the command that regenerates it.

Why exact equality: for the paper's model the n-th order blocks are meant
to carry out the second-order code's floating-point operations, in the
same order, on the same fixed RK4 steps, so the outputs are the same
numbers, not close ones; a difference of one ulp means an operation
changed, which is what this test is for.  A failure reports each output's
largest difference at the fixture's samples (every 1000th point), so it
can be told whether it is rounding or a changed design.  Every tier
(fused program, table interpreter, plain Python) gives the same digest:
the kernels use `math`'s functions and products for squares, which numba
compiles to the same operations (numpy's scalar exp and ``** 2`` round
differently from those on some machines).

The default selection runs the default simulator (about 3 s warm); each
tier on its own, the plain-Python program among them (``compile=False``,
about 30 s for each SLDO case), is slow.
"""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parent / "data"
REFERENCE = json.loads((DATA / "paper_reference.json").read_text())
_spec = importlib.util.spec_from_file_location(
    "make_paper_reference", DATA / "make_paper_reference.py")
make = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make)


def test_every_kind_has_a_reference():
    """Every kind of the current code is a case, and each case has its
    expected outputs (a new kind needs a reference of its own)."""
    import flc_blocks as fb
    kinds = {make.CASES[c]["main"][0] for c in REFERENCE["cases"]}
    assert kinds == set(fb.KINDS + fb.DESIGN_KINDS + fb.PEER_KINDS)
    assert set(REFERENCE["cases"]) == set(make.CASES)


def _check(case, tier):
    expected = REFERENCE["cases"][case]
    got = make.simulate_case(case, "main", tier)
    assert set(got) == set(expected["outputs"]), "the outputs' names"
    wrong = []
    for name, ref in expected["outputs"].items():
        a = got[name]
        if a.size == ref["size"] and \
                make.digest(a) == ref["sha256"]:
            continue
        sample = np.asarray(ref["sample"])
        a = a[::REFERENCE["decimate"]]
        diff = np.abs(a - sample) if a.shape == sample.shape else None
        wrong.append(f"{name}: " + (
            f"size {got[name].size} != {ref['size']}" if diff is None else
            f"max |diff| {diff.max():.3g} at the samples (every "
            f"{REFERENCE['decimate']}th point), the first nonzero at sample "
            f"{np.flatnonzero(diff)[0] if diff.any() else None}"))
    assert not wrong, (f"{case} ({tier}) differs from {expected['commit']}: "
                       + "; ".join(wrong))


@pytest.mark.parametrize("case", sorted(make.CASES))
def test_paper_scenario_bit_for_bit(case):
    _check(case, "default")


@pytest.mark.slow
@pytest.mark.parametrize("tier", ["fused", "tables", "plain"])
@pytest.mark.parametrize("case", sorted(make.CASES))
def test_paper_scenario_bit_for_bit_each_tier(case, tier):
    """The fused program, the table interpreter and the same program as
    plain Python (``compile=False``): one digest."""
    _check(case, tier)
