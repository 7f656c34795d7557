"""Blocks between the paper's ideal loop and a buildable one.

The paper's loops apply the controller's u to the plant at once, exactly and
without limit, and measure the states exactly.  These blocks put back what a
real drive and a real controller add, each a `Kernel` (so `flc_blocks.simulate`
fuses it with the rest) with named signals, each equation written once here:

==========================  ==================================================
block                       equation
==========================  ==================================================
`actuator`                  :math:`u_a = \\mathrm{sat}_{U}(u)`, or with a rate
                            limit :math:`\\dot u_a = \\mathrm{sat}_{R}
                            (\\omega_a (\\mathrm{sat}_{U}(u) - u_a))`
`transport_delay`           Pade approximation of :math:`e^{-sT}` (continuous
                            loops)
`sample_hold`               sample every N steps and hold, optionally k
                            samples late (exact delay of sampled loops)
`quantizer`                 :math:`x_q = q\\,\\lfloor x/q + 1/2 \\rfloor`
`model_error`               the plant's input so that the plant behaves as
                            :math:`(1+\\epsilon_a) a(x) + (1+\\epsilon_b) b(x) u`
==========================  ==================================================

with :math:`\\mathrm{sat}_U(v) = \\max(-U, \\min(U, v))`.  `flc_blocks.closed_loop`
inserts them (``actuator=``, ``sensor=``, ``delay=``, ``rate=``,
``plant_error=``); without them the loop is the paper's ideal one.  What the
paper assumes and what changes: docs/deviations.md, 'The ideal loop'.

Their parameters have names no other block uses (python-control's are not
namespaced): ``u_max``, ``rate_max``, ``w_act``, ``t_delay``, ``n_hold``,
``n_delay``, ``q_step``, ``eps_a``, ``eps_b``.
"""

from functools import partial
from math import factorial

import numpy as np
import control as ct

from .plant import _check_model, _model_functions, _model_params
from .parameters import check, defaults
from .realization import Kernel, as_block, block, moved_to_params, naming, \
    naming_keywords, picklable
from .validation import check_count, check_dt, deprecated

__all__ = ["actuator", "transport_delay", "sample_hold", "quantizer",
           "model_error", "perturbed_plant", "pade_coefficients"]


def _saturation(jit):
    @jit
    def sat(v, limit):
        return max(-limit, min(limit, v))
    return sat


def _saturation_make(jit):
    """The kernel of the limit: u_a = sat_U(u)."""
    sat = _saturation(jit)

    @jit
    def output(t, x, u, p, y):
        y[0] = sat(u[0], p[0])

    return None, output


def _rate_limited_make(jit):
    """The kernel of the rate-limited actuator:
    u_a' = sat_R(w_a (sat_U(u) - u_a)), output u_a."""
    sat = _saturation(jit)

    @jit
    def update(t, x, u, p, dx):
        dx[0] = sat(p[2] * (sat(u[0], p[0]) - x[0]), p[1])

    @jit
    def output(t, x, u, p, y):
        y[0] = x[0]

    return update, output


