"""numba releases: a fix backported to the older ones the ``fast`` extra
allows, a faster copy in numba's inliner, and a warning below the oldest.

The first two change numba only while the simulator compiles its own
functions (`compiling`, around each of its compiles); numba's
``InlineWorker.inline_ir`` and its table of statement visitors are numba's
own again after each, so a user's code is compiled by numba as released.

* **A run-time ``raise`` in an inlined kernel** (numba before 0.67).
  Inlining renames the inlined function's variables, but before 0.67 not
  the arguments of a ``raise`` with run-time values (``ir.DynamicRaise``
  has no case in ``visit_vars_stmt``), so lowering the laws' guard
  (`flc_blocks.controllers`: ``raise FloatingPointError(..., x1, x2,
  bx)``) fails with ``KeyError: 'x1'``.  numba 0.67 added the case (pull
  request 10702); `compiling` registers the same two lines through
  numba's hook ``numba.core.ir_utils.visit_vars_extensions``.
* **One copy of a function's scope per inlining** (every release).
  ``InlineWorker.inline_ir`` deep-copies the inlined IR block by block;
  every block refers to the function's one ``ir.Scope``, so each block's
  copy copies all V variables again (B V copies for B blocks).
  `compiling` gives the blocks of an inlining one memo, as one
  ``copy.deepcopy`` of them all would: the same IR and the same machine
  code (tested), and the learner's kernel compiles in 2.1 s instead of
  2.6 s (``inline_inlinables`` 0.2 s instead of 1.1 s).
* **Exceptions in first-class function calls** (numba before 0.61).
  numba 0.60 prints an exception raised in a call through a first-class
  function (the table interpreter's kernel calls) and goes on (numba issue
  8246), so a kernel's fault would go unreported; the ``fast`` extra asks
  for 0.61, and `warn_if_too_old` warns where an older numba is installed.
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
