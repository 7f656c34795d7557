"""The plant `eq_nonlinearsystem` (1), of any order n (docs/nth_order.md),
and the measurement noise added to the states the designs see."""

from functools import partial
import linecache

import numpy as np

from .model import Model
from .realization import Kernel, block, naming
from .validation import deprecated

__all__ = ["plant", "measurement_noise", "sensor"]


def _check_model(model):
    if not isinstance(model, Model):
        raise TypeError(f"model: expected a flc_blocks.Model, got "
                        f"{type(model).__name__}")
    return model


def _model_functions(model, jit, offset):
    """``a``, ``b`` of the model as functions ``fa(v, p)`` of a vector whose
    first n entries are x1, ..., xn (a block's state or its leading inputs)
    and of the block's parameters, the model's from ``p[offset]`` on
    (`_model_params`).

    They call ``a(v[0], ..., v[n-1], p[offset], ...)`` with the arguments
    written out (`_callers`): numba inlines such a call into the fused
    program, where a star-argument call (``a(*args)``) it cannot."""
    return _callers(model.n, len(model.params), offset)(
        jit, jit(model.a), jit(model.b))


_CALLERS = {}


def _callers(n, k, offset):
    """The function making ``fa``, ``fb`` for n states and k model
    parameters from ``p[offset]``, generated once per (n, k, offset)."""
    key = (n, k, offset)
    if key not in _CALLERS:
        args = ", ".join([f"v[{i}]" for i in range(n)]
                         + [f"p[{offset + i}]" for i in range(k)])
        source = (f"def make(jit, a, b):\n"
                  f"    @jit\n    def fa(v, p):\n        return a({args})\n"
                  f"    @jit\n    def fb(v, p):\n        return b({args})\n"
                  f"    return fa, fb\n")
        space, filename = {}, f"<flc_blocks model call {key}>"
        # registered, so that inspect reads it (the C export translates it)
        linecache.cache[filename] = (len(source), None,
                                     source.splitlines(True), filename)
        exec(compile(source, filename, "exec"), space)
        _CALLERS[key] = space["make"]
    return _CALLERS[key]


def _model_params(model, own, validate=None):
    """A block's parameters: its own, then the model's (`Model` params),
    and its rule applied to its own only."""
    clash = sorted(set(own) & set(model.params))
    if clash:
        raise ValueError(f"model: its params {clash} clash with the block's "
                         f"own {list(own)}; rename them")
    if validate is None or not model.params:
        return own | model.params, validate
    return own | model.params, partial(_own_rule, validate, tuple(own))


def _own_rule(validate, names, values):
    validate({k: values[k] for k in names})


def _start(x, n, params=None):
    """The plant's n initial values from those given (`initial_state`),
    the others 0."""
    if len(x) > n:
        raise ValueError(f"initial_state: the plant has {n} states, got "
                         f"{len(x)} values {list(x)}")
    return np.array(list(x) + [0.0] * (n - len(x)), dtype=float)


def _sources(model):
    """Per state i, the plant input (index in u, d...) of the disturbance
    in its equation, -1 for none."""
    src = [-1] * model.n
    for k, j in enumerate(model.channels):
        src[j - 1] = 1 + k
    return tuple(src)


def _plant_make(model, jit):
    """The kernel of the chain: x_i' = x_{i+1} + d_i, x_n' = a + b u + d_n
    ((1) for n = 2)."""
    fa, fb = _model_functions(model, jit, 0)
    n, src = model.n, _sources(model)

    @jit
    def update(t, x, u, p, dx):
        for i in range(n - 1):
            dx[i] = x[i + 1] + u[src[i]] if src[i] >= 0 else x[i + 1]
        dx[n - 1] = fa(x, p) + fb(x, p) * u[0]
        if src[n - 1] >= 0:
            dx[n - 1] += u[src[n - 1]]

    @jit
    def output(t, x, u, p, y):
        for i in range(n):
            y[i] = x[i]

    return update, output


def _plant_x0(n, *state):
    return _start(state[:-1], n)