def actuator(u_max, *, rate_max=None, name="act", params=None, **kwargs):
    """An actuator that gives at most ``u_max``, optionally at a limited rate.

    Without ``rate_max`` a static saturation,

    .. math:: u_a = \\mathrm{sat}_U(u) = \\max(-U, \\min(U, u)),

    which passes u unchanged (bit for bit) while :math:`|u| \\le U`.  With
    ``rate_max`` a first-order actuator of bandwidth :math:`\\omega_a` whose
    rate is limited to R,

    .. math:: \\dot u_a = \\mathrm{sat}_R\\big(\\omega_a\\,(\\mathrm{sat}_U(u)
              - u_a)\\big),

    starting at :math:`u_a(0) = 0`: after a step of u it ramps at R until
    :math:`\\omega_a |u - u_a| < R`, then approaches u with time constant
    :math:`1/\\omega_a` (the usual model of a rate-limited servo; an ideal
    rate limiter is its limit :math:`\\omega_a \\to \\infty`).  Its pole
    :math:`-\\omega_a` is stiff for RK4 at step h when
    :math:`h\\,\\omega_a > 2.78`.

    Input ``u``; output ``ua``; state ``ua`` with ``rate_max``.  Parameters
    ``u_max`` (> 0), ``rate_max`` (> 0) and ``w_act`` (> 0, 200 rad/s by
    default), checked at run time too.

    Parameters
    ----------
    u_max : float
        The limit U > 0 of :math:`|u_a|`.
    rate_max : float, optional
        The rate limit R > 0 of :math:`|\\dot u_a|`; None for none (static).
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword: ``w_act``, the bandwidth
        :math:`\\omega_a` in rad/s (only with ``rate_max``), and the others
        by name over the arguments.
    **kwargs
        python-control's naming keywords and time base (`flc_blocks.plant`).

    Returns
    -------
    control.NonlinearIOSystem
        The actuator block.

    Examples
    --------
    >>> actuator(2.0).output(0, [], [3.5]).tolist()
    [2.0]
    >>> actuator(2.0, rate_max=10.0).dynamics(0, [0.0], [3.5]).tolist()
    [10.0]
    """
    params = moved_to_params("actuator", kwargs, params, ("w_act",))
    values = {"u_max": check("u_max", u_max)}
    if rate_max is None:
        kernel = Kernel(_saturation_make, params=values)
    else:
        values |= {"rate_max": check("rate_max", rate_max)} | \
            defaults("w_act")
        kernel = Kernel(_rate_limited_make, params=values, feedthrough=False)
    if rate_max is None and naming_keywords("actuator", kwargs)["states"] \
            is not None:
        raise ValueError(f"states: '{name}' has no states without rate_max")
    return block(kernel, **naming("actuator", kwargs, name, inputs=["u"],
                                  outputs=["ua"],
                                  states=() if rate_max is None else ["ua"]),
                 name=name, params=params)


def pade_coefficients(order):
    """Coefficients of the (n, n) Pade approximation of :math:`e^{-\\sigma}`.

    .. math:: e^{-\\sigma} \\approx \\frac{\\sum_j c_j (-\\sigma)^j}
              {\\sum_j c_j \\sigma^j}, \\qquad
              c_j = \\frac{(2n-j)!\\,n!}{(2n)!\\,j!\\,(n-j)!}

    Parameters
    ----------
    order : int
        n >= 1.

    Returns
    -------
    ndarray
        :math:`c_0, \\dots, c_n` (:math:`c_0 = 1`).

    Examples
    --------
    >>> pade_coefficients(1).tolist()
    [1.0, 0.5]
    """
    n = check_count("order", order)
    return np.array([factorial(2 * n - j) * factorial(n)
                     / (factorial(2 * n) * factorial(j) * factorial(n - j))
                     for j in range(n + 1)])


def _pade_make(order, jit):
    """The kernel of the Pade delay in controllable canonical form, time
    scaled by T: z' = (A z + B u) / T, y = C z + D u."""
    c = pade_coefficients(order)
    n = order
    alpha = c[:n] / c[n]                        # monic denominator
    sign = (-1.0) ** n
    gain = ((-1.0) ** np.arange(n) * c[:n] - sign * c[:n]) / c[n]

    @jit
    def update(t, x, u, p, dx):
        acc = u[0]
        for j in range(n):
            acc -= alpha[j] * x[j]
        for j in range(n - 1):
            dx[j] = x[j + 1] / p[0]
        dx[n - 1] = acc / p[0]

    @jit
    def output(t, x, u, p, y):
        acc = sign * u[0]
        for j in range(n):
            acc += gain[j] * x[j]
        y[0] = acc

    return update, output


