"""Blocks from equations written once, in continuous or discrete time.

Every block of the toolbox keeps its equations in one `Kernel`: a function
``make(jit)`` returning ``(update, output)``, two plain functions
``update(t, x, u, p, dx)`` and ``output(t, x, u, p, y)`` that write the
derivative into ``dx`` and the output into ``y``, where ``p`` holds the
block's parameters as a float array in the order of ``Kernel.params``; and
optionally a third, ``both``, that computes the two together.  `block` wraps
a kernel as a `control.NonlinearIOSystem` (allocating the arrays that
python-control expects returned); the fast simulator (`flc_blocks.simulate`)
builds the very same functions again with ``jit=numba.njit`` and lets them
write straight into its own arrays, so a compiled step allocates nothing
for them.

A discrete realization is made by `discretize`: the classical fourth-order
Runge-Kutta step of the continuous dynamics, inputs held over the step
(zero-order hold).  It applies to single blocks and to whole interconnects
alike, so a diagram with a fast inner loop (the SLDO) is discretized as one
block and keeps no one-step delay inside that loop
(docs/deviations.md, 'Derivatives of the BNDO's estimate').

Time bases, as python-control's ``dt`` keyword names them, map to these
realizations (every factory of the toolbox takes ``dt``):

==============  ===========================================================
``dt``          realization
==============  ===========================================================
``0``           the continuous block (static blocks get python-control's
                ``dt = None``, so that they join continuous and discrete
                diagrams alike, as python-control's static systems do)
``None``        the same as 0: the equations are differential equations,
                and python-control's unspecified time base would let a
                discrete diagram read a derivative as a next state
``h > 0``       `discretize`: one RK4 step of length h per sample
``True``        python-control's discrete time base with an unspecified
                sampling period: time counted in samples, so one RK4 step
                of length 1 per sample (``dt`` of the result is True)
==============  ===========================================================

A unit step is long for the paper's loops: RK4 is stable for
:math:`|h\\lambda| \\lesssim 2.8` on the real axis, and FLC's pole -4.30
gives :math:`|z| = 6.96` at h = 1 (tests/test_parity.py checks the poles).
Give ``dt=True`` to join other ``dt=True`` systems, a sample time
otherwise.

Pickling.  Blocks, their discretizations and the toolbox's diagrams hold no
closures: the functions python-control calls are small classes
(`_KernelCall`, `_Discrete`), kernels' ``make`` are module-level functions
or `functools.partial` objects of them, and `picklable` replaces the
closures that python-control itself stores in `control.StateSpace` and
`control.InterconnectedSystem` objects by equivalent picklable callables.
So `pickle` and `concurrent.futures.ProcessPoolExecutor` work, as long as
what the user supplies pickles too: a `flc_blocks.Model`'s ``a`` and ``b``
and a `Kernel`'s ``make``, ``x0`` and ``validate`` must then be module-level
functions (or partials of them), not lambdas or closures.
"""

from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from functools import partial
import re
import threading
from typing import Callable

import numpy as np
import control as ct

from .parameters import check
from .validation import check_dt, check_finite, check_params_dict, \
    deprecated

__all__ = ["Kernel", "Block", "Discrete", "block", "as_block", "discretize",
           "initial_state", "naming", "naming_keywords", "moved_to_params",
           "moved_to",
           "NAMING", "no_jit",
           "rename", "rename_params", "picklable",
           "rules_suspended", "scratch", "unowned"]


def no_jit(fn):
    """Identity 'compiler': the kernels run as plain Python.

    Parameters
    ----------
    fn : callable
        A kernel function.

    Returns
    -------
    callable
        ``fn`` itself.
    """
    return fn


def scratch(n):
    """A work array of ``n`` floats for the duration of one kernel call.

    In plain Python it is ``np.empty(n)``.  Compiled by numba, the array
    lives on the calling function's stack: nothing is allocated on the heap
    per call, so a kernel that needs a few intermediate values (the
    learner's memberships) keeps the fast simulator's steps free of
    allocations.  ``n`` must be a constant of the kernel (a number fixed
    when ``make`` runs, captured by the kernel's functions), and the array
    must not outlive the function that asked for it: ask for it in
    ``update``, ``output`` or ``both`` and pass it down, never return it.

    Parameters
    ----------
    n : int
        Number of values.

    Returns
    -------
    ndarray, shape (n,)
        Uninitialised.

    Examples
    --------
    >>> scratch(3).shape
    (3,)
    """
    return np.empty(n)


def unowned(a):
    """The array or numba typed list ``a`` seen without its reference count.

    In plain Python it is ``a``.  Compiled by numba, it is a view of the
    same memory that counts no references, so that taking it from a tuple
    or slicing it (every kernel call slices its states, inputs and
    parameters) costs no atomic operation, as it does for an array numpy
    allocated.  The caller keeps ``a`` alive for as long as the view is
    used.

    Examples
    --------
    >>> a = np.zeros(3)
    >>> unowned(a) is a
    True
    """
    return a


