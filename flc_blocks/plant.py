"""The plant `eq_nonlinearsystem` (1) and the sensor that adds measurement noise."""

import numpy as np

from .model import Model
from .realization import Kernel, block

__all__ = ["plant", "sensor"]


def _check_model(model):
    if not isinstance(model, Model):
        raise TypeError(f"model: expected a flc_blocks.Model, got "
                        f"{type(model).__name__}")
    return model


def plant(model, *, name="plant", dt=0, **kwargs):
    """The second-order plant with a mismatched disturbance, (1).

    .. math:: \\dot x_1 = x_2 + d, \\qquad \\dot x_2 = a(x) + b(x)\\,u

    Parameters
    ----------
    model : Model
        The true dynamics a(x), b(x).
    name : str
        The block's name in a diagram.
    dt : float
        0 (continuous) or a sample time for the discrete realization
        (`flc_blocks.discretize`).
    **kwargs
        Passed to `control.nlsys` (which rejects unknown keywords).

    Inputs ``u``, ``d``; states and outputs ``x1``, ``x2``.

    Examples
    --------
    >>> from flc_blocks import paper_model
    >>> p = plant(paper_model())
    >>> p.dynamics(0, [0.0, 0.0], [0.0, 0.5]).round(6).tolist()
    [0.5, 1.3]
    """
    model = _check_model(model)

    def make(jit):
        a, b = jit(model.a), jit(model.b)

        @jit
        def update(t, x, u, p, dx):
            dx[0] = x[1] + u[1]
            dx[1] = a(x[0], x[1]) + b(x[0], x[1]) * u[0]

        @jit
        def output(t, x, u, p, y):
            y[0] = x[0]
            y[1] = x[1]

        return update, output

    kernel = Kernel(make, x0=lambda x1, x2, params: np.array([x1, x2]),
                    feedthrough=False)
    return block(kernel, inputs=["u", "d"], outputs=["x1", "x2"],
                 states=["x1", "x2"], name=name, dt=dt, **kwargs)


def sensor(*, name="sensor", dt=0, **kwargs):
    """Measured states: the true states plus measurement noise.

    .. math:: x_{1m} = x_1 + n_1, \\qquad x_{2m} = x_2 + n_2

    Parameters
    ----------
    name : str
        The block's name in a diagram.
    dt : float
        0 (continuous) or a sample time for the discrete realization
        (`flc_blocks.discretize`).
    **kwargs
        Passed to `control.nlsys` (which rejects unknown keywords).

    Inputs ``x1``, ``x2``, ``n1``, ``n2``; outputs ``x1m``, ``x2m``.  In the
    closed loops the observers and controllers see ``x1m``, ``x2m``; the plant
    is not noisy (NOTES item 10).
    """
    def make(jit):
        @jit
        def output(t, x, u, p, y):
            y[0] = u[0] + u[2]
            y[1] = u[1] + u[3]

        return None, output

    return block(Kernel(make), inputs=["x1", "x2", "n1", "n2"],
                 outputs=["x1m", "x2m"], name=name, dt=dt, **kwargs)
