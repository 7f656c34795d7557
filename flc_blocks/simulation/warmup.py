"""Compiling ahead of a first run: `warmup`.

A fresh machine (a hosted notebook, a classroom image) has an empty disk
cache, so the first `flc_blocks.simulate` of each structure compiles its
program (seconds; ``benchmarks/bench_simulate.py --cold``).  `warmup`
pays that once, ahead, for the systems given: each fused program is
compiled (or loaded) and put on the disk cache, and so is the table
interpreter, with which a structure met later starts at once from tables
(`flc_blocks.simulation.programs.Program.tier_for`).  ``flc-blocks warmup`` runs it
on the paper's loops.
"""

import time

from . import cache, programs

__all__ = ["warmup"]


def warmup(systems, tables=True, report=None):
    """Compile the fused programs of ``systems`` (and the table
    interpreter) into the disk cache, before any run.

    Parameters
    ----------
    systems : iterable of control.NonlinearIOSystem
        As for `flc_blocks.simulate`; structures met twice are compiled
        once.
    tables : bool
        Also compile the table interpreter (once per machine).
    report : callable, optional
        Called with one line of text before and after each compile (the
        progress).

    Returns
    -------
    list of (str, str, float)
        Per program: the system's name, its origin (``"compiled"``,
        ``"disk cache"`` or ``"python"``, see `flc_blocks.program_info`)
        and the seconds it took; the interpreter last, named
        ``"table interpreter"``.

    Examples
    --------
    >>> import flc_blocks as fb
    >>> from flc_blocks.simulation.warmup import warmup
    >>> done = warmup([fb.sample(fb.closed_loop("flc"), 0.001)], tables=False)
    >>> [(name, origin in ("compiled", "disk cache")) for name, origin, _
    ...  in done]
    [('flc', True)]
    """
    systems = list(systems)
    say = report or (lambda text: None)
    done, total = [], len(systems) + bool(tables)
    for i, sys in enumerate(systems, 1):
        say(f"[{i}/{total}] {sys.name}: compiling ...")
        start = time.perf_counter()
        bound = programs.program(sys, "fused")
        bound.program.ready("fused")
        took = time.perf_counter() - start
        done.append((sys.name, bound.program.origin, took))
        say(f"[{i}/{total}] {sys.name}: {bound.program.origin}, "
            f"{took:.1f} s")
    if tables and cache.numba is not None:
        say(f"[{total}/{total}] table interpreter: compiling ...")
        start = time.perf_counter()
        stats = getattr(cache.interpreter().interpret, "stats", None)
        took = time.perf_counter() - start
        origin = "disk cache" if stats and stats.cache_hits else "compiled"
        done.append(("table interpreter", origin, took))
        say(f"[{total}/{total}] table interpreter: {origin}, {took:.1f} s")
    return done