def plant(model, *, name="plant", params=None, **kwargs):
    """The plant with mismatched disturbances, (1) and its n-th order
    chain (docs/nth_order.md).

    .. math:: \\dot x_i = x_{i+1} + d_i \\ (i < n), \\qquad
              \\dot x_n = a(x) + b(x)\\,u + d_n

    Inputs ``u`` and one per disturbance of the model, by its name (the
    paper's ``d``); states and outputs ``x1``, ..., ``xn``; no parameters.
    For the paper's model: x1' = x2 + d, x2' = a(x) + b(x) u.

    Parameters
    ----------
    model : Model
        The true dynamics a(x), b(x), the order and the disturbed channels.
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword: the model's physical
        parameters (`Model` ``params``) by name.
    **kwargs
        python-control's naming keywords ``inputs``, ``outputs``,
        ``states`` (new names for the signals above, in order (a list),
        some of them (a dict ``{old: new}``), or their count;
        `flc_blocks.realization.rename`) and its time base ``dt``: 0 or
        None continuous, h > 0 the RK4 realization with sample time h
        (`flc_blocks.discretize`), True the same with a unit step
        (`flc_blocks.realization`).

    Returns
    -------
    control.NonlinearIOSystem
        The plant block.

    Examples
    --------
    >>> from flc_blocks import paper_model
    >>> p = plant(paper_model())
    >>> p.dynamics(0, [0.0, 0.0], [0.0, 0.5]).round(6).tolist()
    [0.5, 1.3]
    >>> plant(paper_model(), inputs={"d": "w"}).input_labels
    ['u', 'w']
    """
    model = _check_model(model)
    kernel = Kernel(partial(_plant_make, model), params=dict(model.params),
                    x0=partial(_plant_x0, model.n), feedthrough=False)
    return block(kernel, **naming("plant", kwargs, name,
                                  inputs=["u", *model.names],
                                  outputs=list(model.states),
                                  states=list(model.states)),
                 name=name, params=params)


def _sensor_make(n, jit):
    """The kernel of the sensor: x_m = x + n."""
    @jit
    def output(t, x, u, p, y):
        for i in range(n):
            y[i] = u[i] + u[n + i]

    return None, output


def measurement_noise(n=2, *, name="sensor", params=None, **kwargs):
    """Measured states: the true states plus measurement noise.

    .. math:: x_{im} = x_i + n_i, \\qquad i = 1, \\dots, n

    Inputs ``x1``, ..., ``xn``, ``n1``, ..., ``nn``; outputs ``x1m``, ...,
    ``xnm`` (the paper's n = 2: ``x1``, ``x2``, ``n1``, ``n2`` to ``x1m``,
    ``x2m``).  In the closed loops the observers and controllers see the
    measured states; the plant is not noisy (docs/deviations.md,
    'Measurement noise').

    Parameters
    ----------
    n : int
        The plant's order, >= 2.
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword (none here, so only ``{}``).
    **kwargs
        python-control's naming keywords and time base, as for `plant`.

    Returns
    -------
    control.NonlinearIOSystem
        The static sensor block.

    Examples
    --------
    >>> measurement_noise().output(0, [], [1.0, 2.0, 0.1, -0.2]).round(12).tolist()
    [1.1, 1.8]
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise ValueError(f"n: the order must be an integer >= 2, got {n!r}")
    n = int(n)
    states = [f"x{i}" for i in range(1, n + 1)]
    return block(Kernel(partial(_sensor_make, n)),
                 **naming("measurement_noise", kwargs, name,
                          inputs=states + [f"n{i}" for i in range(1, n + 1)],
                          outputs=[s + "m" for s in states]),
                 name=name, params=params)


def sensor(*, n=2, name="sensor", params=None, **kwargs):
    """`measurement_noise` under its 0.1 name (deprecated)."""
    deprecated("fb.sensor(n=...)", "fb.measurement_noise(n)")
    return measurement_noise(n, name=name, params=params, **kwargs)
