"""Command line: ``flc-blocks reproduce --out results/``.

``flc-blocks reproduce`` (also ``python -m flc_blocks reproduce``) reruns
the paper's study, `flc_blocks.reproduce`, and writes its figures, tables,
REPORT.md and manifest.json into one folder.  Every argument is checked
before anything heavy is imported or simulated: a bad one exits with status
2 and one line naming the argument and the rule it breaks (every value has
a stated range, `RANGES`), having written nothing.  Before the runs it
says how many there will be and, from this machine's earlier runs, how long
they take.  Ctrl-C (or SIGTERM) stops a run with one line, status 130 (143
for SIGTERM), the output folder as it was.  ``flc-blocks --version`` prints
the version.
"""

import argparse
import ast
import math
import signal
import sys
import time

__all__ = ["main", "RANGES"]

PROG = "flc-blocks"

#: The range of each command-line value (inclusive).  --seeds and
#: --study-seeds bound the Monte Carlo (1000 seeds are 6000 runs of Table 1
#: alone); --snr the levels where the noise model means something: below
#: -10 dB the noise power is more than ten times the state's, so the
#: measurement is mostly noise; from 300 dB on its standard deviation is
#: 1e-15 of the state's, at the rounding of a double; --dt from 0.1 ms to
#: the horizon / 60 (at least 60 steps), a whole number of steps in it.
RANGES = {"--seeds": (2, 1000), "--study-seeds": (2, 200),
          "--seed": (0, 2 ** 32 - 1), "--snr": (-10.0, 300.0),
          "--dt": (1e-4, None)}

#: Options whose value may start with "-" (a negative number).
_VALUED = ("--snr", "--seed", "--seeds", "--study-seeds", "--dt", "--set")


class _Parser(argparse.ArgumentParser):
    """argparse, with errors as one line (no usage block) and status 2."""

    def error(self, message):
        raise _BadArgument(f"{self.prog}: error: {message}")


class _BadArgument(Exception):
    pass


def _number_list(text):
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated numbers, got {text!r}") from None
    low, high = RANGES["--snr"]
    bad = [v for v in values if not (math.isfinite(v) and low <= v <= high)]
    if bad:
        raise argparse.ArgumentTypeError(
            f"SNRs must be dB values in [{low:g}, {high:g}] (negative: more "
            f"noise than signal), got {text!r}")
    if len(set(values)) != len(values):
        raise argparse.ArgumentTypeError(f"each SNR once, got {text!r}")
    return values


def _count(flag):
    low, high = RANGES[flag]

    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected an integer in [{low}, {high}], got {text!r}") \
                from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(
                f"must be in [{low}, {high}], got {value}")
        return value
    return parse


def _dt(text):
    if text.lower() in ("0", "continuous", "c"):
        return 0.0
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected 'continuous' or a sample time in s, got {text!r}") \
            from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be > 0 (or 'continuous'), "
                                         f"got {text!r}")
    return value


def _divisors(horizon, near):
    """Round sample times (1, 1.25, 2, 2.5, 4, 5, 8 times a power of ten)
    in --dt's range that divide ``horizon``: the nearest below and above
    ``near``."""
    low, high = RANGES["--dt"][0], horizon / 60
    good = sorted({m * 10.0 ** k for k in range(-4, 3)
                   for m in (1, 1.25, 2, 2.5, 4, 5, 8)
                   if low <= m * 10.0 ** k <= high * (1 + 1e-12)
                   and _whole(horizon, m * 10.0 ** k)})
    below = [v for v in good if v < near][-2:]
    return below + [v for v in good if v > near][:2]


def _whole(horizon, dt):
    n = round(horizon / dt)
    return n >= 1 and abs(n * dt - horizon) <= 1e-9 * max(1.0, horizon)


def _check_dt(dt, horizon):
    """--dt against the horizon: in range, a whole number of steps."""
    if not dt:
        return
    low, high = RANGES["--dt"][0], horizon / 60
    if not (low <= dt <= high * (1 + 1e-12)) or not _whole(horizon, dt):
        near = ", ".join(f"{v:g}" for v in _divisors(horizon, dt))
        rule = (f"must be in [{low:g}, {high:g}] s (at least 60 steps)"
                if not low <= dt <= high * (1 + 1e-12) else
                f"{dt:g} s is not a whole number of steps")
        raise ValueError(f"--dt: {rule} in the {horizon:g} s horizon; "
                         f"values that divide it: {near}")


