"""The kernels' restricted Python, translated to C99.

A block's equations are written once, in the functions that
``Kernel.make(jit)`` returns (`flc_blocks.realization`).  `CProgram` reads
those same functions (their source through `inspect`, their constants from
their closure cells and globals) and writes them as static C functions.
The translation is a partial evaluation: everything the kernel captured
when ``make`` ran (sizes, layouts, flags, small tables, the model's ``a``
and ``b``) is a constant of the C code; only the arguments ``x``, ``u``,
``p`` and what is computed from them are run-time values.

The subset of Python translated (the one numba compiles in the kernels):

* scalars (bool, int, float) and one-dimensional float arrays (the
  kernel's ``x``, ``u``, ``p``, ``y``, ``dx``, their slices, and work arrays
  of `flc_blocks.realization.scratch` with a constant size, declared on the
  stack); constant numpy arrays and tuples, indexed by run-time integers
  (``static const`` tables);
* assignments (tuple unpacking included), augmented assignments, ``if`` /
  ``elif`` / ``else`` (a constant condition keeps one branch), ``for`` over
  ``range`` (a C loop) and over a tuple (unrolled), ``while``, ``break`` and
  ``continue`` in C loops, ``return``;
* arithmetic with Python's types (``/`` always a float division, ``**``
  as ``pow``, ``//`` and ``%`` on integers with Python's signs),
  comparisons (chained too), ``and`` / ``or`` / ``not`` on booleans,
  conditional expressions;
* ``abs``, ``min``, ``max`` (Python's choice on ties and NaN), ``float``,
  ``int``, ``bool``, ``len``, and the functions of `math` and numpy of
  `MATH` on scalars;
* calls of other Python functions, each specialized for the constants and
  the kinds of run-time values it is called with (a helper called with
  ``fill=True`` and ``fill=False`` becomes two C functions);
* ``raise``: the C function sets an error code (`CProgram.errors` maps it
  to the message, the block and the line) and returns; its callers return
  at once, so a guard of a kernel (b(x) vanishing) ends the C step with
  that code, never with a silent NaN.

Anything else is refused with one line naming the construct and where it
is: `ExportError`.
"""

import ast
import inspect
import linecache
import math
import operator
import os
from pathlib import Path
import re
import types

import numpy as np

from ..realization import no_jit, scratch

__all__ = ["ExportError", "CProgram", "MATH", "c_float", "c_identifier"]


class ExportError(TypeError):
    """A construct the C export cannot translate, named with where it is."""


#: Python functions on scalars and their C99 <math.h> names (double, and
#: the float function is the name with 'f' appended).
MATH = {}
for _name, _c in [("exp", "exp"), ("log", "log"), ("sqrt", "sqrt"),
                  ("sin", "sin"), ("cos", "cos"), ("tan", "tan"),
                  ("asin", "asin"), ("acos", "acos"), ("atan", "atan"),
                  ("sinh", "sinh"), ("cosh", "cosh"), ("tanh", "tanh"),
                  ("log10", "log10"), ("log1p", "log1p"),
                  ("expm1", "expm1"), ("fabs", "fabs"), ("atan2", "atan2"),
                  ("hypot", "hypot"), ("copysign", "copysign"),
                  ("pow", "pow"), ("cbrt", "cbrt"), ("erf", "erf"),
                  ("erfc", "erfc")]:
    if hasattr(math, _name):
        MATH[getattr(math, _name)] = _c
for _name, _c in [("exp", "exp"), ("log", "log"), ("sqrt", "sqrt"),
                  ("sin", "sin"), ("cos", "cos"), ("tan", "tan"),
                  ("arcsin", "asin"), ("arccos", "acos"),
                  ("arctan", "atan"), ("sinh", "sinh"), ("cosh", "cosh"),
                  ("tanh", "tanh"), ("log10", "log10"), ("log1p", "log1p"),
                  ("expm1", "expm1"), ("fabs", "fabs"), ("abs", "fabs"),
                  ("absolute", "fabs"), ("arctan2", "atan2"),
                  ("hypot", "hypot"), ("copysign", "copysign"),
                  ("power", "pow"), ("cbrt", "cbrt"), ("floor", "floor"),
                  ("ceil", "ceil"), ("trunc", "trunc")]:
    MATH[getattr(np, _name)] = _c
#: math.floor, math.ceil and math.trunc return Python ints
_INT_MATH = {math.floor: "floor", math.ceil: "ceil", math.trunc: "trunc"}

_C_KEYWORDS = {
    "auto", "break", "case", "char", "const", "continue", "default", "do",
    "double", "else", "enum", "extern", "float", "for", "goto", "if",
    "inline", "int", "long", "register", "restrict", "return", "short",
    "signed", "sizeof", "static", "struct", "switch", "typedef", "union",
    "unsigned", "void", "volatile", "while", "_Bool", "_Complex",
    "_Imaginary", "main", "NAN", "INFINITY", "HUGE_VAL", "NULL", "st",
    "isfinite", "isnan"} | {c + f for c in ("exp", "log", "sqrt", "sin",
                                             "cos", "tan", "asin", "acos",
                                             "atan", "sinh", "cosh", "tanh",
                                             "log10", "log1p", "expm1",
                                             "fabs", "atan2", "hypot",
                                             "copysign", "pow", "cbrt",
                                             "erf", "erfc", "floor", "ceil",
                                             "trunc", "labs")
                            for f in ("", "f")}


def c_identifier(name):
    """A Python identifier as a C one (C keywords get a trailing '_').

    Examples
    --------
    >>> c_identifier("k1"), c_identifier("long")
    ('k1', 'long_')
    """
    name = re.sub(r"\W", "_", name)
    return name + "_" if name in _C_KEYWORDS or name[:1].isdigit() else name


def c_float(value, single=False):
    """A C literal of a float: shortest round-trip digits (``f`` and the
    value rounded to float with ``single``).

    Examples
    --------
    >>> c_float(0.1), c_float(3.0), c_float(1e-12, single=True)
    ('0.1', '3.0', '9.99999996e-13f')
    """
    value = float(value)
    if math.isnan(value):
        return "NAN"
    if math.isinf(value):
        return "INFINITY" if value > 0 else "(-INFINITY)"
    if single:
        text = f"{float(np.float32(value)):.9g}"
        if not re.search(r"[.eE]", text):
            text += ".0"
        return f"{text}f" if value >= 0 else f"({text}f)"
    text = repr(value)
    return text if value >= 0 else f"({text})"