def transport_delay(t_delay, order=3, *, name="delay", params=None,
                    **kwargs):
    """A transport delay :math:`y(t) = u(t - T)` for continuous loops: the
    (n, n) Pade approximation of :math:`e^{-sT}` (`pade_coefficients`).

    Sampled loops delay exactly (`sample_hold` with ``n_delay``); this block is
    for continuous ones, where a delay is not a finite-dimensional system.
    Its error: the approximation is all-pass (:math:`|H(j\\omega)| = 1`
    exactly), its phase lags the true :math:`-\\omega T` by less than 1
    degree for :math:`\\omega T` below 0.60, 1.72, 3.08, 4.56, 6.12 (n = 1
    ... 5) and by less than 10 degrees below 1.39, 2.94, 4.61, 6.35, 8.13;
    its step response starts at :math:`(-1)^n` instead of 0.  Its poles
    scale with 1/T (the largest :math:`|\\lambda| T` is 2.0, 3.46, 5.08,
    6.78, 8.52), so RK4 at step h needs about :math:`h < 2.78\\,T /
    (|\\lambda| T)`, e.g. T >= 1.9 ms at h = 1 ms for n = 3.

    Input ``u``; output ``y``; states ``z0``, ..., ``z{n-1}`` (zero at t =
    0, so the output starts at :math:`(-1)^n u(0)`).  Parameter ``t_delay``
    (> 0), at run time too.

    Parameters
    ----------
    t_delay : float
        The delay T > 0 in seconds.
    order : int
        The Pade order n >= 1.
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword, over the arguments.
    **kwargs
        python-control's naming keywords and time base (`flc_blocks.plant`).

    Returns
    -------
    control.NonlinearIOSystem
        The delay block.

    Examples
    --------
    >>> d = transport_delay(0.1, order=1)     # (1 - sT/2) / (1 + sT/2)
    >>> float(d.output(0, [0.0], [1.0])[0])
    -1.0
    """
    n = check_count("order", order)
    kernel = Kernel(partial(_pade_make, n),
                    params={"t_delay": check("t_delay", t_delay)})
    return block(kernel, **naming("transport_delay", kwargs, name,
                                  inputs=["u"], outputs=["y"],
                                  states=[f"z{j}" for j in range(n)]),
                 name=name, params=params)


def _hold_make(channels, capacity, jit):
    """The kernel of the sample-and-hold (a discrete map): state
    [phase, r_1 ... r_m per channel], m = capacity + 1; at a sample the
    registers shift (r_1 the newest input), between samples the output
    holds r_{k+1}, the value it had at the sample."""
    m = capacity + 1

    @jit
    def update(t, x, u, p, dx):
        phase = x[0]
        for c in range(channels):
            o = 1 + c * m
            for j in range(m):
                dx[o + j] = x[o + j]
            if phase == 0.0:
                for j in range(m - 1, 0, -1):
                    dx[o + j] = x[o + j - 1]
                dx[o] = u[c]
        dx[0] = phase + 1.0 if phase + 1.0 < p[0] else 0.0

    @jit
    def output(t, x, u, p, y):
        k = int(p[1]) if capacity else 0
        for c in range(channels):
            if x[0] != 0.0:
                y[c] = x[1 + c * m + k]
            elif k == 0:
                y[c] = u[c]
            else:
                y[c] = x[c * m + k]

    return update, output


def _check_hold(capacity, values):
    """``n_delay`` at most the register's length (``n_hold`` and
    ``n_delay`` are positive integers by their declared rules)."""
    k = values.get("n_delay")
    if capacity and not k <= capacity:
        raise ValueError(f"n_delay: must be an integer in [1, {capacity}] "
                         f"(the delay the block was built with, at most), "
                         f"got {k}")


