"""Progress of a reproduction: a bar on a terminal, a line per stage
otherwise; and the time a run will take.

`Progress` counts simulation runs and names stages.  Three modes:

* ``"bar"``: a `tqdm` bar (``pip install ".[progress]"``), or a plain
  one-line bar without tqdm, redrawn in place; the default when stderr is a
  terminal;
* ``"lines"``: one line per stage (``[  12 s, ~40 s left] Table 1, 40
  dB``), nothing redrawn, the default when stderr is not a terminal (a log,
  CI);
* ``"off"``: nothing.

The total is the runs the reproduction's cases make, counted before the
first (`flc_blocks.reproduce.runner.count`).  The time left counts
compiling apart from running: the runner times each program's first use
(`timed`), so the estimate is the pace of the runs so far times the runs
left plus the mean time of a program's first use times the programs not
used yet; on an empty cache the compiles are most of a run's time.  `note`
writes a line beside the bar, e.g. that a loop's program was compiled.

`estimate` and `record` keep seconds per simulated second of the runs of
earlier reproductions on this machine, per loop realization, in the disk
cache (``reproduce_timings.json``), so the command line can say before a
long run how long it will take.
"""

import json
import sys
import time

__all__ = ["Progress", "MODES", "estimate", "record", "duration"]

MODES = ("bar", "lines", "off")

#: The timings' file in the disk cache (`flc_blocks.simulation.cache_dir`).
TIMINGS = "reproduce_timings.json"


def duration(seconds):
    """A time as ``"42 s"``, ``"3 min"`` or ``"2.5 h"``.

    Examples
    --------
    >>> duration(42.4), duration(180.0), duration(9000.0)
    ('42 s', '3 min', '2.5 h')
    """
    if seconds < 100:
        return f"{seconds:.0f} s"
    if seconds < 6000:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