BOOL, INT, FLOAT = "bool", "int", "float"
_RANK = {BOOL: 0, INT: 1, FLOAT: 2}


class Arr:
    """A run-time float array (a pointer in C) of known size or None."""

    def __init__(self, size=None):
        self.size = size

    def __eq__(self, other):
        return isinstance(other, Arr) and other.size == self.size

    def __hash__(self):
        return hash(("arr", self.size))

    def __repr__(self):
        return f"Arr({self.size})"


class Val:
    """A value: a constant of the translation (``const`` set, ``value`` the
    Python object) or a run-time one (``type`` and its C ``code``)."""

    __slots__ = ("const", "value", "type", "code", "time")

    def __init__(self, type=None, code=None, const=False, value=None,
                 time=False):
        self.type, self.code, self.const, self.value = type, code, const, \
            value
        self.time = time            # the kernel's t, passed on unchanged

    @classmethod
    def of(cls, value):
        if isinstance(value, np.generic):
            value = value.item()
        return cls(const=True, value=value)


def _scalar_type(value):
    if isinstance(value, (bool, np.bool_)):
        return BOOL
    if isinstance(value, (int, np.integer)):
        return INT
    if isinstance(value, (float, np.floating)):
        return FLOAT
    return None


def _unify(a, b):
    if a is None:
        return b
    if b is None or a == b:
        return a
    if isinstance(a, Arr) and isinstance(b, Arr):
        return Arr(a.size if a.size == b.size else None)
    if a in _RANK and b in _RANK:
        return a if _RANK[a] >= _RANK[b] else b
    raise _Mismatch(f"{a} and {b}")


class _Mismatch(Exception):
    pass


_BINOPS = {ast.Add: ("+", operator.add), ast.Sub: ("-", operator.sub),
           ast.Mult: ("*", operator.mul), ast.Div: ("/", operator.truediv),
           ast.Pow: ("**", operator.pow),
           ast.FloorDiv: ("//", operator.floordiv),
           ast.Mod: ("%", operator.mod)}
_CMPOPS = {ast.Lt: ("<", operator.lt), ast.LtE: ("<=", operator.le),
           ast.Gt: (">", operator.gt), ast.GtE: (">=", operator.ge),
           ast.Eq: ("==", operator.eq), ast.NotEq: ("!=", operator.ne)}

_PARSED = {}


def _module_tree(filename, lines):
    key = (filename, len(lines), hash(tuple(lines)))
    if key not in _PARSED:
        if len(_PARSED) > 64:
            _PARSED.clear()
        _PARSED[key] = ast.parse("".join(lines), filename)
    return _PARSED[key]


_PACKAGE = str(Path(__file__).resolve().parents[1])


def _shown(filename):
    """A file of the toolbox by its path in the package, others as given."""
    if filename.startswith(_PACKAGE):
        return "flc_blocks" + filename[len(_PACKAGE):].replace(os.sep, "/")
    return filename


def function_tree(fn):
    """The `ast` node (FunctionDef or Lambda) of a Python function, found
    in its file's source by name and first line (lambdas on one line by
    their compiled code).

    Raises
    ------
    ExportError
        Where the source cannot be read.
    """
    code = fn.__code__
    filename = code.co_filename
    lines = linecache.getlines(filename, fn.__globals__)
    where = f"{_shown(filename)}:{code.co_firstlineno}"
    if not lines:
        raise ExportError(f"{where}: the source of {fn.__qualname__} cannot "
                          "be read (a function made by exec or typed at an "
                          "interactive prompt); define it in a file")
    tree = _module_tree(filename, lines)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.Lambda)):
            first = min([node.lineno] + [d.lineno for d in getattr(
                node, "decorator_list", [])])
            name = node.name if isinstance(node, ast.FunctionDef) \
                else "<lambda>"
            if name == code.co_name and first == code.co_firstlineno:
                found.append(node)
    if len(found) > 1:
        found = [node for node in found if isinstance(node, ast.FunctionDef)
                 or _same_code(node, code, filename)]
    if len(found) != 1:
        raise ExportError(f"{where}: cannot find the source of "
                          f"{fn.__qualname__} unambiguously")
    return found[0]


def _same_code(node, code, filename):
    compiled = compile(ast.Expression(body=node), filename, "eval")
    inner = next(c for c in compiled.co_consts
                 if isinstance(c, types.CodeType))
    return (inner.co_code, inner.co_names, inner.co_varnames) == \
        (code.co_code, code.co_names, code.co_varnames) and \
        repr(inner.co_consts) == repr(code.co_consts)


