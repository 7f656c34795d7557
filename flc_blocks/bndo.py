"""The basic nonlinear disturbance observer (BNDO),
`eq_disturbanceobserver` (7), of one disturbed channel of a model of any
order (docs/nth_order.md)."""

from functools import partial

import numpy as np

from .parameters import PARAMETERS
from .plant import _check_model, _model_functions, _model_params, _start
from .realization import Kernel, block, moved_to_params, naming

__all__ = ["bndo", "bndo_gain_names"]


def bndo_gain_names(n, channel=1):
    """The parameter names of the gain row of channel ``channel``'s BNDO:
    ``l1``, ..., ``ln`` for channel 1 (the paper's l = [l1, l2]),
    ``l{j}_1``, ..., ``l{j}_n`` for channel j >= 2.

    Parameters
    ----------
    n : int
        The model's order.
    channel : int
        The disturbed channel, 1..n.

    Returns
    -------
    list of str

    Examples
    --------
    >>> bndo_gain_names(2), bndo_gain_names(3, 3)
    (['l1', 'l2'], ['l3_1', 'l3_2', 'l3_3'])
    """
    if channel == 1:
        return [f"l{i}" for i in range(1, n + 1)]
    return [f"l{channel}_{i}" for i in range(1, n + 1)]


def _row(model, channel, values):
    """The row's parameters from the 0.1 spellings ``gains=`` (the whole
    row) and ``l=`` (the paper's pair)."""
    names = bndo_gain_names(model.n, channel)
    if np.shape(values) != (len(names),):
        raise ValueError(f"gains: expected the row's {len(names)} entries "
                         f"{names}, got {values!r}")
    return dict(zip(names, values))


def _own_gain(channel, value):
    """The 0.1 spelling ``l1=`` of a channel's own gain."""
    return {bndo_gain_names(channel, channel)[channel - 1]: value}


def _bndo_make(model, channel, external, jit):
    """The kernel of (7) for one channel (innovation as `bndo` explains)."""
    fa, fb = _model_functions(model, jit, model.n)
    n, j = model.n, channel - 1

    @jit
    def estimate(x, u, p):
        """dhat = p + L x."""
        e = x[0]
        for i in range(n):
            e += p[i] * u[i]
        return e

    @jit
    def output(t, x, u, p, y):
        y[0] = estimate(x, u, p)

    @jit
    def update(t, x, u, p, dx):
        est = u[n + 1] if external else estimate(x, u, p)
        dx[0] = -p[j] * est
        for i in range(n - 1):          # f_i = x_{i+1}
            if p[i] != 0.0:
                dx[0] -= p[i] * u[i + 1]
        if p[n - 1] != 0.0:     # f_n = a + b u, skipped at the paper's l2 = 0
            dx[0] -= p[n - 1] * (fa(u, p) + fb(u, p) * u[n])

    return update, output


def _bndo_x0(n, names, *state):
    """p(0) = -L x(0), so that dhat(0) = 0."""
    params, x = state[-1], _start(state[:-1], n)
    return np.array([-sum(params[k] * v for k, v in zip(names, x))])


def bndo(model, *args, disturbance=None, innovation="own", name="bndo",
         params=None, **kwargs):
    """The BNDO of (7) for one disturbed channel j, gain row L, z = e_j.

    .. math::
        \\dot p = -l_{jj}\\,\\hat e - \\sum_i l_{ji} f_i(x, u), \\qquad
        \\hat d = p + L x

    with :math:`f_i = x_{i+1}` (i < n), :math:`f_n = a(x) + b(x) u`: the
    paper's (7) for n = 2, j = 1, L = [l1, l2], where
    :math:`\\dot p = -l_1 \\hat e - l_1 x_2 - l_2 (a(x) + b(x) u)`
    (docs/nth_order.md, 'The observers').

    ``innovation='own'`` is the paper's (7): :math:`\\hat e = \\hat d`, which
    gives :math:`\\dot{\\hat d} = l_{jj} (d_j - \\hat d) + \\sum_{i \\ne j}
    l_{ji} d_i`, (9) for the paper's model.  ``innovation='input'`` adds an
    input ``dhat_in`` used instead, so that :math:`\\dot{\\hat d}_{BN} =
    l_1 (d - \\hat d_{in})`; the SLDO feeds its own estimate there
    (docs/deviations.md, 'The BNDO inside the SLDO').

    Inputs ``x1``, ..., ``xn``, ``u`` (and ``dhat_in``); state ``p``; output
    the estimate, ``dhat`` for the paper's ``d`` (`flc_blocks.model.
    estimate_name`).  Parameters the row L, named by `bndo_gain_names`
    (``l1``, ``l2`` for the paper's): the channel's own gain, 5 by default
    and > 0 (Lemma 1), the others 0 by default, any real; checked at run
    time too (`flc_blocks.parameters`).  The initial state
    :math:`p(0) = -L x(0)` gives :math:`\\hat d(0) = 0`
    (docs/deviations.md, 'BNDO initial state').

    Parameters
    ----------
    model : Model
        The design model a(x), b(x).
    *args
        The 0.1 positional spellings of the parameters (deprecated; give
        them in ``params=``, docs/migration.md).
    disturbance : str, optional
        The model's disturbance the observer estimates, by name; its first
        by default.
    innovation : {"own", "input"}
        The estimate subtracted in the innovation, see above.
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword: the row's entries by name
        (``{"l1": 6.0}``), and the model's.
    **kwargs
        python-control's naming keywords and time base (`flc_blocks.plant`).

    Returns
    -------
    control.NonlinearIOSystem
        The observer block.

    Examples
    --------
    >>> from flc_blocks import paper_model
    >>> obs = bndo(paper_model())
    >>> obs.output(0, [-5.0], [1.0, 0.0, 0.0]).tolist()   # p + l1 x1
    [0.0]
    >>> obs.params
    {'l1': 5.0, 'l2': 0.0}
    >>> bndo(paper_model(), params={"l1": 6.0}).params
    {'l1': 6.0, 'l2': 0.0}
    """
    model = _check_model(model)
    if innovation not in ("own", "input"):
        raise ValueError(f"innovation: must be 'own' or 'input', got "
                         f"{innovation!r}")
    _, channel, estimate = model.pick(disturbance)
    n = model.n
    if np.ndim(args[0] if args else 0) == 1:     # the 0.1 bndo(model, (l1, l2))
        kwargs["l"], args = args[0], args[1:]
    params = moved_to_params("bndo", kwargs, params, ("l1", "l2"), args,
                             convert={"gains": partial(_row, model, channel),
                                      "l": partial(_row, model, channel),
                                      "l1": partial(_own_gain, channel)})
    names = bndo_gain_names(n, channel)
    row = dict.fromkeys(names, PARAMETERS["l2"].default)
    row[names[channel - 1]] = PARAMETERS["l1"].default
    external = innovation == "input"
    own, _ = _model_params(model, row)
    kernel = Kernel(partial(_bndo_make, model, channel, external),
                    params=own, x0=partial(_bndo_x0, n, tuple(names)))
    own = list(model.states) + ["u"] + (["dhat_in"] if external else [])
    return block(kernel, **naming("bndo", kwargs, name, inputs=own,
                                  outputs=[estimate], states=["p"]),
                 name=name, params=params)