def _controllers(text):
    from .reproduce.study import KINDS
    kinds = tuple(k.strip() for k in text.split(","))
    bad = [k for k in kinds if k not in KINDS]
    if bad or len(set(kinds)) != len(kinds):
        raise argparse.ArgumentTypeError(
            f"choose each at most once from {','.join(KINDS)}, got {text!r}")
    return kinds


def _assignment(text):
    from .reproduce.study import PAPER_PARAMETERS, check_setting
    key, sep, raw = text.partition("=")
    key = key.strip()
    if sep and key == "l":                       # the old spelling
        values = _assignment(f"x0={raw}")[0][1]
        return [("l1", values[0]), ("l2", values[1])]
    if not sep or key not in PAPER_PARAMETERS:
        raise argparse.ArgumentTypeError(
            f"expected NAME=VALUE with NAME one of "
            f"{', '.join(PAPER_PARAMETERS)}, got {text!r}")
    try:
        value = ast.literal_eval(raw.strip())
    except (ValueError, SyntaxError):
        value = raw.strip()                 # a word, e.g. innovation=bndo
    if isinstance(value, list):
        value = tuple(value)
    if isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if isinstance(value, tuple) and key != "n_mf":
        value = tuple(float(v) if isinstance(v, (int, float)) and
                      not isinstance(v, bool) else v for v in value)
    try:
        check_setting(key, value)
    except (ValueError, TypeError) as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return [(key, value)]


def _span(flag):
    """A flag's range as the help states it."""
    return " to ".join(f"{v:g}" if isinstance(v, float) else str(v)
                       for v in RANGES[flag])


def _parser():
    from .reproduce.study import INPUT_HOLDS, KINDS, Study
    from .sldo_options import DERIVATIVES
    paper = Study()
    parser = _Parser(
        prog=PROG,
        description="Kayacan & Fossen (2019) as python-control blocks.")
    parser.add_argument("--version", action="store_true",
                        help="print the version and exit")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)
    rep = sub.add_parser(
        "reproduce", help="rerun the paper's study: figures, metrics, "
                          "Table 1, REPORT.md",
        description="Rerun the paper's study and write its figures (PNG), "
                    "the metrics table and Table 1 (CSV and Markdown), "
                    "FLC-SLDO's numbers over alpha and the realizations, "
                    "the side studies, REPORT.md and manifest.json (what "
                    "made each file, and its SHA-256) into one folder.  "
                    "Fixed seeds: two runs write the same files.  Ctrl-C "
                    "stops it, the folder as it was (status 130).")
    rep.add_argument("--out", required=True, help="folder to write: made, "
                     "or replaced if empty or if every file in it is one "
                     "an earlier reproduction listed in its manifest.json "
                     "(otherwise refused, left as it is)")
    rep.add_argument("--quick", action="store_true",
                     help="3 s horizon, 2 seeds: a check of the pipeline, "
                          "not of the paper")
    rep.add_argument("--seeds", type=_count("--seeds"), help="Monte Carlo "
                     "seeds per learner and SNR for Table 1 (default "
                     f"{paper.seeds}, {_span('--seeds')})")
    rep.add_argument("--study-seeds", type=_count("--study-seeds"),
                     help="Monte Carlo seeds of the learner, peers and "
                          f"derivatives studies (default {paper.study_seeds}"
                          f", {_span('--study-seeds')})")
    rep.add_argument("--snr", type=_number_list,
                     help="SNRs of Table 1 and the bandwidth study in dB, "
                          f"comma-separated, each once, {_span('--snr')} "
                          f"(default {','.join(f'{v:g}' for v in paper.snr)})")
    rep.add_argument("--controllers", type=_controllers,
                     help="loops of the figures and metrics, "
                          f"comma-separated from {','.join(KINDS)}")
    rep.add_argument("--dt", type=_dt, default=0.0,
                     help="'continuous' (default: RK4 on a 1 ms grid) or "
                          "the sample time of the discrete realization, s: "
                          f"{RANGES['--dt'][0]:g} to the horizon / 60, a "
                          "whole number of steps in the horizon "
                          f"({paper.t_end:g} s; {Study.quick().t_end:g} s "
                          "with --quick)")
    rep.add_argument("--sampled", action="store_true",
                     help="with --dt: discretize every block separately "
                          "(sampled data) instead of the whole loop")
    rep.add_argument("--input-hold", choices=INPUT_HOLDS,
                     default="zoh",
                     help="inputs between samples of the continuous loops: "
                          "held (zoh, default) or interpolated (linear, "
                          "python-control's convention)")
    rep.add_argument("--set", type=_assignment, action="append", default=[],
                     metavar="NAME=VALUE",
                     help="override a paper parameter, e.g. alpha=0.3, "
                          "l1=5, x0=1,1, derivative=levant with L=30 "
                          f"(derivative: {', '.join(DERIVATIVES)}; "
                          "repeatable)")
    rep.add_argument("--seed", type=_count("--seed"), default=0,
                     help="base of the random streams (default 0, "
                          f"{_span('--seed')})")
    rep.add_argument("--full-run", metavar="FOLDER",
                     help="a full run's folder whose claims.csv a shorter "
                          "run's REPORT.md compares its verdicts with "
                          "(default: the committed full run, installed "
                          "with the package)")
    bar = rep.add_mutually_exclusive_group()
    bar.add_argument("--progress", dest="progress", action="store_const",
                     const="bar", default=None,
                     help="draw a progress bar (default on a terminal; "
                          "otherwise a line per stage)")
    bar.add_argument("--no-progress", dest="progress", action="store_const",
                     const="off", help="print nothing while running")
    warm = sub.add_parser(
        "warmup", help="compile the paper's programs into the disk cache "
                       "(a notebook's first cell, a classroom image)",
        description="Compile the fused programs of the paper's loops "
                    "(with and without noise inputs) and the table "
                    "interpreter into the disk cache "
                    "($FLC_BLOCKS_CACHE), a line per program on stderr, "
                    "so that later first runs load instead of compiling.")
    warm.add_argument("--dt", type=_dt, default=0.0,
                      help="as for reproduce: 'continuous' (default) or "
                           "the discrete realization's sample time, s")
    warm.add_argument("--quiet", action="store_true",
                      help="print nothing")
    return parser