_SCRATCH_LOCK = threading.Lock()
_SCRATCH_COMPILED = []


def _compiled_scratch():
    """Give numba its implementations of `scratch` and `unowned`, once,
    when a kernel is first built for a compiler (`Kernel.functions`): numba
    is imported only then, not with the blocks."""
    with _SCRATCH_LOCK:
        if _SCRATCH_COMPILED:
            return
        from numba.core import cgutils, types
        from numba.core.typing.templates import AbstractTemplate, infer, \
            infer_global, signature
        from numba.extending import lower_builtin
        from numba.np.arrayobj import populate_array

        # typing and lowering of their own, emitted in the caller: no
        # function is compiled per size or type (as an overload would be)
        floats = types.Array(types.float64, 1, "C")

        class Scratch(AbstractTemplate):
            key = scratch
            prefer_literal = True

            def generic(self, args, kws):
                if len(args) == 1 and isinstance(args[0],
                                                 types.IntegerLiteral):
                    return signature(floats, args[0])
                raise TypeError(
                    "scratch(n): n must be a constant of the kernel (a "
                    f"number captured by its functions), got {args}")

        class Unowned(AbstractTemplate):
            key = unowned

            def generic(self, args, kws):
                if len(args) == 1 and isinstance(args[0], (types.Array,
                                                           types.ListType)):
                    return signature(args[0], args[0])

        for template, fn in ((Scratch, scratch), (Unowned, unowned)):
            infer(template)
            infer_global(fn, types.Function(template))

        @lower_builtin(scratch, types.IntegerLiteral)
        def stack_floats(context, builder, sig, args):
            """n float64 allocated once in the entry block of the function
            being compiled, as an array that counts no references."""
            n = sig.args[0].literal_value
            size = context.get_abi_sizeof(context.get_value_type(
                types.float64))
            out = context.make_array(floats)(context, builder)
            populate_array(
                out, data=cgutils.alloca_once(
                    builder, context.get_value_type(types.float64), size=n),
                shape=[context.get_constant(types.intp, n)],
                strides=[context.get_constant(types.intp, size)],
                itemsize=context.get_constant(types.intp, size),
                meminfo=None)
            return out._getvalue()

        @lower_builtin(unowned, types.Array)
        @lower_builtin(unowned, types.ListType)
        def borrowed(context, builder, sig, args):
            """The array or list with a null reference count (no owner)."""
            a = sig.args[0]
            out = cgutils.create_struct_proxy(a)(context, builder,
                                                 value=args[0])
            out.meminfo = cgutils.get_null_value(out.meminfo.type)
            if isinstance(a, types.Array):
                out.parent = cgutils.get_null_value(out.parent.type)
            return out._getvalue()
        _SCRATCH_COMPILED.append(True)


@dataclass(frozen=True)
class Kernel:
    """The equations of one block.

    Parameters
    ----------
    make : callable
        ``make(jit) -> (update, output)`` or ``(update, output, both)``;
        ``update`` is None for a static block.  ``update(t, x, u, p, dx)``
        writes the state derivative into ``dx``, ``output(t, x, u, p, y)``
        the output into ``y``; both write every entry (the arrays may hold
        stale values) and return nothing.  The optional
        ``both(t, x, u, p, y, dx)`` does the two at once, with the same
        values, computing what they share once; give it only when they share
        work worth saving, and write the equations once, in helpers that all
        three call.  A work array within a call comes from `scratch`
        (on the stack when compiled).  For blocks that must pickle,
        ``make`` is a module-level function or a `functools.partial` of
        one.
    params : dict
        Parameter names and values, in the order in which ``p`` holds them.
    x0 : callable, optional
        ``x0(x1, x2, ..., params) -> ndarray``: the block's initial state
        when the plant starts at ``(x1, x2, ...)`` (as many values as the
        caller of `initial_state` gives, n for an n-th order plant).
        Defaults to zeros.
    feedthrough : bool
        Whether the output depends on the input (used to order evaluation).
    validate : callable, optional
        ``validate(values)`` with ``values`` a dict of the parameters as
        floats; raises `ValueError` naming a parameter that breaks a rule
        that relates several (a Hurwitz polynomial of gains).  A parameter
        the toolbox declares (`flc_blocks.parameters`) obeys its declared
        rule without it.  Defaults, the factories' ``params`` and run-time
        ``params`` are checked alike (`check`).

    Examples
    --------
    The README's actuator lag, its rule tau > 0 checked at run time too:

    >>> def make(jit):
    ...     def update(t, x, u, p, dx):
    ...         dx[0] = (u[0] - x[0]) / p[0]
    ...     def output(t, x, u, p, y):
    ...         y[0] = x[0]
    ...     return update, output
    >>> def positive_tau(p):
    ...     if not p["tau"] > 0:
    ...         raise ValueError(f"tau: must be positive, got {p['tau']}")
    >>> lag = Kernel(make, params={"tau": 0.02}, feedthrough=False,
    ...              validate=positive_tau)
    >>> lag.check({"tau": -1.0})
    Traceback (most recent call last):
    ...
    ValueError: tau: must be positive, got -1.0
    """
    make: Callable
    params: dict = field(default_factory=dict)
    x0: Callable | None = None
    feedthrough: bool = True
    validate: Callable | None = None

    def functions(self, jit):
        """``(update, output, both)`` of ``make(jit)``.

        Parameters
        ----------
        jit : callable
            The compiler the functions are built with (`no_jit` or
            ``numba.njit``).

        Returns
        -------
        tuple of callable
            ``both`` is None when the kernel gives no fast path.
        """
        if jit is not no_jit:
            _compiled_scratch()
        made = tuple(self.make(jit))
        if len(made) not in (2, 3):
            raise TypeError(f"Kernel.make must return (update, output) or "
                            f"(update, output, both), got {len(made)} "
                            "functions")
        return made if len(made) == 3 else made + (None,)

    def check(self, params):
        """Check the kernel's parameters in ``params`` by its rules.

        Parameters
        ----------
        params : dict
            Parameter values by name; it may hold other blocks' parameters
            too (python-control's are not namespaced), and a parameter it
            lacks takes the kernel's value.

        Raises
        ------
        TypeError
            A value that is not a real number, naming the parameter.
        ValueError
            A non-finite value, or one breaking its declared rule
            (`flc_blocks.parameters`) or ``validate``'s, naming the
            parameter.
        """
        values = {k: check(k, params.get(k, v) if params else v)
                  for k, v in self.params.items()}
        if self.validate is not None:
            self.validate(values)