class CProgram:
    """C functions translated from Python kernels, with what they share.

    Parameters
    ----------
    prefix : str
        Prefix of every generated name (a C identifier).
    precision : {"double", "single"}
        The floating-point type of the code.

    Attributes
    ----------
    errors : list of str
        ``errors[k - 1]`` describes error code k: the message of the
        ``raise`` (its literal text), the block and the file and line.
    """

    def __init__(self, prefix, precision="double"):
        if precision not in ("double", "single"):
            raise ValueError(f"precision: must be 'double' or 'single', got "
                             f"{precision!r}")
        self.prefix, self.single = c_identifier(prefix), precision == "single"
        self.real = "float" if self.single else "double"
        self.errors = []
        self._specs = {}            # key -> _Function
        self._order = []            # translated functions, callees first
        self._helpers = {}          # name -> C source
        self._count = 0
        self._block = None

    # -- public -------------------------------------------------------

    def kernel(self, kernel, nx, nu, ny, npar, block):
        """Translate the functions of ``kernel`` (`flc_blocks.Kernel`).

        Parameters
        ----------
        kernel : Kernel
            The block's equations.
        nx, nu, ny, npar : int
            Sizes of its state, input, output and parameter arrays.
        block : str
            The block's name, for messages.

        Returns
        -------
        dict
            ``{"out": name, "upd": name or None, "both": name or None}``,
            the C functions ``name(t, x, u, p, y, st)`` (``upd``: dx for y;
            ``both``: y then dx) with ``int *st`` the error code.
        """
        update, output, both = kernel.functions(no_jit)
        self._block = block
        sizes = {"x": nx, "u": nu, "p": npar}
        names = {}
        for key, fn, last in (("out", output, [("y", ny)]),
                              ("upd", update, [("dx", nx)]),
                              ("both", both, [("y", ny), ("dx", nx)])):
            if fn is None or (key == "both" and update is None):
                names[key] = None
                continue
            fn = getattr(fn, "py_func", fn)
            if not isinstance(fn, types.FunctionType):
                raise ExportError(f"block '{block}': its kernel's {key} is a "
                                  f"{type(fn).__name__}, not a Python "
                                  "function")
            argnames = fn.__code__.co_varnames[:fn.__code__.co_argcount]
            want = 5 + (key == "both")
            if len(argnames) != want:
                raise ExportError(f"block '{block}': its kernel's {key} "
                                  f"takes {len(argnames)} arguments, not "
                                  f"{want}")
            args = [Val(FLOAT, None)] + [
                Val(Arr(sizes.get(k) if i < 3 else None), None)
                for i, k in enumerate(["x", "u", "p"])]
            args += [Val(Arr(n), None) for _, n in last]
            names[key] = self._specialize(fn, args, top=True).cname
        return names

    def reachable(self, roots):
        """The translated functions that the C functions named ``roots``
        (names `kernel` returned) call, themselves included, callees
        first."""
        by_name = {f.cname: f for f in self._order}
        done, out = set(), []

        def visit(f):
            if f.cname in done:
                return
            done.add(f.cname)
            for g in f.calls:
                visit(g)
            out.append(f)

        for name in roots:
            visit(by_name[name])
        return out

    def uses_time(self, roots):
        """Whether any function reachable from ``roots`` reads its argument
        ``t``."""
        return any(f.reads_time for f in self.reachable(roots))

    def source(self, roots):
        """The C source of the functions reachable from ``roots`` (names
        `kernel` returned) and of the helpers they use, each defined before
        its callers."""
        funcs = self.reachable(roots)
        helpers = sorted({h for f in funcs for h in f.helpers})
        return "\n".join([self._helpers[h] for h in helpers]
                         + [f.text for f in funcs])

    # -- internals ----------------------------------------------------

    def _name(self, base):
        self._count += 1
        return f"{self.prefix}_{c_identifier(base)}_{self._count}"

    def _specialize(self, fn, args, top=False):
        key = (fn, top, tuple(_arg_key(a) for a in args))
        spec = self._specs.get(key)
        if spec is not None:
            if spec.text is None:
                raise ExportError(f"{spec.where(spec.tree)}: "
                                  f"{fn.__qualname__} calls itself "
                                  "(recursion is not translated)")
            return spec
        spec = _Function(self, fn, args, top, self._block)
        self._specs[key] = spec
        spec.translate()
        self._order.append(spec)
        return spec

    def helper(self, name, text):
        """A C helper shared by the functions (emitted once, if used)."""
        full = f"{self.prefix}_{name}"
        self._helpers.setdefault(full, text.replace("@", full))
        return full

    def math(self, cname):
        return cname + "f" if self.single else cname

    def literal(self, value):
        t = _scalar_type(value)
        if t == BOOL:
            return "1" if value else "0"
        if t == INT:
            return str(int(value))
        return c_float(value, self.single)

    def error(self, message, where, block):
        self.errors.append(f"{message} (block '{block}', {where})")
        return len(self.errors)


def _arg_key(val):
    if val.const:
        v = val.value
        if isinstance(v, (bool, int, float, str, type(None))):
            return ("c", type(v).__name__, v)
        if isinstance(v, tuple):
            try:
                hash(v)
                return ("c", "tuple", v)
            except TypeError:
                pass
        return ("c", "id", id(v))
    return ("r", val.type, val.time)


