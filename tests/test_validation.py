"""Bad parameters raise errors that name the parameter."""

import numpy as np
import pytest

import flc_blocks as fb

M = fb.paper_model()

CASES = [
    (lambda: fb.flc(M, k1=-1.0), ValueError, "k1"),
    (lambda: fb.flc(M, k2=0.0), ValueError, "k2"),
    (lambda: fb.flc(M, k1=np.nan), ValueError, "k1"),
    (lambda: fb.flc(M, k1="3"), TypeError, "k1"),
    (lambda: fb.flc_i(M, ki=-3.0), ValueError, "ki"),
    (lambda: fb.bndo(M, l=(0.0, 0.0)), ValueError, "l1"),
    (lambda: fb.bndo(M, l=(5.0,)), ValueError, "l"),
    (lambda: fb.bndo(M, l=(5.0, np.inf)), ValueError, "l2"),
    (lambda: fb.bndo(M, innovation="x"), ValueError, "innovation"),
    (lambda: fb.plant("not a model"), TypeError, "model"),
    (lambda: fb.flc(M, dt=-0.1), ValueError, "dt"),
    (lambda: fb.flc(M, dt=True), ValueError, "dt"),
    (lambda: fb.flc(M, colour="red"), TypeError, "colour"),
    (lambda: fb.closed_loop("pid"), ValueError, "kind"),
    (lambda: fb.closed_loop("flc", ki=3.0), TypeError, "ki"),
    (lambda: fb.closed_loop("flc", k1=-3.0), ValueError, "k1"),
    (lambda: fb.Model(a=lambda x1, x2: 0.0, b=lambda x1, x2: 0.0),
     ValueError, "b"),
    (lambda: fb.Model(a=1.0, b=lambda x1, x2: 1.0), TypeError, "a"),
    (lambda: fb.Model(a=lambda x: x, b=lambda x1, x2: 1.0), TypeError, "a"),
    (lambda: fb.paper_time(-1.0), ValueError, "t_end"),
    (lambda: fb.paper_time(1.0, 0.3), ValueError, "t_end"),
    (lambda: fb.multisine([0.0], frequencies=[np.nan]), ValueError,
     "frequencies"),
]


@pytest.mark.parametrize("call, error, name", CASES)
def test_bad_parameter_is_named(call, error, name):
    with pytest.raises(error, match=name):
        call()