_RULES = threading.local()


@contextmanager
def rules_suspended():
    """Evaluate blocks with parameters outside their rules, in this thread.

    For analysis that crosses a rule's boundary on purpose, such as
    `flc_blocks.stability_region` sweeping k1 through 0; everywhere else the
    run-time parameters are checked (`Kernel.check`).

    Examples
    --------
    >>> from flc_blocks import flc, paper_model
    >>> with rules_suspended():
    ...     float(flc(paper_model()).output(0, [], [1.0, 0.0],
    ...                                     params={"k1": -1.0})[0]) != 0
    True
    """
    _RULES.suspended = getattr(_RULES, "suspended", 0) + 1
    try:
        yield
    finally:
        _RULES.suspended -= 1


class _KernelCall:
    """A kernel function (writing into an array) as python-control calls it
    (returning one): the run-time parameters checked by the kernel's rules
    whenever their values change, and a numerical fault named with the
    block, the time and the signal.

    A kernel's own `FloatingPointError` (b(x) vanishing) is re-raised with
    the block and the time; a non-finite result (``what`` = 'output' or
    'derivative', of the signals ``labels``) raises one, rather than letting
    NaN or inf flow on into the diagram and the response.  The array starts
    as NaN, so an entry the kernel forgets to write raises here too.

    A scalar input is taken as a vector of one entry (python-control's own
    calls of a static system, ``sys(3.0)`` and `control.describing_function`,
    pass ``np.asarray(u)``, 0-d for a scalar).

    The kernel's Python functions are built on the first call and not
    pickled (they are closures); an unpickled call builds them again.
    """

    def __init__(self, kernel, index, name, what, labels):
        self.kernel, self.index, self.name = kernel, index, name
        self.what, self.labels = what, list(labels)
        self.names = tuple(kernel.params)
        self._fn = self._checked = self._values = self._p = None

    def __getstate__(self):
        state = self.__dict__.copy()
        for key in ("_fn", "_checked", "_values", "_p"):
            state[key] = None
        return state

    def __call__(self, t, x, u, params):
        defaults = self.kernel.params
        values = tuple([params.get(k, defaults[k]) for k in self.names])
        if values != self._values:
            self._values, self._p = values, np.array(values, dtype=float)
        if values != self._checked and not getattr(_RULES, "suspended", 0):
            self.kernel.check(dict(zip(self.names, values)))
            self._checked = values
        if self._fn is None:
            self._fn = self.kernel.functions(no_jit)[self.index]
        value = np.full(len(self.labels), np.nan)
        u = np.atleast_1d(u)
        try:
            self._fn(t, x, u, self._p, value)
        except OverflowError as err:        # math.exp beyond 1.8e308
            raise FloatingPointError(
                f"block '{self.name}' at t = {t:.6g} s: non-finite "
                f"{self.what} ({err}) from state {list(x)} and input "
                f"{list(u)}") from err
        except FloatingPointError as err:
            raise FloatingPointError(
                f"block '{self.name}' at t = {t:.6g} s: {err.args[0]}"
                + (f" {err.args[1:]}" if len(err.args) > 1 else "")) from err
        bad = ~np.isfinite(value)
        if bad.any():
            k = int(np.argmax(bad))
            raise FloatingPointError(
                f"block '{self.name}' at t = {t:.6g} s: non-finite "
                f"{self.what} of '{self.labels[k]}' ({value[k]}) from state "
                f"{list(x)} and input {list(u)}")
        return value


