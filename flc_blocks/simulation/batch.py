"""`simulate_batch`: many runs of one diagram (noise seeds, sweeps, Monte
Carlo), in bounded memory.

Each run is checked, simulated and turned into its response (or its row of
summaries) on its own: with a per-run reduction nothing but the table grows
with the number of runs, and with inputs given as a function of the run
index (``Us=lambda i: ...``) not even the inputs are all held at once.
Runs go to one thread per core (the compiled program releases the GIL), or
to any `concurrent.futures` executor in chunks.
"""

import os
from concurrent.futures import ThreadPoolExecutor, as_completed, wait, \
    FIRST_COMPLETED

import numpy as np

from threading import Event

from ..validation import check_params
from .programs import program
from .run import (check_hold, check_inputs, check_outputs, check_state,
                  check_substeps, check_times, integrate, response)

__all__ = ["simulate_batch", "SUMMARIES"]

#: named per-run summaries of a signal v over a window of time
SUMMARIES = {
    "peak": lambda v: np.max(np.abs(v)),
    "rms": lambda v: np.sqrt(np.mean(v ** 2)),
    "mean": np.mean,
    "min": np.min,
    "max": np.max,
    "final": lambda v: v[-1],
    "mse": lambda v: np.mean(v ** 2),      # of the signal minus a reference
}


def simulate_batch(sys, T, Us, X0s=0., params=None, *, substeps=None,
                   compile=None, input_hold="linear", keep_states=None,
                   outputs=None, reduce=None, stream=False,
                   ignore_errors=False, nruns=None, executor=None,
                   chunks=None):
    """Simulate many runs of one diagram: noise seeds, sweeps, Monte Carlo.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        As for `flc_blocks.simulate`.
    T : array_like
        Time points shared by all runs.
    Us : sequence, 3-D array or callable
        One input per run, each as `flc_blocks.simulate` takes ``U``; a 3-D
        array ``(nruns, ninputs, len(T))``; or a function ``Us(i)``
        returning run i's input (with ``nruns``), so that 10,000 inputs are
        never held at once.
    X0s : array_like, optional
        One initial state for all runs (1-D or a number) or one per run
        (2-D, ``(nruns, nstates)``).
    params : dict or sequence of dict, optional
        One parameter dict for all runs, or one per run.
    substeps, compile, input_hold : optional
        As for `flc_blocks.simulate`.
    keep_states : bool, optional
        Keep the state trajectories (``nruns * nstates * len(T)`` floats).
        None (default): kept, as `flc_blocks.simulate` keeps them, unless
        ``outputs`` or ``reduce`` is given (a memory-lean batch); True or
        False: kept or not.
    outputs : list of str, optional
        The outputs kept (default: all); the others are computed but not
        stored.
    reduce : callable or dict, optional
        Return a table instead of responses.  A function of a run's
        response returning a number or a dict of numbers; or named
        summaries ``{column: (stat, signal[, reference][, (t0, t1)])}``
        with ``stat`` one of `SUMMARIES` (``"mse"`` takes a reference: an
        input or output name, or an array of ``len(T)`` values), ``signal``
        an output (or input) name and the optional window ``t0 <= t <=
        t1``.
    stream : bool, optional
        Return an iterator of ``(i, result)`` pairs yielded as runs finish
        (in the order they finish), the result a response or, with
        ``reduce``, a row dict.
    ignore_errors : bool, optional
        False (default): a run's numerical fault raises, naming the run.
        True: the run's response ends at the fault with ``success`` False;
        in a table its values are NaN and its ``success`` False.
    nruns : int, optional
        The number of runs when ``Us`` is a function (otherwise given by
        the lengths of ``Us``, ``X0s``, ``params``).
    executor : concurrent.futures.Executor, optional
        Where to run the chunks of runs: anything with ``submit`` returning
        futures (a ``ThreadPoolExecutor``, a ``ProcessPoolExecutor``, a Dask
        ``distributed.Client``).  Each task is ``simulate_batch`` on a chunk,
        so the system, the inputs and ``reduce`` must be picklable; a worker
        process compiles its program or loads it from its disk cache.
        Without an executor the compiled program runs in one thread per
        core; the Python fallback runs in the calling thread.
    chunks : int, optional
        Number of tasks (or threads); the executor's worker count, or the
        number of cores, by default.

    Returns
    -------
    control.TimeResponseList or dict or iterator
        One `control.TimeResponseData` per run, in the order of the runs;
        with ``reduce``, a table: a dict of columns (numpy arrays of one
        value per run: ``run``, the reduction's columns, ``success``),
        ready for ``pandas.DataFrame(table)``; with ``stream``, an iterator
        of ``(i, result)``.

    Examples
    --------
    A sweep of k1 on the discrete FLC loop:

    >>> import numpy as np, flc_blocks as fb
    >>> loop = fb.sample(fb.closed_loop("flc"), 0.001)
    >>> T = fb.paper_time(1.0, 0.001)
    >>> runs = simulate_batch(loop, T, [0.0] * 3, fb.initial_state(loop, 1.0, 1.0),
    ...                       [{"k1": k} for k in (2.0, 3.0, 4.0)],
    ...                       compile=False)
    >>> [round(float(r.outputs["x1"][-1]), 4) for r in runs]
    [0.8664, 0.726, 0.6009]

    The same sweep as a table of summaries:

    >>> table = simulate_batch(
    ...     loop, T, [0.0] * 3, fb.initial_state(loop, 1.0, 1.0),
    ...     [{"k1": k} for k in (2.0, 3.0, 4.0)], compile=False,
    ...     reduce={"x1_end": ("final", "x1"), "u_peak": ("peak", "u")})
    >>> table["x1_end"].round(4).tolist()
    [0.8664, 0.726, 0.6009]
    """
    runs = _Runs(Us, X0s, check_params(sys, params), nruns)
    if executor is not None:
        items = _on_executor(sys, T, runs, executor, chunks, dict(
            substeps=substeps, compile=compile, input_hold=input_hold,
            keep_states=keep_states, outputs=outputs, reduce=reduce,
            ignore_errors=ignore_errors))
    else:
        items = _local(sys, T, runs, substeps, compile, input_hold,
                       keep_states, outputs, reduce, ignore_errors, chunks)
    if stream:
        return items
    results = [None] * runs.n
    for i, item in items:
        results[i] = item
    if reduce is None:
        from control import TimeResponseList
        return TimeResponseList(results)
    return _table(results)


