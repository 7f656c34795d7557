"""Command line: ``flc-blocks reproduce --out results/``.

``flc-blocks reproduce`` (also ``python -m flc_blocks reproduce``) reruns
the paper's study, `flc_blocks.reproduce.reproduce`, and writes its figures,
tables and REPORT.md into one folder.  Bad arguments exit with status 2 and
a message naming the argument.
"""

import argparse
import ast
import sys
import time

from .loops import KINDS

__all__ = ["main"]


def _number_list(text):
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated numbers, got {text!r}") from None
    return values


def _dt(text):
    if text.lower() in ("0", "continuous", "c"):
        return 0.0
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected 'continuous' or a sample time in s, got {text!r}") \
            from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0 (or 'continuous'), "
                                         f"got {text!r}")
    return value


def _assignment(text):
    from .reproduce import PAPER_PARAMETERS
    key, sep, raw = text.partition("=")
    key = key.strip()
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
    if isinstance(value, tuple):
        value = tuple(float(v) if key != "n_mf" else int(v) for v in value)
    return key, value


def _parser():
    parser = argparse.ArgumentParser(
        prog="flc-blocks",
        description="Kayacan & Fossen (2019) as python-control blocks.")
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser(
        "reproduce", help="rerun the paper's study: figures, metrics, "
                          "Table 1, REPORT.md",
        description="Rerun the paper's study and write its figures (PNG), "
                    "the metrics table and Table 1 (CSV and Markdown), "
                    "FLC-SLDO's numbers over alpha and the realizations, "
                    "the bandwidth-against-noise study and REPORT.md into "
                    "one folder.  Fixed seeds: two runs write the same "
                    "files.")
    rep.add_argument("--out", required=True, help="folder to write (made, "
                     "or replaced if it holds a previous reproduction)")
    rep.add_argument("--quick", action="store_true",
                     help="3 s horizon, 2 seeds: a check of the pipeline, "
                          "not of the paper")
    rep.add_argument("--seeds", type=int, help="Monte Carlo seeds per "
                     "learner and SNR for Table 1 (default 20, >= 2)")
    rep.add_argument("--snr", type=_number_list,
                     help="SNRs of Table 1 in dB, comma-separated "
                          "(default 20,40,80)")
    rep.add_argument("--controllers", type=lambda s: tuple(s.split(",")),
                     help=f"loops of the figures and metrics, "
                          f"comma-separated from {','.join(KINDS)}")
    rep.add_argument("--dt", type=_dt, default=0.0,
                     help="'continuous' (default: RK4 on a 1 ms grid) or "
                          "the sample time of the discrete realization")
    rep.add_argument("--sampled", action="store_true",
                     help="with --dt: discretize every block separately "
                          "(sampled data) instead of the whole loop")
    rep.add_argument("--set", type=_assignment, action="append", default=[],
                     metavar="NAME=VALUE",
                     help="override a paper parameter, e.g. alpha=0.3, "
                          "l=5,0, x0=1,1 (repeatable)")
    rep.add_argument("--seed", type=int, default=0,
                     help="base of the random streams (default 0)")
    bar = rep.add_mutually_exclusive_group()
    bar.add_argument("--progress", dest="progress", action="store_true",
                     default=None, help="draw the progress line")
    bar.add_argument("--no-progress", dest="progress", action="store_false",
                     help="never draw it (default: when stderr is a "
                          "terminal)")
    return parser, rep


def _study(parser, args):
    from .reproduce import Study
    kw = {"dt": args.dt, "sampled": args.sampled, "seed": args.seed,
          "params": dict(args.set)}
    if args.seeds is not None:
        kw["seeds"] = args.seeds
    if args.snr is not None:
        kw["snr"] = args.snr
    if args.controllers is not None:
        kw["controllers"] = args.controllers
    try:
        study = Study.quick(**kw) if args.quick else Study(**kw)
        for kind in KINDS:                 # check the parameters' values
            study.loop(kind)
    except (ValueError, TypeError) as err:
        parser.error(str(err))
    return study


def main(argv=None):
    """Run the command line; returns the exit status.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name (``sys.argv[1:]`` by default).

    Returns
    -------
    int
        0 on success, 1 if the output folder cannot be written, 2 for bad
        arguments (argparse's convention).
    """
    parser, rep = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:               # argparse: 2 on errors, 0 -h
        return int(exc.code or 0)
    from .reproduce import reproduce
    try:
        study = _study(rep, args)
    except SystemExit as exc:
        return int(exc.code or 0)
    start = time.time()
    try:
        result = reproduce(args.out, study, progress=args.progress)
    except FileExistsError as err:
        print(f"flc-blocks reproduce: error: {err}", file=sys.stderr)
        return 1
    held = sum(c["holds"] == "yes" for c in result["claims"])
    print(f"wrote {len(result['files'])} files to {args.out} in "
          f"{time.time() - start:.1f} s; {held} of {len(result['claims'])} "
          f"claims hold (see {args.out}/REPORT.md)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
