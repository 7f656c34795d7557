"""One cold start, in this fresh process: run by ``bench_simulate.py
--cold`` with ``FLC_BLOCKS_CACHE`` and ``NUMBA_CACHE_DIR`` pointed at empty
folders; prints one line of JSON.

Run:  python benchmarks/cold_start.py simulate flc-sldo   # fb.simulate
      python benchmarks/cold_start.py floor flc-bndo      # floors.py's
      python benchmarks/cold_start.py control             # import control
      python benchmarks/cold_start.py aot-build KIND DIR  # numba.pycc
      python benchmarks/cold_start.py aot-run KIND DIR    # its first run

``simulate KIND``: the first ``fb.simulate`` of 60 s
``sample(closed_loop(KIND), 0.001)`` (FLC-SLDO with its filter front,
the realization the floor writes out), from the process's first line:
imports (python-control's measured apart), build, compile, run.
``floor KIND``: the hand-written single numba function of the same
equations (`floors.floor_run`, `floors.bndo_floor_run`), compiled and run
once, no python-control imported.  ``control``: ``import control`` after
numpy and numba.

Both compiling kinds record numba's events (`numba.core.event`): the
seconds of each top-level compile, of each compiled function's own part
(its nested compiles taken out), grouped by where the function comes from,
and the seconds with numba's LLVM lock held.
"""

import time

START = time.perf_counter()

import json                                                 # noqa: E402
import sys                                                  # noqa: E402
from collections import defaultdict                         # noqa: E402
from contextlib import ExitStack                            # noqa: E402
from pathlib import Path                                    # noqa: E402

import numpy as np                                          # noqa: E402
import numba                                                # noqa: E402
from numba.core import event                                # noqa: E402

HERE = Path(__file__).resolve().parent
NUMBA_IMPORTED = time.perf_counter() - START
DT = 1e-3


def where(dispatcher):
    """The group a compiled function's seconds are counted in."""
    fn = dispatcher.py_func
    module = getattr(fn, "__module__", None) or "?"
    if module.startswith("flc_blocks_tables"):
        return "table interpreter"
    if module.startswith("flc_blocks_kernel"):
        return "kernels' shared functions (SHARED)"
    if module.startswith("flc_blocks_fused") or module == "?":
        return "fused program (generated run)"
    if module.startswith("flc_blocks_helpers"):
        return "helpers"
    if module.startswith("numba.typed") or module.startswith("numba.cpython"):
        return "numba typed List and builtins"
    if module.startswith("flc_blocks."):
        return module.split(".", 1)[1] + " (inlined kernel functions)"
    return module


def summarize(compiles, locks):
    """Seconds by group: own (nested compiles taken out), top-level
    compiles, and LLVM-lock seconds (not nested)."""
    own, top = defaultdict(float), defaultdict(float)
    stack = []                              # [group, start, children]
    for stamp, ev in compiles:
        if ev.is_start:
            stack.append([where(ev.data["dispatcher"]), stamp, 0.0])
        else:
            group, begin, children = stack.pop()
            took = stamp - begin
            own[group] += took - children
            if stack:
                stack[-1][2] += took
            else:
                top[group] += took
    llvm, depth, begin = 0.0, 0, 0.0
    for stamp, ev in locks:
        if ev.is_start:
            if depth == 0:
                begin = stamp
            depth += 1
        else:
            depth -= 1
            if depth == 0:
                llvm += stamp - begin
    return {"own": dict(own), "top": dict(top), "llvm": llvm,
            "compile": sum(top.values())}