def _no_update(t, x, u, params):
    """The update of a static system: no states."""
    return np.zeros(0)


def rename(what, own, given, name):
    """A block's signal names with python-control's naming keyword applied.

    Parameters
    ----------
    what : {"inputs", "outputs", "states"}
        The keyword.
    own : list of str
        The block's own names.
    given : None, int, str, list of str or dict
        The caller's value: None keeps ``own``; a list (or, for one signal,
        a str) replaces the names in order; a dict ``{own name: new name}``
        renames some; an int, python-control's count of signals, must equal
        ``len(own)`` and keeps the names.
    name : str
        The block's name, for the error message.

    Returns
    -------
    list of str
        The names, as many as ``own``.

    Examples
    --------
    >>> rename("inputs", ["u", "d"], {"d": "w"}, "plant")
    ['u', 'w']
    """
    own = list(own)
    if given is None:
        return own
    n = len(own)
    if isinstance(given, (int, np.integer)) and not isinstance(given, bool):
        if given != n:
            raise ValueError(f"{what}: '{name}' has {n} {what} {own}, got "
                             f"{given}")
        return own
    if isinstance(given, str):
        given = [given]
    if isinstance(given, dict):
        unknown = sorted(set(given) - set(own), key=str)
        if unknown:
            raise ValueError(f"{what}: '{name}' has no {what} {unknown}; it "
                             f"has {own}")
        names = [given.get(s, s) for s in own]
    else:
        try:
            names = list(given)
        except TypeError:
            raise TypeError(f"{what}: expected a list of names, a dict or "
                            f"a count, got {given!r}") from None
        if len(names) != n:
            raise ValueError(f"{what}: '{name}' has {n} {what} {own}; got "
                             f"{len(names)} names {names}")
    bad = [s for s in names if not isinstance(s, str) or not s or "." in s]
    if bad:
        raise ValueError(f"{what}: names must be non-empty strings without "
                         f"'.', got {bad}")
    if len(set(names)) != n:
        raise ValueError(f"{what}: names must be distinct, got {names}")
    return names


#: python-control's naming keywords and time base, which every factory of
#: the toolbox takes through ``**kwargs`` (as `control.nlsys` does).
NAMING = ("inputs", "outputs", "states", "dt")


def naming_keywords(factory, kwargs):
    """python-control's naming keywords and time base among a factory's
    ``**kwargs``: ``inputs``, ``outputs``, ``states`` (the singular
    ``input=``, ``output=``, ``state=`` too, as `control.nlsys` takes them)
    and ``dt``; any other keyword is a TypeError naming the factory.

    Parameters
    ----------
    factory : str
        The factory's name, for errors.
    kwargs : dict
        What the factory got as ``**kwargs``.

    Returns
    -------
    dict
        ``inputs``, ``outputs``, ``states`` (None where not given) and
        ``dt`` (0 where not given).

    Examples
    --------
    >>> naming_keywords("gain", {"input": "w"})
    {'inputs': 'w', 'outputs': None, 'states': None, 'dt': 0}
    >>> naming_keywords("gain", {"gian": 2})
    Traceback (most recent call last):
    ...
    TypeError: gain: unexpected keyword argument(s) ['gian']
    """
    kwargs = dict(kwargs)
    for singular in ("input", "output", "state"):
        if singular in kwargs:
            if singular + "s" in kwargs:
                raise TypeError(f"{factory}: conflicting keywords "
                                f"'{singular}' and '{singular}s'")
            kwargs[singular + "s"] = kwargs.pop(singular)
    unknown = sorted(set(kwargs) - set(NAMING))
    if unknown:
        raise TypeError(f"{factory}: unexpected keyword argument(s) "
                        f"{unknown}")
    return {"inputs": kwargs.get("inputs"), "outputs": kwargs.get("outputs"),
            "states": kwargs.get("states"), "dt": kwargs.get("dt", 0)}


def naming(factory, kwargs, name, *, inputs, outputs, states=()):
    """The signal names and time base of a block from its factory's
    ``**kwargs`` (`naming_keywords`): the names given over the block's own
    (`rename`).

    Parameters
    ----------
    factory : str
        The factory's name, for errors.
    kwargs : dict
        What the factory got as ``**kwargs``.
    name : str
        The block's name.
    inputs, outputs, states : list of str
        The block's own signal names.

    Returns
    -------
    dict
        ``inputs``, ``outputs``, ``states`` and ``dt``, for `block`.

    Examples
    --------
    >>> naming("gain", {"input": "w", "dt": 0.1}, "g", inputs=["u"],
    ...        outputs=["y"])
    {'inputs': ['w'], 'outputs': ['y'], 'states': [], 'dt': 0.1}
    """
    given = naming_keywords(factory, kwargs)
    return {"inputs": rename("inputs", inputs, given["inputs"], name),
            "outputs": rename("outputs", outputs, given["outputs"], name),
            "states": rename("states", list(states), given["states"], name),
            "dt": given["dt"]}