def sample_hold(n_hold=1, *, n_delay=0, signals=("u",), name="zoh",
                params=None, **kwargs):
    """Sample every ``n_hold`` steps and hold, optionally ``n_delay``
    samples late: a zero-order hold, and the exact delay of a sampled loop.

    A discrete map at the loop's step h (python-control's ``dt``): step i
    is a sampling instant when its phase :math:`i \\bmod N` is 0; the output
    between samples is the value of the last one.  Without delay

    .. math:: y_i = u_{jN}, \\qquad jN \\le i < (j+1)N,

    with :math:`y_i = u_i` at the samples (the hold passes its input
    through there, so N = 1 is the identity); with a delay of k >= 1
    samples

    .. math:: y_i = u_{(j-k)N}, \\qquad jN \\le i < (j+1)N,

    and 0 before the first k samples: a register of k values shifted at
    each sample.  The sample rate is :math:`1/(N h)`; the delay
    :math:`k N h` seconds.  Each signal of ``signals`` is held alike.

    Inputs and outputs: the names in ``signals`` (inputs) and with ``_h``
    appended (outputs); states ``phase`` and per signal ``<s>_r1`` ...
    ``<s>_r{k+1}`` (the register and the value held).  Parameters ``n_hold`` (a
    positive integer) and, with a delay, ``n_delay`` (an integer in [1, k],
    k the register's length the block is built with), at run time too, so
    that a sweep of sample rates or delays needs no new program.

    Parameters
    ----------
    n_hold : int
        N, the loop's steps per sample.
    n_delay : int
        k, the samples of delay (the register's length).
    signals : sequence of str
        The signals held.
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword, over the arguments.
    **kwargs
        python-control's naming keywords (`flc_blocks.plant`) and its time
        base ``dt``, required: the loop's step h > 0 (True:
        python-control's unspecified period); the block is discrete, so 0
        is refused.

    Returns
    -------
    control.NonlinearIOSystem
        The discrete block.

    Examples
    --------
    >>> import numpy as np, flc_blocks as fb
    >>> zoh = sample_hold(2, n_delay=1, dt=True)
    >>> T = np.arange(6.0)
    >>> fb.simulate(zoh, T, T + 10, compile=False).outputs.tolist()
    [0.0, 0.0, 10.0, 10.0, 12.0, 12.0]
    """
    if "delay" in kwargs:
        deprecated("sample_hold(..., delay=k)", "sample_hold(..., n_delay=k)")
        n_delay = kwargs.pop("delay")
    if "dt" not in kwargs:
        deprecated("sample_hold(...) without dt (0.1 took dt=True)",
                   "sample_hold(..., dt=True) or the loop's step")
        kwargs["dt"] = True
    names = naming_keywords("sample_hold", kwargs)
    dt = check_dt(names["dt"])
    if not dt:
        raise ValueError("dt: sample_hold is discrete; give the loop's step "
                         "dt > 0 (or True)")
    if isinstance(n_delay, bool) or not isinstance(n_delay,
                                                   (int, np.integer)):
        raise TypeError(f"n_delay: expected an integer, got {n_delay!r}")
    if n_delay < 0:
        raise ValueError(f"n_delay: must be a non-negative integer, got "
                         f"{n_delay!r}")
    delay = int(n_delay)
    signals = list(signals)
    m = int(delay) + 1
    kernel = Kernel(partial(_hold_make, len(signals), int(delay)),
                    params={"n_hold": check("n_hold", n_hold)}
                    | ({"n_delay": float(delay)} if delay else {}),
                    feedthrough=delay == 0,
                    validate=partial(_check_hold, int(delay)))
    own = ["phase"] + [f"{s}_r{j + 1}" for s in signals for j in range(m)]
    cont = block(kernel, **naming("sample_hold", {
        k: v for k, v in kwargs.items() if k != "dt"}, name, inputs=signals,
        outputs=[f"{s}_h" for s in signals], states=own), name=name,
        params=params)
    # the kernel's update is the next state: the same functions, discrete
    sys = ct.nlsys(cont.updfcn, cont.outfcn, inputs=cont.input_labels,
                   outputs=cont.output_labels, states=cont.state_labels,
                   name=name, params=dict(cont.params), dt=dt)
    return picklable(as_block(sys, cont.kernel))


def _quantizer_make(channels, jit):
    """The kernel of the quantizer: x_q = q floor(x / q + 1/2)."""
    @jit
    def output(t, x, u, p, y):
        for c in range(channels):
            y[c] = p[0] * np.floor(u[c] / p[0] + 0.5)

    return None, output


def quantizer(q_step, *, signals=("x1", "x2"), name="adc", params=None,
              **kwargs):
    """A sensor's resolution: each signal rounded to a multiple of q.

    .. math:: x_q = q\\,\\lfloor x/q + 1/2 \\rfloor, \\qquad
              |x_q - x| \\le q/2

    Inputs the names in ``signals`` (the measured states by default);
    outputs the same with ``q`` appended.  Parameter ``q_step`` (> 0), at
    run time too.

    Parameters
    ----------
    q_step : float
        The resolution q > 0.
    signals : sequence of str
        The signals quantized.
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword, over the arguments.
    **kwargs
        python-control's naming keywords and time base (`flc_blocks.plant`).

    Returns
    -------
    control.NonlinearIOSystem
        The static block.

    Examples
    --------
    >>> quantizer(0.01).output(0, [], [0.12345, -0.006]).round(12).tolist()
    [0.12, -0.01]
    """
    signals = list(signals)
    kernel = Kernel(partial(_quantizer_make, len(signals)),
                    params={"q_step": check("q_step", q_step)})
    return block(kernel, **naming("quantizer", kwargs, name, inputs=signals,
                                  outputs=[f"{s}q" for s in signals]),
                 name=name, params=params)


