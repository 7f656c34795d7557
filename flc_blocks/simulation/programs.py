"""A system's program: generated once, made runnable by its tier, run in
chunks.

`program` gives the program of a system, bound to its parameter packer:
generated (`flc_blocks.simulation.codegen`) on the system's first run and
remembered for it (a `weakref.WeakKeyDictionary`: nothing is attached to
the system); systems of one structure share one `Program` (its
fingerprint, `flc_blocks.simulation.cache`).  A program runs in one of
three tiers, all from the same run loop (`flc_blocks.simulation.loop`)
and giving the same numbers: ``"fused"`` (its generated source compiled),
``"tables"`` (the table interpreter, `flc_blocks.simulation.tables`,
compiled once for every program: a new structure compiles only its new
kernels) and ``"python"`` (the same source as plain Python).
`Program.tier_for` is the rule of docs/simulation.md, 'Tiers', where it is
stated.

A run goes in chunks of samples, each one call of the compiled loop that
returns to Python (`CHUNK_WORK`, a fraction of a second): between them a
pending Ctrl-C raises `KeyboardInterrupt` and a batch's stop event ends
the run.  The state carries over exactly, so the chunks do not change a
number; a chunk that stops on a fault is stepped again from its first
sample (the step rule's retry), and the chunks are the same ranges on
every tier, so neither does which tier runs.
"""

import sys
import threading
import time
import warnings
import weakref
from dataclasses import dataclass

import numpy as np
import control as ct

from ..validation import FlcBlocksWarning
from .codegen import generate
from .flatten import schedule
from .loop import ODE
from . import cache as _cache
from . import tables as _tables

__all__ = ["program", "program_info", "Program", "PROMOTE_AFTER",
           "CHUNK_WORK"]

numba = _cache.numba

#: (fingerprint, compiled) -> Program, shared by the systems of a structure
PROGRAMS = {}
#: system -> {(compiled, tier): Bound}
_BOUND = weakref.WeakKeyDictionary()
_LOCK = threading.Lock()

#: seconds a program runs from tables in a process before its fused
#: program is compiled (about what compiling it costs)
PROMOTE_AFTER = 2.0
#: fused programs this process has compiled (not loaded): from the second
#: new structure on, the table interpreter is worth its compile
COMPILED = [0]
#: floats of work between two returns to Python: steps times (states +
#: work vector), a thousand times fewer with Python callbacks; about
#: 0.005-0.015 s of a fused run on an idle core, eight times that from
#: tables, far less than the 0.5 s a Ctrl-C may wait
CHUNK_WORK = 2 ** 19
#: what a run raises at a numerical fault: a block's guard
#: (FloatingPointError), a division by zero, and in plain Python `math`'s
#: overflow (compiled, math.exp gives inf, which the run loop's check finds)
FAULTS = (FloatingPointError, ZeroDivisionError, OverflowError)


class Interrupted(Exception):
    """A run ended by its batch's stop event."""


class Stiff(Exception):
    """The step rule found a system too stiff for RK4 (its warning)."""