def moved_to_params(factory, kwargs, params, names, args=(), convert=None):
    """Take the 0.1 spellings of a factory's parameters out of its
    arguments into ``params``, with one DeprecationWarning naming the new
    call.

    Parameters
    ----------
    factory : str
        The factory's name.
    kwargs : dict
        Its ``**kwargs``, from which the old keywords are removed.
    params : dict or None
        Its ``params=``; the old values join it (``params`` wins).
    names : sequence of str
        The old keywords, in the order they had as positional arguments.
    args : tuple
        The old positional arguments (its ``*args``).
    convert : dict, optional
        Old keyword -> function of its value giving parameters by name (for
        the old ``gains=`` sequences and ``l=`` pairs).

    Returns
    -------
    dict or None
        The parameters.
    """
    if len(args) > len(names):
        raise TypeError(f"{factory}: takes at most {len(names)} positional "
                        f"parameter(s) after its required ones (deprecated: "
                        f"give them in params=), got {len(args)}")
    old = dict(zip(names, args))
    for key in list(kwargs):
        if key in names or key in (convert or {}):
            if key in old:
                raise TypeError(f"{factory}: got {key!r} twice")
            old[key] = kwargs.pop(key)
    old = {k: v for k, v in old.items() if v is not None}
    if not old:
        return params
    new = {}
    for key, value in old.items():
        new |= convert[key](value) if convert and key in convert else \
            {key: value}
    shown = ", ".join(f"{k!r}: {v!r}" for k, v in new.items())
    deprecated(f"{factory}({', '.join(f'{k}=' for k in old)}...)",
               f"{factory}(..., params={{{shown}}})")
    return new | dict(params or {})


def moved_to(factory, kwargs, keyword, names, given):
    """Take the 0.1 keywords ``names`` of a factory out of ``kwargs`` into
    the dict of its keyword ``keyword`` (``initial=``, ``guards=``), with
    one DeprecationWarning naming the new call.

    Returns
    -------
    dict
        ``given`` (or {}) with the old values under it.
    """
    old = {k: kwargs.pop(k) for k in names if k in kwargs}
    old = {k: v for k, v in old.items() if v is not None}
    if old:
        deprecated(f"{factory}({', '.join(f'{k}=' for k in old)}...)",
                   f"{factory}(..., {keyword}={{"
                   f"{', '.join(f'{k!r}: ...' for k in old)}}})")
    if given is not None and not isinstance(given, dict):
        raise TypeError(f"{keyword}: expected a dict, got "
                        f"{type(given).__name__}")
    given = dict(given or {})
    unknown = sorted(set(given) - set(names))
    if unknown:
        raise ValueError(f"{keyword}: {factory} takes {list(names)}, got "
                         f"{unknown}")
    return old | given


def _known(what, names, kernel, name):
    """Every name in ``names`` is a parameter of ``kernel``."""
    unknown = sorted(set(names) - set(kernel.params), key=str)
    if unknown:
        raise ValueError(f"{what}: '{name}' has no parameter(s) {unknown}; "
                         f"it has {list(kernel.params)}")


def _with_params(kernel, params, name):
    """The kernel with ``params`` (python-control's keyword) over its own,
    checked by its rules."""
    params = check_params_dict(params)
    if not params:
        kernel.check(kernel.params)
        return kernel
    _known("params", params, kernel, name)
    kernel = replace(kernel, params=kernel.params | {
        k: check(k, v) for k, v in params.items()})
    kernel.check(kernel.params)
    return kernel


def block(kernel, *, inputs, outputs, states=(), name, params=None, dt=0):
    """Wrap a kernel as a `control.NonlinearIOSystem` with named signals.

    Parameters
    ----------
    kernel : Kernel
        The block's equations.
    inputs, outputs, states : list of str
        Signal names (no states for a static block).
    name : str
        The block's name in a diagram.
    params : dict, optional
        Values overriding the kernel's parameters by name, checked by the
        kernel's rules (`Kernel.check`).
    dt : float, True or None
        The time base as python-control names it: 0 or None the continuous
        block, h > 0 its discrete realization by `discretize`, True the
        discrete one with a unit step (module notes).

    Returns
    -------
    control.NonlinearIOSystem
        With the kernel as its attribute ``kernel``, its run-time parameters
        checked by the kernel's rules.

    Examples
    --------
    A gain y = k u, its one equation writing into the array it is given:

    >>> def make(jit):
    ...     @jit
    ...     def output(t, x, u, p, y):
    ...         y[0] = p[0] * u[0]
    ...     return None, output
    >>> gain = block(Kernel(make, params={"k": 2.0}), inputs=["a"],
    ...              outputs=["b"], name="gain")
    >>> gain.output(0.0, [], [1.5]).tolist()
    [3.0]
    """
    if not isinstance(kernel, Kernel):
        raise TypeError(f"kernel: expected a flc_blocks.Kernel, got "
                        f"{type(kernel).__name__}")
    dt = check_dt(dt)
    kernel = _with_params(kernel, params, name)
    states = list(states or ())
    update, output, _ = kernel.functions(no_jit)
    if (update is None) != (not states):
        raise ValueError(f"states: block '{name}' has {len(states)} states "
                         f"but its kernel "
                         f"{'no' if update is None else 'an'} update")
    outfcn = _KernelCall(kernel, 1, name, "output", outputs)
    updfcn = None if update is None else \
        _KernelCall(kernel, 0, name, "derivative", states)
    sys = as_block(ct.nlsys(updfcn, outfcn, inputs=list(inputs),
                            outputs=list(outputs), states=states or None,
                            name=name, params=dict(kernel.params),
                            dt=0 if states else None), kernel)
    picklable(sys)
    return discretize(sys, dt) if dt else sys


