"""Compiling programs with numba, and the disk cache that keeps them.

A program (`flc_blocks.simulation.programs`) is identified by a
*fingerprint*: a SHA-256 digest of the generated source, of the code of
every function it calls (each kernel's Python functions, their closures,
bound arguments (``functools.partial``), instances' state and the globals
they use), of how the kernels are compiled, and of the numba version.  Two
systems of the same structure share one program, whatever their parameter
values (parameters are packed at each run, never compiled in).

With numba, sources are imported as modules from files in
``$FLC_BLOCKS_CACHE`` (default ``~/.cache/flc_blocks``) and their
functions compiled with ``cache=True``, so a new process loads what an
earlier one compiled.  Each kernel is compiled once, on its own
(`SHARED`: its functions called on whole arrays at offsets given at run
time, the kernel's code inlined into them), and shared by every program
that uses it; a fused program compiles only its generated glue, inlined
into its ``run``, and the table interpreter (`flc_blocks.simulation.tables`)
is compiled once for every program.  Every compile runs inside
`flc_blocks.simulation.compat.compiling`.  A program with foreign leaves
(plain Python blocks) has no fingerprint: it is compiled in memory.

A kernel numba cannot inline (a limit of numba's inliner) is compiled
non-inlined, its functions called (`Inlining`); one numba cannot compile
at all makes its program plain Python (`NotCompiled`).
"""

import functools
import hashlib
import importlib.util
import inspect
import os
import re
import sys as _sys
import threading
import types
import warnings
from contextlib import contextmanager, nullcontext
from dataclasses import is_dataclass, fields
from pathlib import Path

import numpy as np

from ..realization import no_jit, scratch, unowned, _compiled_scratch
from .codegen import loop_source
from .compat import compiling
from .loop import MAP, ODE, RK4, STATIC, affine_into, first_nonfinite
from . import tables as _tables

try:
    import numba
    import numba.typed
except ImportError:                         # the fallback: plain Python
    numba = None

__all__ = ["digest", "fingerprint_of", "cache_dir", "namespace",
           "compile_run", "interpreter", "interpreter_ready",
           "function_lists", "NoFingerprint", "NotCompiled", "run_signature"]

_LOCK = threading.RLock()
#: the run loop's mode numbers, as its source names them
MODES = {"STATIC": STATIC, "MAP": MAP, "RK4": RK4, "ODE": ODE}
#: the merged parameters of each foreign leaf for the run of this thread
FOREIGN = threading.local()


class NotCompiled(Exception):
    """numba cannot compile a kernel (its message's first line)."""


class NoFingerprint(Exception):
    """An object whose behaviour cannot be digested."""


def _global_names(code):
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _global_names(const)
    return names