class _Function:
    """One specialization of a Python function as a C function."""

    def __init__(self, program, fn, args, top, block):
        self.program, self.fn, self.args, self.top = program, fn, args, top
        self.block = block
        self.tree = function_tree(fn)
        code = fn.__code__
        self.filename, self.first = code.co_filename, code.co_firstlineno
        if code.co_flags & (inspect.CO_VARARGS | inspect.CO_VARKEYWORDS) \
                or code.co_kwonlyargcount:
            raise ExportError(f"{self.where(self.tree)}: {fn.__qualname__} "
                              "takes *args, **kwargs or keyword-only "
                              "arguments")
        argnames = list(code.co_varnames[:code.co_argcount])
        if len(args) != len(argnames):
            raise ExportError(f"{self.where(self.tree)}: {fn.__qualname__} "
                              f"called with {len(args)} arguments, takes "
                              f"{len(argnames)}")
        self.argnames = argnames
        self.locals = set(code.co_varnames) - set(argnames)
        self.cells = {}
        for name, cell in zip(code.co_freevars, fn.__closure__ or ()):
            try:
                self.cells[name] = cell.cell_contents
            except ValueError:
                raise ExportError(f"{self.where(self.tree)}: "
                                  f"{fn.__qualname__} uses '{name}' before "
                                  "it is assigned") from None
        self.consts = {n: a for n, a in zip(argnames, args) if a.const}
        self.params = {n: a.type for n, a in zip(argnames, args)
                       if not a.const}
        self.time_params = {n for n, a in zip(argnames, args) if a.time}
        if top:
            self.time_params.add(argnames[0])
        self.cname = program._name(fn.__name__.strip("<>"))
        self.text = None
        self.var_types, self.ret = {}, None
        self.raises = False
        self.reads_time = False
        self.error_codes = {}

    def where(self, node):
        return f"{_shown(self.filename)}:{getattr(node, 'lineno', self.first)}"

    def refuse(self, node, what):
        raise ExportError(f"{self.where(node)} in {self.fn.__qualname__}: "
                          f"{what} is not translated to C")

    # -- driver -------------------------------------------------------

    def translate(self):
        body = self.tree.body
        if isinstance(self.tree, ast.Lambda):
            body = [ast.Return(value=body, lineno=self.tree.lineno)]
        for _ in range(8):
            before = (dict(self.var_types), self.ret, self.raises)
            self._pass(body)
            if (dict(self.var_types), self.ret, self.raises) == before:
                break
        else:
            raise ExportError(f"{self.where(self.tree)}: the types of "
                              f"{self.fn.__qualname__}'s variables do not "
                              "settle")
        lines = self._pass(body)
        self.text = self._assemble(lines)

    def _pass(self, body):
        self.lines, self.indent, self.loaded = [], 1, set()
        self.tables, self.arrays, self.temps, self._keys = {}, {}, {}, {}
        self.loops, self.calls, self.helpers = [], [], set()
        self.block_(body)
        return self.lines

    def _ctype(self, t):
        if isinstance(t, Arr):
            return f"{self.program.real} *"
        return {BOOL: "int", INT: "long", FLOAT: self.program.real}[t]

    def _assemble(self, body):
        p = self.program
        ret = "void" if self.ret is None else self._ctype(self.ret).strip()
        params = [f"{self._ctype(t)}{'' if isinstance(t, Arr) else ' '}"
                  f"{c_identifier(n)}" for n, t in self.params.items()]
        if self.raises or self.top:
            params.append("int *st")
        head = [f"/* {self.fn.__qualname__}, {self.where(self.tree)}"
                + (f" (block '{self.block}')" if self.top else "") + " */",
                f"static {ret} {self.cname}({', '.join(params) or 'void'})",
                "{"]
        decl = []
        for name, (data, ctype) in self.tables.items():
            decl.append(f"    static const {ctype} {name}[{max(1, len(data))}]"
                        f" = {{{', '.join(data or ['0'])}}};")
        for name, size in self.arrays.items():
            decl.append(f"    {p.real} {c_identifier(name)}[{max(1, size)}];")
        for name, t in sorted(self.var_types.items()):
            if name in self.arrays:
                continue
            init = "0"
            decl.append(f"    {self._ctype(t)}{'' if isinstance(t, Arr) else ' '}"
                        f"{c_identifier(name)} = {init};")
        for name, t in self.temps.items():
            decl.append(f"    {self._ctype(t)}{'' if isinstance(t, Arr) else ' '}"
                        f"{name} = 0;")
        unused = [c_identifier(n) for n in list(self.params)
                  + sorted(self.var_types) if n not in self.loaded]
        unused += ["st"] if self.top and not self.raises else []
        decl += [f"    (void){n};" for n in unused]
        return "\n".join(head + decl + body + ["}", ""])

    def emit(self, text):
        self.lines.append("    " * self.indent + text)

    def helper(self, name, text):
        full = self.program.helper(name, text)
        self.helpers.add(full)
        return full

    def dummy(self):
        if self.ret is None:
            return "return;"
        return "return 0;" if not isinstance(self.ret, Arr) else \
            "return NULL;"

    # -- statements ---------------------------------------------------

    def block_(self, body):
        for stmt in body:
            self.stmt(stmt)

    def stmt(self, s):
        pre = []
        if isinstance(s, ast.Expr):
            if isinstance(s.value, ast.Constant) and \
                    isinstance(s.value.value, str):
                return                                   # a docstring
            if not isinstance(s.value, ast.Call):
                self.refuse(s, "an expression statement other than a call")
            v = self.expr(s.value, pre, statement=True)
            self.flush(pre)
            if v is not None and not v.const and v.code:
                self.emit(v.code + ";")
        elif isinstance(s, (ast.Assign, ast.AnnAssign)):
            targets = s.targets if isinstance(s, ast.Assign) else [s.target]
            if len(targets) != 1:
                self.refuse(s, "chained assignment (a = b = ...)")
            if s.value is None:
                return
            self.assign(targets[0], s.value, s)
        elif isinstance(s, ast.AugAssign):
            if not isinstance(s.target, (ast.Name, ast.Subscript)):
                self.refuse(s, "this augmented assignment")
            load = _as_load(s.target)
            self.assign(s.target, ast.BinOp(left=load, op=s.op,
                                            right=s.value, lineno=s.lineno),
                        s)
        elif isinstance(s, ast.If):
            test = self.expr(s.test, pre)
            if test.const:
                self.block_(s.body if test.value else s.orelse)
                return
            self.flush(pre)
            self.emit(f"if ({test.code}) {{")
            self.nested(s.body)
            if s.orelse:
                self.emit("} else {")
                self.nested(s.orelse)
            self.emit("}")
        elif isinstance(s, ast.For):
            self.for_(s)
        elif isinstance(s, ast.While):
            if s.orelse:
                self.refuse(s, "while ... else")
            test = self.expr(s.test, pre)
            if pre:
                self.refuse(s, "a loop condition calling a function that "
                               "raises")
            self.emit(f"while ({test.code if not test.const else int(bool(test.value))}) {{")
            self.loops.append("c")
            self.nested(s.body)
            self.loops.pop()
            self.emit("}")
        elif isinstance(s, (ast.Break, ast.Continue)):
            if not self.loops or self.loops[-1] != "c":
                self.refuse(s, f"'{type(s).__name__.lower()}' in a loop over "
                               "a tuple (unrolled)")
            self.emit(f"{type(s).__name__.lower()};")
        elif isinstance(s, ast.Return):
            if s.value is None or (isinstance(s.value, ast.Constant)
                                   and s.value.value is None):
                self.emit("return;")
                return
            v = self.expr(s.value, pre)
            self.flush(pre)
            t = v.type if not v.const else _scalar_type(v.value)
            if t is None:
                self.refuse(s, f"returning {type(v.value).__name__}")
            try:
                self.ret = _unify(self.ret, t)
            except _Mismatch as err:
                self.refuse(s, f"returning both {err}")
            self.emit(f"return {self.code(v)};")
        elif isinstance(s, ast.Raise):
            message = _literal_text(s.exc, self.try_const)
            if id(s) not in self.error_codes:
                self.error_codes[id(s)] = self.program.error(
                    message, self.where(s), self.block)
            code = self.error_codes[id(s)]
            self.raises = True
            self.emit(f"*st = {code}; {self.dummy()}  /* {_comment(message)} */")
        elif isinstance(s, ast.Pass):
            pass
        else:
            self.refuse(s, f"the statement '{type(s).__name__}'")

    def nested(self, body):
        self.indent += 1
        self.block_(body)
        self.indent -= 1

    def flush(self, pre):
        for line in pre:
            self.emit(line)
        pre.clear()

    def assign(self, target, value, s):
        pre = []
        if isinstance(target, ast.Tuple):
            elts = target.elts
            if isinstance(value, ast.Tuple) and len(value.elts) == len(elts):
                vals = [self.expr(v, pre) for v in value.elts]
            else:
                v = self.expr(value, pre)
                if not v.const or not isinstance(v.value, (tuple, list)) \
                        or len(v.value) != len(elts):
                    self.refuse(s, "unpacking other than of a tuple of the "
                                   "same length")
                vals = [Val.of(x) for x in v.value]
            # a target read on the right: through temporaries (Python
            # evaluates the right side first)
            names = {n.id for t in elts for n in ast.walk(t)
                     if isinstance(n, ast.Name)}
            reads = {n.id for n in ast.walk(value) if isinstance(n, ast.Name)}
            if names & reads:
                held = []
                for v in vals:
                    if v.const:
                        held.append(v)
                        continue
                    tmp = self.temp(v.type)
                    pre.append(f"{tmp} = {v.code};")
                    held.append(Val(v.type, tmp))
                vals = held
            self.flush(pre)
            for t, v in zip(elts, vals):
                self.store(t, v, s)
            return
        if isinstance(target, ast.Name) and isinstance(value, ast.Call):
            fn = self.try_const(value.func)
            if fn is scratch:
                if len(value.args) != 1:
                    self.refuse(s, "scratch() without one size")
                n = self.expr(value.args[0], pre)
                if not n.const or _scalar_type(n.value) != INT:
                    self.refuse(s, "scratch(n) with n not a constant of the "
                                   "kernel")
                name = target.id
                if self.arrays.get(name, n.value) != n.value:
                    self.refuse(s, f"'{name}' given two scratch sizes")
                self.arrays[name] = int(n.value)
                self.var_types[name] = Arr(int(n.value))
                return
        v = self.expr(value, pre)
        self.flush(pre)
        self.store(target, v, s)

    def store(self, target, v, s):
        if isinstance(target, ast.Name):
            name = target.id
            if name not in self.locals:
                self.refuse(s, f"assigning the argument or outer name "
                               f"'{name}'")
            if name in self.arrays:
                self.refuse(s, f"assigning the work array '{name}'")
            t = v.type if not v.const else _scalar_type(v.value)
            if t is None:
                self.refuse(s, f"a local variable holding "
                               f"{type(v.value).__name__}")
            try:
                self.var_types[name] = _unify(self.var_types.get(name), t)
            except _Mismatch as err:
                self.refuse(s, f"'{name}' holding both {err}")
            self.emit(f"{c_identifier(name)} = {self.code(v)};")
        elif isinstance(target, ast.Subscript):
            pre = []
            ref = self.subscript(target, pre, store=True).code
            self.flush(pre)
            if v.type is not None and isinstance(v.type, Arr):
                self.refuse(s, "storing an array in an array element")
            self.emit(f"{ref} = {self.code(v)};")
        else:
            self.refuse(s, f"assigning to {type(target).__name__}")

    def for_(self, s):
        if s.orelse:
            self.refuse(s, "for ... else")
        pre = []
        it = s.iter
        if isinstance(it, ast.Call) and self.try_const(it.func) is range:
            if not isinstance(s.target, ast.Name) or \
                    s.target.id not in self.locals:
                self.refuse(s, "a range loop without one variable")
            args = [self.expr(a, pre) for a in it.args]
            if pre:
                self.refuse(s, "a range bound calling a function that "
                               "raises")
            for a in args:
                t = _scalar_type(a.value) if a.const else a.type
                if t not in (INT, BOOL):
                    self.refuse(s, "range() of non-integers")
            start, stop, step = (Val.of(0), args[0], Val.of(1)) \
                if len(args) == 1 else (args[0], args[1], Val.of(1)) \
                if len(args) == 2 else tuple(args)
            if not step.const or step.value == 0:
                self.refuse(s, "range() with a step that is not a non-zero "
                               "constant")
            if start.const and stop.const and not len(range(
                    start.value, stop.value, step.value)):
                return                          # an empty loop
            name = c_identifier(s.target.id)
            self.var_types[s.target.id] = _unify(
                self.var_types.get(s.target.id), INT)
            self.loaded.add(s.target.id)
            bound = self.code(stop)
            if not stop.const:
                bound = self.temp(INT)
                self.emit(f"{bound} = {self.code(stop)};")
            cmp = "<" if step.value > 0 else ">"
            self.emit(f"for ({name} = {self.code(start)}; {name} {cmp} "
                      f"{bound}; {name} += {step.value}) {{")
            self.loops.append("c")
            self.nested(s.body)
            self.loops.pop()
            self.emit("}")
            return
        if isinstance(it, (ast.Tuple, ast.List)):
            items = it.elts
        else:
            v = self.expr(it, pre)
            if not v.const or not isinstance(v.value, (tuple, list)):
                self.refuse(s, "a loop over anything but range() or a "
                               "tuple")
            items = [ast.Constant(value=x, lineno=s.lineno)
                     if not isinstance(x, (tuple, list, np.ndarray))
                     else _ConstNode(x, s.lineno) for x in v.value]
        self.loops.append("unrolled")
        for item in items:
            self.assign(s.target, item, s)
            self.block_(s.body)
        self.loops.pop()

    # -- expressions --------------------------------------------------

    def temp(self, t):
        name = f"t{len(self.temps)}_"
        self.temps[name] = t
        return name

    def code(self, v):
        if v.const:
            if _scalar_type(v.value) is None:
                raise _Mismatch(f"{type(v.value).__name__} as a value")
            return self.program.literal(v.value)
        return v.code

    def try_const(self, node):
        """The object a Name or Attribute chain names, if constant."""
        if isinstance(node, ast.Name):
            n = node.id
            if n in self.consts:
                return self.consts[n].value
            if n in self.locals or n in self.params:
                return None
            return self.lookup(node)
        if isinstance(node, ast.Attribute):
            base = self.try_const(node.value)
            if base is None or isinstance(base, (_Missing,)):
                return None
            return getattr(base, node.attr, _MISSING)
        return None

    def lookup(self, node):
        n = node.id
        if n in self.cells:
            return self.cells[n]
        if n in self.fn.__globals__:
            return self.fn.__globals__[n]
        builtins = self.fn.__globals__.get("__builtins__", __builtins__)
        if isinstance(builtins, dict):
            if n in builtins:
                return builtins[n]
        elif hasattr(builtins, n):
            return getattr(builtins, n)
        raise ExportError(f"{self.where(node)} in {self.fn.__qualname__}: "
                          f"the name '{n}' is not defined")

    def expr(self, node, pre, statement=False):
        try:
            return self._expr(node, pre, statement)
        except _Mismatch as err:
            self.refuse(node, f"an expression mixing {err}")

    def _expr(self, node, pre, statement=False):
        if isinstance(node, _ConstNode):
            return Val.of(node.value)
        if isinstance(node, ast.Constant):
            if _scalar_type(node.value) is None and \
                    not isinstance(node.value, str):
                self.refuse(node, f"the constant {node.value!r}")
            return Val.of(node.value)
        if isinstance(node, ast.Name):
            n = node.id
            if n in self.consts:
                return self.consts[n]
            if n in self.params:
                self.loaded.add(n)
                if n in self.time_params:
                    self.reads_time = True
                return Val(self.params[n], c_identifier(n))
            if n in self.locals:
                self.loaded.add(n)
                t = self.var_types.get(n, BOOL)
                return Val(t, c_identifier(n))
            return self.constant(self.lookup(node), node)
        if isinstance(node, ast.Attribute):
            base = self.expr(node.value, pre)
            if base.const:
                if not hasattr(base.value, node.attr):
                    self.refuse(node, f"the attribute '{node.attr}'")
                return self.constant(getattr(base.value, node.attr), node)
            if isinstance(base.type, Arr) and node.attr in ("size", "shape") \
                    and base.type.size is not None:
                return Val.of(base.type.size if node.attr == "size"
                              else (base.type.size,))
            self.refuse(node, f"the attribute '{node.attr}' of a run-time "
                              "value")
        if isinstance(node, ast.Subscript):
            if self.try_const(node.value) is not None or (
                    isinstance(node.value, ast.Name)
                    and node.value.id in self.consts):
                base = self.expr(node.value, pre)
                parts = node.slice.elts if isinstance(node.slice, ast.Tuple) \
                    else [node.slice]
                vals = [self.expr(e, pre) for e in parts]
                index = Val.of(tuple(v.value for v in vals)) if len(vals) > 1 \
                    and all(v.const for v in vals) else vals[0] \
                    if len(vals) == 1 else Val()
                if base.const and index.const:
                    try:
                        return self.constant(base.value[index.value], node)
                    except (IndexError, TypeError, KeyError):
                        self.refuse(node, "an index out of a constant's "
                                          "range")
            return self.subscript(node, pre)
        if isinstance(node, ast.BinOp):
            return self.binop(node, pre)
        if isinstance(node, ast.UnaryOp):
            v = self.expr(node.operand, pre)
            if v.const:
                op = {ast.USub: operator.neg, ast.UAdd: operator.pos,
                      ast.Not: operator.not_}.get(type(node.op))
                if op is None:
                    self.refuse(node, "this unary operator")
                return Val.of(op(v.value))
            if isinstance(node.op, ast.Not):
                return Val(BOOL, f"(!{v.code})")
            if isinstance(node.op, ast.USub):
                return Val(INT if v.type == BOOL else v.type, f"(-{v.code})")
            if isinstance(node.op, ast.UAdd):
                return v
            self.refuse(node, "the operator ~")
        if isinstance(node, ast.Compare):
            return self.compare(node, pre)
        if isinstance(node, ast.BoolOp):
            return self.boolop(node, pre)
        if isinstance(node, ast.IfExp):
            test = self.expr(node.test, pre)
            if test.const:
                return self.expr(node.body if test.value else node.orelse,
                                 pre)
            pa, pb = [], []
            a, b = self.expr(node.body, pa), self.expr(node.orelse, pb)
            t = _unify(self.type_of(a), self.type_of(b))
            if not pa and not pb:
                return Val(t, f"({test.code} ? {self.code(a)} : "
                              f"{self.code(b)})")
            tmp = self.temp(t)
            pre.append(f"if ({test.code}) {{")
            pre += ["    " + x for x in pa] + [f"    {tmp} = {self.code(a)};",
                                              "} else {"]
            pre += ["    " + x for x in pb] + [f"    {tmp} = {self.code(b)};",
                                              "}"]
            return Val(t, tmp)
        if isinstance(node, ast.Call):
            return self.call(node, pre, statement)
        if isinstance(node, ast.Tuple):
            vals = [self.expr(e, pre) for e in node.elts]
            if all(v.const for v in vals):
                return Val.of(tuple(v.value for v in vals))
            self.refuse(node, "a tuple of run-time values used as a value")
        self.refuse(node, f"the expression '{type(node).__name__}'")

    def type_of(self, v):
        return _scalar_type(v.value) if v.const else v.type

    def constant(self, obj, node):
        if isinstance(obj, _Missing):
            self.refuse(node, "a missing attribute")
        if isinstance(obj, (bool, int, float, np.generic, tuple, list,
                            np.ndarray, types.FunctionType,
                            types.BuiltinFunctionType, types.ModuleType,
                            np.ufunc, type, str)) or obj is None or \
                obj is range or hasattr(obj, "py_func"):
            if isinstance(obj, np.ndarray) and obj.dtype.kind not in "biuf":
                self.refuse(node, f"an array of dtype {obj.dtype}")
            return Val.of(obj)
        self.refuse(node, f"the object {type(obj).__name__} "
                          f"'{ast.unparse(node)}'")

    def table(self, data):
        """A static const table of a constant array or tuple, by value."""
        arr = np.asarray(data)
        if arr.dtype.kind not in "biuf" or arr.ndim not in (1, 2):
            raise _Mismatch("a table that is not a 1-d or 2-d array of "
                            "numbers")
        key = (arr.dtype.kind, arr.shape, arr.tobytes())
        if key in self._keys:
            return self._keys[key], arr
        kind = arr.dtype.kind
        ctype = self.program.real if kind == "f" else "long"
        flat = [self.program.literal(float(v) if kind == "f" else int(v))
                for v in arr.ravel()]
        name = f"tab{len(self.tables)}_"
        self.tables[name] = (flat, ctype)
        self._keys[key] = name
        return name, arr

    def subscript(self, node, pre, store=False):
        base = self.expr(node.value, pre)
        sl = node.slice
        if base.const:
            if store:
                self.refuse(node, "writing into a constant")
            if not isinstance(base.value, (tuple, list, np.ndarray)):
                self.refuse(node, f"indexing {type(base.value).__name__}")
            indices = sl.elts if isinstance(sl, ast.Tuple) else [sl]
            vals = [self.expr(i, pre) for i in indices]
            name, arr = self.table(base.value)
            if len(vals) != arr.ndim:
                self.refuse(node, "an index of the wrong dimension")
            flat = None
            for dim, v in enumerate(vals):
                if self.type_of(v) not in (INT, BOOL):
                    self.refuse(node, "a non-integer index")
                if v.const and v.value < 0:
                    self.refuse(node, "a negative index")
                c = self.code(v)
                flat = c if flat is None else \
                    f"({flat}) * {arr.shape[dim]} + {c}"
            t = FLOAT if arr.dtype.kind == "f" else INT
            if arr.dtype.kind == "b":
                t = BOOL
            return Val(t, f"{name}[{flat}]")
        if not isinstance(base.type, Arr):
            self.refuse(node, "indexing a scalar")
        if isinstance(sl, ast.Slice):
            if store or sl.step is not None:
                self.refuse(node, "this slice")
            lo = self.expr(sl.lower, pre) if sl.lower else Val.of(0)
            hi = self.expr(sl.upper, pre) if sl.upper else None
            for v in (lo, hi):
                if v is not None and self.type_of(v) not in (INT, BOOL):
                    self.refuse(node, "a non-integer slice bound")
                if v is not None and v.const and v.value < 0:
                    self.refuse(node, "a negative slice bound")
            size = hi.value - lo.value if hi is not None and lo.const and \
                hi.const else (base.type.size - lo.value
                               if hi is None and lo.const
                               and base.type.size is not None else None)
            return Val(Arr(size), f"({base.code} + {self.code(lo)})")
        index = self.expr(sl, pre)
        if self.type_of(index) not in (INT, BOOL):
            self.refuse(node, "a non-integer index")
        if index.const and index.value < 0:
            self.refuse(node, "a negative index")
        return Val(FLOAT, f"{base.code}[{self.code(index)}]")

    def binop(self, node, pre):
        a, b = self.expr(node.left, pre), self.expr(node.right, pre)
        sym, fn = _BINOPS.get(type(node.op), (None, None))
        if sym is None:
            self.refuse(node, f"the operator {type(node.op).__name__}")
        if a.const and b.const:
            try:
                return Val.of(fn(a.value, b.value))
            except Exception as err:
                self.refuse(node, f"a constant expression raising {err!r}")
        ta, tb = self.type_of(a), self.type_of(b)
        if ta not in _RANK or tb not in _RANK:
            self.refuse(node, "arithmetic on arrays")
        t = _unify(_unify(ta, tb), INT)
        ca, cb = self.code(a), self.code(b)
        p = self.program
        if sym == "/":
            if t != FLOAT:
                ca = f"({p.real}){ca}"
            return Val(FLOAT, f"({ca} / {cb})")
        if sym == "**":
            if t != FLOAT:
                self.refuse(node, "an integer power of run-time integers")
            return Val(FLOAT, f"{p.math('pow')}({ca}, {cb})")
        if sym in ("//", "%"):
            if t == FLOAT:
                self.refuse(node, f"the float operator {sym}")
            name = self.helper("ifloordiv" if sym == "//" else "imod", (
                "static long @(long a, long b)\n{\n"
                "    long q = a / b;\n"
                "    if ((a % b != 0) && ((a < 0) != (b < 0))) q -= 1;\n"
                "    return q;\n}\n") if sym == "//" else (
                "static long @(long a, long b)\n{\n"
                "    long r = a % b;\n"
                "    if (r != 0 && ((r < 0) != (b < 0))) r += b;\n"
                "    return r;\n}\n"))
            return Val(INT, f"{name}({ca}, {cb})")
        return Val(t, f"({ca} {sym} {cb})")

    def compare(self, node, pre):
        parts, vals = [], [self.expr(node.left, pre)]
        vals += [self.expr(c, pre) for c in node.comparators]
        consts = True
        for op, a, b in zip(node.ops, vals, vals[1:]):
            sym, fn = _CMPOPS.get(type(op), (None, None))
            if sym is None:
                self.refuse(node, f"the comparison {type(op).__name__}")
            if a.const and b.const:
                if not fn(a.value, b.value):
                    return Val.of(False) if consts else \
                        Val(BOOL, "(" + " && ".join(parts + ["0"]) + ")")
                continue
            consts = False
            for v in (a, b):
                if self.type_of(v) not in _RANK:
                    self.refuse(node, "comparing arrays")
            parts.append(f"({self.code(a)} {sym} {self.code(b)})")
        if not parts:
            return Val.of(True)
        return Val(BOOL, parts[0] if len(parts) == 1
                   else "(" + " && ".join(parts) + ")")

    def boolop(self, node, pre):
        is_and = isinstance(node.op, ast.And)
        parts = []
        for e in node.values:
            sub = []
            v = self.expr(e, sub)
            if v.const:
                if bool(v.value) != is_and:          # decides the result
                    if not parts:
                        return Val.of(bool(v.value))
                    parts.append(("0" if is_and else "1", []))
                    break
                continue                             # neutral
            if v.type != BOOL:
                self.refuse(e, "'and'/'or' on a value that is not a "
                               "boolean")
            parts.append((v.code, sub))
        if not parts:
            return Val.of(is_and)
        if not any(sub for _, sub in parts):
            return Val(BOOL, "(" + (" && " if is_and else " || ").join(
                c for c, _ in parts) + ")")
        tmp = self.temp(BOOL)
        code, sub = parts[0]
        pre += sub + [f"{tmp} = {code};"]
        for code, sub in parts[1:]:
            pre.append(f"if ({'' if is_and else '!'}{tmp}) {{")
            pre += ["    " + x for x in sub] + [f"    {tmp} = {code};", "}"]
        return Val(BOOL, tmp)

    def call(self, node, pre, statement):
        if node.keywords or any(isinstance(a, ast.Starred)
                                for a in node.args):
            self.refuse(node, "a call with keywords or *args")
        f = self.expr(node.func, pre)
        if not f.const:
            self.refuse(node, "calling a run-time value")
        fn = getattr(f.value, "py_func", f.value)
        if not callable(fn) or isinstance(fn, np.ndarray):
            self.refuse(node, f"calling {type(fn).__name__}")
        p = self.program
        if isinstance(fn, types.FunctionType) and fn is not scratch:
            args = []
            for a in node.args:
                if isinstance(a, ast.Name) and a.id in self.time_params:
                    self.loaded.add(a.id)           # t passed on
                    args.append(Val(FLOAT, c_identifier(a.id), time=True))
                else:
                    args.append(self.expr(a, pre))
            spec = p._specialize(fn, args)
            self.calls.append(spec)
            self.reads_time = self.reads_time or spec.reads_time
            call = f"{spec.cname}(" + ", ".join(
                [self.code(a) for a in args if not a.const]
                + (["st"] if spec.raises else [])) + ")"
            if spec.raises:
                self.raises = True
                if spec.ret is None or statement:
                    if not statement:
                        self.refuse(node, "using the value of a function "
                                          "that returns nothing")
                    pre.append(f"{call};")
                    pre.append(f"if (*st) {self.dummy()}")
                    return None
                tmp = self.temp(spec.ret)
                pre += [f"{tmp} = {call};", f"if (*st) {self.dummy()}"]
                return Val(spec.ret, tmp)
            if spec.ret is None:
                if not statement:
                    self.refuse(node, "using the value of a function that "
                                      "returns nothing")
                return Val(None, call)
            return Val(spec.ret, call)
        args = [self.expr(a, pre) for a in node.args]
        if all(a.const for a in args) and (fn in MATH or fn in _INT_MATH or
                                           fn in (abs, min, max, float, int,
                                                  bool, len)):
            try:
                return Val.of(fn(*[a.value for a in args]))
            except Exception as err:
                self.refuse(node, f"a constant call raising {err!r}")
        types_ = [self.type_of(a) for a in args]
        if fn is len:
            if len(args) == 1 and isinstance(types_[0], Arr) and \
                    types_[0].size is not None:
                return Val.of(types_[0].size)
            self.refuse(node, "len() of an array of unknown size")
        if any(t not in _RANK for t in types_):
            self.refuse(node, f"{getattr(fn, '__name__', fn)}() of an array")
        codes = [self.code(a) for a in args]
        if fn is abs and len(args) == 1:
            if types_[0] == FLOAT:
                return Val(FLOAT, f"{p.math('fabs')}({codes[0]})")
            return Val(INT, f"labs({codes[0]})")
        if fn in (min, max) and len(args) >= 2:
            t = types_[0]
            for u in types_[1:]:
                t = _unify(t, u)
            t = _unify(t, INT)
            kind = "f" if t == FLOAT else "i"
            cmp = "<" if fn is min else ">"
            ctype = p.real if kind == "f" else "long"
            name = self.helper(f"{kind}{fn.__name__}", (
                f"static {ctype} @({ctype} a, {ctype} b)\n{{\n"
                f"    return b {cmp} a ? b : a;\n}}\n"))
            acc = codes[0]
            for c in codes[1:]:
                acc = f"{name}({acc}, {c})"
            return Val(t, acc)
        if fn is float and len(args) == 1:
            return Val(FLOAT, f"(({p.real}){codes[0]})")
        if fn is int and len(args) == 1:
            return Val(INT, f"((long){codes[0]})")
        if fn is bool and len(args) == 1:
            return Val(BOOL, f"({codes[0]} != 0)")
        if fn in _INT_MATH and len(args) == 1:
            return Val(INT, f"((long){p.math(_INT_MATH[fn])}({codes[0]}))")
        if fn in MATH:
            c = MATH[fn]
            arity = 2 if c in ("atan2", "hypot", "copysign", "pow") else 1
            if len(args) != arity:
                self.refuse(node, f"{c}() with {len(args)} arguments")
            return Val(FLOAT, f"{p.math(c)}(" + ", ".join(
                f"({p.real}){x}" if t != FLOAT else x
                for x, t in zip(codes, types_)) + ")")
        if fn is scratch:
            self.refuse(node, "scratch() other than assigned to a name")
        self.refuse(node, f"calling {getattr(fn, '__name__', repr(fn))}")