def simulate(kind):
    out = {"numba_import": NUMBA_IMPORTED}
    start = time.perf_counter()
    import control                                          # noqa: F401
    out["control_import"] = time.perf_counter() - start
    start = time.perf_counter()
    sys.path.insert(0, str(HERE.parent))
    import flc_blocks as fb
    out["flc_blocks_import"] = time.perf_counter() - start
    start = time.perf_counter()
    extra = {"front": fb.differentiator()} if kind == "flc-sldo" else {}
    loop = fb.sample(fb.closed_loop(fb.controller(kind, **extra)), DT)
    T = fb.paper_time(60.0, DT)
    d = fb.paper_disturbance(T)
    X0 = fb.initial_state(loop, 1.0, 1.0)
    out["build"] = time.perf_counter() - start
    start = time.perf_counter()
    r = fb.simulate(loop, T, d, X0)
    out["simulate"] = time.perf_counter() - start
    info = fb.program_info(loop)
    out["tier"], out["origin"] = info["tier"], info["origin"]
    out["x1_end"] = float(r.outputs["x1"][-1])
    return out


def floor(kind):
    sys.path.insert(0, str(HERE))
    from floors import bndo_floor_run, floor_run
    T = np.arange(60001) * DT
    d = np.sin(T)                   # any input: the compile is the point
    out = {"numba_import": NUMBA_IMPORTED}
    start = time.perf_counter()
    if kind == "flc-sldo":
        x0 = np.zeros(41)
        x0[5:40] = 1.0
        Y = np.empty((4, T.size))
        floor_run(T, d, x0, 1.0, 1.0, 10.0, 1.0, 10.0, 0.7, 0.1, 0.1, Y)
    else:
        Y = np.empty(T.size)
        bndo_floor_run(np.zeros(3), d, 1.0, 1.0, 10.0, DT, Y)
    out["simulate"] = time.perf_counter() - start
    return out


#: numba's ahead-of-time signatures of the floors (numba.pycc)
AOT = {"flc-sldo": ("floor_run", "void(f8[::1], f8[::1], f8[::1], f8, f8, "
                    "f8, f8, f8, f8, f8, f8, f8[:, ::1])"),
       "flc-bndo": ("bndo_floor_run", "void(f8[::1], f8[::1], f8, f8, f8, "
                    "f8, f8[::1])")}


def aot_build(kind, folder):
    """numba's ahead-of-time compiler (`numba.pycc`, pending deprecation)
    builds the floor of ``kind`` as an extension module in ``folder``."""
    import warnings
    sys.path.insert(0, str(HERE))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from numba.pycc import CC
    import floors
    name, sig = AOT[kind]
    cc = CC(f"aot_{name}")
    cc.output_dir = folder
    cc.export(name, sig)(getattr(floors, name).py_func)
    start = time.perf_counter()
    cc.compile()
    return {"build": time.perf_counter() - start}


def aot_run(kind, folder):
    """The floor of ``kind`` imported from its ahead-of-time build (after
    python-control's import, as a package shipping it would) and run."""
    import control                                          # noqa: F401
    sys.path.insert(0, folder)
    name = AOT[kind][0]
    module = __import__(f"aot_{name}")
    T = np.arange(60001) * DT
    d = np.sin(T)
    if kind == "flc-sldo":
        x0 = np.zeros(41)
        x0[5:40] = 1.0
        getattr(module, name)(T, d, x0, 1.0, 1.0, 10.0, 1.0, 10.0, 0.7, 0.1,
                              0.1, np.empty((4, T.size)))
    else:
        getattr(module, name)(np.zeros(3), d, 1.0, 1.0, 10.0, DT,
                              np.empty(T.size))
    return {}


def main():
    what, *rest = sys.argv[1:]
    if what in ("aot-build", "aot-run"):
        out = (aot_build if what == "aot-build" else aot_run)(*rest)
        out["total"] = time.perf_counter() - START
        print(json.dumps(out))
        return
    if what == "control":
        start = time.perf_counter()
        import control                                      # noqa: F401
        out = {"control_import": time.perf_counter() - start}
    else:
        with ExitStack() as stack:
            compiles = stack.enter_context(
                event.install_recorder("numba:compile"))
            locks = stack.enter_context(
                event.install_recorder("numba:llvm_lock"))
            out = (simulate if what == "simulate" else floor)(rest[0])
        out["events"] = summarize(compiles.buffer, locks.buffer)
    out["total"] = time.perf_counter() - START
    out["numba"] = numba.__version__
    print(json.dumps(out))


if __name__ == "__main__":
    main()