def digest(obj, seen=None):
    """A text that changes whenever the behaviour of obj may change.

    Handles numbers, strings, containers, arrays, modules, code, plain
    functions (code, closure, defaults, the globals they use), numba
    dispatchers, ``functools.partial`` objects (function and bound
    arguments), bound methods, dataclasses and callable instances (their
    class's ``__call__`` and their attributes); raises `NoFingerprint`
    otherwise.
    """
    seen = set() if seen is None else seen
    if obj is None or isinstance(obj, (bool, int, float, complex, str,
                                       bytes, np.generic)):
        return repr(obj)
    if isinstance(obj, (tuple, list, frozenset, set)):
        items = sorted(obj, key=repr) if isinstance(obj, (set, frozenset)) \
            else obj
        return "(" + ",".join(digest(o, seen) for o in items) + ")"
    if isinstance(obj, dict):
        return "{" + ",".join(f"{k!r}:{digest(v, seen)}"
                              for k, v in sorted(obj.items(), key=repr)) + "}"
    if isinstance(obj, np.ndarray):
        return (f"array{obj.dtype}{obj.shape}" + hashlib.sha256(
            np.ascontiguousarray(obj).tobytes()).hexdigest())
    if isinstance(obj, types.ModuleType):
        return "module " + obj.__name__
    if isinstance(obj, types.CodeType):
        return "code" + digest((obj.co_code, obj.co_consts, obj.co_names),
                               seen)
    if isinstance(obj, functools.partial):
        return "partial" + digest((obj.func, obj.args, obj.keywords), seen)
    if isinstance(obj, types.MethodType):
        return "method" + digest((obj.__func__, obj.__self__), seen)
    fn = getattr(obj, "py_func", obj)                  # numba dispatchers
    if isinstance(fn, types.FunctionType):
        if id(fn) in seen:
            return "again " + fn.__qualname__
        seen.add(id(fn))
        cells = []
        for cell in fn.__closure__ or ():
            try:
                cells.append(cell.cell_contents)
            except ValueError:                         # an empty cell
                cells.append("<empty>")
        names = sorted(_global_names(fn.__code__) & set(fn.__globals__))
        return (f"function {fn.__module__}.{fn.__qualname__}" + digest(
            (fn.__code__, cells, fn.__defaults__, fn.__kwdefaults__,
             [(n, fn.__globals__[n]) for n in names]), seen))
    if isinstance(obj, (types.BuiltinFunctionType, np.ufunc, type)):
        return f"builtin {getattr(obj, '__module__', '')}.{obj.__name__}"
    if id(obj) in seen:
        return "again " + type(obj).__qualname__
    if is_dataclass(obj):
        seen.add(id(obj))
        return type(obj).__qualname__ + digest(
            [getattr(obj, f.name) for f in fields(obj)], seen)
    if callable(obj) and (hasattr(obj, "__dict__")
                          or hasattr(type(obj), "__slots__")):
        seen.add(id(obj))
        cls = type(obj)
        state = dict(vars(obj)) if hasattr(obj, "__dict__") else {}
        for name in getattr(cls, "__slots__", ()):
            if hasattr(obj, name):
                state[name] = getattr(obj, name)
        return (f"instance {cls.__module__}.{cls.__qualname__}"
                + digest((cls.__call__, state), seen))
    raise NoFingerprint(type(obj).__name__)


def fingerprint_of(source, b, compiled):
    """The program's fingerprint, or None where it cannot be digested (or
    the program calls foreign leaves back)."""
    if b.foreign:
        return None
    try:
        text = digest([source, sorted(b.python.items()), affine_into,
                       first_nonfinite, _shared.__code__, SHARED, compiled,
                       numba.__version__ if numba else None])
    except NoFingerprint:
        return None
    return hashlib.sha256(text.encode()).hexdigest()


def cache_dir():
    """The disk cache: ``$FLC_BLOCKS_CACHE`` or ``~/.cache/flc_blocks``."""
    return Path(os.environ.get("FLC_BLOCKS_CACHE",
                               Path.home() / ".cache" / "flc_blocks"))


_HELPERS = {}
_KERNELS = {}       # digest of a kernel's functions -> its shared functions

#: a kernel's functions as the fused program calls them: on whole arrays,
#: at offsets (one compiled function per kernel, whatever program, wiring
#: or place in the state vector calls it)
SHARED = '''"""A kernel's functions on whole arrays at offsets (flc_blocks)."""


@_jit
def out(t, x, w, p, y, xa, xb, ua, ub, pa, pb, ya, yb):
    _out(t, x[xa:xb], w[ua:ub], p[pa:pb], y[ya:yb])


@_jit
def upd(t, x, w, p, dx, xa, xb, ua, ub, pa, pb, da, db):
    _upd(t, x[xa:xb], w[ua:ub], p[pa:pb], dx[da:db])


@_jit
def both(t, x, w, p, y, dx, xa, xb, ua, ub, pa, pb, ya, yb):
    _both(t, x[xa:xb], w[ua:ub], p[pa:pb], y[ya:yb], dx[xa:xb])
'''




