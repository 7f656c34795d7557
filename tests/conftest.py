import numpy as np
import pytest
import control as ct

import flc_blocks as fb


@pytest.fixture(scope="session")
def model():
    return fb.paper_model()


def simulate(loop, T, d, x0=(1.0, 1.0), **kw):
    """ct.input_output_response with tight tolerances (rtol 1e-8, atol 1e-10)."""
    X0 = fb.initial_state(loop, *x0)
    opts = {} if loop.isdtime(strict=True) else {
        "solve_ivp_kwargs": {"rtol": 1e-8, "atol": 1e-10, "max_step": 0.01}}
    return ct.input_output_response(loop, T, d, X0, **opts, **kw)