# ------------------------------------------------------------ the runs


class _Runs:
    """Per-run arguments (input, initial state, params) of n runs."""

    def __init__(self, Us, X0s, params, nruns):
        if isinstance(Us, np.ndarray) and Us.ndim == 3:
            Us = list(Us)
        self.lazy = callable(Us)
        if not self.lazy and (not isinstance(Us, (list, tuple)) or not Us):
            raise ValueError("Us: expected a non-empty sequence with one "
                             "input per run, a 3-D array or a function of "
                             "the run index")
        X0 = np.asarray(X0s, dtype=float)
        if X0.ndim > 2:
            raise ValueError(f"X0s: expected one state (1-D) or one per run "
                             f"(2-D), got shape {X0.shape}")
        self.X0 = list(X0) if X0.ndim == 2 else [X0]
        if params is None or isinstance(params, dict):
            self.P = [params]
        elif isinstance(params, (list, tuple)) and all(
                p is None or isinstance(p, dict) for p in params):
            self.P = list(params)
        else:
            raise TypeError("params: expected a dict or a sequence of "
                            f"dicts, got {type(params).__name__}")
        if nruns is not None and (isinstance(nruns, bool) or not isinstance(
                nruns, (int, np.integer)) or nruns < 1):
            raise ValueError(f"nruns: must be a positive integer, got "
                             f"{nruns!r}")
        sizes = {"X0s": len(self.X0), "params": len(self.P)}
        if not self.lazy:
            sizes["Us"] = len(Us)
        if nruns is not None:
            sizes["nruns"] = int(nruns)
        n = max(sizes.values())
        if self.lazy and nruns is None and n == 1 and not (
                len(self.X0) > 1 or len(self.P) > 1):
            raise ValueError("nruns: needed when Us is a function")
        for key, size in sizes.items():
            if size not in (1, n) or (key == "nruns" and size != n):
                raise ValueError(f"{key}: {size} runs where the other "
                                 f"arguments give {n}")
        self.Us, self.n = Us, n

    def get(self, i):
        U = self.Us(i) if self.lazy else self.Us[i if len(self.Us) > 1
                                                 else 0]
        return (U, self.X0[i if len(self.X0) > 1 else 0],
                self.P[i if len(self.P) > 1 else 0])

    def part(self, indices):
        """The arguments of the runs ``indices``, for a task."""
        if self.lazy:
            Us = _Subset(self.Us, list(indices))
        else:
            Us = [self.Us[i if len(self.Us) > 1 else 0] for i in indices]
        X0 = np.array([self.X0[i if len(self.X0) > 1 else 0]
                       for i in indices])
        P = [self.P[i if len(self.P) > 1 else 0] for i in indices]
        return Us, X0, P