class Block(ct.NonlinearIOSystem):
    """A `control.NonlinearIOSystem` whose equations are a `Kernel`
    (``kernel``): what `block` and every factory of the toolbox return,
    and what the fast simulator fuses without calling back into Python.
    Made by `block` (or `as_block`), not by calling the class.

    Examples
    --------
    >>> from flc_blocks import flc, paper_model
    >>> law = flc(paper_model())
    >>> isinstance(law, Block), list(law.kernel.params)
    (True, ['k1', 'k2'])
    """

    kernel = None

    def __init__(self):
        raise TypeError("Block: made by flc_blocks.block(kernel, ...)")


def as_block(sys, kernel):
    """``sys``, a `control.NonlinearIOSystem` built from ``kernel``'s
    functions, as a `Block` carrying it."""
    sys.__class__ = Block
    sys.kernel = kernel
    return sys


def _renamed_x0(x0, back, *state):
    """``x0`` of the old names."""
    *x, params = state
    return x0(*x, {back.get(k, k): v for k, v in params.items()})


def rename_params(sys, mapping):
    """A block of `block` with its parameters renamed, equations unchanged.

    Parameters are shared by name in a diagram (python-control's are not
    namespaced), so two copies of a block with different values need
    different names: the SLDO of a second disturbed channel, for one
    (`flc_blocks.sldo`).  The kernel reads ``p`` by position, so only the
    names change; the declared rules (`flc_blocks.parameters`) know the new
    names, and the initial state sees the old ones.  A kernel's own
    ``validate`` gets the new names: it must read only names that stay
    (the observers' rows, named by their channel already).

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        A block made by `block` (it has ``kernel``), continuous.
    mapping : dict
        Old name -> new name; names not in it are kept.

    Returns
    -------
    control.NonlinearIOSystem
        The block with the renamed parameters, its values kept.

    Examples
    --------
    >>> from flc_blocks.sldo import conventional_law
    >>> law = rename_params(conventional_law(), {"eta": "eta_2"})
    >>> law.params
    {'eta_2': 10.0, 'l1': 5.0}
    >>> law.output(0, [], [1.0, 0.5], params={"eta_2": 2.0}).tolist()
    [2.0, 2.1]
    """
    if not isinstance(sys, Block) or sys.isdtime(strict=True):
        raise TypeError(f"sys: rename_params needs a continuous block made "
                        f"by flc_blocks.block, got '{sys.name}'")
    kernel = sys.kernel
    _known("mapping", mapping, kernel, sys.name)
    back = {mapping.get(k, k): k for k in kernel.params}
    if len(back) != len(kernel.params):
        raise ValueError(f"mapping: two parameters of '{sys.name}' would "
                         f"share a name")
    renamed = replace(
        kernel, params={mapping.get(k, k): v for k, v in
                        kernel.params.items()},
        x0=kernel.x0 and partial(_renamed_x0, kernel.x0, back))
    return block(renamed, inputs=sys.input_labels, outputs=sys.output_labels,
                 states=sys.state_labels, name=sys.name)


def rk4_step(rates, data, t, x, ub, uc, p, h, w, k, xs, xn):
    """One classical Runge-Kutta step of :math:`x' = f(t, x, u)`.

    .. math:: k_1 = f(t, x, u_a), \\quad k_2 = f(t + h/2, x + h k_1/2, u_b),
              \\quad k_3 = f(t + h/2, x + h k_2/2, u_b),

    .. math:: k_4 = f(t + h, x + h k_3, u_c), \\qquad
              x_n = x + \\frac{h}{6} (k_1 + 2 k_2 + 2 k_3 + k_4)

    The one definition of the step: `discretize`'s realizations and every
    program of `flc_blocks.simulation` (compiled by numba, or run as plain
    Python) take it, and it is written in the subset those and a C
    translation share (scalar arithmetic, loops, array indexing).

    Parameters
    ----------
    rates : callable
        ``rates(data, t, x, u, p, w, dx)`` writes :math:`f(t, x, u)` into
        ``dx`` (``data``, ``p`` and the work vector ``w`` passed through).
    data, p, w
        Passed to ``rates``.
    t, h : float
        The time and the step.
    x : ndarray, shape (n,)
        The state at t.
    ub, uc : ndarray
        The inputs at t + h/2 and t + h.
    k : ndarray, shape (4 n,)
        The stages; on entry ``k[0:n]`` holds :math:`k_1`.
    xs : ndarray, shape (n,)
        Scratch.
    xn : ndarray, shape (n,)
        Receives the new state.
    """
    n = x.size
    for s in range(1, 4):
        c = h if s == 3 else h / 2
        for j in range(n):
            xs[j] = x[j] + c * k[(s - 1) * n + j]
        rates(data, t + c, xs, uc if s == 3 else ub, p, w,
              k[s * n:(s + 1) * n])
    for j in range(n):
        xn[j] = x[j] + h / 6 * (k[j] + 2 * k[n + j] + 2 * k[2 * n + j]
                                + k[3 * n + j])