def _replace_text(path, text):
    """Write ``text`` to ``path`` through a temporary file named for the
    path, the process and the thread (the threads of a batch write a
    program's source and its run-time file side by side), so that a reader
    finds the old file or the new one, never half of one."""
    tmp = path.with_name(
        f"{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _import(name, source, ns):
    """Execute ``source`` as module ``name`` from a file in the cache
    folder (numba's disk cache finds its functions by the module's file
    and name); None when the folder is not writable."""
    folder = cache_dir()
    path = folder / f"{name}.py"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        # the file is the source its name digests; one that is not (cut
        # short by a crash, or written by another version) is replaced
        if not path.exists() or path.read_text() != source:
            _replace_text(path, source)
    except OSError:
        return None
    modname = f"flc_blocks_{name}"
    spec = importlib.util.spec_from_file_location(modname, path)
    module = importlib.util.module_from_spec(spec)
    module.__dict__.update(ns)
    _sys.modules[modname] = module      # numba's cache finds it by name
    spec.loader.exec_module(module)
    return module


def _compiled_module(name, source, ns):
    """``source`` with ``ns`` and ``_jit`` a numba decorator: imported as
    module ``name`` from the cache folder with numba's disk cache
    (`_import`), or, without a name or a writable folder, executed in
    memory without it."""
    module = None if name is None else _import(
        name, source, dict(ns, _jit=numba.njit(cache=True, nogil=True)))
    if module is None:
        # one namespace, the functions' globals (as a module's)
        space = dict(ns, _jit=numba.njit(nogil=True))
        exec(compile(source, "<flc_blocks generated>", "exec"), space)
        module = types.SimpleNamespace(**space)
    return module


def _functions_source(prefix, functions, more=""):
    """The module name ``<prefix>_<digest of the source and numba's
    version>`` and the source of ``functions``, each decorated ``@_jit``,
    then ``more``."""
    source = "import numpy as np\n\n\n@_jit\n" + "\n\n@_jit\n".join(
        inspect.getsource(fn) for fn in functions) + more
    key = hashlib.sha256((source + numba.__version__).encode())
    return f"{prefix}_{key.hexdigest()}", source


def _helpers():
    """`flc_blocks.simulation.loop`'s helpers, compiled once (one signature
    each: calls with constant offsets would otherwise compile a version
    per program) and cached on disk."""
    with _LOCK:
        if _HELPERS:
            return _HELPERS
        module = _compiled_module(*_functions_source(
            "helpers", (affine_into, first_nonfinite)), {})
        a, i = numba.float64[::1], numba.int64
        with compiling():
            for name, sig in (("affine_into", (a, i, i, i, a, i, i, i, a, i,
                                               a, i)),
                              ("first_nonfinite", (a,))):
                fn = getattr(module, name)
                fn.compile(sig)
                fn.disable_compile()
                _HELPERS[name] = fn
        return _HELPERS


def _shared(kernel, update, output, both, used, inline=True):
    """The shared functions of a kernel (`SHARED`), compiled once per
    process and cached on disk on their own, so that programs differing in
    wiring, in the other blocks or in noise inputs reuse them.

    Inside each shared function numba inlines the kernel's own functions
    (and their helpers), where the slices' offsets and the constants are
    known to it (``inline="always"``); ``inline=False`` calls them.
    Raises `NotCompiled` where numba cannot compile them at all.
    """
    def shared(cache):
        made = kernel.functions(numba.njit(inline="always") if inline
                                else numba.njit)
        ns = {"_upd": made[0], "_out": made[1], "_both": made[2]}
        module = _compiled_module(
            None if cache is None else f"kernel_{cache}", SHARED, ns)
        return (module.upd if made[0] is not None else None, module.out,
                module.both if made[2] is not None else None)

    def ready(fn, kind):
        # one signature, offsets as int64 (a call with constant offsets
        # would otherwise compile a version per offset)
        with _LOCK:
            if not fn.signatures:
                try:
                    with compiling():
                        fn.compile(_shared_signature(kind))
                except numba.core.errors.TypingError as err:
                    raise NotCompiled(_first_line(err)) from None
                fn.disable_compile()
        return fn

    try:
        key = hashlib.sha256(digest([update, output, both, inline, SHARED,
                                     numba.__version__]).encode()
                             ).hexdigest()
    except NoFingerprint:
        found = shared(None)
    else:
        with _LOCK:
            if key not in _KERNELS:
                _KERNELS[key] = shared(key)
            found = _KERNELS[key]
    return tuple(None if fn is None or kind not in used else ready(fn, kind)
                 for fn, kind in zip(found, ("upd", "out", "both")))


def _first_line(err):
    """What a numba typing error says first (the name it cannot type), and
    the function where it says so."""
    text = str(err)
    first = next((line.strip().rstrip(".") for line in text.splitlines()
                  if line.strip() and not line.strip().startswith(
                      ("Failed in", "During:", "File "))), type(err).__name__)
    where = re.search(r'File "([^"]+)", line (\d+):\s*\n(?:<source elided>'
                      r'\s*\n)?\s*def (\w+)', text)
    if where:
        first += (f" (in {where[3]}, {os.path.basename(where[1])} line "
                  f"{where[2]})")
    return first


def _shared_signature(kind):
    f, a, i = numba.float64, numba.float64[::1], numba.int64
    return (f,) + (a,) * (5 if kind == "both" else 4) + (i,) * 8


def _python_shared(update, output, both):
    """`SHARED` as plain Python around the kernel's Python functions."""
    ns = {"_upd": update, "_out": output, "_both": both, "_jit": no_jit}
    exec(compile(SHARED, "<flc_blocks kernel>", "exec"), ns)
    return ns["upd"], ns["out"], ns["both"]


def _callback(fn, key, t, x, u, out):
    """A foreign leaf's Python function, with the run's parameters."""
    fn(t, x, u, out, FOREIGN.ctx[key])


def namespace(b, source, compiled, inline=True, names=None):
    """What the generated source refers to, compiled or plain Python.

    Raises `NotCompiled` (compiled) where numba cannot compile a kernel,
    naming its block (``names``: prefix -> block name) and numba's reason.
    """
    names = names or {}
    ns = {"np": np, "_callback": _callback, "_scratch": scratch, **MODES}
    ns.update(b.foreign)
    if not compiled:
        ns.update(affine_into=affine_into, first_nonfinite=first_nonfinite,
                  _jit=no_jit, _entry=no_jit, _objmode=nullcontext)
        ns.update(b.python)
        for prefix, kernel in b.kernels:
            found = _python_shared(b.python.get(prefix + "_upd"),
                                   b.python[prefix + "_out"],
                                   b.python.get(prefix + "_both"))
            _bind(ns, prefix, found, b.python)
        return ns
    ns.update(_helpers())
    _compiled_scratch()         # run's work arrays (codegen)
    # the generated glue inlined into run (one function typed and
    # optimized once); not around object-mode callbacks
    ns.update(_jit=numba.njit(inline="always") if not b.foreign
              else numba.njit, _objmode=numba.objmode)
    for prefix, kernel in b.kernels:
        used = {kind for kind in ("upd", "out", "both")
                if f"{prefix}_{kind}(" in source}
        try:
            found = _shared(kernel, b.python.get(prefix + "_upd"),
                            b.python[prefix + "_out"],
                            b.python.get(prefix + "_both"), used, inline)
        except NotCompiled as err:
            raise NotCompiled(f"numba cannot compile block "
                              f"'{names.get(prefix, prefix)}': {err}") \
                from None
        _bind(ns, prefix, found, b.python)
    return ns


def _bind(ns, prefix, found, python):
    update, output, both = found
    ns[prefix + "_out"] = output
    if prefix + "_upd" in python:
        ns[prefix + "_upd"] = update
    if prefix + "_both" in python:
        ns[prefix + "_both"] = both


def run_signature():
    """The signature of every program's ``run`` (`flc_blocks.simulation.
    codegen`)."""
    f1, f2, i1 = numba.float64[::1], numba.float64[:, ::1], numba.int64[::1]
    i = numba.int64
    return (f1, f2, f1, f1, i, i, i, i, i1, f2, f2, f2, i1, f1)


def compile_run(source, ns, fingerprint):
    """The fused program's ``run``, compiled or loaded from the disk cache
    (in memory without a fingerprint or a writable cache folder); with
    whether it was loaded."""
    module = None
    if fingerprint:
        module = _import(f"fused_{fingerprint}", source,
                         dict(ns, _entry=numba.njit(cache=True, nogil=True)))
    if module is None:
        ns["_entry"] = numba.njit(nogil=True)
        exec(compile(source, "<flc_blocks fused>", "exec"), ns)
        run = ns["run"]
    else:
        run = module.run
    with compiling():
        run.compile(run_signature())
    stats = getattr(run, "stats", None)
    if fingerprint and stats and (stats.cache_hits or stats.cache_misses):
        _touch(_marker(f"fused_{fingerprint}"))     # numba has it on disk
    return run, bool(stats and stats.cache_hits)


def on_disk(fingerprint):
    """Whether the fused program of this fingerprint is in numba's disk
    cache (``fused_<fingerprint>.ready`` beside it)."""
    return bool(fingerprint) and _marker(f"fused_{fingerprint}").exists()


def _marker(name):
    return cache_dir() / f"{name}.ready"


def _touch(path):
    try:
        path.touch()
    except OSError:
        pass


# ------------------------------------------------------- the table tier

_INTERPRETER = []


def _interpreter_source():
    return _functions_source("tables", _tables.INTERPRETER,
                             "\n\n" + loop_source("_inline"))


def interpreter():
    """`flc_blocks.simulation.tables`' interpreter, compiled once (one
    signature) and cached on disk: the run of every table program."""
    helpers = _helpers()
    with _LOCK:
        if _INTERPRETER:
            return _INTERPRETER[0]
        ns = {name: getattr(_tables, name) for name in
              ("IN", "OUT", "BOTH", "AOUT", "UPD", "AUPD", "SLOTS")}
        ns.update(helpers, unowned=unowned)
        ns.update(MODES, _inline=numba.njit(inline="always"))
        _compiled_scratch()         # unowned's implementation
        module = _compiled_module(*_interpreter_source(), ns)
        with _first_class(), compiling():
            module.interpret.compile(_interpreter_signature())
            for kind in ("out", "both"):
                module.fill.compile((_function_tuple_type(kind),
                                     _function_list_type(kind)))
            for name, kind in (("unused", "out"), ("unused_both", "both")):
                getattr(module, name).compile(_shared_signature(kind))
        for name in ("interpret", "fill", "unused", "unused_both"):
            getattr(module, name).disable_compile()
        stats = getattr(module.interpret, "stats", None)
        if stats and (stats.cache_hits or stats.cache_misses):
            _touch(_marker(_interpreter_name()))    # numba has it on disk
        _INTERPRETER.append(module)
        return module


def interpreter_ready():
    """Whether the table interpreter is compiled in this process or in
    numba's disk cache (``tables_<digest>.ready`` beside it)."""
    return bool(_INTERPRETER) or (numba is not None and _marker(
        _interpreter_name()).exists())


@functools.lru_cache(maxsize=None)
def _interpreter_name():
    return _interpreter_source()[0]


def function_lists(functions):
    """The kernels' shared functions of a table program, ``{kind: [fn,
    ...]}``, as the three typed lists of `tables.SLOTS` the interpreter
    takes, each padded with an unused function (numba's first-class
    function type: one type for any kernels)."""
    module = interpreter()
    lists = []
    for kind in ("out", "upd", "both"):
        pad = module.unused_both if kind == "both" else module.unused
        out = numba.typed.List.empty_list(_function_type(kind))
        with _first_class():
            module.fill(tuple(functions[kind]) + (pad,) * (
                _tables.SLOTS - len(functions[kind])), out)
        lists.append(out)
    return tuple(lists)


@contextmanager
def _first_class():
    """Numba's warning that first-class function types are experimental,
    silenced: the tests check the table programs against the fused ones."""
    with warnings.catch_warnings():
        warnings.simplefilter(
            "ignore", numba.core.errors.NumbaExperimentalFeatureWarning)
        yield


def _function_type(kind):
    return numba.types.FunctionType(numba.types.none(
        *_shared_signature(kind)))


def _function_tuple_type(kind):
    return numba.types.UniTuple(_function_type(kind), _tables.SLOTS)


def _function_list_type(kind):
    return numba.types.ListType(_function_type(kind))


def _interpreter_signature():
    f, i, i2 = numba.float64, numba.int64, numba.int64[:, ::1]
    lists = tuple(_function_list_type(kind) for kind in ("out", "upd", "both"))
    return run_signature() + (i, f, numba.types.UniTuple(i2, 3),
                              numba.int64[::1], numba.float64[::1], i, i,
                              i, numba.float64[::1]) + lists