class _Subset:
    """Picklable ``Us`` of a chunk: run j of the chunk is run indices[j]."""

    def __init__(self, source, indices):
        self.source, self.indices = source, indices

    def __call__(self, j):
        return self.source(self.indices[j])


def _check_chunks(chunks, default, n):
    if chunks is None:
        return max(1, min(default, n))
    if isinstance(chunks, bool) or not isinstance(chunks, (int, np.integer)) \
            or chunks < 1:
        raise ValueError(f"chunks: must be a positive integer, got "
                         f"{chunks!r}")
    return min(int(chunks), n)


def _reducer(reduce, sys, labels, T):
    """A function response -> row dict, checked before any run."""
    if reduce is None:
        return None
    if callable(reduce):
        def row(resp):
            value = reduce(resp)
            if isinstance(value, dict):
                return {k: float(v) for k, v in value.items()}
            try:
                return {"value": float(value)}
            except (TypeError, ValueError):
                raise TypeError("reduce: must return a number or a dict of "
                                f"numbers, got {type(value).__name__}") \
                    from None
        return row
    if not isinstance(reduce, dict) or not reduce:
        raise TypeError("reduce: expected a function of the response or a "
                        "dict {column: (stat, signal, ...)}")
    specs = {}
    for column, spec in reduce.items():
        specs[column] = _summary_spec(column, spec, sys, labels, T)

    def row(resp):
        t = resp.time
        out = {}
        for column, (stat, get, ref, window) in specs.items():
            mask = (t >= window[0]) & (t <= window[1])
            if not mask.any():
                out[column] = np.nan
                continue
            v = get(resp)[mask]
            if ref is not None:
                v = v - ref(resp)[mask]
            out[column] = float(SUMMARIES[stat](v))
        return out
    return row


def _summary_spec(column, spec, sys, labels, T):
    if not isinstance(spec, (tuple, list)) or len(spec) < 2:
        raise ValueError(f"reduce: '{column}': expected (stat, signal"
                         f"[, reference][, (t0, t1)]), got {spec!r}")
    stat, signal, *rest = spec
    if stat not in SUMMARIES:
        raise ValueError(f"reduce: '{column}': unknown stat {stat!r}; "
                         f"one of {sorted(SUMMARIES)}")
    window = (-np.inf, np.inf)
    if rest and isinstance(rest[-1], (tuple, list)) and len(rest[-1]) == 2:
        window = tuple(float(v) for v in rest.pop())
    ref = None
    if stat == "mse":
        if len(rest) != 1:
            raise ValueError(f"reduce: '{column}': 'mse' needs a reference "
                             "signal name or array")
        ref = _getter(column, rest.pop(), sys, labels, T)
    if rest:
        raise ValueError(f"reduce: '{column}': unexpected {rest!r}")
    return stat, _getter(column, signal, sys, labels, T), ref, window


def _getter(column, signal, sys, labels, T):
    if isinstance(signal, str):
        if signal in labels:
            k = list(labels).index(signal)
            return lambda resp: np.atleast_2d(resp.outputs)[k]
        if signal in sys.input_labels:
            k = sys.input_labels.index(signal)
            return lambda resp: np.atleast_2d(resp.inputs)[k]
        raise ValueError(f"reduce: '{column}': '{signal}' is not a kept "
                         f"output {list(labels)} or an input "
                         f"{sys.input_labels}")
    values = np.asarray(signal, dtype=float)
    if values.shape != (len(T),):
        raise ValueError(f"reduce: '{column}': a reference array needs "
                         f"{len(T)} values, got shape {values.shape}")
    return lambda resp: values[:resp.time.size]


