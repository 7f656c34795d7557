"""numba releases: a fix backported to the older ones the ``fast`` extra
allows, a faster copy in numba's inliner, and a warning below the oldest.

The first two change numba only while the simulator compiles its own
functions (`compiling`, around each of its compiles): numba's
``InlineWorker.inline_ir`` and its table of statement visitors are numba's
own again after each, so a user's code is compiled by numba as released.

Inlined kernels with a run-time ``raise`` (numba before 0.67)
-------------------------------------------------------------
The compiled simulator inlines each kernel's functions into the shared
function that calls them (``numba.njit(inline="always")``,
`flc_blocks.simulation.cache`).  Inlining renames every variable of the
inlined function, but numba before 0.67 does not rename the arguments of a
``raise`` with run-time values (an ``ir.DynamicRaise``: numba's
``visit_vars_stmt`` has no case for it), so the lowering looks up the
callee's own names and fails, e.g. ``KeyError: 'x1'`` in
``lower_dynamic_raise`` for the guard of the feedback-linearizing laws
(`flc_blocks.controllers`: ``raise FloatingPointError(..., x1, x2, bx)``).
numba 0.67 added that case (numba pull request 10702, "Dynamic raise
collapse"); `compiling` registers the same two lines
through numba's hook for statement kinds of its own
(``numba.core.ir_utils.visit_vars_extensions``, where numba's parfors
register theirs), for older releases only.

One copy of a function's scope in numba's inliner (every release)
----------------------------------------------------------------
Inlining a function (``inline="always"``) copies its IR twice
(``InlineWorker.inline_ir``), block by block, each block with its own
``copy.deepcopy``.  Every block refers to the function's one ``ir.Scope``,
which holds all of its variables, so each block's copy copies the whole
scope again: a function of B blocks and V variables costs B V copies of a
variable, where one copy of the IR needs V.  `compiling` gives the blocks of each inlining one memo (what ``copy.deepcopy`` of all
the blocks at once does), so that they share one copy of the scope.  The
IR inlined is the same (the variables, their names, the statements), and
so is what numba makes of it: the LLVM IR and the machine code of the
learner's kernel (`flc_blocks.t2nfs`) are identical, byte for byte, with
and without it; its compile falls from 2.6 to 2.1 s (numba's
``inline_inlinables`` pass from 1.1 to 0.2 s; docs/simulation.md, 'Cold
start').

Exceptions in first-class function calls (numba before 0.61)
------------------------------------------------------------
The table interpreter (`flc_blocks.simulation.tables`) calls the kernels
through numba's first-class function type.  numba 0.60 does not propagate
an exception raised in such a call: it prints "Exception ignored in" and
the run goes on with whatever the kernel wrote, so a fault such as the laws'
vanishing :math:`b(x)` would go unreported (the symptom of numba issue
8246).  With 0.61.0 the exception reaches the caller; there is no clean
way round it in 0.60, so the ``fast`` extra asks for numba 0.61 or later,
and `warn_if_too_old` warns, when `flc_blocks.simulation` is imported,
where an older numba is installed all the same.
"""

import copy
import functools
import threading
import warnings
from contextlib import contextmanager

from ..validation import FlcBlocksWarning

try:
    import numba
    from numba.core import inline_closurecall, ir, ir_utils
except ImportError:                         # the fallback: plain Python
    numba = None

__all__ = ["compiling", "warn_if_too_old", "numba_version", "FIXED_IN",
           "MINIMUM"]

#: the first numba release that renames a dynamic raise's arguments itself
FIXED_IN = (0, 67)
#: the oldest numba release the simulator works with (pyproject's ``fast``)
MINIMUM = (0, 61)


def numba_version():
    """numba's release as (major, minor), e.g. (0, 61)."""
    return tuple(int(v) for v in numba.__version__.split(".")[:2])


def _visit_dynamic_raise(stmt, callback, cbdata):
    """numba 0.67's case of ``visit_vars_stmt`` for a dynamic raise."""
    stmt.exc_args = ir_utils.visit_vars_inner(stmt.exc_args, callback, cbdata)


class _OneMemo:
    """The `copy` module as numba's inliner uses it, ``deepcopy`` with one
    memo for all of an inlining's copies (module notes)."""

    def __init__(self):
        self.memo = {}

    def deepcopy(self, x, memo=None):
        return copy.deepcopy(x, self.memo if memo is None else memo)

    def __getattr__(self, name):
        return getattr(copy, name)


def _with_one_memo(inline_ir):
    @functools.wraps(inline_ir)
    def inline_ir_one_memo(*args, **kwargs):
        # numba compiles under its global compiler lock: one inlining at a
        # time sees the module's `copy`
        saved, inline_closurecall.copy = inline_closurecall.copy, _OneMemo()
        try:
            return inline_ir(*args, **kwargs)
        finally:
            inline_closurecall.copy = saved
    return inline_ir_one_memo


_DEPTH = [0]
_LOCK = threading.RLock()


@contextmanager
def compiling():
    """numba as the simulator compiles with it, for the ``with`` block
    only (module notes): the dynamic-raise backport (numba before 0.67)
    and one scope copy per inlining.  Nested uses apply them once;
    numba's own functions and tables are restored when the outermost
    ends.

    Examples
    --------
    >>> from numba.core.inline_closurecall import InlineWorker
    >>> own = InlineWorker.inline_ir
    >>> with compiling():
    ...     InlineWorker.inline_ir is own
    False
    >>> InlineWorker.inline_ir is own
    True
    """
    if numba is None:
        yield
        return
    with _LOCK:
        if _DEPTH[0] == 0:
            worker = inline_closurecall.InlineWorker
            own = worker.__dict__.get("inline_ir")
            patched = own is not None and getattr(
                inline_closurecall, "copy", None) is copy
            if patched:
                worker.inline_ir = _with_one_memo(own)
            kinds = [] if numba_version() >= FIXED_IN else [
                kind for kind in (ir.DynamicRaise, ir.DynamicTryRaise)
                if kind not in ir_utils.visit_vars_extensions]
            for kind in kinds:
                ir_utils.visit_vars_extensions[kind] = _visit_dynamic_raise
        _DEPTH[0] += 1
        try:
            yield
        finally:
            _DEPTH[0] -= 1
            if _DEPTH[0] == 0:
                if patched:
                    worker.inline_ir = own
                for kind in kinds:
                    ir_utils.visit_vars_extensions.pop(kind, None)


def warn_if_too_old():
    """Warn where the installed numba is older than `MINIMUM`.

    Returns
    -------
    bool
        True where it warned.

    Examples
    --------
    >>> warn_if_too_old() == (numba is not None and numba_version() < MINIMUM)
    True
    """
    if numba is None or numba_version() >= MINIMUM:
        return False
    warnings.warn(
        f"flc_blocks: numba {numba.__version__} is older than "
        f"{'.'.join(map(str, MINIMUM))}: it does not propagate exceptions "
        "raised in the table tier's kernel calls, so kernel faults may go "
        "unreported; pip install 'flc_blocks[fast]' for a newer numba",
        FlcBlocksWarning, stacklevel=2)
    return True