class _Missing:
    pass


_MISSING = _Missing()


class _ConstNode(ast.expr):
    """A constant of a tuple being unrolled, as an expression node."""

    _fields = ()

    def __init__(self, value, lineno):
        super().__init__()
        self.value, self.lineno = value, lineno


def _as_load(target):
    if isinstance(target, ast.Name):
        return ast.Name(id=target.id, ctx=ast.Load(), lineno=target.lineno)
    return ast.Subscript(value=target.value, slice=target.slice,
                         ctx=ast.Load(), lineno=target.lineno)


def _literal_text(exc, const=None):
    """The literal text of a raise's message (the parts that are not
    formatted in; a name of a constant string, by ``const``), or the
    exception's name."""
    if isinstance(exc, ast.Call):
        name = ast.unparse(exc.func)
        if exc.args:
            first = exc.args[0]
            if isinstance(first, ast.Name) and const is not None:
                text = const(first)
                if isinstance(text, str):
                    return f"{name}: {text}"
            if isinstance(first, ast.Constant) and isinstance(first.value,
                                                              str):
                return f"{name}: {first.value}"
            if isinstance(first, ast.JoinedStr):
                return f"{name}: " + "".join(
                    v.value if isinstance(v, ast.Constant) else "{...}"
                    for v in first.values)
        return name
    return ast.unparse(exc) if exc is not None else "re-raise"


def _comment(text):
    return text.replace("*/", "* /").replace("\n", " ")