def _model_error_make(model, jit):
    """The kernel of the model error:
    u_p = (1 + eps_b) u + eps_a a(x) / b(x)."""
    fa, fb = _model_functions(model, jit, 2)

    @jit
    def output(t, x, u, p, y):
        v = u[1:]
        y[0] = (1.0 + p[1]) * u[0] + p[0] * fa(v, p) / fb(v, p)

    return None, output


def model_error(model, *args, name="error", params=None, **kwargs):
    """A relative error in a(x) and b(x), as the plant's input.

    Fed to the plant (1) built with ``model``,

    .. math:: u_p = (1 + \\epsilon_b)\\,u + \\epsilon_a\\,a(x)/b(x)

    makes its last equation :math:`\\dot x_n = (1 + \\epsilon_a)\\,a(x) +
    (1 + \\epsilon_b)\\,b(x)\\,u`, while the design keeps ``model``.  As parameters
    (``eps_a``, ``eps_b`` > -1, 0 by default, at run time too) the errors
    are swept without a new program; a plant built with the perturbed
    `Model` is the same system, written another way.  `perturbed_plant` is
    this block and the plant, as one plant.

    Inputs ``u`` and the plant's states ``x1``, ..., ``xn``; output
    ``up``.

    Parameters
    ----------
    model : Model
        The plant's nominal a(x), b(x).
    *args
        The 0.1 positional spellings of the parameters (deprecated; give
        them in ``params=``, docs/migration.md).
    name : str
        The block's name in a diagram.
    params : dict, optional
        python-control's parameter keyword: the relative errors ``eps_a``,
        ``eps_b`` of a and b, and the model's.
    **kwargs
        python-control's naming keywords and time base (`flc_blocks.plant`).

    Returns
    -------
    control.NonlinearIOSystem
        The static block.

    Examples
    --------
    >>> from flc_blocks import paper_model
    >>> e = model_error(paper_model(), params={"eps_a": 0.1, "eps_b": -0.5})
    >>> e.output(0, [], [2.0, 0.0, 0.0]).round(12).tolist()  # u/2 + 0.13
    [1.13]
    """
    model = _check_model(model)
    params = moved_to_params("model_error", kwargs, params,
                             ("eps_a", "eps_b"), args)
    own, _ = _model_params(model, defaults("eps_a", "eps_b"))
    kernel = Kernel(partial(_model_error_make, model), params=own)
    return block(kernel, **naming("model_error", kwargs, name,
                                  inputs=["u"] + list(model.states),
                                  outputs=["up"]),
                 name=name, params=params)


def perturbed_plant(model, *, name="plant", params=None):
    """The plant (1) with relative errors in a(x) and b(x): `model_error`
    at the input of `flc_blocks.plant`, as one plant.

    .. math:: \\dot x_n = (1 + \\epsilon_a)\\,a(x)
              + (1 + \\epsilon_b)\\,b(x)\\,u + d_n

    Parameters
    ----------
    model : Model
        The plant's nominal a(x), b(x) (the design's, typically).
    name : str
        The diagram's name (a loop takes its blocks ``error`` and
        ``plant`` in, `flc_blocks.diagram`).
    params : dict, optional
        ``eps_a``, ``eps_b`` (0 by default; ``eps_b`` > -1), run-time
        parameters, and the model's.

    Returns
    -------
    flc_blocks.diagram.Composite
        Inputs ``u`` and the model's disturbances; outputs the states.

    Examples
    --------
    >>> from flc_blocks import paper_model
    >>> p = perturbed_plant(paper_model(), params={"eps_b": 1.0})
    >>> p.input_labels, p.output_labels
    (['u', 'd'], ['x1', 'x2'])
    >>> p.dynamics(0, [0.0, 0.0], [1.0, 0.0]).round(12).tolist()  # a + 2 u
    [0.0, 3.3]
    """
    from .diagram import composite
    from .plant import plant
    error = model_error(model, params={k: v for k, v in (params or {}).items()
                                       if k in ("eps_a", "eps_b")})
    body = plant(model, params={k: v for k, v in (params or {}).items()
                                if k not in ("eps_a", "eps_b")} or None)
    xs = list(model.states)
    return composite(
        [body, error], [["error." + x, "plant." + x] for x in xs]
        + [["plant.u", "error.up"]],
        {"u": ["error.u"]} | {d: [f"plant.{d}"] for d in model.names},
        {x: f"plant.{x}" for x in xs}, name=name)