def _warmup(args):
    from .reproduce.study import KINDS, Study
    from .simulation.warmup import warmup
    try:
        _check_dt(args.dt, Study().t_end)
        study = Study(dt=args.dt)
    except (ValueError, TypeError) as err:
        print(f"{PROG} warmup: error: {err}", file=sys.stderr)
        return 2
    loops = [study.loop(kind, noise=noise) for kind in KINDS
             for noise in (False, True)]
    warmup(loops, report=None if args.quiet else
           (lambda line: print(f"{PROG} warmup: {line}", file=sys.stderr)))
    return 0


def _study(args):
    from .reproduce.study import Study
    _check_dt(args.dt, (Study.quick() if args.quick else Study()).t_end)
    kw = {"dt": args.dt, "sampled": args.sampled, "seed": args.seed,
          "input_hold": args.input_hold,
          "params": dict(kv for pairs in args.set for kv in pairs)}
    if args.seeds is not None:
        kw["seeds"] = args.seeds
    if args.study_seeds is not None:
        kw["study_seeds"] = args.study_seeds
    if args.snr is not None:
        kw["snr"] = args.snr
    if args.controllers is not None:
        kw["controllers"] = args.controllers
    return Study.quick(**kw) if args.quick else Study(**kw)


def _check_full_run(folder):
    """--full-run: a folder with a claims.csv."""
    from pathlib import Path
    if not (Path(folder) / "claims.csv").is_file():
        raise ValueError(f"--full-run: {folder} has no claims.csv (the "
                         f"folder of a full reproduction)")