def _local(sys, T, runs, substeps, compile, input_hold, keep_states,
           outputs, reduce, ignore_errors, chunks):
    """(i, result) of every run, computed in this process."""
    prog = program(sys, compile)
    T = check_times(sys, T)
    substeps = check_substeps(sys, substeps)
    hold = check_hold(input_hold)
    sel, labels = check_outputs(sys, outputs)
    row = _reducer(reduce, sys, labels, T)
    keep = bool(keep_states) if keep_states is not None else (
        outputs is None and reduce is None)

    stop = Event()

    def one(i):
        U, X0, p = runs.get(i)
        U = check_inputs(sys, T, U, f"Us[{i}]")
        x0 = check_state(sys, X0, f"X0s[{i}]")
        packed = prog.pack(p)
        Y, X, steps, error = integrate(sys, prog, T, U, x0, packed, substeps,
                                       None, hold, sel, keep, stop)
        if error is not None:
            if not ignore_errors:
                raise FloatingPointError(f"run {i}: {error}") from error
            if row is not None:
                return {"__failed__": str(error)}
            Y, U = Y[:, :steps], U[:, :steps]
            X = X[:, :steps] if X is not None else None
        resp = response(sys, T[:Y.shape[1]], Y, X, U, p, labels,
                        error=error)
        return resp if row is None else row(resp)

    k = _check_chunks(chunks, os.cpu_count() or 1, runs.n)
    if k == 1 or not prog.compiled:
        return ((i, one(i)) for i in range(runs.n))
    return _threaded(one, runs.n, k, stop)


def _threaded(one, n, k, stop):
    """Run one(i) for i < n on k threads, at most 2 k runs in flight, and
    yield (i, result) as they finish; on leaving early (an error, Ctrl-C),
    ``stop`` ends the runs in flight at their next chunk."""
    with ThreadPoolExecutor(k) as pool:
        pending, nxt = {}, 0
        try:
            while nxt < n or pending:
                while nxt < n and len(pending) < 2 * k:
                    pending[pool.submit(one, nxt)] = nxt
                    nxt += 1
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    i = pending.pop(future)
                    yield i, future.result()
        finally:
            stop.set()
            for future in pending:
                future.cancel()


def _on_executor(sys, T, runs, executor, chunks, options):
    """(i, result) of every run, in chunks on an executor."""
    workers = getattr(executor, "_max_workers", None)
    if workers is None and hasattr(executor, "ncores"):      # dask Client
        workers = sum(executor.ncores().values())
    k = _check_chunks(chunks, workers or os.cpu_count() or 1, runs.n)
    parts = [p for p in np.array_split(np.arange(runs.n), k) if p.size]
    futures = {}
    for part in parts:
        Us, X0, P = runs.part(part)
        futures[executor.submit(
            simulate_batch, sys, T, Us, X0, P, nruns=len(part), chunks=1,
            **options)] = part

    def items():
        for future in as_completed(futures):
            part, result = futures[future], future.result()
            if options["reduce"] is None:
                for j, resp in enumerate(result):
                    yield int(part[j]), resp
            else:
                for j in range(len(part)):
                    yield int(part[j]), {key: result[key][j]
                                         for key in result if key != "run"}
    return items()


def _table(rows):
    """Columns of the rows: run, the values, success (and message)."""
    keys = None
    for r in rows:
        if "__failed__" not in r:
            keys = [k for k in r if k not in ("success", "message")]
            break
    keys = keys or []
    table = {"run": np.arange(len(rows))}
    for key in keys:
        column = np.full(len(rows), np.nan)
        for i, r in enumerate(rows):
            if "__failed__" in r:
                continue
            if key not in r:
                raise ValueError(f"reduce: run {i} gives no '{key}'")
            column[i] = r[key]
        table[key] = column
    table["success"] = np.array([r.get("success", "__failed__" not in r)
                                 for r in rows], dtype=bool)
    table["message"] = [r.get("message", r.get("__failed__")) for r in rows]
    return table