class Progress:
    """Runs done and the current stage, on stderr.

    Parameters
    ----------
    total : int
        Number of simulation runs expected, all of them: it never changes.
    mode : {"bar", "lines", "off"}, optional
        See the module's docstring; by default ``"bar"`` when the stream is a
        terminal, else ``"lines"``.
    stream : file, optional
        Where to write; ``sys.stderr`` by default.
    programs : collection, optional
        The programs (`flc_blocks.reproduce.runner.program_key`) the runs
        use, for the time left.

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> p = Progress(3, mode="lines", stream=out)
    >>> p.stage("Table 1")
    >>> p.advance(3)
    >>> p.close()
    >>> out.getvalue().split("] ")[1]
    'Table 1\\n'
    """

    def __init__(self, total, mode=None, stream=None, programs=()):
        self.stream = sys.stderr if stream is None else stream
        if mode is None:
            tty = getattr(self.stream, "isatty", lambda: False)()
            mode = "bar" if tty else "lines"
        if mode not in MODES:
            raise ValueError(f"mode: must be one of {MODES}, got {mode!r}")
        self.mode, self.label = mode, ""
        self.total, self.done, self.start = int(total), 0, time.time()
        self.skipped, self.programs = 0, set(programs)
        self._runs = [0.0, 0]           # seconds and runs of known programs
        self._first = [0.0, 0]          # seconds and count of first uses
        self._used = set()
        self._tqdm, self._width = None, 0
        if mode == "bar":
            try:
                from tqdm import tqdm
            except ImportError:
                pass
            else:
                self._tqdm = tqdm(total=self.total, file=self.stream,
                                  unit="run", dynamic_ncols=True,
                                  leave=True)

    def left(self):
        """Seconds left, or None before a run of a program used already.

        Returns
        -------
        float or None
            The runs' pace times the runs left, plus the mean first use of
            a program times the programs not used yet.
        """
        if not self._runs[1]:
            return None
        first = self._first[0] / self._first[1] if self._first[1] else 0.0
        return self._runs[0] / self._runs[1] * max(
            0, self.total - self.done - self.skipped) + \
            first * len(self.programs - self._used)

    def timed(self, seconds, runs, program=None):
        """Count ``runs`` made in ``seconds``; ``program``: the key of a
        program they used first (its compiling or loading is then the
        time beyond the pace so far).

        Parameters
        ----------
        seconds : float
            Wall time of the runs.
        runs : int
            Their number.
        program : hashable, optional
            The program first used by them.
        """
        if program is None:
            self._runs[0] += seconds
            self._runs[1] += runs
            return
        pace = self._runs[0] / self._runs[1] if self._runs[1] else 0.0
        self._used.add(program)
        self._first[0] += max(0.0, seconds - pace * runs)
        self._first[1] += 1

    def _when(self):
        left = self.left()
        elapsed = f"{time.time() - self.start:4.0f} s"
        return elapsed if left is None else \
            f"{elapsed}, ~{duration(left)} left"

    def stage(self, label):
        """Name what comes next (a study, a cell of it).

        Parameters
        ----------
        label : str
            Shown beside the bar, or written as one line, whole.
        """
        self.label = label
        if self.mode == "lines":
            self._line(f"[{self._when()}] {label}")
        elif self._tqdm is not None:
            self._tqdm.set_description_str(label)
        elif self.mode == "bar":
            self._draw()

    def note(self, text):
        """A line of its own (above the bar), e.g. a compile.

        Parameters
        ----------
        text : str
            The line.
        """
        if self._tqdm is not None:
            self._tqdm.write(text, file=self.stream)
        elif self.mode == "bar":
            self.stream.write("\r" + " " * self._width + "\r" + text + "\n")
            self._draw()
        elif self.mode == "lines":
            self._line(f"[{self._when()}] {text}")

    def _line(self, text):
        self.stream.write(text + "\n")
        self.stream.flush()

    def advance(self, n=1):
        """Count ``n`` more runs done.

        Parameters
        ----------
        n : int
            Runs finished since the last call.
        """
        self.done += int(n)
        if self._tqdm is not None:
            self._tqdm.update(int(n))
        elif self.mode == "bar":
            self._draw()

    def skip(self, n):
        """Count ``n`` runs that cannot be made (their noise-free run
        diverged): the bar still ends full.

        Parameters
        ----------
        n : int
            The runs.
        """
        self.skipped += int(n)
        if self._tqdm is not None:
            self._tqdm.update(int(n))
        elif self.mode == "bar":
            self._draw()

    def _draw(self):
        done = self.done + self.skipped
        k = min(30, int(30 * done / max(self.total, 1)))
        text = (f"\r[{'#' * k}{'.' * (30 - k)}] {done}/{self.total} "
                f"runs, {self._when()}: {self.label}")
        self.stream.write(text.ljust(self._width))
        self._width = max(self._width, len(text))
        self.stream.flush()

    def close(self):
        """End the bar (or write nothing more)."""
        if self._tqdm is not None:
            self._tqdm.close()
        elif self.mode == "bar":
            self.stream.write("\n")
            self.stream.flush()


def null_progress():
    """A `Progress` that writes nothing (for the studies run alone)."""
    return Progress(1, mode="off")


def _key(study):
    return f"{study.realization()}, input hold {study.input_hold}"


def _timings():
    from ..simulation.cache import cache_dir
    path = cache_dir() / TIMINGS
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        data = {}
    return path, data if isinstance(data, dict) else {}


def estimate(study, runs):
    """Seconds a reproduction of ``study`` making ``runs`` runs will take,
    by the last one timed on this machine with the same realization.

    Parameters
    ----------
    study : Study
        The settings.
    runs : int
        The runs it will make.

    Returns
    -------
    float or None
        None when no reproduction with this realization was timed here.
    """
    rate = _timings()[1].get(_key(study))
    if not isinstance(rate, (int, float)) or isinstance(rate, bool):
        return None
    return rate * runs * study.t_end


def record(study, runs, seconds):
    """Keep a finished reproduction's seconds per simulated second.

    Parameters
    ----------
    study : Study
        The settings run.
    runs : int
        The runs it made.
    seconds : float
        Its wall time.
    """
    from ..simulation.cache import _replace_text
    path, data = _timings()
    data[_key(study)] = seconds / max(runs * study.t_end, 1e-9)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        _replace_text(path, json.dumps(data, indent=1, sort_keys=True))
    except OSError:
        pass                            # no writable cache: no estimate