def _clean(path):
    """A path as the user would write it: no doubled or trailing slash."""
    from pathlib import Path
    return str(Path(path))


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised where SIGINT raises KeyboardInterrupt, so that a
    stopped run cleans up the same way."""


def _on_term(signum, frame):
    raise _Terminated()


class _Redeliver:
    """``sys.unraisablehook`` during a run: an interrupt raised inside a C
    callback (numba compiling: llvmlite's ctypes callbacks print and drop
    any exception) is not lost but delivered again 0.1 s later, until it
    reaches `main`; other unraisable errors go to ``hook``."""

    def __init__(self, hook):
        self.hook, self.timer = hook, None

    def __call__(self, unraisable):
        err = unraisable.exc_value
        if not isinstance(err, KeyboardInterrupt):
            return self.hook(unraisable)
        import _thread
        import threading
        signum = signal.SIGTERM if isinstance(err, _Terminated) else \
            signal.SIGINT
        self.timer = threading.Timer(0.1, _thread.interrupt_main, (signum,))
        self.timer.daemon = True
        self.timer.start()
        return None

    def stop(self):
        if self.timer is not None:
            self.timer.cancel()


def _after_interrupt(hook):
    """``sys.unraisablehook`` once a run is abandoned: the finalizers of
    compiler objects the interrupt left half-built (llvmlite's, numba's)
    fail as the process exits; their errors say nothing about the run and
    are not shown.  Others go to ``hook``."""
    def quiet(unraisable):
        where = getattr(unraisable.object, "__module__", None) or ""
        if not where.startswith(("llvmlite", "numba")):
            hook(unraisable)
    return quiet


def main(argv=None):
    """Run the command line; returns the exit status.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name (``sys.argv[1:]`` by default).

    Returns
    -------
    int
        0 on success, 1 if the run fails (e.g. the disk is full), 2 for a
        bad argument (one line on stderr, nothing written), 130 when
        interrupted (Ctrl-C), 143 when terminated (SIGTERM); then one line
        on stderr and the output folder as it was (and, for the rest of the
        process, no errors from the finalizers of the compiler objects the
        interrupt left half-built, `_after_interrupt`).

    Examples
    --------
    >>> main(["reproduce", "--seed", "-1", "--out", "x"])
    2
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    import threading
    main_thread = threading.current_thread() is threading.main_thread()
    before = signal.signal(signal.SIGTERM, _on_term) if main_thread \
        else None
    hook = sys.unraisablehook
    redeliver = sys.unraisablehook = _Redeliver(hook)
    try:
        return _main(argv)
    except KeyboardInterrupt as err:
        hook = _after_interrupt(hook)
        lead = "\n" if getattr(sys.stderr, "isatty", lambda: False)() \
            else ""
        print(f"{lead}{PROG}: interrupted; nothing written", file=sys.stderr)
        return 143 if isinstance(err, _Terminated) else 130
    finally:
        redeliver.stop()
        sys.unraisablehook = hook
        if main_thread:
            signal.signal(signal.SIGTERM, before)


def _main(argv):
    parser = _parser()
    given = [PROG] + argv
    for i in range(len(argv) - 1, 0, -1):   # --snr -5,20: a value, not a flag
        if argv[i - 1] in _VALUED and argv[i][:1] == "-" and \
                argv[i][1:2].isdigit():
            argv[i - 1:i + 1] = [f"{argv[i - 1]}={argv[i]}"]
    try:
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:           # -h, --help
            return int(exc.code or 0)
        if args.version:
            from . import __version__
            print(f"{PROG} {__version__}")
            return 0
        if args.command is None:
            parser.error("choose a command: reproduce or warmup (see "
                         "--help)")
        if args.command == "warmup":
            return _warmup(args)
        from .reproduce.folder import check_out
        try:
            study = _study(args)
            check_out(args.out)
            if args.full_run is not None:
                _check_full_run(args.full_run)
        except (ValueError, TypeError) as err:
            raise _BadArgument(f"{PROG} reproduce: error: {err}") from None
        try:                            # the factories' own checks
            from .reproduce.study import KINDS
            for kind in KINDS:
                study.loop(kind)
        except (ValueError, TypeError) as err:
            raise _BadArgument(f"{PROG} reproduce: error: --set: {err}") \
                from None
    except _BadArgument as err:
        print(str(err).splitlines()[0], file=sys.stderr)
        return 2

    from .reproduce.pipeline import planned_runs, reproduce
    from .reproduce.progress import duration, estimate, record
    runs, start = planned_runs(study), time.time()
    if args.progress != "off":
        seconds = estimate(study, runs)
        print(f"{PROG} reproduce: {runs} runs of {study.t_end:g} s; "
              + (f"about {duration(seconds)} at this machine's last pace"
                 if seconds is not None else
                 "no earlier run timed on this machine to tell how long"),
              file=sys.stderr)
    try:
        result = reproduce(args.out, study, progress=args.progress,
                           command=given, full_run=args.full_run)
    except OSError as err:
        print(f"{PROG} reproduce: error: {err}", file=sys.stderr)
        return 1
    record(study, runs, time.time() - start)
    out = _clean(args.out)
    paper = [c for c in result["claims"] if c["source"] == "paper"]
    held = sum(c["holds"] == "yes" for c in paper)
    print(f"wrote {len(result['files'])} files to {out} in "
          f"{time.time() - start:.1f} s; {held} of {len(paper)} of the "
          f"paper's claims hold (see "
          f"{_clean(result['folder'] / 'REPORT.md')})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