def _held(sys, data, t, x, u, p, w, dx):
    dx[:] = sys._rhs(t, x, u)


class _Discrete:
    """python-control's update and output of `discretize`'s result."""

    def __init__(self, sys, step):
        self.sys, self.step = sys, step

    def update(self, t, x, u, params):
        self.sys._update_params(params)
        x = np.asarray(x, dtype=float).reshape(-1)
        u = np.asarray(u, dtype=float).reshape(-1)
        n = x.size
        k, xs, xn = np.empty(4 * n), np.empty(n), np.empty(n)
        rates = partial(_held, self.sys)
        rates(None, t, x, u, None, None, k[0:n])
        rk4_step(rates, None, t, x, u, u, None, self.step, None, k, xs, xn)
        return xn

    def output(self, t, x, u, params):
        self.sys._update_params(params)
        return self.sys._out(t, x, u)


def discretize(sys, dt):
    """Discrete realization of a continuous system with sample time ``dt``.

    .. math:: x_{k+1} = \\mathrm{RK4}_{dt}(x_k;\\ u_k \\text{ held}), \\qquad
              y_k = g(x_k, u_k)

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        A continuous block or diagram (or a static one, dt None).
    dt : float or True
        The sample time h > 0; True (python-control's unspecified period)
        steps by 1 and gives a system with ``dt = True``.

    Returns
    -------
    control.NonlinearIOSystem
        With the names of inputs, outputs, states and parameters of ``sys``,
        which it keeps as ``.continuous`` (a `Discrete`).

    Examples
    --------
    >>> from flc_blocks import paper_model, plant
    >>> p = discretize(plant(paper_model()), 0.001)
    >>> p.dt, p.state_labels
    (0.001, ['x1', 'x2'])
    """
    dt = check_dt(dt)
    if dt == 0:
        raise ValueError("dt: discretize needs a sample time dt > 0 or True")
    if sys.isdtime(strict=True):
        raise ValueError(f"sys: '{sys.name}' is already discrete "
                         f"(dt = {sys.dt})")
    step = _Discrete(sys, 1.0 if dt is True else dt)
    dsys = ct.nlsys(step.update if sys.nstates else None, step.output,
                    inputs=sys.input_labels, outputs=sys.output_labels,
                    states=sys.state_labels if sys.nstates else None,
                    name=sys.name, params=dict(sys.params), dt=dt)
    dsys.__class__ = Discrete
    dsys.continuous = sys
    return picklable(dsys)


class Discrete(ct.NonlinearIOSystem):
    """The discrete realization `discretize` makes of a continuous system
    (``continuous``): a `control.NonlinearIOSystem` stepping it by RK4.
    Made by `discretize`, not by calling the class.

    Examples
    --------
    >>> from flc_blocks import paper_model, plant
    >>> p = discretize(plant(paper_model()), 0.01)
    >>> isinstance(p, Discrete), p.continuous.name
    (True, 'plant')
    """

    continuous = None

    def __init__(self):
        raise TypeError("Discrete: made by flc_blocks.discretize(sys, dt)")


class _Rhs:
    """What python-control's interconnect stores as its update/output."""

    def __init__(self, sys, method):
        self.sys, self.method = sys, method

    def __call__(self, t, x, u, params):
        self.sys._update_params(params)
        return getattr(self.sys, self.method)(t, x, u)


class _Linear:
    """What python-control's StateSpace stores: A x + B u or C x + D u."""

    def __init__(self, sys, output):
        self.sys, self.output = sys, output

    def __call__(self, t, x, u, params):
        s = self.sys
        if self.output:
            return s.C @ np.atleast_1d(x) + s.D @ np.atleast_1d(u)
        return s.A @ np.atleast_1d(x) + s.B @ np.atleast_1d(u)


def _is_local(fn, owner):
    return getattr(fn, "__qualname__", "").startswith(owner + ".__init__.")