class Program:
    """The program of one structure (module docstring).

    ``inlined`` says whether its kernels are inlined into their shared
    functions, ``why`` (when not) numba's reason; ``python_because`` why
    a compiled request runs as plain Python (numba cannot compile a
    kernel), or None.
    """

    def __init__(self, source, builder, fingerprint, compiled, table, mode,
                 nwork, names=None):
        self.source, self.fingerprint = source, fingerprint
        self.compiled, self.table, self.mode = compiled, table, mode
        self.nwork, self.names = nwork, names or {}
        self._builder = builder
        self._runs = {}             # tier -> run
        self.origin, self.seconds = None, None
        self.inlined, self.why = compiled, None
        self.python_because = None
        self.table_seconds = 0.0    # run from tables in this process
        self._lock = threading.RLock()

    def tier_for(self, tier=None):
        """The tier a run asking for ``tier`` gets (None: the rule)."""
        if not self.compiled or self.python_because:
            return "python"
        if self.table is None:
            return "fused"
        if tier is not None:
            return tier
        if "fused" in self._runs or _cache.on_disk(self.fingerprint) \
                or self.table_seconds > PROMOTE_AFTER:
            return "fused"
        return "tables" if COMPILED[0] or _cache.interpreter_ready() \
            else "fused"

    def ready(self, tier=None):
        """The ``run`` of the tier `tier_for` gives, made runnable."""
        with self._lock:
            want = self.tier_for(tier)
            if want not in self._runs:
                start = time.perf_counter()
                made = self._make(want)
                self.seconds = time.perf_counter() - start
                want = self.tier_for(tier)      # python after NotCompiled
                self._runs[want] = made
            return want, self._runs[want]

    def _make(self, tier):
        if tier == "python":
            ns = _cache.namespace(self._builder, self.source, False)
            exec(compile(self.source, "<flc_blocks fused>", "exec"), ns)
            self.origin = "python"
            return _quiet(ns["run"])
        try:
            try:
                ns = _cache.namespace(self._builder, self.source, True,
                                          names=self.names)
                return self._compiled(tier, ns)
            except (KeyError, _cache.NotCompiled,
                    numba.core.errors.NumbaError) as err:
                # a limit of numba's inliner: the kernels called instead
                self.inlined, self.why = False, _cache._first_line(err)
                ns = _cache.namespace(self._builder, self.source, True,
                                          inline=False, names=self.names)
                return self._compiled(tier, ns)
        except _cache.NotCompiled as err:
            self.python_because = str(err)
            warnings.warn(
                f"simulate: {err}; the diagram runs as plain Python, as "
                "with compile=False (far slower)", FlcBlocksWarning,
                stacklevel=outside())
            return self._make("python")

    def _compiled(self, tier, ns):
        if tier == "fused":
            run, loaded = _cache.compile_run(self.source, ns,
                                                 self.fingerprint)
            self.origin = "disk cache" if loaded else "compiled"
            COMPILED[0] += not loaded and self.table is not None
            return run
        tab, mode, dt = self.table
        functions = {kind: [ns[getattr(leaf, kind)] for k, leaf in
                            tab.kernels if k == kind]
                     for kind in ("out", "upd", "both")}
        lists = _cache.function_lists(functions)
        interpret = _cache.interpreter().interpret
        ops, ny = (tab.signals, tab.outputs, tab.updates), len(tab.outputs)
        loaded = [getattr(fn, "stats", None) for fn in
                  (interpret, *sum(functions.values(), []))]
        self.origin = "disk cache" if all(
            stats and stats.cache_hits for stats in loaded) else "compiled"

        def run(T, U, x, p, i0, i1, substeps, hold, sel, Y, X, D, info,
                opts):
            work = np.empty(_tables.work_size(p.size, x.size, tab.nwork,
                                              ny, U.shape[0]))
            interpret(T, U, x, p, i0, i1, substeps, hold, sel, Y, X, D, info,
                      opts, mode, dt, ops, tab.idx, tab.val, tab.nl,
                      tab.nwork, ny, work, *lists)
        return run

    def chunks(self, x, i0, i1, steps, stop):
        """Sample ranges of at most `CHUNK_WORK` floats of work, the same
        on every tier."""
        width = max(1, int(x.size) + self.nwork)
        if self._builder.foreign:
            width *= 1000           # Python callbacks at every evaluation
        per = max(1, CHUNK_WORK // (width * max(1, steps)))
        for a in range(i0, i1, per):
            if stop is not None and stop.is_set():
                raise Interrupted
            yield a, min(i1, a + per)


def outside():
    """The stack level of the first caller outside flc_blocks (where a
    warning points)."""
    frame, level = sys._getframe(1), 1
    while frame is not None and frame.f_globals.get(
            "__name__", "").startswith("flc_blocks"):
        frame, level = frame.f_back, level + 1
    return level


def _quiet(run):
    """The plain-Python ``run`` without numpy's overflow and invalid-value
    warnings, which the compiled tiers do not give: every step's states and
    outputs are checked for finiteness, and a non-finite one raises
    FloatingPointError with its time and name, in every tier."""
    def quiet(*args):
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            return run(*args)
    return quiet


@dataclass
class Bound:
    """A program together with one system and its parameter packer."""
    program: Program
    sys: object
    packer: object
    foreign: tuple = ()     # names of the foreign leaves
    tier: str | None = None     # "tables" or "fused": asked for by the user

    @property
    def compiled(self):
        return self.program.tier_for(self.tier) != "python"

    def pack(self, params):
        """The parameter floats and the foreign leaves' parameter dicts."""
        if params is not None and not isinstance(params, dict):
            raise TypeError(f"params: expected a dict, got "
                            f"{type(params).__name__}")
        ctx = {}
        p = np.array(self.packer(params or {}, ctx), dtype=float)
        return p, ctx

    def execute(self, T, U, x, packed, i0, i1, substeps, hold, sel, Y, X,
                opts, stop=None, D=None, retry=None, span=None):
        """Run samples ``i0 <= i < i1`` from the state ``x`` (advanced in
        place), in chunks; return ``(samples done, error)``.

        ``retry``, a default step rule (`flc_blocks.simulation.step.Rule`):
        a chunk that stops on a fault is stepped again sample by sample
        from its first, the rule's step chosen at each; where the rule finds
        the system stiff there, ``(sample, Stiff(its text))`` with ``x`` the
        state at that sample."""
        prog = self.program
        tier, run = prog.ready(self.tier)
        steps = 1
        if prog.mode == ODE and D is None and T.size > 1:
            span = np.max(np.diff(T)) if span is None else span
            steps = max(substeps, int(np.ceil(span / opts[0])))
        info = np.array([i0, 0, -1], dtype=np.int64)
        D = np.empty((x.size, 0)) if D is None else D
        p = packed[0]
        _cache.FOREIGN.ctx = packed[1]
        start = time.perf_counter()
        fault = None
        try:
            for a, b in prog.chunks(x, i0, i1, steps, stop):
                saved = x.copy() if retry is not None else None
                try:
                    run(T, U, x, p, a, b, substeps, hold, sel, Y, X, D, info,
                        opts)
                except FAULTS as err:
                    fault = err
                if (fault is None and not info[1]) or retry is None \
                        or retry.forced:
                    if fault is not None or info[1]:
                        break
                    continue
                x[:], info[:], fault = saved, (a, 0, -1), None
                for s in range(a, b):
                    step, stiff = retry.again(T[s], x, U[:, s], self.trial(
                        T, U, packed, s, substeps, hold))
                    if stiff is not None:
                        return s, Stiff(stiff)
                    opts[0] = step
                    try:
                        run(T, U, x, p, s, s + 1, substeps, hold, sel, Y, X,
                            D, info, opts)
                    except FAULTS as err:
                        fault = err
                    if fault is not None or info[1]:
                        break
                break
        finally:
            if tier == "tables":
                prog.table_seconds += time.perf_counter() - start
        error = None
        if fault is not None:
            what = f"a value is not finite ({fault})" if isinstance(
                fault, OverflowError) else fault
            error = FloatingPointError(
                f"'{self.sys.name}' at t = "
                f"{T[min(info[0], T.size - 1)]:.6g} s: {what}")
            error.__cause__ = fault
        elif info[1]:
            kind, labels = (("state", self.sys.state_labels) if info[1] == 1
                            else ("output", self.sys.output_labels))
            error = FloatingPointError(
                f"simulate: {kind} '{labels[info[2]]}' of '{self.sys.name}' "
                f"is not finite at t = {T[info[0]]:.6g} s")
        return int(info[0]), error

    def trial(self, T, U, packed, s, substeps, hold):
        """``f(h, x)``: the state after sample s's interval from the state
        x in steps of at most h (a copy; None at a fault), for the step
        rule (`flc_blocks.simulation.step.Rule.settle`)."""
        _, run = self.program.ready(self.tier)
        nx = self.sys.nstates
        sel, info = np.zeros(0, dtype=np.int64), np.zeros(3, dtype=np.int64)
        Y, X, D = np.empty((0, T.size)), np.empty((nx, 0)), np.empty((nx, 0))
        p, ctx = packed

        def f(h, x):
            y = x.copy()
            _cache.FOREIGN.ctx = ctx
            try:
                run(T, U, y, p, s, s + 1, substeps, hold, sel, Y, X, D,
                    info, np.array([h]))
            except FAULTS:
                return None
            ok = not info[1] and np.all(np.isfinite(y))
            info[1] = 0
            return y if ok else None
        return f

    def probe(self, T, X, U, packed, sel):
        """The outputs ``sel`` and the state derivatives at the states
        ``X`` (columns at the times ``T``, inputs ``U``), by the program's
        own run loop: ``(Y, D, columns done, error)``."""
        m = T.size
        Y, D = np.empty((sel.size, m)), np.empty((X.shape[0], m))
        done, error = self.execute(
            np.ascontiguousarray(T, dtype=float), np.ascontiguousarray(U),
            np.empty(X.shape[0]), packed, 0, m, 1, 1, sel, Y,
            np.ascontiguousarray(X), np.array([np.inf]), D=D)
        return Y, D, done, error

    def rates(self, packed):
        """``f(t, x, u)``: the state derivative at one point, by one call
        of the compiled run loop's probe (the solver path's right-hand
        side, `flc_blocks.simulation.ivp`)."""
        tier, run = self.program.ready(self.tier)
        nx, nu = self.sys.nstates, self.sys.ninputs
        T, U = np.zeros(1), np.zeros((nu, 1))
        X, D, Y = np.zeros((nx, 1)), np.zeros((nx, 1)), np.empty((0, 1))
        x, info = np.empty(nx), np.zeros(3, dtype=np.int64)
        sel, opts = np.zeros(0, dtype=np.int64), np.array([np.inf])
        p, ctx = packed

        def f(t, state, u):
            T[0], X[:, 0], U[:, 0], info[1] = t, state, u, 0
            _cache.FOREIGN.ctx = ctx
            run(T, U, x, p, 0, 1, 1, 1, sel, Y, X, D, info, opts)
            return D[:, 0].copy()
        return f


def _compiled_flag(compile):
    """(compiled, tier) of a ``compile`` argument (`simulate`)."""
    if compile in ("tables", "fused"):
        return _compiled_flag(True)[0], compile
    if compile is None:
        return numba is not None, None
    if compile is True or compile is False:
        if compile and numba is None:
            raise ImportError("compile=True needs numba: pip install "
                              "'flc_blocks[fast]'")
        return compile, None
    raise TypeError(f"compile: expected True, False, None, 'tables' or "
                    f"'fused', got {compile!r}")


def program(sys, compile):
    """The program of sys, bound to its parameters (module docstring)."""
    if not isinstance(sys, ct.NonlinearIOSystem):
        raise TypeError(f"sys: expected a control.NonlinearIOSystem, got "
                        f"{type(sys).__name__}")
    compiled, tier = _compiled_flag(compile)
    key = (compiled, tier)
    with _LOCK:
        bound = _BOUND.get(sys, {}).get(key)
    if bound is not None:
        return bound
    source, builder, flat, mode = generate(sys)
    fp = _cache.fingerprint_of(source, builder, compiled)
    with _LOCK:
        prog = PROGRAMS.get((fp, compiled)) if fp else None
        if prog is None:
            table = None
            if compiled and _tables.interpretable(flat):
                table = (_tables.tables(flat, schedule(flat)[0]), mode,
                         float(sys.dt) if hasattr(sys, "continuous")
                         else 0.0)
            prog = Program(source, builder, fp, compiled, table, mode,
                           flat.nwork, {leaf.out[:-4]: leaf.name for leaf
                                        in flat.leaves if leaf.kernel})
            if fp:
                PROGRAMS[(fp, compiled)] = prog
    bound = Bound(prog, sys, flat.pack, tuple(builder.foreign_names), tier)
    if bound.foreign:
        warnings.warn(
            f"simulate: {bound.foreign} in '{sys.name}' have no kernel; "
            "they are called back in Python at every evaluation (4 per RK4 "
            "step), far slower than the compiled blocks", FlcBlocksWarning,
            stacklevel=3)
    with _LOCK:
        _BOUND.setdefault(sys, {})[key] = bound
    return bound


def forget(sys):
    """Drop the programs remembered for ``sys`` (the next run regenerates
    its source and looks its program up again)."""
    with _LOCK:
        _BOUND.pop(sys, None)


def program_info(sys, compile=None):
    """Which program runs a system, how it was obtained, and its source.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        As for `flc_blocks.simulate`.
    compile : bool or {"tables", "fused"}, optional
        As for `flc_blocks.simulate`.

    Returns
    -------
    dict
        ``tier`` (``"fused"``, ``"tables"`` or ``"python"``: the program
        the next run takes, docs/simulation.md 'Tiers'), ``compiled``
        (bool), ``origin`` (``"compiled"``, ``"disk cache"`` or
        ``"python"``), ``seconds`` (to build, compile or load),
        ``inlined`` (whether the kernels are inlined into their shared
        functions) and ``why`` (numba's reason where they are not, or where
        the program runs as plain Python though compiled was asked for),
        ``fingerprint`` (None for a program compiled in memory only) and
        ``source`` (the generated Python).

    Examples
    --------
    >>> import flc_blocks as fb
    >>> info = fb.program_info(fb.sample(fb.closed_loop("flc"), 0.001),
    ...                        compile=False)
    >>> info["tier"], "def run(" in info["source"]
    ('python', True)
    """
    bound = program(sys, compile)
    prog = bound.program
    tier, _ = prog.ready(bound.tier)
    return {"tier": tier, "compiled": tier != "python",
            "origin": prog.origin, "seconds": prog.seconds,
            "inlined": prog.inlined and tier != "python",
            "why": prog.python_because or prog.why,
            "fingerprint": prog.fingerprint, "source": prog.source}