def picklable(sys):
    """Make a system and its subsystems picklable, in place.

    python-control stores closures in its systems (the update and output of
    `control.StateSpace`, `control.InterconnectedSystem` and of a static
    `control.NonlinearIOSystem`), which `pickle` refuses; each is replaced by
    a small picklable object computing the same.  The toolbox's factories
    call it; call it on a diagram you wire yourself with
    `control.interconnect` before pickling it (functions you wrote must be
    module-level ones).

    Parameters
    ----------
    sys : control.InputOutputSystem
        Any system.

    Returns
    -------
    control.InputOutputSystem
        ``sys`` itself.

    Examples
    --------
    >>> import pickle
    >>> import control as ct
    >>> sj = picklable(ct.summing_junction(["a", "-b"], "c"))
    >>> pickle.loads(pickle.dumps(sj)).output(0, [], [2.0, 0.5]).tolist()
    [1.5]
    """
    if isinstance(sys, ct.InterconnectedSystem):
        for sub in sys.syslist:
            picklable(sub)
    if isinstance(sys, ct.StateSpace):
        sys.updfcn, sys.outfcn = _Linear(sys, False), _Linear(sys, True)
    elif isinstance(sys, ct.InterconnectedSystem):
        if _is_local(sys.updfcn, "InterconnectedSystem"):
            sys.updfcn = _Rhs(sys, "_rhs")
        if _is_local(sys.outfcn, "InterconnectedSystem"):
            sys.outfcn = _Rhs(sys, "_out")
    elif isinstance(sys, ct.NonlinearIOSystem):
        if _is_local(sys.updfcn, "NonlinearIOSystem"):
            sys.updfcn = _no_update
    return sys


def initial_state(sys, *values, **states):
    """Initial state of a block or diagram when the plant starts at the
    values given, its other states at 0.

    The plant's initial state is given by position, ``initial_state(loop,
    1.0, 1.0)`` for :math:`(x_1, x_2)`, by name, ``initial_state(loop,
    x3=0.2)``, or both, ``initial_state(loop, 0.5, x3=0.2)``; every state
    not given starts at 0 ("from rest" in docs/nth_order.md), so at least
    one value is required.  Each block places its own states from them (the
    BNDO so that dhat(0) = 0, docs/deviations.md, 'BNDO initial state'; the
    learner at its documented initial values, 'Learner initial values');
    interconnects concatenate their blocks' states in python-control's
    order.

    Parameters
    ----------
    sys : control.InputOutputSystem
        A block or a diagram of blocks (a closed loop).
    *values : float
        :math:`x_1, x_2, \\dots` of the plant, at most its n.
    **states : float
        ``x<i>=value``: a state by name (one not also given by position).

    Returns
    -------
    ndarray
        The state vector, in the order of ``sys.state_labels``.

    Raises
    ------
    ValueError
        A state given twice, a value not finite, or more values than the
        plant has states.
    TypeError
        A keyword that is not a state ``x<i>``, or a value that is not a
        real number.

    Warns
    -----
    DeprecationWarning
        With no value: the plant starts at the paper's :math:`x(0) = (1, 1)`
        (the others at 0), as flc_blocks 0.1 did.

    Examples
    --------
    >>> from flc_blocks import bndo, closed_loop, dc_motor, paper_model
    >>> initial_state(bndo(paper_model()), 1.0, 1.0).tolist()   # -l1 x1
    [-5.0]
    >>> initial_state(closed_loop("flc-bndo"), 1.0, 1.0).tolist()
    [1.0, 1.0, -5.0]
    >>> initial_state(closed_loop("flc", dc_motor()), 0.1).tolist()
    [0.1, 0.0, 0.0]
    >>> initial_state(closed_loop("flc", dc_motor()), x3=2.0).tolist()
    [0.0, 0.0, 2.0]
    """
    return _initial(sys, _plant_start(values, states))


def _plant_start(values, states):
    """The plant's initial values x1, ..., xk (k the highest given), those
    not given 0, by `initial_state`'s rule."""
    given = dict(enumerate(values, start=1))
    for key, value in states.items():
        match = re.fullmatch(r"x([1-9][0-9]*)", key)
        if match is None:
            raise TypeError(f"initial_state: unexpected keyword {key!r}; "
                            "the plant's states are given by position or "
                            "as x1=..., x2=..., ...")
        i = int(match[1])
        if i in given:
            raise ValueError(f"initial_state: x{i} is given twice, by "
                             f"position and as x{i}=...; give each state "
                             "once (those not given start at 0)")
        given[i] = value
    if not given:
        deprecated("initial_state(loop) with no value",
                   "initial_state(loop, 1.0, 1.0) for the paper's x(0) = "
                   "(1, 1) (the states not given start at 0)")
        given = {1: 1.0, 2: 1.0}
    return tuple(check_finite(f"x{i}", given.get(i, 0.0))
                 for i in range(1, max(given) + 1))


def _initial(sys, x):
    """`initial_state` of ``sys`` for the plant's values ``x``."""
    if hasattr(sys, "continuous"):
        return _initial(sys.continuous, x)
    if hasattr(sys, "kernel"):
        if sys.kernel.x0 is None:
            return np.zeros(sys.nstates)
        return np.asarray(sys.kernel.x0(*x, sys.params), dtype=float)
    if isinstance(sys, ct.InterconnectedSystem):
        parts = [_initial(s, x) for s in sys.syslist]
        return np.concatenate(parts) if parts else np.zeros(0)
    return np.zeros(sys.nstates)
